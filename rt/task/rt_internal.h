/* SPDX-License-Identifier: MIT */
/*
 * For rt/task's own files and its tests only.
 */
#ifndef AALR_RT_INTERNAL_H
#define AALR_RT_INTERNAL_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <time.h>

#include "aalr_rt.h"

#define NSEC_PER_SEC 1000000000ll

/* ---- time arithmetic (rt_time.c), pure ---- */

/* @ns as a normalised timespec (0 <= tv_nsec < 1e9, also for negative ns). */
struct timespec aalr_rt__ts_from_ns(int64_t ns);
int64_t aalr_rt__ns_from_ts(const struct timespec *ts);

/*
 * The release schedule: release k = start + k * period, kept as an integer
 * count so that it never drifts. After a step that ended at @end_ns,
 * aalr_rt__sched_advance() moves to the first release after @end_ns and returns
 * how many releases were skipped (0 when the step ended in time).
 */
struct rt_sched {
	int64_t start_ns;
	int64_t period_ns;
	uint64_t k;          /* index of the next release */
};

void aalr_rt__sched_init(struct rt_sched *s, int64_t start_ns, int64_t period_ns);
int64_t aalr_rt__sched_next_ns(const struct rt_sched *s);
uint64_t aalr_rt__sched_advance(struct rt_sched *s, int64_t end_ns);

/* ---- histograms (rt_stats.c): one writer, lock-free readers ---- */

/* Exact min, max and sum of a series. */
struct rt_range {
	_Atomic int64_t min_ns, max_ns, sum_ns;
};

void aalr_rt__range_init(struct rt_range *r);                /* [init] */
void aalr_rt__range_record(struct rt_range *r, int64_t ns); /* [rt] */

struct rt_hist {
	uint32_t bins;
	_Atomic uint64_t *counts;     /* bins entries */
	_Atomic uint64_t overflow;
	struct rt_range range;
};

int aalr_rt__hist_init(struct rt_hist *h, uint32_t bins);   /* [init] allocates */
void aalr_rt__hist_free(struct rt_hist *h);                 /* [init] */
void aalr_rt__hist_record(struct rt_hist *h, int64_t ns);   /* [rt] */
int aalr_rt__hist_snapshot(const struct rt_hist *h, struct aalr_rt_hist_snap *snap); /* [any] */

/* Single-writer counter update: plain load + store, no locked RMW. */
static inline void aalr_rt__add(_Atomic uint64_t *c, uint64_t n)
{
	atomic_store_explicit(c, atomic_load_explicit(c, memory_order_relaxed) + n,
			      memory_order_relaxed);
}

/* ---- the OS calls of the process setup and the RT thread (rt_os_posix.c;
 * a Cobalt/EVL port is another file with these functions) ---- */

int64_t aalr_rt__os_now_ns(void);                      /* [rt] CLOCK_MONOTONIC */
void aalr_rt__os_sleep_until_ns(int64_t t_ns);         /* [rt] absolute, EINTR-safe */
int aalr_rt__os_lock_memory(void);                     /* [init] mlockall; -errno */
void aalr_rt__os_malloc_no_trim(void);                 /* [init] */
void aalr_rt__os_prefault_heap(size_t bytes);          /* [init] touch, free, keep */
long aalr_rt__os_pid(void);                            /* [init] this process */
int aalr_rt__os_dma_latency_hold(void);                /* [init] fd or -errno */
void aalr_rt__os_timer_slack_min(void);                /* [init] 1 ns for SCHED_OTHER */
int aalr_rt__os_policy(enum aalr_rt_policy p);         /* to SCHED_* */
enum aalr_rt_policy aalr_rt__os_policy_from(int sched_policy);

/* ---- the process setup (rt_process.c) ---- */

/* What this process's aalr_rt_process_setup() obtained into @rep: 0, or
 * -EINVAL when this process did not set up. [init] */
int aalr_rt__process_report(struct aalr_rt_process_report *rep);

/* ---- the system context (rt_sysinfo.c), read at start, not [rt] ---- */

void aalr_rt__sysinfo_fill(struct aalr_rt_report *rep, uint64_t cpu_mask);

#endif /* AALR_RT_INTERNAL_H */

/* SPDX-License-Identifier: MIT */
/*
 * aalr_rt: a hard-periodic real-time task.
 *
 * One thread, created with SCHED_FIFO (or RR) at a fixed priority on a fixed
 * CPU set, in a process whose memory is locked and prefaulted, runs a step
 * function once per period.
 *
 * Two steps, because they have different scopes:
 *  - aalr_rt_process_setup(), once, in main, before any thread starts: the
 *    memory lock (mlockall CURRENT|FUTURE), malloc without trim or mmap, the
 *    heap prefault. These hold for the whole process, so every thread
 *    started later (readers, the bus, the RT thread) runs in locked memory.
 *  - aalr_rt_task_start(), per RT thread: policy, priority, CPUs, its stack
 *    prefaulted, and the /dev/cpu_dma_latency hold. The hold is a
 *    system-wide PM QoS request that lasts while its fd is open, not a
 *    thread attribute; it belongs to the task because it has the task's
 *    lifetime (taken at start, released at stop).
 * A task start in a process that did not set up (or a forked child of one:
 * memory locks are not inherited) is refused. Releases are absolute (CLOCK_MONOTONIC,
 * TIMER_ABSTIME): release k is start + k * period exactly, so the loop never
 * drifts. A step that ends after the next release is an overrun: it is
 * counted, the periods it ate are skipped (no catch-up burst), and
 * `overrun_fault_limit` overruns in a row latch a fault the owner reads.
 *
 * Each cycle's wake latency (wake - release), step time and actual period go
 * into fixed 1 us-bin histograms with overflow, min, max and sum; other
 * threads read them at any time without locks (single writer, atomic words).
 *
 * The setup and the task refuse to run as real-time when they did not get
 * what was asked for (memory lock; policy, priority, CPUs), with a one-line
 * reason saying what to change, unless told to run degraded; then the
 * report says so.
 * The RT thread never exits the process: faults are codes.
 *
 * Context tags: [init] setup/teardown (allocates, creates threads), [rt] the
 * RT thread (no allocation, no syscalls but the clock), [any] either.
 */
#ifndef AALR_RT_H
#define AALR_RT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum aalr_rt_policy {
	AALR_RT_FIFO = 1,
	AALR_RT_RR = 2,
	AALR_RT_OTHER = 3, /* only ever obtained, when degraded */
};

/* Fault codes (aalr_rt_task_fault()). */
enum aalr_rt_fault {
	AALR_RT_FAULT_NONE = 0,
	AALR_RT_FAULT_OVERRUNS = 1, /* overrun_fault_limit overruns in a row */
};

struct aalr_rt_config {
	const char *name;             /* thread name, at most 15 characters */
	int64_t period_ns;            /* 10 us .. 1 s */
	int priority;                 /* 1 .. 98 */
	enum aalr_rt_policy policy;   /* AALR_RT_FIFO or AALR_RT_RR */
	uint64_t cpu_mask;            /* bit n: CPU n allowed; 0: any */
	bool dma_latency_hold;        /* hold /dev/cpu_dma_latency at 0 us while running */
	bool allow_degraded;          /* run even without RT scheduling or the DMA hold */
	uint32_t overrun_fault_limit; /* consecutive overruns that latch the fault */
	uint32_t hist_bins;           /* 1 us bins per histogram (overflow beyond) */
	size_t stack_bytes;           /* RT thread stack, prefaulted */
};

/* Defaults: 1 ms, FIFO 80, any CPU, no DMA latency hold, not degraded,
 * fault after 3 overruns in a row, 1000 bins, 256 KiB stack. [any] */
void aalr_rt_config_default(struct aalr_rt_config *cfg);

/* The process-wide part, for aalr_rt_process_setup(). */
struct aalr_rt_process_config {
	bool lock_memory;             /* mlockall(CURRENT|FUTURE), malloc trim and
				       * mmap off, heap prefault */
	size_t prefault_heap_bytes;   /* heap touched and kept (with lock_memory) */
	bool allow_degraded;          /* go on without the memory lock */
};

/* Defaults: memory locked, 8 MiB heap prefault, not degraded. [any] */
void aalr_rt_process_config_default(struct aalr_rt_process_config *cfg);

/* What the process setup obtained. */
struct aalr_rt_process_report {
	bool memory_locked;
	bool degraded;                /* lock_memory asked for and refused */
	char degraded_reason[64];
};

/*
 * Set up the process for real time, once, in main, before any thread
 * starts: lock all memory now and to come (mlockall CURRENT|FUTURE), keep
 * freed memory in the heap and give no allocation its own mmap (mallopt
 * M_TRIM_THRESHOLD -1, M_MMAP_MAX 0), and touch prefault_heap_bytes of heap
 * so that later allocations find it faulted and locked. @rep (may be NULL)
 * gets what was obtained; every task's report repeats it.
 * Returns 0; -ENOMEM when the memory lock was refused and degraded mode not
 * allowed (nothing was changed: a retry may allow it); -EALREADY when this
 * process already set up (nothing is done again, @rep gets what the first
 * call obtained); -EINVAL for a NULL @cfg. @err (if not NULL) then holds a
 * one-line reason and what to do. Not thread-safe, by its contract. [init]
 */
int aalr_rt_process_setup(const struct aalr_rt_process_config *cfg,
			  struct aalr_rt_process_report *rep, char *err, size_t errlen);

/* What one cycle hands to the step function (times on CLOCK_MONOTONIC). */
struct aalr_rt_cycle {
	uint64_t index;      /* release number since start (skipped ones count) */
	int64_t release_ns;  /* the ideal release time of this cycle */
	int64_t wake_ns;     /* when the thread actually woke */
	int64_t period_ns;   /* wake_ns minus the previous cycle's wake_ns */
};

/* The step: runs in the RT thread once per cycle. [rt] */
typedef void (*aalr_rt_step_fn)(void *ctx, const struct aalr_rt_cycle *cycle);

/* What the task actually obtained, and the system it runs on. */
struct aalr_rt_report {
	enum aalr_rt_policy policy;
	int priority;
	uint64_t cpu_mask;        /* the RT thread's affinity as read back */
	bool memory_locked;       /* from the process setup */
	bool dma_latency_held;
	bool degraded;            /* set when something asked for was not obtained
				   * (by the process setup too) */
	char degraded_reason[200];
	char kernel[96];          /* uname release and version */
	char preemption[64];      /* "full", "none", "PREEMPT_RT", ... and where from */
	char isolated[64];        /* /sys/devices/system/cpu/isolated, "" if none */
	char nohz_full[64];       /* /sys/devices/system/cpu/nohz_full, "" if none */
	char governor[32];        /* cpufreq governor of the first RT CPU, or "n/a" */
};

/* A snapshot of one histogram: counts[i] = samples in [i, i+1) us. */
struct aalr_rt_hist_snap {
	uint32_t bins;
	uint64_t *counts;         /* caller's array of `bins` counts */
	uint64_t overflow;        /* samples of `bins` us or more */
	uint64_t samples;         /* counted samples (in bins + overflow) */
	int64_t min_ns, max_ns;   /* exact, over all samples */
	int64_t sum_ns;
};

/* Counters of a running or stopped task. */
struct aalr_rt_counts {
	uint64_t cycles;          /* steps run */
	uint64_t overruns;        /* steps that ended after the next release */
	uint64_t skipped;         /* releases skipped because of overruns */
	uint32_t overrun_streak;  /* current run of consecutive overruns */
	int64_t period_min_ns, period_max_ns, period_sum_ns; /* actual periods */
	uint64_t periods;         /* how many periods the period figures cover */
};

enum aalr_rt_hist_id {
	AALR_RT_HIST_WAKE = 0,    /* wake latency: wake - release */
	AALR_RT_HIST_STEP = 1,    /* step time: end of step - wake */
};

struct aalr_rt_task;

/*
 * In a process set up by aalr_rt_process_setup(): take the optional DMA
 * latency hold, create the RT thread with the configured policy, priority
 * and CPUs, prefault its stack, check what it obtained, fill @rep (with the
 * process setup's memory lock and degradation), and start the loop: the
 * first release is one period after start. On success *@out is set; stop
 * and free with aalr_rt_task_stop().
 * Returns 0, -EINVAL (bad configuration, or no aalr_rt_process_setup() in
 * this process), -EPERM (real-time scheduling or CPUs refused), -ENOMEM
 * or another -errno; @err (if not NULL) then holds a one-line reason and
 * what to do. [init]
 */
int aalr_rt_task_start(struct aalr_rt_task **out, const struct aalr_rt_config *cfg,
		       aalr_rt_step_fn step, void *ctx, struct aalr_rt_report *rep,
		       char *err, size_t errlen);

/* Ask the loop to end after the current cycle, join it and free the task.
 * Accepts NULL. [init] */
void aalr_rt_task_stop(struct aalr_rt_task *t);

/* The latched fault code (enum aalr_rt_fault). [any] */
int aalr_rt_task_fault(const struct aalr_rt_task *t);

/* Snapshot of the counters. [any] */
void aalr_rt_task_counts(const struct aalr_rt_task *t, struct aalr_rt_counts *c);

/*
 * Snapshot histogram @id into @snap (whose counts array holds snap->bins
 * entries; fewer bins than the task's fold the rest into overflow).
 * Returns 0 or -EINVAL. [any]
 */
int aalr_rt_task_hist(const struct aalr_rt_task *t, enum aalr_rt_hist_id id,
		      struct aalr_rt_hist_snap *snap);

/*
 * The latency at quantile @q (0..1) of @snap, in ns: the 1 us bin where the
 * cumulative count first reaches q * samples, as its lower edge (the
 * truncated-us convention of cyclictest's histograms, so both read alike);
 * max_ns when that is in the overflow. 0 for an empty snapshot. [any]
 */
int64_t aalr_rt_hist_quantile_ns(const struct aalr_rt_hist_snap *snap, double q);

/* Policy name: "SCHED_FIFO", "SCHED_RR", "SCHED_OTHER". [any] */
const char *aalr_rt_policy_name(enum aalr_rt_policy policy);

#endif /* AALR_RT_H */

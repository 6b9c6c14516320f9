/* SPDX-License-Identifier: MIT */
/* aalr-jitter's own pieces; not a library. */
#ifndef AALR_JITTER_H
#define AALR_JITTER_H

#include <stdbool.h>
#include <stdint.h>
#include <sys/types.h>

#include "aalr_rt.h"

struct jitter_opts {
	int64_t interval_us;
	int duration_s;
	int priority;
	int cpu;
	uint32_t hist_us;
	const char *histfile;
	const char *json;
	bool allow_degraded;
	bool compare;
	bool verify;
	unsigned rounds;
	enum { WORK_NONE, WORK_CPU, WORK_SERVO_SIM } workload;
	int64_t work_us;
	enum { LOAD_NONE, LOAD_CPU, LOAD_MIXED } load;
};

/* One measured run of one implementation. */
struct jitter_run {
	const char *impl;           /* "aalr" or "cyclictest" */
	unsigned round;
	uint64_t expected;          /* duration / interval */
	struct aalr_rt_hist_snap wake;
	struct aalr_rt_hist_snap step; /* aalr only (samples 0 otherwise) */
	uint64_t overruns, skipped; /* aalr only */
	double steal_ms;            /* on the measured CPU during the run */
	double avg_us;
};

/* ---- jitter_ext.c: the world outside (tools, /proc, files) ---- */

/* Steal time of @cpu in ms so far (from /proc/stat), or -1. */
double jx_steal_ms(int cpu);

/* Start the load on all CPUs in its own process group; returns the pid or
 * -errno. Stop it with jx_load_stop(). */
pid_t jx_load_start(int load);
void jx_load_stop(pid_t pid);

/* Run cyclictest with @o's interval, priority, CPU, duration and histogram
 * size and read its histogram into @run. 0 or -errno (message printed). */
int jx_cyclictest(const struct jitter_opts *o, struct jitter_run *run);

/* Write @snap as cyclictest's --histfile text (one thread). 0 or -errno. */
int jx_write_histfile(const char *path, const struct aalr_rt_hist_snap *snap, double avg_us);

/* Read a cyclictest --histfile (one thread) into @snap (bins set by the
 * caller, counts allocated by it); avg in *@avg_us. 0 or -EINVAL. */
int jx_read_histfile(const char *path, struct aalr_rt_hist_snap *snap, double *avg_us);

#endif /* AALR_JITTER_H */

/* SPDX-License-Identifier: MIT */
/* aalr-jitter's own pieces; not a library. */
#ifndef AALR_JITTER_H
#define AALR_JITTER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include "aalr_rt.h"

struct jitter_opts {
	int64_t interval_us;
	int64_t duration_ms;        /* per run, whole ms (-D 2.5 is 2500) */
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

/* ---- jitter_args.c: what the command line says ---- */

/* -D/--duration as cyclictest takes it: a number of seconds, or of minutes,
 * hours or days after an m, h or d suffix (s: seconds; either case), here
 * with a decimal fraction too ("2.5", "1.5m"), honoured to the
 * millisecond. Into *@ms (untouched on error). 0; -EINVAL not a duration,
 * or a fraction of a millisecond ("1.0005"); -ERANGE outside [1 s, 7 d].
 * The reason names @flag. [init] */
#define JX_DURATION_MIN_MS 1000
#define JX_DURATION_MAX_MS (7 * 86400000LL)
int jx_parse_duration_ms(const char *flag, const char *text, int64_t *ms, char *err,
			 size_t errlen);

/* --workload: "none", "cpu-us:N" (N us of busy CPU per step, 1 .. 999999)
 * or "servo-sim" into @o's workload and work_us (untouched on error). 0 or
 * -EINVAL with the reason. Whether N fits the period is the caller's
 * cross-flag check. [init] */
int jx_parse_workload(const char *text, struct jitter_opts *o, char *err, size_t errlen);

/* --load: "none", "cpu" or "mixed" into @o->load. 0 or -EINVAL. [init] */
int jx_parse_load(const char *text, struct jitter_opts *o, char *err, size_t errlen);

/* ---- jitter_verify.c: --verify on the round medians ---- */

/* Budgets of --verify: this VM's cyclictest-against-itself noise band
 * (1.11x at p99, 1.22x at p99.9 over 3 rounds of 10 s), with margin. */
#define JX_BUDGET_P99 1.25
#define JX_BUDGET_P999 1.40

struct jx_verdict {
	double a99_us, c99_us;     /* median p99 wake latency: aalr, cyclictest */
	double a999_us, c999_us;   /* median p99.9 */
	uint64_t overruns;         /* aalr's, all runs */
	double steal_ms;           /* during aalr's runs */
	unsigned unexplained;      /* aalr runs with overruns and no steal */
	bool pass;
	char why[512];             /* each failed limit with its figures, "; "
				    * between; "" on PASS */
};

/* Judge @n runs: aalr's median p99 within JX_BUDGET_P99 x cyclictest's,
 * p99.9 within JX_BUDGET_P999 x, and no aalr run with overruns and no
 * steal. Each test is the one that must pass, so a side without runs (a NaN
 * median) fails. Medians of at most 64 runs a side. [init] */
void jx_verify(const struct jitter_run *runs, unsigned n, struct jx_verdict *v);

/* ---- jitter_report.c: what it prints ---- */

/* @ms as seconds, "10" or "2.5", in @buf; returns @buf. */
const char *jx_seconds(int64_t ms, char *buf, size_t len);

/* The run's line (cyclictest's summary, then the step, overruns, steal),
 * flushed so that a pipe sees it when the run ends. */
void jx_print_run(FILE *out, const struct jitter_run *r, const struct aalr_rt_report *rep);

/* What was asked, the system, what the task obtained, the units. */
void jx_print_context(FILE *out, const struct aalr_rt_report *rep, const struct jitter_opts *o);

/* The medians side by side; with @judge the verdict too, FAIL with each
 * failed limit. */
void jx_print_compare(FILE *out, const struct jx_verdict *v, bool judge);

/* Every figure as one JSON object (the verdict with --verify). */
void jx_write_json(FILE *f, const struct jitter_opts *o, const struct aalr_rt_report *rep,
		   const struct jitter_run *runs, unsigned n, const struct jx_verdict *v);

/* ---- jitter_ext.c: the world outside (tools, /proc, files) ---- */

/* Steal time of @cpu in ms so far (from /proc/stat), or -1. */
double jx_steal_ms(int cpu);

/* Start the load on all CPUs in its own process group; returns the pid or
 * -errno. Stop it with jx_load_stop(). */
pid_t jx_load_start(int load);
void jx_load_stop(pid_t pid);

/* Called every ~100 ms while a run lasts, with the ms since it began;
 * false ends the run early (an interrupt). */
typedef bool (*jx_tick_fn)(void *arg, int64_t elapsed_ms);

/* Run cyclictest with @o's interval, priority, CPU, duration and histogram
 * size and read its histogram into @run. A duration of whole seconds goes
 * to cyclictest as -D, any other as -l (the number of periods in it), since
 * cyclictest's -D takes whole seconds only. @tick (may be NULL) is called
 * while it runs; when it returns false cyclictest gets SIGINT, which ends
 * its run with the histogram so far. 0 or -errno (message printed). */
int jx_cyclictest(const struct jitter_opts *o, struct jitter_run *run, jx_tick_fn tick,
		  void *arg);

/* Write @snap as cyclictest's --histfile text (one thread) to @f (not
 * closed). 0 or -EIO. */
int jx_write_histfile(FILE *f, const struct aalr_rt_hist_snap *snap, double avg_us);

/* Read a cyclictest --histfile (one thread) into @snap (bins set by the
 * caller, counts allocated by it); avg in *@avg_us. 0 or -EINVAL. */
int jx_read_histfile(const char *path, struct aalr_rt_hist_snap *snap, double *avg_us);

#endif /* AALR_JITTER_H */

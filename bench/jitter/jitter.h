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

#define JX_MAX_SETS 16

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
	/* --workload servo-sim */
	const char *config;         /* --config; default JX_SERVO_CONFIG */
	bool interval_set;          /* -i given: it overrides rt.period_us */
	enum { JX_BUS_CONFIG, JX_BUS_SPLIT, JX_BUS_BLOCKING } bus_mode;
	const char *sets[JX_MAX_SETS]; /* --set section.key=value */
	unsigned n_sets;
	/* what it made, for the report (gone at the end) */
	char servo_dir[64], servo_shm[64], servo_truth[64];
};

/* What a servo-sim run measured beside the task's histograms. */
struct jx_servo_figs {
	bool valid;                 /* a rowing window was measured */
	uint32_t n_arms, baud, latency_timer_ms;
	bool blocking, wire_pacing, have_truth;
	int64_t period_us;
	uint64_t cycles;            /* in the window */
	uint64_t bus_bytes;         /* both ways on the wire, the sim's counters */
	double bytes_per_cycle, phys_bytes; /* measured; one Sync Read + Sync Write */
	double wire_us_per_cycle, phys_us;  /* the same at the baud's 10 bits a byte */
	double budget_us;           /* phys_us + return delays + latency timer (rtapp.h) */
	uint64_t missed_replies;    /* the arms' comm_errors in the window */
	uint64_t sim_late_steps;
	uint64_t tel_before, telemetry, telemetry_gaps, telemetry_drops;
	double ring_p50_ns, ring_p99_ns, clock_p50_ns; /* telemetry push + setpoint pop */
	double ring_cold_p50_ns, ring_cold_p99_ns;      /* the same on untouched ring pages */
	uint32_t fault;             /* enum aalr_abi_fault at the end; 0 none */
	char fault_reason[128];
	char state[16];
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
	struct jx_servo_figs servo; /* impl "servo-sim" only */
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

/* ---- jitter_servo.c: --workload servo-sim ---- */

#ifndef JX_SERVO_CONFIG
#define JX_SERVO_CONFIG "config/sim.ini"
#endif
/* The supervisor's part while measuring: a 60 deg / 1 Hz stroke, every
 * zone held at 28 degC (below the gallium's 29.8, so the heaters cycle). */
#define JX_SERVO_AMPLITUDE_DEG 60.0
#define JX_SERVO_FREQ_HZ 1.0
#define JX_SERVO_TARGET_C 28.0

struct jx_servo_env;

/* Load --config (strictly), make the private directory and the private
 * copy (paths, segment names, -i, --bus-mode, --set), load it again and
 * derive the controller's config into *@env (one per process); -i not given takes rt.period_us into
 * @o->interval_us. 0, or -errno with the reason (a usage error: nothing
 * is left behind). [init] */
int jx_servo_prepare(struct jitter_opts *o, struct jx_servo_env **env, char *err,
		     size_t errlen);

/* One measured run: aalr-sim started and awaited, the controller opened,
 * its cycle as the task's step, torque on and rowing, then @o's duration
 * measured; everything stopped again. 0 (a controller fault is in
 * run->servo.fault) or -errno (message printed). [init] */
int jx_servo_run(const struct jitter_opts *o, struct jx_servo_env *env, struct jitter_run *run,
		 struct aalr_rt_report *rep, jx_tick_fn tick, void *arg);

/* A servo-sim run's own line(s), after jx_print_run()'s. */
void jx_print_servo(FILE *out, const struct jitter_run *r);

/* servo-sim's medians beside the bare task's (and cyclictest's with
 * @compare), against --verify's budgets (reported, not judged). */
void jx_print_servo_compare(FILE *out, const struct jitter_run *runs, unsigned n, bool compare);

/* The run's "servo_sim" member for its JSON object (", \"servo_sim\": {...}"). */
void jx_json_servo(FILE *f, const struct jitter_run *r);

/* Remove the private directory and any segment left by a killed run. */
void jx_servo_cleanup(struct jx_servo_env *env);

/* The median over @n runs of @impl's wake latency at quantile @q, us;
 * NaN without such a run (jitter_verify.c). */
double jx_median_q_us(const struct jitter_run *runs, unsigned n, const char *impl, double q);

#endif /* AALR_JITTER_H */

/* SPDX-License-Identifier: MIT */
/*
 * aalr-jitter: loop timing of the aalr RT task, measured as cyclictest
 * measures it (wake-up lateness against the absolute release, 1 us bins),
 * optionally side by side with cyclictest itself under the same load, in
 * interleaved rounds so that both see the same machine.
 *
 * Every run reports the steal time of the measured CPU (the hypervisor
 * taking the vCPU away); the kernel counts it in whole ticks, so it can
 * attribute a long stall but cannot clear a millisecond one.
 */
#include <errno.h>
#include <getopt.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_abi.h"
#include "jitter.h"

/* ---- workloads: what the RT step does ---- */

struct workload {
	int64_t busy_ns;
};

static int64_t mono_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void step_none(void *ctx, const struct aalr_rt_cycle *c)
{
	(void)ctx;
	(void)c;
}

static void step_cpu(void *ctx, const struct aalr_rt_cycle *c)
{
	const struct workload *w = ctx;
	int64_t until = c->wake_ns + w->busy_ns;

	while (mono_ns() < until)
		;
}

/* ---- options ---- */

static const struct aalr_cli_doc doc = {
	.summary = "loop timing of the aalr RT task, measured as cyclictest measures it",
	.usage = "[OPTIONS]",
	.options =
	"  -i, --interval-us N   period, us, 10 .. 1000000 (default 1000); servo-sim:\n"
	"                        the controller's, as rt.period_us 250 .. 20000\n"
	"                        (default: the config's)\n"
	"  -D, --duration T      per run, 1 s .. 7 d: N seconds, or Ns, Nm, Nh, Nd as\n"
	"                        cyclictest; fractions honoured to 1 ms (default 10)\n"
	"  -p, --priority P      SCHED_FIFO priority, 1 .. 98 (default 80)\n"
	"  -a, --cpu N           CPU of the RT thread, one this process may use\n"
	"                        (default: the last of them)\n"
	"  -h, --histogram US    histogram range, us, 1 us bins, 1 .. 1000000 (default\n"
	"                        10000); -h is the histogram here, as in cyclictest\n"
	"      --histfile FILE   the last aalr run's histogram in cyclictest's --histfile\n"
	"                        format (- for stdout; default: none)\n"
	"      --json FILE       every figure as one JSON object (- for stdout; default:\n"
	"                        none)\n"
	"      --allow-degraded  run without SCHED_FIFO/memlock (reports say so; default off)\n"
	"      --workload W      what the RT step does: none | cpu-us:N (N us busy, less\n"
	"                        than the period) | servo-sim: aalr-rt's own cycle\n"
	"                        against an aalr-sim started for it (default none)\n"
	"      --config FILE     servo-sim: the robot's INI file (default: config/sim.ini\n"
	"                        of the source tree); rt.period_us is the period unless\n"
	"                        -i says\n"
	"      --bus-mode M      servo-sim: split | blocking (default: bus.mode)\n"
	"      --set S.K=V       servo-sim: key K of section S in the private copy, e.g.\n"
	"                        bus.baud=1000000 (checked as the file is; up to 16)\n"
	"      --compare-cyclictest  run rt-tests' cyclictest with the same settings\n"
	"                        before each aalr run (default off)\n"
	"      --rounds N        interleaved rounds (cyclictest, aalr, ...), 1 .. 64\n"
	"                        (default 1)\n"
	"      --load L          none | cpu | mixed: stress-ng on all CPUs meanwhile\n"
	"                        (default none)\n"
	"      --verify          --compare-cyclictest, then PASS/FAIL on the round\n"
	"                        medians (aalr p99 <= 1.25 x cyclictest's, p99.9 <= 1.40 x,\n"
	"                        no overrun in a run without steal); FAIL exits 3\n",
	.example =
	"  aalr-jitter -i 1000 -a 1 -p 80 -D 10 --rounds 4 --load cpu --verify \\\n"
	"      --json jitter.json --histfile jitter.hist\n"
	"  aalr-jitter -D 2.5 --allow-degraded --json - | jq .runs\n"
	"  aalr-jitter --workload servo-sim -a 1 -D 10 --bus-mode blocking \\\n"
	"      --set bus.baud=1000000 --set rt.period_us=4000 --json servo.json\n",
	.notes =
	"Output: one line per run on stdout (samples/expected, min, avg, p50 ... p99.99,\n"
	"max in us of wake-up lateness against the absolute release; the step's\n"
	"p50/p99/max and overruns; the steal time of the measured CPU during the run,\n"
	"counted by the kernel in whole ticks of 10 ms, so a millisecond spike with\n"
	"steal 0 is not attributed by it). --json writes one JSON object (not JSON\n"
	"Lines) at the end; when --json or --histfile is -, that file is stdout and the\n"
	"report goes to stderr. Progress is shown on stderr when it is a terminal.\n"
	"Needs root for SCHED_FIFO and mlockall unless --allow-degraded.\n"
	"servo-sim: aalr-sim (next to this program) runs on a private copy of\n"
	"--config (a fresh /tmp/aalr-jitter-* directory, segment names of its own;\n"
	"all removed at the end) at FIFO priority -p minus 10. The controller\n"
	"(aalr-rt's rtapp_cycle) runs in the task with -i, -p, -a and -h as the bare one\n"
	"does (the file's rt.cpu and rt.priority are not used). This process is its\n"
	"supervisor and logger: lease renewed, torque on arm by arm, a 60 deg / 1 Hz\n"
	"stroke, every zone held at 28 degC, telemetry drained. The window measured\n"
	"starts once it rows. Each round runs the bare task (\"aalr\", same period),\n"
	"then \"servo-sim\", whose lines add: bus mode and baud; bytes per cycle on the\n"
	"wire (aalr-sim's counters) against one Sync Read + Sync Write (136 B for 4\n"
	"servos) and as wire time, and with the return delays and the latency timer\n"
	"against the period; replies missed (the arms' comm_errors); telemetry\n"
	"records, gaps and drops; the telemetry push + setpoint pop on the\n"
	"controller's own rings (ns, p50/p99, one clock read included; also on ring\n"
	"pages not touched yet); the controller's state and fault. A controller that\n"
	"faulted is reported on stderr and exits 1. bench/jitter/find_rate.sh steps\n"
	"the period down per baud to the fastest loop with no reply missed.\n",
	.no_short_help = true, /* -h is the histogram, as in cyclictest */
};

/* The flag as the user wrote it, for the message: -D or --duration. The
 * option word is the one before optarg's word, or optarg's own ("-D5",
 * "--duration=5"). */
static const char *typed(char **argv, const char *shrt, const char *lng)
{
	const char *word = argv[optind - 1];

	if (word == optarg && optind >= 2)
		word = argv[optind - 2];
	return strncmp(word, "--", 2) == 0 ? lng : shrt;
}

/* The highest CPU this process may run on (the default of -a), or 0. */
static int last_cpu(void)
{
	cpu_set_t set;

	CPU_ZERO(&set);
	if (sched_getaffinity(0, sizeof(set), &set) == 0)
		for (int c = CPU_SETSIZE - 1; c >= 0; c--)
			if (CPU_ISSET(c, &set))
				return c;
	return 0;
}

/* Cross-flag checks, once every flag is read. */
static int check_opts(const struct jitter_opts *o, const char *cpu_flag)
{
	char err[256];

	if (cpu_flag && aalr_cli_check_cpu(cpu_flag, o->cpu, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	if (o->workload == WORK_CPU && !(o->work_us < o->interval_us))
		return aalr_cli_usage("--workload cpu-us:%lld with --interval-us %lld: the step's "
				      "busy time must be shorter than the period",
				      (long long)o->work_us, (long long)o->interval_us);
	if (o->workload != WORK_SERVO_SIM) {
		const char *only = o->config ? "--config" : o->bus_mode != JX_BUS_CONFIG ? "--bus-mode"
							  : o->n_sets ? "--set" : NULL;

		if (only)
			return aalr_cli_usage("%s without --workload servo-sim: it configures the "
					      "servo-sim workload only", only);
	}
	for (unsigned i = 0; i < o->n_sets; i++)
		if (o->interval_set && !strncmp(o->sets[i], "rt.period_us=", 13))
			return aalr_cli_usage("-i with --set %s: say the period once", o->sets[i]);
	if (o->json && o->histfile && strcmp(o->json, "-") == 0 && strcmp(o->histfile, "-") == 0)
		return aalr_cli_usage("--json - with --histfile -: only one of them can be stdout");
	return 0;
}

/* 0 with @o filled and *@go set when there is work; otherwise the exit code
 * (help, version, a usage error). */
static int parse(int argc, char **argv, struct jitter_opts *o, bool *go)
{
	static const struct option lo[] = {
		{"interval-us", required_argument, NULL, 'i'},
		{"duration", required_argument, NULL, 'D'},
		{"priority", required_argument, NULL, 'p'},
		{"cpu", required_argument, NULL, 'a'},
		{"histogram", required_argument, NULL, 'h'},
		{"histfile", required_argument, NULL, 'F'},
		{"json", required_argument, NULL, 'J'},
		{"allow-degraded", no_argument, NULL, 'G'},
		{"workload", required_argument, NULL, 'W'},
		{"compare-cyclictest", no_argument, NULL, 'C'},
		{"rounds", required_argument, NULL, 'R'},
		{"load", required_argument, NULL, 'L'},
		{"verify", no_argument, NULL, 'V'},
		{"config", required_argument, NULL, 'c'},
		{"bus-mode", required_argument, NULL, 'B'},
		{"set", required_argument, NULL, 'S'},
		{"help", no_argument, NULL, 'H'},
		{"version", no_argument, NULL, 'v'},
		{NULL, 0, NULL, 0},
	};
	char err[256];
	const char *cpu_flag = NULL; /* as typed, when given */
	int64_t i64;
	uint64_t u64;
	int ch;

	*go = false;
	*o = (struct jitter_opts){.interval_us = 1000, .duration_ms = 10000, .priority = 80,
				  .cpu = last_cpu(), .hist_us = 10000, .rounds = 1};
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "i:D:p:a:h:", lo, NULL)) != -1) {
		switch (ch) {
		case 'i':
			if (aalr_cli_parse_i64(typed(argv, "-i", "--interval-us"), optarg, 10, 1000000,
					       &o->interval_us, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->interval_set = true;
			break;
		case 'c': o->config = optarg; break;
		case 'B':
			if (!strcmp(optarg, "split"))
				o->bus_mode = JX_BUS_SPLIT;
			else if (!strcmp(optarg, "blocking"))
				o->bus_mode = JX_BUS_BLOCKING;
			else
				return aalr_cli_usage("--bus-mode %s: want split or blocking", optarg);
			break;
		case 'S': {
			const char *dot = strchr(optarg, '.'), *eq = strchr(optarg, '=');

			if (!dot || !eq || dot == optarg || eq < dot + 2 || strchr(optarg, '\n'))
				return aalr_cli_usage("--set %s: want section.key=value", optarg);
			if (o->n_sets == JX_MAX_SETS)
				return aalr_cli_usage("--set %s: at most %d of them", optarg, JX_MAX_SETS);
			o->sets[o->n_sets++] = optarg;
			break;
		}
		case 'D':
			if (jx_parse_duration_ms(typed(argv, "-D", "--duration"), optarg,
						 &o->duration_ms, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'p':
			if (aalr_cli_parse_i64(typed(argv, "-p", "--priority"), optarg, 1, 98, &i64,
					       err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->priority = (int)i64;
			break;
		case 'a':
			/* cpu_mask is 64 bits wide. */
			cpu_flag = typed(argv, "-a", "--cpu");
			if (aalr_cli_parse_i64(cpu_flag, optarg, 0, 63, &i64, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->cpu = (int)i64;
			break;
		case 'h':
			if (aalr_cli_parse_u64(typed(argv, "-h", "--histogram"), optarg, 1, 1000000,
					       &u64, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->hist_us = (uint32_t)u64;
			break;
		case 'R':
			/* The medians of --verify take at most 64 runs a side. */
			if (aalr_cli_parse_u64("--rounds", optarg, 1, 64, &u64, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->rounds = (unsigned)u64;
			break;
		case 'F': o->histfile = optarg; break;
		case 'J': o->json = optarg; break;
		case 'G': o->allow_degraded = true; break;
		case 'C': o->compare = true; break;
		case 'V': o->verify = o->compare = true; break;
		case 'W':
			if (jx_parse_workload(optarg, o, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'L':
			if (jx_parse_load(optarg, o, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'H': return aalr_cli_help(&doc);
		case 'v': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if ((ch = check_opts(o, cpu_flag)) != 0)
		return ch;
	*go = true;
	return 0;
}

/* ---- one run of each ---- */

static int alloc_snap(struct aalr_rt_hist_snap *s, uint32_t bins)
{
	*s = (struct aalr_rt_hist_snap){.bins = bins, .counts = calloc(bins, sizeof(uint64_t))};
	return s->counts ? 0 : -ENOMEM;
}

/* Sleep out a run of @duration_ms, ticking every 100 ms; a false tick
 * ends it early. */
static void wait_run(int64_t duration_ms, jx_tick_fn tick, void *arg)
{
	int64_t t0 = mono_ns(), end = t0 + duration_ms * 1000000;

	for (int64_t now = t0; now < end; now = mono_ns()) {
		int64_t next = now + 100000000 < end ? now + 100000000 : end;
		struct timespec ts = {.tv_sec = next / 1000000000, .tv_nsec = next % 1000000000};

		if (tick && !tick(arg, (now - t0) / 1000000))
			return;
		clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
	}
}

static int run_aalr(const struct jitter_opts *o, struct jitter_run *run,
		    struct aalr_rt_report *rep, jx_tick_fn tick, void *arg)
{
	struct workload w = {.busy_ns = o->work_us * 1000};
	struct aalr_rt_config cfg;
	struct aalr_rt_task *t;
	struct aalr_rt_counts c;
	double s0 = jx_steal_ms(o->cpu);
	char err[256];
	int ret;

	aalr_rt_config_default(&cfg);
	cfg.name = "aalr-jitter";
	cfg.period_ns = o->interval_us * 1000;
	cfg.priority = o->priority;
	cfg.cpu_mask = 1ull << o->cpu;
	cfg.allow_degraded = o->allow_degraded;
	cfg.dma_latency_hold = true; /* as cyclictest does by default */
	cfg.hist_bins = o->hist_us;
	cfg.overrun_fault_limit = UINT32_MAX;
	/* servo-sim's bare run ("aalr") is the empty step */
	ret = aalr_rt_task_start(&t, &cfg, o->workload == WORK_CPU ? step_cpu : step_none, &w,
				 rep, err, sizeof(err));
	if (ret < 0) {
		aalr_cli_progress_end();
		(void)aalr_cli_fail("%s", err);
		return ret;
	}
	wait_run(o->duration_ms, tick, arg);
	aalr_rt_task_hist(t, AALR_RT_HIST_WAKE, &run->wake);
	aalr_rt_task_hist(t, AALR_RT_HIST_STEP, &run->step);
	aalr_rt_task_counts(t, &c);
	aalr_rt_task_stop(t);
	run->steal_ms = jx_steal_ms(o->cpu) - s0;
	run->overruns = c.overruns;
	run->skipped = c.skipped;
	run->avg_us = run->wake.samples ? (double)run->wake.sum_ns / (double)run->wake.samples / 1000.0 : 0;
	return 0;
}

/* Memory locked and prefaulted for the whole process, once, before the
 * first task (and before the load and cyclictest are forked). */
static int setup_process(const struct jitter_opts *o)
{
	struct aalr_rt_process_config pc;
	char err[256];
	int ret;

	aalr_rt_process_config_default(&pc);
	pc.allow_degraded = o->allow_degraded;
	ret = aalr_rt_process_setup(&pc, NULL, err, sizeof(err));
	if (ret < 0)
		(void)aalr_cli_fail("%s", err);
	return ret;
}

/* Start and stop the task once: what it obtains, before anything runs. */
static int probe(const struct jitter_opts *o, struct aalr_rt_report *rep)
{
	struct jitter_opts quick = *o;
	struct jitter_run run = {0};
	int ret;

	quick.duration_ms = 0;
	if (alloc_snap(&run.wake, 1) < 0 || alloc_snap(&run.step, 1) < 0) {
		free(run.wake.counts);
		return -ENOMEM;
	}
	ret = run_aalr(&quick, &run, rep, NULL, NULL);
	free(run.wake.counts);
	free(run.step.counts);
	return ret;
}

/* ---- main ---- */

static volatile sig_atomic_t interrupted;

static void on_signal(int sig)
{
	(void)sig;
	interrupted = 1;
}

/* Where the run stands, for the progress line. */
struct progress {
	bool show;
	const char *impl;
	unsigned round, rounds;
	int64_t duration_ms;
};

static bool tick(void *arg, int64_t elapsed_ms)
{
	const struct progress *p = arg;
	char d[32];

	if (p->show)
		aalr_cli_progress("round %u/%u: %s %.1f/%s s", p->round, p->rounds, p->impl,
				  (double)elapsed_ms / 1000.0, jx_seconds(p->duration_ms, d, sizeof(d)));
	return !interrupted;
}

/* The output files, opened before the work; on a failed run the files
 * created for it are removed rather than left half-written. */
struct outputs {
	const char *json_path, *hist_path;
	FILE *json, *hist;
};

static int open_outputs(struct outputs *out, const struct jitter_opts *o)
{
	char err[256];

	*out = (struct outputs){.json_path = o->json, .hist_path = o->histfile};
	if (o->json && aalr_cli_open_out("--json", o->json, &out->json, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	if (o->histfile &&
	    aalr_cli_open_out("--histfile", o->histfile, &out->hist, err, sizeof(err)) != 0) {
		if (out->json && out->json != stdout) {
			fclose(out->json);
			unlink(o->json);
		}
		return aalr_cli_usage("%s", err);
	}
	return 0;
}

static void discard_outputs(struct outputs *out)
{
	if (out->json && out->json != stdout) {
		fclose(out->json);
		unlink(out->json_path);
	}
	if (out->hist && out->hist != stdout) {
		fclose(out->hist);
		unlink(out->hist_path);
	}
	out->json = out->hist = NULL;
}

/* The measured runs, in order: per round cyclictest (with --compare) then
 * aalr. 0 with *@n runs done (fewer on an interrupt), or -errno. */
static unsigned runs_per_round(const struct jitter_opts *o)
{
	return (o->compare ? 2u : 1u) + (o->workload == WORK_SERVO_SIM ? 1u : 0u);
}

static int run_rounds(FILE *report, const struct jitter_opts *o, struct jitter_run *runs,
		      unsigned *n, struct aalr_rt_report *rep, struct jx_servo_env *env)
{
	unsigned per_round = runs_per_round(o);
	struct progress p = {.rounds = o->rounds, .duration_ms = o->duration_ms,
			     .show = (int64_t)o->rounds * per_round * o->duration_ms > 2000};
	int ret = 0;

	*n = 0;
	for (unsigned r = 0; r < o->rounds && !interrupted && ret == 0; r++) {
		for (unsigned k = 0; k < per_round && ret == 0 && !interrupted; k++) {
			struct jitter_run *run = &runs[*n];
			bool ct = o->compare && k == 0;
			bool servo = o->workload == WORK_SERVO_SIM && k == per_round - 1;

			*run = (struct jitter_run){.impl = ct ? "cyclictest" : servo ? "servo-sim" : "aalr",
						   .round = r + 1,
						   .expected = (uint64_t)(o->duration_ms * 1000 /
									  o->interval_us)};
			p.impl = run->impl;
			p.round = r + 1;
			if (alloc_snap(&run->wake, o->hist_us) < 0 ||
			    alloc_snap(&run->step, o->hist_us) < 0) {
				ret = -ENOMEM;
				(void)aalr_cli_fail("cannot allocate the histograms (%u us)", o->hist_us);
				break;
			}
			ret = ct ? jx_cyclictest(o, run, tick, &p)
			    : servo ? jx_servo_run(o, env, run, rep, tick, &p)
				    : run_aalr(o, run, rep, tick, &p);
			if (ret < 0)
				break;
			(*n)++;
			jx_print_run(report, run, rep);
			if (servo)
				jx_print_servo(report, run);
		}
	}
	aalr_cli_progress_end();
	return ret;
}

/* Results into the output files; 0 or 1 (the exit code, message printed). */
static int finish_outputs(struct outputs *out, const struct jitter_opts *o,
			  const struct aalr_rt_report *rep, const struct jitter_run *runs,
			  unsigned n, const struct jx_verdict *v)
{
	int ret = 0;

	if (out->hist) {
		/* The last aalr run, in cyclictest's format. */
		for (unsigned i = n; i-- > 0;)
			if (strcmp(runs[i].impl, "aalr") == 0) {
				jx_write_histfile(out->hist, &runs[i].wake, runs[i].avg_us);
				break;
			}
		if (aalr_cli_close_out(out->hist) != 0)
			ret = aalr_cli_fail("--histfile %s: cannot write it", o->histfile);
	}
	if (out->json) {
		jx_write_json(out->json, o, rep, runs, n, v);
		if (aalr_cli_close_out(out->json) != 0)
			ret = aalr_cli_fail("--json %s: cannot write it", o->json);
	}
	out->json = out->hist = NULL;
	return ret;
}

static void free_runs(struct jitter_run *runs, unsigned count)
{
	for (unsigned i = 0; i < count; i++) {
		free(runs[i].wake.counts);
		free(runs[i].step.counts);
	}
	free(runs);
}

int main(int argc, char **argv)
{
	struct jitter_opts o;
	struct aalr_rt_report rep = {0};
	struct outputs out;
	struct jitter_run *runs;
	struct jx_verdict v = {0};
	struct jx_servo_env *env = NULL;
	char err[512];
	unsigned n = 0, count;
	FILE *report;
	pid_t load = 0;
	bool go;
	int ret;

	aalr_cli_begin(argv[0]);
	ret = parse(argc, argv, &o, &go);
	if (!go)
		return ret;
	if (o.workload == WORK_SERVO_SIM) {
		/* The config and the overrides are usage: refused before any
		 * output file exists. */
		ret = jx_servo_prepare(&o, &env, err, sizeof(err));
		if (ret == -ENOEXEC)
			return aalr_cli_fail("%s", err);
		if (ret)
			return aalr_cli_usage("%s", err);
	}
	count = o.rounds * runs_per_round(&o);
	runs = calloc(count, sizeof(*runs));
	if (!runs) {
		if (env)
			jx_servo_cleanup(env);
		return aalr_cli_fail("cannot allocate %u runs", count);
	}
	if ((ret = open_outputs(&out, &o)) != 0) {
		if (env)
			jx_servo_cleanup(env);
		free(runs);
		return ret;
	}
	/* stdout is a file of its own then: the report goes beside it. */
	report = out.json == stdout || out.hist == stdout ? stderr : stdout;
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	if (setup_process(&o) < 0 || probe(&o, &rep) < 0) {
		discard_outputs(&out);
		free_runs(runs, count);
		if (env)
			jx_servo_cleanup(env);
		return 1;
	}
	jx_print_context(report, &rep, &o);
	if (o.load != LOAD_NONE) {
		load = jx_load_start(o.load);
		if (load < 0) {
			discard_outputs(&out);
			free_runs(runs, count);
			if (env)
				jx_servo_cleanup(env);
			return aalr_cli_fail("cannot start stress-ng: %s", strerror(-load));
		}
		sleep(1); /* let the load spin up */
	}
	ret = run_rounds(report, &o, runs, &n, &rep, env);
	jx_load_stop(load);
	if (env)
		jx_servo_cleanup(env);
	if (ret < 0) {
		discard_outputs(&out);
		free_runs(runs, count);
		return 1;
	}
	if (o.compare) {
		jx_verify(runs, n, &v);
		jx_print_compare(report, &v, o.verify);
	}
	if (o.workload == WORK_SERVO_SIM)
		jx_print_servo_compare(report, runs, n, o.compare);
	ret = finish_outputs(&out, &o, &rep, runs, n, &v);
	for (unsigned i = 0; i < n && ret == 0; i++)
		if (runs[i].servo.fault)
			ret = aalr_cli_fail("servo-sim round %u: THE CONTROLLER FAULTED: %s (%s); its "
					    "figures are not the rowing loop's", runs[i].round,
					    aalr_abi_fault_name(runs[i].servo.fault),
					    runs[i].servo.fault_reason);
		else if (!strcmp(runs[i].impl, "servo-sim") && !runs[i].servo.valid &&
			 !interrupted)
			ret = aalr_cli_fail("servo-sim round %u: nothing measured", runs[i].round);
	free_runs(runs, count);
	if (ret != 0)
		return ret;
	if (o.verify && !v.pass) {
		(void)aalr_cli_fail("--verify FAIL: %s", v.why);
		return 3;
	}
	return 0;
}

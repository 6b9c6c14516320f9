/* SPDX-License-Identifier: MIT */
/*
 * aalr-jitter: loop timing of the aalr RT task, measured as cyclictest
 * measures it (wake-up lateness against the absolute release, 1 us bins),
 * optionally side by side with cyclictest itself under the same load, in
 * interleaved rounds so that both see the same machine.
 *
 * On a VM the millisecond spikes are the hypervisor taking the vCPU away
 * (steal time); every report says how much steal the measured CPU had.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "jitter.h"

/* Budgets of --verify: this VM's cyclictest-against-itself noise band
 * (1.11x at p99, 1.22x at p99.9 over 3 rounds of 10 s), with margin. */
#define BUDGET_P99 1.25
#define BUDGET_P999 1.40

static const double quantiles[] = {0.5, 0.99, 0.999, 0.9999};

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

static void usage(FILE *out)
{
	fprintf(out,
		"usage: aalr-jitter [options]\n"
		"  -i, --interval-us N   period in us (default 1000)\n"
		"  -D, --duration S      seconds per run (default 10)\n"
		"  -p, --priority P      SCHED_FIFO priority (default 80)\n"
		"  -a, --cpu N           CPU of the RT thread (default: the last one)\n"
		"  -h, --histogram US    histogram range, 1 us bins (default 10000)\n"
		"      --histfile FILE   aalr's histogram in cyclictest's --histfile format\n"
		"      --json FILE       every figure as JSON\n"
		"      --allow-degraded  run without SCHED_FIFO/memlock (reports say so)\n"
		"      --workload W      none | cpu-us:N | servo-sim (step of the RT task)\n"
		"      --compare-cyclictest  run rt-tests' cyclictest with the same settings\n"
		"      --rounds N        interleaved rounds (cyclictest, aalr, ...; default 1)\n"
		"      --load L          none | cpu | mixed: stress-ng on all CPUs meanwhile\n"
		"      --verify          PASS/FAIL on the round medians against cyclictest\n");
}

static int parse_workload(const char *s, struct jitter_opts *o)
{
	if (strcmp(s, "none") == 0) {
		o->workload = WORK_NONE;
		return 0;
	}
	if (strncmp(s, "cpu-us:", 7) == 0 && atoll(s + 7) > 0) {
		o->workload = WORK_CPU;
		o->work_us = atoll(s + 7);
		return 0;
	}
	if (strcmp(s, "servo-sim") == 0) {
		o->workload = WORK_SERVO_SIM;
		return 0;
	}
	return -1;
}

static int parse(int argc, char **argv, struct jitter_opts *o)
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
		{"help", no_argument, NULL, 'H'},
		{NULL, 0, NULL, 0},
	};
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
	int ch;

	*o = (struct jitter_opts){.interval_us = 1000, .duration_s = 10, .priority = 80,
				  .cpu = (int)(ncpu > 0 ? ncpu - 1 : 0), .hist_us = 10000,
				  .rounds = 1};
	while ((ch = getopt_long(argc, argv, "i:D:p:a:h:", lo, NULL)) != -1) {
		switch (ch) {
		case 'i': o->interval_us = atoll(optarg); break;
		case 'D': o->duration_s = atoi(optarg); break;
		case 'p': o->priority = atoi(optarg); break;
		case 'a': o->cpu = atoi(optarg); break;
		case 'h': o->hist_us = (uint32_t)strtoul(optarg, NULL, 10); break;
		case 'F': o->histfile = optarg; break;
		case 'J': o->json = optarg; break;
		case 'G': o->allow_degraded = true; break;
		case 'C': o->compare = true; break;
		case 'R': o->rounds = (unsigned)strtoul(optarg, NULL, 10); break;
		case 'V': o->verify = o->compare = true; break;
		case 'W':
			if (parse_workload(optarg, o) != 0) {
				fprintf(stderr, "aalr-jitter: --workload wants none, cpu-us:N or servo-sim\n");
				return -1;
			}
			break;
		case 'L':
			o->load = !strcmp(optarg, "cpu") ? LOAD_CPU : !strcmp(optarg, "mixed") ? LOAD_MIXED : LOAD_NONE;
			if (o->load == LOAD_NONE && strcmp(optarg, "none")) {
				fprintf(stderr, "aalr-jitter: --load wants none, cpu or mixed\n");
				return -1;
			}
			break;
		case 'H': usage(stdout); exit(0);
		default: usage(stderr); return -1;
		}
	}
	if (optind != argc || o->interval_us < 10 || o->interval_us > 1000000 ||
	    o->duration_s < 1 || o->rounds < 1 || o->hist_us < 1 || o->hist_us > 1000000 ||
	    o->cpu < 0 || o->cpu >= ncpu) {
		fprintf(stderr, "aalr-jitter: bad arguments (interval 10..1000000 us, duration >= 1 s, "
			"rounds >= 1, histogram 1..1000000 us, CPU 0..%ld)\n", ncpu - 1);
		return -1;
	}
	if (o->workload == WORK_CPU && o->work_us >= o->interval_us) {
		fprintf(stderr, "aalr-jitter: --workload cpu-us:%lld does not fit a %lld us period\n",
			(long long)o->work_us, (long long)o->interval_us);
		return -1;
	}
	if (o->workload == WORK_SERVO_SIM) {
		/* The hook: the servo-loop step against the simulator joins here
		 * when the servo loop and aalr-sim land. */
		fprintf(stderr, "aalr-jitter: --workload servo-sim needs the servo loop and the "
			"simulator, which are not built yet\n");
		return -1;
	}
	return 0;
}

/* ---- one run of each ---- */

static int alloc_snap(struct aalr_rt_hist_snap *s, uint32_t bins)
{
	*s = (struct aalr_rt_hist_snap){.bins = bins, .counts = calloc(bins, sizeof(uint64_t))};
	return s->counts ? 0 : -ENOMEM;
}

static int run_aalr(const struct jitter_opts *o, struct jitter_run *run,
		    struct aalr_rt_report *rep)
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
	ret = aalr_rt_task_start(&t, &cfg, o->workload == WORK_CPU ? step_cpu : step_none, &w,
				 rep, err, sizeof(err));
	if (ret < 0) {
		fprintf(stderr, "aalr-jitter: %s\n", err);
		return ret;
	}
	sleep((unsigned)o->duration_s);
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
		fprintf(stderr, "aalr-jitter: %s\n", err);
	return ret;
}

/* Start and stop the task once: what it obtains, before anything runs. */
static int probe(const struct jitter_opts *o, struct aalr_rt_report *rep)
{
	struct jitter_opts quick = *o;
	struct jitter_run run = {0};
	int ret;

	quick.duration_s = 0;
	if (alloc_snap(&run.wake, 1) < 0 || alloc_snap(&run.step, 1) < 0)
		return -ENOMEM;
	ret = run_aalr(&quick, &run, rep);
	free(run.wake.counts);
	free(run.step.counts);
	return ret;
}

/* ---- output ---- */

static double us(int64_t ns)
{
	return (double)ns / 1000.0;
}

static void print_run(const struct jitter_run *r, const struct aalr_rt_report *rep)
{
	const struct aalr_rt_hist_snap *w = &r->wake;

	/* cyclictest's summary line, then ours */
	printf("%-10s round %u  C:%8" PRIu64 "/%-8" PRIu64 " Min:%6.1f Avg:%6.1f p50:%6.1f p99:%6.1f "
	       "p99.9:%7.1f p99.99:%8.1f Max:%8.1f  steal %.0f ms",
	       r->impl, r->round, w->samples, r->expected, us(w->min_ns), r->avg_us,
	       us(aalr_rt_hist_quantile_ns(w, 0.5)), us(aalr_rt_hist_quantile_ns(w, 0.99)),
	       us(aalr_rt_hist_quantile_ns(w, 0.999)), us(aalr_rt_hist_quantile_ns(w, 0.9999)),
	       us(w->max_ns), r->steal_ms);
	if (r->step.samples)
		printf("  step p50/p99/max %.1f/%.1f/%.1f  overruns %" PRIu64 " (skipped %" PRIu64 ")",
		       us(aalr_rt_hist_quantile_ns(&r->step, 0.5)),
		       us(aalr_rt_hist_quantile_ns(&r->step, 0.99)), us(r->step.max_ns),
		       r->overruns, r->skipped);
	if (r->step.samples && rep->degraded)
		printf("  DEGRADED");
	printf("\n");
	fflush(stdout); /* a run line as soon as the run ends, also into a pipe */
}

static void print_context(const struct aalr_rt_report *rep, const struct jitter_opts *o)
{
	static const char *loads[] = {"none", "cpu (stress-ng --cpu 2)",
				      "mixed (stress-ng cpu+vm+hdd+io+switch)"};

	printf("aalr-jitter: %lld us period, FIFO %d on CPU %d, %d s per run, %u round(s), load %s\n",
	       (long long)o->interval_us, o->priority, o->cpu, o->duration_s, o->rounds,
	       loads[o->load]);
	printf("system: kernel %s; preemption %s; isolated [%s]; nohz_full [%s]; governor %s\n",
	       rep->kernel, rep->preemption, rep->isolated, rep->nohz_full, rep->governor);
	printf("obtained: %s %d, CPUs 0x%llx, memory %s, cpu_dma_latency %s%s%s\n",
	       aalr_rt_policy_name(rep->policy), rep->priority, (unsigned long long)rep->cpu_mask,
	       rep->memory_locked ? "locked" : "NOT locked", rep->dma_latency_held ? "0 us" : "not held",
	       rep->degraded ? "; DEGRADED: " : "", rep->degraded ? rep->degraded_reason : "");
	printf("latency = wake - absolute release, us (1 us bins as cyclictest); on a VM the ms tail is "
	       "steal, shown per run\n\n");
	fflush(stdout);
}

static void json_run(FILE *f, const struct jitter_run *r, bool last)
{
	const struct aalr_rt_hist_snap *w = &r->wake;

	fprintf(f, "    {\"impl\": \"%s\", \"round\": %u, \"samples\": %" PRIu64 ", \"expected\": %" PRIu64
		", \"min_us\": %.3f, \"avg_us\": %.3f", r->impl, r->round, w->samples, r->expected,
		us(w->min_ns), r->avg_us);
	for (size_t i = 0; i < sizeof(quantiles) / sizeof(quantiles[0]); i++)
		fprintf(f, ", \"p%g_us\": %.3f", quantiles[i] * 100,
			us(aalr_rt_hist_quantile_ns(w, quantiles[i])));
	fprintf(f, ", \"max_us\": %.3f, \"overflow\": %" PRIu64 ", \"steal_ms\": %.1f", us(w->max_ns),
		w->overflow, r->steal_ms);
	if (r->step.samples)
		fprintf(f, ", \"step_p50_us\": %.3f, \"step_p99_us\": %.3f, \"step_max_us\": %.3f, "
			"\"overruns\": %" PRIu64 ", \"skipped\": %" PRIu64,
			us(aalr_rt_hist_quantile_ns(&r->step, 0.5)),
			us(aalr_rt_hist_quantile_ns(&r->step, 0.99)), us(r->step.max_ns), r->overruns,
			r->skipped);
	fprintf(f, "}%s\n", last ? "" : ",");
}

static void json_string(FILE *f, const char *key, const char *v, bool comma)
{
	fprintf(f, "  \"%s\": \"", key);
	for (; *v; v++)
		fprintf(f, (*v == '"' || *v == '\\') ? "\\%c" : "%c", *v);
	fprintf(f, "\"%s\n", comma ? "," : "");
}

static int write_json(const char *path, const struct jitter_opts *o, const struct aalr_rt_report *rep,
		      const struct jitter_run *runs, unsigned n, const char *verdict)
{
	FILE *f = fopen(path, "w");

	if (!f)
		return -errno;
	fprintf(f, "{\n  \"interval_us\": %lld, \"duration_s\": %d, \"priority\": %d, \"cpu\": %d, "
		"\"rounds\": %u,\n", (long long)o->interval_us, o->duration_s, o->priority, o->cpu, o->rounds);
	json_string(f, "kernel", rep->kernel, true);
	json_string(f, "preemption", rep->preemption, true);
	json_string(f, "isolated", rep->isolated, true);
	json_string(f, "governor", rep->governor, true);
	json_string(f, "policy", aalr_rt_policy_name(rep->policy), true);
	fprintf(f, "  \"memory_locked\": %s, \"degraded\": %s,\n", rep->memory_locked ? "true" : "false",
		rep->degraded ? "true" : "false");
	json_string(f, "degraded_reason", rep->degraded_reason, true);
	if (verdict)
		json_string(f, "verdict", verdict, true);
	fprintf(f, "  \"runs\": [\n");
	for (unsigned i = 0; i < n; i++)
		json_run(f, &runs[i], i + 1 == n);
	fprintf(f, "  ]\n}\n");
	return fclose(f) == 0 ? 0 : -errno;
}

/* ---- verification on the round medians ---- */

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

static double median_q(const struct jitter_run *runs, unsigned n, const char *impl, double q)
{
	double v[64];
	unsigned k = 0;

	for (unsigned i = 0; i < n && k < 64; i++)
		if (strcmp(runs[i].impl, impl) == 0)
			v[k++] = us(aalr_rt_hist_quantile_ns(&runs[i].wake, q));
	qsort(v, k, sizeof(v[0]), cmp_double);
	return k == 0 ? NAN : k % 2 ? v[k / 2] : (v[k / 2 - 1] + v[k / 2]) / 2;
}

/* Side by side on the round medians; with @judge, PASS or FAIL too. */
static const char *compare(const struct jitter_run *runs, unsigned n, bool judge)
{
	double a99 = median_q(runs, n, "aalr", 0.99), c99 = median_q(runs, n, "cyclictest", 0.99);
	double a999 = median_q(runs, n, "aalr", 0.999), c999 = median_q(runs, n, "cyclictest", 0.999);
	unsigned unexplained = 0;
	uint64_t overruns = 0;
	double steal = 0;
	bool pass;

	for (unsigned i = 0; i < n; i++) {
		if (strcmp(runs[i].impl, "aalr") != 0)
			continue;
		overruns += runs[i].overruns;
		steal += runs[i].steal_ms;
		/* An overrun needs a wake-up a period late: with no steal at
		 * all in that run, it is ours. */
		if (runs[i].overruns && runs[i].steal_ms <= 0)
			unexplained++;
	}
	pass = a99 <= BUDGET_P99 * c99 && a999 <= BUDGET_P999 * c999 && unexplained == 0;
	printf("\nmedians over the rounds    aalr     cyclictest   ratio   budget (--verify)\n");
	printf("  p99 wake latency (us)  %8.1f   %8.1f   %6.2f   %5.2f\n", a99, c99, a99 / c99, BUDGET_P99);
	printf("  p99.9 wake latency (us)%8.1f   %8.1f   %6.2f   %5.2f\n", a999, c999, a999 / c999,
	       BUDGET_P999);
	printf("  aalr overruns %" PRIu64 " with %.0f ms steal on the CPU; runs with overruns and no "
	       "steal: %u\n", overruns, steal, unexplained);
	if (!judge)
		return NULL;
	printf("%s\n", pass ? "PASS" : "FAIL");
	return pass ? "PASS" : "FAIL";
}

/* ---- main ---- */

static volatile sig_atomic_t interrupted;

static void on_signal(int sig)
{
	(void)sig;
	interrupted = 1;
}

int main(int argc, char **argv)
{
	struct jitter_opts o;
	struct aalr_rt_report rep = {0};
	struct jitter_run *runs;
	const char *verdict = NULL;
	unsigned n = 0, per_round;
	pid_t load = 0;
	int ret = 0;

	if (parse(argc, argv, &o) != 0)
		return 2;
	per_round = o.compare ? 2 : 1;
	runs = calloc(o.rounds * per_round, sizeof(*runs));
	if (!runs)
		return 1;
	signal(SIGINT, on_signal);
	signal(SIGTERM, on_signal);
	if (setup_process(&o) < 0 || probe(&o, &rep) < 0)
		return 1;
	print_context(&rep, &o);
	if (o.load != LOAD_NONE) {
		load = jx_load_start(o.load);
		if (load < 0) {
			fprintf(stderr, "aalr-jitter: cannot start stress-ng: %s\n", strerror(-load));
			return 1;
		}
		sleep(1); /* let the load spin up */
	}
	for (unsigned r = 0; r < o.rounds && !interrupted && ret == 0; r++) {
		for (unsigned k = 0; k < per_round && ret == 0; k++) {
			struct jitter_run *run = &runs[n];
			bool ct = o.compare && k == 0;

			*run = (struct jitter_run){.impl = ct ? "cyclictest" : "aalr", .round = r + 1,
						   .expected = (uint64_t)o.duration_s * 1000000 /
							       (uint64_t)o.interval_us};
			if (alloc_snap(&run->wake, o.hist_us) < 0 || alloc_snap(&run->step, o.hist_us) < 0) {
				ret = -ENOMEM;
				break;
			}
			ret = ct ? jx_cyclictest(&o, run) : run_aalr(&o, run, &rep);
			if (ret < 0)
				break;
			n++;
			print_run(run, &rep);
		}
	}
	jx_load_stop(load);
	if (ret == 0 && o.compare)
		verdict = compare(runs, n, o.verify);
	if (ret == 0 && o.histfile) {
		/* The last aalr run, in cyclictest's format. */
		for (unsigned i = n; i-- > 0;)
			if (strcmp(runs[i].impl, "aalr") == 0) {
				ret = jx_write_histfile(o.histfile, &runs[i].wake, runs[i].avg_us);
				break;
			}
	}
	if (ret == 0 && o.json)
		ret = write_json(o.json, &o, &rep, runs, n, verdict);
	for (unsigned i = 0; i < o.rounds * per_round; i++) {
		free(runs[i].wake.counts);
		free(runs[i].step.counts);
	}
	free(runs);
	if (ret < 0)
		return 1;
	return verdict && strcmp(verdict, "FAIL") == 0 ? 3 : 0;
}

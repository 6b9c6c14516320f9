/* SPDX-License-Identifier: MIT */
/* aalr-jitter's report: cyclictest-like run lines, the context, the medians
 * and the verdict, and the JSON object. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "aalr_cli.h"
#include "jitter.h"

static const double quantiles[] = {0.5, 0.99, 0.999, 0.9999};

static double us(int64_t ns)
{
	return (double)ns / 1000.0;
}

/* A duration in seconds as text: "10", "2.5". */
const char *jx_seconds(int64_t ms, char *buf, size_t len)
{
	size_t n = (size_t)snprintf(buf, len, "%lld.%03lld", (long long)(ms / 1000),
				    (long long)(ms % 1000));

	n = n < len ? n : len - 1;
	while (n > 0 && buf[n - 1] == '0')
		buf[--n] = '\0';
	if (n > 0 && buf[n - 1] == '.')
		buf[--n] = '\0';
	return buf;
}

void jx_print_run(FILE *out, const struct jitter_run *r, const struct aalr_rt_report *rep)
{
	const struct aalr_rt_hist_snap *w = &r->wake;

	aalr_cli_progress_end();
	/* cyclictest's summary line, then ours */
	fprintf(out, "%-10s round %u  C:%8" PRIu64 "/%-8" PRIu64 " Min:%6.1f Avg:%6.1f p50:%6.1f "
		"p99:%6.1f p99.9:%7.1f p99.99:%8.1f Max:%8.1f  steal %.0f ms",
		r->impl, r->round, w->samples, r->expected, us(w->min_ns), r->avg_us,
		us(aalr_rt_hist_quantile_ns(w, 0.5)), us(aalr_rt_hist_quantile_ns(w, 0.99)),
		us(aalr_rt_hist_quantile_ns(w, 0.999)), us(aalr_rt_hist_quantile_ns(w, 0.9999)),
		us(w->max_ns), r->steal_ms);
	if (r->step.samples)
		fprintf(out, "  step p50/p99/max %.1f/%.1f/%.1f  overruns %" PRIu64
			" (skipped %" PRIu64 ")",
			us(aalr_rt_hist_quantile_ns(&r->step, 0.5)),
			us(aalr_rt_hist_quantile_ns(&r->step, 0.99)), us(r->step.max_ns),
			r->overruns, r->skipped);
	if (r->step.samples && rep->degraded)
		fprintf(out, "  DEGRADED");
	fprintf(out, "\n");
	fflush(out); /* a run line as soon as the run ends, also into a pipe */
}

void jx_print_context(FILE *out, const struct aalr_rt_report *rep, const struct jitter_opts *o)
{
	static const char *loads[] = {"none", "cpu (stress-ng --cpu 2)",
				      "mixed (stress-ng cpu+vm+hdd+io+switch)"};
	char d[32];

	fprintf(out, "aalr-jitter: %lld us period, FIFO %d on CPU %d, %s s per run, %u round(s), "
		"load %s\n", (long long)o->interval_us, o->priority, o->cpu,
		jx_seconds(o->duration_ms, d, sizeof(d)), o->rounds, loads[o->load]);
	fprintf(out, "system: kernel %s; preemption %s; isolated [%s]; nohz_full [%s]; governor %s\n",
		rep->kernel, rep->preemption, rep->isolated, rep->nohz_full, rep->governor);
	fprintf(out, "obtained: %s %d, CPUs 0x%llx, memory %s, cpu_dma_latency %s%s%s\n",
		aalr_rt_policy_name(rep->policy), rep->priority, (unsigned long long)rep->cpu_mask,
		rep->memory_locked ? "locked" : "NOT locked",
		rep->dma_latency_held ? "0 us" : "not held", rep->degraded ? "; DEGRADED: " : "",
		rep->degraded ? rep->degraded_reason : "");
	/* /proc/stat counts steal in whole ticks (10 ms at USER_HZ 100): a
	 * spike of 2 ms can be steal and still show 0. */
	fprintf(out, "latency = wake - absolute release, us (1 us bins as cyclictest); steal = the "
		"hypervisor's time on the CPU, in 10 ms ticks (0 does not rule it out)\n\n");
	fflush(out);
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
	if (strcmp(r->impl, "servo-sim") == 0)
		jx_json_servo(f, r);
	fprintf(f, "}%s\n", last ? "" : ",");
}

static void json_string(FILE *f, const char *key, const char *v, bool comma)
{
	fprintf(f, "  \"%s\": \"", key);
	for (; *v; v++)
		fprintf(f, (*v == '"' || *v == '\\') ? "\\%c" : "%c", *v);
	fprintf(f, "\"%s\n", comma ? "," : "");
}

void jx_write_json(FILE *f, const struct jitter_opts *o, const struct aalr_rt_report *rep,
		       const struct jitter_run *runs, unsigned n, const struct jx_verdict *v)
{
	char d[32];

	fprintf(f, "{\n  \"interval_us\": %lld, \"duration_s\": %s, \"priority\": %d, \"cpu\": %d, "
		"\"rounds\": %u,\n", (long long)o->interval_us, jx_seconds(o->duration_ms, d, sizeof(d)),
		o->priority, o->cpu, o->rounds);
	json_string(f, "kernel", rep->kernel, true);
	json_string(f, "preemption", rep->preemption, true);
	json_string(f, "isolated", rep->isolated, true);
	json_string(f, "governor", rep->governor, true);
	json_string(f, "policy", aalr_rt_policy_name(rep->policy), true);
	fprintf(f, "  \"memory_locked\": %s, \"degraded\": %s,\n", rep->memory_locked ? "true" : "false",
		rep->degraded ? "true" : "false");
	json_string(f, "degraded_reason", rep->degraded_reason, true);
	if (o->workload == WORK_SERVO_SIM) {
		json_string(f, "workload", "servo-sim", true);
		json_string(f, "config", o->config, true);
		json_string(f, "private_dir", o->servo_dir, true);
		json_string(f, "shm", o->servo_shm, true);
		json_string(f, "truth_shm", o->servo_truth, true);
	}
	if (o->verify) {
		json_string(f, "verdict", v->pass ? "PASS" : "FAIL", true);
		json_string(f, "verdict_failed", v->why, true);
	}
	fprintf(f, "  \"runs\": [\n");
	for (unsigned i = 0; i < n; i++)
		json_run(f, &runs[i], i + 1 == n);
	fprintf(f, "  ]\n}\n");
}

/* ---- verification on the round medians ---- */

/* Side by side on the round medians; with --verify, PASS or FAIL too, and
 * which limit failed with the measured figure. */
void jx_print_compare(FILE *out, const struct jx_verdict *v, bool judge)
{
	fprintf(out, "\nmedians over the rounds    aalr     cyclictest   ratio   budget (--verify)\n");
	fprintf(out, "  p99 wake latency (us)  %8.1f   %8.1f   %6.2f   %5.2f\n", v->a99_us,
		v->c99_us, v->a99_us / v->c99_us, JX_BUDGET_P99);
	fprintf(out, "  p99.9 wake latency (us)%8.1f   %8.1f   %6.2f   %5.2f\n", v->a999_us,
		v->c999_us, v->a999_us / v->c999_us, JX_BUDGET_P999);
	fprintf(out, "  aalr overruns %" PRIu64 " with %.0f ms steal on the CPU; runs with overruns "
		"and no steal: %u\n", v->overruns, v->steal_ms, v->unexplained);
	if (judge && v->pass)
		fprintf(out, "PASS\n");
	else if (judge)
		fprintf(out, "FAIL: %s\n", v->why);
	fflush(out);
}

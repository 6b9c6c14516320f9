/* SPDX-License-Identifier: MIT */
/* aalr-jitter --verify: aalr against cyclictest on the round medians. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "jitter.h"

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return x < y ? -1 : x > y;
}

double jx_median_q_us(const struct jitter_run *runs, unsigned n, const char *impl, double q)
{
	double v[64];
	unsigned k = 0;

	for (unsigned i = 0; i < n && k < 64; i++)
		if (strcmp(runs[i].impl, impl) == 0)
			v[k++] = (double)aalr_rt_hist_quantile_ns(&runs[i].wake, q) / 1000.0;
	qsort(v, k, sizeof(v[0]), cmp_double);
	return k == 0 ? NAN : k % 2 ? v[k / 2] : (v[k / 2 - 1] + v[k / 2]) / 2;
}

static void add_why(struct jx_verdict *v, const char *one)
{
	size_t used = strlen(v->why);

	snprintf(v->why + used, sizeof(v->why) - used, "%s%s", used ? "; " : "", one);
}

static void judge_ratio(struct jx_verdict *v, const char *what, double a, double c, double budget)
{
	char one[160];

	if (a <= budget * c)
		return;
	snprintf(one, sizeof(one), "%s: aalr %.1f us > %.2f x cyclictest's %.1f us (ratio %.2f)",
		 what, a, budget, c, a / c);
	add_why(v, one);
}

void jx_verify(const struct jitter_run *runs, unsigned n, struct jx_verdict *v)
{
	*v = (struct jx_verdict){
		.a99_us = jx_median_q_us(runs, n, "aalr", 0.99),
		.c99_us = jx_median_q_us(runs, n, "cyclictest", 0.99),
		.a999_us = jx_median_q_us(runs, n, "aalr", 0.999),
		.c999_us = jx_median_q_us(runs, n, "cyclictest", 0.999),
	};
	for (unsigned i = 0; i < n; i++) {
		if (strcmp(runs[i].impl, "aalr") != 0)
			continue;
		v->overruns += runs[i].overruns;
		v->steal_ms += runs[i].steal_ms;
		/* An overrun needs a wake-up a period late: with no steal at
		 * all in that run, it is ours. */
		if (runs[i].overruns && runs[i].steal_ms <= 0)
			v->unexplained++;
	}
	judge_ratio(v, "p99", v->a99_us, v->c99_us, JX_BUDGET_P99);
	judge_ratio(v, "p99.9", v->a999_us, v->c999_us, JX_BUDGET_P999);
	if (v->unexplained != 0) {
		char one[96];

		snprintf(one, sizeof(one), "%u aalr run(s) with overruns and no steal (limit 0)",
			 v->unexplained);
		add_why(v, one);
	}
	v->pass = v->why[0] == '\0';
}

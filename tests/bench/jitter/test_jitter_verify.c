/* SPDX-License-Identifier: MIT */
/* aalr-jitter --verify: the verdict on the round medians, and a FAIL that
 * says which limit failed with the measured figure and the limit. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "jitter.h"

#define BINS 2000

/* Runs whose histograms have the given p99 and p99.9 (us), 1000 samples. */
struct fixture {
	struct jitter_run runs[8];
	uint64_t counts[8][BINS];
	unsigned n;
};

static void add(struct fixture *f, const char *impl, unsigned p99_us, unsigned p999_us,
		uint64_t overruns, double steal_ms)
{
	struct jitter_run *r = &f->runs[f->n];
	uint64_t *c = f->counts[f->n];

	memset(c, 0, sizeof(f->counts[0]));
	c[1] = 980;
	c[p99_us] += 15;  /* the 990th sample is here */
	c[p999_us] += 5;  /* and the 999th */
	*r = (struct jitter_run){.impl = impl, .round = f->n / 2 + 1, .overruns = overruns,
				 .steal_ms = steal_ms,
				 .wake = {.bins = BINS, .counts = c, .samples = 1000,
					  .min_ns = 1000, .max_ns = p999_us * 1000}};
	f->n++;
}

static void within_both_budgets_and_no_unexplained_overrun_is_a_pass(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 12, 100, 0, 0);
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 12, 100, 3, 20); /* overruns, but the CPU was stolen */
	jx_verify(f.runs, f.n, &v);
	assert_true(v.pass);
	assert_string_equal(v.why, "");
	assert_true(v.a99_us == 12 && v.c99_us == 10 && v.a999_us == 100 && v.c999_us == 80);
	assert_int_equal(v.overruns, 3);
	assert_int_equal(v.unexplained, 0);
}

static void a_p99_over_budget_fails_naming_the_limit_and_the_figures(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 13, 100, 0, 0);
	jx_verify(f.runs, f.n, &v);
	assert_false(v.pass);
	assert_string_equal(v.why, "p99: aalr 13.0 us > 1.25 x cyclictest's 10.0 us (ratio 1.30)");
}

static void every_failed_limit_is_listed(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 20, 200, 2, 0);
	jx_verify(f.runs, f.n, &v);
	assert_false(v.pass);
	assert_string_equal(v.why,
			    "p99: aalr 20.0 us > 1.25 x cyclictest's 10.0 us (ratio 2.00); "
			    "p99.9: aalr 200.0 us > 1.40 x cyclictest's 80.0 us (ratio 2.50); "
			    "1 aalr run(s) with overruns and no steal (limit 0)");
}

static void an_overrun_in_a_run_without_steal_fails(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 10, 80, 1, 0);
	jx_verify(f.runs, f.n, &v);
	assert_false(v.pass);
	assert_string_equal(v.why, "1 aalr run(s) with overruns and no steal (limit 0)");
}

static void the_medians_of_the_rounds_are_judged_not_the_worst_round(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 11, 90, 0, 0);
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 40, 900, 0, 0); /* one bad round of three */
	add(&f, "cyclictest", 10, 80, 0, 0);
	add(&f, "aalr", 12, 100, 0, 0);
	jx_verify(f.runs, f.n, &v);
	assert_true(v.pass);
	assert_true(v.a99_us == 12 && v.a999_us == 100);
}

static void without_cyclictest_runs_the_verdict_is_a_fail_not_a_pass(void **state)
{
	static struct fixture f;
	struct jx_verdict v;

	(void)state;
	f.n = 0;
	add(&f, "aalr", 10, 80, 0, 0);
	jx_verify(f.runs, f.n, &v);
	assert_false(v.pass);
	assert_non_null(strstr(v.why, "p99: aalr 10.0 us > 1.25 x cyclictest's nan us"));
	jx_verify(f.runs, 0, &v);
	assert_false(v.pass);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(within_both_budgets_and_no_unexplained_overrun_is_a_pass),
		cmocka_unit_test(a_p99_over_budget_fails_naming_the_limit_and_the_figures),
		cmocka_unit_test(every_failed_limit_is_listed),
		cmocka_unit_test(an_overrun_in_a_run_without_steal_fails),
		cmocka_unit_test(the_medians_of_the_rounds_are_judged_not_the_worst_round),
		cmocka_unit_test(without_cyclictest_runs_the_verdict_is_a_fail_not_a_pass),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* Histogram binning and the quantile math both sides of aalr-jitter use. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "rt_internal.h"

static void samples_land_in_truncated_microsecond_bins(void **state)
{
	struct rt_hist h;
	uint64_t counts[10];
	struct aalr_rt_hist_snap snap = {.bins = 10, .counts = counts};

	(void)state;
	assert_int_equal(aalr_rt__hist_init(&h, 10), 0);
	aalr_rt__hist_record(&h, 0);
	aalr_rt__hist_record(&h, 999);
	aalr_rt__hist_record(&h, 1000);
	aalr_rt__hist_record(&h, 9999);
	aalr_rt__hist_record(&h, 10000);  /* overflow */
	aalr_rt__hist_record(&h, 6000000); /* overflow */
	aalr_rt__hist_record(&h, -5);     /* early: bin 0, exact in min */
	assert_int_equal(aalr_rt__hist_snapshot(&h, &snap), 0);
	assert_int_equal(counts[0], 3);
	assert_int_equal(counts[1], 1);
	assert_int_equal(counts[9], 1);
	assert_int_equal(snap.overflow, 2);
	assert_int_equal(snap.samples, 7);
	assert_int_equal(snap.min_ns, -5);
	assert_int_equal(snap.max_ns, 6000000);
	assert_int_equal(snap.sum_ns, 0 + 999 + 1000 + 9999 + 10000 + 6000000 - 5);
	aalr_rt__hist_free(&h);
}

static void a_smaller_snapshot_folds_the_rest_into_overflow(void **state)
{
	struct rt_hist h;
	uint64_t counts[4];
	struct aalr_rt_hist_snap snap = {.bins = 4, .counts = counts};

	(void)state;
	assert_int_equal(aalr_rt__hist_init(&h, 100), 0);
	for (int us = 0; us < 10; us++)
		aalr_rt__hist_record(&h, us * 1000 + 500);
	assert_int_equal(aalr_rt__hist_snapshot(&h, &snap), 0);
	assert_int_equal(snap.samples, 10);
	assert_int_equal(snap.overflow, 6);
	assert_int_equal(counts[3], 1);
	snap.counts = NULL;
	assert_int_equal(aalr_rt__hist_snapshot(&h, &snap), -EINVAL);
	aalr_rt__hist_free(&h);
	assert_int_equal(aalr_rt__hist_init(&h, 0), -EINVAL);
}

static void quantiles_follow_the_cumulative_count(void **state)
{
	uint64_t counts[10] = {0};
	struct aalr_rt_hist_snap snap = {
		.bins = 10, .counts = counts, .overflow = 1, .samples = 100,
		.min_ns = 5100, .max_ns = 20400, .sum_ns = 0,
	};

	(void)state;
	counts[5] = 90;
	counts[7] = 9;
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.5), 5000);
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.90), 5000);
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.901), 7000);
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.99), 7000);
	/* The 100th sample is in the overflow: report the exact max. */
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.999), 20400);
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 1.0), 20400);
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.0), 5100);
	snap.samples = 0;
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.5), 0);
}

static void quantile_never_exceeds_the_maximum(void **state)
{
	uint64_t counts[10] = {0};
	struct aalr_rt_hist_snap snap = {
		.bins = 10, .counts = counts, .samples = 1, .min_ns = 3999, .max_ns = 3999,
	};

	(void)state;
	counts[3] = 1;
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.99), 3000);
	snap.max_ns = 2500; /* inconsistent input: still capped */
	assert_int_equal(aalr_rt_hist_quantile_ns(&snap, 0.99), 2500);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(samples_land_in_truncated_microsecond_bins),
		cmocka_unit_test(a_smaller_snapshot_folds_the_rest_into_overflow),
		cmocka_unit_test(quantiles_follow_the_cumulative_count),
		cmocka_unit_test(quantile_never_exceeds_the_maximum),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

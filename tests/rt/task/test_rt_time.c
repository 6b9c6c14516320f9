/* SPDX-License-Identifier: MIT */
/* Deadline arithmetic: timespec normalisation, overrun skip, no drift. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "rt_internal.h"

static void ns_to_timespec_normalises_every_sign(void **state)
{
	struct timespec ts;

	(void)state;
	ts = aalr_rt__ts_from_ns(0);
	assert_int_equal(ts.tv_sec, 0);
	assert_int_equal(ts.tv_nsec, 0);
	ts = aalr_rt__ts_from_ns(999999999);
	assert_int_equal(ts.tv_sec, 0);
	assert_int_equal(ts.tv_nsec, 999999999);
	ts = aalr_rt__ts_from_ns(1000000000);
	assert_int_equal(ts.tv_sec, 1);
	assert_int_equal(ts.tv_nsec, 0);
	ts = aalr_rt__ts_from_ns(-1);
	assert_int_equal(ts.tv_sec, -1);
	assert_int_equal(ts.tv_nsec, 999999999);
	ts = aalr_rt__ts_from_ns(-1000000000);
	assert_int_equal(ts.tv_sec, -1);
	assert_int_equal(ts.tv_nsec, 0);
	ts = aalr_rt__ts_from_ns(5000000000123ll);
	assert_int_equal(ts.tv_sec, 5000);
	assert_int_equal(ts.tv_nsec, 123);
	for (int64_t ns = -3000000001ll; ns < 3000000001ll; ns += 999999937ll) {
		ts = aalr_rt__ts_from_ns(ns);
		assert_true(ts.tv_nsec >= 0 && ts.tv_nsec < 1000000000);
		assert_int_equal(aalr_rt__ns_from_ts(&ts), ns);
	}
}

static void step_in_time_skips_nothing(void **state)
{
	struct rt_sched s;

	(void)state;
	aalr_rt__sched_init(&s, 1000, 1000);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 2000);
	assert_int_equal(aalr_rt__sched_advance(&s, 2500), 0);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 3000);
	/* Ending exactly at the next release is not an overrun. */
	assert_int_equal(aalr_rt__sched_advance(&s, 4000), 0);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 4000);
}

static void overrun_skips_the_missed_releases_at_once(void **state)
{
	struct rt_sched s;

	(void)state;
	aalr_rt__sched_init(&s, 0, 1000);
	/* Release 1000, step ends at 2500: release 2000 is gone. */
	assert_int_equal(aalr_rt__sched_advance(&s, 2500), 1);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 3000);
	/* Release 3000, ends at 6500: 4000, 5000, 6000 are gone. */
	assert_int_equal(aalr_rt__sched_advance(&s, 6500), 3);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 7000);
	/* Ending 1 ns after a release loses that release. */
	assert_int_equal(aalr_rt__sched_advance(&s, 8001), 1);
	assert_int_equal(aalr_rt__sched_next_ns(&s), 9000);
	assert_int_equal(s.k, 9);
}

/* A fake clock: each cycle wakes 0..300 us late and steps 0..200 us, with
 * an overrun now and then; a million periods later the releases are still
 * exactly on the grid start + k * period. */
static void a_million_periods_do_not_drift(void **state)
{
	const int64_t start = 123456789, period = 333333; /* ns, not a round number */
	struct rt_sched s;
	uint64_t cycles = 0, skipped = 0, overruns = 0;
	int64_t prev_release = 0;
	unsigned seed = 42;

	(void)state;
	aalr_rt__sched_init(&s, start, period);
	while (cycles < 1000000) {
		int64_t release = aalr_rt__sched_next_ns(&s);
		int64_t wake = release + rand_r(&seed) % 300000;
		int64_t end = wake + rand_r(&seed) % 200000;
		uint64_t k = s.k, n;

		if (cycles % 50000 == 49999)
			end += 5 * period; /* an overrun: skip, never burst */
		assert_int_equal(release, start + (int64_t)k * period);
		assert_true(release > prev_release);
		prev_release = release;
		n = aalr_rt__sched_advance(&s, end);
		overruns += n > 0;
		skipped += n;
		cycles++;
		assert_true(aalr_rt__sched_next_ns(&s) >= end);
		assert_true(aalr_rt__sched_next_ns(&s) - end <= period);
	}
	assert_int_equal(overruns >= 20, 1);
	/* Every release is either run or skipped: none lost, none invented. */
	assert_int_equal(s.k, 1 + cycles + skipped);
	assert_int_equal(aalr_rt__sched_next_ns(&s), start + (int64_t)(1 + cycles + skipped) * period);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(ns_to_timespec_normalises_every_sign),
		cmocka_unit_test(step_in_time_skips_nothing),
		cmocka_unit_test(overrun_skips_the_missed_releases_at_once),
		cmocka_unit_test(a_million_periods_do_not_drift),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

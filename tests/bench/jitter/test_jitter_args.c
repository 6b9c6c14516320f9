/* SPDX-License-Identifier: MIT */
/* aalr-jitter's command-line words: cyclictest's durations (honoured to the
 * millisecond, never cut to whole seconds), the workload, the load. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "jitter.h"

static char err[256];

static int64_t duration(const char *text)
{
	int64_t ms = -7;

	assert_int_equal(jx_parse_duration_ms("-D", text, &ms, err, sizeof(err)), 0);
	return ms;
}

static void a_duration_is_seconds_by_default_and_takes_cyclictests_suffixes(void **state)
{
	(void)state;
	assert_int_equal(duration("10"), 10000);
	assert_int_equal(duration("10s"), 10000);
	assert_int_equal(duration("1m"), 60000);
	assert_int_equal(duration("2M"), 120000);
	assert_int_equal(duration("1h"), 3600000);
	assert_int_equal(duration("1d"), 86400000);
	assert_int_equal(duration("7d"), 7 * 86400000LL);
	assert_int_equal(duration("1"), 1000);
}

static void a_fraction_is_honoured_to_the_millisecond_not_cut(void **state)
{
	(void)state;
	/* atoi() made 2 s of this. */
	assert_int_equal(duration("2.5"), 2500);
	assert_int_equal(duration("1.5m"), 90000);
	assert_int_equal(duration("1.001"), 1001);
	assert_int_equal(duration("0.5h"), 1800000);
}

static void a_fraction_of_a_millisecond_is_refused_not_rounded(void **state)
{
	int64_t ms = -7;

	(void)state;
	assert_int_equal(jx_parse_duration_ms("-D", "1.0005", &ms, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "-D 1.0005: want whole milliseconds (the run is timed to 1 ms)");
	assert_int_equal(ms, -7);
}

static void absurd_and_tiny_durations_are_refused_with_the_range(void **state)
{
	static const char *const bad[] = {"1e12", "8d", "0", "0.5", "-5", "999999999999999999d"};
	int64_t ms = -7;

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		assert_int_equal(jx_parse_duration_ms("--duration", bad[i], &ms, err, sizeof(err)),
				 -ERANGE);
		assert_non_null(strstr(err, "want a duration in [1 s, 7 d]"));
		assert_int_equal(strncmp(err, "--duration ", 11), 0);
	}
	assert_int_equal(ms, -7);
}

static void non_numbers_and_non_finite_durations_are_refused(void **state)
{
	static const char *const bad[] = {"nan", "inf", "-inf", "infd", "nans", "", "s", "5x",
					  "5ss", "5ms", " 5", "5 ", "1e", "0x"};
	int64_t ms = -7;

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		int ret = jx_parse_duration_ms("-D", bad[i], &ms, err, sizeof(err));

		assert_true(ret == -EINVAL || ret == -ERANGE);
		assert_int_equal(strncmp(err, "-D ", 3), 0);
	}
	assert_int_equal(ms, -7);
	assert_int_equal(jx_parse_duration_ms("-D", NULL, &ms, err, sizeof(err)), -EINVAL);
}

static void a_workload_is_none_cpu_us_or_servo_sim(void **state)
{
	struct jitter_opts o = {0};

	(void)state;
	assert_int_equal(jx_parse_workload("cpu-us:250", &o, err, sizeof(err)), 0);
	assert_int_equal(o.workload, WORK_CPU);
	assert_int_equal(o.work_us, 250);
	assert_int_equal(jx_parse_workload("none", &o, err, sizeof(err)), 0);
	assert_int_equal(o.workload, WORK_NONE);
	assert_int_equal(jx_parse_workload("servo-sim", &o, err, sizeof(err)), 0);
	assert_int_equal(o.workload, WORK_SERVO_SIM);
}

static void a_bad_workload_changes_nothing_and_says_what_it_wants(void **state)
{
	static const char *const bad[] = {"cpu-us:0", "cpu-us:-3", "cpu-us:nan", "cpu-us:1e3",
					  "cpu-us:", "cpu-us:12x", "cpu-us:1000000", "cpu", "",
					  "NONE"};
	struct jitter_opts o = {.workload = WORK_CPU, .work_us = 42};

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		assert_int_equal(jx_parse_workload(bad[i], &o, err, sizeof(err)), -EINVAL);
		assert_int_equal(strncmp(err, "--workload ", 11), 0);
		assert_non_null(strstr(err, "want none, cpu-us:N"));
	}
	assert_int_equal(o.workload, WORK_CPU);
	assert_int_equal(o.work_us, 42);
}

static void a_load_is_none_cpu_or_mixed(void **state)
{
	struct jitter_opts o = {0};

	(void)state;
	assert_int_equal(jx_parse_load("mixed", &o, err, sizeof(err)), 0);
	assert_int_equal(o.load, LOAD_MIXED);
	assert_int_equal(jx_parse_load("cpu", &o, err, sizeof(err)), 0);
	assert_int_equal(o.load, LOAD_CPU);
	assert_int_equal(jx_parse_load("bogus", &o, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "--load bogus: want none, cpu or mixed");
	assert_int_equal(o.load, LOAD_CPU);
	assert_int_equal(jx_parse_load("none", &o, err, sizeof(err)), 0);
	assert_int_equal(o.load, LOAD_NONE);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(a_duration_is_seconds_by_default_and_takes_cyclictests_suffixes),
		cmocka_unit_test(a_fraction_is_honoured_to_the_millisecond_not_cut),
		cmocka_unit_test(a_fraction_of_a_millisecond_is_refused_not_rounded),
		cmocka_unit_test(absurd_and_tiny_durations_are_refused_with_the_range),
		cmocka_unit_test(non_numbers_and_non_finite_durations_are_refused),
		cmocka_unit_test(a_workload_is_none_cpu_us_or_servo_sim),
		cmocka_unit_test(a_bad_workload_changes_nothing_and_says_what_it_wants),
		cmocka_unit_test(a_load_is_none_cpu_or_mixed),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

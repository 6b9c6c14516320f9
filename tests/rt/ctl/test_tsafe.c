/* SPDX-License-Identifier: MIT */
/* Every heater safety check at its boundary with a simulated clock: just
 * under, no fault; just over, the heater off at that step, latched, with
 * the check and its setting named; reset refused while the cause persists. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tsafe.h"

#define S 1000000000ll
#define MS 1000000ll

static const struct tsafe_config cfg = {
	.min_c = 0, .max_c = 60, .stale_ns = 2 * S, .gain_c = 2, .gain_duty = 0.9,
	.gain_window_ns = 20 * S, .runaway_hyst_c = 3, .runaway_ns = 30 * S, .disagree_c = 5,
	.lease_ns = 1 * S,
};

static struct tsafe_input at(int64_t now, double t)
{
	return (struct tsafe_input){.now_ns = now, .temp_c = t, .age_ns = 100 * MS,
				    .target_c = 40, .duty = 0.5};
}

static char why[160];

static void init_refuses_nonsense(void **state)
{
	struct tsafe s;
	struct tsafe_config c = cfg;

	(void)state;
	assert_int_equal(tsafe_init(&s, &c, 0), 0);
	c.min_c = 70;
	assert_int_equal(tsafe_init(&s, &c, 0), -EINVAL);
	c = cfg;
	c.lease_ns = 0;
	assert_int_equal(tsafe_init(&s, &c, 0), -EINVAL);
}

static void max_and_min_temperature(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 60.0);

	(void)state;
	tsafe_init(&s, &cfg, 0);
	assert_true(tsafe_check(&s, &in));
	in.temp_c = 60.01;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "max_temp: 60.0 degC above max_c 60.0"));
	in.temp_c = 30; /* latched: fine inputs do not clear it */
	assert_false(tsafe_check(&s, &in));
	tsafe_init(&s, &cfg, 0);
	in = at(0, 0.0);
	assert_true(tsafe_check(&s, &in));
	in.temp_c = -0.01;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MIN_TEMP);
}

static void stale_sensor(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 30);

	(void)state;
	tsafe_init(&s, &cfg, 0);
	in.age_ns = 2 * S;
	assert_true(tsafe_check(&s, &in));
	in.age_ns = 2 * S + 1;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_STALE);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "stale after 2.00 s"));
}

static void redundant_sensors_disagreeing(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 30);

	(void)state;
	tsafe_init(&s, &cfg, 0);
	in.redundant = true;
	in.age2_ns = 100 * MS;
	in.temp2_c = 35.0;
	assert_true(tsafe_check(&s, &in));
	in.temp2_c = 35.01;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_DISAGREE);
	/* A stale second sensor counts as stale. */
	tsafe_init(&s, &cfg, 0);
	in.temp2_c = 30;
	in.age2_ns = 3 * S;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_STALE);
}

static void lease_runs_out_without_fresh_pid_output(void **state)
{
	struct tsafe s;
	struct tsafe_input in;

	(void)state;
	tsafe_init(&s, &cfg, 0);
	tsafe_renew(&s, 5 * S);
	in = at(6 * S, 30);
	assert_true(tsafe_check(&s, &in));
	in = at(6 * S + 1, 30);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_LEASE);
}

/* Heating hard at 20 degC toward 40: the window is 20 s, the gain 2 degC. */
static void heating_hard_must_raise_the_temperature(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 20);

	(void)state;
	tsafe_init(&s, &cfg, 0);
	in.duty = 1;
	for (int64_t t = 0; t <= 20 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = 20 + 2.0 * (double)t / (20.0 * S); /* exactly 2 degC by 20 s */
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
	tsafe_init(&s, &cfg, 0);
	for (int64_t t = 0; t <= 20 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = 20 + 1.99 * (double)t / (20.0 * S); /* 1.99: not enough */
		tsafe_renew(&s, t);
		if (t < 20 * S)
			assert_true(tsafe_check(&s, &in));
		else
			assert_false(tsafe_check(&s, &in));
	}
	assert_int_equal(tsafe_fault(&s), TSAFE_NO_HEATING);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "gain_c 2.00"));
	/* Not heating hard (duty below 0.9): no gain is asked for. */
	tsafe_init(&s, &cfg, 0);
	in.duty = 0.5;
	for (int64_t t = 0; t <= 60 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = 20;
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
}

/* At 40, then more than 3 degC below for more than 30 s. */
/* Real progress, then a plateau below the target (a heater too weak, as in
 * cold water): disarmed, not a fault. A new target arms it again. */
static void a_plateau_after_progress_is_not_a_dead_heater(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 20);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0);
	in.duty = 1;
	for (t = 0; t <= 200 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = t < 40 * S ? 20 + 0.2 * (double)t / S : 28; /* 8 degC, then flat */
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
	in.target_c = 45;
	for (; t <= 221 * S; t += 100 * MS) {
		in.now_ns = t;
		tsafe_renew(&s, t);
		if (!tsafe_check(&s, &in))
			break;
	}
	assert_int_equal(tsafe_fault(&s), TSAFE_NO_HEATING);
}

static void dropping_below_the_target_too_long_is_a_runaway(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 39);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0);
	assert_true(tsafe_check(&s, &in)); /* within the band: at target */
	for (t = 100 * MS; t <= 30 * S + 100 * MS; t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = 36.9;
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
	in.now_ns = t + 1;
	tsafe_renew(&s, t);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_RUNAWAY);
	/* A new target is first reached, not a runaway. */
	tsafe_init(&s, &cfg, 0);
	in = at(0, 39);
	assert_true(tsafe_check(&s, &in));
	for (t = 0; t < 100 * S; t += S) {
		in = at(t, 39);
		in.target_c = 50;
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
}

static void reset_is_refused_while_the_cause_persists(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 61);

	(void)state;
	tsafe_init(&s, &cfg, 0);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
	in.temp_c = 50;
	assert_int_equal(tsafe_reset(&s, &in), 0);
	assert_int_equal(tsafe_fault(&s), TSAFE_OK);
	assert_true(tsafe_check(&s, &in));
	assert_string_equal(tsafe_describe(&s, why, sizeof(why)), "ok");
}

/* Five minutes at the PID rate: a heat-up with a redundant sensor, the
 * lease renewed each step, an overheat that trips, a reset refused while
 * it is hot and taken once it has cooled, then holding again; no allocator
 * call on any of those paths. */
static void checking_tripping_and_resetting_never_allocates(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 20);
	unsigned trips = 0, refused = 0, resets = 0, ok = 0;

	(void)state;
	assert_int_equal(tsafe_init(&s, &cfg, 0), 0);
	in.redundant = true;
	in.age2_ns = 100 * MS;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int64_t t = 0; t < 300 * S; t += 100 * MS) {
		double secs = (double)t / S;

		in.now_ns = t;
		/* 20 -> 40 degC in 40 s, hold, 62 degC for a while from 150 s */
		in.temp_c = secs < 40 ? 20 + 0.5 * secs : (secs >= 150 && secs < 170) ? 62 : 40;
		in.temp2_c = in.temp_c + 0.5;
		in.duty = secs < 40 ? 1 : 0.3;
		tsafe_renew(&s, t);
		if (tsafe_check(&s, &in)) {
			ok++;
			continue;
		}
		trips += tsafe_fault(&s) != TSAFE_OK;
		if (tsafe_reset(&s, &in) == 0)
			resets++;
		else
			refused++;
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(trips > 0 && refused > 0 && resets == 1);
	assert_true(ok > 2000);
	assert_int_equal(tsafe_fault(&s), TSAFE_OK);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(init_refuses_nonsense),
		cmocka_unit_test(max_and_min_temperature),
		cmocka_unit_test(stale_sensor),
		cmocka_unit_test(redundant_sensors_disagreeing),
		cmocka_unit_test(lease_runs_out_without_fresh_pid_output),
		cmocka_unit_test(heating_hard_must_raise_the_temperature),
		cmocka_unit_test(a_plateau_after_progress_is_not_a_dead_heater),
		cmocka_unit_test(dropping_below_the_target_too_long_is_a_runaway),
		cmocka_unit_test(reset_is_refused_while_the_cause_persists),
		cmocka_unit_test(checking_tripping_and_resetting_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

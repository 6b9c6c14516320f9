/* SPDX-License-Identifier: MIT */
/* Relay autotuning on the VSJ model: gains that then hold 40 degC in air,
 * a clear refusal in cold water, and the temperature bound. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tautotune.h"
#include "tmodel.h"
#include "tpid.h"

static const struct tautotune_config air_cfg = {
	.setpoint_c = 40, .hyst_c = 0.5, .duty_high = 1, .duty_low = 0, .cycles = 3,
	.max_s = 3600, .max_c = 60,
};

/* Run the tuner on a model; 0.1 s steps. */
static enum tautotune_state tune(struct tautotune *a, struct tmodel *m)
{
	assert_int_equal(tautotune_state(a), TAUTOTUNE_RUNNING);
	for (int i = 0; i < 400000 && tautotune_state(a) == TAUTOTUNE_RUNNING; i++) {
		double duty = tautotune_step(a, m->sensor_c, 0.1);

		tmodel_step(m, duty, 0.1);
	}
	return tautotune_state(a);
}

static void init_refuses_nonsense(void **state)
{
	struct tautotune a;
	struct tautotune_config c = air_cfg;

	(void)state;
	c.hyst_c = 0;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.max_c = 39;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.duty_low = 1;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.max_c = NAN;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.max_c = INFINITY;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.setpoint_c = NAN;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.max_s = INFINITY;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
	c = air_cfg;
	c.duty_high = NAN;
	assert_int_equal(tautotune_init(&a, &c), -EINVAL);
}

/* Issue 11: on "too hot" it returned duty_low (0.2 here), and a NaN reading
 * gave full duty until max_s. Every way of stopping gives 0, at once and
 * on every step after. */
static void an_abort_always_means_duty_zero(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY};
	struct tautotune_config c = air_cfg;
	struct tautotune a;

	(void)state;
	c.duty_low = 0.2;
	assert_int_equal(tautotune_init(&a, &c), 0);
	assert_true(tautotune_step(&a, 30, 0.1) == 1);
	assert_true(tautotune_step(&a, 60.5, 0.1) == 0);
	assert_int_equal(tautotune_state(&a), TAUTOTUNE_TOO_HOT);
	assert_true(tautotune_step(&a, 30, 0.1) == 0);
	assert_true(tautotune_step(&a, 20, 0.1) == 0);
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_int_equal(tautotune_init(&a, &c), 0);
		assert_true(tautotune_step(&a, 30, 0.1) == 1);
		assert_true(tautotune_step(&a, bad[k], 0.1) == 0);
		assert_int_equal(tautotune_state(&a), TAUTOTUNE_INVALID);
		assert_true(tautotune_step(&a, 30, 0.1) == 0);
		assert_int_equal(tautotune_init(&a, &c), 0);
		assert_true(tautotune_step(&a, 30, bad[k]) == 0);
		assert_int_equal(tautotune_state(&a), TAUTOTUNE_INVALID);
	}
	c.max_s = 1;
	assert_int_equal(tautotune_init(&a, &c), 0);
	for (int i = 0; i < 10; i++)
		assert_true(tautotune_step(&a, 30, 0.1) == 1);
	assert_true(tautotune_step(&a, 30, 0.1) == 0);
	assert_int_equal(tautotune_state(&a), TAUTOTUNE_NO_OSCILLATION);
	assert_true(tautotune_step(&a, 30, 0.1) == 0);
}

static void tuned_gains_hold_the_target_in_air(void **state)
{
	struct tmodel_config mc;
	struct tmodel m;
	struct tautotune a;
	struct tpid_config pc = {.d_filter_s = 2, .out_min = 0, .out_max = 1,
				 .window_ns = 1000000000, .target_min_c = 0,
				 .target_max_c = 50};
	struct tpid pid;
	double ku, tu, peak = 0;
	char why[200];

	(void)state;
	tmodel_config_default(&mc);
	tmodel_init(&m, &mc);
	assert_int_equal(tautotune_init(&a, &air_cfg), 0);
	assert_int_equal(tune(&a, &m), TAUTOTUNE_DONE);
	tautotune_gains(&a, &pc, &ku, &tu);
	print_message("%s -> kp %.3f ki %.5f kd %.3f\n", tautotune_describe(&a, why, sizeof(why)),
		      pc.kp, pc.ki, pc.kd);
	assert_true(ku > 0 && tu > 5 && tu < 600);
	/* Now hold with them, from where the tuner left the joints. */
	assert_int_equal(tpid_init(&pid, &pc), 0);
	assert_int_equal(tpid_set_target(&pid, 40, NULL), 0);
	for (int i = 0; i < 9000; i++) {
		double duty = tpid_step(&pid, m.sensor_c, 0.1);

		tmodel_step(&m, duty, 0.1);
		if (i > 3000)
			peak = fmax(peak, fabs(m.sensor_c - 40));
	}
	assert_true(peak < 1.0);
	assert_true(fabs(m.sensor_c - 40) < 0.3);
}

static void cold_water_cannot_oscillate_and_says_so(void **state)
{
	struct tmodel_config mc;
	struct tmodel m;
	struct tautotune a;
	struct tautotune_config c = air_cfg;
	char why[200];

	(void)state;
	tmodel_config_default(&mc);
	mc.h_w_m2k = TMODEL_H_WATER;
	tmodel_init(&m, &mc);
	c.setpoint_c = 32;
	c.max_s = 900;
	assert_int_equal(tautotune_init(&a, &c), 0);
	assert_int_equal(tune(&a, &m), TAUTOTUNE_NO_OSCILLATION);
	assert_non_null(strstr(tautotune_describe(&a, why, sizeof(why)), "no oscillation around 32.0"));
	/* the tuner knows neither medium nor ambient: no claim about them */
	assert_null(strstr(why, "water"));
	assert_null(strstr(why, "degC water"));
	assert_true(tautotune_step(&a, 20, 0.1) == 0); /* stays off once stopped */
}

static void it_stops_above_its_temperature_bound(void **state)
{
	struct tmodel_config mc;
	struct tmodel m;
	struct tautotune a;
	struct tautotune_config c = air_cfg;

	(void)state;
	tmodel_config_default(&mc);
	tmodel_init(&m, &mc);
	c.max_c = 40.6; /* the first overshoot passes it */
	assert_int_equal(tautotune_init(&a, &c), 0);
	assert_int_equal(tune(&a, &m), TAUTOTUNE_TOO_HOT);
}

/* A whole tuning run on the VSJ model at 0.1 s steps, the state read each
 * step and the gains at the end, then a run that gives up: no allocator
 * call (nor in the model's step). */
static void tuning_never_allocates(void **state)
{
	struct tmodel_config mc;
	struct tmodel m, m2;
	struct tautotune a, hot;
	struct tautotune_config c = air_cfg;
	struct tpid_config pc = {0};
	double ku = 0, tu = 0;
	int steps = 0;

	(void)state;
	tmodel_config_default(&mc);
	tmodel_init(&m, &mc);
	tmodel_init(&m2, &mc);
	assert_int_equal(tautotune_init(&a, &air_cfg), 0);
	c.max_c = 40.6;
	assert_int_equal(tautotune_init(&hot, &c), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (; steps < 400000 && tautotune_state(&a) == TAUTOTUNE_RUNNING; steps++)
		tmodel_step(&m, tautotune_step(&a, m.sensor_c, 0.1), 0.1);
	tautotune_gains(&a, &pc, &ku, &tu);
	while (tautotune_state(&hot) == TAUTOTUNE_RUNNING)
		tmodel_step(&m2, tautotune_step(&hot, m2.sensor_c, 0.1), 0.1);
	(void)tautotune_step(&hot, m2.sensor_c, 0.1);
	(void)tautotune_step(&a, NAN, 0.1);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(tautotune_state(&a), TAUTOTUNE_DONE);
	assert_int_equal(tautotune_state(&hot), TAUTOTUNE_TOO_HOT);
	assert_true(steps > 100 && ku > 0 && tu > 0 && pc.kp > 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(init_refuses_nonsense),
		cmocka_unit_test(an_abort_always_means_duty_zero),
		cmocka_unit_test(tuned_gains_hold_the_target_in_air),
		cmocka_unit_test(cold_water_cannot_oscillate_and_says_so),
		cmocka_unit_test(it_stops_above_its_temperature_bound),
		cmocka_unit_test(tuning_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

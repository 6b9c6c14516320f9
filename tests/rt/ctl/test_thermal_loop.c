/* SPDX-License-Identifier: MIT */
/*
 * The thermal loop as the RT thread will run it, on the VSJ model: the
 * heater line from time-proportioning every 10 ms, PID and safety every
 * 100 ms on the (lagged) cover sensor. In air it reaches and holds 40 degC;
 * in 20 degC water, where full power tops out near 29 degC, it saturates
 * without windup, the safety checks stay quiet and report "target
 * unreachable" (a working heater losing to the water, not a fault).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "tmodel.h"
#include "tpid.h"
#include "tsafe.h"

#define S 1000000000ll
#define MS 1000000ll

static const struct tpid_config pid_cfg = {
	.kp = 0.25, .ki = 0.002, .kd = 2.0, .d_filter_s = 2.0, .out_min = 0, .out_max = 1,
	.window_ns = 1 * S, .min_on_ns = 20 * MS, .min_off_ns = 20 * MS,
	.target_min_c = -20, .target_max_c = 50,
};


struct run {
	double peak_c, final_c, final_duty, final_i;
	enum tsafe_fault fault;
	bool unreachable;
	double phi;
};

static struct run loop(double ambient_c, double h, double target_c, int seconds)
{
	struct tmodel_config mc;
	struct tmodel m;
	struct tpid pid;
	struct tsafe safe;
	struct tsafe_config safe_cfg;
	struct run r = {0};
	bool heater = false, allowed = true;

	tmodel_config_default(&mc);
	mc.ambient_c = ambient_c;
	mc.h_w_m2k = h;
	tmodel_init(&m, &mc);
	tsafe_config_default(&safe_cfg);
	assert_int_equal(tpid_init(&pid, &pid_cfg), 0);
	assert_int_equal(tsafe_init(&safe, &safe_cfg, 0, NULL), 0);
	assert_int_equal(tpid_set_target(&pid, target_c, NULL), 0);
	for (int64_t t = 0; t < seconds * S; t += 10 * MS) {
		if (t % (100 * MS) == 0) {
			struct tsafe_input in = {.now_ns = t, .temp_c = m.sensor_c, .age_ns = 100 * MS,
						 .target_c = target_c, .duty = tpid_terms(&pid)->duty,
						 .duty_max = 1, .ambient_c = ambient_c,
						 .medium = h == TMODEL_H_AIR ? TOBSERVE_AIR
									     : TOBSERVE_WATER};

			tpid_step(&pid, m.sensor_c, 0.1);
			tsafe_renew(&safe, t);
			allowed = tsafe_check(&safe, &in);
		}
		heater = allowed && tpid_output(&pid, t);
		tmodel_step(&m, heater ? 1.0 : 0.0, 0.01);
		r.peak_c = fmax(r.peak_c, m.sensor_c);
	}
	r.final_c = m.sensor_c;
	r.final_duty = tpid_terms(&pid)->duty;
	r.final_i = tpid_terms(&pid)->i;
	r.fault = tsafe_fault(&safe);
	r.unreachable = tsafe_unreachable(&safe);
	r.phi = m.phi;
	return r;
}

static void holds_40_degc_in_air_and_melts_the_joints(void **state)
{
	struct run r = loop(20, TMODEL_H_AIR, 40, 900);

	(void)state;
	assert_int_equal(r.fault, TSAFE_OK);
	assert_true(r.peak_c <= 42.0);           /* overshoot within 2 degC */
	assert_true(fabs(r.final_c - 40) < 0.5);
	assert_true(r.phi == 1);                 /* the gallium is liquid: soft */
	assert_false(r.unreachable);
}

static void saturates_in_cold_water_without_windup_or_false_trips(void **state)
{
	struct run r = loop(20, TMODEL_H_WATER, 32, 1800);

	(void)state;
	assert_int_equal(r.fault, TSAFE_OK);
	assert_true(r.final_duty > 0.99);        /* all it has */
	assert_true(r.final_i <= 1.0);           /* and no more than that stored */
	assert_true(r.unreachable);
	print_message("water: cover sensor %.2f degC, duty %.3f, phi %.2f\n", r.final_c, r.final_duty, r.phi);
	assert_true(r.final_c < TMODEL_MELT_C && r.final_c > 22); /* warmed, never melted */
	assert_true(r.phi == 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(holds_40_degc_in_air_and_melts_the_joints),
		cmocka_unit_test(saturates_in_cold_water_without_windup_or_false_trips),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* XW540-T140 dynamics against models.md section 4. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "xw540.h"

#define DT 0.001

static void run(struct xw540 *s, double load_nm, double seconds)
{
	for (long i = 0; i < lround(seconds / DT); i++)
		xw540_step(s, load_nm, DT);
}

static void constants_scale_with_the_supply(void **state)
{
	struct xw540_params p;

	(void)state;
	xw540_params_default(&p);
	assert_true(fabs(xw540_stall_nm(&p) - 6.9) < 1e-12);
	assert_true(fabs(xw540_no_load_dps(&p) - 432) < 1e-9);
	p.supply_v = 11.1;
	assert_true(fabs(xw540_stall_nm(&p) - 6.9 * 11.1 / 12) < 1e-12);
	assert_true(fabs(xw540_no_load_dps(&p) - 432 * 11.1 / 12) < 1e-9);
}

/* The simulator steps every servo at 1 kHz. */
static void stepping_never_allocates(void **state)
{
	struct xw540 s;

	(void)state;
	xw540_init(&s, NULL, 0);
	assert_int_equal(xw540_torque(&s, true), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 20000; i++) {
		if (i % 500 == 0)
			xw540_set_goal(&s, (i / 500) % 2 ? 60 : -60);
		xw540_step(&s, -0.2, DT);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(fabs(s.pos_deg) <= 61);
}

static void torque_on_does_not_move_the_arm(void **state)
{
	struct xw540 s;

	(void)state;
	xw540_init(&s, NULL, 10);
	s.goal_deg = 200; /* a stale goal from before must not be taken */
	assert_int_equal(xw540_torque(&s, true), 0);
	run(&s, 0, 1.0);
	assert_true(fabs(s.pos_deg - 10) < 1e-9);
	assert_true(fabs(s.current_a - 0.1) < 1e-9); /* I0 only */
}

static void an_unprofiled_step_runs_at_no_load_speed_and_settles(void **state)
{
	struct xw540 s;
	double vmax = 0;

	(void)state;
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	xw540_set_goal(&s, 300);
	for (int i = 0; i < 2000; i++) {
		xw540_step(&s, 0, DT);
		vmax = fmax(vmax, s.vel_dps);
	}
	print_message("no-load top speed %.1f deg/s (omega_nl 432)\n", vmax);
	/* back-EMF line with the viscous loss: just under omega_nl */
	assert_true(vmax <= 432 && vmax >= 0.95 * 432);
	assert_true(fabs(s.pos_deg - 300) < 0.05);
	assert_true(fabs(s.vel_dps) < 0.5);
}

static void velocity_based_profile_timing(void **state)
{
	struct xw540 s;
	double vmax, t_reach = -1, v_at_t1 = 0;

	(void)state;
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	s.pv = 100; /* 22.9 rpm = 137.4 deg/s */
	s.pa = 20;  /* 429.2 deg/s^2: t1 = 64 * 100 / 20 = 320 ms */
	vmax = 100 * XW540_PV_UNIT_DPS;
	xw540_set_goal(&s, 90);
	for (int i = 1; i <= 2000 && t_reach < 0; i++) {
		xw540_step(&s, 0, DT);
		if (i == 320)
			v_at_t1 = s.prof_dps;
		if (s.prof_deg == 90 && s.prof_dps == 0)
			t_reach = i * DT;
	}
	assert_true(fabs(v_at_t1 - vmax) < 0.5);
	/* d/v + t1 = 90/137.4 + 0.320 = 0.975 s */
	print_message("profile done at %.3f s (expected %.3f)\n", t_reach, 90 / vmax + 0.32);
	assert_true(fabs(t_reach - (90 / vmax + 0.32)) < 0.003);
}

static void time_based_profile_timing(void **state)
{
	struct xw540 s;
	double t_reach = -1, v_mid = 0;

	(void)state;
	xw540_init(&s, NULL, -55);
	xw540_torque(&s, true);
	s.time_based = true;
	s.pv = 500; /* ms: move time */
	s.pa = 144; /* ms: ramp */
	xw540_set_goal(&s, 55);
	for (int i = 1; i <= 1000 && t_reach < 0; i++) {
		xw540_step(&s, 0, DT);
		if (i == 250)
			v_mid = s.prof_dps;
		if (s.prof_deg == 55 && s.prof_dps == 0)
			t_reach = i * DT;
	}
	/* models.md: (PV, PA) = (500, 144) is 110 deg at 309 deg/s cruise */
	assert_true(fabs(v_mid - 110 / 0.356) < 0.5);
	assert_true(fabs(t_reach - 0.5) < 0.003);
	/* a PA over half the move time is capped at PV/2: a triangle in 500 ms */
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	s.time_based = true;
	s.pv = 500;
	s.pa = 400;
	xw540_set_goal(&s, 50);
	t_reach = -1;
	for (int i = 1; i <= 1000 && t_reach < 0; i++) {
		xw540_step(&s, 0, DT);
		if (s.prof_deg == 50 && s.prof_dps == 0)
			t_reach = i * DT;
	}
	assert_true(fabs(t_reach - 0.5) < 0.003);
}

static void a_new_goal_replans_from_the_present_velocity(void **state)
{
	struct xw540 s;
	double prev, max_dv = 0;

	(void)state;
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	s.pv = 200;
	s.pa = 50;
	xw540_set_goal(&s, 120);
	run(&s, 0, 0.4);
	assert_true(s.prof_dps > 100);
	prev = s.prof_dps;
	xw540_set_goal(&s, -30); /* reverse mid-move */
	for (int i = 0; i < 3000; i++) {
		xw540_step(&s, 0, DT);
		max_dv = fmax(max_dv, fabs(s.prof_dps - prev));
		prev = s.prof_dps;
	}
	/* a * dt per step, except the landing step, which takes up the last
	 * fraction of a step (at most half as much again at 1 ms) */
	print_message("max dv %.4f\n", max_dv);
	assert_true(max_dv <= 1.5 * 50 * XW540_PA_UNIT_DPS2 * DT);
	assert_true(s.prof_deg == -30);
	assert_true(fabs(s.pos_deg + 30) < 0.05);
}

static void current_based_mode_limits_the_torque(void **state)
{
	struct xw540 s;
	double max_tau = 0, max_i = 0;

	(void)state;
	xw540_init(&s, NULL, 0);
	s.mode = XW540_MODE_CURRENT_POSITION;
	s.goal_current_a = 1.0;
	xw540_torque(&s, true);
	xw540_set_goal(&s, 45);
	for (int i = 0; i < 1500; i++) { /* against 2 N m: more than 1 A can hold */
		xw540_step(&s, -2.0, DT);
		max_tau = fmax(max_tau, fabs(s.torque_nm));
		max_i = fmax(max_i, s.current_a);
	}
	assert_true(max_tau <= 1.408 + 1e-12);
	assert_true(max_i <= 1.0 + 0.1 + 1e-12);
	assert_true(s.pos_deg < 0); /* pushed back */
	/* mode 3 holds the same load (steady error 2 / (6.9 * 6.25 / 885 / 0.088) deg) */
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	xw540_set_goal(&s, 45);
	run(&s, -2.0, 1.5);
	double k_nm_per_deg = 6.9 * 800.0 / 128 / 885 / XW540_DEG_PER_PULSE;

	assert_true(fabs(s.pos_deg - (45 - 2.0 / k_nm_per_deg)) < 0.05);
	assert_true(fabs(s.current_a - (2.0 / 1.408 + 0.1)) < 0.01);
}

static void a_saturated_duty_for_two_seconds_is_an_overload(void **state)
{
	struct xw540 s;

	(void)state;
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	xw540_set_goal(&s, 60);
	run(&s, -8.0, 1.99); /* beyond stall: the duty saturates at once */
	assert_true(s.torque_on);
	assert_int_equal(s.hw_error, 0);
	assert_true(fabs(s.duty) == 1.0);
	run(&s, -8.0, 0.02);
	assert_false(s.torque_on);
	assert_int_equal(s.hw_error, XW540_HW_OVERLOAD);
	assert_true(s.torque_nm == 0);
	assert_int_equal(xw540_torque(&s, true), -EIO);
	xw540_reboot(&s);
	assert_int_equal(xw540_torque(&s, true), 0);
	/* an unsaturated hold never trips */
	xw540_init(&s, NULL, 0);
	xw540_torque(&s, true);
	run(&s, -3.0, 5.0);
	assert_true(s.torque_on && s.hw_error == 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(constants_scale_with_the_supply),
		cmocka_unit_test(torque_on_does_not_move_the_arm),
		cmocka_unit_test(an_unprofiled_step_runs_at_no_load_speed_and_settles),
		cmocka_unit_test(velocity_based_profile_timing),
		cmocka_unit_test(time_based_profile_timing),
		cmocka_unit_test(a_new_goal_replans_from_the_present_velocity),
		cmocka_unit_test(current_based_mode_limits_the_torque),
		cmocka_unit_test(a_saturated_duty_for_two_seconds_is_an_overload),
		cmocka_unit_test(stepping_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

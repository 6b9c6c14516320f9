/* SPDX-License-Identifier: MIT */
/*
 * The coupled robot against models.md section 9 (every number within +-5 %),
 * the held-arm forces of section 6, the loaded-servo checks of section 4,
 * determinism, refusals, and the planar body's symmetry and yaw damping.
 */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "swim.h"

/* swim_step (stroke generator, servos, arms, paddles, body) is the
 * simulator's inner loop. */
static void stepping_never_allocates(void **state)
{
	struct swim_config c;
	struct swim s;
	const char *why = NULL;

	(void)state;
	swim_config_default(&c);
	c.stroke.amplitude_deg = 120;
	c.stroke.freq_hz = 1.0;
	assert_int_equal(swim_init(&s, &c, &why), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 6000; i++) /* 6 s at 1 ms */
		swim_step(&s);
	for (int i = 0; i < 1000; i++) { /* and aalr-sim's coupling step */
		struct swim_servo_motion m[SWIM_MAX_ARMS] = {{10, 50}, {10, 50}, {10, 50}, {10, 50}};

		swim_couple_step(&s, m);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(swim_x_m(&s) > 0.05);
}

static double speed_mm_s(double amp, double f, double accel, double offset)
{
	struct swim_config c;
	struct swim_result r;
	const char *why = NULL;

	swim_config_default(&c);
	c.stroke.amplitude_deg = amp;
	c.stroke.freq_hz = f;
	c.stroke.accel_dps2 = accel;
	c.stroke.offset_deg = offset;
	assert_int_equal(swim_run(&c, NULL, &r, &why), 0);
	assert_int_equal(r.hw_error, 0);
	return r.mean_speed_mps * 1e3;
}

static void within(double got, double want, double rel, const char *what)
{
	if (!(fabs(got - want) <= rel * fabs(want))) {
		fprintf(stderr, "%s: got %.4g, want %.4g +- %.0f %%\n", what, got, want, rel * 100);
		fail();
	}
}

#define ALPHA 2146.0

static void the_table_points(void **state)
{
	(void)state;
	within(speed_mm_s(60, 0.3, 0, 0), 12.1, 0.05, "60/0.3");
	within(speed_mm_s(120, 1.0, 0, 0), 42.4, 0.05, "120/1.0");
	within(speed_mm_s(110, 1.0, ALPHA, 0), 48.3, 0.05, "110/1.0/alpha");
	within(speed_mm_s(120, 1.0, ALPHA, 0), 46.1, 0.05, "120/1.0/alpha");
	within(speed_mm_s(110, 1.0, 0, 20), 48.7, 0.05, "110/1.0/offset 20");
	within(speed_mm_s(110, 1.0, 0, 0), 40.5, 0.05, "110/1.0");
	/* 110 beats 120 with acceleration: the loaded servo falls short at 120 */
	assert_true(speed_mm_s(110, 1.0, ALPHA, 0) > speed_mm_s(120, 1.0, ALPHA, 0));
}

static const double grid[7][8] = {
	{12.1, 15.7, 19.0, 22.0, 24.8, 27.4, 29.6, 31.5},
	{13.0, 16.8, 20.3, 23.5, 26.4, 29.0, 31.3, 33.3},
	{13.8, 17.8, 21.5, 24.8, 27.8, 30.5, 33.0, 35.1},
	{14.5, 18.7, 22.5, 26.0, 29.1, 32.0, 34.6, 36.9},
	{15.1, 19.4, 23.4, 27.1, 30.4, 33.5, 36.1, 38.7},
	{15.7, 20.2, 24.4, 28.2, 31.6, 34.7, 37.7, 40.5},
	{16.1, 20.8, 25.2, 29.1, 32.7, 36.1, 39.1, 42.4},
};

static double base[7][8];

static void the_constant_speed_grid_and_its_monotonicity(void **state)
{
	char what[32];
	double best = 0;

	(void)state;
	for (int r = 0; r < 7; r++)
		for (int c = 0; c < 8; c++) {
			base[r][c] = speed_mm_s(60 + 10 * r, 0.3 + 0.1 * c, 0, 0);
			snprintf(what, sizeof(what), "%d/%.1f", 60 + 10 * r, 0.3 + 0.1 * c);
			within(base[r][c], grid[r][c], 0.05, what);
			if (r > 0)
				assert_true(base[r][c] > base[r - 1][c]);
			if (c > 0)
				assert_true(base[r][c] > base[r][c - 1]);
			best = fmax(best, base[r][c]);
		}
	assert_true(best == base[6][7]); /* 120 deg, 1.0 Hz */
}

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

/* min, median, max of the relative change over the grid, in percent */
static void effect(double accel, double offset, double out[3])
{
	double e[56];

	for (int r = 0; r < 7; r++)
		for (int c = 0; c < 8; c++)
			e[r * 8 + c] = 100 * (speed_mm_s(60 + 10 * r, 0.3 + 0.1 * c, accel, offset) / base[r][c] - 1);
	qsort(e, 56, sizeof(e[0]), cmp);
	out[0] = e[0];
	out[1] = (e[27] + e[28]) / 2;
	out[2] = e[55];
	fprintf(stderr, "accel %.0f offset %.0f: %+.1f / %+.1f / %+.1f %%\n", accel, offset, out[0], out[1],
		out[2]);
}

static void acceleration_and_offset_effects(void **state)
{
	double e[3];

	(void)state;
	effect(ALPHA, 0, e); /* models.md: +1 / +6 / +19 % */
	assert_true(e[0] > -1.5 && e[0] < 3);
	assert_true(e[1] > 4 && e[1] < 8);
	assert_true(e[2] > 16 && e[2] < 22);
	effect(0, 10, e); /* +13 % median */
	assert_true(e[1] > 11 && e[1] < 15);
	effect(0, 20, e); /* +25 % median */
	assert_true(e[1] > 22 && e[1] < 28);
}

static void held(double amp, double f, struct swim_result *r)
{
	struct swim_config c;

	swim_config_default(&c);
	c.body = SWIM_HELD;
	c.stroke.amplitude_deg = amp;
	c.stroke.freq_hz = f;
	assert_int_equal(swim_run(&c, NULL, r, NULL), 0);
	assert_true(r->mean_speed_mps == 0);
}

static void held_arm_forces(void **state)
{
	struct swim_result r;

	(void)state;
	held(60, 0.2, &r); /* mean 0.012 N, peaks +0.079 / -0.061 */
	within(r.force_mean_n, 0.012, 0.05, "0.2 Hz mean");
	within(r.force_max_n, 0.079, 0.05, "0.2 Hz peak");
	within(r.force_min_n, -0.061, 0.05, "0.2 Hz trough");
	held(120, 1.0, &r); /* mean 0.89 N, peaks +5.7 / -3.7 */
	within(r.force_mean_n, 0.89, 0.05, "1 Hz mean");
	within(r.force_max_n, 5.7, 0.05, "1 Hz peak");
	within(r.force_min_n, -3.7, 0.05, "1 Hz trough");
}

static void the_loaded_servo_and_the_surging_body(void **state)
{
	struct swim_config c;
	struct swim_result r;

	(void)state;
	swim_config_default(&c); /* 120 deg, 1 Hz */
	assert_int_equal(swim_run(&c, NULL, &r, NULL), 0);
	within(r.torque_peak_nm, 5.1, 0.05, "peak torque");
	within(r.current_peak_a, 3.7, 0.05, "peak current");
	within(r.reach_deg, 117, 0.01, "reach");
	assert_int_equal(r.cycles, 6);
	assert_true(fabs(r.duration_s - 6.0) < 1e-9);
	/* V from -0.25 to +0.35 m/s; 135 mm forward and back each cycle, 42 mm net */
	within(r.speed_min_mps, -0.25, 0.05, "V min");
	within(r.speed_max_mps, 0.35, 0.05, "V max");
	within(r.fwd_m, 0.135, 0.05, "forward travel");
	within(r.fwd_m - r.back_m, r.mean_speed_mps * 1.0, 0.01, "net advance");
	/* at 0.3 Hz: at least 5 s, so 6 cycles of 3.33 s */
	c.stroke.freq_hz = 0.3;
	assert_int_equal(swim_run(&c, NULL, &r, NULL), 0);
	assert_int_equal(r.cycles, 6);
	c.stroke.freq_hz = 2.0; /* 5 s need 10 cycles */
	c.stroke.amplitude_deg = 30;
	assert_int_equal(swim_run(&c, NULL, &r, NULL), 0);
	assert_int_equal(r.cycles, 10);
}

static void runs_are_deterministic_and_steps_converge(void **state)
{
	struct swim_config c;
	struct swim_result a, b;

	(void)state;
	swim_config_default(&c);
	c.stroke.amplitude_deg = 100;
	c.stroke.freq_hz = 0.7;
	c.stroke.offset_deg = 10;
	assert_int_equal(swim_run(&c, NULL, &a, NULL), 0);
	assert_int_equal(swim_run(&c, NULL, &b, NULL), 0);
	assert_memory_equal(&a, &b, sizeof(a));
	/* 2 ms (the calibration's step) is within 2 % of 1 ms */
	c.dt_s = 0.002;
	assert_int_equal(swim_run(&c, NULL, &b, NULL), 0);
	within(b.mean_speed_mps, a.mean_speed_mps, 0.02, "2 ms vs 1 ms");
}

static void bad_configurations_are_refused(void **state)
{
	struct swim_config c;
	struct swim s;
	struct swim_result r;
	const char *why = NULL;

	(void)state;
	swim_config_default(&c);
	c.stroke.freq_hz = 0;
	assert_int_equal(swim_init(&s, &c, &why), -EINVAL);
	assert_non_null(why);
	assert_non_null(strstr(why, "freq"));
	swim_config_default(&c);
	c.dt_s = 0.02;
	why = NULL;
	assert_int_equal(swim_run(&c, NULL, &r, &why), -EINVAL);
	assert_non_null(strstr(why, "step"));
	swim_config_default(&c);
	c.dt_s = NAN;
	assert_int_equal(swim_init(&s, &c, NULL), -EINVAL);
	swim_config_default(&c);
	c.body = (enum swim_body)7;
	assert_int_equal(swim_init(&s, &c, NULL), -EINVAL);
	swim_config_default(&c);
	why = NULL;
	assert_int_equal(swim_run(&c, &(struct swim_run_opts){.cycles = 1}, &r, &why), -EINVAL);
	assert_non_null(strstr(why, "cycles"));
}

static int traced;

static void count(const struct swim *s, void *arg)
{
	(void)s;
	(*(int *)arg)++;
}

static void the_trace_sees_every_nth_step(void **state)
{
	struct swim_config c;
	struct swim_result r;

	(void)state;
	swim_config_default(&c);
	traced = 0;
	assert_int_equal(swim_run(&c, &(struct swim_run_opts){.cycles = 2, .trace = count, .trace_every = 10,
							   .arg = &traced},
				  &r, NULL),
			 0);
	assert_int_equal(traced, 200); /* 2 s of 1 ms steps, every 10th */
}

static void planar_straight_swimming_matches_the_rail(void **state)
{
	struct swim_config c;
	struct swim_result rail, free_;
	struct swim s;

	(void)state;
	swim_config_default(&c);
	c.stroke.amplitude_deg = 90;
	c.stroke.freq_hz = 0.8;
	assert_int_equal(swim_run(&c, NULL, &rail, NULL), 0);
	c.body = SWIM_PLANAR;
	assert_int_equal(swim_run(&c, NULL, &free_, NULL), 0);
	within(free_.mean_speed_mps, rail.mean_speed_mps, 1e-6, "planar surge vs rail");
	/* the mirror-symmetric gait neither sways nor turns */
	assert_int_equal(swim_init(&s, &c, NULL), 0);
	for (int k = 0; k < 5000; k++)
		swim_step(&s);
	assert_true(s.planar.x_m > 0.1);
	assert_true(fabs(s.planar.y_m) < 1e-9);
	assert_true(fabs(s.planar.psi_rad) < 1e-9);
}

static void the_arms_damp_a_yaw_rate(void **state)
{
	struct swim_config c;
	struct swim s;
	double r0 = 0.5;

	(void)state;
	swim_config_default(&c);
	c.body = SWIM_PLANAR;
	c.stroke.amplitude_deg = 2; /* nearly still arms */
	c.stroke.freq_hz = 0.1;
	assert_int_equal(swim_init(&s, &c, NULL), 0);
	s.planar.r_rad_s = r0;
	for (int k = 0; k < 1000; k++) {
		double before = s.planar.r_rad_s;

		swim_step(&s);
		assert_true(s.planar.r_rad_s <= before + 1e-12); /* the water only ever slows it */
	}
	assert_true(s.planar.r_rad_s > 0 && s.planar.r_rad_s < 0.9 * r0);
}

/* Issue 13: `--body planar` printed the rail's numbers. Physics, not wiring:
 * the symmetric gait makes the free body's surge equation the rail's, and the
 * one term they do not share, the rail's friction (0 as fitted), tells them
 * apart: it changes the rail's speed and leaves the free body's as it was. */
static void planar_and_rail_differ_only_by_the_rails_friction(void **state)
{
	struct swim_config c;
	struct swim_result rail0, rail1, free0, free1;

	(void)state;
	swim_config_default(&c);
	c.stroke.amplitude_deg = 110;
	assert_int_equal(swim_run(&c, NULL, &rail0, NULL), 0);
	c.bodyp.surge.coulomb_n = 1;
	assert_int_equal(swim_run(&c, NULL, &rail1, NULL), 0);
	c.body = SWIM_PLANAR;
	assert_int_equal(swim_run(&c, NULL, &free1, NULL), 0);
	c.bodyp.surge.coulomb_n = 0;
	assert_int_equal(swim_run(&c, NULL, &free0, NULL), 0);
	within(free0.mean_speed_mps, rail0.mean_speed_mps, 1e-6, "planar vs rail, no friction");
	assert_true(free1.mean_speed_mps == free0.mean_speed_mps); /* F_c is not the free body's */
	assert_true(fabs(rail1.mean_speed_mps - rail0.mean_speed_mps) > 1e-3); /* but the rail's */
	assert_true(fabs(rail1.mean_speed_mps - free1.mean_speed_mps) > 1e-3);
}

/* The coupling step is the model's own step with the servo moved outside:
 * an outside XW540 per arm, fed the load it leaves, gives bit-identical
 * servo, paddle and body states to swim_step (one servo state either way). */
static void the_coupling_step_with_outside_servos_is_swim_step(void **state)
{
	struct swim_config c;
	struct swim a, b;
	struct xw540 servo[SWIM_MAX_ARMS];
	const char *why = NULL;

	(void)state;
	swim_config_default(&c);
	c.stroke.amplitude_deg = 110;
	c.four_arms = true;
	assert_int_equal(swim_init(&a, &c, &why), 0);
	assert_int_equal(swim_init(&b, &c, &why), 0);
	assert_int_equal(a.n_arms, 4);
	for (int i = 0; i < b.n_arms; i++)
		servo[i] = b.arm[i].servo;
	for (int k = 0; k < 3000; k++) {
		struct swim_servo_motion m[SWIM_MAX_ARMS];
		struct stroke_sample smp;

		swim_step(&a);
		stroke_eval(&b.plan, b.t_s, &smp);
		for (int i = 0; i < b.n_arms; i++) {
			xw540_set_goal(&servo[i], smp.pos_deg);
			m[i] = (struct swim_servo_motion){servo[i].pos_deg, servo[i].vel_dps};
		}
		swim_couple_step(&b, m);
		for (int i = 0; i < b.n_arms; i++)
			xw540_step(&servo[i], b.arm[i].load_nm, c.dt_s);
	}
	for (int i = 0; i < a.n_arms; i++) {
		assert_true(a.arm[i].servo.pos_deg == servo[i].pos_deg);
		assert_true(a.arm[i].load_nm == b.arm[i].load_nm);
		assert_true(a.arm[i].paddle.kappa == b.arm[i].paddle.kappa);
	}
	assert_true(swim_x_m(&a) == swim_x_m(&b));
	assert_true(swim_speed_mps(&a) == swim_speed_mps(&b));
	assert_true(swim_x_m(&a) > 0.01); /* it swam: the comparison means something */
}

/* Four arms each counted once swim as the mirrored pairs counted twice. */
static void four_arms_on_the_rail_swim_as_the_mirrored_pairs(void **state)
{
	struct swim_config c;
	struct swim_result two, four;
	const char *why = NULL;

	(void)state;
	swim_config_default(&c);
	assert_int_equal(swim_run(&c, NULL, &two, &why), 0);
	c.four_arms = true;
	assert_int_equal(swim_run(&c, NULL, &four, &why), 0);
	assert_float_equal(four.mean_speed_mps, two.mean_speed_mps, 1e-9);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_table_points),
		cmocka_unit_test(the_constant_speed_grid_and_its_monotonicity),
		cmocka_unit_test(acceleration_and_offset_effects),
		cmocka_unit_test(held_arm_forces),
		cmocka_unit_test(the_loaded_servo_and_the_surging_body),
		cmocka_unit_test(runs_are_deterministic_and_steps_converge),
		cmocka_unit_test(bad_configurations_are_refused),
		cmocka_unit_test(the_trace_sees_every_nth_step),
		cmocka_unit_test(planar_straight_swimming_matches_the_rail),
		cmocka_unit_test(planar_and_rail_differ_only_by_the_rails_friction),
		cmocka_unit_test(the_arms_damp_a_yaw_rate),
		cmocka_unit_test(the_coupling_step_with_outside_servos_is_swim_step),
		cmocka_unit_test(four_arms_on_the_rail_swim_as_the_mirrored_pairs),
		cmocka_unit_test(stepping_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* The rowing stroke generator against models.md section 5. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "stroke.h"

#define EPS 1e-9

static struct stroke_params params(double amp, double f, double accel, double offset)
{
	return (struct stroke_params){.amplitude_deg = amp, .freq_hz = f, .accel_dps2 = accel,
				      .offset_deg = offset};
}

static void the_register_unit_and_the_mounting_sign(void **state)
{
	(void)state;
	assert_true(fabs(stroke_accel_from_reg(100) - 2145.77) < 1e-6);
	assert_true(stroke_accel_from_reg(0) == 0);
	assert_true(stroke_servo_deg(180, 1, 30) == 210);
	assert_true(stroke_servo_deg(180, -1, 30) == 150);
}

static void durations_and_the_spec_example(void **state)
{
	struct stroke_plan pl;
	struct stroke_params p = params(110, 1.0, stroke_accel_from_reg(100), 0);

	(void)state;
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	assert_true(fabs(pl.period_s - 1.0) < EPS);
	assert_true(fabs(pl.power.duration_s - 0.5) < EPS);
	assert_true(fabs(pl.recovery.duration_s - 0.5) < EPS);
	/* models.md: t_a = 144 ms and v_c = 309 deg/s */
	assert_true(fabs(pl.power.ramp_s - 0.144) < 0.0005);
	assert_true(fabs(fabs(pl.power.cruise_dps) - 309) < 0.5);
	assert_true(pl.power.cruise_dps < 0 && pl.recovery.cruise_dps > 0);
	assert_false(pl.power.triangle);
	assert_true(pl.power.from_deg == 55 && pl.power.to_deg == -55);

	/* constant speed: 120 deg in 0.5 s is 240 deg/s, no ramp */
	p = params(120, 1.0, 0, 0);
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	assert_true(pl.power.ramp_s == 0);
	assert_true(fabs(pl.power.cruise_dps + 240) < EPS);
}

static void offset_shortens_the_power_stroke(void **state)
{
	struct stroke_plan pl;
	struct stroke_params p = params(110, 1.0, 0, 20);
	struct stroke_sample s;

	(void)state;
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	/* T_p = T (180 - 20)/360 = 0.444 s, T_r = 0.556 s (the time-based (444, 0), (556, 0)) */
	assert_true(fabs(pl.power.duration_s - 160.0 / 360) < EPS);
	assert_true(fabs(pl.recovery.duration_s - 200.0 / 360) < EPS);
	stroke_eval(&pl, 160.0 / 360, &s);
	assert_int_equal(s.phase, STROKE_RECOVERY);
	assert_true(fabs(s.pos_deg + 55) < 1e-6);
	stroke_eval(&pl, 160.0 / 360 - 1e-6, &s);
	assert_int_equal(s.phase, STROKE_POWER);
	/* 0.5 s into the cycle the recovery has begun: at constant speed 110/0.5556 deg/s */
	stroke_eval(&pl, 0.5, &s);
	assert_true(fabs(s.pos_deg - (-55 + 110 / (200.0 / 360) * (0.5 - 160.0 / 360))) < 1e-6);
	/* a negative offset lengthens it */
	p.offset_deg = -20;
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	assert_true(fabs(pl.power.duration_s - 200.0 / 360) < EPS);
}

static void the_triangle_fallback_is_flagged(void **state)
{
	struct stroke_plan pl;
	/* 4 theta / T_s^2 = 4 * 120 / 0.25 = 1920 deg/s^2: 1900 cannot, 1920 just can */
	struct stroke_params p = params(120, 1.0, 1900, 0);
	struct stroke_sample s;

	(void)state;
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	assert_true(pl.power.triangle && pl.recovery.triangle);
	assert_true(fabs(pl.power.ramp_s - 0.25) < EPS);
	assert_true(fabs(fabs(pl.power.cruise_dps) - 480) < EPS);
	stroke_eval(&pl, 0.25, &s);
	assert_true(s.triangle);
	assert_true(fabs(s.pos_deg) < 1e-9); /* the middle of the swing at mid-stroke */
	stroke_eval(&pl, 0.5, &s);
	assert_true(fabs(s.pos_deg + 60) < 1e-9); /* and still arrives */

	p.accel_dps2 = 1920.0001;
	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	assert_false(pl.power.triangle);
}

/* The pure form: continuous in position everywhere, velocity zero at the ends with accel. */
static void boundaries_are_continuous(void **state)
{
	const struct stroke_params cases[] = {params(110, 1.0, 2145.77, 0), params(60, 0.3, 2145.77, 10),
					      params(120, 1.0, 0, 20), params(90, 0.7, 1000, -15)};

	(void)state;
	for (size_t k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
		struct stroke_plan pl;
		struct stroke_sample s, prev;
		double dt = 1e-4, vmax = 0;

		assert_int_equal(stroke_plan(&cases[k], &pl, NULL), 0);
		vmax = fmax(fabs(pl.power.cruise_dps), fabs(pl.recovery.cruise_dps));
		stroke_eval(&pl, 0, &prev);
		assert_true(fabs(prev.pos_deg - cases[k].amplitude_deg / 2) < 1e-9);
		assert_int_equal(prev.stroke, 1);
		for (long i = 1; i < lround(3 * pl.period_s / dt); i++) {
			stroke_eval(&pl, i * dt, &s);
			assert_true(fabs(s.pos_deg - prev.pos_deg) <= vmax * dt * (1 + 1e-6));
			assert_true(s.pos_deg <= cases[k].amplitude_deg / 2 + 1e-9);
			assert_true(s.pos_deg >= -cases[k].amplitude_deg / 2 - 1e-9);
			if (cases[k].accel_dps2 > 0) /* no velocity step either */
				assert_true(fabs(s.vel_dps - prev.vel_dps) <=
					    cases[k].accel_dps2 * dt * (1 + 1e-6) + 1e-9);
			prev = s;
		}
		assert_int_equal(prev.stroke, 6);
	}
}

static void bad_parameters_are_refused(void **state)
{
	struct stroke_plan pl = {.period_s = 42};
	const char *why = NULL;
	const struct stroke_params bad[] = {
		params(0, 1, 0, 0),     params(181, 1, 0, 0),   params(NAN, 1, 0, 0),
		params(90, 0, 0, 0),    params(90, 5.01, 0, 0), params(90, INFINITY, 0, 0),
		params(90, 1, -1, 0),   params(90, 1, INFINITY, 0), params(90, 1, 0, 180),
		params(90, 1, 0, -180), params(90, 1, 0, NAN),
	};

	(void)state;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		why = NULL;
		assert_int_equal(stroke_plan(&bad[k], &pl, &why), -EINVAL);
		assert_non_null(why);
		assert_true(pl.period_s == 42); /* untouched */
	}
	struct stroke_params c = params(90, 1, 0, 0);

	c.centre_deg = 91;
	assert_int_equal(stroke_plan(&c, &pl, &why), -EINVAL);
	assert_non_null(strstr(why, "centre_deg"));
}

/* Run a generator at 1 kHz, checking that the position never jumps. */
struct run {
	double t;
	struct stroke_sample s;
	double max_step_deg;
};

static void run_until(struct stroke_gen *g, struct run *r, double t_end)
{
	while (r->t < t_end - 1e-12) {
		double before = r->s.pos_deg;

		r->t += 0.001;
		stroke_gen_step(g, r->t, &r->s);
		r->max_step_deg = fmax(r->max_step_deg, fabs(r->s.pos_deg - before));
	}
}

static void the_generator_starts_and_stops_without_a_jump(void **state)
{
	struct stroke_gen g;
	struct stroke_params p = params(110, 1.0, 2145.77, 0);
	struct run r = {0};

	(void)state;
	stroke_gen_init(&g, NULL, 0); /* homed at the centre */
	stroke_gen_step(&g, 0, &r.s);
	assert_int_equal(r.s.phase, STROKE_STOPPED);
	assert_int_equal(stroke_gen_start(&g, &p, 0, NULL), 0);
	assert_int_equal(stroke_gen_start(&g, &p, 0, NULL), -EBUSY);

	/* approach 0 -> 55 deg at 60 deg/s, 600 deg/s^2: 55/60 + 0.1 = 1.0167 s */
	run_until(&g, &r, 1.0);
	assert_int_equal(r.s.phase, STROKE_APPROACH);
	run_until(&g, &r, 1.017);
	assert_int_equal(r.s.phase, STROKE_POWER);
	assert_int_equal(r.s.stroke, 1);
	/* then the cycles of the pure form, shifted by the approach */
	struct stroke_plan pl;
	struct stroke_sample ref;
	double t0 = 55.0 / 60 + 0.1;

	assert_int_equal(stroke_plan(&p, &pl, NULL), 0);
	for (int i = 0; i < 3000; i++) {
		run_until(&g, &r, r.t + 0.001);
		stroke_eval(&pl, r.t - t0, &ref);
		assert_true(fabs(r.s.pos_deg - ref.pos_deg) < 1e-6);
		assert_int_equal(r.s.phase, ref.phase);
	}
	/* stop mid-stroke: the stroke finishes, then home to the centre */
	run_until(&g, &r, t0 + 4.25); /* a quarter into the cycle: power stroke */
	assert_int_equal(r.s.phase, STROKE_POWER);
	stroke_gen_stop(&g);
	assert_int_equal(stroke_gen_set(&g, &p, NULL), -EAGAIN);
	run_until(&g, &r, t0 + 4.499);
	assert_int_equal(r.s.phase, STROKE_POWER);
	run_until(&g, &r, t0 + 4.502);
	assert_int_equal(r.s.phase, STROKE_HOMING);
	run_until(&g, &r, t0 + 6);
	assert_int_equal(r.s.phase, STROKE_STOPPED);
	assert_true(fabs(r.s.pos_deg) < 1e-9);
	assert_true(r.s.vel_dps == 0);
	/* the largest 1 ms step anywhere: under v_c * 1 ms (309 deg/s) */
	assert_true(r.max_step_deg <= 0.310);
	/* and it can start again */
	assert_int_equal(stroke_gen_start(&g, &p, r.t, NULL), 0);
}

static void new_parameters_wait_for_the_stroke_boundary(void **state)
{
	struct stroke_gen g;
	struct stroke_params a = params(120, 1.0, 0, 0), b = params(60, 0.5, 2145.77, 10);
	struct stroke_params bad = params(60, 0.5, 0, 200);
	struct run r = {0};
	const char *why = NULL;

	(void)state;
	stroke_gen_init(&g, NULL, 60); /* already at +A/2: no approach */
	assert_int_equal(stroke_gen_start(&g, &a, 0, NULL), 0);
	stroke_gen_step(&g, 0, &r.s);
	assert_true(r.s.pos_deg == 60);
	run_until(&g, &r, 0.1);
	assert_int_equal(r.s.phase, STROKE_POWER);
	assert_true(fabs(r.s.pos_deg - (60 - 240 * 0.1)) < 1e-6);

	/* a bad set changes nothing */
	assert_int_equal(stroke_gen_set(&g, &bad, &why), -EINVAL);
	assert_non_null(why);
	assert_int_equal(stroke_gen_set(&g, &b, NULL), 0);
	/* the rest of the power stroke is a's */
	run_until(&g, &r, 0.4);
	assert_true(fabs(r.s.pos_deg - (60 - 240 * 0.4)) < 1e-6);
	/* at 0.5 s a's power stroke ended at -60; b's recovery runs -60 -> +30 in
	 * b's T_r = 2 (180 + 10)/360 = 1.0556 s */
	run_until(&g, &r, 0.5 + 1.0556 - 0.002);
	assert_int_equal(r.s.phase, STROKE_RECOVERY);
	assert_int_equal(r.s.stroke, 2);
	run_until(&g, &r, 0.5 + 1.0556 + 0.002);
	assert_int_equal(r.s.phase, STROKE_POWER);
	assert_int_equal(r.s.stroke, 3);
	assert_true(fabs(r.s.pos_deg - 30) < 0.01);
	/* from here on b's own swing: +30 -> -30 in T_p = 2 * 170/360 */
	run_until(&g, &r, 0.5 + 2.0 / 360 * 190 + 2.0 / 360 * 170);
	assert_true(fabs(r.s.pos_deg + 30) < 1e-3);
	assert_true(r.max_step_deg <= 0.241);
}

static void a_zero_length_approach_and_stop_when_stopped(void **state)
{
	struct stroke_gen g;
	struct stroke_params p = params(90, 1.0, 0, 0);
	struct stroke_sample s;

	(void)state;
	stroke_gen_init(&g, NULL, 45);
	stroke_gen_stop(&g); /* nothing to stop */
	assert_int_equal(stroke_gen_set(&g, &p, NULL), -EAGAIN);
	assert_int_equal(stroke_gen_start(&g, &p, 10, NULL), 0);
	stroke_gen_step(&g, 10, &s);
	assert_int_equal(s.phase, STROKE_POWER);
	assert_true(s.pos_deg == 45);
	/* a time jump of many cycles (an overrun) advances in bounded work */
	stroke_gen_step(&g, 1e6, &s);
	assert_true(s.pos_deg >= -45 - 1e-9 && s.pos_deg <= 45 + 1e-9);
}

/*
 * A rowing session at 1 kHz: the generator approaching, rowing, taking new
 * parameters at a boundary (and refusing bad ones), refusing a second
 * start, stopping and homing, started again; a time jump; the pure form
 * and the move helpers alongside. No allocator call on any of it.
 */
static void rowing_and_planning_never_allocates(void **state)
{
	struct stroke_params a = params(110, 1.0, stroke_accel_from_reg(100), 0);
	struct stroke_params b = params(80, 0.6, 0, 20), bad = params(NAN, 1, 0, 0);
	struct stroke_gen g;
	struct stroke_plan pl;
	struct stroke_sample s, ref;
	struct stroke_move mv;
	const char *why = NULL;
	double sum = 0, pos, vel;
	unsigned phases = 0;

	(void)state;
	stroke_gen_init(&g, NULL, 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	(void)stroke_gen_start(&g, &a, 0, &why);
	(void)stroke_gen_start(&g, &a, 0, &why); /* -EBUSY */
	for (int ms = 1; ms <= 30000; ms++) {
		double t = ms / 1000.0;

		if (ms == 8000) {
			(void)stroke_gen_set(&g, &bad, &why);
			(void)stroke_gen_set(&g, &b, &why);
		}
		if (ms == 16000)
			stroke_gen_stop(&g);
		if (ms == 22000)
			(void)stroke_gen_start(&g, &b, t, &why);
		stroke_gen_step(&g, t, &s);
		phases |= 1u << s.phase;
		sum += stroke_servo_deg(180, -1, s.pos_deg) + s.vel_dps;
		(void)stroke_plan(&b, &pl, &why);
		stroke_eval(&pl, t, &ref);
		stroke_move_limited(ref.pos_deg, s.pos_deg, 60, 600, &mv);
		stroke_move_eval(&mv, 0.001, &pos, &vel);
		sum += ref.pos_deg + pos + vel + stroke_accel_from_reg((uint32_t)ms % 100);
	}
	stroke_gen_step(&g, 1e6, &s); /* an overrun's time jump */
	assert_int_equal(aalr_nomalloc_end(), 0);
	/* every phase was seen: stopped, approach, power, recovery, homing */
	assert_int_equal(phases, 0x1f);
	assert_true(isfinite(sum));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_register_unit_and_the_mounting_sign),
		cmocka_unit_test(durations_and_the_spec_example),
		cmocka_unit_test(offset_shortens_the_power_stroke),
		cmocka_unit_test(the_triangle_fallback_is_flagged),
		cmocka_unit_test(boundaries_are_continuous),
		cmocka_unit_test(bad_parameters_are_refused),
		cmocka_unit_test(the_generator_starts_and_stops_without_a_jump),
		cmocka_unit_test(new_parameters_wait_for_the_stroke_boundary),
		cmocka_unit_test(a_zero_length_approach_and_stop_when_stopped),
		cmocka_unit_test(rowing_and_planning_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

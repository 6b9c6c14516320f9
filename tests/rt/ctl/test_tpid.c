/* SPDX-License-Identifier: MIT */
/*
 * The thermal PID on a lumped first-order plant (C dT/dt = P duty - h (T -
 * Ta); the VSJ model with its gallium plateau is models/thermal's, a later
 * slice): reach and hold, anti-windup against a naive PID, no derivative
 * kick, the ramp, and the duty realised by time-proportioning.
 */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tpid.h"

struct plant {
	double t_c, c_j_per_k, p_w, h_w_per_k, ambient_c;
};

static void plant_step(struct plant *pl, double duty, double dt)
{
	pl->t_c += (pl->p_w * duty - pl->h_w_per_k * (pl->t_c - pl->ambient_c)) / pl->c_j_per_k * dt;
}

static struct tpid_config config(void)
{
	return (struct tpid_config){
		.kp = 0.25, .ki = 0.004, .kd = 1.0, .d_filter_s = 1.0, .out_min = 0, .out_max = 1,
		.window_ns = 1000000000, .min_on_ns = 0, .min_off_ns = 0,
		.target_min_c = 0, .target_max_c = 50,
	};
}

static void init_refuses_nonsense(void **state)
{
	struct tpid p;
	struct tpid_config c = config();

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	c.kp = -1;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.out_max = 1.5;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.out_min = 0.8;
	c.out_max = 0.2;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.min_on_ns = 600000000;
	c.min_off_ns = 600000000;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.window_ns = 0;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.kp = NAN;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.ki = INFINITY;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.out_max = NAN;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.target_max_c = NAN;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.target_min_c = -INFINITY;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
	c = config();
	c.target_min_c = 60;
	assert_int_equal(tpid_init(&p, &c), -EINVAL);
}

/* Issue 11: +Inf or 100 degC heated at full power, -5 or -Inf turned the
 * heater off; now each is refused with its reason and the target stays. */
static void a_target_outside_the_range_is_refused_and_the_old_one_kept(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY, 100, 50.001, -5, -0.001};
	struct tpid_config c = config();
	struct tpid p;
	const char *why = NULL;

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 40, &why), 0);
	assert_null(why);
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		why = NULL;
		assert_int_equal(tpid_set_target(&p, bad[k], &why), -EINVAL);
		assert_non_null(why);
		assert_true(p.target_c == 40);
	}
	assert_int_equal(tpid_set_target(&p, NAN, NULL), -EINVAL);
	assert_string_equal((tpid_set_target(&p, INFINITY, &why), why), "target not a finite number");
	assert_string_equal((tpid_set_target(&p, 100, &why), why), "target above target_max_c");
	assert_string_equal((tpid_set_target(&p, -5, &why), why), "target below target_min_c");
	assert_int_equal(tpid_set_target(&p, 50, NULL), 0);
	assert_int_equal(tpid_set_target(&p, 0, NULL), 0);
	assert_true(tpid_step(&p, 20, 0.1) == 0);
}

/* Issue 11: a NaN measurement (or step) used to leave the integral and the
 * duty NaN for good, and the duty's cast to int64_t in tpid_output() was
 * undefined. Now the step is refused (duty 0, heater off) and nothing is
 * poisoned: the next good step gives exactly what it would have. */
static void a_nan_measurement_never_poisons_the_state(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY};
	struct tpid_config c = config();
	struct tpid p, ref;

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 40, NULL), 0);
	(void)tpid_step(&p, 20, 0.1);
	(void)tpid_step(&p, 20.5, 0.1);
	ref = p;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_true(tpid_step(&p, bad[k], 0.1) == 0);
		assert_true(tpid_terms(&p)->duty == 0);
		assert_false(tpid_output(&p, 0)); /* off, and no undefined cast */
		assert_true(tpid_step(&p, 21, bad[k]) == 0);
		assert_true(p.integral == ref.integral && p.last_meas_c == ref.last_meas_c &&
			    p.d_filtered == ref.d_filtered);
	}
	assert_int_equal(tpid_reset(&p, NAN, 0.5), -EINVAL);
	assert_int_equal(tpid_reset(&p, 20, INFINITY), -EINVAL);
	assert_true(p.integral == ref.integral);
	{
		double a = tpid_step(&p, 21, 0.1), b = tpid_step(&ref, 21, 0.1);

		assert_true(isfinite(a) && a == b && a > 0);
	}
	/* A duty forced to NaN or beyond the range still gives a defined line. */
	p.terms.duty = NAN;
	p.window_open = false;
	assert_false(tpid_output(&p, 5000000000));
	p.terms.duty = 1e300;
	p.window_open = false;
	assert_true(tpid_output(&p, 7000000000));
}

/* 10 -> 40 degC in air: full power would take ~107 s; overshoot <= 1 degC,
 * within 0.2 degC after 10 minutes. */
static void reaches_and_holds_the_target(void **state)
{
	struct plant pl = {10, 30, 10, 0.1, 10};
	struct tpid_config c = config();
	struct tpid p;
	double peak = 0;

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 40, NULL), 0);
	for (int i = 0; i < 9000; i++) {
		double duty = tpid_step(&p, pl.t_c, 0.1);

		assert_true(duty >= 0 && duty <= 1);
		plant_step(&pl, duty, 0.1);
		peak = pl.t_c > peak ? pl.t_c : peak;
	}
	assert_true(peak <= 41.0);
	assert_true(fabs(pl.t_c - 40) < 0.2);
	/* Holding takes h (T - Ta) / P = 0.3 of full power. */
	assert_true(fabs(tpid_terms(&p)->duty - 0.3) < 0.02);
}

/* A heater too weak for the target (full power tops out at 30 degC, like
 * the joints in 20 degC water): it saturates without winding up, and comes
 * off full power at once when the target drops below reach. */
static void saturates_without_windup(void **state)
{
	struct plant a = {20, 30, 1, 0.1, 20}, b = a;
	struct tpid_config c = config();
	struct tpid p;
	double naive_i = 0;
	int t_ours = -1, t_naive = -1;

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 40, NULL), 0);
	for (int i = 0; i < 20000; i++) { /* 2000 s saturated */
		double err = 40 - b.t_c, naive;

		plant_step(&a, tpid_step(&p, a.t_c, 0.1), 0.1);
		naive_i += c.ki * err * 0.1;
		naive = fmin(1, fmax(0, c.kp * err + naive_i));
		plant_step(&b, naive, 0.1);
	}
	assert_true(tpid_terms(&p)->saturated);
	assert_true(tpid_terms(&p)->i <= 1.0);
	assert_int_equal(tpid_set_target(&p, 25, NULL), 0);
	for (int i = 0; i < 20000 && (t_ours < 0 || t_naive < 0); i++) {
		double err = 25 - b.t_c, naive;

		if (tpid_step(&p, a.t_c, 0.1) < 0.99 && t_ours < 0)
			t_ours = i;
		naive_i += c.ki * err * 0.1;
		naive = fmin(1, fmax(0, c.kp * err + naive_i));
		if (naive < 0.99 && t_naive < 0)
			t_naive = i;
		plant_step(&b, naive, 0.1);
	}
	assert_true(t_ours >= 0 && t_ours < 10);  /* within a second */
	/* The naive one keeps heating for over 100 s (here: all 2000 s). */
	assert_true(t_naive < 0 || t_naive > 1000);
}

static void a_setpoint_step_gives_no_derivative_kick(void **state)
{
	struct tpid_config c = config();
	struct tpid p;

	(void)state;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 30, NULL), 0);
	tpid_step(&p, 30, 0.1);
	assert_int_equal(tpid_set_target(&p, 35, NULL), 0);
	tpid_step(&p, 30, 0.1);
	assert_true(tpid_terms(&p)->d == 0);
	assert_true(fabs(tpid_terms(&p)->p - 0.25 * 5) < 1e-12);
}

static void the_setpoint_ramps(void **state)
{
	struct tpid_config c = config();
	struct tpid p;

	(void)state;
	c.ramp_c_per_s = 0.5;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(tpid_set_target(&p, 20, NULL), 0);
	tpid_step(&p, 20, 0.1);
	assert_int_equal(tpid_set_target(&p, 40, NULL), 0);
	for (int i = 0; i < 100; i++)
		tpid_step(&p, 20, 0.1);
	assert_true(fabs(tpid_terms(&p)->setpoint_c - 25) < 1e-9);
	for (int i = 0; i < 1000; i++)
		tpid_step(&p, 20, 0.1);
	assert_true(tpid_terms(&p)->setpoint_c == 40);
}

/* Duty 0.3 over a 1 s window at a 2 ms loop: 150 cycles on, then off. */
static void the_duty_is_realised_within_one_window(void **state)
{
	struct tpid_config c = config();
	struct tpid p;
	int on = 0, first_off = -1;

	(void)state;
	c.kp = 0;
	c.kd = 0;
	c.ki = 0;
	assert_int_equal(tpid_init(&p, &c), 0);
	tpid_reset(&p, 20, 0.3);
	tpid_step(&p, 20, 0.1);
	assert_true(fabs(tpid_terms(&p)->duty - 0.3) < 1e-12);
	for (int k = 0; k < 500; k++) {
		bool v = tpid_output(&p, (int64_t)k * 2000000);

		on += v;
		if (!v && first_off < 0)
			first_off = k;
	}
	assert_int_equal(on, 150);
	assert_int_equal(first_off, 150); /* one pulse at the window's start */
	/* Next window, same duty; the windows follow each other exactly. */
	on = 0;
	for (int k = 500; k < 1000; k++)
		on += tpid_output(&p, (int64_t)k * 2000000);
	assert_int_equal(on, 150);
}

static void short_pulses_and_gaps_are_dropped(void **state)
{
	struct tpid_config c = config();
	struct tpid p;
	int on = 0;

	(void)state;
	c.kp = c.ki = c.kd = 0;
	c.min_on_ns = 50000000;
	c.min_off_ns = 50000000;
	assert_int_equal(tpid_init(&p, &c), 0);
	tpid_reset(&p, 20, 0.02); /* 20 ms: under the minimum on-time */
	tpid_step(&p, 20, 0.1);
	for (int k = 0; k < 500; k++)
		on += tpid_output(&p, (int64_t)k * 2000000);
	assert_int_equal(on, 0);
	tpid_reset(&p, 20, 0.97); /* a 30 ms gap: under the minimum off-time */
	tpid_step(&p, 20, 0.1);
	on = 0;
	for (int k = 500; k < 1000; k++)
		on += tpid_output(&p, (int64_t)k * 2000000);
	assert_int_equal(on, 500);
}

/* Ten minutes of a heat-up and hold: the PID at 100 ms, the heater line
 * every 1 ms RT cycle, a target change, the terms read for telemetry and a
 * bumpless restart, with no allocator call. */
static void stepping_and_switching_never_allocates(void **state)
{
	struct plant pl = {10, 30, 10, 0.1, 10};
	struct tpid_config c = config();
	struct tpid p;
	double duty = 0, sum = 0;
	unsigned on = 0;

	(void)state;
	c.ramp_c_per_s = 0.5;
	c.min_on_ns = 20000000;
	c.min_off_ns = 20000000;
	assert_int_equal(tpid_init(&p, &c), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	assert_int_equal(tpid_set_target(&p, 40, NULL), 0);
	for (int64_t ms = 0; ms < 600000; ms++) {
		if (ms % 100 == 0) {
			duty = tpid_step(&p, pl.t_c, 0.1);
			sum += tpid_terms(&p)->p + tpid_terms(&p)->i + tpid_terms(&p)->d;
		}
		if (ms == 300000)
			assert_int_equal(tpid_set_target(&p, 35, NULL), 0);
		if (ms == 450000)
			tpid_reset(&p, pl.t_c, duty);
		if (ms == 460000) {
			const char *why;

			assert_int_equal(tpid_set_target(&p, NAN, &why), -EINVAL);
			(void)tpid_step(&p, NAN, 0.1);
		}
		on += tpid_output(&p, ms * 1000000);
		plant_step(&pl, duty, 0.001);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(on > 0 && on < 600000); /* it heated, and not always */
	assert_true(isfinite(sum));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(init_refuses_nonsense),
		cmocka_unit_test(a_target_outside_the_range_is_refused_and_the_old_one_kept),
		cmocka_unit_test(a_nan_measurement_never_poisons_the_state),
		cmocka_unit_test(reaches_and_holds_the_target),
		cmocka_unit_test(saturates_without_windup),
		cmocka_unit_test(a_setpoint_step_gives_no_derivative_kick),
		cmocka_unit_test(the_setpoint_ramps),
		cmocka_unit_test(the_duty_is_realised_within_one_window),
		cmocka_unit_test(short_pulses_and_gaps_are_dropped),
		cmocka_unit_test(stepping_and_switching_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

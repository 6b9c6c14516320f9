/* SPDX-License-Identifier: MIT */
/* The rail body model against its closed-form limits. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "body.h"

static void a_steady_force_reaches_the_drag_balance(void **state)
{
	struct body_rail b;

	(void)state;
	body_rail_init(&b, NULL);
	/* 0.1 N against 1/2 * 1000 * 0.12 * V^2: V = sqrt(0.1 / 60) = 40.8 mm/s */
	for (int i = 0; i < 60000; i++)
		body_rail_step(&b, 0.1, 0.001);
	assert_true(fabs(b.v_mps - sqrt(0.1 / 60)) < 1e-6);
	assert_true(fabs(body_rail_terminal_mps(&b.p, 0.1) - sqrt(0.1 / 60)) < 1e-9);
	assert_true(fabs(body_rail_terminal_mps(&b.p, -0.1) + sqrt(0.1 / 60)) < 1e-9);
	assert_true(b.x_m > 0);
}

static void the_first_step_accelerates_the_added_mass(void **state)
{
	struct body_rail b;

	(void)state;
	body_rail_init(&b, NULL);
	body_rail_step(&b, 1.0, 0.001);
	/* m (1 + C_a) = 3.52 kg */
	assert_true(fabs(b.a_mps2 - 1.0 / 3.52) < 1e-12);
	assert_true(fabs(b.v_mps - 1.0 / 3.52 * 0.001) < 1e-15);
	assert_true(fabs(b.x_m - 1.0 / 3.52 * 1e-6) < 1e-18); /* semi-implicit */
}

static void coasting_follows_the_quadratic_decay(void **state)
{
	struct body_rail b;
	const double k = 0.5 * 1000 * 0.12 / 3.52, v0 = 0.3;

	(void)state;
	body_rail_init(&b, NULL);
	b.v_mps = v0;
	for (int i = 0; i < 1000; i++)
		body_rail_step(&b, 0, 0.0001);
	/* dv/dt = -k v^2: v(t) = v0 / (1 + k v0 t) at t = 0.1 s */
	double want = v0 / (1 + k * v0 * 0.1);

	assert_true(fabs(b.v_mps - want) < 1e-3 * want);
}

static void friction_holds_a_small_force(void **state)
{
	struct body_params p;
	struct body_rail b;

	(void)state;
	body_params_default(&p);
	p.coulomb_n = 0.05;
	body_rail_init(&b, &p);
	for (int i = 0; i < 20000; i++)
		body_rail_step(&b, 0.02, 0.001);
	/* below F_c the body creeps inside the tanh band only */
	assert_true(b.v_mps > 0 && b.v_mps < 0.002);
	assert_true(fabs(body_rail_terminal_mps(&p, 0.02) - 0.002 * atanh(0.4)) < 1e-4);
	/* a NaN force counts as none, a bad step is ignored: nothing becomes NaN */
	double v = b.v_mps;

	body_rail_step(&b, NAN, 0.001);
	assert_true(isfinite(b.v_mps) && b.v_mps <= v);
	body_rail_step(&b, 1.0, -1);
	body_rail_step(&b, 1.0, NAN);
	assert_true(isfinite(b.x_m));
}

static void planar_body_surges_like_the_rail_and_turns_under_a_moment(void **state)
{
	struct body_planar b;
	struct body_rail r;
	const double dt = 0.001;

	(void)state;
	body_planar_init(&b, NULL);
	body_rail_init(&r, NULL);
	for (int k = 0; k < 3000; k++) {
		body_planar_step(&b, 1.5, 0, 0, dt);
		body_rail_step(&r, 1.5, dt);
	}
	assert_true(b.u_mps == r.v_mps);
	assert_true(b.x_m == r.x_m);
	assert_true(b.v_mps == 0 && b.y_m == 0 && b.psi_rad == 0);
	/* a pure moment from rest: r = M t / I_z exactly, no translation */
	body_planar_init(&b, NULL);
	for (int k = 0; k < 1000; k++)
		body_planar_step(&b, 0, 0, 0.03, dt);
	assert_true(fabs(b.r_rad_s - 0.03 * 1.0 / 0.15) < 1e-12);
	assert_true(b.u_mps == 0 && b.v_mps == 0);
	/* spinning while coasting without drag: with the same added mass both
	 * ways no lateral force arises, so the track stays straight in the pool
	 * while the body turns under it (drag, quadratic per body axis, would
	 * bend it) */
	struct body_planar_params np;

	body_planar_params_default(&np);
	np.surge.drag_area_m2 = np.sway_drag_area_m2 = 0;
	body_planar_init(&b, &np);
	b.u_mps = 0.1;
	b.r_rad_s = 0.5;
	for (int k = 0; k < 2000; k++)
		body_planar_step(&b, 0, 0, 0, dt);
	assert_true(fabs(b.psi_rad - 1.0) < 1e-9);
	assert_true(fabs(b.x_m - 0.2) < 1e-3);
	assert_true(fabs(b.y_m) < 1e-3 * b.x_m);
	assert_true(fabs(b.u_mps * cos(b.psi_rad) - b.v_mps * sin(b.psi_rad) - 0.1) < 1e-3 * 0.1);
	assert_true(fabs(b.u_mps * sin(b.psi_rad) + b.v_mps * cos(b.psi_rad)) < 1e-3 * 0.1);
	/* a non-finite force changes nothing but time */
	struct body_planar before = b;

	body_planar_step(&b, NAN, 0, 0, dt);
	assert_true(b.u_mps <= before.u_mps + 1e-12);
	assert_true(isfinite(b.x_m) && isfinite(b.u_mps));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(a_steady_force_reaches_the_drag_balance),
		cmocka_unit_test(the_first_step_accelerates_the_added_mass),
		cmocka_unit_test(coasting_follows_the_quadratic_decay),
		cmocka_unit_test(friction_holds_a_small_force),
		cmocka_unit_test(planar_body_surges_like_the_rail_and_turns_under_a_moment),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

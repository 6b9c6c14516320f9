/* SPDX-License-Identifier: MIT */
/*
 * The VSPM hydro model against independent numerics: the element integrals
 * against Simpson quadrature; one arm's forces against a brute-force sum
 * over the arm's points, whose velocities come from differencing their
 * positions; the paddle's switch timing.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "hydro.h"

/* Composite Simpson with n (even) panels, split at the sign change so it
 * stays accurate there too. */
static void simpson(double a, double b, double l, double *i0, double *i1)
{
	const int n = 20000;
	double cut[3] = {0, l, l};
	int parts = 1;

	*i0 = *i1 = 0;
	if (b != 0 && a * (a + b * l) < 0) {
		cut[1] = -a / b;
		parts = 2;
	}
	for (int p = 0; p < parts; p++) {
		double lo = cut[p], hi = cut[p + 1], h = (hi - lo) / n;

		for (int k = 0; k <= n; k++) {
			double beta = lo + k * h, x = a + b * beta;
			double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);

			*i0 += w * x * fabs(x) * h / 3;
			*i1 += w * beta * x * fabs(x) * h / 3;
		}
	}
}

static void check(double a, double b, double l)
{
	struct hydro_integrals got;
	double i0, i1;

	hydro_element_integrals(a, b, l, &got);
	simpson(a, b, l, &i0, &i1);
	double s0 = fmax(fabs(i0), 1e-12), s1 = fmax(fabs(i1), 1e-12);

	if (fabs(got.i0 - i0) > 1e-9 * s0 + 1e-15 || fabs(got.i1 - i1) > 1e-9 * s1 + 1e-15)
		fail_msg("a %g b %g l %g: i0 %.12g vs %.12g, i1 %.12g vs %.12g", a, b, l, got.i0, i0,
			 got.i1, i1);
}

static void same_sign_elements_are_exact(void **state)
{
	(void)state;
	check(0.3, 1.2, 0.05);
	check(-0.3, -1.2, 0.05);
	check(0.5, -2.0, 0.09);  /* falls to 0.32, stays positive */
	check(0.2, 0, 0.09);     /* uniform flow */
	check(0, 3.0, 0.05);     /* starts at zero */
	check(-1e-3, -4.0, 0.03);
}

static void a_sign_change_inside_the_element(void **state)
{
	(void)state;
	check(0.3, -10.0, 0.05);  /* zero at 30 mm */
	check(-0.1, 4.0, 0.09);   /* zero at 25 mm */
	check(1e-4, -1.0, 0.05);  /* zero near the start */
	check(-0.0499, 1.0, 0.05); /* zero near the end */
	/* 3-point Gauss would be wrong here: the closed form is not a fallback
	 * that happens to agree */
	struct hydro_integrals g;

	hydro_element_integrals(0.3, -10.0, 0.05, &g);
	const double r = sqrt(0.6), l = 0.05, nodes[3] = {l * (1 - r) / 2, l / 2, l * (1 + r) / 2};
	const double w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
	double gauss = 0;

	for (int k = 0; k < 3; k++) {
		double x = 0.3 - 10.0 * nodes[k];

		gauss += w[k] * l * x * fabs(x);
	}
	assert_true(fabs(gauss - g.i0) > 1e-3 * fabs(g.i0));
}

static void zero_flow_zero_force_and_antisymmetry(void **state)
{
	struct hydro_integrals p, m;

	(void)state;
	hydro_element_integrals(0, 0, 0.09, &p);
	assert_true(p.i0 == 0 && p.i1 == 0);
	hydro_element_integrals(0.25, -7.0, 0.06, &p);
	hydro_element_integrals(-0.25, 7.0, 0.06, &m);
	assert_true(fabs(p.i0 + m.i0) < 1e-15 && fabs(p.i1 + m.i1) < 1e-15);
}

/* A point of the arm (link 1..3, paddle = link 4 as the continuation of 3) at distance beta. */
static void arm_point(const struct hydro_params *p, int link, double beta, double y, double *px, double *py)
{
	int i = link > 3 ? 3 : link;

	if (link > 3)
		beta += p->link_len_m;
	*px = p->hub_m;
	*py = 0;
	for (int j = 1; j < i; j++) {
		*px += p->link_len_m * cos(j * y / 3);
		*py += p->link_len_m * sin(j * y / 3);
	}
	*px += beta * cos(i * y / 3);
	*py += beta * sin(i * y / 3);
}

/* Brute force: midpoint sums over every element with the velocity from finite differences. */
static void brute_force(const struct hydro_params *p, double kappa, const struct hydro_arm_motion *m,
			struct hydro_arm_force *out)
{
	const int n = 20000;
	const double dy = 1e-6;

	*out = (struct hydro_arm_force){0};
	for (int link = 1; link <= 4; link++) {
		int i = link > 3 ? 3 : link;
		double len = link > 3 ? p->paddle_len_m : p->link_len_m;
		double h = link > 3 ? kappa * p->paddle_width_m : p->link_width_m;
		double nx = -sin(i * m->y_rad / 3), ny = cos(i * m->y_rad / 3), db = len / n;

		for (int k = 0; k < n; k++) {
			double beta = (k + 0.5) * db, x, y, x1, y1, x0, y0;

			arm_point(p, link, beta, m->y_rad, &x, &y);
			arm_point(p, link, beta, m->y_rad + dy, &x1, &y1);
			arm_point(p, link, beta, m->y_rad - dy, &x0, &y0);
			double drx = (x1 - x0) / (2 * dy), dry = (y1 - y0) / (2 * dy);
			double vx = m->vx_mps - m->omega_rad_s * y + drx * m->ydot_rad_s;
			double vy = m->vy_mps + m->omega_rad_s * x + dry * m->ydot_rad_s;
			double vn = vx * nx + vy * ny;
			double f = -p->cn * p->rho_kg_m3 * h * fabs(vn) * vn * db; /* along n */

			out->fx_n += f * nx;
			out->fy_n += f * ny;
			out->qy_nm += f * (nx * drx + ny * dry);
			out->mz_nm += x * f * ny - y * f * nx;
			if (link == 4 && k == n / 2)
				out->vn_paddle_mps = vn;
		}
	}
}

static void near(double got, double want, double tol, const char *what)
{
	if (!(fabs(got - want) <= tol)) {
		fprintf(stderr, "%s: got %.9g want %.9g (tol %.3g)\n", what, got, want, tol);
		fail();
	}
}

static void arm_forces_match_the_brute_force_sum(void **state)
{
	struct hydro_params p;
	const struct hydro_arm_motion cases[] = {
		{.y_rad = 0, .ydot_rad_s = -4.0},                          /* straight, power stroke */
		{.y_rad = 0.9, .ydot_rad_s = 3.0},                         /* bent, recovery */
		{.y_rad = -0.8, .ydot_rad_s = -2.0, .vx_mps = 0.2, .vy_mps = 0.25},  /* with the body moving */
		{.y_rad = 0.3, .ydot_rad_s = 0.4, .vx_mps = -0.1, .vy_mps = 0.3},   /* sign changes along links */
		{.y_rad = -0.5, .ydot_rad_s = 1.5, .vy_mps = -0.1, .omega_rad_s = 0.7}, /* and yawing */
	};

	(void)state;
	hydro_params_default(&p);
	for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
		for (int kk = 0; kk < 2; kk++) {
			double kappa = kk ? 1.0 : p.kappa_recovery;
			struct hydro_arm_force got, want;

			hydro_arm_eval(&p, kappa, &cases[c], &got);
			brute_force(&p, kappa, &cases[c], &want);
			double scale = fabs(want.fx_n) + fabs(want.fy_n) + 1e-6;

			near(got.fx_n, want.fx_n, 1e-6 * scale, "fx");
			near(got.fy_n, want.fy_n, 1e-6 * scale, "fy");
			near(got.qy_nm, want.qy_nm, 1e-6 * scale, "qy");
			near(got.mz_nm, want.mz_nm, 1e-6 * scale, "mz");
			/* the midpoint sum samples the paddle's centre half a cell off */
			near(got.vn_paddle_mps, want.vn_paddle_mps, 1e-4 * (fabs(want.vn_paddle_mps) + 1e-3), "vn");
			near(hydro_paddle_vn(&p, &cases[c]), got.vn_paddle_mps, 1e-12, "paddle vn");
		}
	}
}

static void a_power_stroke_pushes_the_arm_along_plus_y(void **state)
{
	struct hydro_params p;
	struct hydro_arm_force f;
	struct hydro_arm_motion m = {.y_rad = 0, .ydot_rad_s = -1.0};

	(void)state;
	hydro_params_default(&p);
	/* at rest, bent or straight, the water does nothing */
	for (double y = -1.0; y <= 1.0; y += 0.5) {
		struct hydro_arm_motion still = {.y_rad = y};

		hydro_arm_eval(&p, 1.0, &still, &f);
		assert_true(f.fx_n == 0 && f.fy_n == 0 && f.qy_nm == 0 && f.mz_nm == 0 && f.vn_paddle_mps == 0);
	}
	hydro_arm_eval(&p, 1.0, &m, &f);
	assert_true(f.fy_n > 0);
	assert_true(f.qy_nm > 0); /* the water resists the swing */
	near(f.fx_n, 0, 1e-15, "straight arm: no axial force");
	/* the same stroke with the paddle folded pushes less; reversed, it pulls */
	struct hydro_arm_force r;

	hydro_arm_eval(&p, p.kappa_recovery, &m, &r);
	assert_true(r.fy_n > 0 && r.fy_n < f.fy_n);
	m.ydot_rad_s = 1.0;
	hydro_arm_eval(&p, 1.0, &m, &r);
	near(r.fy_n, -f.fy_n, 1e-12, "reversed");
	near(r.qy_nm, -f.qy_nm, 1e-12, "reversed q");
}

static void the_paddle_holds_then_ramps(void **state)
{
	struct hydro_params p;
	struct hydro_paddle pd;
	const double dt = 0.001;

	(void)state;
	hydro_params_default(&p);
	hydro_paddle_init(&pd, &p);
	assert_false(pd.power);
	near(pd.kappa, 0.36, 1e-15, "folded at rest");
	hydro_paddle_step(&pd, &p, 0.0, dt); /* v_n = 0 is not a power stroke */
	assert_false(pd.power);
	near(pd.kappa, 0.36, 1e-15, "still folded");
	/* the power stroke begins: 10 ms hold, then 90 ms linear to 1 */
	for (int k = 1; k <= 10; k++) {
		hydro_paddle_step(&pd, &p, -0.1, dt);
		near(pd.kappa, 0.36, 1e-12, "hold");
	}
	assert_true(pd.power);
	for (int k = 11; k <= 100; k++) {
		hydro_paddle_step(&pd, &p, -0.1, dt);
		near(pd.kappa, 0.36 + 0.64 * (k - 10) / 90.0, 1e-9, "ramp");
	}
	near(pd.kappa, 1.0, 1e-9, "open after 0.1 s");
	hydro_paddle_step(&pd, &p, -0.1, dt);
	near(pd.kappa, 1.0, 1e-15, "stays open");
	/* reversal mid-ramp: the new ramp starts from where kappa is */
	hydro_paddle_step(&pd, &p, 0.1, dt); /* target recovery, t = 1 ms */
	for (int k = 2; k <= 55; k++)
		hydro_paddle_step(&pd, &p, 0.1, dt);
	near(pd.kappa, 1.0 - 0.64 * 45 / 90.0, 1e-9, "half way down");
	for (int k = 1; k <= 10; k++) {
		hydro_paddle_step(&pd, &p, -0.1, dt);
		near(pd.kappa, 0.68, 1e-9, "hold at the reversal");
	}
	for (int k = 11; k <= 100; k++)
		hydro_paddle_step(&pd, &p, -0.1, dt);
	near(pd.kappa, 1.0, 1e-9, "back open");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(same_sign_elements_are_exact),
		cmocka_unit_test(a_sign_change_inside_the_element),
		cmocka_unit_test(zero_flow_zero_force_and_antisymmetry),
		cmocka_unit_test(arm_forces_match_the_brute_force_sum),
		cmocka_unit_test(a_power_stroke_pushes_the_arm_along_plus_y),
		cmocka_unit_test(the_paddle_holds_then_ramps),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* The element integrals of the VSPM hydro model against numerical quadrature. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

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

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(same_sign_elements_are_exact),
		cmocka_unit_test(a_sign_change_inside_the_element),
		cmocka_unit_test(zero_flow_zero_force_and_antisymmetry),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* VSPM hydrodynamics; see hydro.h and models.md section 6. */
#include "hydro.h"

#include <math.h>

static double sq_abs(double x)
{
	return x * fabs(x);
}

void hydro_element_integrals(double a, double b, double l, struct hydro_integrals *out)
{
	double u = a + b * l;

	if (a * u < 0 && b != 0) { /* the sign changes inside the element */
		double a2 = a * a * fabs(a), u2 = u * u * fabs(u);

		out->i0 = (u2 - a2) / (3 * b);
		out->i1 = ((u * u2 - a * a2) / 4 - a * (u2 - a2) / 3) / (b * b);
		return;
	}
	/* 3-point Gauss-Legendre on [0, l]: nodes l/2 (1 -+ sqrt(3/5)), weights 5/18, 8/18, 5/18 of l */
	const double r = sqrt(0.6);
	const double beta[3] = {l * (1 - r) / 2, l / 2, l * (1 + r) / 2};
	const double w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};

	out->i0 = out->i1 = 0;
	for (int k = 0; k < 3; k++) {
		double f = sq_abs(a + b * beta[k]) * w[k] * l;

		out->i0 += f;
		out->i1 += f * beta[k];
	}
}

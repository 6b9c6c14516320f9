/* SPDX-License-Identifier: MIT */
/* VSPM hydrodynamics: element integrals, one arm, the paddle (hydro.h, models.md 6). */
#include "hydro.h"

#include <math.h>

static double sq_abs(double x)
{
	return x * fabs(x);
}

/* Inlined into the arm's forces; hydro_element_integrals() is the public form. */
static inline void element_integrals(double a, double b, double l, struct hydro_integrals *out)
{
	double u = a + b * l;

	if (a * u < 0) { /* the sign changes inside the element (so b != 0) */
		double a2 = a * a * fabs(a), u2 = u * u * fabs(u), ib = 1.0 / b;

		out->i0 = (u2 - a2) * ib * (1.0 / 3);
		out->i1 = ((u * u2 - a * a2) * 0.25 - a * (u2 - a2) * (1.0 / 3)) * ib * ib;
		return;
	}
	/* Gauss-Legendre with 2 points is exact up to degree 3, and with one sign x|x| is
	 * +-x^2 (degree 2) and beta x|x| degree 3: nodes l/2 (1 -+ 1/sqrt 3), weights l/2 */
	const double r = 0.5773502691896257; /* 1/sqrt(3) */
	const double b0 = l * ((1 - r) / 2), b1 = l * ((1 + r) / 2);
	const double f0 = sq_abs(a + b * b0), f1 = sq_abs(a + b * b1);

	out->i0 = (f0 + f1) * (l * 0.5);
	out->i1 = (f0 * b0 + f1 * b1) * (l * 0.5);
}

void hydro_element_integrals(double a, double b, double l, struct hydro_integrals *out)
{
	element_integrals(a, b, l, out);
}

#define N_LINKS 3

/*
 * sin and cos of y/3. Within +-1.1 rad (a servo swing of +-189 deg: every
 * stroke) their Taylor series to x^19 and x^20, grouped in powers of x^4 to
 * keep the dependency chain short; the first terms left out are below 1e-17
 * there. libm beyond.
 */
static inline void sincos_(double x, double *s, double *c)
{
	if (!(fabs(x) <= 1.1)) {
		*s = sin(x);
		*c = cos(x);
		return;
	}
	const double x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8;
	/* sin x / x = sum_k (-1)^k x^2k / (2k+1)!, cos x = sum_k (-1)^k x^2k / (2k)! */
	const double s0 = 1.0 - x2 * (1.0 / 6);
	const double s1 = 1.0 / 120 - x2 * (1.0 / 5040);
	const double s2 = 1.0 / 362880 - x2 * (1.0 / 39916800);
	const double s3 = 1.0 / 6227020800.0 - x2 * (1.0 / 1307674368000.0);
	const double s4 = 1.0 / 355687428096000.0 - x2 * (1.0 / 121645100408832000.0);
	const double c0 = 1.0 - x2 * 0.5;
	const double c1 = 1.0 / 24 - x2 * (1.0 / 720);
	const double c2 = 1.0 / 40320 - x2 * (1.0 / 3628800);
	const double c3 = 1.0 / 479001600.0 - x2 * (1.0 / 87178291200.0);
	const double c4 = 1.0 / 20922789888000.0 - x2 * (1.0 / 6402373705728000.0) +
			  x4 * (1.0 / 2432902008176640000.0);

	*s = x * ((s0 + s1 * x4) + (s2 + s3 * x4) * x8 + s4 * x16);
	*c = (c0 + c1 * x4) + (c2 + c3 * x4) * x8 + c4 * x16;
}void hydro_params_default(struct hydro_params *p)
{
	*p = (struct hydro_params){
		.link_len_m = 0.110,
		.link_width_m = 0.030,
		.paddle_len_m = 0.090,
		.paddle_width_m = 0.060,
		.cn = 0.6,
		.rho_kg_m3 = 1000,
		.kappa_recovery = 0.36,
		.switch_hold_s = 0.01,
		.switch_ramp_s = 0.09,
		.hub_m = 0.060,
	};
}

void hydro_paddle_init(struct hydro_paddle *pd, const struct hydro_params *p)
{
	*pd = (struct hydro_paddle){
		.kappa = p->kappa_recovery,
		.from = p->kappa_recovery,
		.t_s = p->switch_hold_s + p->switch_ramp_s,
		.power = false,
	};
}

void hydro_paddle_step(struct hydro_paddle *pd, const struct hydro_params *p, double vn, double dt)
{
	bool want = vn < 0;
	double target, t;

	if (want != pd->power) {
		pd->power = want;
		pd->from = pd->kappa;
		pd->t_s = 0;
	}
	if (dt > 0)
		pd->t_s += dt;
	target = pd->power ? 1.0 : p->kappa_recovery;
	t = pd->t_s - p->switch_hold_s;
	if (t <= 0)
		pd->kappa = pd->from;
	else if (!(p->switch_ramp_s > 0) || t >= p->switch_ramp_s)
		pd->kappa = target;
	else
		pd->kappa = pd->from + (target - pd->from) * t / p->switch_ramp_s;
}

/*
 * cos/sin of k y/3 for k = 0..3 from one sincos, and per link i the sums
 *   c_i = sum_{j<i} l1 (j/3) cos((i-j) y/3)   (d r / d y along n_i at beta 0)
 *   d_i = hub cos(i y/3) + sum_{j<i} l1 cos((i-j) y/3)   (link start . t_i)
 * so that on link i the normal velocity is a_i + b_i beta with
 *   a_i = V . n_i + omega d_i + ydot c_i,  b_i = omega + i ydot/3.
 */
/*
 * Link i (1..3) lies at phi_i = i y/3. With cos/sin of k y/3 from one
 * sincos, and per link
 *   c_i = sum_{j<i} l1 (j/3) cos((i-j) y/3)   (d r/d y along n_i at beta 0)
 *   d_i = hub cos(i y/3) + sum_{j<i} l1 cos((i-j) y/3)   (link start . t_i)
 * the normal velocity on link i is a_i + b_i beta with
 *   a_i = V . n_i + omega d_i + ydot c_i,  b_i = omega + i ydot/3,
 * n_i = (-sin phi_i, cos phi_i). Straight-line code: this runs twice per
 * simulated millisecond.
 */
struct arm_geom {
	double cs1, sn1, cs2, sn2, cs3, sn3;
	double c2, c3, d1, d2, d3;
	double a1, a2, a3, b1, b2, b3;
};

static inline void arm_geom(const struct hydro_params *p, const struct hydro_arm_motion *m, struct arm_geom *g)
{
	const double third = 1.0 / N_LINKS;
	double s1, c1, l1 = p->link_len_m, hub = p->hub_m, w = m->omega_rad_s, yd = m->ydot_rad_s;
	double vx = m->vx_mps, vy = m->vy_mps;

	sincos_(m->y_rad * third, &s1, &c1);
	g->cs1 = c1;
	g->sn1 = s1;
	g->cs2 = c1 * c1 - s1 * s1;
	g->sn2 = 2 * s1 * c1;
	g->cs3 = g->cs2 * c1 - g->sn2 * s1;
	g->sn3 = g->sn2 * c1 + g->cs2 * s1;
	g->c2 = l1 * third * c1;
	g->c3 = l1 * third * (g->cs2 + 2 * c1);
	g->d1 = hub * c1;
	g->d2 = hub * g->cs2 + l1 * c1;
	g->d3 = hub * g->cs3 + l1 * (g->cs2 + c1);
	g->a1 = -vx * g->sn1 + vy * g->cs1 + w * g->d1;
	g->a2 = -vx * g->sn2 + vy * g->cs2 + w * g->d2 + yd * g->c2;
	g->a3 = -vx * g->sn3 + vy * g->cs3 + w * g->d3 + yd * g->c3;
	g->b1 = w + third * yd;
	g->b2 = w + 2 * third * yd;
	g->b3 = w + yd;
}

double hydro_paddle_vn(const struct hydro_params *p, const struct hydro_arm_motion *m)
{
	struct arm_geom g;

	arm_geom(p, m, &g);
	return g.a3 + g.b3 * (p->link_len_m + p->paddle_len_m / 2);
}

void hydro_arm_eval(const struct hydro_params *p, double kappa, const struct hydro_arm_motion *m,
		    struct hydro_arm_force *out)
{
	const double third = 1.0 / N_LINKS;
	struct arm_geom g;
	struct hydro_integrals e1, e2, e3, ep;
	double l1 = p->link_len_m, k = p->cn * p->rho_kg_m3;

	arm_geom(p, m, &g);
	element_integrals(g.a1, g.b1, l1, &e1);
	element_integrals(g.a2, g.b2, l1, &e2);
	element_integrals(g.a3, g.b3, l1, &e3);
	/* the paddle: link 3 from beta = l1 to l1 + L; s = beta - l1 */
	double ap = g.a3 + g.b3 * l1;

	element_integrals(ap, g.b3, p->paddle_len_m, &ep);
	double kl = -k * p->link_width_m, kp = -k * kappa * p->paddle_width_m;
	double f1 = kl * e1.i0, f2 = kl * e2.i0, f3 = kl * e3.i0 + kp * ep.i0; /* along n_i */
	double i1p = l1 * ep.i0 + ep.i1; /* the paddle's beta-moment from link 3's start */

	out->fx_n = -(f1 * g.sn1 + f2 * g.sn2 + f3 * g.sn3);
	out->fy_n = f1 * g.cs1 + f2 * g.cs2 + f3 * g.cs3;
	out->qy_nm = kl * (third * e1.i1 + (g.c2 * e2.i0 + 2 * third * e2.i1)) +
		     (kl * (g.c3 * e3.i0 + e3.i1) + kp * (g.c3 * ep.i0 + i1p));
	out->mz_nm = kl * ((g.d1 * e1.i0 + e1.i1) + (g.d2 * e2.i0 + e2.i1)) +
		     (kl * (g.d3 * e3.i0 + e3.i1) + kp * (g.d3 * ep.i0 + i1p));
	out->vn_paddle_mps = ap + g.b3 * p->paddle_len_m * 0.5;
}

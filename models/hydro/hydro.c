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

	if (a * u < 0 && b != 0) { /* the sign changes inside the element */
		double a2 = a * a * fabs(a), u2 = u * u * fabs(u);

		out->i0 = (u2 - a2) / (3 * b);
		out->i1 = ((u * u2 - a * a2) / 4 - a * (u2 - a2) / 3) / (b * b);
		return;
	}
	/* 3-point Gauss-Legendre on [0, l]: nodes l/2 (1 -+ sqrt(3/5)), weights 5/18, 8/18, 5/18 of l */
	const double r = 0.7745966692414834; /* sqrt(3/5) */
	const double b0 = l * (1 - r) / 2, b1 = l / 2, b2 = l * (1 + r) / 2;
	const double f0 = sq_abs(a + b * b0) * (5.0 / 18), f1 = sq_abs(a + b * b1) * (8.0 / 18),
		     f2 = sq_abs(a + b * b2) * (5.0 / 18);

	out->i0 = (f0 + f1 + f2) * l;
	out->i1 = (f0 * b0 + f1 * b1 + f2 * b2) * l;
}

void hydro_element_integrals(double a, double b, double l, struct hydro_integrals *out)
{
	element_integrals(a, b, l, out);
}

#define N_LINKS 3

static inline void sincos_(double x, double *s, double *c)
{
	*s = sin(x);
	*c = cos(x);
}

void hydro_params_default(struct hydro_params *p)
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
struct arm_geom {
	double cs[N_LINKS + 1], sn[N_LINKS + 1];
	double c[N_LINKS + 1], d[N_LINKS + 1];
	double a[N_LINKS + 1], b[N_LINKS + 1];
};

static void arm_geom(const struct hydro_params *p, const struct hydro_arm_motion *m, struct arm_geom *g)
{
	const double third = 1.0 / N_LINKS;
	double s1, c1, l1 = p->link_len_m, w = m->omega_rad_s, yd = m->ydot_rad_s;

	sincos_(m->y_rad * third, &s1, &c1);
	g->cs[1] = c1;
	g->sn[1] = s1;
	g->cs[2] = c1 * c1 - s1 * s1;
	g->sn[2] = 2 * s1 * c1;
	g->cs[3] = g->cs[2] * c1 - g->sn[2] * s1;
	g->sn[3] = g->sn[2] * c1 + g->cs[2] * s1;
	/* c_i = sum_{j<i} l1 (j/3) cos((i-j) y/3), d_i = hub cos(i y/3) + sum_{j<i} l1 cos((i-j) y/3) */
	g->c[1] = 0;
	g->c[2] = l1 * third * c1;
	g->c[3] = l1 * third * (g->cs[2] + 2 * c1);
	g->d[1] = p->hub_m * c1;
	g->d[2] = p->hub_m * g->cs[2] + l1 * c1;
	g->d[3] = p->hub_m * g->cs[3] + l1 * (g->cs[2] + c1);
	for (int i = 1; i <= N_LINKS; i++) {
		/* n_i = (-sin phi_i, cos phi_i) */
		g->a[i] = -m->vx_mps * g->sn[i] + m->vy_mps * g->cs[i] + w * g->d[i] + yd * g->c[i];
		g->b[i] = w + i * third * yd;
	}
}

double hydro_paddle_vn(const struct hydro_params *p, const struct hydro_arm_motion *m)
{
	struct arm_geom g;

	arm_geom(p, m, &g);
	return g.a[N_LINKS] + g.b[N_LINKS] * (p->link_len_m + p->paddle_len_m / 2);
}

void hydro_arm_eval(const struct hydro_params *p, double kappa, const struct hydro_arm_motion *m,
		    struct hydro_arm_force *out)
{
	struct arm_geom g;
	struct hydro_integrals in;
	double l1 = p->link_len_m, k = p->cn * p->rho_kg_m3;
	double fn, q = 0, mz = 0, fx = 0, fy = 0;

	arm_geom(p, m, &g);
	for (int i = 1; i <= N_LINKS; i++) {
		element_integrals(g.a[i], g.b[i], l1, &in);
		fn = -k * p->link_width_m * in.i0; /* along n_i */
		fx -= fn * g.sn[i];
		fy += fn * g.cs[i];
		q += -k * p->link_width_m * (g.c[i] * in.i0 + i * (1.0 / N_LINKS) * in.i1);
		mz += -k * p->link_width_m * (g.d[i] * in.i0 + in.i1);
	}
	/* the paddle: link 3 from beta = l1 to l1 + L; s = beta - l1 */
	double a = g.a[N_LINKS] + g.b[N_LINKS] * l1, h = kappa * p->paddle_width_m, i1b;

	element_integrals(a, g.b[N_LINKS], p->paddle_len_m, &in);
	i1b = l1 * in.i0 + in.i1;
	fn = -k * h * in.i0;
	fx -= fn * g.sn[N_LINKS];
	fy += fn * g.cs[N_LINKS];
	q += -k * h * (g.c[N_LINKS] * in.i0 + i1b);
	mz += -k * h * (g.d[N_LINKS] * in.i0 + i1b);

	out->fx_n = fx;
	out->fy_n = fy;
	out->qy_nm = q;
	out->mz_nm = mz;
	out->vn_paddle_mps = a + g.b[N_LINKS] * p->paddle_len_m / 2;
}

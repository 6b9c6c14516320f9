/* SPDX-License-Identifier: MIT */
/* The body on the rail; see body.h and models.md section 7. */
#include "body.h"

#include <math.h>

/* The friction's tanh width, m/s (models.md). */
#define COULOMB_V0 0.002

void body_params_default(struct body_params *p)
{
	*p = (struct body_params){
		.mass_kg = 2.2,
		.added_mass_coef = 0.6,
		.drag_area_m2 = 0.12,
		.coulomb_n = 0,
		.rho_kg_m3 = 1000,
	};
}

void body_rail_init(struct body_rail *b, const struct body_params *p)
{
	*b = (struct body_rail){0};
	if (p)
		b->p = *p;
	else
		body_params_default(&b->p);
}

static double resist(const struct body_params *p, double v)
{
	double f = 0.5 * p->rho_kg_m3 * p->drag_area_m2 * fabs(v) * v;

	return p->coulomb_n != 0 ? f + p->coulomb_n * tanh(v / COULOMB_V0) : f;
}

void body_rail_step(struct body_rail *b, double fx, double dt)
{
	const struct body_params *p = &b->p;

	if (!(dt > 0))
		return;
	if (!isfinite(fx))
		fx = 0;
	b->a_mps2 = (fx - resist(p, b->v_mps)) * (1.0 / (p->mass_kg * (1 + p->added_mass_coef)));
	b->v_mps += b->a_mps2 * dt;
	b->x_m += b->v_mps * dt;
}

double body_rail_terminal_mps(const struct body_params *p, double fx)
{
	/* resist() is odd and increasing in v: bisect on [-vmax, vmax] */
	double hi = sqrt(2 * fabs(fx) / (p->rho_kg_m3 * p->drag_area_m2)) + 1e-9, lo = -hi;

	if (fx == 0 || !(p->drag_area_m2 > 0))
		return 0;
	for (int i = 0; i < 200; i++) {
		double mid = (lo + hi) / 2;

		if (resist(p, mid) < fx)
			lo = mid;
		else
			hi = mid;
	}
	return (lo + hi) / 2;
}

void body_planar_params_default(struct body_planar_params *p)
{
	body_params_default(&p->surge);
	p->sway_drag_area_m2 = 0.12;
	p->yaw_inertia_kgm2 = 0.15;
}

void body_planar_init(struct body_planar *b, const struct body_planar_params *p)
{
	*b = (struct body_planar){0};
	if (p)
		b->p = *p;
	else
		body_planar_params_default(&b->p);
}

void body_planar_step(struct body_planar *b, double fx, double fy, double mz, double dt)
{
	const struct body_planar_params *p = &b->p;
	double m = p->surge.mass_kg * (1 + p->surge.added_mass_coef), q = 0.5 * p->surge.rho_kg_m3;
	double du, dv, dr;

	if (!(dt > 0))
		return;
	if (!isfinite(fx) || !isfinite(fy) || !isfinite(mz))
		fx = fy = mz = 0;
	du = (fx - q * p->surge.drag_area_m2 * fabs(b->u_mps) * b->u_mps) * (1.0 / m) + b->v_mps * b->r_rad_s;
	dv = (fy - q * p->sway_drag_area_m2 * fabs(b->v_mps) * b->v_mps) * (1.0 / m) - b->u_mps * b->r_rad_s;
	dr = mz * (1.0 / p->yaw_inertia_kgm2);
	b->u_mps += du * dt;
	b->v_mps += dv * dt;
	b->r_rad_s += dr * dt;
	b->psi_rad += b->r_rad_s * dt;
	b->x_m += (b->u_mps * cos(b->psi_rad) - b->v_mps * sin(b->psi_rad)) * dt;
	b->y_m += (b->u_mps * sin(b->psi_rad) + b->v_mps * cos(b->psi_rad)) * dt;
}

/* SPDX-License-Identifier: MIT */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tmodel.h"

/* Geometry (models.md 3, A): an 80 x 20 mm slab; base 1.0 mm, heater
 * layer 2.0 mm, gallium 0.6 mm (5.67 g), cover 1.0 mm. */
#define AREA (0.080 * 0.020)
#define T_BASE 1.0e-3
#define T_HEAT 2.0e-3
#define T_GA 0.6e-3
#define T_COVER 1.0e-3
/* The outer faces plus half the edge band (perimeter x slab thickness).
 * Base and cover also carry that rim's heat capacity (F: with it the
 * reference's 58 / 179 / 201 s come out 55 / 175 / 199 s; without, 51 /
 * 168 / 190 s). */
#define AREA_OUT (AREA + 0.5 * 2 * (0.080 + 0.020) * (T_BASE + T_HEAT + T_GA + T_COVER))
/* Silicone (P density; L c_p and k). */
#define RHO_SIL 1200.0
#define CP_SIL 1300.0
#define K_SIL 0.2
/* Gallium (L). */
#define M_GA 5.67e-3
#define CP_GA_S 371.0
#define CP_GA_L 397.0
#define LF_GA 80.1e3
/* Electrical (models.md 2). */
#define R_INT 0.15
#define R_STRING 4.8
#define L298N_V 1.0
#define L298N_R 1.2

void tmodel_config_default(struct tmodel_config *c)
{
	*c = (struct tmodel_config){
		.ambient_c = 20, .h_w_m2k = TMODEL_H_AIR, .soc = 0.9, .other_load_a = 1.0,
		.supercool_k = 20, .start_c = 10, .start_liquid = 0, .sensor_tau_s = 5,
	};
}

void tmodel_init(struct tmodel *m, const struct tmodel_config *c)
{
	memset(m, 0, sizeof(*m));
	m->cfg = *c;
	m->t_base = m->t_heater = m->t_ga = m->t_cover = m->sensor_c = c->start_c;
	/* The phase the temperature says: a solid start above T_m would clamp
	 * the gallium to T_m on the first step and melt it from nothing. */
	if (c->start_c > TMODEL_MELT_C)
		m->phi = 1;
	else if (c->start_c == TMODEL_MELT_C && c->start_liquid >= 0 && c->start_liquid <= 1)
		m->phi = c->start_liquid;
	else
		m->phi = 0;
	m->seed = m->phi < 1;
}

/* Open-circuit voltage of the 3S pack by state of charge (A). */
static double ocv(double soc)
{
	static const double s[] = {0, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0};
	static const double v[] = {9.0, 10.5, 10.8, 11.1, 11.45, 11.95, 12.6};

	if (soc <= 0)
		return v[0];
	for (int i = 1; i < 7; i++)
		if (soc <= s[i])
			return v[i - 1] + (v[i] - v[i - 1]) * (soc - s[i - 1]) / (s[i] - s[i - 1]);
	return v[6];
}

double tmodel_string_power_w(const struct tmodel_config *c, double duty)
{
	double i = (ocv(c->soc) - R_INT * c->other_load_a - L298N_V) / (R_INT + L298N_R + R_STRING);

	if (i < 0)
		i = 0;
	return duty * i * i * R_STRING;
}

/* Conductance from a node at the middle of a layer to the surroundings. */
static double to_ambient(double h, double t)
{
	return 1.0 / (1.0 / (h * AREA_OUT) + (t / 2) / (K_SIL * AREA_OUT));
}

double tmodel_steady_cover_c(const struct tmodel_config *c, double duty)
{
	const double g_hb = K_SIL * AREA / (T_HEAT / 2 + T_BASE / 2);
	const double g_hg = K_SIL * AREA / (T_HEAT / 2);
	const double g_gc = K_SIL * AREA / (T_COVER / 2);
	double g_ba = to_ambient(c->h_w_m2k, T_BASE), g_ca = to_ambient(c->h_w_m2k, T_COVER);
	/* Two series paths from the heater node: through the base, and through
	 * gallium and cover; the cover sits at its path's share of the rise. */
	double g_base = 1.0 / (1.0 / g_hb + 1.0 / g_ba);
	double g_top = 1.0 / (1.0 / g_hg + 1.0 / g_gc + 1.0 / g_ca);
	double p = tmodel_string_power_w(c, duty < 0 ? 0 : duty > 1 ? 1 : duty) / 3;
	double rise_heater = p / (g_base + g_top);

	return c->ambient_c + g_top * rise_heater / g_ca;
}

/* Gallium: heat @q_j in; melting, sensible heat, supercooling, recalescence. */
static void gallium(struct tmodel *m, double q)
{
	if (m->phi >= 1) {
		m->t_ga += q / (M_GA * CP_GA_L);
		if (m->t_ga < TMODEL_MELT_C - m->cfg.supercool_k) {
			/* Nucleation: freezing at T_m releases the latent heat that
			 * pulls the gallium back up to T_m. */
			m->seed = true;
			m->phi -= (TMODEL_MELT_C - m->t_ga) * CP_GA_L / LF_GA;
			m->t_ga = TMODEL_MELT_C;
		}
		return;
	}
	if (m->phi > 0 || (m->t_ga >= TMODEL_MELT_C && q > 0)) {
		/* Mixed: at T_m, heat goes into (or out of) the liquid fraction. */
		m->t_ga = TMODEL_MELT_C;
		m->phi += q / (M_GA * LF_GA);
		if (m->phi >= 1) {
			m->t_ga += (m->phi - 1) * LF_GA / CP_GA_L;
			m->phi = 1;
			m->seed = false;
		} else if (m->phi <= 0) {
			m->t_ga += m->phi * LF_GA / CP_GA_S;
			m->phi = 0;
		}
		return;
	}
	/* All solid. */
	m->t_ga += q / (M_GA * CP_GA_S);
	if (m->t_ga > TMODEL_MELT_C) {
		m->phi = (m->t_ga - TMODEL_MELT_C) * CP_GA_S / LF_GA;
		m->t_ga = TMODEL_MELT_C;
	}
}

void tmodel_step(struct tmodel *m, double duty, double dt)
{
	const double c_base = RHO_SIL * CP_SIL * AREA_OUT * T_BASE;
	const double c_heat = RHO_SIL * CP_SIL * AREA * T_HEAT;
	const double c_cover = RHO_SIL * CP_SIL * AREA_OUT * T_COVER;
	const double g_hb = K_SIL * AREA / (T_HEAT / 2 + T_BASE / 2);
	const double g_hg = K_SIL * AREA / (T_HEAT / 2);
	const double g_gc = K_SIL * AREA / (T_COVER / 2);
	double g_ba = to_ambient(m->cfg.h_w_m2k, T_BASE);
	double g_ca = to_ambient(m->cfg.h_w_m2k, T_COVER);
	double amb = m->cfg.ambient_c, q_hb, q_hg, q_gc;

	duty = duty < 0 ? 0 : duty > 1 ? 1 : duty;
	m->power_w = tmodel_string_power_w(&m->cfg, duty) / 3;
	q_hb = g_hb * (m->t_heater - m->t_base);
	q_hg = g_hg * (m->t_heater - m->t_ga);
	q_gc = g_gc * (m->t_ga - m->t_cover);
	m->t_base += (q_hb - g_ba * (m->t_base - amb)) / c_base * dt;
	m->t_heater += (m->power_w - q_hb - q_hg) / c_heat * dt;
	m->t_cover += (q_gc - g_ca * (m->t_cover - amb)) / c_cover * dt;
	gallium(m, (q_hg - q_gc) * dt);
	if (m->cfg.sensor_tau_s > 0)
		m->sensor_c += (m->t_cover - m->sensor_c) * (dt / (m->cfg.sensor_tau_s + dt));
	else
		m->sensor_c = m->t_cover;
}

/* Moduli (L): gallium 9.81 GPa (the paper's "9.8"), silicone 3 MPa; the
 * yield stress of solid gallium about 20 MPa (A). */
#define E_GA 9.81e9
#define E_SIL 3.0e6
#define SIGMA_Y_GA 20e6
#define JOINT_LEN 0.080
#define JOINT_WIDTH 0.020

void tmodel_joint_stiffness(double phi, struct tmodel_stiffness *out)
{
	/* Layers through the thickness, from the base: base, heater, liquid
	 * gallium (no load), solid gallium, cover. */
	double solid = (1 - (phi < 0 ? 0 : phi > 1 ? 1 : phi)) * T_GA;
	double t[5] = {T_BASE, T_HEAT, T_GA - solid, solid, T_COVER};
	double e[5] = {E_SIL, E_SIL, 0, E_GA, E_SIL};
	double z[5], z0 = 0, ea = 0, eaz = 0, ei = 0, ei_vert = 0;

	for (int i = 0; i < 5; i++) {
		z[i] = z0 + t[i] / 2;
		z0 += t[i];
		ea += e[i] * t[i];
		eaz += e[i] * t[i] * z[i];
	}
	z0 = eaz / ea; /* the neutral axis */
	for (int i = 0; i < 5; i++) {
		ei += e[i] * JOINT_WIDTH * (t[i] * t[i] * t[i] / 12 + t[i] * (z[i] - z0) * (z[i] - z0));
		ei_vert += e[i] * t[i] * JOINT_WIDTH * JOINT_WIDTH * JOINT_WIDTH / 12;
	}
	out->k_rowing_nm_rad = ei / JOINT_LEN;
	out->k_vert_nm_rad = ei_vert / JOINT_LEN;
	/* The gallium's outer fibre is the farther face of its solid layer. */
	out->yield_nm = solid > 0 ? SIGMA_Y_GA * ei /
					    (E_GA * fmax(fabs(z[3] - solid / 2 - z0),
							 fabs(z[3] + solid / 2 - z0)))
				  : 0;
}

void tmodel_heat_run(const struct tmodel_config *c, double duty, double target_c, double max_s,
		     double every_s, void (*row)(void *ctx, double t_s, const struct tmodel *m),
		     void *ctx, struct tmodel_heat_events *ev)
{
	const double dt = 0.05;
	long n = lround(max_s / dt), every = every_s > 0 ? lround(every_s / dt) : 0;
	struct tmodel m;

	ev->melt_s = ev->liquid_s = ev->reach_s = -1;
	tmodel_init(&m, c);
	ev->liquid_at_start = m.phi >= 1;
	if (ev->liquid_at_start)
		ev->melt_s = ev->liquid_s = 0;
	for (long i = 0; i <= n && ev->reach_s < 0; i++) {
		double t = i * dt;

		if (row && every > 0 && i % every == 0)
			row(ctx, t, &m);
		tmodel_step(&m, duty, dt);
		if (ev->melt_s < 0 && m.phi > 0)
			ev->melt_s = t;
		if (ev->liquid_s < 0 && m.phi >= 1)
			ev->liquid_s = t;
		if (ev->reach_s < 0 && m.t_cover >= target_c)
			ev->reach_s = t;
	}
}

void tmodel_heat_describe(const struct tmodel_heat_events *ev, double target_c, double max_s,
			  char *buf, size_t len)
{
	const double at[3] = {ev->melt_s, ev->liquid_s, ev->reach_s};
	char w[3][24];

	for (int k = 0; k < 3; k++) {
		if (at[k] < 0)
			snprintf(w[k], sizeof w[k], "never");
		else
			snprintf(w[k], sizeof w[k], "%.0f s", at[k]);
	}
	if (ev->liquid_at_start)
		snprintf(buf, len, "liquid from the start, cover at %.0f degC %s", target_c, w[2]);
	else
		snprintf(buf, len, "melting starts %s, all liquid %s, cover at %.0f degC %s", w[0], w[1],
			 target_c, w[2]);
	if (ev->reach_s < 0) {
		size_t n = strlen(buf);

		snprintf(buf + n, len - n, " (within %.0f s)", max_s);
	}
}

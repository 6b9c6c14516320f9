/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "tobserve.h"

/*
 * Derivation of the defaults (models.md 3, the values models/thermal uses):
 *   slab 80 x 20 mm, A = 1.6e-3 m^2; base 1.0 mm, heater 2.0 mm, gallium
 *   0.6 mm (5.67 g), cover 1.0 mm; the outer faces carry half the edge
 *   band, A_out = A + 0.5 x 2 x (0.08 + 0.02) x 4.6 mm = 2.06e-3 m^2.
 *   Silicone rho 1200, c_p 1300, k 0.2:
 *     C_base = C_cover = rho c_p A_out t = 3.21 J/K, C_heater = 4.99 J/K;
 *     G_hb = kA/(1.5 mm) = 0.213, G_hg = kA/(1 mm) = 0.32,
 *     G_gc = kA/(0.5 mm) = 0.64 W/K.
 *   Face to medium: 1/(1/(h A_out) + (0.5 mm)/(k A_out)) with h x 1.25
 *     (the correlations' spread, more loss = a lower bound): air 13.5,
 *     still water 600, rowing 2000 W/(m^2 K) -> 0.0334, 0.537, 0.710 W/K.
 *   Heater, supply not measured: the 3S pack at 20 % charge (10.8 V open
 *     circuit, the lowest it flies at), 1 A other load through 0.15 ohm,
 *     the L298N's 1.0 V + 1.2 ohm, the 4.8 ohm string of three joints:
 *     1.57 A, 11.8 W, 3.94 W per joint (at 90 % charge it is 5.24 W: the
 *     bound is 25 % low, and a dead heater takes that much longer to see).
 *   Heater, supply measured (V at the pack while the heater conducts):
 *     I = (V - 1.0) / (1.2 + 4.8), P = I^2 4.8 / 3, of which the bound
 *     takes 90 % (resistances within 5 %: I^2 within ~10 %).
 *   Gallium: c_p 371 solid, 397 liquid; L_f 80.1 kJ/kg; T_m 29.76 degC;
 *     supercooling 50 K, the high end of models.md's 5-50 K: a joint that
 *     nucleates sooner releases its latent heat sooner, reading higher
 *     than the bound, never lower.
 *   Sensor lag 2 to 8 s: a DS18B20 on the cover lags ~5 s (models.md 3),
 *     its mounting moves that; an NTC (2 s) takes 1 to 3 s.
 */
#define AREA (0.080 * 0.020)
#define AREA_OUT (AREA + 0.5 * 2 * (0.080 + 0.020) * 4.6e-3)
#define RHO_CP_SIL (1200.0 * 1300.0)
#define K_SIL 0.2
#define H_SPREAD 1.25

static double face_w_k(double h)
{
	return 1.0 / (1.0 / (h * H_SPREAD * AREA_OUT) + 0.5e-3 / (K_SIL * AREA_OUT));
}

void tobserve_config_default(struct tobserve_config *c)
{
	double i_a = (10.8 - 0.15 * 1.0 - 1.0) / (0.15 + 1.2 + 4.8);

	*c = (struct tobserve_config){
		.heater_w = i_a * i_a * 4.8 / 3,
		.driver_drop_v = 1.0, .driver_ohm = 1.2, .string_ohm = 4.8, .string_joints = 3,
		.power_margin = 0.9,
		.c_base_j_k = RHO_CP_SIL * AREA_OUT * 1.0e-3,
		.c_heater_j_k = RHO_CP_SIL * AREA * 2.0e-3,
		.c_cover_j_k = RHO_CP_SIL * AREA_OUT * 1.0e-3,
		.g_hb_w_k = K_SIL * AREA / 1.5e-3,
		.g_hg_w_k = K_SIL * AREA / 1.0e-3,
		.g_gc_w_k = K_SIL * AREA / 0.5e-3,
		.g_out_w_k = {face_w_k(13.5), face_w_k(600), face_w_k(2000)},
		.ga_mass_kg = 5.67e-3, .ga_cp_solid_j_kgk = 371, .ga_cp_liquid_j_kgk = 397,
		.ga_latent_j_kg = 80.1e3, .melt_c = 29.76, .supercool_k = 50,
		.sensor_tau_min_s = 2, .sensor_tau_max_s = 8,
	};
}

static bool pos(double v)
{
	return v > 0 && isfinite(v);
}

int tobserve_init(struct tobserve *o, const struct tobserve_config *c)
{
	bool ok = pos(c->heater_w) && (c->driver_drop_v >= 0 && isfinite(c->driver_drop_v)) &&
		  (c->driver_ohm >= 0 && isfinite(c->driver_ohm)) && pos(c->string_ohm) &&
		  pos(c->string_joints) && pos(c->power_margin) && c->power_margin <= 1 && pos(c->c_base_j_k) && pos(c->c_heater_j_k) &&
		  pos(c->c_cover_j_k) && pos(c->g_hb_w_k) && pos(c->g_hg_w_k) && pos(c->g_gc_w_k) &&
		  pos(c->ga_mass_kg) && pos(c->ga_cp_solid_j_kgk) && pos(c->ga_cp_liquid_j_kgk) &&
		  pos(c->ga_latent_j_kg) && isfinite(c->melt_c) &&
		  (c->supercool_k >= 0 && isfinite(c->supercool_k)) &&
		  (c->sensor_tau_min_s >= 0 && c->sensor_tau_min_s <= c->sensor_tau_max_s &&
		   isfinite(c->sensor_tau_max_s));

	for (int k = 0; k < TOBSERVE_MEDIA; k++)
		ok = ok && pos(c->g_out_w_k[k]);
	if (!ok)
		return -EINVAL;
	memset(o, 0, sizeof(*o));
	o->cfg = *c;
	return 0;
}

void tobserve_start(struct tobserve *o, double temp_c)
{
	o->t_base = o->t_heater = o->t_ga = o->t_cover = temp_c;
	o->sensor_fast_c = o->sensor_slow_c = temp_c;
	o->phi = temp_c > o->cfg.melt_c ? 1 : 0;
	o->primed = true;
}

/* Heat @q_j into the gallium: sensible, melting at T_m, supercooling. */
static void gallium(struct tobserve *o, double q)
{
	const struct tobserve_config *c = &o->cfg;
	double m = c->ga_mass_kg, lf = c->ga_latent_j_kg;

	if (o->phi >= 1) {
		o->t_ga += q / (m * c->ga_cp_liquid_j_kgk);
		if (o->t_ga < c->melt_c - c->supercool_k) {
			o->phi -= (c->melt_c - o->t_ga) * c->ga_cp_liquid_j_kgk / lf;
			o->t_ga = c->melt_c;
		}
		return;
	}
	if (o->phi > 0 || (o->t_ga >= c->melt_c && q > 0)) {
		o->t_ga = c->melt_c;
		o->phi += q / (m * lf);
		if (o->phi >= 1) {
			o->t_ga += (o->phi - 1) * lf / c->ga_cp_liquid_j_kgk;
			o->phi = 1;
		} else if (o->phi <= 0) {
			o->t_ga += o->phi * lf / c->ga_cp_solid_j_kgk;
			o->phi = 0;
		}
		return;
	}
	o->t_ga += q / (m * c->ga_cp_solid_j_kgk);
	if (o->t_ga > c->melt_c) {
		o->phi = (o->t_ga - c->melt_c) * c->ga_cp_solid_j_kgk / lf;
		o->t_ga = c->melt_c;
	}
}

static void advance(struct tobserve *o, double p_w, double g_out, double amb, double dt)
{
	const struct tobserve_config *c = &o->cfg;
	double q_hb = c->g_hb_w_k * (o->t_heater - o->t_base);
	double q_hg = c->g_hg_w_k * (o->t_heater - o->t_ga);
	double q_gc = c->g_gc_w_k * (o->t_ga - o->t_cover);

	o->t_base += (q_hb - g_out * (o->t_base - amb)) / c->c_base_j_k * dt;
	o->t_heater += (p_w - q_hb - q_hg) / c->c_heater_j_k * dt;
	o->t_cover += (q_gc - g_out * (o->t_cover - amb)) / c->c_cover_j_k * dt;
	gallium(o, (q_hg - q_gc) * dt);
	o->sensor_fast_c += (o->t_cover - o->sensor_fast_c) * (dt / (c->sensor_tau_min_s + dt));
	o->sensor_slow_c += (o->t_cover - o->sensor_slow_c) * (dt / (c->sensor_tau_max_s + dt));
}

/* The reading is above the bound: the joint holds at least that much more
 * heat. Every node rises by the gap (the gallium by its enthalpy). */
static void lift(struct tobserve *o, double gap_c)
{
	double cp = o->phi >= 1 ? o->cfg.ga_cp_liquid_j_kgk : o->cfg.ga_cp_solid_j_kgk;

	o->t_cover += gap_c;
	o->sensor_fast_c += gap_c;
	o->sensor_slow_c += gap_c;
	gallium(o, gap_c * o->cfg.ga_mass_kg * cp);
}

double tobserve_heater_w(const struct tobserve_config *c, double supply_v)
{
	double i_a;

	if (!(supply_v > 0 && isfinite(supply_v)))
		return c->heater_w;
	i_a = (supply_v - c->driver_drop_v) / (c->driver_ohm + c->string_ohm);
	if (!(i_a > 0))
		return 0;
	return c->power_margin * i_a * i_a * c->string_ohm / c->string_joints;
}

double tobserve_step(struct tobserve *o, double duty, double heater_w,
		     enum tobserve_medium medium, double ambient_c, double meas_c, double dt_s)
{
	double g_out, p_w, bound;
	int n;

	if (!o->primed)
		tobserve_start(o, meas_c);
	if (!(duty >= 0))
		duty = 0;
	if (duty > 1)
		duty = 1;
	if (!(medium >= 0 && medium < TOBSERVE_MEDIA))
		medium = TOBSERVE_ROWING; /* the most loss: the lowest bound */
	if (!(dt_s > 0))
		dt_s = 0;
	if (dt_s > 2)
		dt_s = 2;
	g_out = o->cfg.g_out_w_k[medium];
	if (!(heater_w >= 0 && isfinite(heater_w)))
		heater_w = 0; /* no power assumed: the lowest bound */
	p_w = duty * heater_w;
	n = (int)ceil(dt_s / 0.1);
	for (int k = 0; k < n; k++)
		advance(o, p_w, g_out, ambient_c, dt_s / n);
	bound = fmin(o->sensor_fast_c, o->sensor_slow_c);
	if (meas_c > bound)
		lift(o, meas_c - bound);
	return bound;
}

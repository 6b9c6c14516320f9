/* SPDX-License-Identifier: MIT */
/*
 * tobserve: what a working heater must have done to the joint. A lumped
 * model of one VSJ (base, heater layer, gallium with its latent heat and
 * supercooling, cover, the sensor's lag) driven by the duty actually
 * applied, at the heater's *lowest* credible power and the medium's
 * *highest* credible loss: a lower bound of the sensor's reading while the
 * heater works. Whenever the reading is above the bound the whole state is
 * lifted to meet it (the joint holds at least that much heat), never
 * pulled down: a working heater keeps the reading at or above the bound, a
 * dead heater or a sensor off the joint falls below it. The sensor's lag is
 * known only within a range: the bound is the lower of the cover seen
 * through the shortest and the longest (a slow sensor reads low while the
 * joint heats, a fast one while it cools).
 *
 * The parameters are config values (tobserve_config_default() derives them
 * from the VSJ's geometry and materials, docs/models.md section 3);
 * nothing here links the plant model. Plain data, no allocation. [rt]
 * except tobserve_config_default() and tobserve_init() [init/any].
 */
#ifndef TOBSERVE_H
#define TOBSERVE_H

#include <stdbool.h>

enum tobserve_medium {
	TOBSERVE_AIR = 0,
	TOBSERVE_WATER,   /* still */
	TOBSERVE_ROWING,  /* water flowing past while rowing */
	TOBSERVE_MEDIA,
};

struct tobserve_config {
	double heater_w;            /* per joint at duty 1, supply unknown: the lower bound */
	/* The heater string from a measured supply (models.md 2): the driver's
	 * drop and resistance, the string's resistance, the joints on it, and
	 * the fraction of the computed power the bound takes (tolerances). */
	double driver_drop_v, driver_ohm, string_ohm, string_joints, power_margin;
	double c_base_j_k, c_heater_j_k, c_cover_j_k;
	double g_hb_w_k, g_hg_w_k, g_gc_w_k;  /* heater-base, heater-gallium, gallium-cover */
	double g_out_w_k[TOBSERVE_MEDIA];     /* base or cover face to the medium: upper bound */
	double ga_mass_kg, ga_cp_solid_j_kgk, ga_cp_liquid_j_kgk, ga_latent_j_kg;
	double melt_c, supercool_k;
	double sensor_tau_min_s, sensor_tau_max_s; /* the sensor's lag, its spread */
};

struct tobserve {
	struct tobserve_config cfg;
	double t_base, t_heater, t_ga, t_cover;
	double sensor_fast_c, sensor_slow_c; /* the cover seen through either lag */
	double phi;                 /* liquid fraction */
	bool primed;
};

/* The VSJ's values with their derivation (see tobserve.c). [any] */
void tobserve_config_default(struct tobserve_config *c);

/* 0, or -EINVAL for a non-finite or non-positive parameter (the supercooling
 * and the lags may be 0; the lags must not cross). [init] */
int tobserve_init(struct tobserve *o, const struct tobserve_config *c);

/* Start from a reading: every node at @temp_c; liquid above the melting
 * point, solid below (a supercooled joint taken for solid only lengthens
 * the expected plateau: the bound stays low). [rt] */
void tobserve_start(struct tobserve *o, double temp_c);

/* The least power per joint at duty 1 from the supply's @supply_v
 * measured while the heater conducts; heater_w when @supply_v is 0 (not
 * measured). [rt] */
double tobserve_heater_w(const struct tobserve_config *c, double supply_v);

/* Advance @dt_s (split into steps of at most 0.1 s; capped at 2 s) with
 * @duty (0..1) of @heater_w (per joint at duty 1) applied in @medium at
 * @ambient_c, then lift the state to @meas_c if the reading is above the
 * bound. Returns the bound before the lift: the least the sensor should
 * read now. Inputs must be finite (the caller checks). [rt] */
double tobserve_step(struct tobserve *o, double duty, double heater_w,
		     enum tobserve_medium medium, double ambient_c, double meas_c, double dt_s);

#endif /* TOBSERVE_H */

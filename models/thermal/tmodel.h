/* SPDX-License-Identifier: MIT */
/*
 * tmodel: the variable-stiffness joints' heat, after docs/models.md
 * section 3. Each VSJ is four nodes (base, heater layer, gallium, cover);
 * base and cover lose heat to air or water; the gallium melts at 29.76 degC
 * with its latent heat, and fully liquid gallium supercools (it freezes only
 * once it has nucleated, then recalesces to the melting point). The three
 * joints of an arm are in series on one heater string fed from a 3S pack
 * through an L298N: all three see the same power and are identical, so one
 * joint is integrated. Explicit Euler, stable for steps up to 0.2 s.
 *
 * Plain data, no allocation; the simulator steps it. [any]
 */
#ifndef TMODEL_H
#define TMODEL_H

#include <stdbool.h>
#include <stddef.h>

#define TMODEL_MELT_C 29.76

/* Heat-transfer coefficients to the surroundings, W/(m^2 K). */
#define TMODEL_H_AIR 13.5      /* still air 8 + radiation 5.5 */
#define TMODEL_H_WATER 600.0   /* still water */
#define TMODEL_H_ROWING 2000.0 /* water while rowing */

struct tmodel_config {
	double ambient_c;     /* air or water temperature */
	double h_w_m2k;       /* TMODEL_H_AIR, _WATER or _ROWING */
	double soc;           /* pack state of charge, 0..1 */
	double other_load_a;  /* pack current of everything else (the Pi: ~1 A) */
	double supercool_k;   /* nucleation undercooling (20 K) */
	double start_c;       /* every node's initial temperature */
	double start_liquid;  /* liquid fraction when start_c is exactly T_m (0..1) */
	double sensor_tau_s;  /* first-order lag of the sensor on the cover */
};

struct tmodel {
	struct tmodel_config cfg;
	double t_base, t_heater, t_ga, t_cover; /* degC */
	double phi;           /* liquid fraction */
	bool seed;            /* some solid present: freezing and melting at T_m */
	double sensor_c;      /* what the cover sensor reads (lagged) */
	double power_w;       /* per joint, at the last step */
};

/* Defaults: 20 degC air, 90 % charge, 1 A other load, 20 K supercooling,
 * everything at 10 degC and solid, a 5 s sensor lag (DS18B20). */
void tmodel_config_default(struct tmodel_config *c);

/* The gallium's initial phase follows start_c: liquid above TMODEL_MELT_C,
 * solid below it (a supercooled start is not offered), and at exactly
 * TMODEL_MELT_C the liquid fraction start_liquid (default 0: solid;
 * outside 0..1 or NaN it is taken as solid). */
void tmodel_init(struct tmodel *m, const struct tmodel_config *c);

/* String power (all three joints) at @duty, W: the pack, the L298N drop
 * and the 4.8 ohm string (models.md section 2). */
double tmodel_string_power_w(const struct tmodel_config *c, double duty);

/* The cover's steady temperature at @duty, degC: where the heat the
 * string puts into a joint all leaves through base and cover (the gallium's
 * phase stores heat, it does not change where the curve ends). What the
 * heater can hold the cover at, at most, in @c's medium and ambient. */
double tmodel_steady_cover_c(const struct tmodel_config *c, double duty);

/* Advance @dt_s (at most 0.2 s) with the heater at @duty (0..1). */
void tmodel_step(struct tmodel *m, double duty, double dt_s);

/* A joint's stiffness at liquid fraction @phi (models.md 3, "Stiffness"):
 * a composite beam 80 mm long whose liquid gallium carries no load, the
 * solid (1 - phi) of the layer lying next to the cover. */
struct tmodel_stiffness {
	double k_rowing_nm_rad;  /* K_J, bending in the rowing plane (thin axis) */
	double k_vert_nm_rad;    /* bending about the width axis */
	double yield_nm;         /* moment that cracks the solid gallium (0: none left) */
};

void tmodel_joint_stiffness(double phi, struct tmodel_stiffness *out);

/* A heating run: when melting starts, when all is liquid, when the cover
 * reaches the target (each -1: not within the run). */
struct tmodel_heat_events {
	double melt_s;
	double liquid_s;
	double reach_s;
	bool liquid_at_start; /* started above T_m: melt_s and liquid_s are 0 */
};

/*
 * Heat from @c's start at @duty in steps of 50 ms until the cover reaches
 * @target_c or @max_s passes; @row (may be NULL) sees the model every
 * @every_s from t = 0.
 */
void tmodel_heat_run(const struct tmodel_config *c, double duty, double target_c, double max_s,
		     double every_s, void (*row)(void *ctx, double t_s, const struct tmodel *m),
		     void *ctx, struct tmodel_heat_events *ev);

/* The run's summary line: "melting starts 55 s, all liquid 175 s, cover at
 * 40 degC 199 s", with "never" for what did not happen within @max_s, and
 * "liquid from the start, cover at 40 degC 12 s" for a start above T_m. */
void tmodel_heat_describe(const struct tmodel_heat_events *ev, double target_c, double max_s,
			  char *buf, size_t len);

#endif /* TMODEL_H */

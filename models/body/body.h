/* SPDX-License-Identifier: MIT */
/*
 * The robot's body on the test rail (models.md section 7):
 *
 *   m (1 + C_a) dV/dt = F_X - 1/2 rho C_dA |V| V - F_c tanh(V / 0.002)
 *
 * m 2.2 kg, C_a 0.6 (added mass, assumed), C_dA 0.12 m^2 (fitted: an
 * effective area that also stands for losses the model leaves out), F_c 0
 * (fitted), water 1000 kg/m^3. Semi-implicit: the new speed moves the body.
 * (The planar free-swimming variant comes with the coupled simulator.)
 *
 * [rt]: no allocation, no I/O.
 */
#ifndef BODY_H
#define BODY_H

struct body_params {
	double mass_kg;          /* 2.2 */
	double added_mass_coef;  /* C_a, 0.6 */
	double drag_area_m2;     /* C_dA, 0.12 */
	double coulomb_n;        /* F_c, 0 */
	double rho_kg_m3;        /* 1000 */
};

struct body_rail {
	struct body_params p;
	double x_m;     /* along the rail, + forward */
	double v_mps;
	double a_mps2;  /* at the last step */
};

void body_params_default(struct body_params *p);

/* At rest at x = 0; @p NULL for the defaults. */
void body_rail_init(struct body_rail *b, const struct body_params *p);

/* Advance @dt_s under the arms' surge force @fx_n. */
void body_rail_step(struct body_rail *b, double fx_n, double dt_s);

/* The speed at which drag (and friction) balance a steady @fx_n. */
double body_rail_terminal_mps(const struct body_params *p, double fx_n);

#endif /* BODY_H */

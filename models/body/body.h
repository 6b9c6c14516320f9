/* SPDX-License-Identifier: MIT */
/*
 * The robot's body on the test rail (models.md section 7):
 *
 *   m (1 + C_a) dV/dt = F_X - 1/2 rho C_dA |V| V - F_c tanh(V / 0.002)
 *
 * m 2.2 kg, C_a 0.6 (added mass, assumed), C_dA 0.12 m^2 (fitted: an
 * effective area that also stands for losses the model leaves out), F_c 0
 * (fitted), water 1000 kg/m^3. Semi-implicit: the new speed moves the body.
 * Free swimming (body_planar): a planar 3-DOF body in its own frame,
 * surge u, sway v, yaw rate r, with the same added mass both ways,
 *   m'(du/dt - v r) = F_X - 1/2 rho C_dA |u| u
 *   m'(dv/dt + u r) = F_Y - 1/2 rho C_dA,sway |v| v
 *   I_z dr/dt = M_z
 * (I_z 0.15 kg m^2, sway drag area 0.12 m^2, both assumed), and the pose
 * (x, y, psi) in the pool's frame.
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

struct body_planar_params {
	struct body_params surge;  /* mass, added mass, surge drag, rho (F_c unused) */
	double sway_drag_area_m2;  /* 0.12 */
	double yaw_inertia_kgm2;   /* I_z with added inertia, 0.15 */
};

struct body_planar {
	struct body_planar_params p;
	double x_m, y_m, psi_rad;  /* pose in the pool */
	double u_mps, v_mps;       /* body-frame velocity */
	double r_rad_s;            /* yaw rate */
};

void body_planar_params_default(struct body_planar_params *p);

/* At rest at the origin heading along x; @p NULL for the defaults. */
void body_planar_init(struct body_planar *b, const struct body_planar_params *p);

/* Advance @dt_s under body-frame force (@fx_n, @fy_n) and yaw moment @mz_nm. */
void body_planar_step(struct body_planar *b, double fx_n, double fy_n, double mz_nm, double dt_s);

#endif /* BODY_H */

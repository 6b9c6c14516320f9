/* SPDX-License-Identifier: MIT */
/*
 * VSPM hydrodynamics (models.md section 6): the resistive force integrals of
 * one element, the kinematics and forces of one arm (three cable-driven
 * links and the passive paddle), and the paddle's switch.
 *
 * Along an element of length l the water's normal velocity relative to it is
 * linear in the distance beta from the element's start, x(beta) = a + b beta,
 * and the force per unit length is -C_n rho h |x| x. The element's force and
 * its generalised force need
 *
 *   I0 = integral_0^l x|x| dbeta,    I1 = integral_0^l beta x|x| dbeta.
 *
 * Where x keeps its sign the integrands are polynomials of degree 2 and 3,
 * for which Gauss-Legendre is exact from 2 points (the spec names 3, also
 * exact; 2 costs a third less); where it changes sign inside the element
 * the closed forms G0 = (u^2|u| - a^2|a|)/(3b) and
 * G1 = ((u^3|u| - a^3|a|)/4 - a (u^2|u| - a^2|a|)/3)/b^2, u = a + b l, are used.
 *
 * [rt]: no allocation, no I/O.
 */
#ifndef HYDRO_H
#define HYDRO_H

#include <stdbool.h>

struct hydro_integrals {
	double i0; /* integral of x|x|, (m/s)^2 m */
	double i1; /* integral of beta x|x|, (m/s)^2 m^2 */
};

/* The two integrals over [0, @l_m] of x = @a_mps + @b_per_s * beta. */
void hydro_element_integrals(double a_mps, double b_per_s, double l_m, struct hydro_integrals *out);

/*
 * One arm in its own frame: x' along the straight arm (outward), y' the
 * bending direction. The cable bends each joint by y/3, so link i (1..3)
 * lies at phi_i = i y/3; link i starts at the end of link i-1 (the first at
 * the arm's root, hub_m from the body's centre along x'), each l1 long; the
 * paddle continues link 3 for its length. The water pushes on each element
 * with -C_n rho h |v_n| v_n n_i per unit length, v_n the element's normal
 * velocity relative to still water (arm motion, body velocity and yaw); h is
 * the link width, or kappa W on the paddle.
 */
struct hydro_params {
	double link_len_m;      /* l1 = T + h0, 0.110 (paper Table 1) */
	double link_width_m;    /* h of a link, 0.030 (A) */
	double paddle_len_m;    /* L, 0.090 */
	double paddle_width_m;  /* W, 0.060 */
	double cn;              /* C_n = C_D/2, 0.6 */
	double rho_kg_m3;       /* 1000 */
	double kappa_recovery;  /* the folded paddle's area fraction, 0.36 (F) */
	double switch_hold_s;   /* 0.01: kappa holds after a change of target ... */
	double switch_ramp_s;   /* 0.09: ... then ramps linearly to its target */
	double hub_m;           /* the arm's root from the body's centre, 0.060 */
};

void hydro_params_default(struct hydro_params *p);

/* The passive paddle: kappa is the fraction of W it shows to the flow. */
struct hydro_paddle {
	double kappa;
	double from;      /* kappa when the current switch began */
	double t_s;       /* time since the target last changed */
	bool power;       /* the target: power (1) or recovery (kappa_recovery) */
};

/* Folded (recovery), at rest. */
void hydro_paddle_init(struct hydro_paddle *pd, const struct hydro_params *p);

/*
 * Advance the paddle @dt_s given the normal velocity @vn_centre_mps at its
 * centre: the target is power when it is < 0. On a change of target kappa
 * holds switch_hold_s, then moves linearly to the target over switch_ramp_s.
 */
void hydro_paddle_step(struct hydro_paddle *pd, const struct hydro_params *p, double vn_centre_mps,
		       double dt_s);

/* How the arm moves: its bend and the body's motion, in the arm's frame. */
struct hydro_arm_motion {
	double y_rad;       /* k_c times the servo angle from straight */
	double ydot_rad_s;
	double vx_mps;      /* the body centre's velocity along x' */
	double vy_mps;      /* ... along y' */
	double omega_rad_s; /* the body's yaw rate, signed in the arm frame's handedness */
};

struct hydro_arm_force {
	double fx_n, fy_n;      /* on the arm, arm frame */
	double qy_nm;           /* the generalised force on y (the cable's load, before k_c) */
	double mz_nm;           /* moment about the body's centre, arm-frame handedness */
	double vn_paddle_mps;   /* normal velocity at the paddle's centre */
};

/* The normal velocity at the paddle's centre (what the paddle switches on). */
double hydro_paddle_vn(const struct hydro_params *p, const struct hydro_arm_motion *m);

/* Forces on the arm for @m with the paddle showing @kappa. */
void hydro_arm_eval(const struct hydro_params *p, double kappa, const struct hydro_arm_motion *m,
		    struct hydro_arm_force *out);

#endif /* HYDRO_H */

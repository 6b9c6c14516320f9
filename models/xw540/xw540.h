/* SPDX-License-Identifier: MIT */
/*
 * XW540-T140-R dynamics (models.md section 4): the physics behind the
 * emulator's control table.
 *
 *   profile:  the servo's own trajectory toward Goal Position: none (PV = PA
 *             = 0, the goal is taken at once), velocity-based (PV in 0.229
 *             rpm, PA in 214.577 rev/min^2; ramp t1 = 64 PV/PA ms) or
 *             time-based (PV the move time in ms, PA the ramp time capped
 *             at PV/2). A new goal during a move re-plans from the present
 *             profile velocity.
 *   control:  PWM duty u = clamp((P/128) e_pulses, +-885)/885, P = 800.
 *   motor:    tau_m = tau_stall(V) (u - omega/omega_nl(V)), tau_stall =
 *             6.9 N m V/12, omega_nl = 72 rpm V/12; in current-based
 *             position mode (5) also |tau_m| <= k_t Goal Current.
 *             I = |tau_m|/k_t + I0.
 *   body:     J domega/dt = tau_m - b omega + tau_load, semi-implicit Euler.
 *   overload: the duty saturated for more than 2 s sets the Overload bit
 *             (Hardware Error Status 0x20) and turns torque off.
 *
 * Angles in degrees at the output shaft, torques in N m, current in A.
 * xw540_step() is [rt]: no allocation, no I/O.
 */
#ifndef XW540_H
#define XW540_H

#include <stdbool.h>
#include <stdint.h>

#define XW540_DEG_PER_PULSE (360.0 / 4096.0)
#define XW540_PV_UNIT_DPS (0.229 * 360.0 / 60.0)    /* Profile Velocity LSB in deg/s */
#define XW540_PA_UNIT_DPS2 (214.577 * 360.0 / 3600.0) /* Profile Acceleration LSB in deg/s^2 */
#define XW540_HW_OVERLOAD 0x20

enum xw540_mode {
	XW540_MODE_POSITION = 3,
	XW540_MODE_CURRENT_POSITION = 5,
};

struct xw540_params {
	double supply_v;        /* 12 */
	double stall_nm_12v;    /* 6.9 */
	double no_load_rpm_12v; /* 72 */
	double kt_nm_per_a;     /* 1.408 */
	double i0_a;            /* 0.1 */
	double p_gain;          /* Position P Gain register, 800 */
	double inertia_kgm2;    /* J: rotor 0.010 + arm with added mass 0.027 */
	double damping_nms;     /* b, N m s/rad: 0.02 */
	double overload_s;      /* duty saturated this long: Overload; 2 */
};

/* models.md's values. */
void xw540_params_default(struct xw540_params *p);

struct xw540 {
	struct xw540_params p;
	enum xw540_mode mode;
	double goal_current_a; /* mode 5's torque limit, as k_t * this */
	uint32_t pv, pa;       /* Profile Velocity / Acceleration registers */
	bool time_based;       /* Drive Mode bit 2 */
	bool torque_on;
	uint8_t hw_error;      /* Hardware Error Status bits */

	/* profile */
	double goal_deg;
	double prof_deg, prof_dps;
	double prof_vmax_dps, prof_amax_dps2; /* this move's limits; 0 = none */

	/* shaft */
	double pos_deg, vel_dps;
	double duty;      /* u, -1 .. 1 */
	double torque_nm; /* tau_m */
	double current_a;
	double saturated_s;
};

/* At rest at @pos_deg, torque off, mode 3, no profile; @p NULL for the defaults. */
void xw540_init(struct xw540 *s, const struct xw540_params *p, double pos_deg);

/*
 * Torque on: the goal (and the profile) start at the present position, so
 * it does not jump. Refused (-EIO) while a hardware error is latched, as the
 * servo refuses Torque Enable then.
 */
int xw540_torque(struct xw540 *s, bool on);

/* Clear the hardware error (what a reboot does); torque stays off. */
void xw540_reboot(struct xw540 *s);

/* Goal Position: plans the profile from the present profile state. */
void xw540_set_goal(struct xw540 *s, double goal_deg);

/* Advance @dt_s with @load_nm acting on the output shaft. */
void xw540_step(struct xw540 *s, double load_nm, double dt_s);

/* The two supply-scaled motor constants. */
double xw540_stall_nm(const struct xw540_params *p);
double xw540_no_load_dps(const struct xw540_params *p);

#endif /* XW540_H */

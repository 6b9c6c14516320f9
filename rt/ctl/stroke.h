/* SPDX-License-Identifier: MIT */
/*
 * The rowing stroke: one implementation for the RT servo loop and the offline
 * tools (models.md section 5).
 *
 * The arm swings between centre +/- amplitude/2 (amplitude is peak to peak).
 * A cycle of period T = 1/f starts with the power stroke at +amplitude/2,
 * which moves down to -amplitude/2 in T_p = T(180 - offset)/360, and the
 * recovery stroke back up in T_r = T - T_p. Within a stroke the speed is
 * constant (accel 0) or a trapezoid with acceleration accel: ramp
 * t_a = (T_s - sqrt(T_s^2 - 4 travel/accel))/2, cruise v_c = travel/(T_s - t_a);
 * an accel below 4 travel/T_s^2 cannot make the stroke in time, and the
 * profile becomes a triangle (t_a = T_s/2), flagged in the plan.
 *
 * Two forms:
 *  - stroke_plan() + stroke_eval(): a pure function of time since the cycle
 *    began;
 *  - struct stroke_gen: a stateful generator that starts from wherever the
 *    arm is without a jump (an approach move to +amplitude/2), takes new
 *    parameters only at a stroke boundary, and stops at the end of the
 *    current stroke followed by a move home to the centre.
 *
 * Angles are the relative stroke angle theta_rel in degrees; the servo's
 * position is zero + sign * theta_rel (stroke_servo_deg), the sign chosen at
 * mounting so that decreasing theta_rel is the power stroke.
 *
 * Every function here is [rt]: no allocation, no I/O, bounded time.
 */
#ifndef STROKE_H
#define STROKE_H

#include <stdbool.h>
#include <stdint.h>

/* One unit of the Profile Acceleration register: 214.577 rev/min^2 in deg/s^2. */
#define STROKE_ACCEL_REG_DPS2 21.4577

/* Limits of what a plan accepts (the servo loop's envelope is narrower). */
#define STROKE_MAX_AMPLITUDE_DEG 180.0
#define STROKE_MAX_CENTRE_DEG 90.0
#define STROKE_MAX_FREQ_HZ 5.0

struct stroke_params {
	double amplitude_deg; /* peak to peak, (0, 180] */
	double freq_hz;       /* cycles per second, (0, 5] */
	double accel_dps2;    /* 0: constant speed within each stroke */
	double offset_deg;    /* power/recovery timing asymmetry, (-180, 180) */
	double centre_deg;    /* c, |c| <= 90; 0 in all of the paper's runs */
};

/* One move from one angle to another in a given time. */
struct stroke_move {
	double from_deg;
	double to_deg;
	double duration_s;
	double ramp_s;     /* t_a; 0 for constant speed */
	double cruise_dps; /* signed v_c */
	bool triangle;     /* the acceleration could not make it: t_a = T_s/2 */
};

struct stroke_plan {
	struct stroke_params p;
	double period_s;
	struct stroke_move power;    /* +A/2 -> -A/2 */
	struct stroke_move recovery; /* -A/2 -> +A/2 */
};

enum stroke_phase {
	STROKE_STOPPED = 0,
	STROKE_APPROACH, /* to +A/2 before the first power stroke */
	STROKE_POWER,
	STROKE_RECOVERY,
	STROKE_HOMING, /* to the centre after the last stroke */
};

struct stroke_sample {
	double pos_deg;   /* theta_rel */
	double vel_dps;   /* d theta_rel / dt */
	enum stroke_phase phase;
	uint32_t stroke;  /* strokes begun since start (power and recovery each count) */
	bool triangle;    /* the current move is a flagged triangle */
};

/* Degrees per second squared from a Profile Acceleration register value. */
double stroke_accel_from_reg(uint32_t reg);

/* The servo's angle for a stroke angle: zero_deg + sign * rel_deg (sign +1 or -1). */
double stroke_servo_deg(double zero_deg, int sign, double rel_deg);

/*
 * Check @p and compute its plan. Returns 0, or -EINVAL with *@why (if not
 * NULL) naming the parameter and its range; @out is untouched on error.
 */
int stroke_plan(const struct stroke_params *p, struct stroke_plan *out, const char **why);

/* The pure form: the cycle began at t = 0; any t >= 0 (t < 0 is taken as 0). */
void stroke_eval(const struct stroke_plan *plan, double t_s, struct stroke_sample *out);

/* Position and velocity of one move @t_s after it began (clamped to the move). */
void stroke_move_eval(const struct stroke_move *m, double t_s, double *pos_deg, double *vel_dps);

/*
 * A move of @from -> @to limited by @vmax_dps and @accel_dps2 (both > 0):
 * trapezoid, or triangle when the distance is too short to cruise.
 */
void stroke_move_limited(double from_deg, double to_deg, double vmax_dps, double accel_dps2,
			 struct stroke_move *out);

struct stroke_gen_config {
	double approach_dps;   /* speed of the approach and homing moves; default 60 */
	double approach_dps2;  /* their acceleration; default 600 */
};

struct stroke_gen {
	struct stroke_gen_config cfg;
	struct stroke_plan plan;    /* in force */
	struct stroke_plan pending; /* taken at the next stroke boundary */
	bool has_pending;
	bool stop_requested;
	enum stroke_phase phase;
	struct stroke_move move; /* the current move */
	double move_t0_s;        /* when it began */
	double hold_deg;         /* where a stopped generator holds */
	uint32_t stroke;
};

/* A stopped generator holding @pos_deg; @cfg NULL for the defaults. */
void stroke_gen_init(struct stroke_gen *g, const struct stroke_gen_config *cfg, double pos_deg);

/*
 * Start rowing with @p at time @t_s: an approach move from where the
 * generator holds to +A/2, then power/recovery cycles. Only when stopped
 * (-EBUSY otherwise); -EINVAL for bad parameters (why as stroke_plan).
 */
int stroke_gen_start(struct stroke_gen *g, const struct stroke_params *p, double t_s, const char **why);

/*
 * New parameters, taken at the next stroke boundary: the stroke that follows
 * goes from wherever the arm is to the new stroke's end. -EINVAL leaves
 * the generator as it was; -EAGAIN when it is stopped or stopping.
 */
int stroke_gen_set(struct stroke_gen *g, const struct stroke_params *p, const char **why);

/* Finish the current stroke, then move home to the centre and stop. */
void stroke_gen_stop(struct stroke_gen *g);

/* Advance to @t_s (non-decreasing) and sample. */
void stroke_gen_step(struct stroke_gen *g, double t_s, struct stroke_sample *out);

#endif /* STROKE_H */

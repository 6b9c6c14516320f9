/* SPDX-License-Identifier: MIT */
/*
 * The swimming robot, coupled (models.md section 8): the stroke generator
 * streams Goal Position to one XW540 per arm (Profile Velocity = Profile
 * Acceleration = 0), the servo drives the arm's cable (y = k_c theta), the
 * water pushes on the links and the passive paddle, and the arms' forces move
 * the body. One fixed step (1 ms by default), semi-implicit, in this order:
 * generator -> servo profile -> arm kinematics -> hydro forces and paddle ->
 * servo -> body. Deterministic; nothing allocated.
 *
 * Bodies: on the test rail (surge only), held still (the paper's Fig. 6
 * force test) or free in the plane (3 DOF). On the rail and held, the gait
 * is mirror-symmetric, so the front pair (+-45 deg) and the rear pair
 * (+-135 deg) each move alike: two arms are integrated, each counted twice.
 * Free swimming integrates all four.
 *
 * The arm's bending direction y' has a positive component along the swim
 * direction X; the power stroke (decreasing stroke angle) pushes water
 * toward -y' and the arm forward.
 */
#ifndef SWIM_H
#define SWIM_H

#include <stdbool.h>
#include <stdint.h>

#include "body.h"
#include "hydro.h"
#include "xw540.h"
#include "stroke.h"

enum swim_body {
	SWIM_RAIL = 0, /* the paper's rail: surge only */
	SWIM_HELD,     /* body fixed (the force test) */
	SWIM_PLANAR,   /* free swimming in the plane */
};

#define SWIM_MAX_ARMS 4

struct swim_config {
	struct stroke_params stroke;
	enum swim_body body;
	double dt_s;            /* 0.001 */
	double kc;              /* k_c, y per servo angle: 1 (A) */
	double kj_sum_nm_rad;   /* sum of the arm's three joint stiffnesses (liquid gallium) */
	struct xw540_params servo;
	struct hydro_params hydro;
	struct body_planar_params bodyp; /* .surge is the rail's body too */
	bool four_arms;         /* false: the mirrored pairs on the rail and held;
				 * true: four arms each its own (aalr-sim: one servo each) */
};

/* The defaults: 1 ms, rail, k_c 1, K_J of fully liquid joints, models.md's parameters. */
void swim_config_default(struct swim_config *c);

struct swim_arm {
	double ex[2], ey[2]; /* x' and y' in the body frame */
	double hand;         /* +1: (x', y') right-handed, -1 left */
	double weight;       /* how many arms this one stands for */
	struct xw540 servo;
	struct hydro_paddle paddle;
	struct hydro_arm_force f; /* at the last step */
	double load_nm;           /* on the servo at the last step */
};

struct swim {
	struct swim_config cfg;
	struct stroke_plan plan;
	uint64_t steps;
	double t_s;
	double goal_deg;    /* the generator's stroke angle at the last step */
	int n_arms;
	struct swim_arm arm[SWIM_MAX_ARMS];
	struct body_rail rail;     /* SWIM_RAIL */
	struct body_planar planar; /* SWIM_PLANAR */
	double fx_n, fy_n, mz_nm;  /* on the body at the last step, body frame */
};

/*
 * Check @c (the stroke as stroke_plan does, the step in (0, 0.01] s) and
 * set the robot at rest with every arm at the start of the power stroke,
 * torque on. 0, or -EINVAL with *@why (a static string) naming what is
 * wrong. [any]
 */
int swim_init(struct swim *s, const struct swim_config *c, const char **why);

/* One step of cfg.dt_s. [rt] */
void swim_step(struct swim *s);

/* One arm's servo, moved by someone else (aalr-sim's emulated servo): the
 * stroke angle, deg, and its rate, deg/s. */
struct swim_servo_motion {
	double pos_deg;
	double vel_dps;
};

/*
 * One step of cfg.dt_s with the servos outside the model: the water on arm
 * i at @m[i] (n_arms entries, in arm[] order: +45, -45, +135, -135 deg with
 * four arms), the paddles and the body; the model's own XW540s and the
 * stroke generator are not used. Each arm's load torque on its servo (N m,
 * stroke-angle frame, the generalised force and the joints' spring) is left
 * in arm[i].load_nm for the caller's servo to carry over the next step: one
 * servo state, the caller's. [rt]
 */
void swim_couple_step(struct swim *s, const struct swim_servo_motion *m);

/* The body's speed along X (rail) or surge (planar); 0 when held. */
double swim_speed_mps(const struct swim *s);
/* The distance travelled along X (rail) or in the pool's x (planar). */
double swim_x_m(const struct swim *s);

/* What a run reports: over the last two cycles unless said otherwise. */
struct swim_result {
	double duration_s;       /* simulated */
	int cycles;              /* run; the mean is over the last two */
	double mean_speed_mps;   /* (x(end) - x(end - 2T)) / 2T */
	double speed_min_mps, speed_max_mps;
	double fwd_m, back_m;    /* over the last cycle: the distance moved forward and moved back */
	double force_mean_n, force_max_n, force_min_n; /* F_X on the body, or F_y' of one arm when held */
	double torque_peak_nm;   /* |tau_m| of any servo */
	double current_peak_a;
	double reach_deg;        /* the servo's peak-to-peak swing */
	double overshoot_deg;    /* how far the servo went past the commanded extremes (<0: fell short) */
	uint8_t hw_error;        /* any servo's Hardware Error Status */
	int triangle;            /* the stroke plan was a flagged triangle */
};

/* Called every trace_every steps with the state after the step. */
typedef void (*swim_trace_fn)(const struct swim *s, void *arg);

struct swim_run_opts {
	int cycles;              /* 0: max(6, ceil(5 s f)) */
	swim_trace_fn trace;     /* NULL: none */
	uint32_t trace_every;    /* steps between trace calls (0: 1) */
	void *arg;
};

/*
 * Run @c from rest for @o's cycles (@o NULL: the defaults). 0, or -EINVAL
 * with *@why.
 */
int swim_run(const struct swim_config *c, const struct swim_run_opts *o, struct swim_result *out,
	     const char **why);

#endif /* SWIM_H */

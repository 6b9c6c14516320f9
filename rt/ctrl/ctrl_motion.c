/* SPDX-License-Identifier: MIT */
/* The trajectory: one stroke generator for the robot, each arm's own hold,
 * homing and braking, and the goals as the servos' ticks within limits. */
#include <math.h>

#include "ctrl_internal.h"

#define TICKS_PER_DEG (4096.0 / 360.0)

double ctrl__servo_deg(int32_t raw)
{
	return raw / TICKS_PER_DEG;
}

double ctrl__rel_from_raw(const struct ctrl_arm_config *a, int32_t raw)
{
	/* direction is +1 or -1: dividing by it is multiplying by it. */
	return (ctrl__servo_deg(raw) - a->zero_offset_deg) * a->direction;
}

static double now_s(const struct ctrl *c)
{
	return (double)(c->now_ns - c->t0_ns) * 1e-9;
}

static void gen_reset(struct ctrl *c, double hold_rel_deg)
{
	struct stroke_gen_config gc = {.approach_dps = c->cfg.homing_dps,
				       .approach_dps2 = c->cfg.homing_dps2};

	stroke_gen_init(&c->gen, &gc, hold_rel_deg);
	c->rowing = false;
	c->stop_at_end = false;
	c->last_phase = STROKE_STOPPED;
	c->last_gen_stroke = 0;
}

void ctrl__motion_init(struct ctrl *c)
{
	gen_reset(c, 0);
	c->motion = CTRL_MOTION_IDLE;
}

double ctrl__phase_urad(const struct ctrl *c)
{
	const struct stroke_gen *g = &c->gen;
	double t = now_s(c) - g->move_t0_s, T = g->plan.period_s, frac;

	if (c->motion != CTRL_MOTION_GEN || !(T > 0))
		return 0;
	if (g->phase == STROKE_POWER)
		frac = t / T;
	else if (g->phase == STROKE_RECOVERY)
		frac = (g->plan.power.duration_s + t) / T;
	else
		return 0;
	if (!(frac >= 0))
		frac = 0;
	if (frac > 1)
		frac = 1;
	return frac * 2 * M_PI * 1e6;
}

/* Start braking every arm from its last goal and speed. */
void ctrl__brake(struct ctrl *c)
{
	if (c->motion == CTRL_MOTION_GEN || c->motion == CTRL_MOTION_HOMING) {
		c->motion = CTRL_MOTION_BRAKE;
		c->rowing = false;
		c->stop_at_end = false;
	}
}

static void hold_all(struct ctrl *c, double rel_deg, bool each_own)
{
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];

		a->hold_rel_deg = each_own ? a->goal_rel_deg : rel_deg;
		a->goal_rel_deg = a->hold_rel_deg;
		a->vel_dps = 0;
	}
	gen_reset(c, each_own ? c->arm[0].hold_rel_deg : rel_deg);
	c->motion = CTRL_MOTION_HOLD;
}

static void gen_step(struct ctrl *c)
{
	struct stroke_sample s;
	double end = c->gen.move.to_deg;
	bool had_pending = c->gen.has_pending;

	stroke_gen_step(&c->gen, now_s(c), &s);
	if (s.stroke != c->last_gen_stroke) {
		if (c->last_phase == STROKE_POWER || c->last_phase == STROKE_RECOVERY)
			c->strokes++;
		c->last_gen_stroke = s.stroke;
		if (had_pending && !c->gen.has_pending) {
			c->row = c->gen.plan.p;
			c->row_accel_reg = c->pending_accel_reg;
			ctrl__event(c, AALR_EV_STROKE, 0, 0, -1, c->strokes, "",
				    "the new stroke is in force from this stroke boundary");
		}
		if (c->stop_at_end) {
			/* The stroke that just ended is where the arms stay. */
			hold_all(c, end, false);
			c->last_phase = STROKE_STOPPED;
			return;
		}
	}
	c->last_phase = s.phase;
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		c->arm[i].goal_rel_deg = s.pos_deg;
		c->arm[i].vel_dps = s.vel_dps;
	}
}

static void homing_step(struct ctrl *c)
{
	double t = now_s(c) - c->home_t0_s;
	bool done = true;

	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];

		stroke_move_eval(&a->home, t, &a->goal_rel_deg, &a->vel_dps);
		done = done && t >= a->home.duration_s;
	}
	if (done)
		hold_all(c, c->home_to_deg, false);
}

static void brake_step(struct ctrl *c)
{
	double dt = (double)c->cfg.period_ns * 1e-9, dv = c->cfg.hold_decel_dps2 * dt;
	bool done = true;

	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];
		double v = a->vel_dps, v1;

		if (!(fabs(v) > dv))
			v1 = 0;
		else
			v1 = v > 0 ? v - dv : v + dv;
		a->goal_rel_deg += 0.5 * (v + v1) * dt;
		a->vel_dps = v1;
		done = done && v1 == 0;
	}
	if (done)
		hold_all(c, 0, true);
}

static void goal_out(struct ctrl *c, uint32_t i, struct ctrl_arm_out *o)
{
	struct ctrl_arm *a = &c->arm[i];
	const struct ctrl_arm_config *ac = &c->cfg.arm[i];
	double deg = ac->zero_offset_deg + ac->direction * a->goal_rel_deg;
	double lo = a->lo_raw / TICKS_PER_DEG, hi = a->hi_raw / TICKS_PER_DEG;
	int32_t raw;

	if (!isfinite(deg)) {
		ctrl__latch(c, AALR_FAULT_INVALID, (int32_t)i, "a goal position is not finite");
		return;
	}
	if (!(deg >= lo && deg <= hi) || !envelope_goal_ok(&c->cfg.env, a->goal_rel_deg)) {
		a->clamps++;
		raw = deg < lo ? a->lo_raw : deg > hi ? a->hi_raw : (int32_t)lround(deg * TICKS_PER_DEG);
	} else {
		raw = (int32_t)lround(deg * TICKS_PER_DEG);
	}
	/* Rounding must not step past a limit either. */
	if (raw < a->lo_raw)
		raw = a->lo_raw;
	if (raw > a->hi_raw)
		raw = a->hi_raw;
	o->send_goal = true;
	o->goal_raw = raw;
	a->goal_raw = raw;
}

void ctrl__motion_step(struct ctrl *c, struct ctrl_outputs *out)
{
	bool any_on = false;

	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		any_on = any_on || c->arm[i].torque_on || c->arm[i].torque_pending;
	if (!any_on) {
		c->motion = CTRL_MOTION_IDLE;
		c->rowing = false;
		c->stop_at_end = false;
	} else if (c->motion == CTRL_MOTION_IDLE) {
		c->motion = CTRL_MOTION_HOLD;
	}
	switch (c->motion) {
	case CTRL_MOTION_GEN:
		gen_step(c);
		break;
	case CTRL_MOTION_HOMING:
		homing_step(c);
		break;
	case CTRL_MOTION_BRAKE:
		brake_step(c);
		break;
	case CTRL_MOTION_HOLD:
		for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
			c->arm[i].goal_rel_deg = c->arm[i].hold_rel_deg;
			c->arm[i].vel_dps = 0;
		}
		break;
	case CTRL_MOTION_IDLE:
		break;
	}
	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		if (c->arm[i].torque_on && !c->arm[i].torque_pending)
			goal_out(c, i, &out->arm[i]);
}

int ctrl__row_start(struct ctrl *c, const struct stroke_params *p, const char **why)
{
	int rc;

	gen_reset(c, c->arm[0].hold_rel_deg);
	rc = stroke_gen_start(&c->gen, p, now_s(c), why);
	if (rc)
		return rc;
	c->motion = CTRL_MOTION_GEN;
	c->rowing = true;
	c->last_phase = c->gen.phase;
	c->last_gen_stroke = c->gen.stroke;
	return 0;
}

void ctrl__home_start(struct ctrl *c, double centre_deg)
{
	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		stroke_move_limited(c->arm[i].goal_rel_deg, centre_deg, c->cfg.homing_dps,
				    c->cfg.homing_dps2, &c->arm[i].home);
	c->home_t0_s = now_s(c);
	c->home_to_deg = centre_deg;
	c->motion = CTRL_MOTION_HOMING;
}

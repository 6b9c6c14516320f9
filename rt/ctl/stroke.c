/* SPDX-License-Identifier: MIT */
/* The rowing stroke generator (models.md section 5); see stroke.h. */
#include "stroke.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>

/* Steps a generator takes through zero-length or elapsed moves in one call. */
#define GEN_MAX_ADVANCE 64

double stroke_accel_from_reg(uint32_t reg)
{
	return reg * STROKE_ACCEL_REG_DPS2;
}

double stroke_servo_deg(double zero_deg, int sign, double rel_deg)
{
	return zero_deg + (sign < 0 ? -rel_deg : rel_deg);
}

/* A move of fixed duration; accel 0 is constant speed. */
static void move_timed(double from, double to, double dur, double accel, struct stroke_move *m)
{
	double travel = fabs(to - from);

	m->from_deg = from;
	m->to_deg = to;
	m->duration_s = dur;
	m->ramp_s = 0;
	m->cruise_dps = 0;
	m->triangle = false;
	if (travel == 0 || dur <= 0)
		return;
	if (accel > 0) {
		double disc = dur * dur - 4 * travel / accel;

		if (disc < 0) {
			m->ramp_s = dur / 2;
			m->triangle = true;
		} else {
			m->ramp_s = (dur - sqrt(disc)) / 2;
		}
	}
	m->cruise_dps = copysign(travel / (dur - m->ramp_s), to - from);
}

void stroke_move_limited(double from_deg, double to_deg, double vmax_dps, double accel_dps2,
			 struct stroke_move *m)
{
	double d = fabs(to_deg - from_deg);

	m->from_deg = from_deg;
	m->to_deg = to_deg;
	m->triangle = false;
	if (d == 0 || !(vmax_dps > 0) || !(accel_dps2 > 0)) {
		m->duration_s = 0;
		m->ramp_s = 0;
		m->cruise_dps = 0;
		if (d != 0) /* no usable limits: arrive at once rather than never */
			m->from_deg = to_deg;
		return;
	}
	if (d >= vmax_dps * vmax_dps / accel_dps2) {
		m->ramp_s = vmax_dps / accel_dps2;
		m->duration_s = d / vmax_dps + m->ramp_s;
		m->cruise_dps = vmax_dps;
	} else {
		m->ramp_s = sqrt(d / accel_dps2);
		m->duration_s = 2 * m->ramp_s;
		m->cruise_dps = accel_dps2 * m->ramp_s;
	}
	m->cruise_dps = copysign(m->cruise_dps, to_deg - from_deg);
}

void stroke_move_eval(const struct stroke_move *m, double t, double *pos, double *vel)
{
	double d = m->duration_s, ta = m->ramp_s, vc = m->cruise_dps;

	if (!(t > 0)) {
		*pos = m->from_deg;
		*vel = ta > 0 ? 0 : (d > 0 ? vc : 0);
		return;
	}
	if (t >= d) {
		*pos = m->to_deg;
		*vel = ta > 0 || d <= 0 ? 0 : vc;
		return;
	}
	if (ta <= 0) {
		*pos = m->from_deg + vc * t;
		*vel = vc;
		return;
	}
	double a = vc / ta;

	if (t < ta) {
		*pos = m->from_deg + 0.5 * a * t * t;
		*vel = a * t;
	} else if (t <= d - ta) {
		*pos = m->from_deg + vc * (t - ta / 2);
		*vel = vc;
	} else {
		double tr = d - t;

		*pos = m->to_deg - 0.5 * a * tr * tr;
		*vel = a * tr;
	}
}

int stroke_plan(const struct stroke_params *p, struct stroke_plan *out, const char **why)
{
	const char *bad = NULL;

	if (!(p->amplitude_deg > 0 && p->amplitude_deg <= STROKE_MAX_AMPLITUDE_DEG))
		bad = "amplitude_deg must be in (0, 180]";
	else if (!(p->freq_hz > 0 && p->freq_hz <= STROKE_MAX_FREQ_HZ))
		bad = "freq_hz must be in (0, 5]";
	else if (!(p->accel_dps2 >= 0 && isfinite(p->accel_dps2)))
		bad = "accel_dps2 must be finite and >= 0 (0: constant speed)";
	else if (!(p->offset_deg > -180 && p->offset_deg < 180))
		bad = "offset_deg must be in (-180, 180)";
	else if (!(fabs(p->centre_deg) <= STROKE_MAX_CENTRE_DEG))
		bad = "centre_deg must be in [-90, 90]";
	if (bad) {
		if (why)
			*why = bad;
		return -EINVAL;
	}

	double period = 1.0 / p->freq_hz;
	double tp = period * (180 - p->offset_deg) / 360;
	double hi = p->centre_deg + p->amplitude_deg / 2, lo = p->centre_deg - p->amplitude_deg / 2;

	out->p = *p;
	out->period_s = period;
	move_timed(hi, lo, tp, p->accel_dps2, &out->power);
	move_timed(lo, hi, period - tp, p->accel_dps2, &out->recovery);
	if (why)
		*why = NULL;
	return 0;
}

void stroke_eval(const struct stroke_plan *plan, double t, struct stroke_sample *out)
{
	if (!(t > 0))
		t = 0;
	double cycles = floor(t / plan->period_s);
	double tc = t - cycles * plan->period_s;
	const struct stroke_move *m = &plan->power;
	uint32_t n = (uint32_t)fmin(cycles, (double)(UINT32_MAX / 2 - 1)) * 2 + 1;

	if (tc >= plan->power.duration_s) {
		tc -= plan->power.duration_s;
		m = &plan->recovery;
		out->phase = STROKE_RECOVERY;
		n++;
	} else {
		out->phase = STROKE_POWER;
	}
	stroke_move_eval(m, tc, &out->pos_deg, &out->vel_dps);
	out->stroke = n;
	out->triangle = m->triangle;
}

void stroke_gen_init(struct stroke_gen *g, const struct stroke_gen_config *cfg, double pos_deg)
{
	*g = (struct stroke_gen){0};
	g->cfg.approach_dps = 60;
	g->cfg.approach_dps2 = 600;
	if (cfg) {
		if (cfg->approach_dps > 0 && isfinite(cfg->approach_dps))
			g->cfg.approach_dps = cfg->approach_dps;
		if (cfg->approach_dps2 > 0 && isfinite(cfg->approach_dps2))
			g->cfg.approach_dps2 = cfg->approach_dps2;
	}
	g->phase = STROKE_STOPPED;
	g->hold_deg = isfinite(pos_deg) ? pos_deg : 0;
}

int stroke_gen_start(struct stroke_gen *g, const struct stroke_params *p, double t, const char **why)
{
	struct stroke_plan plan;
	int rc;

	if (g->phase != STROKE_STOPPED) {
		if (why)
			*why = "already rowing (stop first)";
		return -EBUSY;
	}
	rc = stroke_plan(p, &plan, why);
	if (rc)
		return rc;
	g->plan = plan;
	g->has_pending = false;
	g->stop_requested = false;
	g->stroke = 0;
	g->phase = STROKE_APPROACH;
	g->move_t0_s = t;
	stroke_move_limited(g->hold_deg, plan.power.from_deg, g->cfg.approach_dps, g->cfg.approach_dps2,
			    &g->move);
	return 0;
}

int stroke_gen_set(struct stroke_gen *g, const struct stroke_params *p, const char **why)
{
	struct stroke_plan plan;
	int rc;

	if (g->phase == STROKE_STOPPED || g->phase == STROKE_HOMING || g->stop_requested) {
		if (why)
			*why = "not rowing (start instead)";
		return -EAGAIN;
	}
	rc = stroke_plan(p, &plan, why);
	if (rc)
		return rc;
	g->pending = plan;
	g->has_pending = true;
	return 0;
}

void stroke_gen_stop(struct stroke_gen *g)
{
	if (g->phase != STROKE_STOPPED && g->phase != STROKE_HOMING)
		g->stop_requested = true;
}

/* The move that follows the current one, which ended at @tb. */
static void gen_next(struct stroke_gen *g, double tb)
{
	double end = g->move.to_deg;

	g->move_t0_s = tb;
	if (g->phase == STROKE_HOMING) {
		g->phase = STROKE_STOPPED;
		g->hold_deg = end;
		g->stop_requested = false;
		return;
	}
	if (g->stop_requested) {
		g->phase = STROKE_HOMING;
		stroke_move_limited(end, g->plan.p.centre_deg, g->cfg.approach_dps, g->cfg.approach_dps2,
				    &g->move);
		return;
	}
	if (g->has_pending) {
		g->plan = g->pending;
		g->has_pending = false;
	}
	const struct stroke_plan *pl = &g->plan;

	if (g->phase == STROKE_POWER) {
		g->phase = STROKE_RECOVERY;
		move_timed(end, pl->recovery.to_deg, pl->recovery.duration_s, pl->p.accel_dps2, &g->move);
	} else {
		g->phase = STROKE_POWER;
		move_timed(end, pl->power.to_deg, pl->power.duration_s, pl->p.accel_dps2, &g->move);
	}
	g->stroke++;
}

void stroke_gen_step(struct stroke_gen *g, double t, struct stroke_sample *out)
{
	for (int i = 0; i < GEN_MAX_ADVANCE && g->phase != STROKE_STOPPED; i++) {
		double tb = g->move_t0_s + g->move.duration_s;

		if (t < tb)
			break;
		gen_next(g, tb);
	}
	out->phase = g->phase;
	out->stroke = g->stroke;
	if (g->phase == STROKE_STOPPED) {
		out->pos_deg = g->hold_deg;
		out->vel_dps = 0;
		out->triangle = false;
		return;
	}
	stroke_move_eval(&g->move, t - g->move_t0_s, &out->pos_deg, &out->vel_dps);
	out->triangle = g->move.triangle;
}

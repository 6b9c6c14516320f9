/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "tpid.h"

/* NaN goes to @lo: the heater off. */
static double clamp(double v, double lo, double hi)
{
	return v >= lo ? (v <= hi ? v : hi) : lo;
}

static bool finite_nonneg(double v)
{
	return v >= 0 && isfinite(v);
}

int tpid_init(struct tpid *p, const struct tpid_config *c)
{
	if (!(finite_nonneg(c->kp) && finite_nonneg(c->ki) && finite_nonneg(c->kd) &&
	      finite_nonneg(c->d_filter_s) && finite_nonneg(c->ramp_c_per_s)) ||
	    !(c->out_min >= 0 && c->out_min <= c->out_max && c->out_max <= 1) ||
	    c->window_ns <= 0 || c->min_on_ns < 0 || c->min_off_ns < 0 ||
	    c->min_on_ns + c->min_off_ns > c->window_ns ||
	    !(isfinite(c->target_min_c) && isfinite(c->target_max_c) &&
	      c->target_min_c < c->target_max_c))
		return -EINVAL;
	memset(p, 0, sizeof(*p));
	p->cfg = *c;
	return 0;
}

int tpid_set_target(struct tpid *p, double target_c, const char **why)
{
	const char *w = NULL;

	if (!isfinite(target_c))
		w = "target not a finite number";
	else if (!(target_c >= p->cfg.target_min_c))
		w = "target below target_min_c";
	else if (!(target_c <= p->cfg.target_max_c))
		w = "target above target_max_c";
	if (why)
		*why = w;
	if (w)
		return -EINVAL;
	p->target_c = target_c;
	if (p->cfg.ramp_c_per_s == 0 || !p->primed)
		p->setpoint_c = target_c;
	return 0;
}

int tpid_reset(struct tpid *p, double meas_c, double duty)
{
	if (!(isfinite(meas_c) && isfinite(duty)))
		return -EINVAL;
	p->integral = clamp(duty, p->cfg.out_min, p->cfg.out_max);
	p->last_meas_c = meas_c;
	p->d_filtered = 0;
	p->primed = true;
	return 0;
}

static void ramp(struct tpid *p, double dt)
{
	double step = p->cfg.ramp_c_per_s * dt, gap = p->target_c - p->setpoint_c;

	if (p->cfg.ramp_c_per_s == 0 || (gap >= -step && gap <= step))
		p->setpoint_c = p->target_c;
	else
		p->setpoint_c += gap > 0 ? step : -step;
}

double tpid_step(struct tpid *p, double meas_c, double dt_s)
{
	const struct tpid_config *c = &p->cfg;
	double err, pterm, dterm, out, raw_d;

	if (!(isfinite(meas_c) && isfinite(dt_s))) {
		p->terms.duty = 0;
		p->terms.saturated = false;
		return 0;
	}
	if (!p->primed)
		(void)tpid_reset(p, meas_c, 0);
	if (dt_s <= 0)
		return p->terms.duty;
	ramp(p, dt_s);
	err = p->setpoint_c - meas_c;
	/* On the measurement: d(error)/dt = -d(meas)/dt when the setpoint is
	 * still, and a setpoint step gives no kick. Low-pass: alpha =
	 * dt / (tau + dt), the exact discretisation's first order. */
	raw_d = -(meas_c - p->last_meas_c) / dt_s;
	p->d_filtered += (raw_d - p->d_filtered) * (dt_s / (c->d_filter_s + dt_s));
	p->last_meas_c = meas_c;
	pterm = c->kp * err;
	dterm = c->kd * p->d_filtered;
	out = pterm + p->integral + dterm;
	/* Conditional integration: never push further into a limit. */
	if (!((out >= c->out_max && err > 0) || (out <= c->out_min && err < 0)))
		p->integral = clamp(p->integral + c->ki * err * dt_s, c->out_min, c->out_max);
	out = clamp(pterm + p->integral + dterm, c->out_min, c->out_max);
	p->terms = (struct tpid_terms){
		.setpoint_c = p->setpoint_c, .p = pterm, .i = p->integral, .d = dterm,
		.duty = out, .saturated = out <= c->out_min || out >= c->out_max,
	};
	return out;
}

bool tpid_output(struct tpid *p, int64_t now_ns)
{
	const struct tpid_config *c = &p->cfg;

	if (!p->window_open || now_ns - p->window_start_ns >= c->window_ns) {
		/* A new window: fix its on-time from the duty now. */
		/* The duty clamped first (NaN to 0): the cast of a value
		 * outside int64_t is undefined. */
		int64_t on = (int64_t)(clamp(p->terms.duty, 0, 1) * (double)c->window_ns + 0.5);

		if (on < c->min_on_ns)
			on = 0;
		if (c->window_ns - on < c->min_off_ns)
			on = c->window_ns;
		p->on_ns = on;
		p->window_start_ns = p->window_open && now_ns - p->window_start_ns < 2 * c->window_ns
					     ? p->window_start_ns + c->window_ns
					     : now_ns;
		p->window_open = true;
	}
	return now_ns - p->window_start_ns < p->on_ns;
}

const struct tpid_terms *tpid_terms(const struct tpid *p)
{
	return &p->terms;
}

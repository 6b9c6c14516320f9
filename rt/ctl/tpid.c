/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <string.h>

#include "tpid.h"

static double clamp(double v, double lo, double hi)
{
	return v < lo ? lo : v > hi ? hi : v;
}

int tpid_init(struct tpid *p, const struct tpid_config *c)
{
	if (c->kp < 0 || c->ki < 0 || c->kd < 0 || c->d_filter_s < 0 || c->out_min < 0 ||
	    c->out_max > 1 || c->out_min > c->out_max || c->window_ns <= 0 || c->min_on_ns < 0 ||
	    c->min_off_ns < 0 || c->min_on_ns + c->min_off_ns > c->window_ns ||
	    c->ramp_c_per_s < 0)
		return -EINVAL;
	memset(p, 0, sizeof(*p));
	p->cfg = *c;
	return 0;
}

void tpid_set_target(struct tpid *p, double target_c)
{
	p->target_c = target_c;
	if (p->cfg.ramp_c_per_s == 0 || !p->primed)
		p->setpoint_c = target_c;
}

void tpid_reset(struct tpid *p, double meas_c, double duty)
{
	p->integral = clamp(duty, p->cfg.out_min, p->cfg.out_max);
	p->last_meas_c = meas_c;
	p->d_filtered = 0;
	p->primed = true;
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

	if (!p->primed)
		tpid_reset(p, meas_c, 0);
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
		int64_t on = (int64_t)(p->terms.duty * (double)c->window_ns + 0.5);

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

/* SPDX-License-Identifier: MIT */
/* XW540-T140-R dynamics; see xw540.h and models.md section 4. */
#include "xw540.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>

#define DUTY_LIMIT 885.0
#define RAD_PER_DEG (3.14159265358979323846 / 180.0)
#define DEG_PER_RAD (180.0 / 3.14159265358979323846)

void xw540_params_default(struct xw540_params *p)
{
	*p = (struct xw540_params){
		.supply_v = 12.0,
		.stall_nm_12v = 6.9,
		.no_load_rpm_12v = 72.0,
		.kt_nm_per_a = 1.408,
		.i0_a = 0.1,
		.p_gain = 800,
		.inertia_kgm2 = 0.037,
		.damping_nms = 0.02,
		.overload_s = 2.0,
	};
}

double xw540_stall_nm(const struct xw540_params *p)
{
	return p->stall_nm_12v * p->supply_v * (1.0 / 12.0);
}

double xw540_no_load_dps(const struct xw540_params *p)
{
	return p->no_load_rpm_12v * p->supply_v * 0.5; /* rpm -> deg/s is 6, V/12 */
}

void xw540_init(struct xw540 *s, const struct xw540_params *p, double pos_deg)
{
	*s = (struct xw540){0};
	if (p)
		s->p = *p;
	else
		xw540_params_default(&s->p);
	s->mode = XW540_MODE_POSITION;
	s->pos_deg = s->goal_deg = s->prof_deg = pos_deg;
}

int xw540_torque(struct xw540 *s, bool on)
{
	if (on && s->hw_error)
		return -EIO;
	if (on && !s->torque_on) {
		s->goal_deg = s->prof_deg = s->pos_deg;
		s->prof_dps = 0;
		s->saturated_s = 0;
	}
	s->torque_on = on;
	return 0;
}

void xw540_reboot(struct xw540 *s)
{
	s->hw_error = 0;
	s->torque_on = false;
	s->saturated_s = 0;
}

void xw540_set_goal(struct xw540 *s, double goal_deg)
{
	double d = fabs(goal_deg - s->prof_deg);

	s->goal_deg = goal_deg;
	if (s->time_based) {
		double t = s->pv / 1000.0, ta = s->pa / 1000.0;

		if (ta > t / 2)
			ta = t / 2;
		s->prof_vmax_dps = t > 0 ? d / (t - ta) : 0;
		s->prof_amax_dps2 = ta > 0 ? s->prof_vmax_dps / ta : 0;
	} else {
		s->prof_vmax_dps = s->pv * XW540_PV_UNIT_DPS;
		s->prof_amax_dps2 = s->pa * XW540_PA_UNIT_DPS2;
	}
}

/* One step of the trapezoid toward the goal, from the present profile velocity. */
static void profile_step(struct xw540 *s, double dt)
{
	double vmax = s->prof_vmax_dps > 0 ? s->prof_vmax_dps : INFINITY, a = s->prof_amax_dps2;
	double rem = s->goal_deg - s->prof_deg, dir = rem >= 0 ? 1 : -1;
	double speed = s->prof_dps * dir;

	if (!isfinite(vmax) && !(a > 0)) { /* no profile: the goal at once */
		s->prof_deg = s->goal_deg;
		s->prof_dps = 0;
		return;
	}
	if (fabs(rem) < 1e-9 && fabs(s->prof_dps) <= (a > 0 ? a * dt : INFINITY)) {
		s->prof_deg = s->goal_deg;
		s->prof_dps = 0;
		return;
	}
	if (!(a > 0)) {
		speed = vmax;
	} else {
		/* The fastest speed from which steps of a * dt less each still stop
		 * on the goal: v^2/2a + v dt/2 = rem. Accelerate toward it, or
		 * brake at a when the goal is nearer than that (a re-plan). */
		double allow = a * (sqrt(dt * dt / 4 + 2 * fabs(rem) / a) - dt / 2);

		speed = fmax(fmin(speed + a * dt, allow), speed - a * dt);
	}
	if (speed > vmax)
		speed = vmax;
	if (speed * dt > fabs(rem))
		speed = fabs(rem) / dt; /* land, never overshoot */
	s->prof_dps = speed * dir;
	s->prof_deg += s->prof_dps * dt;
}

void xw540_step(struct xw540 *s, double load_nm, double dt)
{
	const struct xw540_params *p = &s->p;
	double omega = s->vel_dps * RAD_PER_DEG;
	double stall = xw540_stall_nm(p), wnl = xw540_no_load_dps(p) * RAD_PER_DEG;
	double tau = 0;

	if (!(dt > 0))
		return;
	if (!isfinite(load_nm))
		load_nm = 0;
	if (s->torque_on) {
		profile_step(s, dt);
		double e_pulses = (s->prof_deg - s->pos_deg) * (1.0 / XW540_DEG_PER_PULSE);
		double raw = p->p_gain / 128.0 * e_pulses;
		bool saturated = fabs(raw) >= DUTY_LIMIT;

		if (raw > DUTY_LIMIT)
			raw = DUTY_LIMIT;
		else if (raw < -DUTY_LIMIT)
			raw = -DUTY_LIMIT;
		s->duty = raw * (1.0 / DUTY_LIMIT);
		tau = stall * (s->duty - omega * (1.0 / wnl));
		if (s->mode == XW540_MODE_CURRENT_POSITION) {
			double lim = p->kt_nm_per_a * fabs(s->goal_current_a);

			if (tau > lim)
				tau = lim;
			else if (tau < -lim)
				tau = -lim;
		}
		s->saturated_s = saturated ? s->saturated_s + dt : 0;
		if (s->saturated_s > p->overload_s) {
			s->hw_error |= XW540_HW_OVERLOAD;
			s->torque_on = false;
			tau = 0;
		}
	}
	if (!s->torque_on) {
		s->duty = 0;
		tau = 0;
		s->prof_deg = s->goal_deg = s->pos_deg;
		s->prof_dps = 0;
	}
	s->torque_nm = tau;
	s->current_a = fabs(tau) / p->kt_nm_per_a + p->i0_a;
	/* semi-implicit Euler: the new velocity moves the shaft */
	/* (reciprocals of parameters: the divisions stay off the step-to-step chain) */
	omega += dt * (1.0 / p->inertia_kgm2) * (tau - p->damping_nms * omega + load_nm);
	s->vel_dps = omega * DEG_PER_RAD;
	s->pos_deg += s->vel_dps * dt;
}

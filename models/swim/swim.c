/* SPDX-License-Identifier: MIT */
/* The coupled swimming robot; see swim.h and models.md section 8. */
#include "swim.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#include "tmodel.h"

#define DEG (M_PI / 180.0)
#define N_JOINTS 3

void swim_config_default(struct swim_config *c)
{
	struct tmodel_stiffness k;

	memset(c, 0, sizeof(*c));
	c->stroke = (struct stroke_params){.amplitude_deg = 120, .freq_hz = 1.0};
	c->body = SWIM_RAIL;
	c->dt_s = 0.001;
	c->kc = 1.0;
	tmodel_joint_stiffness(1.0, &k);
	c->kj_sum_nm_rad = N_JOINTS * k.k_rowing_nm_rad;
	xw540_params_default(&c->servo);
	hydro_params_default(&c->hydro);
	body_planar_params_default(&c->bodyp);
}

static void arm_setup(struct swim_arm *a, double angle_deg, double weight)
{
	double ca = cos(angle_deg * DEG), sa = sin(angle_deg * DEG);

	a->ex[0] = ca;
	a->ex[1] = sa;
	/* y' = x' turned +90 deg, flipped when that points backward */
	if (-sa >= 0) {
		a->ey[0] = -sa;
		a->ey[1] = ca;
		a->hand = 1;
	} else {
		a->ey[0] = sa;
		a->ey[1] = -ca;
		a->hand = -1;
	}
	a->weight = weight;
}

int swim_init(struct swim *s, const struct swim_config *c, const char **why)
{
	static const double planar_deg[4] = {45, -45, 135, -135};
	struct stroke_plan plan;
	struct stroke_sample smp;
	const char *w = NULL;

	if (stroke_plan(&c->stroke, &plan, &w) != 0) {
		if (why)
			*why = w;
		return -EINVAL;
	}
	if (!(c->dt_s > 0 && c->dt_s <= 0.01)) {
		if (why)
			*why = "step: want (0, 0.01] s";
		return -EINVAL;
	}
	if (!(c->kc > 0 && c->kc <= 3) || !(c->kj_sum_nm_rad >= 0 && c->kj_sum_nm_rad < 100) ||
	    (c->body != SWIM_RAIL && c->body != SWIM_HELD && c->body != SWIM_PLANAR)) {
		if (why)
			*why = "k_c in (0, 3], joint stiffness in [0, 100) N m/rad, body rail|held|planar";
		return -EINVAL;
	}
	memset(s, 0, sizeof(*s));
	s->cfg = *c;
	s->plan = plan;
	if (c->body == SWIM_PLANAR || c->four_arms) {
		s->n_arms = 4;
		for (int i = 0; i < 4; i++)
			arm_setup(&s->arm[i], planar_deg[i], 1);
	} else {
		s->n_arms = 2;
		arm_setup(&s->arm[0], 45, 2);
		arm_setup(&s->arm[1], 135, 2);
	}
	stroke_eval(&s->plan, 0, &smp);
	s->goal_deg = smp.pos_deg;
	for (int i = 0; i < s->n_arms; i++) {
		xw540_init(&s->arm[i].servo, &c->servo, smp.pos_deg);
		xw540_torque(&s->arm[i].servo, true);
		hydro_paddle_init(&s->arm[i].paddle, &c->hydro);
	}
	body_rail_init(&s->rail, &c->bodyp.surge);
	body_planar_init(&s->planar, &c->bodyp);
	return 0;
}

/* The body's velocity, body frame: surge u, sway v, yaw rate r. */
static void body_velocity(const struct swim *s, double *u, double *v, double *r)
{
	*u = *v = *r = 0;
	if (s->cfg.body == SWIM_RAIL) {
		*u = s->rail.v_mps;
	} else if (s->cfg.body == SWIM_PLANAR) {
		*u = s->planar.u_mps;
		*v = s->planar.v_mps;
		*r = s->planar.r_rad_s;
	}
}

/* Arm kinematics from each servo's angle and speed (@pos_deg, @vel_dps:
 * stroke angle), then the hydro forces (with the paddle as it is), the
 * paddle, the load on each servo, and the sum on the body. */
static void arms_water(struct swim *s, const double *pos_deg, const double *vel_dps)
{
	const struct swim_config *c = &s->cfg;
	const double dt = c->dt_s, kc = c->kc;
	double u, v, r, fx = 0, fy = 0, mz = 0;

	body_velocity(s, &u, &v, &r);
	for (int i = 0; i < s->n_arms; i++) {
		struct swim_arm *a = &s->arm[i];
		struct hydro_arm_motion m = {
			.y_rad = kc * pos_deg[i] * DEG,
			.ydot_rad_s = kc * vel_dps[i] * DEG,
			.vx_mps = u * a->ex[0] + v * a->ex[1],
			.vy_mps = u * a->ey[0] + v * a->ey[1],
			.omega_rad_s = a->hand * r,
		};

		hydro_arm_eval(&c->hydro, a->paddle.kappa, &m, &a->f);
		hydro_paddle_step(&a->paddle, &c->hydro, a->f.vn_paddle_mps, dt);
		a->load_nm = kc * (a->f.qy_nm - m.y_rad / (N_JOINTS * N_JOINTS) * c->kj_sum_nm_rad);
		fx += a->weight * (a->f.fx_n * a->ex[0] + a->f.fy_n * a->ey[0]);
		fy += a->weight * (a->f.fx_n * a->ex[1] + a->f.fy_n * a->ey[1]);
		mz += a->weight * a->hand * a->f.mz_nm;
	}
	s->fx_n = fx;
	s->fy_n = fy;
	s->mz_nm = mz;
}

static void body_step(struct swim *s)
{
	const double dt = s->cfg.dt_s;

	if (s->cfg.body == SWIM_RAIL)
		body_rail_step(&s->rail, s->fx_n, dt);
	else if (s->cfg.body == SWIM_PLANAR)
		body_planar_step(&s->planar, s->fx_n, s->fy_n, s->mz_nm, dt);
	s->steps++;
	s->t_s = (double)s->steps * s->cfg.dt_s;
}

void swim_step(struct swim *s)
{
	double pos[SWIM_MAX_ARMS], vel[SWIM_MAX_ARMS];
	struct stroke_sample smp;

	/* generator -> servo profile */
	stroke_eval(&s->plan, s->t_s, &smp);
	s->goal_deg = smp.pos_deg;
	for (int i = 0; i < s->n_arms; i++) {
		xw540_set_goal(&s->arm[i].servo, smp.pos_deg);
		pos[i] = s->arm[i].servo.pos_deg;
		vel[i] = s->arm[i].servo.vel_dps;
	}
	arms_water(s, pos, vel);
	/* -> servo -> body */
	for (int i = 0; i < s->n_arms; i++)
		xw540_step(&s->arm[i].servo, s->arm[i].load_nm, s->cfg.dt_s);
	body_step(s);
}

void swim_couple_step(struct swim *s, const struct swim_servo_motion *m)
{
	double pos[SWIM_MAX_ARMS], vel[SWIM_MAX_ARMS];

	for (int i = 0; i < s->n_arms; i++) {
		pos[i] = m[i].pos_deg;
		vel[i] = m[i].vel_dps;
	}
	arms_water(s, pos, vel);
	body_step(s);
}

double swim_speed_mps(const struct swim *s)
{
	if (s->cfg.body == SWIM_RAIL)
		return s->rail.v_mps;
	if (s->cfg.body == SWIM_PLANAR)
		return s->planar.u_mps;
	return 0;
}

double swim_x_m(const struct swim *s)
{
	if (s->cfg.body == SWIM_RAIL)
		return s->rail.x_m;
	if (s->cfg.body == SWIM_PLANAR)
		return s->planar.x_m;
	return 0;
}

static inline double min_(double a, double b)
{
	return b < a ? b : a;
}

static inline double max_(double a, double b)
{
	return b > a ? b : a;
}

static void traced_step(struct swim *s, const struct swim_run_opts *o)
{
	swim_step(s);
	if (o->trace && s->steps % (o->trace_every ? o->trace_every : 1) == 0)
		o->trace(s, o->arg);
}

int swim_run(const struct swim_config *c, const struct swim_run_opts *opts, struct swim_result *out,
	     const char **why)
{
	static const struct swim_run_opts none;
	const struct swim_run_opts *o = opts ? opts : &none;
	struct swim s;
	int ret = swim_init(&s, c, why), cycles = o->cycles;
	double period, x0, t0, pmin = INFINITY, pmax = -INFINITY, fsum = 0;
	uint64_t k_end, k_from, k_last, n = 0;

	if (ret != 0)
		return ret;
	if (cycles == 0) {
		cycles = (int)ceil(5.0 * c->stroke.freq_hz - 1e-9);
		if (cycles < 6)
			cycles = 6;
	}
	if (cycles < 2 || cycles > 100000) {
		if (why)
			*why = "cycles: want [2, 100000]";
		return -EINVAL;
	}
	period = 1.0 / c->stroke.freq_hz;
	k_end = (uint64_t)llround(cycles * period / c->dt_s);
	k_from = (uint64_t)llround((cycles - 2) * period / c->dt_s);
	k_last = (uint64_t)llround((cycles - 1) * period / c->dt_s);
	memset(out, 0, sizeof(*out));
	out->speed_min_mps = out->force_min_n = INFINITY;
	out->speed_max_mps = out->force_max_n = -INFINITY;
	out->triangle = s.plan.power.triangle || s.plan.recovery.triangle;
	while (s.steps < k_from)
		traced_step(&s, o);
	x0 = swim_x_m(&s);
	t0 = s.t_s;
	while (s.steps < k_end) {
		double xp = swim_x_m(&s);

		traced_step(&s, o);
		if (s.steps > k_last) {
			double dx = swim_x_m(&s) - xp;

			if (dx > 0)
				out->fwd_m += dx;
			else
				out->back_m -= dx;
		}
		double sp = swim_speed_mps(&s), f = c->body == SWIM_HELD ? s.arm[0].f.fy_n : s.fx_n;

		n++;
		out->speed_min_mps = min_(out->speed_min_mps, sp);
		out->speed_max_mps = max_(out->speed_max_mps, sp);
		out->force_min_n = min_(out->force_min_n, f);
		out->force_max_n = max_(out->force_max_n, f);
		fsum += f;
		for (int i = 0; i < s.n_arms; i++) {
			out->torque_peak_nm = max_(out->torque_peak_nm, fabs(s.arm[i].servo.torque_nm));
			out->current_peak_a = max_(out->current_peak_a, s.arm[i].servo.current_a);
			out->hw_error |= s.arm[i].servo.hw_error;
		}
		pmin = min_(pmin, s.arm[0].servo.pos_deg);
		pmax = max_(pmax, s.arm[0].servo.pos_deg);
	}
	out->duration_s = s.t_s;
	out->cycles = cycles;
	out->mean_speed_mps = (swim_x_m(&s) - x0) / (s.t_s - t0);
	out->force_mean_n = n ? fsum / (double)n : 0;
	out->reach_deg = pmax - pmin;
	return 0;
}

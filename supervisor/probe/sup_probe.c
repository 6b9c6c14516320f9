/* SPDX-License-Identifier: MIT */
/* The stiffness probe: a preload and a deflection, K_J from the current's change; see sup_probe.h. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aalr_err.h"
#include "sup_probe.h"

#define NS 1000000000.0
#define DEG (M_PI / 180.0)

enum phase {
	PH_PUSH = 0,   /* the level's HOME is to be pushed */
	PH_MOVE,       /* pushed: until RT took it and holds again */
	PH_SETTLE,     /* holding: settle_s of RT's time */
	PH_MEASURE,    /* holding: measure_s of samples */
	PH_DONE,
	PH_FAILED,
};

void sup_probe_config_default(struct sup_probe_config *c)
{
	*c = (struct sup_probe_config){
		.deflection_deg = 10,
		.settle_s = 0.5,
		.measure_s = 0.5,
		.timeout_s = 30,
		.rigid_nm_rad = 0.03,
		.kt_nm_a = 1.408,
		.held_deg = 0,
		.preload_deg = 1,
	};
}

static const char *config_why(const struct sup_probe_config *c)
{
	double d = fabs(c->deflection_deg), far = c->held_deg + c->deflection_deg;

	if (!(d >= 1 && d <= 15))
		return "deflection_deg: want 1..15 deg, either sign";
	if (!(c->preload_deg >= 0.1 && c->preload_deg <= d / 2))
		return "preload_deg: want 0.1 deg .. half the deflection";
	if (!(c->settle_s >= 0 && c->settle_s <= 10))
		return "settle_s: want [0, 10] s";
	if (!(c->measure_s >= 0.01 && c->measure_s <= 10))
		return "measure_s: want [0.01, 10] s";
	if (!(c->timeout_s > 2 * (c->settle_s + c->measure_s) && c->timeout_s <= 600))
		return "timeout_s: want more than two settles and measures, at most 600 s";
	if (!(c->rigid_nm_rad > 0 && c->rigid_nm_rad <= 10))
		return "rigid_nm_rad: want (0, 10] N m/rad";
	if (!(c->kt_nm_a > 0 && c->kt_nm_a <= 10))
		return "kt_nm_a: want (0, 10] N m/A";
	if (!(c->held_deg >= -90 && c->held_deg <= 90 && far >= -90 && far <= 90))
		return "held_deg: want it and held + deflection within [-90, 90] deg";
	return NULL;
}

int sup_probe_config_check(const struct sup_probe_config *c, char *err, size_t errlen)
{
	const char *why = c ? config_why(c) : "NULL config";

	if (why)
		return aalr_fail(err, errlen, -EINVAL, "probe: %s", why);
	return 0;
}

/* Torque on everywhere, holding, no fault. */
static bool holding(const struct aalr_abi_status *st)
{
	if (st->state != AALR_STATE_HOLD || st->fault != AALR_FAULT_NONE)
		return false;
	for (uint32_t i = 0; i < st->n_arms; i++)
		if (!st->arms[i].now.torque_on)
			return false;
	return true;
}

int sup_probe_begin(struct sup_probe *p, const struct sup_probe_config *c,
		    const struct aalr_abi_status *st, int64_t now_ns)
{
	if (!p || !c || !st || config_why(c))
		return -EINVAL;
	if (!(st->n_arms >= 1 && st->n_arms <= AALR_ABI_MAX_ARMS) || !holding(st))
		return -EAGAIN;
	memset(p, 0, sizeof(*p));
	p->cfg = *c;
	p->n_arms = st->n_arms;
	p->phase = PH_PUSH;
	p->failure = "";
	p->begin_ns = now_ns;
	for (uint32_t i = 0; i < p->n_arms; i++)
		p->held_goal_mdeg[i] = st->arms[i].now.goal_mdeg;
	p->timeout_ns = now_ns + (int64_t)llround(c->timeout_s * NS);
	return 0;
}

static int fail(struct sup_probe *p, int err, const char *why)
{
	p->phase = PH_FAILED;
	p->result = err;
	p->failure = why;
	return err;
}

/* A difference of present_mdeg / goal_mdeg (0..360000) across the wrap. */
static double wrap_mdeg(double d)
{
	return d > 180000 ? d - 360000 : d < -180000 ? d + 360000 : d;
}

static void home(const struct sup_probe *p, struct aalr_abi_setpoint *sp)
{
	const struct sup_probe_config *c = &p->cfg;

	memset(sp, 0, sizeof(*sp));
	sp->kind = AALR_SP_HOME;
	sp->centre_deg = c->held_deg + (p->level == 0   ? copysign(c->preload_deg, c->deflection_deg)
					: p->level == 1 ? c->deflection_deg
							: 0);
}

/* The level's HOME is in force: every arm's goal (the servo's frame, so
 * the step's sign is the arm's mounting direction) the step away from
 * where it held at begin, within a quarter degree (a pulse is 0.088). */
static bool at_level(const struct sup_probe *p, const struct aalr_abi_status *st)
{
	struct aalr_abi_setpoint sp;
	double step_mdeg;

	home(p, &sp);
	step_mdeg = fabs(sp.centre_deg - p->cfg.held_deg) * 1000;
	for (uint32_t i = 0; i < p->n_arms; i++) {
		double d = fabs(wrap_mdeg((double)st->arms[i].now.goal_mdeg - p->held_goal_mdeg[i]));

		if (!(fabs(d - step_mdeg) <= 250))
			return false;
	}
	return true;
}

static const char *timeout_why(const struct sup_probe *p)
{
	static const char *const why[3][2] = {
		{"timed out waiting for the hold at the preload",
		 "timed out measuring at the preload"},
		{"timed out waiting for the hold at the deflection",
		 "timed out measuring at the deflection"},
		{"timed out waiting for the hold back at the held angle",
		 "timed out waiting for the hold back at the held angle"},
	};

	return why[p->level][p->phase == PH_SETTLE || p->phase == PH_MEASURE];
}

/* The status's faults and refusals end the probe (the reason for each). */
static const char *status_why(const struct sup_probe *p, const struct aalr_abi_status *st)
{
	if (st->fault != AALR_FAULT_NONE || st->state == AALR_STATE_FAULT)
		return "RT latched a fault";
	if (st->n_arms != p->n_arms)
		return "the status's arm count changed";
	for (uint32_t i = 0; i < p->n_arms; i++)
		if (!st->arms[i].now.torque_on)
			return "an arm's torque went off";
	if (p->phase == PH_MOVE && st->setpoints_rejected != p->rejected0 &&
	    st->setpoints_applied == p->applied0)
		return "RT refused the probe's HOME";
	if ((p->phase == PH_SETTLE || p->phase == PH_MEASURE) && st->state != AALR_STATE_HOLD)
		return "the arms left the hold while measured";
	return NULL;
}

static void sample(struct sup_probe *p, const struct aalr_abi_status *st)
{
	for (uint32_t i = 0; i < p->n_arms; i++) {
		const struct aalr_abi_arm_sample *a = &st->arms[i].now;

		if (!a->reply_ok)
			continue;
		p->n[p->level][i]++;
		p->sum_ma[p->level][i] += fabs((double)a->current_ma);
		p->sum_mdeg[p->level][i] += a->present_mdeg;
	}
}

/* The phase's work with a status that passed status_why(). */
static int advance(struct sup_probe *p, const struct aalr_abi_status *st,
		   struct aalr_abi_setpoint *sp)
{
	int64_t settle_ns = (int64_t)llround(p->cfg.settle_s * NS);
	int64_t measure_ns = (int64_t)llround(p->cfg.measure_s * NS);

	switch (p->phase) {
	case PH_PUSH:
		home(p, sp);
		p->applied0 = st->setpoints_applied;
		p->rejected0 = st->setpoints_rejected;
		p->phase = PH_MOVE;
		return SUP_PROBE_PUSH;
	case PH_MOVE:
		if (st->setpoints_applied == p->applied0 || st->state != AALR_STATE_HOLD ||
		    !at_level(p, st))
			return SUP_PROBE_WAIT;
		if (p->level == SUP_PROBE_LEVELS) {
			p->phase = PH_DONE;
			return SUP_PROBE_DONE;
		}
		p->window_ns = st->now_mono_ns;
		p->phase = PH_SETTLE;
		return advance(p, st, sp); /* a settle of 0 measures from this sample */
	case PH_SETTLE:
		if (st->now_mono_ns - p->window_ns < settle_ns)
			return SUP_PROBE_WAIT;
		p->window_ns = st->now_mono_ns;
		p->last_cycles = st->cycles;
		p->phase = PH_MEASURE;
		sample(p, st);
		return SUP_PROBE_WAIT;
	case PH_MEASURE:
		if (st->cycles == p->last_cycles)
			return SUP_PROBE_WAIT;
		p->last_cycles = st->cycles;
		if (st->now_mono_ns - p->window_ns < measure_ns) {
			sample(p, st);
			return SUP_PROBE_WAIT;
		}
		p->level++;
		p->phase = PH_PUSH;
		return advance(p, st, sp);
	default:
		return SUP_PROBE_WAIT;
	}
}

int sup_probe_step(struct sup_probe *p, const struct aalr_abi_status *st, int64_t now_ns,
		   struct aalr_abi_setpoint *sp)
{
	const char *why;

	if (p->phase == PH_DONE)
		return SUP_PROBE_DONE;
	if (p->phase == PH_FAILED)
		return p->result;
	if (!st || !sp)
		return fail(p, -EIO, "no status");
	why = status_why(p, st);
	if (why)
		return fail(p, -EIO, why);
	if (!(now_ns - p->timeout_ns < 0))
		return fail(p, -ETIMEDOUT, timeout_why(p));
	return advance(p, st, sp);
}

/* Arm @i's K_J, NaN when a window had no reply or the arm did not follow
 * the step (a servo held by its limits must not read as rigid). */
static double arm_k(const struct sup_probe *p, uint32_t i)
{
	uint32_t n0 = p->n[0][i], n1 = p->n[1][i];
	double d_mdeg, d_ma;

	if (n0 == 0 || n1 == 0)
		return NAN;
	d_mdeg = p->sum_mdeg[1][i] / n1 - p->sum_mdeg[0][i] / n0;
	d_ma = p->sum_ma[1][i] / n1 - p->sum_ma[0][i] / n0;
	d_mdeg = fabs(wrap_mdeg(d_mdeg));
	if (!(d_mdeg >= 500 * (fabs(p->cfg.deflection_deg) - p->cfg.preload_deg)))
		return NAN;
	return p->cfg.kt_nm_a * (d_ma / 1000) / (d_mdeg / 1000 * DEG);
}

static void arm_why(const struct sup_probe *p, uint32_t i, double k, char *why, size_t whylen)
{
	if (p->n[0][i] == 0 || p->n[1][i] == 0)
		snprintf(why, whylen, "arm %u: no current reading at a deflection: not rigid", i + 1);
	else if (isnan(k))
		snprintf(why, whylen, "arm %u: did not follow the %.3g deg step: not rigid", i + 1,
			 fabs(p->cfg.deflection_deg) - p->cfg.preload_deg);
	else
		snprintf(why, whylen, "arm %u: K_J %.3g N*m/rad < %.3g: not rigid", i + 1, k,
			 p->cfg.rigid_nm_rad);
}

int sup_probe_result(const struct sup_probe *p, struct modes_probe *res, bool *rigid, char *why,
		     size_t whylen)
{
	bool all = true;
	size_t n;

	if (!p || p->phase != PH_DONE)
		return -EAGAIN;
	memset(res, 0, sizeof(*res));
	res->n_arms = p->n_arms;
	for (uint32_t i = 0; i < p->n_arms; i++) {
		double k = arm_k(p, i);

		res->k_nm_rad[i] = k;
		if (all && !(k >= p->cfg.rigid_nm_rad)) {
			all = false;
			if (why && whylen)
				arm_why(p, i, k, why, whylen);
		}
	}
	*rigid = all;
	if (all && why && whylen) {
		n = (size_t)snprintf(why, whylen, "every arm rigid: K_J");
		for (uint32_t i = 0; i < p->n_arms && n < whylen; i++)
			n += (size_t)snprintf(why + n, whylen - n, " %.3g", res->k_nm_rad[i]);
		if (n < whylen)
			snprintf(why + n, whylen - n, " N*m/rad >= %.3g", p->cfg.rigid_nm_rad);
	}
	return 0;
}

const char *sup_probe_failure(const struct sup_probe *p)
{
	return p && p->phase == PH_FAILED ? p->failure : "";
}

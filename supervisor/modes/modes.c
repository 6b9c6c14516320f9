/* SPDX-License-Identifier: MIT */
/*
 * modes: the API, the zones' evidence and the table walk. The rows
 * themselves, their guards and actions are in modes_table.c.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "aalr_err.h"
#include "modes_internal.h"

void modes_config_default(struct modes_config *cfg)
{
	*cfg = (struct modes_config){
		.melt_c = 29.76,
		.aquatic_target_c = 40.0,
		.melted_margin_k = 2.0,
		.melted_dwell_s = 10.0,
		.to_aquatic_timeout_s = 600.0,
		/* models.md 3: about 20 K of supercooling before nucleation. */
		.nucleation_c = 29.76 - 20.0,
		.refreeze_margin_k = 5.0,
		.recal_undercool_k = 5.0,
		/* The cover sensor in 5 degC water shows the jump as 9 -> 19 degC
		 * over ~15 s (tmodel, 5 s lag): 3 K is a third of it, far above a
		 * DS18B20's 0.06 K steps. */
		.recal_rise_k = 3.0,
		.freeze_drop_k = 2.0,
		.freeze_below_c = 26.0,
		.frozen_dwell_s = 10.0,
		.stop_timeout_s = 15.0,
		.home_timeout_s = 60.0,
		.home_centre_deg = 0.0,
		.freeze_timeout_s = 900.0,
		.probe_on = 1,
		/* tmodel_joint_stiffness(): solid 0.054, half 0.016, liquid
		 * 0.0056 N m/rad: 0.03 is only passed by mostly solid joints. */
		.probe_rigid_nm_rad = 0.03,
		.probe_timeout_s = 60.0,
		.reset_timeout_s = 5.0,
	};
}

static bool in_range(double v, double lo, double hi)
{
	return v >= lo && v <= hi;
}

struct modes__limit {
	const char *name;
	size_t off;
	double lo, hi;
	const char *unit;
};

#define MODES_LIMIT(f, lo, hi, unit) { #f, offsetof(struct modes_config, f), lo, hi, unit }

static const struct modes__limit limits[] = {
	MODES_LIMIT(melt_c, 20.0, 40.0, "degC"),
	MODES_LIMIT(aquatic_target_c, 20.0, 80.0, "degC"),
	MODES_LIMIT(melted_margin_k, 0.1, 20.0, "K"),
	MODES_LIMIT(melted_dwell_s, 0.0, 3600.0, "s"),
	MODES_LIMIT(to_aquatic_timeout_s, 1.0, 86400.0, "s"),
	MODES_LIMIT(nucleation_c, -40.0, 40.0, "degC"),
	MODES_LIMIT(refreeze_margin_k, 0.0, 40.0, "K"),
	MODES_LIMIT(recal_undercool_k, 0.5, 60.0, "K"),
	MODES_LIMIT(recal_rise_k, 0.2, 40.0, "K"),
	MODES_LIMIT(freeze_drop_k, 0.0, 40.0, "K"),
	MODES_LIMIT(freeze_below_c, -40.0, 40.0, "degC"),
	MODES_LIMIT(frozen_dwell_s, 0.0, 3600.0, "s"),
	MODES_LIMIT(stop_timeout_s, 0.1, 3600.0, "s"),
	MODES_LIMIT(home_timeout_s, 0.1, 3600.0, "s"),
	MODES_LIMIT(home_centre_deg, -180.0, 180.0, "deg"),
	MODES_LIMIT(freeze_timeout_s, 1.0, 86400.0, "s"),
	MODES_LIMIT(probe_rigid_nm_rad, 1e-6, 100.0, "N m/rad"),
	MODES_LIMIT(probe_timeout_s, 0.1, 3600.0, "s"),
	MODES_LIMIT(reset_timeout_s, 0.1, 600.0, "s"),
};

int modes_config_check(const struct modes_config *c, char *err, size_t errlen)
{
	if (!c)
		return aalr_fail(err, errlen, -EINVAL, "modes: no config");
	for (size_t i = 0; i < sizeof(limits) / sizeof(limits[0]); i++) {
		const struct modes__limit *l = &limits[i];
		double v = *(const double *)(const void *)((const char *)c + l->off);

		if (!in_range(v, l->lo, l->hi))
			return aalr_fail(err, errlen, -EINVAL, "modes.%s: %g: want %g .. %g %s",
					 l->name, v, l->lo, l->hi, l->unit);
	}
	if (!(c->probe_on == 0 || c->probe_on == 1))
		return aalr_fail(err, errlen, -EINVAL, "modes.probe_on: %u: want 0 or 1",
				 c->probe_on);
	if (!(c->aquatic_target_c > c->melt_c + c->melted_margin_k))
		return aalr_fail(err, errlen, -EINVAL,
				 "modes.aquatic_target_c: %g degC: want above melt_c + melted_margin_k (%g degC)",
				 c->aquatic_target_c, c->melt_c + c->melted_margin_k);
	if (!(c->nucleation_c + c->refreeze_margin_k < c->melt_c - c->recal_undercool_k))
		return aalr_fail(err, errlen, -EINVAL,
				 "modes.nucleation_c: %g + refreeze_margin_k %g: want below melt_c - recal_undercool_k (%g degC)",
				 c->nucleation_c, c->refreeze_margin_k,
				 c->melt_c - c->recal_undercool_k);
	if (!(c->freeze_below_c < c->melt_c))
		return aalr_fail(err, errlen, -EINVAL,
				 "modes.freeze_below_c: %g degC: want below melt_c (%g degC)",
				 c->freeze_below_c, c->melt_c);
	if (!(c->to_aquatic_timeout_s > c->melted_dwell_s))
		return aalr_fail(err, errlen, -EINVAL,
				 "modes.to_aquatic_timeout_s: %g s: want longer than melted_dwell_s (%g s)",
				 c->to_aquatic_timeout_s, c->melted_dwell_s);
	if (!(c->freeze_timeout_s > c->frozen_dwell_s))
		return aalr_fail(err, errlen, -EINVAL,
				 "modes.freeze_timeout_s: %g s: want longer than frozen_dwell_s (%g s)",
				 c->freeze_timeout_s, c->frozen_dwell_s);
	return 0;
}

static int64_t s_to_ns(double s)
{
	return (int64_t)llround(s * 1e9);
}

int modes_init(struct modes *m, const struct modes_config *cfg, int64_t now_ns, char *err,
	       size_t errlen)
{
	int rc;

	if (!m)
		return aalr_fail(err, errlen, -EINVAL, "modes: no state");
	rc = modes_config_check(cfg, err, errlen);
	if (rc)
		return rc;
	memset(m, 0, sizeof(*m));
	m->cfg = *cfg;
	m->melted_dwell_ns = s_to_ns(cfg->melted_dwell_s);
	m->frozen_dwell_ns = s_to_ns(cfg->frozen_dwell_s);
	m->state = MODES_START;
	m->now_ns = now_ns;
	m->entered_ns = now_ns;
	m->next_seq = 1;
	m->dwell_since_ns = -1;
	m->wait_acc_ns = -1;
	m->last_row = -1;
	m->timeout_row = -1;
	return 0;
}

int64_t modes__timeout_ns(const struct modes *m, uint32_t tmo)
{
	switch (tmo) {
	case MODES_TMO_TO_AQUATIC: return s_to_ns(m->cfg.to_aquatic_timeout_s);
	case MODES_TMO_STOP: return s_to_ns(m->cfg.stop_timeout_s);
	case MODES_TMO_HOME: return s_to_ns(m->cfg.home_timeout_s);
	case MODES_TMO_FREEZE: return s_to_ns(m->cfg.freeze_timeout_s);
	case MODES_TMO_PROBE: return s_to_ns(m->cfg.probe_timeout_s);
	case MODES_TMO_RESET: return s_to_ns(m->cfg.reset_timeout_s);
	default: return 0;
	}
}

/* ---- helpers for the table ---- */

struct aalr_abi_setpoint *modes__sp(struct modes *m, uint32_t kind)
{
	struct modes_out *o = m->out;
	struct aalr_abi_setpoint *sp;

	if (o->n_setpoints >= MODES_MAX_SETPOINTS)
		return NULL; /* no row pushes more than eight */
	sp = &o->sp[o->n_setpoints++];
	memset(sp, 0, sizeof(*sp));
	sp->seq = m->next_seq++;
	sp->sent_mono_ns = m->now_ns;
	sp->kind = kind;
	return sp;
}

void modes__log(struct modes *m, const char *fmt, ...)
{
	struct modes_out *o = m->out;
	va_list ap;

	if (o->n_logs >= MODES_MAX_LOGS) {
		o->logs_dropped++;
		return;
	}
	va_start(ap, fmt);
	vsnprintf(o->log[o->n_logs++], MODES_LOG_LEN, fmt, ap);
	va_end(ap);
}

void modes__why(struct modes *m, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(m->why, sizeof(m->why), fmt, ap);
	va_end(ap);
}

void modes__why_add(struct modes *m, const char *fmt, ...)
{
	size_t n = strlen(m->why);
	va_list ap;

	if (n + 1 >= sizeof(m->why))
		return;
	va_start(ap, fmt);
	vsnprintf(m->why + n, sizeof(m->why) - n, fmt, ap);
	va_end(ap);
}

uint32_t modes__arm_mask(const struct modes *m)
{
	uint32_t n = m->have_status ? m->n_arms : AALR_ABI_MAX_ARMS;

	return n ? (1u << n) - 1u : 0;
}

uint32_t modes__zone_mask(const struct modes *m)
{
	uint32_t n = m->have_status ? m->n_zones : AALR_ABI_MAX_ZONES;

	return n ? (1u << n) - 1u : 0;
}

bool modes__zone_frozen(const struct modes *m, uint32_t z)
{
	const struct modes_zone *zn = &m->zone[z];

	return zn->valid && zn->recalesced && zn->temp_c <= zn->peak_c - m->cfg.freeze_drop_k &&
	       zn->temp_c <= m->cfg.freeze_below_c;
}

bool modes__zone_unknown_cold(const struct modes *m, uint32_t z)
{
	const struct modes_zone *zn = &m->zone[z];

	return zn->valid && !zn->liquid_seen && zn->temp_c <= m->cfg.freeze_below_c;
}

/* ---- the zones' evidence ---- */

static void zone_sample(struct modes *m, uint32_t z, int32_t temp_mc)
{
	struct modes_zone *zn = &m->zone[z];
	const struct modes_config *c = &m->cfg;
	double t = temp_mc / 1000.0;

	zn->valid = temp_mc != INT32_MAX;
	if (!zn->valid)
		return;
	zn->temp_c = t;
	if (t >= c->melt_c + c->melted_margin_k) {
		/* (Re)melted: any evidence of freezing is void. */
		zn->liquid_seen = true;
		zn->recalesced = false;
		zn->min_c = t;
		zn->peak_c = t;
		return;
	}
	if (!zn->liquid_seen)
		return;
	if (zn->recalesced) {
		if (t > zn->peak_c)
			zn->peak_c = t;
		return;
	}
	if (t < zn->min_c)
		zn->min_c = t;
	/* Only a deep undercooling nucleates: a small rise just below the
	 * melting point (rowing stops, the film coefficient falls) is not one. */
	if (zn->min_c <= c->melt_c - c->recal_undercool_k && t >= zn->min_c + c->recal_rise_k) {
		zn->recalesced = true;
		zn->jump_from_c = zn->min_c;
		zn->jump_to_c = t;
		zn->peak_c = t;
	}
}

static void take_status(struct modes *m, const struct aalr_abi_status *st)
{
	/* Another process's words: counts bounded before they index. */
	m->n_arms = st->n_arms <= AALR_ABI_MAX_ARMS ? st->n_arms : AALR_ABI_MAX_ARMS;
	m->n_zones = st->n_zones <= AALR_ABI_MAX_ZONES ? st->n_zones : AALR_ABI_MAX_ZONES;
	m->rt_state = st->state;
	m->rt_fault = st->fault;
	m->rt_now_ns = st->now_mono_ns;
	memcpy(m->rt_reason, st->fault_reason, sizeof(m->rt_reason));
	m->rt_reason[sizeof(m->rt_reason) - 1] = '\0';
	for (uint32_t i = 0; i < m->n_arms; i++)
		m->torque_on[i] = st->arms[i].now.torque_on != 0;
	for (uint32_t z = 0; z < m->n_zones; z++)
		zone_sample(m, z, st->zones[z].now.temp_mc);
	m->have_status = true;
}

static bool all_melted(const struct modes *m)
{
	if (m->n_zones == 0)
		return false;
	for (uint32_t z = 0; z < m->n_zones; z++)
		if (!(m->zone[z].valid && m->zone[z].temp_c >= m->cfg.melt_c + m->cfg.melted_margin_k))
			return false;
	return true;
}

static bool all_frozen(const struct modes *m)
{
	for (uint32_t z = 0; z < m->n_zones; z++)
		if (!(modes__zone_frozen(m, z) || (m->cfg.probe_on && modes__zone_unknown_cold(m, z))))
			return false;
	return true;
}

/* The dwell's condition in this state, judged on each status. */
static void dwell_update(struct modes *m)
{
	bool cond;

	if (m->state == MODES_TO_AQUATIC)
		cond = all_melted(m);
	else if (m->state == MODES_TO_AERIAL_COOLING)
		cond = all_frozen(m);
	else
		cond = false;
	if (!cond)
		m->dwell_since_ns = -1;
	else if (m->dwell_since_ns < 0)
		m->dwell_since_ns = m->now_ns;
}

/* ---- the walk ---- */

static bool row_matches(const struct modes__row *r, const struct modes *m,
			const struct modes_input *in)
{
	if (r->info.in != in->kind)
		return false;
	if (r->info.state != MODES_ANY && r->info.state != m->state)
		return false;
	return !r->guard || r->guard(m, in);
}

static void dispatch(struct modes *m, const struct modes_input *in)
{
	for (uint32_t i = 0; i < modes__n_rows; i++) {
		const struct modes__row *r = &modes__rows[i];
		uint32_t from = m->state;

		if (!row_matches(r, m, in))
			continue;
		m->last_row = (int32_t)i;
		m->why[0] = '\0';
		if (r->action)
			r->action(m, in);
		if (r->info.next == MODES_SAME)
			return;
		m->state = r->info.next;
		m->entered_ns = m->now_ns;
		m->dwell_since_ns = -1;
		m->deadline_ns = r->info.timeout ? m->now_ns + modes__timeout_ns(m, r->info.timeout) : 0;
		modes__log(m, "%s -> %s: %s", modes_state_name(from), modes_state_name(m->state),
			   m->why[0] ? m->why : r->info.what);
		return;
	}
	m->last_row = -1;
}

static bool is_rt(enum modes_in k)
{
	return k >= MODES_IN_RT_FAULT && k <= MODES_IN_RT_OTHER;
}

int modes_feed(struct modes *m, const struct modes_input *in, struct modes_out *out)
{
	if (!m || !in || !out || !(in->kind >= MODES_IN_STATUS && in->kind < MODES_IN_TIMEOUT))
		return -EINVAL;
	if ((in->kind == MODES_IN_STATUS && !in->status) || (is_rt(in->kind) && !in->event))
		return -EINVAL;
	memset(out, 0, offsetof(struct modes_out, log));
	out->probe_wanted = false;
	m->out = out;
	m->rc = 0;
	m->timeout_row = -1;
	/* A clock going back is taken as no time passing. */
	if (in->now_ns > m->now_ns)
		m->now_ns = in->now_ns;
	if (m->deadline_ns && m->now_ns >= m->deadline_ns) {
		struct modes_input t = { .kind = MODES_IN_TIMEOUT, .now_ns = m->now_ns };

		m->deadline_ns = 0;
		dispatch(m, &t);
		m->timeout_row = m->last_row;
	}
	if (in->kind == MODES_IN_STATUS) {
		take_status(m, in->status);
		dwell_update(m);
	}
	if (in->kind == MODES_IN_RT_ACCEPTED && m->wait_seq && in->event->ref_seq == m->wait_seq)
		m->wait_acc_ns = in->event->t_mono_ns;
	dispatch(m, in);
	out->state = m->state;
	m->out = NULL;
	return m->rc;
}

int modes_status(struct modes *m, const struct aalr_abi_status *st, int64_t now_ns,
		 struct modes_out *out)
{
	struct modes_input in = { .kind = MODES_IN_STATUS, .now_ns = now_ns, .status = st };

	return modes_feed(m, &in, out);
}

static enum modes_in rt_kind(uint32_t kind)
{
	switch (kind) {
	case AALR_EV_FAULT: return MODES_IN_RT_FAULT;
	case AALR_EV_ACCEPTED: return MODES_IN_RT_ACCEPTED;
	case AALR_EV_REJECTED:
	case AALR_EV_RESET_REFUSED: return MODES_IN_RT_REJECTED;
	case AALR_EV_STATE: return MODES_IN_RT_STATE;
	case AALR_EV_UNREACHABLE: return MODES_IN_RT_UNREACHABLE;
	case AALR_EV_INFO: return MODES_IN_RT_INFO;
	default: return MODES_IN_RT_OTHER;
	}
}

int modes_rt_event(struct modes *m, const struct aalr_abi_event *ev, int64_t now_ns,
		   struct modes_out *out)
{
	struct modes_input in = { .now_ns = now_ns, .event = ev };

	if (!ev)
		return -EINVAL;
	in.kind = rt_kind(ev->kind);
	return modes_feed(m, &in, out);
}

int modes_request(struct modes *m, enum modes_in kind, int64_t now_ns, struct modes_out *out)
{
	struct modes_input in = { .kind = kind, .now_ns = now_ns };

	if (!(kind >= MODES_IN_REQ_AQUATIC && kind <= MODES_IN_REQ_RESET) || kind == MODES_IN_REQ_ROW)
		return -EINVAL;
	return modes_feed(m, &in, out);
}

static const char *const state_names[MODES_STATE_COUNT] = {
	[MODES_START] = "START",
	[MODES_AERIAL] = "AERIAL",
	[MODES_TO_AQUATIC] = "TO_AQUATIC",
	[MODES_AQUATIC] = "AQUATIC",
	[MODES_AQUATIC_HALTED] = "AQUATIC_HALTED",
	[MODES_TO_AERIAL_STOPPING] = "TO_AERIAL.STOPPING",
	[MODES_TO_AERIAL_HOMING] = "TO_AERIAL.HOMING",
	[MODES_TO_AERIAL_COOLING] = "TO_AERIAL.COOLING",
	[MODES_TO_AERIAL_PROBING] = "TO_AERIAL.PROBING",
	[MODES_FAULT] = "FAULT",
	[MODES_FAULT_RESETTING] = "FAULT.RESETTING",
	[MODES_ESTOP] = "ESTOP",
};

const char *modes_state_name(uint32_t state)
{
	if (state == MODES_ANY)
		return "*";
	return state < MODES_STATE_COUNT ? state_names[state] : "?";
}

static const char *const in_names[MODES_IN_COUNT] = {
	[MODES_IN_STATUS] = "status",
	[MODES_IN_RT_FAULT] = "rt-fault",
	[MODES_IN_RT_ACCEPTED] = "rt-accepted",
	[MODES_IN_RT_REJECTED] = "rt-rejected",
	[MODES_IN_RT_STATE] = "rt-state",
	[MODES_IN_RT_UNREACHABLE] = "rt-unreachable",
	[MODES_IN_RT_INFO] = "rt-info",
	[MODES_IN_RT_OTHER] = "rt-other",
	[MODES_IN_REQ_AQUATIC] = "req-aquatic",
	[MODES_IN_REQ_AERIAL] = "req-aerial",
	[MODES_IN_REQ_ROW] = "req-row",
	[MODES_IN_REQ_STOP] = "req-stop",
	[MODES_IN_REQ_ESTOP] = "req-estop",
	[MODES_IN_REQ_RESET] = "req-reset",
	[MODES_IN_PROBE] = "probe",
	[MODES_IN_TICK] = "tick",
	[MODES_IN_TIMEOUT] = "timeout",
};

const char *modes_in_name(uint32_t in)
{
	return in < MODES_IN_COUNT ? in_names[in] : "?";
}

const struct modes_row_info *modes_row(uint32_t i)
{
	return i < modes__n_rows ? &modes__rows[i].info : NULL;
}

uint32_t modes_n_rows(void)
{
	return modes__n_rows;
}

uint64_t modes_take_seq(struct modes *m)
{
	return m->next_seq++;
}

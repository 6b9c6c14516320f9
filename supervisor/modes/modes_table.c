/* SPDX-License-Identifier: MIT */
/*
 * The mode machine's table: (state, input) -> guard, action, next state,
 * the timeout the next state arms. Walked in order, first match wins, so
 * the rows for every state (ESTOP, a fault) come first and the refusals
 * last. Guards only read; actions push setpoints, note the reason of the
 * transition in m->why and log what is not a transition.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "modes_internal.h"

/* ---- guards ---- */

static bool rt_still(uint32_t s)
{
	return s == AALR_STATE_HOLD || s == AALR_STATE_IDLE;
}

/* The setpoint waited on was accepted, and the status is from then or later. */
static bool wait_applied(const struct modes *m)
{
	return m->wait_seq && m->wait_acc_ns >= 0 && m->rt_now_ns >= m->wait_acc_ns;
}

static bool g_rt_fault_here(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->state != MODES_FAULT && m->state != MODES_ESTOP;
}

static bool g_status_fault(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->rt_fault != AALR_FAULT_NONE && m->state != MODES_FAULT &&
	       m->state != MODES_FAULT_RESETTING && m->state != MODES_ESTOP;
}

static bool g_have_zones(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->have_status && m->n_zones > 0;
}

static bool g_melted_dwell(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->dwell_since_ns >= 0 && m->now_ns - m->dwell_since_ns >= m->melted_dwell_ns;
}

static bool zone_refreezing(const struct modes *m, uint32_t z)
{
	const struct modes_zone *zn = &m->zone[z];

	return zn->valid &&
	       (zn->recalesced || !(zn->temp_c > m->cfg.nucleation_c + m->cfg.refreeze_margin_k));
}

static bool g_refreezing(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	for (uint32_t z = 0; z < m->n_zones; z++)
		if (zone_refreezing(m, z))
			return true;
	return false;
}

static bool g_row_valid(const struct modes *m, const struct modes_input *in)
{
	const struct modes_row_params *r = &in->row;

	(void)m;
	return r->amplitude_deg > 0 && r->amplitude_deg <= 360 && r->freq_hz > 0 &&
	       r->freq_hz <= 20 && r->offset_deg >= -180 && r->offset_deg <= 180 &&
	       r->centre_deg >= -180 && r->centre_deg <= 180;
}

static bool g_stopped(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	if (!rt_still(m->rt_state))
		return false;
	return m->wait_seq == 0 || wait_applied(m);
}

static bool g_waited(const struct modes *m, const struct modes_input *in)
{
	return m->wait_seq && in->event->ref_seq == m->wait_seq;
}

static bool all_torque(const struct modes *m)
{
	for (uint32_t i = 0; i < m->n_arms; i++)
		if (!m->torque_on[i])
			return false;
	return true;
}

static bool g_torque_ready(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->homing_torque && wait_applied(m) && all_torque(m) &&
	       m->rt_state == AALR_STATE_HOLD;
}

/* RT's INFO that a torque on asked for here ended with the torque off
 * (rt/ctrl: "torque on failed: ...", "torque on dropped: ...", "...:
 * torque stays off", "...: torque off again"): after the TORQUE was
 * accepted, so not an older attempt's. The INFO event has no code: its
 * text is RT's contract here. */
static bool g_torque_failed(const struct modes *m, const struct modes_input *in)
{
	const char *r = in->event->reason;
	char text[sizeof(in->event->reason) + 1];

	if (!(m->homing_torque && m->wait_seq && m->wait_acc_ns >= 0 &&
	      in->event->t_mono_ns >= m->wait_acc_ns))
		return false;
	memcpy(text, r, sizeof(in->event->reason));
	text[sizeof(in->event->reason)] = '\0';
	return strstr(text, "torque on failed") || strstr(text, "torque on dropped") ||
	       strstr(text, "torque stays off") || strstr(text, "torque off again");
}

static bool g_homed(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	if (m->n_arms == 0)
		return true;
	return !m->homing_torque && wait_applied(m) && m->rt_state == AALR_STATE_HOLD;
}

static bool g_frozen_dwell(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->dwell_since_ns >= 0 && m->now_ns - m->dwell_since_ns >= m->frozen_dwell_ns;
}

static bool g_frozen_dwell_probe(const struct modes *m, const struct modes_input *in)
{
	return m->cfg.probe_on && g_frozen_dwell(m, in);
}

static bool g_rigid(const struct modes *m, const struct modes_input *in)
{
	const struct modes_probe *p = &in->probe;

	if (!(p->n_arms == m->n_arms && p->n_arms >= 1))
		return false;
	for (uint32_t i = 0; i < p->n_arms; i++)
		if (!(p->k_nm_rad[i] >= m->cfg.probe_rigid_nm_rad && p->k_nm_rad[i] <= 1e6))
			return false;
	return true;
}

static bool g_reset_done(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return wait_applied(m) && m->rt_fault == AALR_FAULT_NONE;
}

static bool g_on_way_to_aerial(const struct modes *m, const struct modes_input *in)
{
	(void)in;
	return m->state == MODES_START || m->state == MODES_AERIAL ||
	       (m->state >= MODES_TO_AERIAL_STOPPING && m->state <= MODES_TO_AERIAL_PROBING);
}

/* ---- helpers of the actions ---- */

static void wait_for(struct modes *m, const struct aalr_abi_setpoint *sp)
{
	m->wait_seq = sp ? sp->seq : 0;
	m->wait_acc_ns = -1;
}

static void push_heat_mask(struct modes *m, bool on, uint32_t mask)
{
	struct aalr_abi_setpoint *sp = mask ? modes__sp(m, AALR_SP_HEAT) : NULL;

	if (!sp)
		return;
	sp->zone_mask = mask;
	sp->on = on;
	for (uint32_t z = 0; z < AALR_ABI_MAX_ZONES; z++)
		if (on && (mask & (1u << z)))
			sp->target_c[z] = m->cfg.aquatic_target_c;
}

/* Without a status the counts are unknown and RT refuses a mask beyond
 * them: one setpoint per possible zone, so the ones that exist are
 * switched whatever their number. */
static void push_heat(struct modes *m, bool on)
{
	if (m->have_status) {
		push_heat_mask(m, on, modes__zone_mask(m));
		return;
	}
	for (uint32_t z = 0; z < AALR_ABI_MAX_ZONES; z++)
		push_heat_mask(m, on, 1u << z);
}

static struct aalr_abi_setpoint *push_torque(struct modes *m, bool on)
{
	struct aalr_abi_setpoint *sp = NULL;
	uint32_t n = m->have_status ? 1 : AALR_ABI_MAX_ARMS;

	for (uint32_t i = 0; i < n; i++) {
		uint32_t mask = m->have_status ? modes__arm_mask(m) : 1u << i;

		sp = mask ? modes__sp(m, AALR_SP_TORQUE) : NULL;
		if (sp) {
			sp->arm_mask = mask;
			sp->on = on;
		}
	}
	return sp;
}

/* The status lags the setpoints: a ROW just pushed may not show yet. */
static struct aalr_abi_setpoint *push_stop_if_rowing(struct modes *m)
{
	if (m->rt_state != AALR_STATE_ROWING && !m->row_sent)
		return NULL;
	m->row_sent = false;
	return modes__sp(m, AALR_SP_STOP);
}

/* "zone 1", "zones 1-4" */
static void zones_words(const struct modes *m, char *buf, size_t len)
{
	if (m->n_zones == 1)
		snprintf(buf, len, "zone 1");
	else
		snprintf(buf, len, "zones 1-%u", m->n_zones);
}

static void why_zone_phase(struct modes *m, uint32_t z)
{
	const struct modes_zone *zn = &m->zone[z];
	const struct modes_config *c = &m->cfg;

	if (!zn->valid)
		modes__why_add(m, "; zone %u: no reading", z + 1);
	else if (modes__zone_frozen(m, z))
		modes__why_add(m, "; zone %u frozen: recalescence %.1f -> %.1f degC, now %.1f degC",
			       z + 1, zn->jump_from_c, zn->jump_to_c, zn->temp_c);
	else if (zn->recalesced)
		modes__why_add(m,
			       "; zone %u freezing: recalescence %.1f -> %.1f degC, now %.1f degC "
			       "(frozen at %.1f K below the peak %.1f degC and below %.1f degC)",
			       z + 1, zn->jump_from_c, zn->jump_to_c, zn->temp_c, c->freeze_drop_k,
			       zn->peak_c, c->freeze_below_c);
	else if (zn->liquid_seen)
		modes__why_add(m,
			       "; zone %u still supercooled: %.1f degC, no recalescence seen "
			       "(lowest %.1f degC since it melted)",
			       z + 1, zn->temp_c, zn->min_c);
	else if (zn->temp_c <= c->freeze_below_c)
		modes__why_add(m, "; zone %u not seen melted, %.1f degC: %s", z + 1, zn->temp_c,
			       c->probe_on ? "left to the probe" : "no evidence of its phase (probe off)");
	else
		modes__why_add(m, "; zone %u not seen melted, %.1f degC: not below %.1f degC",
			       z + 1, zn->temp_c, c->freeze_below_c);
}

static const char *cause_of(const struct modes_input *in)
{
	switch (in->kind) {
	case MODES_IN_STATUS: return "start: the joints' phase is unknown";
	case MODES_IN_REQ_AERIAL: return "requested";
	default: return "reset";
	}
}

/* ---- actions ---- */

static void a_fault(struct modes *m, const struct modes_input *in)
{
	const struct aalr_abi_event *ev = in->event;

	wait_for(m, NULL);
	m->fault_code = ev->code;
	modes__why(m, "RT fault %s: %.*s", aalr_abi_fault_name(ev->code),
		   (int)sizeof(ev->reason), ev->reason);
}

static void a_fault_from_status(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	m->fault_code = m->rt_fault;
	modes__why(m, "RT reads fault %s latched: %s", aalr_abi_fault_name(m->rt_fault),
		   m->rt_reason);
}

static void a_fault_note(struct modes *m, const struct modes_input *in)
{
	const struct aalr_abi_event *ev = in->event;

	modes__log(m, "%s: RT fault %s as well: %.*s", modes_state_name(m->state),
		   aalr_abi_fault_name(ev->code), (int)sizeof(ev->reason), ev->reason);
}

static void a_estop(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	m->row_sent = false;
	push_torque(m, false);
	push_heat(m, false);
	modes__why(m, "emergency stop: torque off, heater off");
	if (m->state == MODES_ESTOP)
		modes__log(m, "ESTOP: again: torque off, heater off");
}

static void a_heat_on(struct modes *m, const struct modes_input *in)
{
	char zw[32];

	(void)in;
	wait_for(m, NULL);
	push_heat(m, true);
	zones_words(m, zw, sizeof(zw));
	modes__why(m, "requested; heating %s to %.1f degC (done above %.1f degC for %g s)", zw,
		   m->cfg.aquatic_target_c, m->cfg.melt_c + m->cfg.melted_margin_k,
		   m->cfg.melted_dwell_s);
}

static void a_melted(struct modes *m, const struct modes_input *in)
{
	char zw[32];

	(void)in;
	zones_words(m, zw, sizeof(zw));
	modes__why(m, "%s above %.1f degC for %g s; rowing allowed", zw,
		   m->cfg.melt_c + m->cfg.melted_margin_k, m->cfg.melted_dwell_s);
}

static void a_melt_timeout(struct modes *m, const struct modes_input *in)
{
	const struct modes_config *c = &m->cfg;
	double want = c->melt_c + c->melted_margin_k;
	bool named = false;

	(void)in;
	push_heat(m, false);
	modes__why(m, "not melted within %g s (want above %.1f degC for %g s)",
		   c->to_aquatic_timeout_s, want, c->melted_dwell_s);
	for (uint32_t z = 0; z < m->n_zones; z++) {
		const struct modes_zone *zn = &m->zone[z];

		if (!zn->valid)
			modes__why_add(m, "; zone %u: no reading", z + 1);
		else if (!(zn->temp_c >= want))
			modes__why_add(m, "; zone %u at %.1f degC", z + 1, zn->temp_c);
		else
			continue;
		named = true;
	}
	if (!named)
		modes__why_add(m, "; every zone above only since %.1f s ago",
			       m->dwell_since_ns >= 0 ? (m->now_ns - m->dwell_since_ns) / 1e9 : 0.0);
	modes__why_add(m, "; heater off");
}

static void a_halt(struct modes *m, const struct modes_input *in)
{
	const struct modes_config *c = &m->cfg;
	struct aalr_abi_setpoint *sp = push_stop_if_rowing(m);
	bool first = true;

	(void)in;
	wait_for(m, sp);
	for (uint32_t z = 0; z < m->n_zones; z++) {
		const struct modes_zone *zn = &m->zone[z];

		if (!zone_refreezing(m, z))
			continue;
		if (zn->recalesced)
			modes__why_add(m, "%szone %u refreezing: recalescence %.1f -> %.1f degC",
				       first ? "" : "; ", z + 1, zn->jump_from_c, zn->jump_to_c);
		else
			modes__why_add(m, "%szone %u at %.1f degC, near the nucleation point %.1f degC",
				       first ? "" : "; ", z + 1, zn->temp_c, c->nucleation_c);
		first = false;
	}
	modes__why_add(m, sp ? "; rowing stopped at a stroke end" : "; not rowing: rowing refused");
}

static void a_row(struct modes *m, const struct modes_input *in)
{
	struct aalr_abi_setpoint *sp = modes__sp(m, AALR_SP_ROW);

	if (!sp)
		return;
	m->row_sent = true;
	sp->amplitude_deg = in->row.amplitude_deg;
	sp->freq_hz = in->row.freq_hz;
	sp->offset_deg = in->row.offset_deg;
	sp->centre_deg = in->row.centre_deg;
	sp->accel_reg = in->row.accel_reg;
}

static void a_row_invalid(struct modes *m, const struct modes_input *in)
{
	const struct modes_row_params *r = &in->row;

	m->rc = -EINVAL;
	modes__log(m,
		   "refused: row amplitude %g deg, freq %g Hz, offset %g deg, centre %g deg: "
		   "want amplitude in (0, 360], freq in (0, 20], offset and centre in [-180, 180]",
		   r->amplitude_deg, r->freq_hz, r->offset_deg, r->centre_deg);
}

static void a_stop(struct modes *m, const struct modes_input *in)
{
	(void)in;
	push_stop_if_rowing(m);
}

static void a_unreachable(struct modes *m, const struct modes_input *in)
{
	modes__log(m,
		   "%s: zone %d target unreachable: normal in water (the gallium stays liquid "
		   "supercooled); watching for refreezing",
		   modes_state_name(m->state), in->event->index + 1);
}

static void a_begin_aerial(struct modes *m, const struct modes_input *in)
{
	struct aalr_abi_setpoint *sp = push_stop_if_rowing(m);

	wait_for(m, sp);
	modes__why(m, "%s; %s", cause_of(in), sp ? "stopping at a stroke end" : "not rowing");
}

static void a_stop_refused(struct modes *m, const struct modes_input *in)
{
	/* Rowing ended on its own between the status and the STOP: the state
	 * alone says when the arms are still. */
	wait_for(m, NULL);
	modes__log(m, "%s: RT refused STOP (%.*s): waiting for a hold", modes_state_name(m->state),
		   (int)sizeof(in->event->reason), in->event->reason);
}

static void a_stop_timeout(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	modes__sp(m, AALR_SP_HOLD);
	modes__why(m, "no stroke end within %g s (RT %s): HOLD", m->cfg.stop_timeout_s,
		   aalr_abi_state_name(m->rt_state));
}

static void a_begin_home(struct modes *m, const struct modes_input *in)
{
	struct aalr_abi_setpoint *sp;

	(void)in;
	m->homing_torque = false;
	if (m->n_arms == 0) {
		wait_for(m, NULL);
		modes__why(m, "stopped; no arms to home");
		return;
	}
	if (!all_torque(m)) {
		m->homing_torque = true;
		wait_for(m, push_torque(m, true));
		modes__why(m, "stopped; torque on, then home to %g deg", m->cfg.home_centre_deg);
		return;
	}
	sp = modes__sp(m, AALR_SP_HOME);
	if (sp)
		sp->centre_deg = m->cfg.home_centre_deg;
	wait_for(m, sp);
	modes__why(m, "stopped; homing to %g deg", m->cfg.home_centre_deg);
}

static void a_send_home(struct modes *m, const struct modes_input *in)
{
	struct aalr_abi_setpoint *sp = modes__sp(m, AALR_SP_HOME);

	(void)in;
	if (sp)
		sp->centre_deg = m->cfg.home_centre_deg;
	m->homing_torque = false;
	wait_for(m, sp);
	modes__log(m, "%s: torque on; homing to %g deg", modes_state_name(m->state),
		   m->cfg.home_centre_deg);
}

static void a_rt_refused(struct modes *m, const struct modes_input *in)
{
	const struct aalr_abi_event *ev = in->event;

	wait_for(m, NULL);
	modes__why(m, "RT refused setpoint %llu: %.*s: %.*s", (unsigned long long)ev->ref_seq,
		   (int)sizeof(ev->field), ev->field, (int)sizeof(ev->reason), ev->reason);
}

static void a_torque_failed(struct modes *m, const struct modes_input *in)
{
	const struct aalr_abi_event *ev = in->event;

	wait_for(m, NULL);
	m->homing_torque = false;
	if (ev->index >= 0)
		modes__why(m, "arm %d: %.*s", ev->index + 1, (int)sizeof(ev->reason), ev->reason);
	else
		modes__why(m, "%.*s", (int)sizeof(ev->reason), ev->reason);
}

static void a_home_timeout(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	modes__sp(m, AALR_SP_HOLD);
	modes__why(m, "not homed within %g s (RT %s): HOLD", m->cfg.home_timeout_s,
		   aalr_abi_state_name(m->rt_state));
}

static void a_cool(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	push_heat(m, false);
	modes__why(m, "homed to %g deg; heater off, waiting for every zone to freeze",
		   m->cfg.home_centre_deg);
}

static void why_frozen(struct modes *m, const char *then)
{
	modes__why(m, "every zone frozen for %g s: %s", m->cfg.frozen_dwell_s, then);
	for (uint32_t z = 0; z < m->n_zones; z++)
		why_zone_phase(m, z);
}

static void a_probe_start(struct modes *m, const struct modes_input *in)
{
	(void)in;
	m->out->probe_wanted = true;
	why_frozen(m, "stiffness probe");
}

static void a_frozen(struct modes *m, const struct modes_input *in)
{
	(void)in;
	why_frozen(m, "rigid (no probe)");
}

static void a_freeze_timeout(struct modes *m, const struct modes_input *in)
{
	(void)in;
	modes__why(m, "not frozen within %g s", m->cfg.freeze_timeout_s);
	for (uint32_t z = 0; z < m->n_zones; z++)
		if (!modes__zone_frozen(m, z))
			why_zone_phase(m, z);
}

static void why_probe(struct modes *m, const struct modes_probe *p)
{
	for (uint32_t i = 0; i < p->n_arms && i < AALR_ABI_MAX_ARMS; i++)
		modes__why_add(m, "%sarm %u K_J %.4f N m/rad", i ? ", " : "", i + 1, p->k_nm_rad[i]);
}

static void a_rigid(struct modes *m, const struct modes_input *in)
{
	(void)in;
	modes__why(m, "stiffness probe rigid (at least %g N m/rad): ", m->cfg.probe_rigid_nm_rad);
	why_probe(m, &in->probe);
}

static void a_not_rigid(struct modes *m, const struct modes_input *in)
{
	const struct modes_probe *p = &in->probe;

	if (p->n_arms != m->n_arms) {
		modes__why(m, "stiffness probe reported %u arms of %u", p->n_arms, m->n_arms);
		return;
	}
	modes__why(m, "stiffness probe not rigid (want at least %g N m/rad): ",
		   m->cfg.probe_rigid_nm_rad);
	why_probe(m, p);
}

static void a_probe_timeout(struct modes *m, const struct modes_input *in)
{
	(void)in;
	modes__why(m, "no stiffness probe result within %g s", m->cfg.probe_timeout_s);
}

static void a_probe_ignored(struct modes *m, const struct modes_input *in)
{
	(void)in;
	modes__log(m, "%s: a stiffness probe result outside TO_AERIAL.PROBING: ignored",
		   modes_state_name(m->state));
}

static void a_reset(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, modes__sp(m, AALR_SP_FAULT_RESET));
	modes__why(m, "reset requested: FAULT_RESET");
}

static void a_reset_done(struct modes *m, const struct modes_input *in)
{
	(void)in;
	wait_for(m, NULL);
	modes__why(m, "RT accepted the reset and reads no fault");
}

static void a_reset_refused(struct modes *m, const struct modes_input *in)
{
	const struct aalr_abi_event *ev = in->event;

	wait_for(m, NULL);
	modes__why(m, "RT refused the reset: %s: %.*s", aalr_abi_fault_name(ev->code),
		   (int)sizeof(ev->reason), ev->reason);
}

static void a_reset_timeout(struct modes *m, const struct modes_input *in)
{
	(void)in;
	if (m->wait_acc_ns >= 0)
		modes__why(m, "no reset within %g s: RT accepted it but its status still reads %s",
			   m->cfg.reset_timeout_s, aalr_abi_fault_name(m->rt_fault));
	else
		modes__why(m, "no reset within %g s: RT did not answer (the fault: %s)",
			   m->cfg.reset_timeout_s, aalr_abi_fault_name(m->fault_code));
	wait_for(m, NULL);
}

static void a_estop_reset(struct modes *m, const struct modes_input *in)
{
	(void)in;
	modes__why(m, "reset after the emergency stop");
}

static void a_already(struct modes *m, const struct modes_input *in)
{
	modes__log(m, "%s: %s: nothing to do", modes_state_name(m->state), modes_in_name(in->kind));
}

static const char *refusal_hint(const struct modes *m, enum modes_in kind)
{
	if (m->state == MODES_ESTOP)
		return "reset the emergency stop first";
	if (m->state == MODES_FAULT || m->state == MODES_FAULT_RESETTING)
		return kind == MODES_IN_REQ_RESET ? "a reset is under way" : "reset the fault first";
	switch (kind) {
	case MODES_IN_REQ_ROW:
		return m->state == MODES_AQUATIC_HALTED ? "rowing stopped: a joint is refreezing"
							: "rowing only in AQUATIC";
	case MODES_IN_REQ_RESET: return "no fault to reset";
	case MODES_IN_REQ_AQUATIC: return "from AERIAL or AQUATIC_HALTED only";
	case MODES_IN_REQ_AERIAL: return "not from here";
	default: return "not in this state";
	}
}

static void a_refuse(struct modes *m, const struct modes_input *in)
{
	m->rc = -EBUSY;
	modes__log(m, "refused: %s in %s: %s", modes_in_name(in->kind), modes_state_name(m->state),
		   refusal_hint(m, in->kind));
}

/* ---- the table ---- */

#define ROW(st, input, g, a, nx, tmo, text)                                                    \
	{ { (st), (input), (nx), (tmo), (g) != NULL, (text) }, (g), (a) }
#define ANY MODES_ANY
#define SAME MODES_SAME

const struct modes__row modes__rows[] = {
	/* From anywhere. */
	ROW(ANY, MODES_IN_REQ_ESTOP, NULL, a_estop, MODES_ESTOP, 0,
	    "an emergency stop: torque off, heater off"),
	ROW(ANY, MODES_IN_RT_FAULT, g_rt_fault_here, a_fault, MODES_FAULT, 0,
	    "an RT fault"),
	ROW(ANY, MODES_IN_STATUS, g_status_fault, a_fault_from_status, MODES_FAULT, 0,
	    "a fault latched in RT's status (its event lost)"),
	ROW(MODES_FAULT, MODES_IN_RT_FAULT, NULL, a_fault_note, SAME, 0, "another RT fault"),
	ROW(MODES_ESTOP, MODES_IN_RT_FAULT, NULL, a_fault_note, SAME, 0,
	    "an RT fault under the emergency stop"),

	/* START */
	ROW(MODES_START, MODES_IN_STATUS, NULL, a_begin_aerial, MODES_TO_AERIAL_STOPPING,
	    MODES_TMO_STOP, "the first status: the way to AERIAL"),

	/* AERIAL */
	ROW(MODES_AERIAL, MODES_IN_REQ_AQUATIC, g_have_zones, a_heat_on, MODES_TO_AQUATIC,
	    MODES_TMO_TO_AQUATIC, "mode aquatic: heat every zone"),

	/* TO_AQUATIC */
	ROW(MODES_TO_AQUATIC, MODES_IN_STATUS, g_melted_dwell, a_melted, MODES_AQUATIC, 0,
	    "every zone above melt + margin for the dwell"),
	ROW(MODES_TO_AQUATIC, MODES_IN_TIMEOUT, NULL, a_melt_timeout, MODES_FAULT, 0,
	    "not melted in time: heater off"),
	ROW(MODES_TO_AQUATIC, MODES_IN_REQ_AERIAL, NULL, a_begin_aerial, MODES_TO_AERIAL_STOPPING,
	    MODES_TMO_STOP, "mode aerial while melting"),
	ROW(MODES_TO_AQUATIC, MODES_IN_REQ_AQUATIC, NULL, a_already, SAME, 0, "already melting"),

	/* AQUATIC */
	ROW(MODES_AQUATIC, MODES_IN_STATUS, g_refreezing, a_halt, MODES_AQUATIC_HALTED, 0,
	    "a zone refreezing: STOP at a stroke end"),
	ROW(MODES_AQUATIC, MODES_IN_REQ_ROW, g_row_valid, a_row, SAME, 0, "row"),
	ROW(MODES_AQUATIC, MODES_IN_REQ_ROW, NULL, a_row_invalid, SAME, 0,
	    "row with bad parameters: refused"),
	ROW(MODES_AQUATIC, MODES_IN_REQ_STOP, NULL, a_stop, SAME, 0, "stop at a stroke end"),
	ROW(MODES_AQUATIC, MODES_IN_RT_UNREACHABLE, NULL, a_unreachable, SAME, 0,
	    "a target unreachable: normal in water"),
	ROW(MODES_AQUATIC, MODES_IN_REQ_AERIAL, NULL, a_begin_aerial, MODES_TO_AERIAL_STOPPING,
	    MODES_TMO_STOP, "mode aerial"),
	ROW(MODES_AQUATIC, MODES_IN_REQ_AQUATIC, NULL, a_already, SAME, 0, "already aquatic"),

	/* AQUATIC_HALTED */
	ROW(MODES_AQUATIC_HALTED, MODES_IN_REQ_AERIAL, NULL, a_begin_aerial,
	    MODES_TO_AERIAL_STOPPING, MODES_TMO_STOP, "mode aerial"),
	ROW(MODES_AQUATIC_HALTED, MODES_IN_REQ_AQUATIC, g_have_zones, a_heat_on, MODES_TO_AQUATIC,
	    MODES_TMO_TO_AQUATIC, "mode aquatic: melt again"),
	ROW(MODES_AQUATIC_HALTED, MODES_IN_REQ_STOP, NULL, a_stop, SAME, 0, "stop"),
	ROW(MODES_AQUATIC_HALTED, MODES_IN_RT_UNREACHABLE, NULL, a_unreachable, SAME, 0,
	    "a target unreachable"),

	/* TO_AERIAL.STOPPING */
	ROW(MODES_TO_AERIAL_STOPPING, MODES_IN_STATUS, g_stopped, a_begin_home,
	    MODES_TO_AERIAL_HOMING, MODES_TMO_HOME, "at a stroke end, held: home"),
	ROW(MODES_TO_AERIAL_STOPPING, MODES_IN_RT_REJECTED, g_waited, a_stop_refused, SAME, 0,
	    "STOP refused (rowing had ended): wait for a hold"),
	ROW(MODES_TO_AERIAL_STOPPING, MODES_IN_TIMEOUT, NULL, a_stop_timeout, MODES_FAULT, 0,
	    "no stroke end in time: HOLD"),

	/* TO_AERIAL.HOMING */
	ROW(MODES_TO_AERIAL_HOMING, MODES_IN_STATUS, g_torque_ready, a_send_home, SAME, 0,
	    "torque on: HOME"),
	ROW(MODES_TO_AERIAL_HOMING, MODES_IN_STATUS, g_homed, a_cool, MODES_TO_AERIAL_COOLING,
	    MODES_TMO_FREEZE, "homed: heater off"),
	ROW(MODES_TO_AERIAL_HOMING, MODES_IN_RT_REJECTED, g_waited, a_rt_refused, MODES_FAULT, 0,
	    "TORQUE or HOME refused"),
	ROW(MODES_TO_AERIAL_HOMING, MODES_IN_RT_INFO, g_torque_failed, a_torque_failed,
	    MODES_FAULT, 0, "RT says the torque on failed: no wait for the home timeout"),
	ROW(MODES_TO_AERIAL_HOMING, MODES_IN_TIMEOUT, NULL, a_home_timeout, MODES_FAULT, 0,
	    "not homed in time: HOLD"),

	/* TO_AERIAL.COOLING */
	ROW(MODES_TO_AERIAL_COOLING, MODES_IN_STATUS, g_frozen_dwell_probe, a_probe_start,
	    MODES_TO_AERIAL_PROBING, MODES_TMO_PROBE, "every zone frozen for the dwell: probe"),
	ROW(MODES_TO_AERIAL_COOLING, MODES_IN_STATUS, g_frozen_dwell, a_frozen, MODES_AERIAL, 0,
	    "every zone frozen for the dwell (no probe)"),
	ROW(MODES_TO_AERIAL_COOLING, MODES_IN_TIMEOUT, NULL, a_freeze_timeout, MODES_FAULT, 0,
	    "not frozen in time (still supercooled?)"),

	/* TO_AERIAL.PROBING */
	ROW(MODES_TO_AERIAL_PROBING, MODES_IN_PROBE, g_rigid, a_rigid, MODES_AERIAL, 0,
	    "the probe reads rigid"),
	ROW(MODES_TO_AERIAL_PROBING, MODES_IN_PROBE, NULL, a_not_rigid, MODES_FAULT, 0,
	    "the probe reads not rigid"),
	ROW(MODES_TO_AERIAL_PROBING, MODES_IN_TIMEOUT, NULL, a_probe_timeout, MODES_FAULT, 0,
	    "no probe result in time"),

	/* FAULT */
	ROW(MODES_FAULT, MODES_IN_REQ_RESET, NULL, a_reset, MODES_FAULT_RESETTING, MODES_TMO_RESET,
	    "reset: FAULT_RESET"),
	ROW(MODES_FAULT_RESETTING, MODES_IN_STATUS, g_reset_done, a_reset_done, MODES_START, 0,
	    "RT accepted the reset and reads no fault"),
	ROW(MODES_FAULT_RESETTING, MODES_IN_RT_REJECTED, g_waited, a_reset_refused, MODES_FAULT, 0,
	    "RT refused the reset"),
	ROW(MODES_FAULT_RESETTING, MODES_IN_TIMEOUT, NULL, a_reset_timeout, MODES_FAULT, 0,
	    "no reset in time"),

	/* ESTOP */
	ROW(MODES_ESTOP, MODES_IN_REQ_RESET, NULL, a_estop_reset, MODES_START, 0,
	    "reset: start again"),

	/* What is left: requests that are no-ops or refused, stray probe results. */
	ROW(ANY, MODES_IN_REQ_AERIAL, g_on_way_to_aerial, a_already, SAME, 0,
	    "mode aerial: already there or on the way"),
	ROW(ANY, MODES_IN_REQ_AQUATIC, NULL, a_refuse, SAME, 0, "mode aquatic: refused here"),
	ROW(ANY, MODES_IN_REQ_AERIAL, NULL, a_refuse, SAME, 0, "mode aerial: refused here"),
	ROW(ANY, MODES_IN_REQ_ROW, NULL, a_refuse, SAME, 0, "row: refused here"),
	ROW(ANY, MODES_IN_REQ_STOP, NULL, a_refuse, SAME, 0, "stop: refused here"),
	ROW(ANY, MODES_IN_REQ_RESET, NULL, a_refuse, SAME, 0, "reset: refused here"),
	ROW(ANY, MODES_IN_PROBE, NULL, a_probe_ignored, SAME, 0, "a probe result: ignored"),
};

const uint32_t modes__n_rows = sizeof(modes__rows) / sizeof(modes__rows[0]);

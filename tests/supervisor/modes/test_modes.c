/* SPDX-License-Identifier: MIT */
/*
 * supervisor/modes: the table walked row by row (every row fired, each one
 * ending where the table says), every timeout and fault path, and
 * scenarios whose temperatures come from the thermal model (models/thermal,
 * test only): melting in air, cooling in 20 degC air after a full melt
 * (supercooled: the timeout says so), cooling in 5 degC water (nucleation,
 * recalescence, frozen, the probe on the model's own stiffness -> AERIAL).
 *
 * A fake RT side answers the setpoints as aalr-rt does (ACCEPTED /
 * REJECTED events, the status block's state, torque and fault).
 */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "modes.h"
#include "tmodel.h"

#define MS 1000000LL
#define S 1000000000LL

/* ---- the fake RT side ---- */

struct fake {
	struct aalr_abi_status st;
	int64_t now_ns;
	uint64_t ev_seq;
	uint32_t n_ev;
	struct aalr_abi_event ev[64];
	bool stall_motion;      /* STOPPING / HOMING never end */
	bool silent;            /* setpoints are not answered */
	bool reset_refused;     /* the fault's cause persists */
	uint32_t refuse_kind;   /* REJECTED for this kind, 0 none */
	bool torque_fails;      /* TORQUE on: ACCEPTED, then RT's INFO, torque stays off */
	uint32_t n_sp;
	struct aalr_abi_setpoint sp[256];
	bool heat_on[AALR_ABI_MAX_ZONES];
};

struct h {
	struct modes m;
	struct fake rt;
	struct modes_out o;
	char logs[32768];
	int last_rc;
	bool probe_wanted;
};

static bool covered[256];

static void fake_event(struct fake *f, uint32_t kind, uint32_t code, uint64_t ref,
		       const char *reason)
{
	struct aalr_abi_event *e;

	assert_true(f->n_ev < 64);
	e = &f->ev[f->n_ev++];
	memset(e, 0, sizeof(*e));
	e->seq = ++f->ev_seq;
	e->t_mono_ns = f->now_ns;
	e->kind = kind;
	e->code = code;
	e->ref_seq = ref;
	e->index = -1;
	snprintf(e->reason, sizeof(e->reason), "%s", reason);
}

static void fake_apply(struct fake *f, const struct aalr_abi_setpoint *sp)
{
	struct aalr_abi_status *st = &f->st;

	assert_true(f->n_sp < 256);
	f->sp[f->n_sp++] = *sp;
	if (f->silent)
		return;
	if (sp->kind == f->refuse_kind) {
		fake_event(f, AALR_EV_REJECTED, 0, sp->seq, "not now");
		return;
	}
	switch (sp->kind) {
	case AALR_SP_ROW:
		st->state = AALR_STATE_ROWING;
		break;
	case AALR_SP_STOP:
		if (st->state != AALR_STATE_ROWING) {
			fake_event(f, AALR_EV_REJECTED, 0, sp->seq, "not rowing");
			return;
		}
		st->state = AALR_STATE_STOPPING;
		break;
	case AALR_SP_HOME:
		st->state = AALR_STATE_HOMING;
		break;
	case AALR_SP_HOLD:
		st->state = AALR_STATE_HOLD;
		break;
	case AALR_SP_TORQUE:
		if (sp->on && f->torque_fails) {
			fake_event(f, AALR_EV_ACCEPTED, 0, sp->seq, "ok");
			fake_event(f, AALR_EV_INFO, 0, 0,
				   "torque on failed: no good reply to switch it on at (it stays off)");
			f->ev[f->n_ev - 1].index = 1;
			return;
		}
		for (uint32_t i = 0; i < st->n_arms; i++)
			if (sp->arm_mask & (1u << i))
				st->arms[i].now.torque_on = (uint8_t)sp->on;
		st->state = sp->on ? AALR_STATE_HOLD : AALR_STATE_IDLE;
		break;
	case AALR_SP_HEAT:
		for (uint32_t z = 0; z < st->n_zones; z++)
			if (sp->zone_mask & (1u << z)) {
				f->heat_on[z] = sp->on;
				st->zones[z].now.target_mc = sp->on ? (int32_t)lround(sp->target_c[z] * 1000) : 0;
			}
		break;
	case AALR_SP_FAULT_RESET:
		if (f->reset_refused && st->fault) {
			fake_event(f, AALR_EV_RESET_REFUSED, st->fault, sp->seq, "the cause persists");
			return;
		}
		st->fault = AALR_FAULT_NONE;
		st->fault_reason[0] = '\0';
		break;
	default:
		break;
	}
	fake_event(f, AALR_EV_ACCEPTED, 0, sp->seq, "ok");
}

/* ---- the harness: every call checked against the table ---- */

static void check_row(struct h *h, int32_t row, uint32_t from, uint32_t kind, uint32_t to)
{
	const struct modes_row_info *r;

	if (row < 0)
		return;
	r = modes_row((uint32_t)row);
	assert_non_null(r);
	covered[row] = true;
	assert_true(r->state == MODES_ANY || r->state == from);
	assert_int_equal(r->in, kind);
	assert_int_equal(to, r->next == MODES_SAME ? from : r->next);
	(void)h;
}

static void take(struct h *h)
{
	for (uint32_t i = 0; i < h->o.n_logs; i++) {
		size_t n = strlen(h->logs);

		snprintf(h->logs + n, sizeof(h->logs) - n, "%s\n", h->o.log[i]);
	}
	if (h->o.probe_wanted)
		h->probe_wanted = true;
	for (uint32_t i = 0; i < h->o.n_setpoints; i++)
		fake_apply(&h->rt, &h->o.sp[i]);
}

static int feed(struct h *h, struct modes_input *in)
{
	uint32_t from = h->m.state, mid;
	int rc;

	in->now_ns = h->rt.now_ns;
	rc = modes_feed(&h->m, in, &h->o);
	if (h->m.timeout_row >= 0) {
		mid = modes_row((uint32_t)h->m.timeout_row)->next;
		check_row(h, h->m.timeout_row, from, MODES_IN_TIMEOUT, mid == MODES_SAME ? from : mid);
		from = mid == MODES_SAME ? from : mid;
	}
	check_row(h, h->m.last_row, from, in->kind, h->m.state);
	assert_int_equal(h->o.state, h->m.state);
	h->last_rc = rc;
	take(h);
	return rc;
}

static uint32_t in_kind(uint32_t ev_kind)
{
	switch (ev_kind) {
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

static void drain(struct h *h)
{
	for (uint32_t i = 0; i < h->rt.n_ev; i++) {
		struct aalr_abi_event ev = h->rt.ev[i];
		struct modes_input in = { .kind = in_kind(ev.kind), .event = &ev };

		feed(h, &in);
	}
	h->rt.n_ev = 0;
}

static void status(struct h *h)
{
	struct modes_input in = { .kind = MODES_IN_STATUS, .status = &h->rt.st };

	h->rt.st.now_mono_ns = h->rt.now_ns;
	feed(h, &in);
	drain(h);
}

/* RT runs @dt_ns: motions end (unless stalled), events reach the machine,
 * then a status sample. */
static void cycle(struct h *h, int64_t dt_ns)
{
	h->rt.now_ns += dt_ns;
	if (!h->rt.stall_motion &&
	    (h->rt.st.state == AALR_STATE_STOPPING || h->rt.st.state == AALR_STATE_HOMING))
		h->rt.st.state = AALR_STATE_HOLD;
	drain(h);
	status(h);
}

static int request(struct h *h, enum modes_in kind)
{
	struct modes_input in = { .kind = kind };
	int rc = feed(h, &in);

	drain(h);
	return rc;
}

static int row(struct h *h, double amp, double freq)
{
	struct modes_input in = { .kind = MODES_IN_REQ_ROW,
				  .row = { .amplitude_deg = amp, .freq_hz = freq } };
	int rc = feed(h, &in);

	drain(h);
	return rc;
}

static int probe(struct h *h, double k)
{
	struct modes_input in = { .kind = MODES_IN_PROBE };

	in.probe.n_arms = h->rt.st.n_arms;
	for (uint32_t i = 0; i < in.probe.n_arms; i++)
		in.probe.k_nm_rad[i] = k;
	return feed(h, &in);
}

static void rt_fault(struct h *h, uint32_t code, const char *reason)
{
	h->rt.st.fault = code;
	snprintf(h->rt.st.fault_reason, sizeof(h->rt.st.fault_reason), "%s", reason);
	fake_event(&h->rt, AALR_EV_FAULT, code, 0, reason);
	drain(h);
}

static void temps(struct h *h, double c)
{
	for (uint32_t z = 0; z < h->rt.st.n_zones; z++)
		h->rt.st.zones[z].now.temp_mc = (int32_t)lround(c * 1000);
}

static void tick(struct h *h, int64_t dt_ns)
{
	struct modes_input in = { .kind = MODES_IN_TICK };

	h->rt.now_ns += dt_ns;
	feed(h, &in);
	drain(h);
}

static void setup_h(struct h *h, uint32_t arms, uint32_t zones, const struct modes_config *cfg)
{
	struct modes_config def;
	char err[160];

	memset(h, 0, sizeof(*h));
	if (!cfg) {
		modes_config_default(&def);
		cfg = &def;
	}
	h->rt.now_ns = 1000 * S;
	h->rt.st.abi_version = AALR_ABI_VERSION;
	h->rt.st.n_arms = arms;
	h->rt.st.n_zones = zones;
	h->rt.st.state = AALR_STATE_HOLD;
	for (uint32_t i = 0; i < arms; i++)
		h->rt.st.arms[i].now.torque_on = 1;
	temps(h, 20.0);
	assert_int_equal(modes_init(&h->m, cfg, h->rt.now_ns, err, sizeof(err)), 0);
	assert_int_equal(h->m.state, MODES_START);
}

static bool logged(const struct h *h, const char *text)
{
	return strstr(h->logs, text) != NULL;
}

static const struct aalr_abi_setpoint *last_sp(const struct h *h, uint32_t kind)
{
	for (uint32_t i = h->rt.n_sp; i-- > 0;)
		if (h->rt.sp[i].kind == kind)
			return &h->rt.sp[i];
	return NULL;
}

/* ---- getting to each state by the machine's own paths ---- */

/* START -> STOPPING -> HOMING (HOME) -> COOLING (heater off). */
static void to_cooling(struct h *h)
{
	status(h);
	assert_int_equal(h->m.state, MODES_TO_AERIAL_STOPPING);
	cycle(h, 100 * MS);
	assert_int_equal(h->m.state, MODES_TO_AERIAL_HOMING);
	cycle(h, 100 * MS);
	assert_int_equal(h->m.state, MODES_TO_AERIAL_COOLING);
}

/* Cold joints never seen melted: the dwell, then the probe. */
static void to_probing(struct h *h)
{
	to_cooling(h);
	for (int i = 0; i < 11 && h->m.state == MODES_TO_AERIAL_COOLING; i++)
		cycle(h, 1 * S);
	assert_int_equal(h->m.state, MODES_TO_AERIAL_PROBING);
	assert_true(h->probe_wanted);
}

static void to_aerial(struct h *h)
{
	to_probing(h);
	assert_int_equal(probe(h, 0.0537), 0);
	assert_int_equal(h->m.state, MODES_AERIAL);
}

static void to_to_aquatic(struct h *h)
{
	to_aerial(h);
	assert_int_equal(request(h, MODES_IN_REQ_AQUATIC), 0);
	assert_int_equal(h->m.state, MODES_TO_AQUATIC);
}

static void to_aquatic(struct h *h)
{
	to_to_aquatic(h);
	temps(h, 40.0);
	for (int i = 0; i < 12 && h->m.state == MODES_TO_AQUATIC; i++)
		cycle(h, 1 * S);
	assert_int_equal(h->m.state, MODES_AQUATIC);
}

static void to_halted(struct h *h)
{
	to_aquatic(h);
	assert_int_equal(row(h, 90, 0.5), 0);
	temps(h, 12.0);
	cycle(h, 1 * S);
	assert_int_equal(h->m.state, MODES_AQUATIC_HALTED);
}

static void to_fault(struct h *h)
{
	to_aerial(h);
	rt_fault(h, AALR_FAULT_SENSOR, "zone 1: sensor gone");
	assert_int_equal(h->m.state, MODES_FAULT);
}

/* ---- config ---- */

static void the_defaults_pass_the_check(void **state)
{
	struct modes_config c;
	char err[160] = "";

	(void)state;
	modes_config_default(&c);
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), 0);
	assert_string_equal(err, "");
}

static double *field(struct modes_config *c, size_t off)
{
	return (double *)(void *)((char *)c + off);
}

static void every_parameter_refuses_nan_inf_and_out_of_range_naming_itself(void **state)
{
	static const struct {
		size_t off;
		const char *name;
		double bad;
	} f[] = {
#define F(x, bad) { offsetof(struct modes_config, x), "modes." #x ":", bad }
		F(melt_c, 50), F(aquatic_target_c, 100), F(melted_margin_k, 0),
		F(melted_dwell_s, -1), F(to_aquatic_timeout_s, 0), F(nucleation_c, -50),
		F(refreeze_margin_k, -1), F(recal_undercool_k, 0), F(recal_rise_k, 0),
		F(freeze_drop_k, -1), F(freeze_below_c, 50), F(frozen_dwell_s, -1),
		F(stop_timeout_s, 0), F(home_timeout_s, 0), F(home_centre_deg, 200),
		F(freeze_timeout_s, 0), F(probe_rigid_nm_rad, 0), F(probe_timeout_s, 0),
		F(reset_timeout_s, 0),
#undef F
	};
	const double nonfinite[] = { NAN, INFINITY, -INFINITY };

	(void)state;
	for (size_t i = 0; i < sizeof(f) / sizeof(f[0]); i++) {
		for (size_t k = 0; k < 4; k++) {
			struct modes_config c;
			struct modes m;
			char err[200] = "";

			modes_config_default(&c);
			*field(&c, f[i].off) = k < 3 ? nonfinite[k] : f[i].bad;
			assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
			assert_non_null(strstr(err, f[i].name));
			memset(&m, 0x5a, sizeof(m));
			assert_int_equal(modes_init(&m, &c, 0, err, sizeof(err)), -EINVAL);
		}
	}
}

static void inconsistent_parameters_are_refused_with_the_reason(void **state)
{
	struct modes_config c;
	char err[200];

	(void)state;
	modes_config_default(&c);
	c.probe_on = 2;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "modes.probe_on: 2: want 0 or 1");

	modes_config_default(&c);
	c.aquatic_target_c = 31.0;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "modes.aquatic_target_c: 31 degC: want above"));

	modes_config_default(&c);
	c.nucleation_c = 22.0;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "modes.nucleation_c"));

	modes_config_default(&c);
	c.freeze_below_c = 30.0;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "modes.freeze_below_c: 30 degC: want below melt_c"));

	modes_config_default(&c);
	c.freeze_timeout_s = 5.0;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "modes.freeze_timeout_s"));

	modes_config_default(&c);
	c.to_aquatic_timeout_s = 5.0;
	assert_int_equal(modes_config_check(&c, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "modes.to_aquatic_timeout_s"));
}

static void null_and_unknown_inputs_are_einval(void **state)
{
	struct h h;
	struct modes_input in = { .kind = MODES_IN_STATUS };

	(void)state;
	setup_h(&h, 1, 1, NULL);
	assert_int_equal(modes_feed(NULL, &in, &h.o), -EINVAL);
	assert_int_equal(modes_feed(&h.m, NULL, &h.o), -EINVAL);
	assert_int_equal(modes_feed(&h.m, &in, NULL), -EINVAL);
	assert_int_equal(modes_feed(&h.m, &in, &h.o), -EINVAL); /* no status record */
	in.kind = MODES_IN_RT_FAULT;
	assert_int_equal(modes_feed(&h.m, &in, &h.o), -EINVAL); /* no event record */
	in.kind = MODES_IN_TIMEOUT;                              /* internal only */
	assert_int_equal(modes_feed(&h.m, &in, &h.o), -EINVAL);
	in.kind = (enum modes_in)99;
	assert_int_equal(modes_feed(&h.m, &in, &h.o), -EINVAL);
	assert_int_equal(modes_request(&h.m, MODES_IN_REQ_ROW, 0, &h.o), -EINVAL);
	assert_int_equal(modes_rt_event(&h.m, NULL, 0, &h.o), -EINVAL);
	assert_int_equal(h.m.state, MODES_START);
	assert_string_equal(modes_state_name(MODES_TO_AERIAL_COOLING), "TO_AERIAL.COOLING");
	assert_string_equal(modes_state_name(99), "?");
	assert_string_equal(modes_in_name(MODES_IN_TIMEOUT), "timeout");
	assert_string_equal(modes_in_name(99), "?");
	assert_null(modes_row(modes_n_rows()));
}

/* ---- the walk, state by state ---- */

static void start_takes_the_way_to_aerial_and_a_restart_is_proved_by_the_probe(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 2, 2, NULL);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0); /* START is on its way */
	assert_int_equal(request(&h, MODES_IN_REQ_AQUATIC), -EBUSY);
	assert_true(logged(&h, "refused: req-aquatic in START: from AERIAL or AQUATIC_HALTED only\n"));
	assert_int_equal(h.rt.n_sp, 0);
	to_probing(&h);
	assert_true(logged(&h, "START -> TO_AERIAL.STOPPING: start: the joints' phase is unknown; not rowing\n"));
	assert_true(logged(&h, "TO_AERIAL.STOPPING -> TO_AERIAL.HOMING: stopped; homing to 0 deg\n"));
	assert_true(logged(&h, "TO_AERIAL.HOMING -> TO_AERIAL.COOLING: homed to 0 deg; heater off"));
	assert_true(logged(&h, "zone 1 not seen melted, 20.0 degC: left to the probe"));
	assert_int_equal(last_sp(&h, AALR_SP_HEAT)->on, 0);
	assert_int_equal(last_sp(&h, AALR_SP_HEAT)->zone_mask, 3);
	assert_int_equal(probe(&h, 0.0537), 0);
	assert_int_equal(h.m.state, MODES_AERIAL);
	assert_true(logged(&h, "TO_AERIAL.PROBING -> AERIAL: stiffness probe rigid (at least 0.03 N m/rad): arm 1 K_J 0.0537 N m/rad, arm 2 K_J 0.0537 N m/rad\n"));
}

static void start_with_a_latched_fault_goes_to_fault(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	h.rt.st.fault = AALR_FAULT_LEASE;
	snprintf(h.rt.st.fault_reason, sizeof(h.rt.st.fault_reason), "lease expired");
	status(&h);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "START -> FAULT: RT reads fault lease latched: lease expired\n"));
}

static void homing_switches_torque_on_first_when_it_is_off(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 2, 1, NULL);
	h.rt.st.state = AALR_STATE_IDLE;
	h.rt.st.arms[0].now.torque_on = 0;
	h.rt.st.arms[1].now.torque_on = 0;
	status(&h);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	assert_int_equal(last_sp(&h, AALR_SP_TORQUE)->arm_mask, 3);
	assert_int_equal(last_sp(&h, AALR_SP_TORQUE)->on, 1);
	assert_null(last_sp(&h, AALR_SP_HOME));
	cycle(&h, 100 * MS);
	assert_non_null(last_sp(&h, AALR_SP_HOME));
	assert_true(logged(&h, "TO_AERIAL.HOMING: torque on; homing to 0 deg\n"));
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
}

/* RT's INFO that the torque on failed ends HOMING at once: before, the
 * machine waited out the 60 s home timeout for a hold that could not
 * come. An INFO that says something else, or one from before the TORQUE
 * was accepted, changes nothing. */
static void a_torque_on_that_rt_says_failed_faults_without_waiting_for_the_timeout(void **state)
{
	struct h h;
	struct aalr_abi_event other;

	(void)state;
	setup_h(&h, 2, 1, NULL);
	h.rt.st.state = AALR_STATE_IDLE;
	h.rt.st.arms[0].now.torque_on = 0;
	h.rt.st.arms[1].now.torque_on = 0;
	status(&h);
	/* an unrelated INFO while the torque is asked for: no row */
	memset(&other, 0, sizeof(other));
	other.kind = AALR_EV_INFO;
	other.index = -1;
	snprintf(other.reason, sizeof(other.reason), "the Bus Watchdog is armed");
	h.rt.torque_fails = true;
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_int_equal(last_sp(&h, AALR_SP_TORQUE)->on, 1);
	assert_null(last_sp(&h, AALR_SP_HOME));
	assert_true(logged(&h, "TO_AERIAL.HOMING -> FAULT: arm 2: torque on failed: no good reply to switch it on at (it stays off)\n"));

	setup_h(&h, 1, 1, NULL);
	h.rt.st.state = AALR_STATE_IDLE;
	h.rt.st.arms[0].now.torque_on = 0;
	h.rt.silent = true; /* the TORQUE is not accepted yet */
	status(&h);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	other.t_mono_ns = h.rt.now_ns;
	{
		struct modes_input in = { .kind = MODES_IN_RT_INFO, .event = &other };

		feed(&h, &in);
		assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
		assert_int_equal(h.m.last_row, -1);
		snprintf(other.reason, sizeof(other.reason), "torque on failed: it stays off");
		feed(&h, &in); /* before the ACCEPTED: an older attempt's */
		assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	}
}

static void a_status_older_than_the_home_acceptance_does_not_count_as_homed(void **state)
{
	struct h h;
	struct modes_input in = { .kind = MODES_IN_STATUS, .status = &h.rt.st };
	int64_t before;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	status(&h);
	before = h.rt.now_ns;
	cycle(&h, 100 * MS); /* HOME pushed and accepted at now */
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	h.rt.st.state = AALR_STATE_HOLD;
	h.rt.st.now_mono_ns = before; /* a sample written before RT took the HOME */
	in.now_ns = h.rt.now_ns;
	assert_int_equal(modes_feed(&h.m, &in, &h.o), 0);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
}

static void aerial_refuses_rowing_and_answers_the_no_ops(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aerial(&h);
	assert_int_equal(row(&h, 90, 0.5), -EBUSY);
	assert_null(last_sp(&h, AALR_SP_ROW));
	assert_true(logged(&h, "refused: req-row in AERIAL: rowing only in AQUATIC\n"));
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_int_equal(request(&h, MODES_IN_REQ_STOP), -EBUSY);
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), -EBUSY);
	assert_true(logged(&h, "refused: req-reset in AERIAL: no fault to reset\n"));
	assert_int_equal(probe(&h, 1.0), 0);
	assert_true(logged(&h, "AERIAL: a stiffness probe result outside TO_AERIAL.PROBING: ignored\n"));
	assert_int_equal(h.m.state, MODES_AERIAL);
}

static void to_aquatic_heats_every_zone_and_waits_for_the_dwell_above_the_margin(void **state)
{
	struct h h;
	const struct aalr_abi_setpoint *sp;

	(void)state;
	setup_h(&h, 4, 4, NULL);
	to_to_aquatic(&h);
	sp = last_sp(&h, AALR_SP_HEAT);
	assert_int_equal(sp->on, 1);
	assert_int_equal(sp->zone_mask, 0xf);
	for (int z = 0; z < 4; z++)
		assert_true(sp->target_c[z] == 40.0);
	assert_true(logged(&h, "AERIAL -> TO_AQUATIC: requested; heating zones 1-4 to 40.0 degC (done above 31.8 degC for 10 s)\n"));
	assert_int_equal(request(&h, MODES_IN_REQ_AQUATIC), 0); /* already on the way */
	temps(&h, 40.0);
	h.rt.st.zones[2].now.temp_mc = 31700; /* just under melt + margin */
	for (int i = 0; i < 30; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);
	h.rt.st.zones[2].now.temp_mc = 31800;
	for (int i = 0; i < 9; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);
	h.rt.st.zones[1].now.temp_mc = INT32_MAX; /* a reading lost restarts the dwell */
	cycle(&h, 1 * S);
	h.rt.st.zones[1].now.temp_mc = 40000;
	for (int i = 0; i < 10; i++) /* the dwell runs from the first of these */
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	assert_true(logged(&h, "TO_AQUATIC -> AQUATIC: zones 1-4 above 31.8 degC for 10 s; rowing allowed\n"));
}

static void to_aquatic_times_out_to_fault_naming_the_cold_zones(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 2, 2, NULL);
	to_to_aquatic(&h);
	h.rt.st.zones[0].now.temp_mc = 40000;
	h.rt.st.zones[1].now.temp_mc = 25300; /* its heater string is open */
	for (int i = 0; i < 599; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);
	tick(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AQUATIC -> FAULT: not melted within 600 s (want above 31.8 degC for 10 s); zone 2 at 25.3 degC; heater off\n"));
	assert_int_equal(last_sp(&h, AALR_SP_HEAT)->on, 0);
}

static void mode_aerial_while_melting_turns_back(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_to_aquatic(&h);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
	assert_true(logged(&h, "TO_AQUATIC -> TO_AERIAL.STOPPING: requested; not rowing\n"));
}

static void aquatic_rows_stops_and_takes_an_unreachable_target_as_normal(void **state)
{
	struct h h;
	const struct aalr_abi_setpoint *sp;
	struct aalr_abi_event ev = { .kind = AALR_EV_UNREACHABLE, .index = 1 };
	struct modes_input in = { .kind = MODES_IN_RT_UNREACHABLE, .event = &ev };
	uint32_t n;

	(void)state;
	setup_h(&h, 2, 2, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	sp = last_sp(&h, AALR_SP_ROW);
	assert_non_null(sp);
	assert_true(sp->amplitude_deg == 90 && sp->freq_hz == 0.5);
	assert_int_equal(h.rt.st.state, AALR_STATE_ROWING);
	feed(&h, &in);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	assert_true(logged(&h, "AQUATIC: zone 2 target unreachable: normal in water"));
	assert_int_equal(request(&h, MODES_IN_REQ_AQUATIC), 0);
	assert_int_equal(request(&h, MODES_IN_REQ_STOP), 0);
	assert_non_null(last_sp(&h, AALR_SP_STOP));
	assert_int_equal(h.rt.st.state, AALR_STATE_STOPPING);
	cycle(&h, 1 * S);
	n = h.rt.n_sp;
	assert_int_equal(request(&h, MODES_IN_REQ_STOP), 0); /* held: nothing to stop */
	assert_int_equal(h.rt.n_sp, n);
	assert_int_equal(h.m.state, MODES_AQUATIC);
}

static void bad_row_parameters_are_refused_and_change_nothing(void **state)
{
	const double bad[][2] = { { NAN, 0.5 }, { INFINITY, 0.5 }, { 90, NAN }, { 90, -INFINITY },
				  { 0, 0.5 },   { 90, 0 },        { 400, 0.5 }, { 90, 30 } };
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		uint32_t n = h.rt.n_sp;
		uint64_t seq = h.m.next_seq;

		assert_int_equal(row(&h, bad[i][0], bad[i][1]), -EINVAL);
		assert_int_equal(h.rt.n_sp, n);
		assert_int_equal(h.m.next_seq, seq);
		assert_int_equal(h.m.state, MODES_AQUATIC);
	}
	assert_true(logged(&h, "refused: row amplitude nan deg, freq 0.5 Hz"));
}

static void aquatic_halts_rowing_when_a_zone_cools_towards_nucleation(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 2, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	h.rt.st.zones[1].now.temp_mc = 14800; /* above 9.76 + 5 */
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	h.rt.st.zones[1].now.temp_mc = 14700;
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC_HALTED);
	assert_true(logged(&h, "AQUATIC -> AQUATIC_HALTED: zone 2 at 14.7 degC, near the nucleation point 9.8 degC; rowing stopped at a stroke end\n"));
	assert_non_null(last_sp(&h, AALR_SP_STOP));
	assert_int_equal(row(&h, 90, 0.5), -EBUSY);
	assert_true(logged(&h, "refused: req-row in AQUATIC_HALTED: rowing stopped: a joint is refreezing\n"));
}

static void aquatic_halts_on_a_recalescence_jump(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	temps(&h, 22.0);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	temps(&h, 25.1);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC_HALTED);
	assert_true(logged(&h, "AQUATIC -> AQUATIC_HALTED: zone 1 refreezing: recalescence 22.0 -> 25.1 degC; rowing stopped at a stroke end\n"));
}

static void a_small_rise_just_below_the_melting_point_is_not_a_recalescence(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	temps(&h, 27.9); /* rowing in 20 degC water, heater at full power */
	cycle(&h, 1 * S);
	temps(&h, 29.4); /* rowing stopped: the film coefficient falls */
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	assert_false(h.m.zone[0].recalesced);
}

static void halted_goes_aerial_or_melts_again(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_halted(&h);
	assert_int_equal(request(&h, MODES_IN_REQ_STOP), 0);
	assert_int_equal(request(&h, MODES_IN_REQ_AQUATIC), 0);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);

	setup_h(&h, 1, 1, NULL);
	to_halted(&h);
	{
		struct aalr_abi_event ev = { .kind = AALR_EV_UNREACHABLE, .index = 0 };
		struct modes_input in = { .kind = MODES_IN_RT_UNREACHABLE, .event = &ev };

		feed(&h, &in);
	}
	assert_true(logged(&h, "AQUATIC_HALTED: zone 1 target unreachable"));
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
}

static void to_aerial_stops_at_a_stroke_end_before_homing(void **state)
{
	struct h h;
	uint32_t n;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	h.rt.stall_motion = true;
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
	assert_true(logged(&h, "AQUATIC -> TO_AERIAL.STOPPING: requested; stopping at a stroke end\n"));
	assert_int_equal(h.rt.st.state, AALR_STATE_STOPPING);
	n = h.rt.n_sp;
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
	assert_int_equal(h.rt.n_sp, n); /* no HOME yet */
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0); /* on the way */
	h.rt.stall_motion = false;
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	/* heating stays on while the soft links are homed parallel */
	assert_int_equal(last_sp(&h, AALR_SP_HEAT)->on, 1);
}

static void a_stop_refused_because_rowing_ended_waits_for_the_hold(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	cycle(&h, 1 * S);
	h.rt.st.state = AALR_STATE_ROWING;
	h.rt.refuse_kind = AALR_SP_STOP;
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_true(logged(&h, "TO_AERIAL.STOPPING: RT refused STOP (not now): waiting for a hold\n"));
	h.rt.st.state = AALR_STATE_HOLD;
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
}

static void no_stroke_end_in_time_holds_and_faults(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	h.rt.stall_motion = true;
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	for (int i = 0; i < 14; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.STOPPING -> FAULT: no stroke end within 15 s (RT stopping): HOLD\n"));
	assert_non_null(last_sp(&h, AALR_SP_HOLD));
}

static void homing_refused_or_too_slow_faults(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	h.rt.refuse_kind = AALR_SP_HOME;
	status(&h);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.HOMING -> FAULT: RT refused setpoint 1: : not now\n"));

	setup_h(&h, 1, 1, NULL);
	h.rt.stall_motion = true;
	status(&h);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_HOMING);
	for (int i = 0; i < 60; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.HOMING -> FAULT: not homed within 60 s (RT homing): HOLD\n"));
}

static void a_probe_that_reads_soft_faults_and_so_does_its_silence(void **state)
{
	const double soft[] = { 0.0056, 0.0161, NAN, INFINITY, -INFINITY, -1 };
	struct h h;

	(void)state;
	for (size_t i = 0; i < sizeof(soft) / sizeof(soft[0]); i++) {
		setup_h(&h, 1, 1, NULL);
		to_probing(&h);
		assert_int_equal(probe(&h, soft[i]), 0);
		assert_int_equal(h.m.state, MODES_FAULT);
		assert_true(logged(&h, "TO_AERIAL.PROBING -> FAULT: stiffness probe not rigid (want at least 0.03 N m/rad): arm 1 K_J"));
	}
	setup_h(&h, 2, 1, NULL);
	to_probing(&h);
	{
		struct modes_input in = { .kind = MODES_IN_PROBE, .probe = { .n_arms = 1, .k_nm_rad = { 1 } } };

		feed(&h, &in);
	}
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.PROBING -> FAULT: stiffness probe reported 1 arms of 2\n"));

	setup_h(&h, 1, 1, NULL);
	to_probing(&h);
	tick(&h, 60 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.PROBING -> FAULT: no stiffness probe result within 60 s\n"));
}

static void the_probe_threshold_is_configurable(void **state)
{
	struct modes_config c;
	struct h h;

	(void)state;
	modes_config_default(&c);
	c.probe_rigid_nm_rad = 0.01;
	setup_h(&h, 1, 1, &c);
	to_probing(&h);
	assert_int_equal(probe(&h, 0.0161), 0);
	assert_int_equal(h.m.state, MODES_AERIAL);
}

static void with_the_probe_off_a_joint_never_seen_melted_is_no_evidence(void **state)
{
	struct modes_config c;
	struct h h;

	(void)state;
	modes_config_default(&c);
	c.probe_on = 0;
	setup_h(&h, 1, 1, &c);
	to_cooling(&h);
	for (int i = 0; i < 900; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.COOLING -> FAULT: not frozen within 900 s; zone 1 not seen melted, 20.0 degC: no evidence of its phase (probe off)\n"));
}

static void with_the_probe_off_recalescence_evidence_is_enough(void **state)
{
	struct modes_config c;
	struct h h;

	(void)state;
	modes_config_default(&c);
	c.probe_on = 0;
	setup_h(&h, 1, 1, &c);
	temps(&h, 40.0);
	to_cooling(&h);
	temps(&h, 10.0);
	cycle(&h, 1 * S);
	temps(&h, 19.0); /* the jump */
	cycle(&h, 1 * S);
	temps(&h, 17.0); /* the plateau is over */
	cycle(&h, 1 * S);
	for (int i = 0; i < 9; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AERIAL);
	assert_true(logged(&h, "TO_AERIAL.COOLING -> AERIAL: every zone frozen for 10 s: rigid (no probe); zone 1 frozen: recalescence 10.0 -> 19.0 degC, now 17.0 degC\n"));
}

static void a_joint_at_25_degc_without_recalescence_is_not_frozen(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	temps(&h, 40.0);
	to_cooling(&h);
	for (double t = 40.0; t >= 25.0; t -= 0.5) {
		temps(&h, t);
		cycle(&h, 1 * S);
	}
	for (int i = 0; i < 60; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
	assert_false(h.m.zone[0].recalesced);
	assert_true(h.m.dwell_since_ns < 0);
}

static void fault_from_every_state_on_an_rt_fault_event(void **state)
{
	void (*path[])(struct h *) = { NULL, to_cooling, to_probing, to_aerial, to_to_aquatic,
				       to_aquatic, to_halted };
	struct h h;

	(void)state;
	for (size_t i = 0; i < sizeof(path) / sizeof(path[0]); i++) {
		setup_h(&h, 1, 1, NULL);
		if (path[i])
			path[i](&h);
		else
			status(&h); /* STOPPING */
		rt_fault(&h, AALR_FAULT_SERVO_COMM, "arm 1: no reply for 20 ms");
		assert_int_equal(h.m.state, MODES_FAULT);
		assert_true(logged(&h, "-> FAULT: RT fault servo-comm: arm 1: no reply for 20 ms\n"));
	}
	/* START too, before any status */
	setup_h(&h, 1, 1, NULL);
	rt_fault(&h, AALR_FAULT_OVERRUN, "5 overruns");
	assert_true(logged(&h, "START -> FAULT: RT fault overrun: 5 overruns\n"));
	/* a fault in the status whose event was lost */
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	h.rt.st.fault = AALR_FAULT_MAX_TEMP;
	snprintf(h.rt.st.fault_reason, sizeof(h.rt.st.fault_reason), "zone 1: 61 degC");
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "AQUATIC -> FAULT: RT reads fault max-temp latched: zone 1: 61 degC\n"));
}

static void fault_leaves_only_when_rt_reads_no_fault_after_the_reset(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_fault(&h);
	rt_fault(&h, AALR_FAULT_SENSOR_STALE, "zone 1: stale");
	assert_true(logged(&h, "FAULT: RT fault sensor-stale as well: zone 1: stale\n"));
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_int_equal(request(&h, MODES_IN_REQ_AQUATIC), -EBUSY);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), -EBUSY);
	assert_true(logged(&h, "refused: req-aerial in FAULT: reset the fault first\n"));
	/* the cause persists: refused, back to FAULT */
	h.rt.reset_refused = true;
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "FAULT.RESETTING -> FAULT: RT refused the reset: sensor-stale: the cause persists\n"));
	/* accepted, but a status from before it still reads the fault */
	h.rt.reset_refused = false;
	h.rt.silent = true;
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
	assert_int_equal(h.m.state, MODES_FAULT_RESETTING);
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), -EBUSY);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_FAULT_RESETTING);
	h.rt.silent = false;
	h.rt.st.fault = AALR_FAULT_NONE;
	fake_event(&h.rt, AALR_EV_ACCEPTED, 0, last_sp(&h, AALR_SP_FAULT_RESET)->seq, "cleared");
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_START);
	cycle(&h, 100 * MS);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_STOPPING);
	assert_true(logged(&h, "FAULT.RESETTING -> START: RT accepted the reset and reads no fault\n"));
	assert_true(logged(&h, "START -> TO_AERIAL.STOPPING: start: the joints' phase is unknown"));
}

static void a_reset_rt_does_not_answer_times_out_and_a_new_fault_interrupts_it(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_fault(&h);
	h.rt.silent = true;
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
	tick(&h, 5 * S);
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "FAULT.RESETTING -> FAULT: no reset within 5 s: RT did not answer (the fault: sensor)\n"));
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
	rt_fault(&h, AALR_FAULT_LEASE, "lease expired");
	assert_true(logged(&h, "FAULT.RESETTING -> FAULT: RT fault lease: lease expired\n"));
}

static void a_reset_accepted_while_rt_still_reads_the_fault_times_out_saying_so(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_fault(&h);
	h.rt.silent = true;
	assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
	fake_event(&h.rt, AALR_EV_ACCEPTED, 0, last_sp(&h, AALR_SP_FAULT_RESET)->seq, "ok");
	for (int i = 0; i < 5; i++)
		cycle(&h, 1 * S); /* the status keeps reading sensor */
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "FAULT.RESETTING -> FAULT: no reset within 5 s: RT accepted it but its status still reads sensor\n"));
}

static void a_clock_going_back_is_taken_as_no_time_passing(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_to_aquatic(&h);
	temps(&h, 40.0);
	cycle(&h, 1 * S);
	h.rt.now_ns -= 100 * S; /* the dwell must not run backwards or wrap */
	for (int i = 0; i < 10; i++)
		cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_TO_AQUATIC);
	h.rt.now_ns += 100 * S;
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC);
}

static void estop_from_every_state_cuts_torque_and_heat_and_needs_a_reset(void **state)
{
	void (*path[])(struct h *) = { status,	    to_cooling, to_probing, to_aerial,
				       to_to_aquatic, to_aquatic, to_halted,  to_fault };
	struct h h;

	(void)state;
	for (size_t i = 0; i < sizeof(path) / sizeof(path[0]); i++) {
		uint32_t n;

		setup_h(&h, 2, 2, NULL);
		path[i](&h);
		n = h.rt.n_sp;
		assert_int_equal(request(&h, MODES_IN_REQ_ESTOP), 0);
		assert_int_equal(h.m.state, MODES_ESTOP);
		assert_int_equal(h.rt.n_sp, n + 2);
		assert_int_equal(h.rt.sp[n].kind, AALR_SP_TORQUE);
		assert_int_equal(h.rt.sp[n].on, 0);
		assert_int_equal(h.rt.sp[n].arm_mask, 3);
		assert_int_equal(h.rt.sp[n + 1].kind, AALR_SP_HEAT);
		assert_int_equal(h.rt.sp[n + 1].on, 0);
		assert_int_equal(h.rt.sp[n + 1].zone_mask, 3);
		assert_true(logged(&h, "-> ESTOP: emergency stop: torque off, heater off\n"));
		/* it stays until reset */
		assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), -EBUSY);
		assert_int_equal(row(&h, 90, 0.5), -EBUSY);
		assert_true(logged(&h, "refused: req-row in ESTOP: reset the emergency stop first\n"));
		rt_fault(&h, AALR_FAULT_LEASE, "lease expired");
		assert_int_equal(h.m.state, MODES_ESTOP);
		cycle(&h, 10 * S);
		assert_int_equal(h.m.state, MODES_ESTOP);
		assert_int_equal(request(&h, MODES_IN_REQ_ESTOP), 0);
		assert_true(logged(&h, "ESTOP: again: torque off, heater off\n"));
		assert_int_equal(request(&h, MODES_IN_REQ_RESET), 0);
		assert_int_equal(h.m.state, MODES_START);
		cycle(&h, 1 * S);
		assert_int_equal(h.m.state, MODES_FAULT); /* the lease fault is still latched */
	}
}

static void an_estop_before_any_status_switches_each_arm_and_zone_apart(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 2, 1, NULL);
	assert_int_equal(request(&h, MODES_IN_REQ_ESTOP), 0);
	assert_int_equal(h.m.state, MODES_ESTOP);
	assert_int_equal(h.rt.n_sp, 8);
	for (uint32_t i = 0; i < 4; i++) {
		assert_int_equal(h.rt.sp[i].kind, AALR_SP_TORQUE);
		assert_int_equal(h.rt.sp[i].arm_mask, 1u << i);
		assert_int_equal(h.rt.sp[i].on, 0);
		assert_int_equal(h.rt.sp[4 + i].kind, AALR_SP_HEAT);
		assert_int_equal(h.rt.sp[4 + i].zone_mask, 1u << i);
		assert_int_equal(h.rt.sp[4 + i].on, 0);
	}
	assert_int_equal(h.rt.st.arms[0].now.torque_on, 0);
	assert_int_equal(h.rt.st.arms[1].now.torque_on, 0);
}

static void setpoints_carry_consecutive_seqs_and_the_time(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	for (uint32_t i = 0; i < h.rt.n_sp; i++)
		assert_int_equal(h.rt.sp[i].seq, i + 1);
	assert_true(h.rt.sp[h.rt.n_sp - 1].sent_mono_ns <= h.rt.now_ns);
	assert_true(h.rt.sp[h.rt.n_sp - 1].sent_mono_ns > 1000 * S);
}

/* ---- scenarios on the thermal model ---- */

struct plant {
	struct tmodel tm;
	double t_s;
};

/* Run the plant and the machine together for @s seconds: the model at
 * 50 ms with the fake's heater (bang-bang on the target), a status every
 * 500 ms. Stops early when the machine reaches @until. */
static void run_plant(struct h *h, struct plant *p, double s, uint32_t until)
{
	for (double t = 0; t < s && h->m.state != until; t += 0.5) {
		for (int k = 0; k < 10; k++) {
			double target = h->rt.st.zones[0].now.target_mc / 1000.0;
			double duty = h->rt.heat_on[0] && p->tm.sensor_c < target ? 1.0 : 0.0;

			tmodel_step(&p->tm, duty, 0.05);
		}
		p->t_s += 0.5;
		temps(h, p->tm.sensor_c);
		cycle(h, 500 * MS);
	}
}

static void plant_start(struct h *h, struct plant *p)
{
	struct tmodel_config c;

	tmodel_config_default(&c);
	c.start_c = 20.0;
	tmodel_init(&p->tm, &c);
	p->t_s = 0;
	temps(h, p->tm.sensor_c);
}

static void melting_in_air_reaches_aquatic_after_the_dwell(void **state)
{
	struct h h;
	struct plant p;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	plant_start(&h, &p);
	to_to_aquatic(&h);
	p.t_s = 0;
	run_plant(&h, &p, 600, MODES_AQUATIC);
	assert_int_equal(h.m.state, MODES_AQUATIC);
	assert_true(p.tm.phi == 1.0); /* the cover above 31.8 degC: all liquid */
	print_message("melt in 20 degC air: AQUATIC after %.0f s (cover %.1f degC)\n", p.t_s,
		      p.tm.sensor_c);
	assert_true(p.t_s > 100 && p.t_s < 300);
	assert_true(logged(&h, "TO_AQUATIC -> AQUATIC: zone 1 above 31.8 degC for 10 s; rowing allowed\n"));
}

static void after_a_full_melt_20_degc_air_leaves_it_supercooled_and_the_timeout_says_so(void **state)
{
	struct h h;
	struct plant p;
	bool passed_25 = false;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	plant_start(&h, &p);
	to_to_aquatic(&h);
	run_plant(&h, &p, 600, MODES_AQUATIC);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	run_plant(&h, &p, 5, MODES_TO_AERIAL_COOLING);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
	for (int i = 0; i < 1800 && h.m.state == MODES_TO_AERIAL_COOLING; i++) {
		run_plant(&h, &p, 0.5, MODES_FAULT);
		if (p.tm.sensor_c <= 25.0 && !passed_25) {
			passed_25 = true;
			assert_int_equal(h.m.state, MODES_TO_AERIAL_COOLING);
			assert_false(modes_row(0) == NULL);
			assert_false(h.m.zone[0].recalesced);
		}
	}
	assert_true(passed_25);
	assert_true(p.tm.phi == 1.0); /* the model agrees: still liquid */
	assert_int_equal(h.m.state, MODES_FAULT);
	assert_true(logged(&h, "TO_AERIAL.COOLING -> FAULT: not frozen within 900 s; zone 1 still supercooled: 2"));
	assert_true(logged(&h, "degC, no recalescence seen (lowest "));
	print_message("20 degC air: %s", strstr(h.logs, "TO_AERIAL.COOLING -> FAULT"));
}

static void after_a_full_melt_5_degc_water_freezes_with_recalescence_and_the_probe_passes(void **state)
{
	struct h h;
	struct plant p;
	struct tmodel_stiffness k;
	double frozen_s = -1;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	plant_start(&h, &p);
	to_to_aquatic(&h);
	run_plant(&h, &p, 600, MODES_AQUATIC);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	p.tm.cfg.ambient_c = 5.0;
	p.tm.cfg.h_w_m2k = TMODEL_H_WATER;
	p.t_s = 0;
	run_plant(&h, &p, 5, MODES_TO_AERIAL_COOLING);
	run_plant(&h, &p, 300, MODES_TO_AERIAL_PROBING);
	assert_int_equal(h.m.state, MODES_TO_AERIAL_PROBING);
	frozen_s = p.t_s;
	print_message("5 degC water: probe asked %.1f s after the heater went off (model phi %.2f)\n",
		      frozen_s, p.tm.phi);
	assert_true(p.tm.phi == 0.0); /* the model agrees: solid */
	assert_true(h.probe_wanted);
	assert_true(logged(&h, "TO_AERIAL.COOLING -> TO_AERIAL.PROBING: every zone frozen for 10 s: stiffness probe; zone 1 frozen: recalescence "));
	tmodel_joint_stiffness(p.tm.phi, &k);
	assert_int_equal(probe(&h, k.k_rowing_nm_rad), 0);
	assert_int_equal(h.m.state, MODES_AERIAL);
}

static void rowing_in_5_degc_water_halts_before_the_gallium_nucleates(void **state)
{
	struct h h;
	struct plant p;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	plant_start(&h, &p);
	to_to_aquatic(&h);
	run_plant(&h, &p, 600, MODES_AQUATIC);
	assert_int_equal(row(&h, 90, 0.5), 0);
	p.tm.cfg.ambient_c = 5.0;
	p.tm.cfg.h_w_m2k = TMODEL_H_ROWING; /* heater still at full power */
	p.t_s = 0;
	run_plant(&h, &p, 600, MODES_AQUATIC_HALTED);
	assert_int_equal(h.m.state, MODES_AQUATIC_HALTED);
	print_message("5 degC water, rowing, heater on: halted after %.1f s (sensor %.1f degC, gallium %.1f degC, liquid %.2f)\n",
		      p.t_s, p.tm.sensor_c, p.tm.t_ga, p.tm.phi);
	assert_true(p.tm.phi == 1.0 && !p.tm.seed); /* caught before it nucleated */
	assert_true(logged(&h, "AQUATIC -> AQUATIC_HALTED: zone 1 at 14."));
	assert_true(logged(&h, "near the nucleation point 9.8 degC; rowing stopped at a stroke end\n"));
	assert_non_null(last_sp(&h, AALR_SP_STOP));
}

static void a_probe_of_liquid_joints_is_told_apart_from_rigid_ones(void **state)
{
	struct tmodel_stiffness liquid, solid;
	struct h h;

	(void)state;
	tmodel_joint_stiffness(1.0, &liquid);
	tmodel_joint_stiffness(0.0, &solid);
	setup_h(&h, 1, 1, NULL);
	to_probing(&h);
	assert_int_equal(probe(&h, liquid.k_rowing_nm_rad), 0);
	assert_int_equal(h.m.state, MODES_FAULT);
	setup_h(&h, 1, 1, NULL);
	to_probing(&h);
	assert_int_equal(probe(&h, solid.k_rowing_nm_rad), 0);
	assert_int_equal(h.m.state, MODES_AERIAL);
}

/* ---- no allocation ---- */

static void feeding_allocates_nothing(void **state)
{
	struct h h;

	(void)state;
	setup_h(&h, 2, 2, NULL);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	to_aquatic(&h);
	assert_int_equal(row(&h, 90, 0.5), 0);
	temps(&h, 12.0);
	cycle(&h, 1 * S);
	assert_int_equal(request(&h, MODES_IN_REQ_AERIAL), 0);
	assert_int_equal(request(&h, MODES_IN_REQ_ESTOP), 0);
	assert_int_equal(aalr_nomalloc_end(), 0);
}

/* ---- the table itself ---- */

static void the_table_names_known_states_and_inputs(void **state)
{
	(void)state;
	assert_true(modes_n_rows() > 0 && modes_n_rows() <= 256);
	for (uint32_t i = 0; i < modes_n_rows(); i++) {
		const struct modes_row_info *r = modes_row(i);

		assert_true(r->state == MODES_ANY || r->state < MODES_STATE_COUNT);
		assert_true(r->in < MODES_IN_COUNT);
		assert_true(r->next == MODES_SAME || r->next < MODES_STATE_COUNT);
		assert_true(r->what && r->what[0]);
		/* a timeout is armed only by a row that enters a state */
		assert_true(r->timeout == 0 || r->next != MODES_SAME);
	}
}

/* A state's timeout is armed by every row that enters it, and a state
 * with a timeout has a row for it. */
static void every_way_into_a_timed_state_arms_its_timeout(void **state)
{
	(void)state;
	for (uint32_t st = 0; st < MODES_STATE_COUNT; st++) {
		int32_t tmo = -1;
		bool has_timeout_row = false;

		for (uint32_t i = 0; i < modes_n_rows(); i++) {
			const struct modes_row_info *r = modes_row(i);

			if (r->state == st && r->in == MODES_IN_TIMEOUT)
				has_timeout_row = true;
			if (r->next != st)
				continue;
			if (tmo < 0)
				tmo = (int32_t)r->timeout;
			assert_int_equal(r->timeout, tmo);
		}
		assert_int_equal(has_timeout_row, tmo > 0);
	}
}

static void a_refreezing_zone_with_the_arms_still_halts_without_a_stop(void **state)
{
	struct h h;
	uint32_t n;

	(void)state;
	setup_h(&h, 1, 1, NULL);
	to_aquatic(&h);
	n = h.rt.n_sp;
	temps(&h, 12.0);
	cycle(&h, 1 * S);
	assert_int_equal(h.m.state, MODES_AQUATIC_HALTED);
	assert_int_equal(h.rt.n_sp, n);
	assert_true(logged(&h, "AQUATIC -> AQUATIC_HALTED: zone 1 at 12.0 degC, near the nucleation point 9.8 degC; not rowing: rowing refused\n"));
}

/* Last: every row has fired in the tests above and ended where it says. */
static void every_row_of_the_table_was_walked(void **state)
{
	uint32_t missed = 0;

	(void)state;
	for (uint32_t i = 0; i < modes_n_rows(); i++) {
		const struct modes_row_info *r = modes_row(i);

		if (covered[i])
			continue;
		print_error("row %u not walked: %s x %s -> %s (%s)\n", i, modes_state_name(r->state),
			    modes_in_name(r->in), modes_state_name(r->next), r->what);
		missed++;
	}
	assert_int_equal(missed, 0);
}

/* A setpoint the program sends beside the machine takes the ring's next
 * seq, and the machine's own setpoints carry on after it. */
static void a_seq_taken_beside_the_machine_is_not_used_again(void **state)
{
	struct h h;
	uint64_t taken;

	(void)state;
	setup_h(&h, 2, 2, NULL);
	taken = modes_take_seq(&h.m);
	assert_true(taken == 1);
	assert_true(modes_take_seq(&h.m) == 2);
	assert_true(h.m.next_seq == 3);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_defaults_pass_the_check),
		cmocka_unit_test(a_seq_taken_beside_the_machine_is_not_used_again),
		cmocka_unit_test(every_parameter_refuses_nan_inf_and_out_of_range_naming_itself),
		cmocka_unit_test(inconsistent_parameters_are_refused_with_the_reason),
		cmocka_unit_test(null_and_unknown_inputs_are_einval),
		cmocka_unit_test(start_takes_the_way_to_aerial_and_a_restart_is_proved_by_the_probe),
		cmocka_unit_test(start_with_a_latched_fault_goes_to_fault),
		cmocka_unit_test(homing_switches_torque_on_first_when_it_is_off),
		cmocka_unit_test(a_torque_on_that_rt_says_failed_faults_without_waiting_for_the_timeout),
		cmocka_unit_test(a_status_older_than_the_home_acceptance_does_not_count_as_homed),
		cmocka_unit_test(aerial_refuses_rowing_and_answers_the_no_ops),
		cmocka_unit_test(to_aquatic_heats_every_zone_and_waits_for_the_dwell_above_the_margin),
		cmocka_unit_test(to_aquatic_times_out_to_fault_naming_the_cold_zones),
		cmocka_unit_test(mode_aerial_while_melting_turns_back),
		cmocka_unit_test(aquatic_rows_stops_and_takes_an_unreachable_target_as_normal),
		cmocka_unit_test(bad_row_parameters_are_refused_and_change_nothing),
		cmocka_unit_test(aquatic_halts_rowing_when_a_zone_cools_towards_nucleation),
		cmocka_unit_test(aquatic_halts_on_a_recalescence_jump),
		cmocka_unit_test(a_small_rise_just_below_the_melting_point_is_not_a_recalescence),
		cmocka_unit_test(halted_goes_aerial_or_melts_again),
		cmocka_unit_test(to_aerial_stops_at_a_stroke_end_before_homing),
		cmocka_unit_test(a_stop_refused_because_rowing_ended_waits_for_the_hold),
		cmocka_unit_test(no_stroke_end_in_time_holds_and_faults),
		cmocka_unit_test(homing_refused_or_too_slow_faults),
		cmocka_unit_test(a_probe_that_reads_soft_faults_and_so_does_its_silence),
		cmocka_unit_test(the_probe_threshold_is_configurable),
		cmocka_unit_test(with_the_probe_off_a_joint_never_seen_melted_is_no_evidence),
		cmocka_unit_test(with_the_probe_off_recalescence_evidence_is_enough),
		cmocka_unit_test(a_joint_at_25_degc_without_recalescence_is_not_frozen),
		cmocka_unit_test(fault_from_every_state_on_an_rt_fault_event),
		cmocka_unit_test(fault_leaves_only_when_rt_reads_no_fault_after_the_reset),
		cmocka_unit_test(a_reset_rt_does_not_answer_times_out_and_a_new_fault_interrupts_it),
		cmocka_unit_test(a_reset_accepted_while_rt_still_reads_the_fault_times_out_saying_so),
		cmocka_unit_test(a_clock_going_back_is_taken_as_no_time_passing),
		cmocka_unit_test(estop_from_every_state_cuts_torque_and_heat_and_needs_a_reset),
		cmocka_unit_test(an_estop_before_any_status_switches_each_arm_and_zone_apart),
		cmocka_unit_test(setpoints_carry_consecutive_seqs_and_the_time),
		cmocka_unit_test(melting_in_air_reaches_aquatic_after_the_dwell),
		cmocka_unit_test(after_a_full_melt_20_degc_air_leaves_it_supercooled_and_the_timeout_says_so),
		cmocka_unit_test(after_a_full_melt_5_degc_water_freezes_with_recalescence_and_the_probe_passes),
		cmocka_unit_test(rowing_in_5_degc_water_halts_before_the_gallium_nucleates),
		cmocka_unit_test(a_probe_of_liquid_joints_is_told_apart_from_rigid_ones),
		cmocka_unit_test(feeding_allocates_nothing),
		cmocka_unit_test(the_table_names_known_states_and_inputs),
		cmocka_unit_test(every_way_into_a_timed_state_arms_its_timeout),
		cmocka_unit_test(a_refreezing_zone_with_the_arms_still_halts_without_a_stop),
		cmocka_unit_test(every_row_of_the_table_was_walked),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

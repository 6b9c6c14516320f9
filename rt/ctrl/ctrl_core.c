/* SPDX-License-Identifier: MIT */
/* The cycle: inputs recorded, faults judged, outputs made (and made safe). */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "aalr_err.h"
#include "ctrl_internal.h"
#include "tsens.h"

#define MS 1000000LL
#define S 1000000000LL

void ctrl_config_default(struct ctrl_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->period_ns = 2 * MS;
	cfg->n_arms = 1;
	cfg->arm[0] = (struct ctrl_arm_config){.servo_id = 1, .direction = 1, .zero_offset_deg = 180,
					       .min_deg = 115, .max_deg = 245, .zone = 0};
	cfg->n_zones = 1;
	struct ctrl_zone_config *z = &cfg->zone[0];

	tsafe_config_default(&z->safe);
	/* The VSJ's gains (tests/rt/ctl/test_thermal_loop.c tunes them on the
	 * model); the target range is tsafe's. */
	z->pid = (struct tpid_config){
		.kp = 0.25, .ki = 0.002, .kd = 2.0, .d_filter_s = 2.0, .out_min = 0, .out_max = 1,
		.window_ns = 1 * S, .min_on_ns = 20 * MS, .min_off_ns = 20 * MS,
		.target_min_c = z->safe.min_c, .target_max_c = z->safe.max_c - z->safe.target_margin_c,
	};
	z->pid_rate_hz = 10;
	z->target_max_c = z->pid.target_max_c;
	z->n_sensors = 1;
	envelope_default(&cfg->env);
	cfg->homing_dps = 30;
	cfg->homing_dps2 = 300;
	cfg->hold_decel_dps2 = 2000;
	cfg->servo_timeout_ns = 20 * MS;
	cfg->lease_timeout_ns = 1 * S;
	cfg->lease_grace_ns = 5 * S;
	cfg->overrun_fault_count = 5;
	cfg->hw_error_read_every = 50;
	cfg->ambient_c = 20;
	cfg->safe_action[CTRL_CLASS_SERVO] = CTRL_SAFE_TORQUE_OFF;
	cfg->safe_action[CTRL_CLASS_THERMAL] = CTRL_SAFE_HOLD;
	cfg->safe_action[CTRL_CLASS_LEASE] = CTRL_SAFE_STOP_THEN_HOLD;
	cfg->safe_action[CTRL_CLASS_OVERRUN] = CTRL_SAFE_HOLD;
}

static bool pos_finite(double v)
{
	return v > 0 && isfinite(v);
}

/* An arm's goal range in servo degrees: its limits within the envelope's
 * positions as that arm is mounted. */
static void arm_range(const struct ctrl_config *cfg, uint32_t i, double *lo, double *hi)
{
	const struct ctrl_arm_config *a = &cfg->arm[i];
	double e1 = a->zero_offset_deg + a->direction * cfg->env.pos_min_deg;
	double e2 = a->zero_offset_deg + a->direction * cfg->env.pos_max_deg;
	double elo = e1 < e2 ? e1 : e2, ehi = e1 < e2 ? e2 : e1;

	*lo = a->min_deg > elo ? a->min_deg : elo;
	*hi = a->max_deg < ehi ? a->max_deg : ehi;
}

static int check_arm(const struct ctrl_config *cfg, uint32_t i, char *err, size_t errlen)
{
	const struct ctrl_arm_config *a = &cfg->arm[i];
	double lo, hi;

	if (a->servo_id > DXL_MAX_ID)
		return aalr_fail(err, errlen, -EINVAL, "arm[%u].servo_id: %u is not a servo ID (0 .. 252)",
				 i, a->servo_id);
	for (uint32_t j = 0; j < i; j++)
		if (cfg->arm[j].servo_id == a->servo_id)
			return aalr_fail(err, errlen, -EINVAL, "arm[%u].servo_id: %u is arm[%u]'s too", i,
					 a->servo_id, j);
	if (!(a->direction == 1 || a->direction == -1))
		return aalr_fail(err, errlen, -EINVAL, "arm[%u].direction: want +1 or -1", i);
	if (!(a->zero_offset_deg >= 0 && a->zero_offset_deg <= 360))
		return aalr_fail(err, errlen, -EINVAL, "arm[%u].zero_offset_deg: want [0, 360]", i);
	if (!(a->min_deg >= 0 && a->min_deg < a->max_deg && a->max_deg <= 360))
		return aalr_fail(err, errlen, -EINVAL,
				 "arm[%u].min_deg/max_deg: want 0 <= min_deg < max_deg <= 360", i);
	if (!(a->zone >= -1 && a->zone < (int)cfg->n_zones))
		return aalr_fail(err, errlen, -EINVAL, "arm[%u].zone: %d is not a zone (-1: none)", i,
				 a->zone);
	arm_range(cfg, i, &lo, &hi);
	if (!(lo < hi))
		return aalr_fail(err, errlen, -EINVAL,
				 "arm[%u].min_deg/max_deg: no overlap with the envelope's positions "
				 "as mounted (zero_offset_deg + direction * pos_min/max_deg)", i);
	return 0;
}

static int check_zone(const struct ctrl_config *cfg, uint32_t z, char *err, size_t errlen)
{
	const struct ctrl_zone_config *zc = &cfg->zone[z];
	struct tpid pid;
	struct tsafe safe;
	const char *why = NULL;

	if (tpid_init(&pid, &zc->pid))
		return aalr_fail(err, errlen, -EINVAL, "zone[%u].pid: refused by tpid_init()", z);
	if (tsafe_init(&safe, &zc->safe, 0, &why))
		return aalr_fail(err, errlen, -EINVAL, "zone[%u].safe: %s", z, why ? why : "refused");
	if (!(zc->pid_rate_hz > 0 && 1e9 / zc->pid_rate_hz >= (double)cfg->period_ns))
		return aalr_fail(err, errlen, -EINVAL,
				 "zone[%u].pid_rate_hz: want > 0 and at most the loop's rate", z);
	if (!(zc->target_max_c >= zc->safe.min_c &&
	      zc->target_max_c <= zc->safe.max_c - zc->safe.target_margin_c))
		return aalr_fail(err, errlen, -EINVAL,
				 "zone[%u].target_max_c: want within [min_c, max_c - target_margin_c]", z);
	if (!(zc->n_sensors == 1 || zc->n_sensors == 2))
		return aalr_fail(err, errlen, -EINVAL, "zone[%u].n_sensors: want 1 or 2", z);
	return 0;
}

int ctrl_config_check(const struct ctrl_config *cfg, char *err, size_t errlen)
{
	const char *why = NULL;
	int rc;

	if (!cfg)
		return aalr_fail(err, errlen, -EINVAL, "no configuration");
	if (!(cfg->period_ns >= 100000 && cfg->period_ns <= 100 * MS))
		return aalr_fail(err, errlen, -EINVAL, "period_ns: want [100 us, 100 ms]");
	if (!(cfg->n_arms >= 1 && cfg->n_arms <= CTRL_MAX_ARMS))
		return aalr_fail(err, errlen, -EINVAL, "n_arms: want 1 .. %u", CTRL_MAX_ARMS);
	if (!(cfg->n_zones <= CTRL_MAX_ZONES))
		return aalr_fail(err, errlen, -EINVAL, "n_zones: want 0 .. %u", CTRL_MAX_ZONES);
	if (envelope_check_config(&cfg->env, &why))
		return aalr_fail(err, errlen, -EINVAL, "envelope: %s", why ? why : "refused");
	for (uint32_t i = 0; i < cfg->n_arms; i++)
		if ((rc = check_arm(cfg, i, err, errlen)))
			return rc;
	for (uint32_t z = 0; z < cfg->n_zones; z++)
		if ((rc = check_zone(cfg, z, err, errlen)))
			return rc;
	if (!pos_finite(cfg->homing_dps) || !pos_finite(cfg->homing_dps2))
		return aalr_fail(err, errlen, -EINVAL, "homing_dps/homing_dps2: want finite and > 0");
	if (!(cfg->homing_dps <= cfg->env.mean_speed_max_dps))
		return aalr_fail(err, errlen, -EINVAL,
				 "homing_dps: above the envelope's mean_speed_max_dps");
	if (!pos_finite(cfg->hold_decel_dps2))
		return aalr_fail(err, errlen, -EINVAL, "hold_decel_dps2: want finite and > 0");
	if (!(cfg->servo_timeout_ns >= cfg->period_ns && cfg->servo_timeout_ns <= 10 * S))
		return aalr_fail(err, errlen, -EINVAL, "servo_timeout_ns: want [period_ns, 10 s]");
	if (!(cfg->lease_timeout_ns == 0 ||
	      (cfg->lease_timeout_ns >= cfg->period_ns && cfg->lease_timeout_ns <= 60 * S)))
		return aalr_fail(err, errlen, -EINVAL, "lease_timeout_ns: want 0 (off) or [period_ns, 60 s]");
	if (!(cfg->lease_grace_ns >= 0 && cfg->lease_grace_ns <= 600 * S))
		return aalr_fail(err, errlen, -EINVAL, "lease_grace_ns: want [0, 600 s]");
	if (!(cfg->ambient_c >= -40 && cfg->ambient_c <= 60))
		return aalr_fail(err, errlen, -EINVAL, "ambient_c: want [-40, 60]");
	for (uint32_t k = 0; k < CTRL_CLASS_COUNT; k++)
		if (!(cfg->safe_action[k] >= CTRL_SAFE_STOP_THEN_HOLD &&
		      cfg->safe_action[k] <= CTRL_SAFE_TORQUE_OFF))
			return aalr_fail(err, errlen, -EINVAL, "safe_action[%u]: not an action", k);
	if (cfg->safe_action[CTRL_CLASS_SERVO] == CTRL_SAFE_STOP_THEN_HOLD)
		return aalr_fail(err, errlen, -EINVAL,
				 "safe_action[servo]: stop-then-hold needs the bus that just failed: "
				 "hold or torque-off");
	return 0;
}

int ctrl_init(struct ctrl *c, const struct ctrl_config *cfg, int64_t now_ns, char *err,
	      size_t errlen)
{
	int rc = ctrl_config_check(cfg, err, errlen);

	if (rc)
		return rc;
	memset(c, 0, sizeof(*c));
	c->cfg = *cfg;
	c->t0_ns = c->now_ns = c->ran_ns = now_ns;
	c->hist_window_ns = now_ns;
	c->medium = TOBSERVE_AIR;
	c->state_told = AALR_STATE_IDLE;
	ctrl__motion_init(c);
	for (uint32_t i = 0; i < cfg->n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];
		double lo, hi;

		arm_range(cfg, i, &lo, &hi);
		a->lo_raw = (int32_t)ceil(lo * 4096.0 / 360.0);
		a->hi_raw = (int32_t)floor(hi * 4096.0 / 360.0);
		if (a->hi_raw > 4095) /* the Goal Position's top in position mode */
			a->hi_raw = 4095;
		a->silent_ns = 0;
	}
	for (uint32_t z = 0; z < cfg->n_zones; z++) {
		struct ctrl_zone *zn = &c->zone[z];

		tpid_init(&zn->pid, &cfg->zone[z].pid);
		tsafe_init(&zn->safe, &cfg->zone[z].safe, now_ns, NULL);
		zn->pid_period_ns = (int64_t)llround(1e9 / cfg->zone[z].pid_rate_hz);
		zn->last_pid_ns = now_ns;
		for (uint32_t k = 0; k < CTRL_MAX_SENSORS; k++)
			zn->s[k] = (struct ctrl_sensor_in){.status = TSENS_NO_SAMPLE,
							   .temp_mC = TSENS_NO_TEMP_MC,
							   .age_ns = INT64_MAX};
	}
	return 0;
}

static bool sampled(const struct ctrl_sensor_in *s)
{
	return s->status != TSENS_NO_SAMPLE && s->age_ns != INT64_MAX && s->temp_mC != TSENS_NO_TEMP_MC;
}

static bool zone_sampled(const struct ctrl *c, uint32_t z)
{
	return sampled(&c->zone[z].s[0]) && (c->cfg.zone[z].n_sensors < 2 || sampled(&c->zone[z].s[1]));
}

int ctrl_feedback(struct ctrl *c, const struct ctrl_inputs *in)
{
	int64_t ran, since;

	if (!c || !in)
		return -EINVAL;
	if (in->now_ns > c->now_ns)
		c->now_ns = in->now_ns;
	/* A reply's silence is timed on the cycles' actual runs: a cycle
	 * that woke 100 ms late (the machine stalled the loop) sent its
	 * request 2 ms before the next deadline, and that is all the time
	 * the servo was given. At most a period per cycle, so a stall
	 * between a request and its collection counts once. */
	ran = c->now_ns + (int64_t)in->wake_latency_ns;
	since = ran > c->ran_ns ? ran - c->ran_ns : 0;
	if (since > c->cfg.period_ns)
		since = c->cfg.period_ns;
	if (ran > c->ran_ns)
		c->ran_ns = ran;
	c->last_wake_ns = in->wake_latency_ns;
	c->last_step_ns = in->last_step_ns;
	c->port_lost = in->port_lost;
	c->supply_v = in->supply_v;
	c->telemetry_drops = in->telemetry_drops;
	c->event_drops = in->event_drops;
	if (in->overrun) {
		c->overruns++;
		c->overrun_run++;
	} else {
		c->overrun_run = 0;
	}
	if (in->lease_pid > 0 && in->lease_counter != c->lease_counter) {
		c->lease_seen = true;
		c->lease_seen_ns = c->now_ns;
	}
	c->lease_counter = in->lease_counter;
	c->lease_pid = in->lease_pid;
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		const struct ctrl_arm_in *ai = &in->arm[i];
		struct ctrl_arm *a = &c->arm[i];

		/* -ENODATA: the slot carried the Hardware Error Status read, so
		 * no news of this arm's motion, and no miss either. */
		a->news = ai->result != -ENODATA;
		a->silent_ns = a->news && ai->result == 0 ? 0 : a->silent_ns + since;
		if (a->news) {
			a->last_result = ai->result;
			if (ai->result == 0) {
				a->current_raw = ai->current_raw;
				a->velocity_raw = ai->velocity_raw;
				a->position_raw = ai->position_raw;
				a->have_position = true;
			} else {
				a->comm_errors++;
			}
			if (ai->result == 0 || ai->result == -EREMOTEIO) {
				bool was = a->alert;

				a->error = ai->error;
				a->alert = (ai->error & DXL_ERR_ALERT) != 0;
				/* On the Alert's edge only: a read every cycle while it stays
				 * would cost the bus a transaction per cycle; the periodic
				 * reads see it after that. */
				if (a->alert && !was)
					a->hw_read_wanted = true;
			}
		}
		if (ai->hw_error_valid)
			a->hw_error = ai->hw_error;
		a->hw_error_fresh = ai->hw_error_valid;
		if (ai->bus_watchdog_valid) {
			a->bus_watchdog = ai->bus_watchdog;
			a->watchdog_seen = true;
		}
		a->watchdog_fresh = ai->bus_watchdog_valid;
	}
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		for (uint32_t k = 0; k < CTRL_MAX_SENSORS; k++)
			c->zone[z].s[k] = in->zone[z].sensor[k];
		c->zone[z].io_error = in->zone[z].heater_io_error;
		c->zone[z].primed = c->zone[z].primed || zone_sampled(c, z);
	}
	return 0;
}

/* ---- events and faults ---- */

void ctrl__event(struct ctrl *c, uint32_t kind, uint32_t code, uint64_t ref_seq, int32_t index,
		 uint32_t value, const char *field, const char *reason)
{
	struct aalr_abi_event *e;

	c->ev_seq++;
	if (c->n_ev >= CTRL_MAX_EVENTS) {
		c->ev_dropped++;
		return;
	}
	e = &c->ev[c->n_ev++];
	memset(e, 0, sizeof(*e));
	e->seq = c->ev_seq;
	e->t_mono_ns = c->now_ns;
	e->kind = kind;
	e->code = code;
	e->ref_seq = ref_seq;
	e->index = index;
	e->value = value;
	ctrl__copy(e->field, sizeof(e->field), field);
	ctrl__copy(e->reason, sizeof(e->reason), reason);
}

bool ctrl__latched(const struct ctrl *c, uint32_t code)
{
	return code < AALR_FAULT_COUNT && (c->latched_mask & (1u << code)) != 0;
}

void ctrl__latch(struct ctrl *c, uint32_t code, int32_t index, const char *reason)
{
	if (code == AALR_FAULT_NONE || code >= AALR_FAULT_COUNT || (c->latched_mask & (1u << code)))
		return;
	c->latched_mask |= 1u << code;
	if (c->fault == AALR_FAULT_NONE) {
		c->fault = code;
		ctrl__copy(c->fault_reason, sizeof(c->fault_reason), reason);
	}
	ctrl__event(c, AALR_EV_FAULT, code, 0, index, 0, "", reason);
}

enum ctrl_class ctrl_fault_class(uint32_t code)
{
	switch (code) {
	case AALR_FAULT_SENSOR:
	case AALR_FAULT_SENSOR_STALE:
	case AALR_FAULT_MIN_TEMP:
	case AALR_FAULT_MAX_TEMP:
	case AALR_FAULT_HEATING_FAILED:
	case AALR_FAULT_RUNAWAY:
	case AALR_FAULT_DISAGREE:
	case AALR_FAULT_HEATER_LEASE:
	case AALR_FAULT_HEATER_IO:
		return CTRL_CLASS_THERMAL;
	case AALR_FAULT_LEASE:
		return CTRL_CLASS_LEASE;
	case AALR_FAULT_OVERRUN:
		return CTRL_CLASS_OVERRUN;
	default:
		return CTRL_CLASS_SERVO;
	}
}

static const char *result_name(int rc)
{
	switch (rc) {
	case 0:
		return "ok";
	case -ETIMEDOUT:
		return "timeout";
	case -EAGAIN:
		return "left out";
	case -EIO:
		return "bad CRC";
	case -EPROTO:
		return "wrong reply";
	case -EREMOTEIO:
		return "error status";
	case -ENODEV:
		return "port lost";
	default:
		return "error";
	}
}

static void judge_servos(struct ctrl *c)
{
	bool lost = c->port_lost;

	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];
		uint8_t id = c->cfg.arm[i].servo_id;
		char why[AALR_ABI_REASON_LEN];
		struct ctrl__fmt f;

		lost = lost || a->last_result == -ENODEV;
		if (!(a->silent_ns <= c->cfg.servo_timeout_ns) &&
		    !ctrl__latched(c, AALR_FAULT_SERVO_COMM)) {
			ctrl__fmt_init(&f, why, sizeof(why));
			ctrl__fmt_s(&f, "ID ");
			ctrl__fmt_u(&f, id);
			ctrl__fmt_s(&f, ": no good reply for ");
			ctrl__fmt_u(&f, (uint64_t)(a->silent_ns / MS));
			ctrl__fmt_s(&f, " ms (last: ");
			ctrl__fmt_s(&f, result_name(a->last_result));
			ctrl__fmt_s(&f, ")");
			ctrl__latch(c, AALR_FAULT_SERVO_COMM, (int32_t)i, why);
		}
		/* A tripped watchdog (-1) stops the servo and makes it refuse
		 * every goal, which the Sync Write of the goals, having no
		 * reply, never says; 0 is a servo that lost its RAM settings
		 * (rebooted): both would leave the arm standing while the
		 * controller rows on. */
		if (a->watchdog_fresh && !ctrl__watchdog_armed(a->bus_watchdog) &&
		    !ctrl__latched(c, AALR_FAULT_SERVO_COMM)) {
			ctrl__fmt_init(&f, why, sizeof(why));
			ctrl__fmt_s(&f, "ID ");
			ctrl__fmt_u(&f, id);
			ctrl__fmt_s(&f, a->bus_watchdog == -1 ? ": Bus Watchdog tripped (reads -1"
							      : ": Bus Watchdog not armed (reads ");
			if (a->bus_watchdog != -1) {
				if (a->bus_watchdog < 0)
					ctrl__fmt_s(&f, "-");
				ctrl__fmt_u(&f, (uint64_t)(a->bus_watchdog < 0 ? -a->bus_watchdog
									      : a->bus_watchdog));
			}
			ctrl__fmt_s(&f, "): the servo takes no goal");
			ctrl__latch(c, AALR_FAULT_SERVO_COMM, (int32_t)i, why);
		}
		if (a->hw_error_fresh && a->hw_error != 0 && !ctrl__latched(c, AALR_FAULT_SERVO_HW_ERROR)) {
			ctrl__fmt_init(&f, why, sizeof(why));
			ctrl__fmt_s(&f, "ID ");
			ctrl__fmt_u(&f, id);
			ctrl__fmt_s(&f, ": hardware error bits ");
			ctrl__fmt_x2(&f, a->hw_error);
			ctrl__fmt_s(&f, " (");
			ctrl__fmt_hw_bits(&f, a->hw_error);
			ctrl__fmt_s(&f, ")");
			ctrl__latch(c, AALR_FAULT_SERVO_HW_ERROR, (int32_t)i, why);
		}
	}
	if (lost)
		ctrl__latch(c, AALR_FAULT_PORT_LOST, -1, "the serial port is lost");
}

static void judge_lease(struct ctrl *c)
{
	char why[AALR_ABI_REASON_LEN];
	struct ctrl__fmt f;
	int64_t t;

	if (c->cfg.lease_timeout_ns == 0) {
		c->lease_expired = false;
		return;
	}
	/* Judged every cycle (a reset needs it), formatted once. */
	ctrl__fmt_init(&f, why, sizeof(why));
	if (!c->lease_seen) {
		t = c->now_ns - c->t0_ns;
		c->lease_expired = !(t <= c->cfg.lease_grace_ns);
		ctrl__fmt_s(&f, "supervisor lease: never renewed in the start-up grace of ");
	} else if (c->lease_pid <= 0) {
		c->lease_expired = true;
		ctrl__fmt_s(&f, "supervisor lease: released");
		t = -1;
	} else {
		t = c->now_ns - c->lease_seen_ns;
		c->lease_expired = !(t <= c->cfg.lease_timeout_ns);
		ctrl__fmt_s(&f, "supervisor lease: not renewed for ");
	}
	if (!c->lease_expired || ctrl__latched(c, AALR_FAULT_LEASE))
		return;
	if (t >= 0) {
		ctrl__fmt_u(&f, (uint64_t)(t / MS));
		ctrl__fmt_s(&f, " ms");
	}
	ctrl__latch(c, AALR_FAULT_LEASE, -1, why);
}

static void judge_overrun(struct ctrl *c)
{
	char why[AALR_ABI_REASON_LEN];
	struct ctrl__fmt f;

	if (c->cfg.overrun_fault_count == 0 || c->overrun_run < c->cfg.overrun_fault_count)
		return;
	ctrl__fmt_init(&f, why, sizeof(why));
	ctrl__fmt_u(&f, c->overrun_run);
	ctrl__fmt_s(&f, " consecutive periods overrun");
	ctrl__latch(c, AALR_FAULT_OVERRUN, -1, why);
}

/* Hardware Error Status reads: after an Alert, and one arm in turn every
 * hw_error_read_every cycles. */
static void hw_reads(struct ctrl *c, struct ctrl_outputs *out)
{
	uint32_t every = c->cfg.hw_error_read_every;

	if (every && c->cycles % every == 0) {
		c->arm[c->hw_read_next].hw_read_wanted = true;
		c->hw_read_next = (c->hw_read_next + 1) % c->cfg.n_arms;
	}
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		out->arm[i].read_hw_error = c->arm[i].hw_read_wanted;
		c->arm[i].hw_read_wanted = false;
	}
}

/* A pending torque-on fails before anything is sent: it stays off. */
static void torque_refuse(struct ctrl *c, uint32_t i, const char *why)
{
	c->arm[i].torque_pending = false;
	c->arm[i].req = CTRL_TORQUE_NONE;
	ctrl__event(c, AALR_EV_INFO, 0, 0, (int32_t)i, 0, "", why);
}

/* This cycle's torque switch of arm @i. Torque on goes out with a goal of
 * the present position this cycle's reply gave (the arm is limp, so it is
 * where that reply says, give or take a period's sag): the servo holds
 * where it stands, and the switch costs no wait on the line, only two
 * more Sync Writes. */
static void torque_request(struct ctrl *c, uint32_t i, struct ctrl_arm_out *o)
{
	struct ctrl_arm *a = &c->arm[i];

	o->torque = a->req;
	if (a->req != CTRL_TORQUE_ON) {
		a->req = CTRL_TORQUE_NONE;
		return;
	}
	o->torque = CTRL_TORQUE_NONE;
	if (c->fault != AALR_FAULT_NONE) {
		torque_refuse(c, i, "torque on dropped: a fault latched before it was sent");
	} else if (!a->news || a->last_result != 0) {
		/* the slot read something else, or its reply was missed: the
		 * next cycle's reply, a bounded number of times */
		if (++a->torque_waited > CTRL_TORQUE_WAIT_CYCLES)
			torque_refuse(c, i, "torque on failed: no good reply to switch it on at "
					    "(it stays off)");
	} else if (a->alert || a->hw_error != 0) {
		a->hw_read_wanted = true;
		torque_refuse(c, i, "torque on failed: the servo reports a hardware error (it "
				    "stays off; see the arm's hw_error)");
	} else if (!(a->position_raw >= a->lo_raw && a->position_raw <= a->hi_raw)) {
		/* Holding it there would clamp the first goal: a jump to the limit. */
		torque_refuse(c, i, "the servo is outside min_deg/max_deg: torque stays off (move "
				    "it by hand)");
	} else {
		a->req = CTRL_TORQUE_NONE;
		o->torque = CTRL_TORQUE_ON;
		o->send_goal = true;
		o->goal_raw = a->goal_raw = a->position_raw;
	}
}

bool ctrl__watchdog_armed(int units_20ms)
{
	return units_20ms >= 1 && units_20ms <= 127; /* the item's range, 20 ms units */
}

/* ---- the one safe-state path ---- */

void ctrl_outputs_safe(struct ctrl *c, enum ctrl_class cls, struct ctrl_outputs *out)
{
	enum ctrl_safe_action act =
		cls < CTRL_CLASS_COUNT ? c->cfg.safe_action[cls] : CTRL_SAFE_TORQUE_OFF;

	for (uint32_t z = 0; z < CTRL_MAX_ZONES; z++) {
		out->heater_on[z] = false;
		c->zone[z].heater_on = false;
		c->zone[z].heating = false;
	}
	switch (act) {
	case CTRL_SAFE_TORQUE_OFF:
		for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
			struct ctrl_arm *a = &c->arm[i];

			out->arm[i].send_goal = false;
			if (a->torque_on || a->torque_pending || a->req == CTRL_TORQUE_ON)
				out->arm[i].torque = CTRL_TORQUE_OFF;
			a->torque_on = a->torque_pending = false;
			a->req = CTRL_TORQUE_NONE;
			a->hold_rel_deg = a->goal_rel_deg;
			a->vel_dps = 0;
		}
		c->motion = CTRL_MOTION_IDLE;
		c->rowing = c->stop_at_end = false;
		break;
	case CTRL_SAFE_HOLD:
		ctrl__brake(c);
		break;
	case CTRL_SAFE_STOP_THEN_HOLD:
		if (c->motion == CTRL_MOTION_GEN)
			c->stop_at_end = true;
		else
			ctrl__brake(c);
		break;
	}
}

/* The strongest action among the latched faults' classes. */
static enum ctrl_class safe_class(const struct ctrl *c)
{
	enum ctrl_class best = ctrl_fault_class(c->fault);

	for (uint32_t code = 1; code < AALR_FAULT_COUNT; code++) {
		enum ctrl_class k = ctrl_fault_class(code);

		if ((c->latched_mask & (1u << code)) && c->cfg.safe_action[k] > c->cfg.safe_action[best])
			best = k;
	}
	return best;
}

/* ---- statistics ---- */

static void hist_add(struct ctrl_hist *h, uint32_t ns)
{
	uint32_t b = ns / 1000;

	h->bin[b < CTRL_HIST_BINS ? b : CTRL_HIST_BINS - 1]++;
	h->n++;
	if (ns > h->max_ns)
		h->max_ns = ns;
}

static void hist_roll(struct ctrl_hist *h)
{
	uint64_t want = ((uint64_t)h->n * 99 + 99) / 100, sum = 0;

	if (h->n == 0)
		return;
	for (uint32_t b = 0; b < CTRL_HIST_BINS; b++) {
		sum += h->bin[b];
		if (sum >= want) {
			h->p99_ns = (b + 1) * 1000;
			break;
		}
	}
	memset(h->bin, 0, sizeof(h->bin));
	h->n = 0;
}

static void stats(struct ctrl *c)
{
	hist_add(&c->wake, c->last_wake_ns);
	hist_add(&c->step, c->last_step_ns);
	if (!(c->now_ns - c->hist_window_ns < S)) {
		hist_roll(&c->wake);
		hist_roll(&c->step);
		c->hist_window_ns = c->now_ns;
	}
}

/* ---- the records ---- */

static int32_t mdeg_from_raw(int32_t raw)
{
	return (int32_t)lround(raw * (360000.0 / 4096.0));
}

static void arm_sample(const struct ctrl *c, uint32_t i, struct aalr_abi_arm_sample *s)
{
	const struct ctrl_arm *a = &c->arm[i];

	memset(s, 0, sizeof(*s));
	s->goal_mdeg = mdeg_from_raw(a->goal_raw);
	s->present_mdeg = mdeg_from_raw(a->position_raw);
	/* 0.229 rev/min = 1.374 deg/s; 2.69 mA per unit (XW540 table). */
	s->velocity_mdeg_s = (int32_t)lround(a->velocity_raw * 1374.0);
	s->current_ma = (int32_t)lround(a->current_raw * 2.69);
	s->hw_error = a->hw_error;
	s->alert = a->alert;
	s->torque_on = a->torque_on;
	s->reply_ok = a->news && a->last_result == 0; /* this cycle's, not the last one's */
}

static void zone_sample(const struct ctrl *c, uint32_t z, struct aalr_abi_zone_sample *s)
{
	const struct ctrl_zone *zn = &c->zone[z];
	int64_t age = zn->s[0].age_ns;

	memset(s, 0, sizeof(*s));
	s->temp_mc = zn->s[0].temp_mC;
	s->target_mc = zn->heating ? (int32_t)lround(zn->target_c * 1000) : 0;
	s->duty_permille = (uint16_t)lround(zn->duty * 1000);
	s->heater_on = zn->heater_on;
	s->fault = (uint8_t)zn->fault;
	s->sample_age_ms = age >= 0 && age / MS < UINT32_MAX ? (uint32_t)(age / MS) : UINT32_MAX;
}

static void telemetry(const struct ctrl *c, struct aalr_abi_telemetry *t)
{
	memset(t, 0, sizeof(*t));
	t->seq = c->cycles;
	t->t_mono_ns = c->now_ns;
	t->wake_latency_ns = c->last_wake_ns;
	t->step_ns = c->last_step_ns;
	t->state = ctrl_state(c);
	t->fault = c->fault;
	t->phase_urad = (int32_t)lround(ctrl__phase_urad(c));
	t->strokes = c->strokes;
	t->overruns = c->overruns;
	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		arm_sample(c, i, &t->arms[i]);
	for (uint32_t z = 0; z < c->cfg.n_zones; z++)
		zone_sample(c, z, &t->zones[z]);
}

void ctrl_step(struct ctrl *c, struct ctrl_outputs *out)
{
	uint32_t state;

	memset(out->arm, 0, sizeof(out->arm));
	memset(out->heater_on, 0, sizeof(out->heater_on));
	out->rearm_watchdogs = c->rearm_wanted;
	c->rearm_wanted = false;
	c->cycles++;
	stats(c);
	judge_servos(c);
	judge_lease(c);
	judge_overrun(c);
	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		torque_request(c, i, &out->arm[i]);
	hw_reads(c, out);
	ctrl__motion_step(c, out);
	ctrl__thermal_step(c, out);
	if (c->fault != AALR_FAULT_NONE)
		ctrl_outputs_safe(c, safe_class(c), out);
	state = ctrl_state(c);
	if (state != c->state_told) {
		ctrl__event(c, AALR_EV_STATE, 0, 0, -1, state, "", aalr_abi_state_name(state));
		c->state_told = state;
	}
	telemetry(c, &out->telemetry);
	memcpy(out->events, c->ev, c->n_ev * sizeof(c->ev[0]));
	out->n_events = c->n_ev;
	out->events_dropped = c->ev_dropped;
	c->n_ev = c->ev_dropped = 0;
}

/* ---- reading the state ---- */

uint32_t ctrl_fault(const struct ctrl *c)
{
	return c->fault;
}

const char *ctrl_fault_reason(const struct ctrl *c)
{
	return c->fault_reason;
}

uint32_t ctrl_state(const struct ctrl *c)
{
	if (c->fault != AALR_FAULT_NONE)
		return AALR_STATE_FAULT;
	switch (c->motion) {
	case CTRL_MOTION_IDLE:
		return AALR_STATE_IDLE;
	case CTRL_MOTION_GEN:
		return c->stop_at_end ? AALR_STATE_STOPPING : AALR_STATE_ROWING;
	case CTRL_MOTION_HOMING:
		return AALR_STATE_HOMING;
	case CTRL_MOTION_HOLD:
	case CTRL_MOTION_BRAKE:
		break;
	}
	return AALR_STATE_HOLD;
}

void ctrl_status(const struct ctrl *c, struct aalr_abi_status *st)
{
	memset(st, 0, sizeof(*st));
	st->abi_version = AALR_ABI_VERSION;
	st->state = ctrl_state(c);
	st->fault = c->fault;
	st->medium = (uint32_t)c->medium;
	ctrl__copy(st->fault_reason, sizeof(st->fault_reason), c->fault_reason);
	st->now_mono_ns = c->now_ns;
	st->started_mono_ns = c->t0_ns;
	st->cycles = c->cycles;
	st->overruns = c->overruns;
	st->period_ns = (uint32_t)c->cfg.period_ns;
	st->wake_p99_ns = c->wake.p99_ns;
	st->wake_max_ns = c->wake.max_ns;
	st->step_p99_ns = c->step.p99_ns;
	st->step_max_ns = c->step.max_ns;
	st->n_arms = c->cfg.n_arms;
	st->n_zones = c->cfg.n_zones;
	st->amplitude_deg = c->row.amplitude_deg;
	st->freq_hz = c->row.freq_hz;
	st->offset_deg = c->row.offset_deg;
	st->centre_deg = c->row.centre_deg;
	st->accel_reg = c->row_accel_reg;
	st->strokes = c->strokes;
	if (!c->lease_seen || c->now_ns - c->lease_seen_ns >= (int64_t)UINT32_MAX * MS)
		st->lease_age_ms = UINT32_MAX;
	else
		st->lease_age_ms = (uint32_t)((c->now_ns - c->lease_seen_ns) / MS);
	st->lease_expired = c->lease_expired;
	st->telemetry_drops = c->telemetry_drops;
	st->event_drops = c->event_drops;
	st->setpoints_applied = c->sp_applied;
	st->setpoints_rejected = c->sp_rejected;
	st->last_setpoint_seq = c->sp_last_seq;
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		arm_sample(c, i, &st->arms[i].now);
		st->arms[i].servo_id = c->cfg.arm[i].servo_id;
		st->arms[i].comm_errors = c->arm[i].comm_errors;
		st->arms[i].goal_clamps = c->arm[i].clamps;
	}
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		zone_sample(c, z, &st->zones[z].now);
		st->zones[z].unreachable = tsafe_unreachable(&c->zone[z].safe);
	}
}

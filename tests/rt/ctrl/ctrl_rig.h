/* SPDX-License-Identifier: MIT */
/*
 * A synthetic robot for the controller core's tests: a servo per arm that
 * reaches each goal one cycle after it is sent (or stays silent, raises
 * the Alert, reports hardware error bits), a sensor per zone the test sets,
 * the supervisor's lease, and the process's side of the calling sequence
 * (torque switches, Hardware Error Status reads) done as aalr-rt will.
 * Every event the core emits is logged.
 */
#ifndef CTRL_RIG_H
#define CTRL_RIG_H

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

#include "ctrl.h"
#include "dxl_proto.h"
#include "tsens.h"

#define MS 1000000LL
#define S 1000000000LL
#define RIG_T0 (1000 * S)
#define RIG_MAX_EVENTS 4096

struct rig_servo {
	int32_t pos_raw;
	bool torque;
	bool silent;
	bool nodata;      /* its slot carries another read: -ENODATA */
	uint8_t hw_bits;
	bool watchdog_read;   /* its Bus Watchdog is read after Hardware Error
			       * Status (aalr-rt does when it armed it) */
	int8_t watchdog;      /* what it reads (5: armed at 100 ms) */
	bool rearm_ignored;   /* a re-arm does not take */
	uint32_t rearms;
	bool alert;
	int32_t min_sent, max_sent; /* every goal sent, over the run */
	uint32_t sent, torque_on_requests, torque_off_requests, hw_reads;
	bool hw_read_asked;
};

struct rig {
	struct ctrl_config cfg;
	struct ctrl c;
	struct ctrl_inputs in;
	struct ctrl_outputs out;
	int64_t now;
	struct rig_servo servo[CTRL_MAX_ARMS];
	double temp_c[CTRL_MAX_ZONES];
	double temp2_offset_c[CTRL_MAX_ZONES]; /* the second sensor's reading above the first */
	bool heater_io_error[CTRL_MAX_ZONES];
	int sensor_status[CTRL_MAX_ZONES];
	bool sensor_frozen[CTRL_MAX_ZONES];
	int64_t sample_ns[CTRL_MAX_ZONES];
	bool renew_lease;
	uint64_t lease;
	bool overrun;
	uint32_t wake_latency_ns; /* of every cycle (20 us unless a test stalls one) */
	bool port_lost;
	double supply_v;
	uint64_t sp_seq;
	uint32_t n_events;
	struct aalr_abi_event ev[RIG_MAX_EVENTS];
	uint64_t tel_seq_last;
	bool tel_gap;
};

static struct rig R;

static void rig_config(struct ctrl_config *cfg)
{
	ctrl_config_default(cfg);
	cfg->lease_timeout_ns = 0; /* most tests are not about the lease */
}

static int rig_start(void)
{
	char err[160];
	uint64_t keep_seq = 0;

	memset(&R.servo, 0, sizeof(R.servo));
	R.now = RIG_T0;
	for (uint32_t i = 0; i < CTRL_MAX_ARMS; i++) {
		R.servo[i].pos_raw = 2048;
		R.servo[i].watchdog_read = true;
		R.servo[i].watchdog = 5;
		R.servo[i].min_sent = INT32_MAX;
		R.servo[i].max_sent = INT32_MIN;
	}
	for (uint32_t z = 0; z < CTRL_MAX_ZONES; z++) {
		R.temp_c[z] = 25;
		R.sensor_status[z] = TSENS_OK;
		R.sensor_frozen[z] = false;
		R.sample_ns[z] = R.now;
		R.temp2_offset_c[z] = 0;
		R.heater_io_error[z] = false;
	}
	R.renew_lease = true;
	R.lease = 0;
	R.overrun = false;
	R.wake_latency_ns = 20000;
	R.port_lost = false;
	R.supply_v = 0;
	R.sp_seq = keep_seq;
	R.n_events = 0;
	R.tel_seq_last = 0;
	R.tel_gap = false;
	return ctrl_init(&R.c, &R.cfg, R.now, err, sizeof(err));
}

static void rig_inputs(void)
{
	struct ctrl_inputs *in = &R.in;

	memset(in, 0, sizeof(*in));
	in->now_ns = R.now;
	in->wake_latency_ns = R.wake_latency_ns;
	in->last_step_ns = 5000;
	in->overrun = R.overrun;
	in->port_lost = R.port_lost;
	in->supply_v = R.supply_v;
	if (R.renew_lease && (R.now / MS) % 100 == 0)
		R.lease++;
	in->lease_counter = R.lease;
	in->lease_pid = R.lease ? 4242 : 0;
	for (uint32_t i = 0; i < R.cfg.n_arms; i++) {
		struct rig_servo *s = &R.servo[i];
		struct ctrl_arm_in *a = &in->arm[i];

		a->result = R.port_lost ? -ENODEV : s->silent ? -ETIMEDOUT : s->nodata ? -ENODATA : 0;
		a->error = s->alert ? DXL_ERR_ALERT : 0;
		a->position_raw = s->pos_raw;
		a->current_raw = 100;
		a->velocity_raw = 10;
		if (s->hw_read_asked && !s->silent) {
			a->hw_error_valid = true;
			a->hw_error = s->hw_bits;
			a->bus_watchdog_valid = s->watchdog_read;
			a->bus_watchdog = s->watchdog;
		}
		s->hw_read_asked = false;
	}
	for (uint32_t z = 0; z < R.cfg.n_zones; z++) {
		struct ctrl_sensor_in *si = &in->zone[z].sensor[0];

		if (!R.sensor_frozen[z])
			R.sample_ns[z] = R.now;
		si->status = R.sensor_status[z];
		si->temp_mC = (int32_t)lround(R.temp_c[z] * 1000);
		si->age_ns = R.now - R.sample_ns[z];
		in->zone[z].sensor[1] = *si;
		in->zone[z].sensor[1].temp_mC = (int32_t)lround((R.temp_c[z] + R.temp2_offset_c[z]) * 1000);
		in->zone[z].heater_io_error = R.heater_io_error[z];
	}
}

/* What aalr-rt does with the outputs, on the synthetic servos. */
static void rig_carry_out(void)
{
	const struct ctrl_outputs *o = &R.out;

	for (uint32_t i = 0; i < R.cfg.n_arms; i++) {
		struct rig_servo *s = &R.servo[i];
		const struct ctrl_arm_out *a = &o->arm[i];

		if (a->torque == CTRL_TORQUE_ON) {
			s->torque_on_requests++;
			if (s->silent || s->hw_bits) {
				ctrl_torque_done(&R.c, i, s->silent ? -ETIMEDOUT : -EIO, s->pos_raw);
			} else {
				s->torque = true;
				ctrl_torque_done(&R.c, i, 0, s->pos_raw);
			}
		} else if (a->torque == CTRL_TORQUE_OFF) {
			s->torque_off_requests++;
			s->torque = false;
		}
		if (a->read_hw_error) {
			s->hw_read_asked = true;
			s->hw_reads++;
		}
		if (a->send_goal) {
			s->sent++;
			if (a->goal_raw < s->min_sent)
				s->min_sent = a->goal_raw;
			if (a->goal_raw > s->max_sent)
				s->max_sent = a->goal_raw;
			if (s->torque && !s->silent)
				s->pos_raw = a->goal_raw;
		}
	}
	for (uint32_t i = 0; i < R.cfg.n_arms && o->rearm_watchdogs; i++) {
		R.servo[i].rearms++;
		if (!R.servo[i].silent && !R.servo[i].rearm_ignored)
			R.servo[i].watchdog = 5;
	}
	for (uint32_t k = 0; k < o->n_events && R.n_events < RIG_MAX_EVENTS; k++)
		R.ev[R.n_events++] = o->events[k];
	if (o->telemetry.seq != R.tel_seq_last + 1)
		R.tel_gap = true;
	R.tel_seq_last = o->telemetry.seq;
}

/* One period: inputs, feedback, (setpoints were pushed before), step. The
 * step is split so a test can push setpoints between feedback and step. */
static void rig_feedback(void)
{
	R.now += R.cfg.period_ns;
	rig_inputs();
	ctrl_feedback(&R.c, &R.in);
}

static void rig_step(void)
{
	ctrl_step(&R.c, &R.out);
	rig_carry_out();
}

static void rig_cycle(void)
{
	rig_feedback();
	rig_step();
}

static void rig_cycles(uint32_t n)
{
	for (uint32_t k = 0; k < n; k++)
		rig_cycle();
}

static struct aalr_abi_setpoint rig_sp(uint32_t kind)
{
	struct aalr_abi_setpoint sp;

	memset(&sp, 0, sizeof(sp));
	sp.seq = ++R.sp_seq;
	sp.kind = kind;
	return sp;
}

/* Push @sp in the next cycle (after its feedback) and run that cycle's step. */
static int rig_push(const struct aalr_abi_setpoint *sp)
{
	int rc;

	rig_feedback();
	rc = ctrl_setpoint(&R.c, sp);
	rig_step();
	return rc;
}

static int rig_torque(uint32_t mask, uint32_t on)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_TORQUE);
	int rc;

	sp.arm_mask = mask;
	sp.on = on;
	rc = rig_push(&sp);
	rig_cycle(); /* the switch done, the first goal out */
	return rc;
}

static struct aalr_abi_setpoint rig_row_sp(double amplitude_deg, double freq_hz)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_ROW);

	sp.amplitude_deg = amplitude_deg;
	sp.freq_hz = freq_hz;
	return sp;
}

static int rig_heat(uint32_t mask, double target_c, uint32_t on)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_HEAT);

	sp.zone_mask = mask;
	sp.on = on;
	for (uint32_t z = 0; z < CTRL_MAX_ZONES; z++)
		sp.target_c[z] = target_c;
	return rig_push(&sp);
}

/* The events of @kind (and @code unless 0) logged so far; the last in *@last. */
static uint32_t rig_count(uint32_t kind, uint32_t code, const struct aalr_abi_event **last)
{
	uint32_t n = 0;

	for (uint32_t k = 0; k < R.n_events; k++) {
		if (R.ev[k].kind == kind && (code == 0 || R.ev[k].code == code)) {
			n++;
			if (last)
				*last = &R.ev[k];
		}
	}
	return n;
}

/* The answer to setpoint @seq (REJECTED, ACCEPTED or RESET_REFUSED). */
static const struct aalr_abi_event *rig_answer(uint64_t seq)
{
	for (uint32_t k = 0; k < R.n_events; k++)
		if (R.ev[k].ref_seq == seq &&
		    (R.ev[k].kind == AALR_EV_REJECTED || R.ev[k].kind == AALR_EV_ACCEPTED ||
		     R.ev[k].kind == AALR_EV_RESET_REFUSED))
			return &R.ev[k];
	return NULL;
}

static int32_t raw_of_deg(double servo_deg)
{
	return (int32_t)lround(servo_deg * 4096.0 / 360.0);
}

#endif /* CTRL_RIG_H */

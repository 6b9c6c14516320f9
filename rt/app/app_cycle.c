/* SPDX-License-Identifier: MIT */
/*
 * One RT cycle of aalr-rt, in ctrl.h's order: the replies of the request
 * sent last cycle (split) or of one sent now (blocking), the sensors and
 * the lease into ctrl_feedback(), the setpoints, ctrl_step(), then the
 * outputs: heaters, torque switches, Hardware Error Status reads, one Sync
 * Write, the next Sync Read, the events, one telemetry record and the
 * status block (every cycle: the block is ~600 bytes, a copy).
 * In split mode a cycle that wants Hardware Error Status sends that read
 * as its slot's request instead of the status read (the line is half
 * duplex: one outstanding request a period), then the Bus Watchdog read
 * of the same arms in the next slot, so the arms have no news for two
 * cycles in hw_error_read_every (-ENODATA, not a miss) and the step never
 * waits on the adapter; in blocking mode the reads are transactions inside
 * the step. Torque on is a Sync Write (see torque_on()), read back in a
 * slot the same way.
 * Nothing here allocates, prints or opens; the bus waits only in blocking
 * mode (its driver deadline). Torque off is a Sync Write, like torque on.
 */
#include <errno.h>
#include <string.h>
#include <time.h>

#include "rtapp.h"

static int64_t mono_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int32_t le32(const uint8_t *p)
{
	return (int32_t)((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
			 (uint32_t)p[3] << 24);
}

static void put_le32(uint8_t *p, int32_t v)
{
	for (int k = 0; k < 4; k++)
		p[k] = (uint8_t)((uint32_t)v >> (8 * k));
}

static void all_results(struct rtapp *a, int code)
{
	for (uint32_t i = 0; i < a->cfg->n_arms; i++)
		a->results[i] = code;
}

static void start_read(struct rtapp *a)
{
	int ret = dxl_bus_sync_read_begin(a->bus, RTAPP_READ_ADDR, RTAPP_READ_LEN,
					  a->cfg->servo_id, a->cfg->n_arms);

	a->read_pending = ret >= 0;
	a->read_slot = RTAPP_SLOT_STATUS;
	a->read_is_hw = false;
	if (ret < 0)
		all_results(a, ret);
}

static const uint16_t slot_addr[RTAPP_SLOT_COUNT] = {
	[RTAPP_SLOT_HW] = DXL_ADDR_HARDWARE_ERROR_STATUS,
	[RTAPP_SLOT_WATCHDOG] = DXL_ADDR_BUS_WATCHDOG,
	[RTAPP_SLOT_TORQUE] = DXL_ADDR_TORQUE_ENABLE,
};

/* Arm @i's byte @v of read @k (@ret its result), from a slot or from a
 * read inside the step, for the next ctrl_feedback() (Torque Enable: for
 * ctrl_torque_done()). */
static void take_byte(struct rtapp *a, enum rtapp_slot k, uint32_t i, int ret, uint8_t v)
{
	switch (k) {
	case RTAPP_SLOT_HW:
		if (ret >= 0) {
			a->hw_valid[i] = true;
			a->hw_error[i] = v;
		}
		break;
	case RTAPP_SLOT_WATCHDOG:
		if (ret >= 0) {
			a->wd_valid[i] = true;
			a->bus_watchdog[i] = (int8_t)v;
		}
		break;
	case RTAPP_SLOT_TORQUE:
		a->torque_answered[i] = true;
		a->torque_result[i] = ret < 0 ? ret : v == 1 ? 0 : -EIO;
		break;
	default:
		break;
	}
}

/* Split: the slot's request for the next cycle — the first byte read
 * (in enum rtapp_slot's order) some arm is asked for, begin's slots in arm
 * order, else the status read. */
static void start_slot(struct rtapp *a)
{
	uint8_t ids[CTRL_MAX_ARMS];
	size_t n = 0;
	uint32_t k;
	int ret;

	for (k = 0; k < RTAPP_SLOT_COUNT && n == 0 && !a->status_first; k++)
		for (uint32_t i = 0; i < a->cfg->n_arms; i++)
			if (a->asked[k][i])
				ids[n++] = a->cfg->servo_id[i];
	a->status_first = false;
	if (n == 0) {
		start_read(a);
		return;
	}
	k--;
	ret = dxl_bus_sync_read_begin(a->bus, slot_addr[k], 1, ids, n);
	a->read_pending = ret >= 0;
	a->read_slot = (enum rtapp_slot)k;
	a->read_is_hw = ret >= 0;
	if (ret >= 0)
		return;
	for (uint32_t i = 0; i < a->cfg->n_arms; i++)
		if (a->asked[k][i]) {
			take_byte(a, (enum rtapp_slot)k, i, ret, 0);
			a->asked[k][i] = false;
		}
}

/* Its replies: each asked arm's byte; every arm's motion slot -ENODATA
 * (a lost port stays -ENODEV, which the controller must see). A Hardware
 * Error Status slot asks for the same arms' Bus Watchdog next, when it is
 * armed. */
static void collect_byte(struct rtapp *a)
{
	enum rtapp_slot k = a->read_slot;
	uint8_t v[CTRL_MAX_ARMS];
	int res[CTRL_MAX_ARMS];
	int ret = dxl_bus_sync_read_finish(a->bus, 1, v, res);
	size_t j = 0;

	a->read_pending = a->read_is_hw = false;
	for (uint32_t i = 0; i < a->cfg->n_arms; i++) {
		int r;

		a->results[i] = ret == -ENODEV ? -ENODEV : -ENODATA;
		if (!a->asked[k][i])
			continue;
		r = ret < 0 ? ret : res[j];
		if (r == -ENODEV)
			a->results[i] = -ENODEV;
		/* a read-back without an answer says nothing of the switch:
		 * ask again, a bounded number of times (the arm waits, holding
		 * the goal sent with it if it took it) */
		if (k == RTAPP_SLOT_TORQUE && r < 0 && r != -ENODEV &&
		    ++a->torque_asks[i] < RTAPP_TORQUE_ASKS) {
			a->status_first = true;
			j++;
			continue;
		}
		take_byte(a, k, i, r, v[j]);
		/* the pair is the slow read: the watchdog even when the error
		 * byte was lost, or a loaded line would skip it for a turn */
		if (k == RTAPP_SLOT_HW && a->cfg->watchdog_units)
			a->asked[RTAPP_SLOT_WATCHDOG][i] = true;
		a->asked[k][i] = false;
		j++;
	}
}

/* This cycle's replies into a->results and a->rx. */
static void collect(struct rtapp *a)
{
	if (a->cfg->blocking)
		start_read(a);
	if (a->read_pending && a->read_slot != RTAPP_SLOT_STATUS) {
		collect_byte(a);
	} else if (a->read_pending) {
		/* Split: what has come, no wait (1 ns is in the past); blocking:
		 * the line's own deadline. */
		int ret = dxl_bus_sync_read_finish(a->bus, a->cfg->blocking ? 0 : 1, a->rx,
						   a->results);

		a->read_pending = false;
		if (ret < 0)
			all_results(a, ret);
	} else if (!a->cfg->blocking && a->cycles == 0) {
		all_results(a, -EAGAIN); /* nothing asked yet */
	}
}

static void gather(struct rtapp *a, int64_t now_ns, int64_t wake_ns, bool overrun)
{
	const struct rtapp_config *cfg = a->cfg;
	struct ctrl_inputs *in = &a->in;

	memset(in, 0, sizeof(*in));
	in->now_ns = now_ns;
	in->wake_latency_ns = wake_ns > now_ns ? (uint32_t)(wake_ns - now_ns) : 0;
	in->last_step_ns = a->last_step_ns;
	in->overrun = overrun;
	in->port_lost = dxl_bus_lost(a->bus);
	in->lease_counter = atomic_load_explicit(&a->lease->counter, memory_order_acquire);
	in->lease_pid = atomic_load_explicit(&a->lease->holder_pid, memory_order_relaxed);
	in->telemetry_drops = a->telemetry_drops;
	in->event_drops = a->event_drops;
	for (uint32_t i = 0; i < cfg->n_arms; i++) {
		struct ctrl_arm_in *ai = &in->arm[i];
		const struct dxl_servo_state *s = dxl_bus_servo(a->bus, cfg->servo_id[i]);
		const uint8_t *d = a->rx + i * RTAPP_READ_LEN;

		ai->result = a->results[i];
		if ((ai->result == 0 || ai->result == -EREMOTEIO) && s)
			ai->error = s->last_error;
		if (ai->result == 0) {
			ai->current_raw = (int16_t)(d[0] | d[1] << 8);
			ai->velocity_raw = le32(d + 2);
			ai->position_raw = le32(d + 6);
		}
		ai->hw_error_valid = a->hw_valid[i];
		ai->hw_error = a->hw_error[i];
		a->hw_valid[i] = false;
		ai->bus_watchdog_valid = a->wd_valid[i];
		ai->bus_watchdog = a->bus_watchdog[i];
		a->wd_valid[i] = false;
	}
	for (uint32_t z = 0; z < cfg->n_zones; z++) {
		for (uint32_t k = 0; k < cfg->n_sensors[z]; k++) {
			struct ctrl_sensor_in *si = &in->zone[z].sensor[k];

			si->status = (int)tsens_latest(a->reader[z][k], &si->temp_mC, &si->age_ns);
		}
		in->zone[z].heater_io_error = a->heater_error[z];
		a->heater_error[z] = false;
	}
}

/* The main thread's request as setpoints of our own (seq 0), before the
 * supervisor's: returns how many were put in a->sp_buf. */
static uint32_t own_setpoints(struct rtapp *a)
{
	int cmd = atomic_exchange_explicit(&a->cmd, RTAPP_CMD_NONE, memory_order_acquire);
	uint32_t state = ctrl_state(&a->ctrl), n = 0;
	struct aalr_abi_setpoint *sp = a->sp_buf;

	switch (cmd) {
	case RTAPP_CMD_STOP:
		if (a->cfg->n_zones) {
			memset(&sp[n], 0, sizeof(sp[n]));
			sp[n].kind = AALR_SP_HEAT;
			sp[n].zone_mask = (1u << a->cfg->n_zones) - 1;
			n++;
		}
		if (state == AALR_STATE_ROWING || state == AALR_STATE_HOMING) {
			memset(&sp[n], 0, sizeof(sp[n]));
			sp[n].kind = state == AALR_STATE_ROWING ? AALR_SP_STOP : AALR_SP_HOLD;
			n++;
		}
		break;
	case RTAPP_CMD_HOLD:
		memset(&sp[n], 0, sizeof(sp[n]));
		sp[n++].kind = AALR_SP_HOLD;
		break;
	case RTAPP_CMD_TORQUE_OFF:
		memset(&sp[n], 0, sizeof(sp[n]));
		sp[n].kind = AALR_SP_TORQUE;
		sp[n].arm_mask = (1u << a->cfg->n_arms) - 1;
		n++;
		break;
	default:
		break;
	}
	return n;
}

static void set_heaters(struct rtapp *a, bool *failed)
{
	for (uint32_t z = 0; z < a->cfg->n_zones; z++)
		if (heater_set(a->heater[z], a->out.heater_on[z]) != 0) {
			a->heater_error[z] = true;
			*failed = true;
		}
}

/* Blocking mode: arm @i's Hardware Error Status, then its Bus Watchdog
 * (each alone: see enum rtapp_slot), inside the step. */
static void read_hw_now(struct rtapp *a, uint32_t i)
{
	uint8_t id = a->cfg->servo_id[i], v = 0;
	int ret = dxl_bus_read(a->bus, id, DXL_ADDR_HARDWARE_ERROR_STATUS, 1, &v);

	take_byte(a, RTAPP_SLOT_HW, i, ret, v);
	if (!a->cfg->watchdog_units)
		return;
	ret = dxl_bus_read(a->bus, id, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	take_byte(a, RTAPP_SLOT_WATCHDOG, i, ret, v);
}

/*
 * Torque on for the @n arms in @ids / @arms, whose goals (their present
 * positions) the Sync Write before this one carried: one Sync Write of
 * Torque Enable = 1, no wait (the dxl_bus_torque() path waits on four
 * transactions per servo). Torque Enable is RAM, but it locks the EEPROM
 * area: bring-up wrote every EEPROM item with torque off, and the loop
 * writes none. A Sync Write has no reply, so Torque Enable is read back:
 * in the next slot (split), or now (blocking); ctrl_torque_done() gets
 * the answer at the next cycle either way.
 */
static void torque_on(struct rtapp *a, const uint8_t *ids, const uint32_t *arms, size_t n)
{
	static const uint8_t one[CTRL_MAX_ARMS] = {1, 1, 1, 1};
	uint8_t v[CTRL_MAX_ARMS];
	int res[CTRL_MAX_ARMS];
	int ret = dxl_bus_sync_write(a->bus, DXL_ADDR_TORQUE_ENABLE, 1, ids, one, n);

	if (ret >= 0 && !a->cfg->blocking) {
		for (size_t j = 0; j < n; j++) {
			a->asked[RTAPP_SLOT_TORQUE][arms[j]] = true;
			a->torque_asks[arms[j]] = 0;
		}
		return;
	}
	if (ret >= 0)
		ret = dxl_bus_sync_read(a->bus, DXL_ADDR_TORQUE_ENABLE, 1, ids, n, v, res);
	for (size_t j = 0; j < n; j++)
		take_byte(a, RTAPP_SLOT_TORQUE, arms[j], ret < 0 ? ret : res[j], v[j]);
}

/* Last cycle's torque-on answers to the controller. */
static void torque_answers(struct rtapp *a)
{
	for (uint32_t i = 0; i < a->cfg->n_arms; i++)
		if (a->torque_answered[i]) {
			a->torque_answered[i] = false;
			(void)ctrl_torque_done(&a->ctrl, i, a->torque_result[i], a->torque_goal[i]);
		}
}

/* After a reset of SERVO_COMM: every servo's Bus Watchdog cleared, then
 * armed (a tripped one takes no other value until cleared), as two Sync
 * Writes, and read back in the next slot (blocking mode: at its next
 * periodic read). */
static void rearm_watchdogs(struct rtapp *a)
{
	uint8_t zero[CTRL_MAX_ARMS] = {0}, units[CTRL_MAX_ARMS];
	size_t n = a->cfg->n_arms;

	memset(units, (int)a->cfg->watchdog_units, sizeof(units));
	(void)dxl_bus_sync_write(a->bus, DXL_ADDR_BUS_WATCHDOG, 1, a->cfg->servo_id, zero, n);
	if (dxl_bus_sync_write(a->bus, DXL_ADDR_BUS_WATCHDOG, 1, a->cfg->servo_id, units, n) < 0 ||
	    a->cfg->blocking)
		return;
	for (uint32_t i = 0; i < n; i++)
		a->asked[RTAPP_SLOT_WATCHDOG][i] = true;
}

static void carry_out(struct rtapp *a)
{
	const struct rtapp_config *cfg = a->cfg;
	struct ctrl_outputs *o = &a->out;
	static const uint8_t zero[CTRL_MAX_ARMS] = {0};
	uint8_t ids[CTRL_MAX_ARMS], data[CTRL_MAX_ARMS * 4], on_ids[CTRL_MAX_ARMS];
	uint8_t off_ids[CTRL_MAX_ARMS];
	uint32_t on_arms[CTRL_MAX_ARMS];
	size_t n_goals = 0, n_on = 0, n_off = 0;
	bool heater_failed = false;
	uint32_t torque = 0;

	set_heaters(a, &heater_failed);
	if (heater_failed) {
		/* A heater line we cannot write: every heater off now, not at
		 * the next cycle's HEATER_IO fault. */
		ctrl_outputs_safe(&a->ctrl, CTRL_CLASS_THERMAL, o);
		set_heaters(a, &heater_failed);
	}
	for (uint32_t i = 0; i < cfg->n_arms; i++) {
		uint8_t id = cfg->servo_id[i];

		if (o->arm[i].torque == CTRL_TORQUE_ON) {
			on_ids[n_on] = id;
			on_arms[n_on++] = i;
			a->torque_goal[i] = o->arm[i].goal_raw;
		} else if (o->arm[i].torque == CTRL_TORQUE_OFF) {
			off_ids[n_off++] = id;
		}
		if (o->arm[i].read_hw_error && !cfg->blocking)
			a->asked[RTAPP_SLOT_HW][i] = true; /* a slot to come */
		else if (o->arm[i].read_hw_error)
			read_hw_now(a, i);
		if (o->arm[i].send_goal) {
			ids[n_goals] = id;
			put_le32(data + 4 * n_goals, o->arm[i].goal_raw);
			n_goals++;
		}
		if (a->ctrl.arm[i].torque_on)
			torque |= 1u << i;
	}
	/* Torque off as one Sync Write, no wait: a write per arm waited for
	 * each acknowledgement (up to the reply deadline each: 9-15 ms steps
	 * after a fault with four arms, on a loaded machine consecutive
	 * overruns of their own), and the answer changed nothing (off is
	 * taken at once). */
	if (n_off)
		(void)dxl_bus_sync_write(a->bus, DXL_ADDR_TORQUE_ENABLE, 1, off_ids, zero, n_off);
	if (n_goals)
		(void)dxl_bus_sync_write(a->bus, DXL_ADDR_GOAL_POSITION, 4, ids, data, n_goals);
	if (n_on)
		torque_on(a, on_ids, on_arms, n_on);
	if (o->rearm_watchdogs && cfg->watchdog_units)
		rearm_watchdogs(a);
	if (!cfg->blocking)
		start_slot(a);
	atomic_store_explicit(&a->torque_arms, torque, memory_order_relaxed);
}

static void publish(struct rtapp *a)
{
	struct ctrl_outputs *o = &a->out;

	a->event_drops += o->events_dropped;
	if (o->n_events) {
		int n = aalr_ring_push_n(&a->events, o->events, o->n_events, sizeof(o->events[0]));

		a->event_drops += n > 0 ? o->n_events - (uint32_t)n : o->n_events;
	}
	if (aalr_ring_push(&a->telemetry, &o->telemetry, sizeof(o->telemetry)) != 0)
		a->telemetry_drops++;
	ctrl_status(&a->ctrl, &a->st_buf);
	/* This cycle's drops too, so cycles and drops in one block agree. */
	a->st_buf.telemetry_drops = a->telemetry_drops;
	a->st_buf.event_drops = a->event_drops;
	a->st_buf.degraded = atomic_load_explicit(&a->degraded, memory_order_relaxed);
	aalr_status_write(&a->status, &a->st_buf);
}

void rtapp_cycle_at(struct rtapp *a, int64_t now_ns, int64_t wake_ns, bool overrun)
{
	uint32_t n_sp;
	int popped;

	collect(a);
	gather(a, now_ns, wake_ns, overrun);
	(void)ctrl_feedback(&a->ctrl, &a->in);
	torque_answers(a);
	n_sp = own_setpoints(a);
	popped = aalr_ring_pop_n(&a->setpoints, a->sp_buf + n_sp, CTRL_MAX_SETPOINTS - n_sp,
				 sizeof(a->sp_buf[0]));
	if (popped > 0)
		n_sp += (uint32_t)popped;
	for (uint32_t k = 0; k < n_sp; k++)
		(void)ctrl_setpoint(&a->ctrl, &a->sp_buf[k]);
	ctrl_step(&a->ctrl, &a->out);
	carry_out(a);
	publish(a);
	a->cycles++;
	atomic_store_explicit(&a->state, ctrl_state(&a->ctrl), memory_order_relaxed);
	atomic_store_explicit(&a->cycles_done, a->cycles, memory_order_release);
	{
		int64_t end = mono_ns();

		a->last_step_ns = end > wake_ns ? (uint32_t)(end - wake_ns) : 0;
	}
}

void rtapp_cycle(void *ctx, const struct aalr_rt_cycle *cy)
{
	struct rtapp *a = ctx;
	/* A release skipped since the last cycle: the last one overran. */
	bool overrun = a->cycles && cy->index > a->last_index + 1;

	a->last_index = cy->index;
	rtapp_cycle_at(a, cy->release_ns, cy->wake_ns, overrun);
}

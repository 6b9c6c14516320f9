/* SPDX-License-Identifier: MIT */
/*
 * The protocol side of the XW540-T140 emulator: control table memory, the
 * access rules, every instruction, status packets, fault injection.
 * The motion model is in dxl_emu_motion.c.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dxl_proto.h"
#include "dxl_emu.h"
#include "dxl_emu_servo.h"

#define OUT_BYTES 16384u
#define MAX_REPLIES 128u

struct dxl_emu {
	struct emu_servo servo[DXL_EMU_MAX_SERVOS];
	size_t n;
	struct dxl_parser parser;
	uint8_t out[OUT_BYTES];
	size_t out_len;
	struct dxl_emu_reply reply[MAX_REPLIES];
	size_t nreply;
	int64_t delay_ns;        /* accumulated return delay within one instruction */
	struct dxl_emu_faults faults;
	uint64_t packets_in, replies_out;
	uint32_t line_baud;      /* 0: every servo hears every packet */
};

/* Whether @s can make sense of what is on the line. */
static bool hears(const struct dxl_emu *e, const struct emu_servo *s)
{
	return !e->line_baud || dxl_baud_rate(s->mem[DXL_ADDR_BAUD_RATE]) == e->line_baud;
}

/* ---- control table memory ---- */

static void factory_defaults(struct emu_servo *s, bool keep_id, bool keep_baud)
{
	uint8_t id = s->mem[DXL_ADDR_ID], baud = s->mem[DXL_ADDR_BAUD_RATE];
	size_t n;
	const struct dxl_item *t = dxl_table(&n);

	memset(s->mem, 0, sizeof(s->mem));
	for (size_t i = 0; i < n; i++)
		dxl_item_encode(&t[i], t[i].init, s->mem + t[i].addr);
	s->mem[DXL_ADDR_FIRMWARE_VERSION] = 46;
	dxl_emu__set(s, DXL_ADDR_PRESENT_INPUT_VOLTAGE, 120); /* 12.0 V */
	s->mem[DXL_ADDR_PRESENT_TEMPERATURE] = 30;           /* deg C */
	if (keep_id)
		s->mem[DXL_ADDR_ID] = id;
	if (keep_baud)
		s->mem[DXL_ADDR_BAUD_RATE] = baud;
}

/* RAM (DXL_EEPROM_END and up) back to its defaults, as after power-up or
 * reboot. The shaft stays where it is: the encoder reads it again (within
 * one turn, as the absolute encoder does after a power-up). */
static void ram_defaults(struct emu_servo *s)
{
	uint8_t eeprom[DXL_EEPROM_END];
	double turn = fmod(s->dyn.pos_deg, 360.0);

	memcpy(eeprom, s->mem, sizeof(eeprom));
	factory_defaults(s, false, false);
	memcpy(s->mem, eeprom, sizeof(eeprom));
	dxl_emu__set(s, DXL_ADDR_PRESENT_POSITION,
		     (int32_t)lround((turn < 0 ? turn + 360.0 : turn) * 4096.0 / 360.0));
	dxl_emu__motion_reset(s);
}

int dxl_emu_new(struct dxl_emu **out, const uint8_t *ids, size_t n)
{
	struct dxl_emu *e;

	if (!out || !ids || n == 0 || n > DXL_EMU_MAX_SERVOS)
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		if (ids[i] > DXL_MAX_ID)
			return -EINVAL;
		for (size_t j = 0; j < i; j++)
			if (ids[j] == ids[i])
				return -EINVAL;
	}
	e = calloc(1, sizeof(*e));
	if (!e)
		return -ENOMEM;
	for (size_t i = 0; i < n; i++) {
		factory_defaults(&e->servo[i], false, false);
		e->servo[i].mem[DXL_ADDR_ID] = ids[i];
		dxl_emu__motion_reset(&e->servo[i]);
	}
	e->n = n;
	dxl_parser_reset(&e->parser);
	*out = e;
	return 0;
}

void dxl_emu_free(struct dxl_emu *e)
{
	free(e);
}

static struct emu_servo *by_id(struct dxl_emu *e, uint8_t id)
{
	for (size_t i = 0; i < e->n; i++)
		if (e->servo[i].mem[DXL_ADDR_ID] == id)
			return &e->servo[i];
	return NULL;
}

/* The servo @id, if it hears the line. */
static struct emu_servo *listener(struct dxl_emu *e, uint8_t id)
{
	struct emu_servo *s = by_id(e, id);

	return s && hears(e, s) ? s : NULL;
}

/* ---- replies ---- */

static void queue(struct dxl_emu *e, const uint8_t *frame, size_t len, int64_t delay)
{
	uint32_t piece = e->faults.split_reply_bytes ? e->faults.split_reply_bytes : (uint32_t)len;

	for (size_t off = 0; off < len && e->nreply < MAX_REPLIES; off += piece) {
		size_t k = len - off < piece ? len - off : piece;

		e->reply[e->nreply++] = (struct dxl_emu_reply){frame + off, k, delay};
	}
}

/* A status packet from @s with @err and @data, subject to the faults. */
static void reply(struct dxl_emu *e, struct emu_servo *s, uint8_t err, const uint8_t *data,
		  size_t len)
{
	uint8_t params[1 + DXL_EMU_TABLE_BYTES];
	int n;

	e->replies_out++;
	e->delay_ns += (int64_t)s->mem[DXL_ADDR_RETURN_DELAY_TIME] * 2000 +
		       (int64_t)e->faults.extra_delay_us * 1000;
	if (e->faults.drop_every && e->replies_out % e->faults.drop_every == 0)
		return;
	params[0] = err | (s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] ? DXL_ERR_ALERT : 0);
	if (len)
		memcpy(params + 1, data, len);
	n = dxl_build(e->out + e->out_len, OUT_BYTES - e->out_len, s->mem[DXL_ADDR_ID],
		      DXL_INST_STATUS, params, len + 1);
	if (n < 0)
		return;
	if (e->faults.corrupt_crc_every && e->replies_out % e->faults.corrupt_crc_every == 0)
		e->out[e->out_len + (size_t)n - 1] ^= 0x01;
	queue(e, e->out + e->out_len, (size_t)n, e->delay_ns);
	e->out_len += (size_t)n;
}

const struct dxl_emu_reply *dxl_emu_reply(const struct dxl_emu *e, size_t i)
{
	return i < e->nreply ? &e->reply[i] : NULL;
}

size_t dxl_emu_replies(const struct dxl_emu *e)
{
	return e->nreply;
}

void dxl_emu_clear_replies(struct dxl_emu *e)
{
	e->nreply = 0;
	e->out_len = 0;
}

/* ---- access rules ---- */

/* Every byte of [addr, addr+len) inside a defined item: 0 or Access Error. */
static uint8_t check_read(uint16_t addr, uint16_t len)
{
	size_t n;
	const struct dxl_item *t = dxl_table(&n);

	/* Found by fuzz_dxl_emu: a 0-byte read at 30464 passed the byte loop. */
	if (len == 0)
		return DXL_ERR_DATA_LENGTH;
	if ((uint32_t)addr + len > DXL_EMU_TABLE_BYTES)
		return DXL_ERR_ACCESS;
	for (uint32_t a = addr; a < (uint32_t)addr + len; a++) {
		bool inside = false;

		for (size_t i = 0; i < n && !inside; i++)
			inside = a >= t[i].addr && a < (uint32_t)t[i].addr + t[i].size;
		if (!inside)
			return DXL_ERR_ACCESS;
	}
	return 0;
}

/* Limits that depend on other items (Data Limit Error). */
static bool within_limits(const struct emu_servo *s, const struct dxl_item *it, int32_t v)
{
	int32_t vel_lim = dxl_emu__get(s, DXL_ADDR_VELOCITY_LIMIT);
	int32_t cur_lim = dxl_emu__get(s, DXL_ADDR_CURRENT_LIMIT);
	int32_t pwm_lim = dxl_emu__get(s, DXL_ADDR_PWM_LIMIT);

	switch (it->addr) {
	case DXL_ADDR_GOAL_POSITION: /* within the position limits in position mode */
		return s->mem[DXL_ADDR_OPERATING_MODE] != 3 ||
		       (v >= dxl_emu__get(s, DXL_ADDR_MIN_POSITION_LIMIT) &&
			v <= dxl_emu__get(s, DXL_ADDR_MAX_POSITION_LIMIT));
	case DXL_ADDR_GOAL_VELOCITY:
		return v >= -vel_lim && v <= vel_lim;
	case DXL_ADDR_GOAL_CURRENT:
		return v >= -cur_lim && v <= cur_lim;
	case DXL_ADDR_GOAL_PWM:
		return v >= -pwm_lim && v <= pwm_lim;
	default:
		return true;
	}
}

static bool shut_down(const struct emu_servo *s)
{
	return (s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] & s->mem[DXL_ADDR_SHUTDOWN]) != 0;
}

static bool watchdog_tripped(const struct emu_servo *s)
{
	return dxl_emu__get(s, DXL_ADDR_BUS_WATCHDOG) < 0;
}

static bool is_goal(uint16_t addr)
{
	return addr == DXL_ADDR_GOAL_PWM || addr == DXL_ADDR_GOAL_CURRENT ||
	       addr == DXL_ADDR_GOAL_VELOCITY || addr == DXL_ADDR_GOAL_POSITION;
}

/* What the servo's state forbids, whatever the value's range: torque on
 * during a shutdown (only REBOOT clears one), goals while the Bus Watchdog
 * has tripped, and a watchdog value other than 0 (the clear) while it has,
 * or -1 (the trip is the servo's to report, not the host's to write). */
static uint8_t refused_by_state(const struct emu_servo *s, uint16_t addr, int32_t v)
{
	if (addr == DXL_ADDR_TORQUE_ENABLE && v && shut_down(s))
		return DXL_ERR_RESULT_FAIL;
	if (is_goal(addr) && watchdog_tripped(s))
		return DXL_ERR_DATA_RANGE;
	if (addr == DXL_ADDR_BUS_WATCHDOG && (v < 0 || (v && watchdog_tripped(s))))
		return DXL_ERR_DATA_RANGE;
	return 0;
}

/* A write of @data to [addr, addr+len) as the servo would judge it:
 * whole items only, writable, EEPROM unlocked, in range, within limits. */
static uint8_t check_write(const struct emu_servo *s, uint16_t addr, const uint8_t *data,
			   uint16_t len)
{
	uint32_t a = addr, end = (uint32_t)addr + len;

	/* A fuzzer find too: an empty sync write at 40192 passed the loop. */
	if (len == 0)
		return DXL_ERR_DATA_LENGTH;
	if (end > DXL_EMU_TABLE_BYTES)
		return DXL_ERR_ACCESS;
	while (a < end) {
		const struct dxl_item *it = dxl_table_at((uint16_t)a);
		int32_t v;

		/* Undefined address: Access Error; inside an item: Data Length. */
		if (!it)
			return check_read((uint16_t)a, 1) ? DXL_ERR_ACCESS : DXL_ERR_DATA_LENGTH;
		if (it->access != DXL_ACCESS_RW)
			return DXL_ERR_ACCESS;
		if (a + it->size > end)
			return DXL_ERR_DATA_LENGTH;
		if (it->addr < DXL_EEPROM_END && s->mem[DXL_ADDR_TORQUE_ENABLE])
			return DXL_ERR_ACCESS;
		v = dxl_item_decode(it, data + (a - addr));
		if (it->has_range && (v < it->min || v > it->max))
			return DXL_ERR_DATA_RANGE;
		if (refused_by_state(s, it->addr, v))
			return refused_by_state(s, it->addr, v);
		if (!within_limits(s, it, v))
			return DXL_ERR_DATA_LIMIT;
		a += it->size;
	}
	return 0;
}

static void apply_write(struct emu_servo *s, uint16_t addr, const uint8_t *data, uint16_t len)
{
	bool goal = addr <= DXL_ADDR_GOAL_POSITION && addr + len > DXL_ADDR_GOAL_POSITION;
	bool mode = addr <= DXL_ADDR_OPERATING_MODE && addr + len > DXL_ADDR_OPERATING_MODE &&
		    data[DXL_ADDR_OPERATING_MODE - addr] != s->mem[DXL_ADDR_OPERATING_MODE];

	memcpy(s->mem + addr, data, len);
	if (mode) {
		/* A new operating mode clears the profile and goal PWM/current. */
		dxl_emu__set(s, DXL_ADDR_PROFILE_ACCELERATION, 0);
		dxl_emu__set(s, DXL_ADDR_PROFILE_VELOCITY, 0);
		dxl_emu__set(s, DXL_ADDR_GOAL_PWM, dxl_emu__get(s, DXL_ADDR_PWM_LIMIT));
		dxl_emu__set(s, DXL_ADDR_GOAL_CURRENT, dxl_emu__get(s, DXL_ADDR_CURRENT_LIMIT));
	}
	/* Drive Mode .. Goal Position: what the motion depends on. */
	if (addr + len > DXL_ADDR_DRIVE_MODE &&
	    addr < DXL_ADDR_GOAL_POSITION + DXL_SIZE_GOAL_POSITION)
		dxl_emu__motion_apply(s, goal);
}

/* ---- instructions ---- */

static bool may_reply(const struct emu_servo *s, uint8_t inst, uint8_t id)
{
	uint8_t srl = s->mem[DXL_ADDR_STATUS_RETURN_LEVEL];
	bool read = inst == DXL_INST_READ || inst == DXL_INST_SYNC_READ ||
		    inst == DXL_INST_BULK_READ || inst == DXL_INST_FAST_SYNC_READ ||
		    inst == DXL_INST_FAST_BULK_READ;

	if (inst == DXL_INST_PING)
		return true;
	if (id == DXL_BROADCAST_ID && !read)
		return false;
	return read ? srl >= 1 : srl >= 2;
}

static void do_read(struct dxl_emu *e, struct emu_servo *s, uint8_t id, uint16_t addr,
		    uint16_t len, uint8_t inst)
{
	uint8_t err = check_read(addr, len);

	if (!may_reply(s, inst, id))
		return;
	reply(e, s, err, err ? NULL : s->mem + addr, err ? 0 : len);
}

static void do_write(struct dxl_emu *e, struct emu_servo *s, uint8_t id, uint8_t inst,
		     const uint8_t *p, size_t n)
{
	uint16_t addr, len;
	uint8_t err;
	uint8_t old_id = s->mem[DXL_ADDR_ID];
	/* Judged under the rules in force when it arrived (a write of Status
	 * Return Level is still acknowledged at the old level). */
	bool answer = may_reply(s, inst, id);

	if (n < 3) {
		if (may_reply(s, inst, id))
			reply(e, s, DXL_ERR_DATA_LENGTH, NULL, 0);
		return;
	}
	addr = dxl_get_u16(p);
	len = (uint16_t)(n - 2);
	err = (uint32_t)addr + len > DXL_EMU_TABLE_BYTES ? DXL_ERR_ACCESS
							 : check_write(s, addr, p + 2, len);
	if (!err && inst == DXL_INST_REG_WRITE) {
		memcpy(s->pending, p + 2, len);
		s->pend_addr = addr;
		s->pend_len = len;
		s->mem[DXL_ADDR_REGISTERED_INSTRUCTION] = 1;
	} else if (!err) {
		/* Reply from the old ID first; a new ID takes effect after. */
		s->mem[DXL_ADDR_ID] = old_id;
		apply_write(s, addr, p + 2, len);
	}
	if (answer) {
		uint8_t new_id = s->mem[DXL_ADDR_ID];

		s->mem[DXL_ADDR_ID] = old_id;
		reply(e, s, err, NULL, 0);
		s->mem[DXL_ADDR_ID] = new_id;
	}
}

static void do_action(struct dxl_emu *e, struct emu_servo *s, uint8_t id)
{
	uint8_t err = 0;

	if (!s->mem[DXL_ADDR_REGISTERED_INSTRUCTION])
		err = DXL_ERR_INSTRUCTION;
	else
		apply_write(s, s->pend_addr, s->pending, s->pend_len);
	s->mem[DXL_ADDR_REGISTERED_INSTRUCTION] = 0;
	if (may_reply(s, DXL_INST_ACTION, id))
		reply(e, s, err, NULL, 0);
}

static void do_other(struct dxl_emu *e, struct emu_servo *s, uint8_t id, uint8_t inst,
		     const uint8_t *p, size_t n)
{
	static const uint8_t clear_key[5] = {0x01, 0x44, 0x58, 0x4C, 0x22};
	uint8_t err = 0;

	switch (inst) {
	case DXL_INST_PING: {
		/* Model Number, little-endian, and Firmware Version. */
		uint8_t d[3] = {s->mem[DXL_ADDR_MODEL_NUMBER], s->mem[DXL_ADDR_MODEL_NUMBER + 1],
				s->mem[DXL_ADDR_FIRMWARE_VERSION]};

		reply(e, s, 0, d, 3);
		return;
	}
	case DXL_INST_REBOOT:
		if (may_reply(s, inst, id))
			reply(e, s, 0, NULL, 0);
		ram_defaults(s);
		return;
	case DXL_INST_CLEAR:
		if (n != 5 || memcmp(p, clear_key, 5) != 0)
			err = DXL_ERR_DATA_RANGE;
		else if (dxl_emu__motion_moving(s))
			err = DXL_ERR_RESULT_FAIL;
		else
			dxl_emu__motion_clear_turns(s);
		break;
	case DXL_INST_FACTORY_RESET:
		if (n != 1 || (p[0] != 0xFF && p[0] != 0x01 && p[0] != 0x02))
			err = DXL_ERR_DATA_RANGE;
		else if (s->mem[DXL_ADDR_TORQUE_ENABLE])
			err = DXL_ERR_ACCESS;
		break;
	default:
		err = DXL_ERR_INSTRUCTION;
	}
	if (may_reply(s, inst, id))
		reply(e, s, err, NULL, 0);
	if (inst == DXL_INST_FACTORY_RESET && !err) {
		factory_defaults(s, p[0] != 0xFF, p[0] == 0x02);
		dxl_emu__motion_reset(s);
	}
}

/* Sync/bulk read and write, and their fast replies. */
static void do_group(struct dxl_emu *e, uint8_t inst, const uint8_t *p, size_t n)
{
	bool fast = inst == DXL_INST_FAST_SYNC_READ || inst == DXL_INST_FAST_BULK_READ;
	bool sync = inst == DXL_INST_SYNC_READ || inst == DXL_INST_SYNC_WRITE ||
		    inst == DXL_INST_FAST_SYNC_READ;
	uint8_t block[DXL_MAX_PARAMS];
	size_t crc_at[DXL_EMU_MAX_SERVOS], blocks = 0;
	bool in_frame[DXL_EMU_MAX_SERVOS] = {false};
	size_t w = 0, step, first = sync ? 4 : 0;
	uint16_t addr = 0, len = 0;
	int64_t delay = 0;

	if (sync) {
		if (n < 4)
			return;
		addr = dxl_get_u16(p);
		len = dxl_get_u16(p + 2);
	}
	for (size_t off = first; off < n; off += step) {
		const uint8_t *q = p + off;
		struct emu_servo *s = listener(e, q[0]);

		if (inst == DXL_INST_SYNC_WRITE) {
			step = 1u + len;
		} else if (sync) {
			step = 1;
		} else {
			if (off + 5 > n)
				return;
			addr = dxl_get_u16(q + 1);
			len = dxl_get_u16(q + 3);
			step = inst == DXL_INST_BULK_WRITE ? 5u + len : 5u;
		}
		if (off + step > n || !s)
			continue;
		if (inst == DXL_INST_SYNC_WRITE || inst == DXL_INST_BULK_WRITE) {
			const uint8_t *d = q + (sync ? 1 : 5);

			if (!check_write(s, addr, d, len))
				apply_write(s, addr, d, len);
		} else if (!fast) {
			do_read(e, s, DXL_BROADCAST_ID, addr, len, inst);
		} else if (check_read(addr, len) == 0 && w + 4 + len <= sizeof(block) &&
			   !in_frame[s - e->servo]) {
			/* (One block per servo: the fuzzer listed an ID nine times.) */
			in_frame[s - e->servo] = true;
			/* Fast reply block: err, id, data, crc (filled below). */
			block[w++] = s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] ? DXL_ERR_ALERT : 0;
			block[w++] = s->mem[DXL_ADDR_ID];
			memcpy(block + w, s->mem + addr, len);
			w += len;
			crc_at[blocks++] = w;
			w += 2;
			delay += (int64_t)s->mem[DXL_ADDR_RETURN_DELAY_TIME] * 2000;
		}
	}
	if (fast && w >= 4) {
		/* One frame from 0xFE; the last block's CRC is the frame's. Each
		 * inner CRC is the running CRC of the frame so far. */
		uint8_t *f = e->out + e->out_len;
		size_t flen = 7 + 1 + (w - 2) + 2;
		uint16_t crc;

		if (e->out_len + flen > OUT_BYTES)
			return;
		f[0] = 0xFF;
		f[1] = 0xFF;
		f[2] = 0xFD;
		f[3] = 0x00;
		f[4] = DXL_BROADCAST_ID;
		dxl_put_u16(f + 5, (uint16_t)(flen - 7));
		f[7] = DXL_INST_STATUS;
		memcpy(f + 8, block, w - 2);
		for (size_t k = 0; k + 1 < blocks; k++)
			dxl_put_u16(f + 8 + crc_at[k], dxl_crc16(0, f, 8 + crc_at[k]));
		crc = dxl_crc16(0, f, flen - 2);
		dxl_put_u16(f + flen - 2, crc);
		e->replies_out++;
		e->delay_ns += delay;
		queue(e, f, flen, e->delay_ns);
		e->out_len += flen;
	}
}

static void execute(struct dxl_emu *e, const struct dxl_frame *f)
{
	bool group = f->inst == DXL_INST_SYNC_READ || f->inst == DXL_INST_SYNC_WRITE ||
		     f->inst == DXL_INST_FAST_SYNC_READ || f->inst == DXL_INST_BULK_READ ||
		     f->inst == DXL_INST_BULK_WRITE || f->inst == DXL_INST_FAST_BULK_READ;

	if (f->inst == DXL_INST_STATUS)
		return; /* another device's reply, or our own echo */
	e->packets_in++;
	if (e->faults.silent_after && e->packets_in > e->faults.silent_after)
		return;
	e->delay_ns = 0;
	for (size_t i = 0; i < e->n; i++)
		if (hears(e, &e->servo[i]))
			e->servo[i].quiet_ms = 0;
	if (group) {
		if (f->id == DXL_BROADCAST_ID)
			do_group(e, f->inst, f->params, f->nparams);
		return;
	}
	for (size_t i = 0; i < e->n; i++) {
		struct emu_servo *s = &e->servo[i];

		if ((f->id != DXL_BROADCAST_ID && f->id != s->mem[DXL_ADDR_ID]) || !hears(e, s))
			continue;
		switch (f->inst) {
		case DXL_INST_READ:
			if (f->nparams == 4)
				do_read(e, s, f->id, dxl_get_u16(f->params),
					dxl_get_u16(f->params + 2), f->inst);
			else if (may_reply(s, f->inst, f->id))
				reply(e, s, DXL_ERR_DATA_LENGTH, NULL, 0);
			break;
		case DXL_INST_WRITE:
		case DXL_INST_REG_WRITE:
			do_write(e, s, f->id, f->inst, f->params, f->nparams);
			break;
		case DXL_INST_ACTION:
			do_action(e, s, f->id);
			break;
		default:
			do_other(e, s, f->id, f->inst, f->params, f->nparams);
		}
		if (f->id != DXL_BROADCAST_ID)
			break;
	}
}

int dxl_emu_receive(struct dxl_emu *e, const uint8_t *in, size_t n)
{
	size_t before = e->nreply;

	for (;;) {
		struct dxl_frame f;
		bool got;
		size_t used = dxl_parser_feed(&e->parser, in, n, &f, &got);

		in += used;
		n -= used;
		if (got)
			execute(e, &f);
		if (!got && n == 0)
			break;
	}
	return (int)(e->nreply - before);
}

void dxl_emu_set_faults(struct dxl_emu *e, const struct dxl_emu_faults *f)
{
	e->faults = *f;
}

int dxl_emu_raise_hw_error(struct dxl_emu *e, uint8_t id, uint8_t bits)
{
	struct emu_servo *s = by_id(e, id);

	if (!s)
		return -ENOENT;
	s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] |= bits;
	if (s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] & s->mem[DXL_ADDR_SHUTDOWN])
		s->mem[DXL_ADDR_TORQUE_ENABLE] = 0; /* shutdown: torque off until reboot */
	return 0;
}

int dxl_emu_place(struct dxl_emu *e, uint8_t id, double pos_deg)
{
	struct emu_servo *s = by_id(e, id);

	if (!s)
		return -ENOENT;
	if (!(pos_deg >= 0 && pos_deg < 360))
		return -EINVAL;
	if (s->mem[DXL_ADDR_TORQUE_ENABLE])
		return -EBUSY;
	dxl_emu__set(s, DXL_ADDR_PRESENT_POSITION, (int32_t)lround(pos_deg * 4096.0 / 360.0));
	dxl_emu__motion_reset(s);
	dxl_emu__motion_step(s, 0);
	return 0;
}

int dxl_emu_set_load(struct dxl_emu *e, uint8_t id, double torque_nm)
{
	struct emu_servo *s = by_id(e, id);

	if (!s)
		return -ENOENT;
	s->load_nm = torque_nm;
	return 0;
}

static int raw_access(const struct dxl_emu *e, uint8_t id, uint16_t addr, uint8_t size)
{
	if (!by_id((struct dxl_emu *)e, id))
		return -ENOENT;
	if ((size != 1 && size != 2 && size != 4) || (uint32_t)addr + size > DXL_EMU_TABLE_BYTES)
		return -EINVAL;
	return 0;
}

int dxl_emu_peek(const struct dxl_emu *e, uint8_t id, uint16_t addr, uint8_t size,
		 int32_t *value)
{
	const struct emu_servo *s = by_id((struct dxl_emu *)e, id);
	int ret = raw_access(e, id, addr, size);

	if (ret < 0)
		return ret;
	*value = size == 1 ? s->mem[addr] : size == 2 ? dxl_get_u16(s->mem + addr)
						       : (int32_t)dxl_get_u32(s->mem + addr);
	return 0;
}

int dxl_emu_poke(struct dxl_emu *e, uint8_t id, uint16_t addr, uint8_t size, int32_t value)
{
	struct emu_servo *s = by_id(e, id);
	int ret = raw_access(e, id, addr, size);

	if (ret < 0)
		return ret;
	if (size == 1)
		s->mem[addr] = (uint8_t)value;
	else if (size == 2)
		dxl_put_u16(s->mem + addr, (uint16_t)value);
	else
		dxl_put_u32(s->mem + addr, (uint32_t)value);
	return 0;
}

uint32_t dxl_emu_baud(const struct dxl_emu *e)
{
	return dxl_baud_rate(e->servo[0].mem[DXL_ADDR_BAUD_RATE]);
}

void dxl_emu_set_line_baud(struct dxl_emu *e, uint32_t baud)
{
	e->line_baud = baud;
}

/* The Bus Watchdog: armed (1..127, 20 ms units) with torque on, a servo
 * that has heard no packet for that long trips it to -1 and stops where it
 * is; goal writes are refused until the host writes 0. */
static void watchdog_step(struct emu_servo *s, double dt_s)
{
	int32_t wd = dxl_emu__get(s, DXL_ADDR_BUS_WATCHDOG);

	s->quiet_ms += dt_s * 1000.0;
	if (!(wd > 0 && s->mem[DXL_ADDR_TORQUE_ENABLE] && s->quiet_ms >= wd * 20.0))
		return;
	dxl_emu__set(s, DXL_ADDR_BUS_WATCHDOG, -1);
	dxl_emu__set(s, DXL_ADDR_GOAL_VELOCITY, 0);
	dxl_emu__set(s, DXL_ADDR_GOAL_POSITION,
		     dxl_emu__get(s, DXL_ADDR_PRESENT_POSITION));
	dxl_emu__motion_stop(s);
}

void dxl_emu_step(struct dxl_emu *e, double dt_s)
{
	for (size_t i = 0; i < e->n; i++) {
		watchdog_step(&e->servo[i], dt_s);
		dxl_emu__motion_step(&e->servo[i], dt_s);
	}
}

int dxl_emu_motion(const struct dxl_emu *e, uint8_t id, double *pos_rad, double *vel_rad_s)
{
	const struct emu_servo *s = by_id((struct dxl_emu *)e, id);

	if (!s)
		return -ENOENT;
	*pos_rad = s->dyn.pos_deg * (3.14159265358979323846 / 180.0);
	*vel_rad_s = s->dyn.vel_dps * (3.14159265358979323846 / 180.0);
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * dxl_emu: one or more XW540-T140 servos as the bus sees them.
 *
 * Bytes from the bus go in (dxl_emu_receive), status packets come out with
 * the time each one is due (Return Delay Time honoured); the caller (the
 * pty server aalr-dxl-sim, or a test) moves them. Each servo has the full
 * control table with its access rules (EEPROM locked while torque is on,
 * ranges and limits, Status Return Level, ID and baud changes after the
 * reply) and a motion model: position control with velocity- or time-based
 * profiles, velocity and current limits, present current from a load
 * torque input. Faults can be injected. It is a library, so the plant
 * simulator can drive the motion and read it back.
 *
 * Not thread-safe: one owner calls everything. Allocates in dxl_emu_new()
 * only.
 */
#ifndef DXL_EMU_H
#define DXL_EMU_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dxl_proto.h"

#define DXL_EMU_MAX_SERVOS 8u
#define DXL_EMU_TABLE_BYTES DXL_TABLE_END

struct dxl_emu;

/* Fault injection, per emulator (0 = off). Counters run over replies. */
struct dxl_emu_faults {
	uint32_t drop_every;         /* drop every Nth reply */
	uint32_t corrupt_crc_every;  /* flip a CRC bit in every Nth reply */
	uint32_t extra_delay_us;     /* added to every reply's delay */
	uint32_t silent_after;       /* stop answering after N packets received */
	uint32_t split_reply_bytes;  /* deliver replies in pieces of this size */
};

/* One reply on its way: @len bytes at @data, due @delay_ns after the
 * instruction that caused it ended (the sum of the return delays so far). */
struct dxl_emu_reply {
	const uint8_t *data;
	size_t len;
	int64_t delay_ns;
};

/* New emulator with servos @ids (1..DXL_EMU_MAX_SERVOS of them, factory
 * settings apart from the ID). 0, -EINVAL or -ENOMEM. */
int dxl_emu_new(struct dxl_emu **out, const uint8_t *ids, size_t n);
void dxl_emu_free(struct dxl_emu *e);

/*
 * Take bytes from the bus. Complete instruction packets are executed; the
 * replies they cause are queued. Returns the number of replies queued by
 * this call (read them with dxl_emu_reply()).
 */
int dxl_emu_receive(struct dxl_emu *e, const uint8_t *in, size_t n);

/* Reply @i (0-based) of those queued since the last dxl_emu_clear_replies(),
 * or NULL. Replies split by the fault switch come as several entries. */
const struct dxl_emu_reply *dxl_emu_reply(const struct dxl_emu *e, size_t i);
size_t dxl_emu_replies(const struct dxl_emu *e);
void dxl_emu_clear_replies(struct dxl_emu *e);

/* Advance the motion of every servo by @dt_s seconds. */
void dxl_emu_step(struct dxl_emu *e, double dt_s);

void dxl_emu_set_faults(struct dxl_emu *e, const struct dxl_emu_faults *f);

/* Raise Hardware Error Status bits on servo @id (0x01 voltage, 0x04
 * overheating, 0x08 encoder, 0x10 shock, 0x20 overload): the Alert bit
 * shows in its status packets and, for bits in Shutdown, torque goes off.
 * Only a reboot clears them. 0 or -ENOENT. */
int dxl_emu_raise_hw_error(struct dxl_emu *e, uint8_t id, uint8_t bits);

/* Place servo @id's shaft at @pos_deg (0..360, 180 = 2048 pulses) by hand,
 * at rest: the plant's starting pose (a new emulator's shafts are at 0).
 * Torque must be off. 0, -ENOENT, -EINVAL (out of range, NaN) or -EBUSY
 * (torque on). A reboot keeps the shaft where it is, as the encoder does. */
int dxl_emu_place(struct dxl_emu *e, uint8_t id, double pos_deg);

/* The load torque on servo @id's output, N m (gives Present Current). */
int dxl_emu_set_load(struct dxl_emu *e, uint8_t id, double torque_nm);

/* Raw control-table access for tests and the plant: bypasses the rules. */
int dxl_emu_peek(const struct dxl_emu *e, uint8_t id, uint16_t addr, uint8_t size,
		 int32_t *value);
int dxl_emu_poke(struct dxl_emu *e, uint8_t id, uint16_t addr, uint8_t size, int32_t value);

/* The rate the line runs at now: servos set to another Baud Rate hear
 * only garbage and ignore the packets (0, the default: everyone hears). */
void dxl_emu_set_line_baud(struct dxl_emu *e, uint32_t baud);

/* The bus rate the servos listen at now (Baud Rate item of the first). */
uint32_t dxl_emu_baud(const struct dxl_emu *e);

/* Motion state of servo @id, SI: position rad, velocity rad/s. */
int dxl_emu_motion(const struct dxl_emu *e, uint8_t id, double *pos_rad, double *vel_rad_s);

#endif /* DXL_EMU_H */

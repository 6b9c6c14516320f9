/* SPDX-License-Identifier: MIT */
/* One emulated servo's state and its register access: for models/dxl_emu's own
 * files only (the firmware, dxl_emu.c, and the motion, dxl_emu_motion.c). */
#ifndef DXL_EMU_SERVO_H
#define DXL_EMU_SERVO_H

#include <stdbool.h>
#include <stdint.h>

#include "dxl_emu.h"
#include "dxl_proto.h"
#include "xw540.h"

struct emu_servo {
	uint8_t mem[DXL_EMU_TABLE_BYTES]; /* the control table, little-endian */
	uint8_t pending[DXL_EMU_TABLE_BYTES]; /* a REG WRITE waiting for ACTION */
	uint16_t pend_addr, pend_len;
	/* motion: models/xw540's dynamics in the position modes, kinematic in
	 * velocity mode; its pos_deg/vel_dps are the shaft either way */
	struct xw540 dyn;
	double tick_ms;
	double load_nm;
	double temp_c;        /* winding temperature, first order */
	double quiet_ms;      /* since the last packet it heard (the Bus Watchdog) */
};

/* A register of the servo's control table by its address (DXL_ADDR_*), as
 * the item's raw value, sign-extended; the firmware and the motion share
 * them, so they live here rather than in either file. */
static inline int32_t dxl_emu__get(const struct emu_servo *s, uint16_t addr)
{
	return dxl_item_decode(dxl_table_at(addr), s->mem + addr);
}

static inline void dxl_emu__set(struct emu_servo *s, uint16_t addr, int32_t v)
{
	dxl_item_encode(dxl_table_at(addr), v, s->mem + addr);
}

/* dxl_emu_motion.c */
void dxl_emu__motion_reset(struct emu_servo *s);
void dxl_emu__motion_apply(struct emu_servo *s, bool goal);
void dxl_emu__motion_step(struct emu_servo *s, double dt_s);
/* Stop where it is (the Bus Watchdog tripped). */
void dxl_emu__motion_stop(struct emu_servo *s);
bool dxl_emu__motion_moving(const struct emu_servo *s);
void dxl_emu__motion_clear_turns(struct emu_servo *s);

#endif /* DXL_EMU_SERVO_H */

/* SPDX-License-Identifier: MIT */
/* For models/dxl_emu's own files only. */
#ifndef DXL_EMU_INTERNAL_H
#define DXL_EMU_INTERNAL_H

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
};

int32_t dxl_emu__get(const struct emu_servo *s, uint16_t addr);
void dxl_emu__set(struct emu_servo *s, uint16_t addr, int32_t v);

/* dxl_emu_motion.c */
void dxl_emu__motion_reset(struct emu_servo *s);
void dxl_emu__motion_apply(struct emu_servo *s, bool goal);
void dxl_emu__motion_step(struct emu_servo *s, double dt_s);
bool dxl_emu__motion_moving(const struct emu_servo *s);
void dxl_emu__motion_clear_turns(struct emu_servo *s);

#endif /* DXL_EMU_INTERNAL_H */

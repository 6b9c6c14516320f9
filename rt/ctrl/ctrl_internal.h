/* SPDX-License-Identifier: MIT */
/* What the ctrl_*.c files share; not part of the API. [rt] throughout. */
#ifndef CTRL_INTERNAL_H
#define CTRL_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "ctrl.h"
#include "dxl_proto.h"

/* A bounded text builder for fault reasons: no printf family on the RT
 * path. Always NUL-terminated; what does not fit is cut. */
struct ctrl__fmt {
	char *buf;
	size_t len, n;
};

void ctrl__fmt_init(struct ctrl__fmt *f, char *buf, size_t len);
void ctrl__fmt_s(struct ctrl__fmt *f, const char *s);
void ctrl__fmt_u(struct ctrl__fmt *f, uint64_t v);
void ctrl__fmt_x2(struct ctrl__fmt *f, uint8_t v);   /* 0x2a */
void ctrl__fmt_d1(struct ctrl__fmt *f, double v);    /* -12.3, nan, inf */
/* Hardware Error Status bits in words ("overload, input voltage"). */
void ctrl__fmt_hw_bits(struct ctrl__fmt *f, uint8_t bits);

/* Copy @s into @dst of @len bytes, cut and NUL-terminated. */
void ctrl__copy(char *dst, size_t len, const char *s);

/* Queue one event for this cycle's outputs (counted when full). */
void ctrl__event(struct ctrl *c, uint32_t kind, uint32_t code, uint64_t ref_seq, int32_t index,
		 uint32_t value, const char *field, const char *reason);

/* Latch @code (posted once until a reset clears it); the first latched
 * one is the robot's fault. */
void ctrl__latch(struct ctrl *c, uint32_t code, int32_t index, const char *reason);
bool ctrl__latched(const struct ctrl *c, uint32_t code);

/* A Bus Watchdog value of a servo that is armed and has not tripped (the
 * in-range test: -1, 0 and anything no servo reports fail it). */
bool ctrl__watchdog_armed(int units_20ms);

/* Angles and registers. */
double ctrl__servo_deg(int32_t raw);
double ctrl__rel_from_raw(const struct ctrl_arm_config *a, int32_t raw);

/* The trajectory (ctrl_motion.c). */
void ctrl__motion_init(struct ctrl *c);
void ctrl__motion_step(struct ctrl *c, struct ctrl_outputs *out);
void ctrl__brake(struct ctrl *c);
double ctrl__phase_urad(const struct ctrl *c);
/* Start rowing from the first arm's hold (stroke_gen_start()'s codes). */
int ctrl__row_start(struct ctrl *c, const struct stroke_params *p, const char **why);
/* Every arm from its goal to @centre_deg at the homing speed. */
void ctrl__home_start(struct ctrl *c, double centre_deg);

/* The heaters (ctrl_thermal.c). */
void ctrl__thermal_step(struct ctrl *c, struct ctrl_outputs *out);
uint32_t ctrl__tsafe_code(enum tsafe_fault f);
void ctrl__tsafe_input(const struct ctrl *c, uint32_t z, struct tsafe_input *in);

#endif /* CTRL_INTERNAL_H */

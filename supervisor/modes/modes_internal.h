/* SPDX-License-Identifier: MIT */
/* modes' own: the table's row and the helpers its guards and actions use.
 * No other module includes this. */
#ifndef MODES_INTERNAL_H
#define MODES_INTERNAL_H

#include "modes.h"

/* The timeouts a row can arm (modes_row_info.timeout). */
enum modes__timeout {
	MODES_TMO_NONE = 0,
	MODES_TMO_TO_AQUATIC,
	MODES_TMO_STOP,
	MODES_TMO_HOME,
	MODES_TMO_FREEZE,
	MODES_TMO_PROBE,
	MODES_TMO_RESET,
	MODES_TMO_COUNT
};

struct modes__row {
	struct modes_row_info info;
	bool (*guard)(const struct modes *m, const struct modes_input *in);
	void (*action)(struct modes *m, const struct modes_input *in);
};

extern const struct modes__row modes__rows[];
extern const uint32_t modes__n_rows;

/* Helpers (modes.c). */
struct aalr_abi_setpoint *modes__sp(struct modes *m, uint32_t kind);
void modes__log(struct modes *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void modes__why(struct modes *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append to m->why. */
void modes__why_add(struct modes *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
uint32_t modes__arm_mask(const struct modes *m);
uint32_t modes__zone_mask(const struct modes *m);
bool modes__zone_frozen(const struct modes *m, uint32_t z);
bool modes__zone_unknown_cold(const struct modes *m, uint32_t z);
int64_t modes__timeout_ns(const struct modes *m, uint32_t tmo);

#endif /* MODES_INTERNAL_H */

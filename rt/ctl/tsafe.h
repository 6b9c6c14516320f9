/* SPDX-License-Identifier: MIT */
/*
 * tsafe: the heater's safety checks, after Klipper's verify_heater and
 * Marlin's thermal protection. Run at each PID step; any trip turns the
 * heater off from that step on, latches a fault and keeps what tripped it
 * and the setting it broke.
 *
 *   min/max temperature   outside [min_c, max_c]
 *   stale sensor          the sample older than stale_ns
 *   heating gain          heating hard (duty >= gain_duty) below the target
 *                         band, the temperature must rise gain_c in the
 *                         first gain_window_ns (a dead heater or a loose
 *                         sensor); later windows confirm progress, and a
 *                         plateau below the target after real progress (a
 *                         heater too weak, as in cold water) disarms the
 *                         check until the target changes instead of
 *                         tripping: limits and runaway still watch
 *   runaway               once at the target, below it by more than
 *                         runaway_hyst_c for longer than runaway_ns
 *   disagreement          two fresh sensors more than disagree_c apart
 *   lease                 no tsafe_renew() (fresh PID output) for lease_ns
 *
 * A reset is refused while an instantaneous cause (limits, staleness,
 * disagreement, lease) persists; the history checks restart from the reset.
 * No allocation, no formatting on the RT path: tsafe_describe() formats.
 * [rt] except tsafe_init() and tsafe_describe().
 */
#ifndef TSAFE_H
#define TSAFE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum tsafe_fault {
	TSAFE_OK = 0,
	TSAFE_MIN_TEMP,
	TSAFE_MAX_TEMP,
	TSAFE_STALE,
	TSAFE_NO_HEATING,
	TSAFE_RUNAWAY,
	TSAFE_DISAGREE,
	TSAFE_LEASE,
};

struct tsafe_config {
	double min_c, max_c;
	int64_t stale_ns;
	double gain_c, gain_duty;
	int64_t gain_window_ns;
	double runaway_hyst_c;
	int64_t runaway_ns;
	double disagree_c;
	int64_t lease_ns;
};

struct tsafe_input {
	int64_t now_ns;
	double temp_c;
	int64_t age_ns;          /* of temp_c's sample */
	bool redundant;          /* a second sensor on the same zone */
	double temp2_c;
	int64_t age2_ns;
	double target_c;         /* 0: heating off, nothing to hold */
	double duty;             /* what the PID asks for */
};

struct tsafe {
	struct tsafe_config cfg;
	enum tsafe_fault fault;
	double value, limit;     /* what tripped, and the setting it broke */
	int64_t lease_ns;        /* last renewal */
	bool gain_open;
	int64_t gain_t0;
	double gain_temp0;
	unsigned gain_windows;   /* windows passed with enough rise */
	bool gain_disarmed;      /* a plateau after progress, for this target */
	double gain_target_c;
	bool at_target;
	double at_target_c;
	int64_t low_since;       /* 0: not below the band */
};

/* 0 or -EINVAL (non-positive windows, min above max). [init] */
int tsafe_init(struct tsafe *s, const struct tsafe_config *cfg, int64_t now_ns);

/* A fresh PID output: the lease runs again from @now_ns. */
void tsafe_renew(struct tsafe *s, int64_t now_ns);

/* Run every check on @in. Returns true when the heater may be on; false
 * once anything tripped (latched until tsafe_reset()). */
bool tsafe_check(struct tsafe *s, const struct tsafe_input *in);

/* Clear the fault: 0, or -EBUSY while its cause persists in @in. */
int tsafe_reset(struct tsafe *s, const struct tsafe_input *in);

enum tsafe_fault tsafe_fault(const struct tsafe *s);

/* One line naming the check, the value and its setting ("max_temp: 61.2
 * degC above max_c 60.0 degC"), "ok" when clear. Returns @buf. [init/any] */
const char *tsafe_describe(const struct tsafe *s, char *buf, size_t len);

#endif /* TSAFE_H */

/* SPDX-License-Identifier: MIT */
/*
 * tautotune: relay autotuning (Astrom-Hagglund) of a heater zone on the
 * live loop. The heater switches between duty_high and duty_low around the
 * setpoint with a hysteresis; the oscillation's amplitude a and period Tu
 * give the ultimate gain Ku = 4 d / (pi a), d being half the relay's duty
 * step, and from Ku and Tu the PID gains (Ziegler-Nichols' "some
 * overshoot" rule, gentler than the classic one).
 *
 * Bounded: it gives up past max_s, above max_c or on a non-finite
 * reading, and says why; once stopped (given up or done) every step
 * returns duty 0, never duty_low. Runs at the PID rate in the RT loop; no allocation. [rt] except
 * tautotune_init() [init].
 */
#ifndef TAUTOTUNE_H
#define TAUTOTUNE_H

#include <stdbool.h>

#include "tpid.h"

struct tautotune_config {
	double setpoint_c;
	double hyst_c;        /* relay switches at setpoint -/+ hyst */
	double duty_high, duty_low;
	int cycles;           /* full oscillations to measure (after the first) */
	double max_s;         /* give up after this long */
	double max_c;         /* give up (heater off) above this */
};

enum tautotune_state {
	TAUTOTUNE_RUNNING = 0,
	TAUTOTUNE_DONE = 1,
	TAUTOTUNE_NO_OSCILLATION = -1, /* max_s passed: too weak a heater, or too cold */
	TAUTOTUNE_TOO_HOT = -2,        /* max_c exceeded */
	TAUTOTUNE_INVALID = -3,        /* a NaN or Inf temperature or step */
};

struct tautotune {
	struct tautotune_config cfg;
	double t_s;
	bool high;
	int switches;          /* high->low transitions seen */
	double t_last_switch;
	double period_sum;
	int periods;
	double peak_hi, peak_lo, amp_sum;
	int amps;
	enum tautotune_state state;
	double ku, tu;
};

/* 0 or -EINVAL (NaN or Inf, crossed duties, too few cycles). [init] */
int tautotune_init(struct tautotune *a, const struct tautotune_config *cfg);

/* One step @dt_s later with the measurement @temp_c: the duty to apply,
 * 0 once stopped. Check tautotune_state() after each step. [rt] */
double tautotune_step(struct tautotune *a, double temp_c, double dt_s);

enum tautotune_state tautotune_state(const struct tautotune *a);

/* When done: Ku, Tu and PID gains into @pid (kp, ki, kd; the rest left). */
void tautotune_gains(const struct tautotune *a, struct tpid_config *pid, double *ku, double *tu);

/* Why it stopped, in a line for the operator. [init/any] */
const char *tautotune_describe(const struct tautotune *a, char *buf, unsigned len);

#endif /* TAUTOTUNE_H */

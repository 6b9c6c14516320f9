/* SPDX-License-Identifier: MIT */
/*
 * tpid: the thermal PID of one heater zone, and the time-proportioning that
 * turns its duty into the heater line's on/off at loop resolution.
 *
 * PID on the measurement (a setpoint change gives no derivative kick), a
 * first-order filter on the derivative, output clamp, anti-windup by
 * conditional integration, and a setpoint ramp. It runs at its own rate
 * (tpid_step, e.g. every 100 ms) inside the RT loop; tpid_output() runs
 * every RT cycle: the duty becomes on-time within a window (e.g. 1 s),
 * with minimum on and off pulses. Safety (limits, staleness, runaway, the
 * lease) is not here: it sits above and can force the heater off.
 *
 * The state is the caller's struct (no allocation). Everything is [rt]
 * except tpid_init(), [init].
 */
#ifndef TPID_H
#define TPID_H

#include <stdbool.h>
#include <stdint.h>

struct tpid_config {
	double kp;            /* duty per degC */
	double ki;            /* duty per degC s */
	double kd;            /* duty per degC/s */
	double d_filter_s;    /* derivative low-pass time constant */
	double out_min, out_max; /* duty limits, within 0..1 */
	double ramp_c_per_s;  /* setpoint ramp; 0: steps */
	int64_t window_ns;    /* time-proportioning window */
	int64_t min_on_ns;    /* shorter on pulses are dropped */
	int64_t min_off_ns;   /* shorter off gaps are filled */
	double target_min_c, target_max_c; /* accepted targets: tsafe's min_c and
	                                    * max_c - target_margin_c */
};

/* The terms of the last step, for telemetry. */
struct tpid_terms {
	double setpoint_c;    /* the ramped setpoint */
	double p, i, d;       /* contributions to the duty */
	double duty;          /* clamped */
	bool saturated;
};

struct tpid {
	struct tpid_config cfg;
	double target_c, setpoint_c;
	double integral;      /* the I term's contribution, in duty */
	double last_meas_c, d_filtered;
	bool primed;          /* last_meas_c is valid */
	struct tpid_terms terms;
	int64_t window_start_ns, on_ns;
	bool window_open;
};

/* 0, or -EINVAL for gains < 0, limits outside 0..1 or crossed, a window
 * of 0, min pulses longer than the window, a target range not finite or
 * crossed; NaN anywhere is refused. [init] */
int tpid_init(struct tpid *p, const struct tpid_config *cfg);

/* New target temperature; the setpoint ramps toward it. 0, or -EINVAL
 * for a target outside [target_min_c, target_max_c] (NaN and Inf are),
 * with the reason in *@why (static; @why may be NULL): the current target
 * stays. [rt] */
int tpid_set_target(struct tpid *p, double target_c, const char **why);

/* Start from @meas_c with the integral at @duty (bumpless restart): 0, or
 * -EINVAL for a non-finite @meas_c or @duty (nothing changes). [rt] */
int tpid_reset(struct tpid *p, double meas_c, double duty);

/* One PID step @dt_s after the last with measurement @meas_c; returns the
 * duty (0..1) and keeps the terms. A non-finite @meas_c or @dt_s changes
 * no state and gives duty 0 for this step (the heater off, the safety
 * checks see the reading). [rt] */
double tpid_step(struct tpid *p, double meas_c, double dt_s);

/* The heater line at @now_ns: on for duty x window at the start of each
 * window (the duty read at the window's start). */
bool tpid_output(struct tpid *p, int64_t now_ns);

const struct tpid_terms *tpid_terms(const struct tpid *p);

#endif /* TPID_H */

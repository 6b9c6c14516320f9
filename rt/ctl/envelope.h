/* SPDX-License-Identifier: MIT */
/*
 * envelope: the rowing and position limits a stroke or a servo goal must
 * lie within before it reaches the servo. The controller checks every
 * stroke it is asked for and every goal it sends; the supervisor (a later
 * issue) checks the same strokes with the same functions before it sends
 * them, so both refuse exactly the same things, for the same reason.
 *
 * Two kinds of refusal:
 *   -EINVAL  not a stroke at all: NaN, Inf, or beyond the stroke generator's
 *            own limits (stroke_plan(): amplitude (0, 180], freq (0, 5], ...);
 *   -ERANGE  a valid stroke outside this envelope.
 * The reason is a static string naming the parameter and the limit.
 *
 * Every limit is tested as the range a value must be in, so NaN and Inf
 * fail; an envelope with a NaN limit lets nothing through.
 *
 * Angles are the stroke angle theta_rel in degrees (stroke.h), before the
 * mounting's zero and sign: the limits do not change when a servo is
 * mounted the other way round.
 *
 * Pure: no allocation, no I/O, bounded time. Every function is [any] (the
 * RT thread and the supervisor alike); envelope_goal_ok() is the one meant
 * for every RT cycle.
 */
#ifndef ENVELOPE_H
#define ENVELOPE_H

#include <stdbool.h>
#include <stdint.h>

#include "stroke.h"

/* The largest Profile Acceleration register value (XW540 control table). */
#define ENVELOPE_ACCEL_REG_LIMIT 32767u

struct envelope {
	double amplitude_min_deg, amplitude_max_deg; /* peak to peak */
	double freq_min_hz, freq_max_hz;
	/* A non-zero accel_dps2 read as the nearest Profile Acceleration
	 * register value (STROKE_ACCEL_REG_DPS2 per unit, the paper's alpha)
	 * must be in [accel_reg_min, accel_reg_max]; 0 (constant speed)
	 * always passes. */
	uint32_t accel_reg_min, accel_reg_max;
	double offset_min_deg, offset_max_deg;
	double centre_max_abs_deg;          /* |centre_deg| <= this */
	double pos_min_deg, pos_max_deg;    /* every goal, and the stroke's extremes
					     * centre_deg -/+ amplitude_deg/2 */
	/* The faster stroke's mean speed, its travel (amplitude_deg) over its
	 * duration: what the servo must hold to finish the stroke in time,
	 * whatever the ramps. */
	double mean_speed_max_dps;
};

/*
 * The paper's operating ranges, wide enough for every stroke the models,
 * their tests and `make demo` row: amplitude 1..120 deg, 0.05..2 Hz,
 * accel 0 or registers 20..100, offset 0..40 deg, |centre| <= 10 deg,
 * positions -65..65 deg, mean stroke speed <= 432 deg/s (the XW540's
 * no-load speed at 12 V). The derivations are in envelope.c. [any]
 */
void envelope_default(struct envelope *e);

/*
 * 0, or -EINVAL with *@why (if not NULL) naming the first bad limit:
 * each min below its max (accel_reg_min <= accel_reg_max), all finite, and
 * within the stroke generator's limits (amplitude (0, 180], freq (0, 5],
 * offset (-180, 180), centre [0, 90], positions [-180, 180], accel
 * registers <= 32767, speed > 0). [any]
 */
int envelope_check_config(const struct envelope *e, const char **why);

/*
 * Whether stroke @p may row within @e (checked with envelope_check_config()):
 * 0; -EINVAL when stroke_plan() refuses @p (its reason in *@why); -ERANGE
 * when a parameter, the extremes or the mean speed is outside @e, *@why
 * (if not NULL) naming it. *@why is NULL on success. [any]
 */
int envelope_check_stroke(const struct envelope *e, const struct stroke_params *p, const char **why);

/* Whether a servo goal of @goal_deg (stroke angle) is within [pos_min_deg,
 * pos_max_deg]; false for NaN and Inf. [rt] */
bool envelope_goal_ok(const struct envelope *e, double goal_deg);

#endif /* ENVELOPE_H */

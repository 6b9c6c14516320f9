/* SPDX-License-Identifier: MIT */
/* The rowing and position envelope; see envelope.h. */
#include "envelope.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>

/* The generator's extremes: |centre| <= 90 and amplitude/2 <= 90. */
#define POS_LIMIT_DEG (STROKE_MAX_CENTRE_DEG + STROKE_MAX_AMPLITUDE_DEG / 2)

/*
 * The defaults (the paper; models.md sections 1, 4, 5 and 9):
 *  - amplitude 1..120: the paper rows 60..120 peak to peak; the models'
 *    tests row arms down to 2 deg (the yaw-damping check), and 1 is
 *    aalr-model's own lower bound.
 *  - freq 0.05..2: the paper's sweeps are 0.3..1.0 Hz and its simulation
 *    0.2 Hz; the models' tests also row at 0.1 Hz and at 2 Hz (with 30 deg).
 *    Large strokes that fast are the mean speed limit's to refuse.
 *  - accel registers 20..100: the paper's alpha is the register value 100
 *    (2146 deg/s^2); 20 is the Profile Acceleration `make demo` gives the
 *    servo. Below it a non-zero accel is a slip: at 1 or 2 every stroke of
 *    the paper's grid becomes a flagged triangle. 0 is the constant-speed
 *    runs.
 *  - offset 0..40: the paper's asymmetries are 10 and 20; 40 still keeps
 *    the power stroke (T x 140/360) within the mean speed limit below.
 *  - positions -65..65 and |centre| <= 10: the largest swing is +-60 (120
 *    peak to peak at centre 0, as in all of the paper's runs) and 5 deg of
 *    margin; a shifted centre then needs a smaller swing (120 deg at most
 *    +-5, 110 deg +-10).
 *  - mean speed 432 deg/s: the XW540's no-load speed at 12 V (72 rpm x 6
 *    deg/s per rpm); a stroke that needs more cannot finish in time even
 *    unloaded. 120 deg at 1 Hz needs 240; the fastest stroke these ranges
 *    allow up to 1.3 Hz (120 deg, offset 40: a 0.299 s power stroke) 401;
 *    120 deg at 2 Hz (480) is refused.
 */
void envelope_default(struct envelope *e)
{
	*e = (struct envelope){
		.amplitude_min_deg = 1,
		.amplitude_max_deg = 120,
		.freq_min_hz = 0.05,
		.freq_max_hz = 2,
		.accel_reg_min = 20,
		.accel_reg_max = 100,
		.offset_min_deg = 0,
		.offset_max_deg = 40,
		.centre_max_abs_deg = 10,
		.pos_min_deg = -65,
		.pos_max_deg = 65,
		.mean_speed_max_dps = 432,
	};
}

static int refuse(const char **why, int code, const char *reason)
{
	if (why)
		*why = reason;
	return code;
}

int envelope_check_config(const struct envelope *e, const char **why)
{
	if (!(e->amplitude_min_deg > 0 && e->amplitude_min_deg < e->amplitude_max_deg &&
	      e->amplitude_max_deg <= STROKE_MAX_AMPLITUDE_DEG))
		return refuse(why, -EINVAL,
			      "amplitude limits must be 0 < amplitude_min_deg < amplitude_max_deg <= 180");
	if (!(e->freq_min_hz > 0 && e->freq_min_hz < e->freq_max_hz &&
	      e->freq_max_hz <= STROKE_MAX_FREQ_HZ))
		return refuse(why, -EINVAL, "freq limits must be 0 < freq_min_hz < freq_max_hz <= 5");
	if (!(e->accel_reg_min <= e->accel_reg_max && e->accel_reg_max <= ENVELOPE_ACCEL_REG_LIMIT))
		return refuse(why, -EINVAL,
			      "accel limits must be accel_reg_min <= accel_reg_max <= 32767");
	if (!(e->offset_min_deg > -180 && e->offset_min_deg < e->offset_max_deg &&
	      e->offset_max_deg < 180))
		return refuse(why, -EINVAL,
			      "offset limits must be -180 < offset_min_deg < offset_max_deg < 180");
	if (!(e->centre_max_abs_deg >= 0 && e->centre_max_abs_deg <= STROKE_MAX_CENTRE_DEG))
		return refuse(why, -EINVAL, "centre_max_abs_deg must be in [0, 90]");
	if (!(e->pos_min_deg >= -POS_LIMIT_DEG && e->pos_min_deg < e->pos_max_deg &&
	      e->pos_max_deg <= POS_LIMIT_DEG))
		return refuse(why, -EINVAL,
			      "position limits must be -180 <= pos_min_deg < pos_max_deg <= 180");
	if (!(e->mean_speed_max_dps > 0 && e->mean_speed_max_dps < INFINITY))
		return refuse(why, -EINVAL, "mean_speed_max_dps must be finite and > 0");
	return refuse(why, 0, NULL);
}

/* 0 (constant speed), or the nearest register value within the limits. */
static bool accel_ok(const struct envelope *e, double accel_dps2)
{
	double reg = accel_dps2 / STROKE_ACCEL_REG_DPS2;

	return accel_dps2 == 0 ||
	       (reg >= (double)e->accel_reg_min - 0.5 && reg < (double)e->accel_reg_max + 0.5);
}

int envelope_check_stroke(const struct envelope *e, const struct stroke_params *p, const char **why)
{
	struct stroke_plan plan;
	int ret = stroke_plan(p, &plan, why);
	double half = p->amplitude_deg / 2, shorter_s;

	if (ret < 0)
		return ret;
	if (!(p->amplitude_deg >= e->amplitude_min_deg && p->amplitude_deg <= e->amplitude_max_deg))
		return refuse(why, -ERANGE,
			      "amplitude_deg is outside the envelope [amplitude_min_deg, amplitude_max_deg]");
	if (!(p->freq_hz >= e->freq_min_hz && p->freq_hz <= e->freq_max_hz))
		return refuse(why, -ERANGE, "freq_hz is outside the envelope [freq_min_hz, freq_max_hz]");
	if (!accel_ok(e, p->accel_dps2))
		return refuse(why, -ERANGE,
			      "accel_dps2 is outside the envelope (0, or the Profile Acceleration "
			      "registers accel_reg_min .. accel_reg_max)");
	if (!(p->offset_deg >= e->offset_min_deg && p->offset_deg <= e->offset_max_deg))
		return refuse(why, -ERANGE,
			      "offset_deg is outside the envelope [offset_min_deg, offset_max_deg]");
	if (!(p->centre_deg >= -e->centre_max_abs_deg && p->centre_deg <= e->centre_max_abs_deg))
		return refuse(why, -ERANGE,
			      "centre_deg is outside the envelope [-centre_max_abs_deg, centre_max_abs_deg]");
	if (!(p->centre_deg - half >= e->pos_min_deg && p->centre_deg + half <= e->pos_max_deg))
		return refuse(why, -ERANGE,
			      "the stroke's extremes centre_deg -/+ amplitude_deg/2 are outside the "
			      "envelope [pos_min_deg, pos_max_deg]");
	shorter_s = fmin(plan.power.duration_s, plan.recovery.duration_s);
	if (!(p->amplitude_deg <= e->mean_speed_max_dps * shorter_s))
		return refuse(why, -ERANGE,
			      "the faster stroke's mean speed (amplitude_deg over its duration) is "
			      "above the envelope's mean_speed_max_dps");
	return refuse(why, 0, NULL);
}

bool envelope_goal_ok(const struct envelope *e, double goal_deg)
{
	return goal_deg >= e->pos_min_deg && goal_deg <= e->pos_max_deg;
}

/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tsafe.h"

#define S 1000000000ll
#define FLAT_C_PER_S 0.025    /* "flat": under 0.075 degC per 3 s (DS18B20: 0.0625) */
#define AMBIENT_NEAR_C 1.5
#define REACHED_C 0.5         /* the target counts as reached this close */

/*
 * Defaults for a VSJ with a DS18B20 on its cover, the heater at 1 s
 * time-proportioning and the PID at 100 ms:
 *   min_c -20: the robot flies and swims above that; lower is a wire fault.
 *   max_c 60: the cover; 40 degC holds the joint soft, the overshoot is
 *     under 2 degC, and at full power the cover passes 60 after ~300 s
 *     (models.md 3: 112 degC at 900 s), so 60 is a failure of control.
 *   target_margin_c 10: targets up to 50 degC, room for overshoot.
 *   reset_hyst_c 5: a trip at 60 resets below 55.
 *   stale_ns 3 s: four of the DS18B20's 750 ms conversions missed.
 *   fail_margin_c 1.5, fail_ns 5 s: the reading 1.5 degC below the bound
 *     (the DS18B20 resolves 0.0625 degC; the bound is already 25 % low on
 *     power and 25 % high on loss) for the time a 5 s sensor lag takes to
 *     settle; a dead heater in air opens that gap in about 20 s, in water
 *     faster (tests/rt/ctl/test_heater_scenarios.c).
 *   melt_band_c 1.0: the cover plateaus at 29.1-29.4 degC for T_m 29.76.
 *   runaway 3 degC for 60 s (Marlin's hysteresis and period, while the PID
 *     is not heating hard).
 *   unreachable_ns 20 s: two flat 10 s windows at the maximum.
 *   disagree 5 degC for 3 s: a 100 ms glitch does not latch.
 *   lease_ns 1 s: ten PID steps missed.
 *   ambient_margin_c 1.0: the supervisor's air or water temperature may be
 *     off by that much; the bound takes it colder.
 *   medium_grace_ns 10 s: the supervisor's water/air edge against the
 *     joint's (a splash, the arm still dripping).
 *   model: tobserve_config_default().
 */
void tsafe_config_default(struct tsafe_config *c)
{
	*c = (struct tsafe_config){
		.min_c = -20, .max_c = 60, .target_margin_c = 10, .reset_hyst_c = 5,
		.stale_ns = 3 * S, .fail_margin_c = 0.5, .fail_ns = 2 * S, .melt_band_c = 1.0,
		.runaway_hyst_c = 3, .runaway_ns = 60 * S, .unreachable_ns = 20 * S,
		.disagree_c = 5, .disagree_ns = 3 * S, .lease_ns = 1 * S,
		.medium_grace_ns = 10 * S, .ambient_margin_c = 1.0,
	};
	tobserve_config_default(&c->model);
}

static bool pos(double v)
{
	return v > 0 && isfinite(v);
}

/* The first broken rule's reason, NULL when @c is sound. */
static const char *config_fault(const struct tsafe_config *c)
{
	struct tobserve probe;

	if (!(isfinite(c->min_c) && isfinite(c->max_c) && c->min_c < c->max_c))
		return "min_c and max_c must be finite, min_c below max_c";
	if (!(c->target_margin_c >= 0 && c->min_c <= c->max_c - c->target_margin_c))
		return "target_margin_c must be >= 0 and leave targets in [min_c, max_c - margin]";
	if (!(c->reset_hyst_c >= 0 && c->min_c + c->reset_hyst_c < c->max_c - c->reset_hyst_c))
		return "reset_hyst_c must be >= 0 and leave a reset band inside [min_c, max_c]";
	if (!pos(c->fail_margin_c))
		return "fail_margin_c must be finite and > 0";
	if (!(c->melt_band_c >= 0 && isfinite(c->melt_band_c)))
		return "melt_band_c must be finite and >= 0";
	if (!(c->runaway_hyst_c >= 0 && isfinite(c->runaway_hyst_c)))
		return "runaway_hyst_c must be finite and >= 0";
	if (!pos(c->disagree_c))
		return "disagree_c must be finite and > 0";
	if (!(c->ambient_margin_c >= 0 && isfinite(c->ambient_margin_c)))
		return "ambient_margin_c must be finite and >= 0";
	if (c->stale_ns <= 0 || c->fail_ns <= 0 || c->runaway_ns <= 0 || c->unreachable_ns <= 0 ||
	    c->lease_ns <= 0 || c->disagree_ns < 0 || c->medium_grace_ns < 0)
		return "stale, fail, runaway, unreachable and lease times must be > 0, disagree_ns "
		       "and medium_grace_ns >= 0";
	if (tobserve_init(&probe, &c->model) != 0)
		return "model: every power, heat capacity, conductance and gallium value must be "
		       "finite and > 0, the lags 0 <= min <= max, power_margin in (0, 1]";
	return NULL;
}

int tsafe_init(struct tsafe *s, const struct tsafe_config *c, int64_t now_ns, const char **why)
{
	const char *w = config_fault(c);

	if (why)
		*why = w;
	if (w)
		return -EINVAL;
	memset(s, 0, sizeof(*s));
	s->cfg = *c;
	s->lease_ns = now_ns;
	(void)tobserve_init(&s->obs, &c->model);
	return 0;
}

int tsafe_target_check(const struct tsafe_config *c, double target_c, const char **why)
{
	const char *w = NULL;

	if (!isfinite(target_c))
		w = "target not a finite number";
	else if (!(target_c >= c->min_c))
		w = "target below min_c";
	else if (!(target_c <= c->max_c - c->target_margin_c))
		w = "target above max_c - target_margin_c";
	if (why)
		*why = w;
	return w ? -EINVAL : 0;
}

void tsafe_renew(struct tsafe *s, int64_t now_ns)
{
	s->lease_ns = now_ns;
}

static void trip(struct tsafe *s, enum tsafe_fault f, double value, double limit)
{
	s->fault = f;
	s->value = value;
	s->limit = limit;
}

bool tsafe_check_cycle(struct tsafe *s, int64_t now_ns)
{
	if (s->fault)
		return false;
	if (!(now_ns - s->lease_ns <= s->cfg.lease_ns)) {
		trip(s, TSAFE_LEASE, (double)(now_ns - s->lease_ns) / 1e9,
		     (double)s->cfg.lease_ns / 1e9);
		return false;
	}
	return true;
}

static bool input_valid(const struct tsafe_input *in)
{
	return isfinite(in->temp_c) && (!in->redundant || isfinite(in->temp2_c)) &&
	       isfinite(in->ambient_c) && in->duty >= 0 && in->duty <= 1 &&
	       in->duty_max >= 0 && in->duty_max <= 1 && isfinite(in->target_c) &&
	       in->medium >= 0 && in->medium < TOBSERVE_MEDIA &&
	       in->supply_v >= 0 && isfinite(in->supply_v);
}

static bool in_range(double t, double lo, double hi)
{
	return t >= lo && t <= hi;
}

/* The checks that look only at now. */
static enum tsafe_fault instant(const struct tsafe *s, const struct tsafe_input *in,
				double *value, double *limit)
{
	const struct tsafe_config *c = &s->cfg;
	double lo = c->min_c, hi = c->max_c;

	if (!input_valid(in)) {
		*value = in->temp_c;
		*limit = 0;
		return TSAFE_INVALID;
	}
	if (!(in->age_ns <= c->stale_ns) || (in->redundant && !(in->age2_ns <= c->stale_ns))) {
		*value = (double)(in->age_ns > c->stale_ns ? in->age_ns : in->age2_ns) / 1e9;
		*limit = (double)c->stale_ns / 1e9;
		return TSAFE_STALE;
	}
	if (!in_range(in->temp_c, lo, hi) || (in->redundant && !in_range(in->temp2_c, lo, hi))) {
		double t = !in_range(in->temp_c, lo, hi) ? in->temp_c : in->temp2_c;

		*value = t;
		*limit = t < lo ? lo : hi;
		return t < lo ? TSAFE_MIN_TEMP : TSAFE_MAX_TEMP;
	}
	if (!(in->now_ns - s->lease_ns <= c->lease_ns)) {
		*value = (double)(in->now_ns - s->lease_ns) / 1e9;
		*limit = (double)c->lease_ns / 1e9;
		return TSAFE_LEASE;
	}
	return TSAFE_OK;
}

static void restart_history(struct tsafe *s, const struct tsafe_input *in)
{
	tobserve_start(&s->obs, in->temp_c);
	s->primed = true;
	s->last_ns = in->now_ns;
	s->bound_c = in->temp_c;
	s->below_since = 0;
	s->hist_n = 1;
	s->hist_c[0] = in->temp_c;
	s->hist_ns = in->now_ns;
	s->slope_c_s = 0;
	s->target_c = in->target_c;
	s->at_target = false;
	s->low_since = 0;
	s->flat_since = 0;
	s->unreachable = false;
	s->disagree_since = 0;
	s->medium = s->medium_before = in->medium;
	s->medium_ns = in->now_ns;
}

/* The medium the bound assumes: the lossier of the last two for the grace
 * after a change. */
static enum tobserve_medium loss_medium(struct tsafe *s, const struct tsafe_input *in)
{
	const double *g = s->cfg.model.g_out_w_k;

	if (in->medium != s->medium) {
		s->medium_before = s->medium;
		s->medium = in->medium;
		s->medium_ns = in->now_ns;
	}
	if (in->now_ns - s->medium_ns < s->cfg.medium_grace_ns &&
	    g[s->medium_before] > g[s->medium])
		return s->medium_before;
	return s->medium;
}

static bool heating_hard(const struct tsafe_input *in)
{
	double max = in->duty_max > 0 ? in->duty_max : 1;

	return in->duty >= max - 0.01;
}

/* Why the reading fell below the bound, for the operator. */
static const char *failed_reason(const struct tsafe *s, const struct tsafe_input *in)
{
	const struct tsafe_config *c = &s->cfg;
	bool flat = fabs(s->slope_c_s) < FLAT_C_PER_S;

	if (fabs(in->temp_c - in->ambient_c) < AMBIENT_NEAR_C)
		return "reads the medium's temperature while the model says the heater holds the "
		       "joint above it (sensor off the joint, or no heater power)";
	if (s->slope_c_s < -FLAT_C_PER_S)
		return "fell while heating (no heater power, or the sensor off the joint)";
	if (flat && fabs(in->temp_c - c->model.melt_c) <= c->melt_band_c)
		return "plateau at the melting point longer than the latent heat at this power "
		       "explains";
	if (flat)
		return "plateau away from the melting point";
	return "rising slower than a working heater can";
}

/* The observer: below its bound by more than the margin for fail_ns. */
static enum tsafe_fault heating(struct tsafe *s, const struct tsafe_input *in, double *value,
				double *limit)
{
	const struct tsafe_config *c = &s->cfg;
	double dt = (double)(in->now_ns - s->last_ns) / 1e9;

	s->bound_c = tobserve_step(&s->obs, in->duty, tobserve_heater_w(&c->model, in->supply_v),
				   loss_medium(s, in), in->ambient_c - c->ambient_margin_c, in->temp_c,
				   dt);
	s->last_ns = in->now_ns;
	if (in->now_ns - s->hist_ns >= S) {
		s->hist_c[s->hist_n % TSAFE_HIST] = in->temp_c;
		s->hist_n++;
		s->hist_ns = in->now_ns;
		if (s->hist_n >= TSAFE_HIST)
			s->slope_c_s = (in->temp_c - s->hist_c[s->hist_n % TSAFE_HIST]) /
				       (TSAFE_HIST - 1);
	}
	if (in->target_c == 0 || in->temp_c >= s->bound_c - c->fail_margin_c) {
		s->below_since = 0;
		return TSAFE_OK;
	}
	if (!s->below_since)
		s->below_since = in->now_ns;
	if (in->now_ns - s->below_since < c->fail_ns)
		return TSAFE_OK;
	*value = s->bound_c - in->temp_c;
	*limit = c->fail_margin_c;
	s->reason = failed_reason(s, in);
	return TSAFE_HEATING_FAILED;
}

/* Once at the target, staying far below it too long without heating hard. */
static enum tsafe_fault runaway(struct tsafe *s, const struct tsafe_input *in, double *value,
				double *limit)
{
	const struct tsafe_config *c = &s->cfg;
	bool low = in->temp_c < in->target_c - c->runaway_hyst_c;
	bool reached = in->temp_c >= in->target_c - REACHED_C;

	if (in->target_c == 0) {
		s->at_target = false;
		s->low_since = 0;
		return TSAFE_OK;
	}
	if (reached)
		s->at_target = true;
	if (!s->at_target || !low || heating_hard(in)) {
		s->low_since = 0;
		return TSAFE_OK;
	}
	if (!s->low_since)
		s->low_since = in->now_ns;
	if (in->now_ns - s->low_since > c->runaway_ns) {
		*value = in->target_c - in->temp_c;
		*limit = c->runaway_hyst_c;
		return TSAFE_RUNAWAY;
	}
	return TSAFE_OK;
}

/* At the maximum below the target and flat: a heater losing, not broken. */
static void reachable(struct tsafe *s, const struct tsafe_input *in)
{
	const struct tsafe_config *c = &s->cfg;
	bool losing = in->target_c != 0 && heating_hard(in) && s->hist_n >= TSAFE_HIST &&
		      in->temp_c < in->target_c - c->runaway_hyst_c &&
		      fabs(s->slope_c_s) < FLAT_C_PER_S &&
		      !(fabs(in->temp_c - c->model.melt_c) <= c->melt_band_c); /* melting */

	if (!losing) {
		s->flat_since = 0;
		s->unreachable = false;
		return;
	}
	if (!s->flat_since)
		s->flat_since = in->now_ns;
	s->unreachable = in->now_ns - s->flat_since >= s->cfg.unreachable_ns;
}

/* Two sensors apart for disagree_ns: one glitch does not latch. */
static enum tsafe_fault disagree(struct tsafe *s, const struct tsafe_input *in, double *value,
				 double *limit)
{
	double gap = fabs(in->temp_c - in->temp2_c);

	if (!in->redundant || gap <= s->cfg.disagree_c) {
		s->disagree_since = 0;
		return TSAFE_OK;
	}
	if (!s->disagree_since)
		s->disagree_since = in->now_ns;
	if (in->now_ns - s->disagree_since < s->cfg.disagree_ns)
		return TSAFE_OK;
	*value = gap;
	*limit = s->cfg.disagree_c;
	return TSAFE_DISAGREE;
}

bool tsafe_check(struct tsafe *s, const struct tsafe_input *in)
{
	double v = 0, l = 0;
	enum tsafe_fault f;

	if (s->fault)
		return false;
	f = instant(s, in, &v, &l);
	if (!f && !s->primed)
		restart_history(s, in);
	if (!f && in->target_c != s->target_c) {
		/* Any new target: reach it first (Marlin re-arms on every change). */
		s->target_c = in->target_c;
		s->at_target = false;
		s->low_since = 0;
		s->flat_since = 0;
		s->unreachable = false;
	}
	if (!f)
		f = disagree(s, in, &v, &l);
	if (!f)
		f = heating(s, in, &v, &l);
	if (!f)
		f = runaway(s, in, &v, &l);
	if (f) {
		s->unreachable = false;
		trip(s, f, v, l);
		return false;
	}
	reachable(s, in);
	return true;
}

int tsafe_reset(struct tsafe *s, const struct tsafe_input *in)
{
	const struct tsafe_config *c = &s->cfg;
	double v, l;

	if (instant(s, in, &v, &l) != TSAFE_OK)
		return -EBUSY;
	if ((s->fault == TSAFE_MAX_TEMP || s->fault == TSAFE_MIN_TEMP) &&
	    !(in_range(in->temp_c, c->min_c + c->reset_hyst_c, c->max_c - c->reset_hyst_c) &&
	      (!in->redundant ||
	       in_range(in->temp2_c, c->min_c + c->reset_hyst_c, c->max_c - c->reset_hyst_c))))
		return -EBUSY;
	s->fault = TSAFE_OK;
	s->reason = NULL;
	restart_history(s, in);
	return 0;
}

enum tsafe_fault tsafe_fault(const struct tsafe *s)
{
	return s->fault;
}

bool tsafe_unreachable(const struct tsafe *s)
{
	return s->unreachable;
}

double tsafe_bound_c(const struct tsafe *s)
{
	return s->bound_c;
}

const char *tsafe_describe(const struct tsafe *s, char *buf, size_t len)
{
	switch (s->fault) {
	case TSAFE_OK:
		snprintf(buf, len, s->unreachable ? "ok: target unreachable, heater at its maximum "
						    "and losing to the medium" : "ok");
		break;
	case TSAFE_MIN_TEMP:
		snprintf(buf, len, "min_temp: %.1f degC below min_c %.1f degC", s->value, s->limit);
		break;
	case TSAFE_MAX_TEMP:
		snprintf(buf, len, "max_temp: %.1f degC above max_c %.1f degC", s->value, s->limit);
		break;
	case TSAFE_STALE:
		snprintf(buf, len, "stale_sensor: sample %.2f s old, stale after %.2f s", s->value,
			 s->limit);
		break;
	case TSAFE_HEATING_FAILED:
		snprintf(buf, len, "heating_failed: %.2f degC below what a working heater gives, "
			 "beyond fail_margin_c %.2f degC: %s", s->value, s->limit,
			 s->reason ? s->reason : "");
		break;
	case TSAFE_RUNAWAY:
		snprintf(buf, len, "runaway: %.1f degC below target, beyond runaway_hyst_c %.1f degC "
			 "for too long while not heating hard", s->value, s->limit);
		break;
	case TSAFE_DISAGREE:
		snprintf(buf, len, "sensors_disagree: %.1f degC apart, more than disagree_c %.1f degC",
			 s->value, s->limit);
		break;
	case TSAFE_LEASE:
		snprintf(buf, len, "lease: no fresh PID output for %.2f s, lease_ns %.2f s", s->value,
			 s->limit);
		break;
	case TSAFE_INVALID:
		snprintf(buf, len, "invalid_input: a reading, the ambient, duty, target or medium "
			 "not finite or out of its range (reading %g)", s->value);
		break;
	}
	return buf;
}

/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tsafe.h"

int tsafe_init(struct tsafe *s, const struct tsafe_config *c, int64_t now_ns)
{
	if (c->min_c >= c->max_c || c->stale_ns <= 0 || c->gain_window_ns <= 0 ||
	    c->runaway_ns <= 0 || c->lease_ns <= 0 || c->gain_c < 0 || c->runaway_hyst_c < 0 ||
	    c->disagree_c <= 0)
		return -EINVAL;
	memset(s, 0, sizeof(*s));
	s->cfg = *c;
	s->lease_ns = now_ns;
	return 0;
}

void tsafe_renew(struct tsafe *s, int64_t now_ns)
{
	s->lease_ns = now_ns;
}

/* The checks that look only at now. */
static enum tsafe_fault instant(const struct tsafe *s, const struct tsafe_input *in,
				double *value, double *limit)
{
	const struct tsafe_config *c = &s->cfg;

	if (in->age_ns > c->stale_ns || (in->redundant && in->age2_ns > c->stale_ns)) {
		*value = (double)(in->age_ns > c->stale_ns ? in->age_ns : in->age2_ns) / 1e9;
		*limit = (double)c->stale_ns / 1e9;
		return TSAFE_STALE;
	}
	if (in->temp_c > c->max_c || (in->redundant && in->temp2_c > c->max_c)) {
		*value = fmax(in->temp_c, in->redundant ? in->temp2_c : in->temp_c);
		*limit = c->max_c;
		return TSAFE_MAX_TEMP;
	}
	if (in->temp_c < c->min_c || (in->redundant && in->temp2_c < c->min_c)) {
		*value = fmin(in->temp_c, in->redundant ? in->temp2_c : in->temp_c);
		*limit = c->min_c;
		return TSAFE_MIN_TEMP;
	}
	if (in->redundant && fabs(in->temp_c - in->temp2_c) > c->disagree_c) {
		*value = fabs(in->temp_c - in->temp2_c);
		*limit = c->disagree_c;
		return TSAFE_DISAGREE;
	}
	if (in->now_ns - s->lease_ns > c->lease_ns) {
		*value = (double)(in->now_ns - s->lease_ns) / 1e9;
		*limit = (double)c->lease_ns / 1e9;
		return TSAFE_LEASE;
	}
	return TSAFE_OK;
}

/* Heating hard below the band: the temperature must rise. */
static enum tsafe_fault heating_gain(struct tsafe *s, const struct tsafe_input *in, double *value,
				     double *limit)
{
	const struct tsafe_config *c = &s->cfg;
	bool hard = in->target_c > 0 && in->duty >= c->gain_duty &&
		    in->temp_c < in->target_c - c->runaway_hyst_c;

	if (in->target_c != s->gain_target_c) {
		/* A new target: the first window must show the heater works. */
		s->gain_target_c = in->target_c;
		s->gain_disarmed = false;
		s->gain_windows = 0;
		s->gain_open = false;
	}
	if (!hard || s->gain_disarmed) {
		s->gain_open = false;
		return TSAFE_OK;
	}
	if (!s->gain_open) {
		s->gain_open = true;
		s->gain_t0 = in->now_ns;
		s->gain_temp0 = in->temp_c;
		return TSAFE_OK;
	}
	if (in->now_ns - s->gain_t0 < c->gain_window_ns)
		return TSAFE_OK;
	if (in->temp_c - s->gain_temp0 < c->gain_c) {
		if (s->gain_windows > 0) {
			s->gain_disarmed = true; /* it heated, then levelled off */
			return TSAFE_OK;
		}
		*value = in->temp_c - s->gain_temp0;
		*limit = c->gain_c;
		return TSAFE_NO_HEATING;
	}
	s->gain_windows++;
	s->gain_t0 = in->now_ns; /* risen enough: the next window */
	s->gain_temp0 = in->temp_c;
	return TSAFE_OK;
}

/* Once at the target, staying far below it too long is a runaway. */
static enum tsafe_fault runaway(struct tsafe *s, const struct tsafe_input *in, double *value,
				double *limit)
{
	const struct tsafe_config *c = &s->cfg;

	if (in->target_c <= 0 || (s->at_target && fabs(in->target_c - s->at_target_c) > c->runaway_hyst_c)) {
		s->at_target = false; /* a new target: reach it first */
		s->low_since = 0;
	}
	if (in->target_c <= 0)
		return TSAFE_OK;
	if (!s->at_target && in->temp_c >= in->target_c - c->runaway_hyst_c) {
		s->at_target = true;
		s->at_target_c = in->target_c;
	}
	if (!s->at_target || in->temp_c >= in->target_c - c->runaway_hyst_c) {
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

bool tsafe_check(struct tsafe *s, const struct tsafe_input *in)
{
	double v = 0, l = 0;
	enum tsafe_fault f;

	if (s->fault)
		return false;
	f = instant(s, in, &v, &l);
	if (!f)
		f = heating_gain(s, in, &v, &l);
	if (!f)
		f = runaway(s, in, &v, &l);
	if (f) {
		s->fault = f;
		s->value = v;
		s->limit = l;
		return false;
	}
	return true;
}

int tsafe_reset(struct tsafe *s, const struct tsafe_input *in)
{
	double v, l;

	if (instant(s, in, &v, &l) != TSAFE_OK)
		return -EBUSY;
	s->fault = TSAFE_OK;
	s->gain_open = false;
	s->gain_windows = 0;
	s->gain_disarmed = false;
	s->at_target = false;
	s->low_since = 0;
	return 0;
}

enum tsafe_fault tsafe_fault(const struct tsafe *s)
{
	return s->fault;
}

const char *tsafe_describe(const struct tsafe *s, char *buf, size_t len)
{
	switch (s->fault) {
	case TSAFE_OK:
		snprintf(buf, len, "ok");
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
	case TSAFE_NO_HEATING:
		snprintf(buf, len, "heating_gain: rose %.2f degC heating hard, needs gain_c %.2f degC "
			 "per window", s->value, s->limit);
		break;
	case TSAFE_RUNAWAY:
		snprintf(buf, len, "runaway: %.1f degC below target, beyond runaway_hyst_c %.1f degC "
			 "for too long", s->value, s->limit);
		break;
	case TSAFE_DISAGREE:
		snprintf(buf, len, "sensors_disagree: %.1f degC apart, more than disagree_c %.1f degC",
			 s->value, s->limit);
		break;
	case TSAFE_LEASE:
		snprintf(buf, len, "lease: no fresh PID output for %.2f s, lease_ns %.2f s", s->value,
			 s->limit);
		break;
	}
	return buf;
}

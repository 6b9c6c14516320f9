/* SPDX-License-Identifier: MIT */
/* aalr-jitter's words on the command line that are more than one number:
 * cyclictest's durations, the workload, the load. */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <string.h>

#include "aalr_cli.h"
#include "aalr_err.h"
#include "jitter.h"

#define DURATION_WANT "want a duration in [1 s, 7 d]: N seconds, or Ns, Nm, Nh, Nd"

static int64_t unit_ms(char c)
{
	switch (c) {
	case 's': case 'S': return 1000;
	case 'm': case 'M': return 60000;
	case 'h': case 'H': return 3600000;
	case 'd': case 'D': return 86400000;
	default: return 0;
	}
}

int jx_parse_duration_ms(const char *flag, const char *text, int64_t *ms, char *err,
			 size_t errlen)
{
	char num[64], scratch[128];
	size_t n = text ? strlen(text) : 0;
	int64_t unit = 1000;
	double v, v_ms, whole;

	if (!flag || !text || !ms)
		return aalr_fail(err, errlen, -EINVAL, "%s: bad call", flag ? flag : "?");
	if (n == 0 || n >= sizeof(num))
		return aalr_fail(err, errlen, -EINVAL, "%s %s: " DURATION_WANT, flag, text);
	memcpy(num, text, n + 1);
	if (unit_ms(num[n - 1])) {
		unit = unit_ms(num[n - 1]);
		num[n - 1] = '\0';
	}
	/* Any finite number here; the range is the duration's, checked below
	 * in ms so that "1e12" and "9999d" get the same message. */
	if (aalr_cli_parse_double(flag, num, -DBL_MAX, DBL_MAX, &v, scratch, sizeof(scratch)))
		return aalr_fail(err, errlen, -EINVAL, "%s %s: " DURATION_WANT, flag, text);
	v_ms = v * (double)unit;
	if (!(v_ms >= JX_DURATION_MIN_MS && v_ms <= (double)JX_DURATION_MAX_MS))
		return aalr_fail(err, errlen, -ERANGE, "%s %s: " DURATION_WANT, flag, text);
	/* The run is timed to the millisecond; a finer fraction would be
	 * dropped silently. The tolerance absorbs the product's rounding
	 * (1.001 * 1000 is 1000.9999999999999), far below 1 us. */
	whole = round(v_ms);
	if (!(fabs(v_ms - whole) <= 1e-6))
		return aalr_fail(err, errlen, -EINVAL,
				 "%s %s: want whole milliseconds (the run is timed to 1 ms)", flag,
				 text);
	*ms = (int64_t)whole;
	return 0;
}

#define WORKLOAD_WANT "want none, cpu-us:N (N us of busy CPU per step, 1 .. 999999) or servo-sim"

int jx_parse_workload(const char *text, struct jitter_opts *o, char *err, size_t errlen)
{
	char scratch[128];
	int64_t n;

	if (!text || !o)
		return aalr_fail(err, errlen, -EINVAL, "--workload: bad call");
	if (strcmp(text, "none") == 0) {
		o->workload = WORK_NONE;
		o->work_us = 0;
		return 0;
	}
	if (strcmp(text, "servo-sim") == 0) {
		o->workload = WORK_SERVO_SIM;
		o->work_us = 0;
		return 0;
	}
	if (strncmp(text, "cpu-us:", 7) == 0 &&
	    aalr_cli_parse_i64("--workload", text + 7, 1, 999999, &n, scratch, sizeof(scratch)) == 0) {
		o->workload = WORK_CPU;
		o->work_us = n;
		return 0;
	}
	return aalr_fail(err, errlen, -EINVAL, "--workload %s: " WORKLOAD_WANT, text);
}

int jx_parse_load(const char *text, struct jitter_opts *o, char *err, size_t errlen)
{
	static const char *names[] = {[LOAD_NONE] = "none", [LOAD_CPU] = "cpu",
				      [LOAD_MIXED] = "mixed"};

	if (!text || !o)
		return aalr_fail(err, errlen, -EINVAL, "--load: bad call");
	for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++)
		if (strcmp(text, names[i]) == 0) {
			o->load = (int)i;
			return 0;
		}
	return aalr_fail(err, errlen, -EINVAL, "--load %s: want none, cpu or mixed", text);
}

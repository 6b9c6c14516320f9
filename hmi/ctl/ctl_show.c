/* SPDX-License-Identifier: MIT */
/* The readable forms: aligned, units in every line, "-" for what is not
 * known (a NaN never printed as a number). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ctl_internal.h"

double ctl__num(const json_t *o, const char *key)
{
	const json_t *v = json_object_get(o, key);

	return json_is_number(v) ? json_number_value(v) : NAN;
}

const char *ctl__str(const json_t *o, const char *key)
{
	const json_t *v = json_object_get(o, key);

	return json_is_string(v) ? json_string_value(v) : "";
}

static const char *yes(const json_t *o, const char *key)
{
	return json_is_true(json_object_get(o, key)) ? "yes" : "no";
}

/* @v with @decimals and @unit, or "-" when not finite, into @buf. */
static const char *fmt_num(char *buf, size_t len, int decimals, const char *unit, double v)
{
	if (!isfinite(v))
		snprintf(buf, len, "-");
	else
		snprintf(buf, len, "%.*f%s", decimals, v, unit);
	return buf;
}

static void show_zones(const json_t *st)
{
	const json_t *z;
	double melt = ctl__num(st, "melt_c");
	size_t i;

	json_array_foreach(json_object_get(st, "zones"), i, z) {
		double t = ctl__num(z, "temp_c"), target = ctl__num(z, "target_c");
		double left = ctl__num(z, "left_s");
		char a[32], b[32], c[48] = "";

		if (isfinite(left))
			snprintf(c, sizeof(c), " (about %.0f s to it)", left);
		printf("zone %-5d %s degC, target %s%s, %s the melting point (%.2f), duty %.1f %%, "
		       "heater %s, fault %s\n",
		       (int)ctl__num(z, "zone"), fmt_num(a, sizeof(a), 2, "", t),
		       target > 0 ? fmt_num(b, sizeof(b), 2, " degC", target) : "off", c,
		       !isfinite(t) ? "?" : t >= melt ? "above" : "below", melt,
		       ctl__num(z, "duty_permille") / 10.0,
		       json_is_true(json_object_get(z, "heater_on")) ? "on" : "off",
		       ctl__str(z, "fault_name"));
	}
}

static void show_arms(const json_t *st)
{
	const json_t *a;
	size_t i;

	json_array_foreach(json_object_get(st, "arms"), i, a) {
		printf("arm %-6d goal %.1f deg, present %.1f deg, %d mA, hw error 0x%02x, torque "
		       "%s, comm errors %d\n",
		       (int)ctl__num(a, "arm"), ctl__num(a, "goal_deg"), ctl__num(a, "present_deg"),
		       (int)ctl__num(a, "current_ma"), (unsigned)ctl__num(a, "hw_error"),
		       json_is_true(json_object_get(a, "torque_on")) ? "on" : "off",
		       (int)ctl__num(a, "comm_errors"));
	}
}

void ctl__show_status(const json_t *st)
{
	const json_t *rt = json_object_get(st, "rt"), *loop = json_object_get(st, "loop");
	const json_t *stroke = json_object_get(st, "stroke"), *log = json_object_get(st, "log");
	double period_ns = ctl__num(loop, "period_ns");

	const json_t *sw = json_object_get(st, "sweep");

	printf("mode       %s (script running: %s, trials recorded: %d)\n", ctl__str(st, "mode"),
	       yes(st, "script"), (int)ctl__num(st, "trials"));
	if (isfinite(ctl__num(st, "melt_left_s")))
		printf("melting    about %.0f s until every zone is above %.1f degC (the thermal "
		       "model), then %.0f s held\n",
		       ctl__num(st, "melt_left_s"),
		       ctl__num(st, "melt_c") + ctl__num(st, "melted_margin_k"),
		       ctl__num(st, "melted_dwell_s"));
	if (json_is_object(sw))
		printf("sweep      %d of %d trials done, about %.0f s left; now %s\n",
		       (int)ctl__num(sw, "done"), (int)ctl__num(sw, "total"), ctl__num(sw, "left_s"),
		       ctl__str(sw, "label"));
	printf("rt         %s, fault %s%s%s, lease age %d ms, degraded %s\n",
	       ctl__str(loop, "state_name"), ctl__str(loop, "fault_name"),
	       ctl__str(rt, "fault_reason")[0] ? ": " : "", ctl__str(rt, "fault_reason"),
	       (int)ctl__num(rt, "lease_age_ms"), yes(rt, "degraded"));
	printf("loop       %.0f Hz, wake p99 %.0f us, max %.0f us, step p99 %.0f us, max %.0f us, "
	       "overruns %.0f, cycles %.0f\n",
	       period_ns > 0 ? 1e9 / period_ns : 0, ctl__num(loop, "wake_p99_ns") / 1e3,
	       ctl__num(loop, "wake_max_ns") / 1e3, ctl__num(loop, "step_p99_ns") / 1e3,
	       ctl__num(loop, "step_max_ns") / 1e3, ctl__num(loop, "overruns"),
	       ctl__num(loop, "cycles"));
	printf("drops      telemetry %.0f (RT) %.0f (supervisor), events %.0f\n",
	       ctl__num(loop, "telemetry_drops"), ctl__num(st, "telemetry_lost"),
	       ctl__num(loop, "event_drops"));
	printf("stroke     %.1f deg at %.2f Hz, offset %.1f deg, accel %d, %d strokes\n",
	       ctl__num(stroke, "amplitude_deg"), ctl__num(stroke, "freq_hz"),
	       ctl__num(stroke, "offset_deg"), (int)ctl__num(stroke, "accel_reg"),
	       (int)ctl__num(stroke, "strokes"));
	show_zones(st);
	show_arms(st);
	if (json_is_object(log))
		printf("log        %s (%s, %s), %.0f records, %.0f lost\n", ctl__str(log, "dir"),
		       ctl__str(log, "state"), ctl__str(log, "backend"),
		       ctl__num(log, "records_written"), ctl__num(log, "records_lost"));
	else
		printf("log        none\n");
}

void ctl__show_event(const json_t *p)
{
	struct timespec ts;
	struct tm tm;
	char when[16];

	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	strftime(when, sizeof(when), "%H:%M:%S", &tm);
	if (strcmp(ctl__str(p, "source"), "sup") == 0)
		printf("%sZ %s\n", when, ctl__str(p, "text"));
	else
		printf("%sZ rt: event kind %d, seq %.0f, setpoint %.0f\n", when,
		       (int)ctl__num(p, "kind"), ctl__num(p, "seq"), ctl__num(p, "ref_seq"));
}

void ctl__show_trial_header(void)
{
	printf("%5s  %-16s %8s %7s %9s %8s %12s %12s %6s\n", "trial", "label", "amp_deg", "freq_hz",
	       "accel", "off_deg", "truth_mm_s", "pred_mm_s", "faults");
}

void ctl__show_trial(const json_t *t)
{
	char a[32], b[32];

	printf("%5d  %-16.16s %8.1f %7.2f %9.1f %8.1f %12s %12s %6d\n", (int)ctl__num(t, "index"),
	       ctl__str(t, "label")[0] ? ctl__str(t, "label") : "-", ctl__num(t, "amplitude_deg"),
	       ctl__num(t, "freq_hz"), ctl__num(t, "accel_dps2"), ctl__num(t, "offset_deg"),
	       fmt_num(a, sizeof(a), 1, "", ctl__num(t, "speed_truth_mm_s")),
	       fmt_num(b, sizeof(b), 1, "", ctl__num(t, "speed_pred_mm_s")),
	       (int)ctl__num(t, "faults"));
}

void ctl__show_runs(const json_t *r)
{
	const json_t *v;
	const char *cur = ctl__str(r, "current");
	size_t i;

	printf("%s:\n", ctl__str(r, "runs_dir"));
	json_array_foreach(json_object_get(r, "runs"), i, v) {
		const char *name = json_string_value(v);
		size_t nl = strlen(cur), ml = strlen(name);
		bool now = nl >= ml && strcmp(cur + nl - ml, name) == 0 &&
			   (nl == ml || cur[nl - ml - 1] == '/');

		printf("  %s%s\n", name, now ? "   (being written)" : "");
	}
}

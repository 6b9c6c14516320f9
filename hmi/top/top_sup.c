/* SPDX-License-Identifier: MIT */
/* The supervisor's side of `aalr top`: its status, trials and events. */
#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "top_internal.h"

/* At most this many notifications a refresh: a flood cannot hold the view. */
#define EVENTS_PER_REFRESH 64

static const char *event_kind_name(json_int_t kind)
{
	static const char *const names[] = {
		[AALR_EV_FAULT] = "fault",     [AALR_EV_FAULT_CLEARED] = "fault cleared",
		[AALR_EV_RESET_REFUSED] = "reset refused", [AALR_EV_STATE] = "state",
		[AALR_EV_REJECTED] = "setpoint rejected", [AALR_EV_ACCEPTED] = "setpoint accepted",
		[AALR_EV_STROKE] = "stroke",   [AALR_EV_INFO] = "info",
		[AALR_EV_UNREACHABLE] = "target unreachable",
	};

	if (kind > 0 && kind < (json_int_t)(sizeof(names) / sizeof(names[0])) && names[kind])
		return names[kind];
	return "?";
}

int top_sup__event_text(const json_t *params, char *buf, size_t len)
{
	const char *source = json_string_value(json_object_get(params, "source"));
	const json_t *kind = json_object_get(params, "kind");

	if (!json_is_object(params) || !source)
		return -EINVAL;
	if (strcmp(source, "sup") == 0) {
		const char *text = json_string_value(json_object_get(params, "text"));

		if (!text)
			return -EINVAL;
		snprintf(buf, len, "%s", text);
		return 0;
	}
	if (strcmp(source, "rt") != 0 || !json_is_integer(kind))
		return -EINVAL;
	if (json_integer_value(kind) == AALR_EV_STROKE)
		return -ENOENT;
	snprintf(buf, len, "rt: %s (event %" JSON_INTEGER_FORMAT ", setpoint %" JSON_INTEGER_FORMAT
			   ")",
		 event_kind_name(json_integer_value(kind)),
		 json_integer_value(json_object_get(params, "seq")),
		 json_integer_value(json_object_get(params, "ref_seq")));
	return 0;
}

static double num(const json_t *o, const char *key)
{
	return json_number_value(json_object_get(o, key)); /* 0 when absent or null */
}

int top_sup__trial_text(const json_t *trials, char *buf, size_t len, uint32_t *n)
{
	const json_t *t;
	const char *label;
	size_t count;

	if (!json_is_array(trials))
		return -EINVAL;
	count = json_array_size(trials);
	*n = (uint32_t)count;
	if (!count)
		return -ENOENT;
	t = json_array_get(trials, count - 1);
	if (!json_is_object(t))
		return -EINVAL;
	label = json_string_value(json_object_get(t, "label"));
	snprintf(buf, len,
		 "#%" JSON_INTEGER_FORMAT " %s  amplitude %.1f deg  freq %.2f Hz  accel %.0f deg/s2"
		 "  offset %.1f deg  speed %.1f mm/s (predicted %.1f)  faults %" JSON_INTEGER_FORMAT,
		 json_integer_value(json_object_get(t, "index")), label && label[0] ? label : "-",
		 num(t, "amplitude_deg"), num(t, "freq_hz"), num(t, "accel_dps2"),
		 num(t, "offset_deg"), num(t, "speed_truth_mm_s"), num(t, "speed_pred_mm_s"),
		 json_integer_value(json_object_get(t, "faults")));
	return 0;
}

/* A number member in 0 .. TOP_SUP_MAX_S: 1 and *@out; 0 when null or
 * absent; -EINVAL for anything else. */
static int seconds(const json_t *o, const char *key, double *out)
{
	const json_t *j = json_object_get(o, key);
	double v;

	if (!j || json_is_null(j))
		return 0;
	if (!json_is_number(j))
		return -EINVAL;
	v = json_number_value(j);
	if (!(v >= 0 && v <= TOP_SUP_MAX_S))
		return -EINVAL;
	*out = v;
	return 1;
}

/* A whole count member in 0 .. TOP_SUP_MAX_TRIALS: 0 and *@out, or -EINVAL. */
static int count(const json_t *o, const char *key, uint32_t *out)
{
	const json_t *j = json_object_get(o, key);
	json_int_t v;

	if (!json_is_integer(j))
		return -EINVAL;
	v = json_integer_value(j);
	if (!(v >= 0 && v <= (json_int_t)TOP_SUP_MAX_TRIALS))
		return -EINVAL;
	*out = (uint32_t)v;
	return 0;
}

static int sweep_part(const json_t *sw, struct aalr_top_sup *v)
{
	const char *label = json_string_value(json_object_get(sw, "label"));
	uint32_t done, total;
	double left;

	v->sweep = false;
	if (!sw || json_is_null(sw))
		return 0;
	if (!json_is_object(sw) || count(sw, "done", &done) || count(sw, "total", &total) ||
	    !(total >= 1 && done <= total) || seconds(sw, "left_s", &left) != 1 || !label)
		return -EINVAL;
	v->sweep = true;
	v->sweep_done = done;
	v->sweep_total = total;
	v->sweep_left_s = left;
	snprintf(v->sweep_label, sizeof(v->sweep_label), "%s", label);
	return 0;
}

int top_sup__progress(const json_t *status, struct aalr_top_sup *v)
{
	const json_t *zones = json_object_get(status, "zones");
	bool bad = sweep_part(json_object_get(status, "sweep"), v) != 0 || !json_is_object(status);
	int rc;

	for (unsigned z = 0; z < AALR_ABI_MAX_ZONES; z++) {
		const json_t *zo = json_array_get(zones, z);

		rc = zo ? seconds(zo, "left_s", &v->zone_left_s[z]) : 0;
		v->has_zone_left[z] = rc == 1;
		bad = bad || rc < 0 || (zo && !json_is_object(zo));
	}
	if (zones && !json_is_array(zones))
		bad = true;
	rc = seconds(status, "melt_left_s", &v->melt_left_s);
	v->has_melt_left = rc == 1;
	bad = bad || rc < 0;
	rc = seconds(status, "melted_dwell_s", &v->melt_dwell_s);
	v->has_melt_dwell = rc == 1;
	bad = bad || rc < 0;
	return bad ? -EINVAL : 0;
}

void top_sup__init(struct top_sup *s, const char *path)
{
	memset(s, 0, sizeof(*s));
	snprintf(s->path, sizeof(s->path), "%s", path);
}

static void drop(struct top_sup *s)
{
	sup_sock_client_close(s->calls);
	sup_sock_client_close(s->events);
	s->calls = s->events = NULL;
	s->view.up = false;
	s->view.script = false;
	s->view.mode[0] = '\0';
}

/* A line clipped to the screen's width is all the reader needs. */
static __attribute__((format(printf, 2, 3))) void why(struct top_sup *s, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	(void)vsnprintf(s->view.why, sizeof(s->view.why), fmt, ap);
	va_end(ap);
}

static void why_not(struct top_sup *s, int rc)
{
	drop(s);
	if (rc == -ENOENT)
		why(s, "aalr-supervisor is not running (no socket at %s): start it with "
			 "aalr-supervisor --config FILE", s->path);
	else if (rc == -ECONNREFUSED)
		why(s, "aalr-supervisor is not running (nobody listens at %s)", s->path);
	else if (rc == -EACCES)
		why(s, "aalr-supervisor: %s: permission denied (its socket_group)", s->path);
	else
		why(s, "aalr-supervisor at %s: %s", s->path, strerror(-rc));
}

static int connect_both(struct top_sup *s)
{
	json_t *p, *r = NULL;
	char err[256];
	int rc;

	rc = sup_sock_client_open(&s->calls, s->path, TOP_SUP_CALL_MS, err, sizeof(err));
	if (rc)
		return rc;
	rc = sup_sock_client_open(&s->events, s->path, TOP_SUP_CALL_MS, err, sizeof(err));
	if (rc)
		return rc;
	p = json_pack("{s:s}", "topic", "events");
	rc = p ? sup_sock_client_call(s->events, "subscribe", p, TOP_SUP_CALL_MS, &r, NULL)
	       : -ENOMEM;
	json_decref(p);
	json_decref(r);
	s->need_trials = true;
	return rc;
}

static int drain_events(struct top_sup *s)
{
	char text[AALR_TOP_COLS];

	for (int i = 0; i < EVENTS_PER_REFRESH; i++) {
		json_t *msg = NULL;
		const char *method;
		int rc = sup_sock_client_read(s->events, 0, &msg);

		if (rc == -ETIMEDOUT)
			return 0;
		if (rc == -EPROTO)
			continue;
		if (rc)
			return rc;
		method = json_string_value(json_object_get(msg, "method"));
		if (method && strcmp(method, "events") == 0 &&
		    top_sup__event_text(json_object_get(msg, "params"), text, sizeof(text)) == 0) {
			aalr_top_sup_event(&s->view, text);
			if (strncmp(text, "trial ", 6) == 0 || strncmp(text, "script: ", 8) == 0)
				s->need_trials = true;
		}
		json_decref(msg);
	}
	return 0;
}

static int ask_status(struct top_sup *s)
{
	json_t *r = NULL;
	const char *mode;
	int rc = sup_sock_client_call(s->calls, "status", NULL, TOP_SUP_CALL_MS, &r, NULL);

	if (rc)
		return rc;
	mode = json_string_value(json_object_get(r, "mode"));
	snprintf(s->view.mode, sizeof(s->view.mode), "%s", mode ? mode : "?");
	s->view.script = json_is_true(json_object_get(r, "script"));
	(void)top_sup__progress(r, &s->view); /* a part out of shape is not shown */
	json_decref(r);
	return 0;
}

static int ask_trials(struct top_sup *s)
{
	json_t *r = NULL;
	int rc = sup_sock_client_call(s->calls, "trials", NULL, TOP_SUP_CALL_MS, &r, NULL);

	if (rc)
		return rc;
	s->view.last_trial[0] = '\0';
	(void)top_sup__trial_text(r, s->view.last_trial, sizeof(s->view.last_trial),
				  &s->view.trials);
	json_decref(r);
	s->need_trials = false;
	return 0;
}

void top_sup__refresh(struct top_sup *s, int64_t now_ns)
{
	int rc;

	if (!s->calls) {
		if (now_ns < s->retry_ns)
			return;
		s->retry_ns = now_ns + TOP_SUP_RETRY_NS;
		rc = connect_both(s);
		if (rc) {
			why_not(s, rc);
			return;
		}
	}
	rc = drain_events(s);
	if (!rc)
		rc = ask_status(s);
	if (!rc && s->need_trials)
		rc = ask_trials(s);
	if (rc) {
		drop(s);
		why(s, "aalr-supervisor at %s went away: %s", s->path,
		    rc == -ECONNRESET ? "closed the connection" : strerror(-rc));
		s->retry_ns = now_ns + TOP_SUP_RETRY_NS;
		return;
	}
	s->view.up = true;
	s->view.why[0] = '\0';
}

void top_sup__close(struct top_sup *s)
{
	sup_sock_client_close(s->calls);
	sup_sock_client_close(s->events);
	s->calls = s->events = NULL;
}

/* SPDX-License-Identifier: MIT */
/* The commands: one call each, or a call and then a bounded wait (mode,
 * run --follow, log). */
#include <errno.h>
#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "ctl_internal.h"

/* Profile Acceleration's unit, deg/s^2 (the XW540's 214.577 rev/min^2;
 * supervisor/app's SUP_APP_ACCEL_REG_DPS2): the socket takes deg/s^2. */
#define ACCEL_REG_DPS2 21.4577
#define SCRIPT_MAX_BYTES (1024 * 1024)
#define POLL_MS 250

static json_t *params_of(const struct ctl *g)
{
	const char *c = g->cmd;

	if (strcmp(c, "row") == 0) {
		json_t *p = json_pack("{s:f, s:f}", "amplitude", g->amplitude_deg, "freq", g->freq_hz);

		if (p && g->have_accel)
			json_object_set_new(p, "accel", json_real(g->accel_reg * ACCEL_REG_DPS2));
		if (p && g->have_offset)
			json_object_set_new(p, "offset", json_real(g->offset_deg));
		return p;
	}
	if (strcmp(c, "heat") == 0) {
		double t = strcmp(g->operand, "off") == 0 ? 0 : strtod(g->operand, NULL);

		return g->zone ? json_pack("{s:i, s:f}", "zone", (int)g->zone, "target_c", t)
			       : json_pack("{s:s, s:f}", "zone", "all", "target_c", t);
	}
	return NULL;
}

static void show_simple(const struct ctl *g, const json_t *r)
{
	const char *c = g->cmd;

	if (strcmp(c, "status") == 0) {
		ctl__show_status(r);
	} else if (strcmp(c, "runs") == 0) {
		ctl__show_runs(r);
	} else if (strcmp(c, "heat") == 0) {
		double t = ctl__num(r, "target_c");

		if (t == 0)
			printf("heat: off (zone mask 0x%x)\n", (unsigned)ctl__num(r, "zone_mask"));
		else
			printf("heat: %.2f degC (zone mask 0x%x)\n", t,
			       (unsigned)ctl__num(r, "zone_mask"));
	} else if (strcmp(c, "abort") == 0) {
		printf("abort: the script is aborted\n");
	} else {
		printf("%s: accepted, mode %s\n", c, ctl__str(r, "mode"));
	}
}

int ctl__simple(struct ctl *g)
{
	json_t *r = NULL;
	int rc = ctl__connect(g, &g->c);

	if (rc)
		return rc;
	rc = ctl__call(g, g->c, g->cmd, params_of(g), &r);
	if (!rc) {
		if (g->json)
			rc = ctl__print_json(r);
		else
			show_simple(g, r);
	}
	json_decref(r);
	sup_sock_client_close(g->c);
	return rc;
}

/* ---- mode ---- */

/* The coldest zone's temperature, degC (NaN: none reads). */
static double coldest_c(const json_t *st)
{
	const json_t *zones = json_object_get(st, "zones"), *z;
	double m = NAN;
	size_t i;

	json_array_foreach(zones, i, z) {
		double t = ctl__num(z, "temp_c");

		if (isfinite(t) && !(t >= m))
			m = t;
	}
	return m;
}

/* The heating line: every zone against the target, and the time left:
 * the supervisor's thermal model's (melt_left_s), or without one the rate
 * the coldest zone rose since the last line. */
struct heat_rate {
	int64_t t0_ns;
	double c0;
};

static void progress(const json_t *st, const char *mode, struct heat_rate *hr)
{
	const json_t *zones = json_object_get(st, "zones"), *z;
	double melt = ctl__num(st, "melt_c"), want = melt + ctl__num(st, "melted_margin_k");
	double cold = coldest_c(st);
	int64_t now = ctl__now_ns();
	char line[256];
	size_t n = 0, i;

	n += (size_t)snprintf(line, sizeof(line), "%s:", mode);
	json_array_foreach(zones, i, z) {
		if (n < sizeof(line))
			n += (size_t)snprintf(line + n, sizeof(line) - n, " %.1f",
					      ctl__num(z, "temp_c"));
	}
	if (strcmp(mode, "to_aquatic") == 0) {
		double rate = NAN, model = ctl__num(st, "melt_left_s");

		if (hr->t0_ns && now > hr->t0_ns + 2000000000LL)
			rate = (cold - hr->c0) / ((double)(now - hr->t0_ns) / 1e9);
		if (n < sizeof(line) && isfinite(model))
			n += (size_t)snprintf(line + n, sizeof(line) - n,
					      " degC, melted at %.1f: about %.0f s left (model)", want,
					      model);
		else if (n < sizeof(line) && isfinite(rate) && rate > 0 && cold < want)
			n += (size_t)snprintf(line + n, sizeof(line) - n,
					      " degC, melted at %.1f: about %.0f s left", want,
					      (want - cold) / rate);
		else if (n < sizeof(line))
			n += (size_t)snprintf(line + n, sizeof(line) - n, " degC, melted at %.1f",
					      want);
		if (!hr->t0_ns || now > hr->t0_ns + 10000000000LL) {
			hr->t0_ns = now;
			hr->c0 = cold;
		}
	} else if (strncmp(mode, "to_aerial", 9) == 0 && n < sizeof(line)) {
		(void)snprintf(line + n, sizeof(line) - n, " degC, freezing below %.1f", melt);
	}
	aalr_cli_progress("%s", line);
}

/* Where a transition to @want may still go; false: it ended elsewhere. */
static bool on_the_way(const char *mode, const char *want)
{
	if (strcmp(want, "aquatic") == 0)
		return strcmp(mode, "to_aquatic") == 0;
	return strncmp(mode, "to_aerial", 9) == 0 || strcmp(mode, "start") == 0;
}

static int mode_result(struct ctl *g, const json_t *st, const char *mode, bool ok,
		       double waited_s)
{
	if (g->json) {
		json_t *j = json_pack("{s:s, s:s, s:b, s:f}", "mode", mode, "requested",
				      g->operand, "ok", ok, "waited_s", waited_s);
		int rc = j ? ctl__print_json(j) : 1;

		json_decref(j);
		if (rc)
			return rc;
	}
	if (ok) {
		if (!g->json)
			printf("mode: %s (after %.1f s)\n", mode, waited_s);
		return 0;
	}
	{
		const json_t *rt = json_object_get(st, "rt");
		const char *why = ctl__str(rt, "fault_reason");

		return aalr_cli_fail("mode %s: the machine is in %s%s%s", g->operand, mode,
				     why[0] ? ": " : "", why);
	}
}

int ctl__mode(struct ctl *g)
{
	int64_t t0 = ctl__now_ns(), deadline = g->timeout_set ? t0 + g->timeout_ms * 1000000LL : 0;
	struct heat_rate hr = {0};
	json_t *r = NULL, *st = NULL;
	int rc = ctl__connect(g, &g->c);

	if (rc)
		return rc;
	rc = ctl__call(g, g->c, "mode", json_pack("{s:s}", "mode", g->operand), &r);
	json_decref(r);
	while (!rc) {
		const char *mode;
		double waited = (double)(ctl__now_ns() - t0) / 1e9;

		rc = ctl__call(g, g->c, "status", NULL, &st);
		if (rc)
			break;
		mode = ctl__str(st, "mode");
		if (strcmp(mode, g->operand) == 0 || !on_the_way(mode, g->operand)) {
			aalr_cli_progress_end();
			rc = mode_result(g, st, mode, strcmp(mode, g->operand) == 0, waited);
			break;
		}
		progress(st, mode, &hr);
		if (deadline && ctl__left_ms(deadline, POLL_MS) == 0) {
			aalr_cli_progress_end();
			rc = aalr_cli_fail("mode %s: still %s after %.1f s (--timeout); the "
					   "transition goes on", g->operand, mode, waited);
			break;
		}
		json_decref(st);
		st = NULL;
		usleep((useconds_t)ctl__left_ms(deadline, POLL_MS) * 1000u);
	}
	json_decref(st);
	sup_sock_client_close(g->c);
	return rc;
}

/* ---- run ---- */

static int read_script(const char *path, char **text, char *err, size_t errlen)
{
	FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
	size_t n = 0;
	char *buf;

	if (!f) {
		snprintf(err, errlen, "%s: %s", path, strerror(errno));
		return -1;
	}
	buf = malloc(SCRIPT_MAX_BYTES + 1);
	if (buf)
		n = fread(buf, 1, SCRIPT_MAX_BYTES + 1, f);
	if (!buf || ferror(f) || n > SCRIPT_MAX_BYTES || memchr(buf, '\0', n)) {
		snprintf(err, errlen, "%s: %s", path,
			 !buf	       ? strerror(ENOMEM)
			 : ferror(f)   ? strerror(EIO)
			 : n > SCRIPT_MAX_BYTES ? "longer than 1 MiB"
						: "not text (a NUL byte)");
		free(buf);
		if (f != stdin)
			fclose(f);
		return -1;
	}
	if (f != stdin)
		fclose(f);
	buf[n] = '\0';
	*text = buf;
	return 0;
}

/* The script's name the supervisor's folder and errors carry. */
static void script_name(const char *path, char *name, size_t len)
{
	char copy[4096];

	if (strcmp(path, "-") == 0) {
		snprintf(name, len, "stdin.lua");
		return;
	}
	snprintf(copy, sizeof(copy), "%s", path);
	snprintf(name, len, "%.63s", basename(copy));
}

/* The trials recorded since @*seen (the status' running count): printed,
 * *seen moved on. Over the second connection, so no event is lost. */
static int print_new_trials(struct ctl *g, struct sup_sock_client *c, uint64_t *seen)
{
	json_t *st = NULL, *arr = NULL, *t;
	uint64_t now;
	size_t n, i;
	int rc = ctl__call(g, c, "status", NULL, &st);
	const json_t *sw;

	if (rc)
		return rc;
	now = (uint64_t)ctl__num(st, "trials");
	if (now <= *seen) {
		json_decref(st);
		return 0;
	}
	rc = ctl__call(g, c, "trials", NULL, &arr);
	if (rc) {
		json_decref(st);
		return rc;
	}
	n = json_array_size(arr);
	json_array_foreach(arr, i, t) {
		if (i + (now - *seen) < n)
			continue;
		if (g->json)
			rc = rc ? rc : ctl__print_json(t);
		else
			ctl__show_trial(t);
	}
	/* where the sweep is (the status was read before the trials: it may lag
	 * them by the one that just ended, never run ahead) */
	sw = json_object_get(st, "sweep");
	if (!g->json && json_is_object(sw))
		printf("       sweep: %d of %d trials done, about %.0f s left; next %s\n",
		       (int)ctl__num(sw, "done"), (int)ctl__num(sw, "total"), ctl__num(sw, "left_s"),
		       ctl__str(sw, "label"));
	json_decref(st);
	json_decref(arr);
	*seen = now;
	return rc;
}

/* Follow until "script: done" (0) or "script: aborted" (1). */
static int follow(struct ctl *g, struct sup_sock_client *sub, struct sup_sock_client *c,
		  uint64_t seen)
{
	int64_t deadline = g->timeout_set ? ctl__now_ns() + g->timeout_ms * 1000000LL : 0;

	if (!g->json)
		ctl__show_trial_header();
	for (;;) {
		json_t *msg = NULL;
		const char *text;
		int left = ctl__left_ms(deadline, 1000), rc;

		if (deadline && left == 0)
			return aalr_cli_fail("run: still running after %.3g s (--timeout); it goes "
					     "on (aalr abort stops it)", g->timeout_ms / 1000.0);
		rc = sup_sock_client_read(sub, left, &msg);
		if (rc == -ETIMEDOUT)
			continue;
		if (rc)
			return aalr_cli_fail("run: the events: %s", rc == -ECONNRESET
						 ? "aalr-supervisor closed the connection"
						 : strerror(-rc));
		text = ctl__str(json_object_get(msg, "params"), "text");
		if (strncmp(text, "trial: ", 7) == 0)
			rc = print_new_trials(g, c, &seen);
		if (!rc && (strncmp(text, "script: done: ", 14) == 0 ||
			    strncmp(text, "script: aborted: ", 17) == 0)) {
			bool done = text[8] == 'd';

			rc = print_new_trials(g, c, &seen);
			if (!rc && g->json) {
				json_t *j = json_pack("{s:s, s:s}", "script",
						      done ? "done" : "aborted", "text", text);

				rc = j ? ctl__print_json(j) : 1;
				json_decref(j);
			} else if (!rc && done) {
				printf("%s\n", text);
			}
			if (!rc && !done)
				rc = aalr_cli_fail("run: %s", text + 8);
			json_decref(msg);
			return rc;
		}
		json_decref(msg);
		if (rc)
			return rc;
	}
}

int ctl__run(struct ctl *g)
{
	bool follow_it = g->follow || isatty(STDOUT_FILENO);
	struct sup_sock_client *sub = NULL;
	json_t *r = NULL;
	char err[512], name[64];
	char *text = NULL;
	uint64_t seen = 0;
	int rc;

	if (read_script(g->operand, &text, err, sizeof(err)) != 0)
		return aalr_cli_fail("run: %s", err);
	script_name(g->operand, name, sizeof(name));
	rc = ctl__connect(g, &g->c);
	if (!rc && follow_it) {
		rc = ctl__connect(g, &sub);
		if (!rc)
			rc = ctl__call(g, sub, "subscribe", json_pack("{s:s}", "topic", "events"), &r);
		json_decref(r);
		r = NULL;
		if (!rc)
			rc = ctl__call(g, g->c, "status", NULL, &r);
		seen = rc ? 0 : (uint64_t)ctl__num(r, "trials");
		json_decref(r);
		r = NULL;
	}
	if (!rc)
		rc = ctl__call(g, g->c, "run", json_pack("{s:s, s:s}", "text", text, "name", name),
			       &r);
	free(text);
	if (!rc && !follow_it) {
		if (g->json)
			rc = ctl__print_json(r);
		else
			printf("run: %s started\n", name);
	} else if (!rc) {
		if (!g->json)
			printf("run: %s started\n", name);
		rc = follow(g, sub, g->c, seen);
	}
	json_decref(r);
	sup_sock_client_close(sub);
	sup_sock_client_close(g->c);
	return rc;
}

/* ---- log ---- */

int ctl__log(struct ctl *g)
{
	int64_t deadline = g->timeout_set ? ctl__now_ns() + g->timeout_ms * 1000000LL : 0;
	json_t *r = NULL;
	uint64_t n = 0;
	int rc = ctl__connect(g, &g->c);

	if (!rc)
		rc = ctl__call(g, g->c, "subscribe", json_pack("{s:s}", "topic", "events"), &r);
	json_decref(r);
	while (!rc && (!g->count || n < g->count)) {
		json_t *msg = NULL;
		int left = ctl__left_ms(deadline, 1000);

		if (deadline && left == 0)
			break; /* --timeout: the following ends, as asked */
		rc = sup_sock_client_read(g->c, left, &msg);
		if (rc == -ETIMEDOUT) {
			rc = 0;
			continue;
		}
		if (rc) {
			rc = aalr_cli_fail("log: %s", rc == -ECONNRESET
							      ? "aalr-supervisor closed the connection"
							      : strerror(-rc));
			break;
		}
		if (json_object_get(msg, "params") && !json_object_get(msg, "id")) {
			if (g->json)
				rc = ctl__print_json(json_object_get(msg, "params"));
			else
				ctl__show_event(json_object_get(msg, "params"));
			n++;
		}
		json_decref(msg);
	}
	sup_sock_client_close(g->c);
	return rc;
}

/* ---- trials ---- */

/* The folder: a path as given, else a name in the supervisor's runs_dir
 * (default its "latest" link, else the last name), which the supervisor
 * names as an absolute path. */
static int run_folder(struct ctl *g, char *path, size_t len)
{
	json_t *r = NULL, *runs;
	const char *dir;
	size_t n;
	int rc;

	if (g->operand && strchr(g->operand, '/')) {
		snprintf(path, len, "%s", g->operand);
		return 0;
	}
	rc = ctl__connect(g, &g->c);
	if (!rc)
		rc = ctl__call(g, g->c, "runs", NULL, &r);
	sup_sock_client_close(g->c);
	if (rc)
		return rc;
	dir = ctl__str(r, "runs_dir");
	runs = json_object_get(r, "runs");
	n = json_array_size(runs);
	/* relative to the supervisor's working directory, not ours: reading
	 * it here could show another folder's trials */
	if (dir[0] != '/')
		rc = aalr_cli_fail("trials: the supervisor's runs_dir '%s' is not absolute (an "
				   "older aalr-supervisor?): give the run folder's path",
				   dir);
	else if (g->operand) {
		snprintf(path, len, "%s/%s", dir, g->operand);
	} else {
		snprintf(path, len, "%s/latest", dir);
		if (access(path, F_OK) != 0 && n)
			snprintf(path, len, "%s/%s", dir,
				 json_string_value(json_array_get(runs, n - 1)));
		else if (access(path, F_OK) != 0)
			rc = aalr_cli_fail("trials: no run folder in %s", dir);
	}
	json_decref(r);
	return rc;
}

int ctl__trials(struct ctl *g)
{
	char path[4200], csv[4300], err[512];
	json_t *arr = NULL, *t;
	size_t i;
	int rc = run_folder(g, path, sizeof(path));

	if (rc)
		return rc;
	snprintf(csv, sizeof(csv), "%s/trials.csv", path);
	if (ctl__trials_csv(csv, &arr, err, sizeof(err)) != 0)
		return aalr_cli_fail("trials: %s", err);
	if (g->json) {
		json_t *j = json_pack("{s:s, s:O}", "run", path, "trials", arr);

		rc = j ? ctl__print_json(j) : 1;
		json_decref(j);
	} else {
		printf("%s: %zu trial(s)\n", path, json_array_size(arr));
		ctl__show_trial_header();
		json_array_foreach(arr, i, t) ctl__show_trial(t);
	}
	json_decref(arr);
	return rc;
}

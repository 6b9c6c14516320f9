/* SPDX-License-Identifier: MIT */
/*
 * aalr-model sweep, point and force: the coupled robot (models/swim) offline.
 *
 * Every run starts from rest at the start of a power stroke and lasts
 * max(6 cycles, 5 s) unless --duration says otherwise; speeds are the mean
 * over the last two cycles (models.md section 9). The model is
 * deterministic: repetitions (--reps, for scripts written for the rig's five)
 * agree exactly.
 *
 * Every stroke is checked against the controller's envelope (rt/ctl/
 * envelope.h, the limits aalr-rt and the supervisor row within) before
 * anything runs: the model answers only for strokes the robot would row.
 * The one-flag limits are the flags' ranges; what the envelope refuses for a
 * combination (the faster stroke's mean speed) names the flags together.
 */
#include <errno.h>
#include <stddef.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_cli.h"
#include "envelope.h"
#include "model_tool.h"
#include "swim.h"

#define MAX_POINTS 64

/* What the three commands share. */
struct common {
	struct swim_config c;
	struct envelope env;
	double accel_reg;
	double duration_s; /* 0: the default length */
	bool json;
	const char *trace;
	double trace_ms;
	int params; /* --param given: the model is not the calibrated one */
};

/* Model parameters a calibration study may change: --param NAME=VALUE. */
struct tunable {
	const char *name;
	const char *what;
	double lo, hi;
	size_t off; /* in struct swim_config */
};

#define T(n, w, l, h, f) {n, w, l, h, offsetof(struct swim_config, f)}
static const struct tunable tunables[] = {
	T("kappa_recovery", "folded paddle's area fraction (0.36)", 0, 1, hydro.kappa_recovery),
	T("switch_hold_s", "paddle hold after a reversal (0.01)", 0, 1, hydro.switch_hold_s),
	T("switch_ramp_s", "paddle ramp after the hold (0.09)", 0, 1, hydro.switch_ramp_s),
	T("cn", "normal force coefficient C_n (0.6)", 0, 5, hydro.cn),
	T("link_width_m", "link width h (0.030)", 0, 0.2, hydro.link_width_m),
	T("paddle_len_m", "paddle length L (0.090)", 0, 0.5, hydro.paddle_len_m),
	T("paddle_width_m", "paddle width W (0.060)", 0, 0.5, hydro.paddle_width_m),
	T("drag_area_m2", "body drag area C_dA (0.12)", 0, 2, bodyp.surge.drag_area_m2),
	T("added_mass", "added-mass coefficient C_a (0.6)", 0, 5, bodyp.surge.added_mass_coef),
	T("mass_kg", "robot mass (2.2)", 0.1, 20, bodyp.surge.mass_kg),
	T("coulomb_n", "rail friction F_c (0)", 0, 10, bodyp.surge.coulomb_n),
	T("supply_v", "servo supply (12)", 6, 16.8, servo.supply_v),
	T("p_gain", "Position P Gain register (800)", 1, 16383, servo.p_gain),
	T("kc", "cable ratio k_c, y per servo angle (1)", 0.1, 3, kc),
};
#undef T

/* The names, for --param help and the one-line refusal. */
static void param_names(char *buf, size_t len)
{
	size_t used = 0;

	buf[0] = '\0';
	for (size_t i = 0; i < sizeof(tunables) / sizeof(tunables[0]) && used < len; i++)
		used += (size_t)snprintf(buf + used, len - used, "%s%s", i ? ", " : "", tunables[i].name);
}

/* 0 set; 1 "help" printed (exit 0); -1 refused (said). */
static int set_param(struct swim_config *c, const char *arg)
{
	const char *eq = strchr(arg, '=');
	char names[400];

	if (!strcmp(arg, "help")) {
		printf("--param NAME=VALUE, the model's parameters a calibration study may change:\n");
		for (size_t i = 0; i < sizeof(tunables) / sizeof(tunables[0]); i++)
			printf("  %-15s %s, in [%g, %g]\n", tunables[i].name, tunables[i].what, tunables[i].lo,
			       tunables[i].hi);
		return 1;
	}
	for (size_t i = 0; eq && i < sizeof(tunables) / sizeof(tunables[0]); i++) {
		const struct tunable *t = &tunables[i];

		if (strlen(t->name) != (size_t)(eq - arg) || strncmp(arg, t->name, (size_t)(eq - arg)) != 0)
			continue;
		char opt[48];

		snprintf(opt, sizeof(opt), "param %s", t->name);
		return model_number(opt, eq + 1, t->lo, t->hi, (double *)((char *)c + t->off)) ? 0 : -1;
	}
	param_names(names, sizeof(names));
	aalr_cli_usage("--param %s: want NAME=VALUE, NAME one of %s (--param help)", arg, names);
	return -1;
}

enum { O_AMP = 1000, O_FREQ, O_ACCEL, O_OFFSET, O_REPS, O_DURATION, O_CSV, O_JSON, O_BODY, O_TRACE,
       O_TRACE_MS, O_DT, O_PARAM, O_HELP = 'h', O_VERSION = 2000 };

/* A value or LO:HI:STEP, each in [lo, hi]; at most MAX_POINTS values. A
 * refusal names the whole text, whichever part is wrong. */
static int range(const char *opt, const char *s, double lo, double hi, double *v, int *n)
{
	char buf[96], flag[32], err[160], *p[3] = {NULL, NULL, NULL};
	double a, b, st;
	int k = 0;

	snprintf(flag, sizeof(flag), "--%s", opt);
	if (strlen(s) >= sizeof(buf)) {
		aalr_cli_usage("--%s %.40s...: too long", opt, s);
		return -1;
	}
	strcpy(buf, s);
	for (char *t = buf; k < 3; k++) {
		p[k] = t;
		t = strchr(t, ':');
		if (!t)
			break;
		*t++ = '\0';
	}
	if (k == 0) {
		if (!model_number(opt, s, lo, hi, &v[0]))
			return -1;
		*n = 1;
		return 0;
	}
	if (k != 2 || strchr(p[2], ':')) {
		aalr_cli_usage("--%s %s: want a value or LO:HI:STEP", opt, s);
		return -1;
	}
	if (aalr_cli_parse_double(flag, p[0], lo, hi, &a, err, sizeof(err)) != 0 ||
	    aalr_cli_parse_double(flag, p[1], lo, hi, &b, err, sizeof(err)) != 0) {
		aalr_cli_usage("--%s %s: want LO:HI:STEP with LO and HI numbers in [%g, %g]", opt, s, lo, hi);
		return -1;
	}
	if (aalr_cli_parse_double(flag, p[2], -INFINITY, INFINITY, &st, err, sizeof(err)) != 0 ||
	    !isfinite(st)) {
		aalr_cli_usage("--%s %s: want LO:HI:STEP with STEP a number > 0", opt, s);
		return -1;
	}
	if (!(st > 0)) {
		aalr_cli_usage("--%s %s: the step must be > 0", opt, s);
		return -1;
	}
	if (!(b >= a)) {
		aalr_cli_usage("--%s %s: want LO <= HI", opt, s);
		return -1;
	}
	double cnt = floor((b - a) / st + 1e-9) + 1;

	if (!(cnt <= MAX_POINTS)) {
		aalr_cli_usage("--%s %s: %.0f values, want at most %d", opt, s, cnt, MAX_POINTS);
		return -1;
	}
	*n = (int)cnt;
	for (int i = 0; i < *n; i++)
		v[i] = round((a + i * st) * 1e9) / 1e9; /* 0.3 + 4 * 0.1 prints as 0.7 */
	return 0;
}

/* One stroke against the envelope (the same check the controller makes), or
 * the usage error naming the flags: 0 or -1. */
static int stroke_allowed(const struct common *m, const struct stroke_params *p)
{
	struct stroke_plan plan;
	const char *why = NULL;
	int ret = envelope_check_stroke(&m->env, p, &why);

	if (ret == 0)
		return 0;
	if (ret == -ERANGE && stroke_plan(p, &plan, NULL) == 0) {
		double shorter = fmin(plan.power.duration_s, plan.recovery.duration_s);

		if (!(p->amplitude_deg <= m->env.mean_speed_max_dps * shorter)) {
			aalr_cli_usage("--amplitude %g with --freq %g and --offset %g: the %s stroke (%.3f s) "
				       "needs %.0f deg/s, above the %.0f deg/s the servo can hold (the "
				       "controller's envelope refuses it)",
				       p->amplitude_deg, p->freq_hz, p->offset_deg,
				       plan.power.duration_s <= plan.recovery.duration_s ? "power" : "recovery",
				       shorter, p->amplitude_deg / shorter, m->env.mean_speed_max_dps);
			return -1;
		}
	}
	aalr_cli_usage("--amplitude %g --freq %g --offset %g: %s", p->amplitude_deg, p->freq_hz,
		       p->offset_deg, why ? why : "refused by the controller's envelope");
	return -1;
}

/* The options every command takes; 1 handled, 0 not ours, -1 bad (said),
 * 2 a help printed (exit 0). */
static int common_opt(struct common *m, int ch, const char *arg)
{
	double v;

	switch (ch) {
	case O_ACCEL:
		if (!model_number("accel", arg, 0, m->env.accel_reg_max, &v))
			return -1;
		if (!(v == floor(v) && (v == 0 || v >= m->env.accel_reg_min))) {
			aalr_cli_usage("--accel %s: want 0 (constant speed) or a Profile Acceleration register "
				       "value, a whole number in [%u, %u]",
				       arg, m->env.accel_reg_min, m->env.accel_reg_max);
			return -1;
		}
		m->accel_reg = v;
		m->c.stroke.accel_dps2 = stroke_accel_from_reg((uint32_t)v);
		return 1;
	case O_OFFSET:
		return model_number("offset", arg, m->env.offset_min_deg, m->env.offset_max_deg,
				    &m->c.stroke.offset_deg)
			       ? 1
			       : -1;
	case O_DURATION:
		return model_number("duration", arg, 1, 3600, &m->duration_s) ? 1 : -1;
	case O_DT:
		return model_number("dt", arg, 0.0001, 0.01, &m->c.dt_s) ? 1 : -1;
	case O_JSON:
		m->json = true;
		return 1;
	case O_PARAM:
		switch (set_param(&m->c, arg)) {
		case 0: m->params++; return 1;
		case 1: return 2;
		default: return -1;
		}
	case O_TRACE:
		m->trace = arg;
		return 1;
	case O_TRACE_MS:
		return model_number("trace-ms", arg, 1, 1000, &m->trace_ms) ? 1 : -1;
	}
	return 0;
}

static int cycles_for(const struct common *m, double f)
{
	if (!(m->duration_s > 0))
		return 0; /* the default length */
	int n = (int)lround(m->duration_s * f);

	return n < 2 ? 2 : n;
}

static int run_one(const struct common *m, const struct swim_run_opts *o, struct swim_result *r)
{
	const char *why = NULL;

	if (swim_run(&m->c, o, r, &why) != 0) {
		aalr_cli_fail("the model refused a run its checks passed: %s", why ? why : "bad parameters");
		return -1;
	}
	return 0;
}

/* The parameters a run would start from, checked before anything runs:
 * the envelope's verdict, then the model's own (--param, --dt). */
static int run_allowed(const struct common *m)
{
	struct swim probe;
	const char *why = NULL;

	if (stroke_allowed(m, &m->c.stroke) != 0)
		return -1;
	if (swim_init(&probe, &m->c, &why) != 0) {
		aalr_cli_usage("%s (the model's parameters)", why ? why : "refused");
		return -1;
	}
	return 0;
}

/* The one-flag ranges in the help follow envelope_default() (checked by
 * tests/cli/aalr-model.cases: each bound passes, beyond it is refused). */
#define STROKE_OPTIONS                                                                             \
	"      --accel REG     the servo's Profile Acceleration register: 0 (constant speed within\n" \
	"                      each stroke, the default) or a whole number in [20, 100]; one unit\n"  \
	"                      is 21.4577 deg/s^2 (100 = 2146 deg/s^2)\n"                             \
	"      --offset DEG    power/recovery timing asymmetry, deg in [0, 40] (default 0): the\n"    \
	"                      power stroke takes T (180 - offset)/360 of the period T\n"             \
	"      --duration S    simulated time, s in [1, 3600] (default: max(6 cycles, 5 s))\n"        \
	"      --dt S          the model's step, s in [0.0001, 0.01] (default 0.001)\n"              \
	"      --param N=V     change a model parameter (--param help lists them and their\n"        \
	"                      ranges); the output then says the model is not the calibrated one\n"  \
	"      --json          one JSON object (one line) on stdout instead of the table\n"

#define STROKE_NOTES                                                                               \
	"Every stroke must be one the controller rows (its envelope, rt/ctl/envelope.h): amplitude\n" \
	"1..120 deg peak to peak, 0.05..2 Hz, offset 0..40 deg, and the faster stroke's mean\n"      \
	"speed, amplitude over its duration, at most 432 deg/s (the XW540's no-load speed at 12 V):\n" \
	"a combination above it is refused naming --amplitude, --freq and --offset.\n"

static const struct aalr_cli_doc sweep_doc = {
	.summary = "sweep: the mean rail speed over a grid of stroke amplitude x frequency (the paper's Fig. 9)",
	.usage = "sweep [OPTIONS]",
	.options = "      --amplitude A   peak-to-peak stroke, deg in [1, 120], or LO:HI:STEP (default\n"
		   "                      60:120:10); at most 64 values per axis\n"
		   "      --freq F        stroke frequency, Hz in [0.05, 2], or LO:HI:STEP (default\n"
		   "                      0.3:1.0:0.1)\n"
		   "      --reps N        runs per point, a whole number in [1, 100] (default 1; the model\n"
		   "                      is deterministic, they agree)\n"
		   "      --csv FILE      also every run as CSV (- for stdout), created before the runs\n"
		   STROKE_OPTIONS,
	.example = "  aalr-model sweep\n"
		   "  aalr-model sweep --accel 100 --csv accel.csv\n"
		   "  aalr-model sweep --amplitude 110 --freq 1.0 --offset 20\n",
	.notes = "The table: mean rail speed in mm/s over the last two cycles, amplitude (deg) down,\n"
		 "frequency (Hz) across; * marks a triangle profile (the acceleration cannot make the\n"
		 "stroke in time). CSV columns: amplitude_deg, freq_hz, accel_reg, offset_deg, rep,\n"
		 "speed_mm_s (mean), speed_min_mm_s, speed_max_mm_s, duration_s, triangle (0/1).\n"
		 STROKE_NOTES,
};

static const struct aalr_cli_doc point_doc = {
	.summary = "point: one stroke on the test rail, held still, or free in the plane",
	.usage = "point --amplitude DEG --freq HZ [OPTIONS]",
	.options = "      --amplitude DEG peak-to-peak stroke, deg in [1, 120] (required)\n"
		   "      --freq HZ       stroke frequency, Hz in [0.05, 2] (required)\n"
		   "      --body B        rail (default: the paper's rail, surge only), held (the body\n"
		   "                      fixed) or planar (free in the plane, 3 DOF, four arms)\n"
		   "      --trace FILE    the state every --trace-ms as CSV (- for stdout), created\n"
		   "                      before the run\n"
		   "      --trace-ms MS   trace interval, ms in [1, 1000] (default 1)\n"
		   STROKE_OPTIONS,
	.example = "  aalr-model point --amplitude 110 --freq 1.0 --accel 100\n"
		   "  aalr-model point --amplitude 120 --freq 1.0 --trace run.csv\n",
	.notes = "--body planar prints the rail's numbers for the default model, and that is the\n"
		 "physics, not a wiring slip: the gait is mirror-symmetric (arms at +-45 and +-135\n"
		 "deg), so sway force and yaw moment cancel, the body goes straight, and its surge\n"
		 "equation is the rail's. The two differ only by the rail's friction, 0 as fitted:\n"
		 "--param coulomb_n=1 changes the rail's speed and not the free body's.\n"
		 "Trace columns (rail, planar): t_s, goal_deg, servo_deg, servo_dps, torque_nm,\n"
		 "current_a, kappa (paddle area fraction), paddle (power/recovery), fx_n (on the\n"
		 "body), speed_mps, x_m; held: t_s, goal_deg, servo_deg, kappa, paddle, fy_n (one\n"
		 "arm's propulsion force), load_nm.\n"
		 STROKE_NOTES,
};

static const struct aalr_cli_doc force_doc = {
	.summary = "force: one arm held still, its propulsion force over the stroke (the paper's Fig. 6)",
	.usage = "force --amplitude DEG --freq HZ [OPTIONS]",
	.options = "      --amplitude DEG peak-to-peak stroke, deg in [1, 120] (required)\n"
		   "      --freq HZ       stroke frequency, Hz in [0.05, 2] (required)\n"
		   "      --trace FILE    the state every --trace-ms as CSV (- for stdout), created\n"
		   "                      before the run\n"
		   "      --trace-ms MS   trace interval, ms in [1, 1000] (default 1)\n"
		   STROKE_OPTIONS,
	.example = "  aalr-model force --amplitude 120 --freq 1.0\n",
	.notes = "Trace columns: t_s, goal_deg, servo_deg, kappa (paddle area fraction), paddle\n"
		 "(power/recovery), fy_n (the arm's propulsion force), load_nm (on the servo).\n"
		 STROKE_NOTES,
};

/* A second stream on stdout would interleave with the JSON object. */
static int stdout_once(const char *flag, const char *path, bool json)
{
	if (path && !strcmp(path, "-") && json)
		return aalr_cli_usage("%s - with --json: both would be on stdout; give %s a file", flag, flag);
	return 0;
}

/* ---- sweep ---- */

int model_cmd_sweep(int argc, char **argv)
{
	static const struct option lo[] = {
		{"amplitude", required_argument, NULL, O_AMP}, {"freq", required_argument, NULL, O_FREQ},
		{"accel", required_argument, NULL, O_ACCEL},    {"offset", required_argument, NULL, O_OFFSET},
		{"reps", required_argument, NULL, O_REPS},      {"duration", required_argument, NULL, O_DURATION},
		{"csv", required_argument, NULL, O_CSV},        {"json", no_argument, NULL, O_JSON},
		{"dt", required_argument, NULL, O_DT},          {"param", required_argument, NULL, O_PARAM},
		{"help", no_argument, NULL, O_HELP},            {"version", no_argument, NULL, O_VERSION},
		{NULL, 0, NULL, 0},
	};
	struct common m = {0};
	double amp[MAX_POINTS], fr[MAX_POINTS], reps = 1;
	int na = 0, nf = 0, ch;
	const char *csv = NULL;
	char err[200];

	swim_config_default(&m.c);
	envelope_default(&m.env);
	range("amplitude", "60:120:10", 1, 180, amp, &na);
	range("freq", "0.3:1.0:0.1", 0.01, 5, fr, &nf);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		int r = common_opt(&m, ch, optarg);

		if (r < 0)
			return 2;
		if (r == 2)
			return 0;
		if (r > 0)
			continue;
		switch (ch) {
		case O_AMP:
			if (range("amplitude", optarg, m.env.amplitude_min_deg, m.env.amplitude_max_deg, amp,
				  &na) != 0)
				return 2;
			break;
		case O_FREQ:
			if (range("freq", optarg, m.env.freq_min_hz, m.env.freq_max_hz, fr, &nf) != 0)
				return 2;
			break;
		case O_REPS:
			if (!model_number("reps", optarg, 1, 100, &reps))
				return 2;
			if (reps != floor(reps))
				return aalr_cli_usage("--reps %s: want a whole number in [1, 100]", optarg);
			break;
		case O_CSV: csv = optarg; break;
		case O_HELP: return aalr_cli_help(&sweep_doc);
		case O_VERSION: return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (stdout_once("--csv", csv, m.json))
		return 2;
	/* every point's stroke before running any */
	for (int i = 0; i < na; i++)
		for (int j = 0; j < nf; j++) {
			m.c.stroke.amplitude_deg = amp[i];
			m.c.stroke.freq_hz = fr[j];
			if (run_allowed(&m) != 0)
				return 2;
		}
	FILE *cf = NULL;

	if (csv) {
		if (aalr_cli_open_out("--csv", csv, &cf, err, sizeof(err)) != 0)
			return aalr_cli_usage("%s", err);
		fprintf(cf, "amplitude_deg,freq_hz,accel_reg,offset_deg,rep,speed_mm_s,speed_min_mm_s,speed_max_mm_s,"
			    "duration_s,triangle\n");
	}
	static double speed[MAX_POINTS][MAX_POINTS];
	static int tri[MAX_POINTS][MAX_POINTS];

	for (int i = 0; i < na; i++)
		for (int j = 0; j < nf; j++) {
			double sum = 0;

			aalr_cli_progress("sweep: %g deg, %g Hz (%d of %d)", amp[i], fr[j], i * nf + j + 1,
					  na * nf);
			m.c.stroke.amplitude_deg = amp[i];
			m.c.stroke.freq_hz = fr[j];
			for (int k = 0; k < (int)reps; k++) {
				struct swim_result r;

				if (run_one(&m, &(struct swim_run_opts){.cycles = cycles_for(&m, fr[j])}, &r) != 0) {
					aalr_cli_progress_end();
					aalr_cli_close_out(cf);
					return 1;
				}
				sum += r.mean_speed_mps;
				tri[i][j] = r.triangle;
				if (cf)
					fprintf(cf, "%g,%g,%.0f,%g,%d,%.3f,%.3f,%.3f,%.3f,%d\n", amp[i], fr[j], m.accel_reg,
						m.c.stroke.offset_deg, k + 1, r.mean_speed_mps * 1e3, r.speed_min_mps * 1e3,
						r.speed_max_mps * 1e3, r.duration_s, r.triangle);
			}
			speed[i][j] = sum / reps * 1e3;
		}
	aalr_cli_progress_end();
	if (aalr_cli_close_out(cf) != 0)
		return aalr_cli_fail("--csv %s: write failed", csv);
	int bi = 0, bj = 0, any_tri = 0;

	for (int i = 0; i < na; i++)
		for (int j = 0; j < nf; j++) {
			if (speed[i][j] > speed[bi][bj])
				bi = i, bj = j;
			any_tri |= tri[i][j];
		}
	if (m.json) {
		printf("{\"model\":\"sweep\",\"params_changed\":%d,\"accel_reg\":%.0f,\"accel_dps2\":%.1f,\"offset_deg\":%g,\"reps\":%.0f,"
		       "\"dt_s\":%g,\"points\":[",
		       m.params, m.accel_reg, m.c.stroke.accel_dps2, m.c.stroke.offset_deg, reps, m.c.dt_s);
		for (int i = 0; i < na; i++)
			for (int j = 0; j < nf; j++)
				printf("%s{\"amplitude_deg\":%g,\"freq_hz\":%g,\"speed_mm_s\":%.2f,\"triangle\":%s}",
				       i || j ? "," : "", amp[i], fr[j], speed[i][j], tri[i][j] ? "true" : "false");
		printf("],\"best\":{\"amplitude_deg\":%g,\"freq_hz\":%g,\"speed_mm_s\":%.2f}}\n", amp[bi], fr[bj],
		       speed[bi][bj]);
	} else {
		printf("mean rail speed, mm/s (last 2 cycles); %s, offset %g deg%s%s\n",
		       m.accel_reg > 0 ? "accelerated" : "constant speed", m.c.stroke.offset_deg,
		       reps > 1 ? ", mean of reps" : "", m.params ? "; model parameters changed by --param" : "");
		if (m.accel_reg > 0)
			printf("accel register %.0f = %.0f deg/s^2\n", m.accel_reg, m.c.stroke.accel_dps2);
		printf("%7s", "deg\\Hz");
		for (int j = 0; j < nf; j++)
			printf(" %6.2f", fr[j]);
		printf("\n");
		for (int i = 0; i < na; i++) {
			printf("%7g", amp[i]);
			for (int j = 0; j < nf; j++)
				printf(" %5.1f%c", speed[i][j], tri[i][j] ? '*' : ' ');
			printf("\n");
		}
		if (any_tri)
			printf("* the acceleration cannot make the stroke in time: triangle profile\n");
		printf("best %.1f mm/s at %g deg, %g Hz\n", speed[bi][bj], amp[bi], fr[bj]);
	}
	if (fflush(stdout) != 0)
		return aalr_cli_fail("stdout: write failed");
	return 0;
}

/* ---- point and force ---- */

struct trace_ctx {
	FILE *f;
	bool held;
	bool failed;
};

static void trace_row(const struct swim *s, void *arg)
{
	struct trace_ctx *t = arg;
	const struct swim_arm *a = &s->arm[0];

	if (t->held) {
		if (fprintf(t->f, "%.3f,%.3f,%.3f,%.3f,%s,%.4f,%.4f\n", s->t_s, s->goal_deg, a->servo.pos_deg,
			    a->paddle.kappa, a->paddle.power ? "power" : "recovery", a->f.fy_n, a->load_nm) < 0)
			t->failed = true;
		return;
	}
	if (fprintf(t->f, "%.3f,%.3f,%.3f,%.2f,%.3f,%.3f,%.3f,%s,%.4f,%.5f,%.5f\n", s->t_s, s->goal_deg,
		    a->servo.pos_deg, a->servo.vel_dps, a->servo.torque_nm, a->servo.current_a, a->paddle.kappa,
		    a->paddle.power ? "power" : "recovery", s->fx_n, swim_speed_mps(s), swim_x_m(s)) < 0)
		t->failed = true;
}

static int point_or_force(int argc, char **argv, bool force)
{
	static const struct option lo[] = {
		{"amplitude", required_argument, NULL, O_AMP}, {"freq", required_argument, NULL, O_FREQ},
		{"accel", required_argument, NULL, O_ACCEL},    {"offset", required_argument, NULL, O_OFFSET},
		{"duration", required_argument, NULL, O_DURATION}, {"json", no_argument, NULL, O_JSON},
		{"trace", required_argument, NULL, O_TRACE},    {"trace-ms", required_argument, NULL, O_TRACE_MS},
		{"body", required_argument, NULL, O_BODY},      {"dt", required_argument, NULL, O_DT},
		{"param", required_argument, NULL, O_PARAM},    {"help", no_argument, NULL, O_HELP},
		{"version", no_argument, NULL, O_VERSION},      {NULL, 0, NULL, 0},
	};
	const char *cmd = force ? "force" : "point";
	struct common m = {.trace_ms = 1};
	bool have_a = false, have_f = false;
	char err[200];
	int ch;

	swim_config_default(&m.c);
	envelope_default(&m.env);
	if (force)
		m.c.body = SWIM_HELD;
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		int r = common_opt(&m, ch, optarg);

		if (r < 0)
			return 2;
		if (r == 2)
			return 0;
		if (r > 0)
			continue;
		switch (ch) {
		case O_AMP:
			if (!model_number("amplitude", optarg, m.env.amplitude_min_deg, m.env.amplitude_max_deg,
					  &m.c.stroke.amplitude_deg))
				return 2;
			have_a = true;
			break;
		case O_FREQ:
			if (!model_number("freq", optarg, m.env.freq_min_hz, m.env.freq_max_hz, &m.c.stroke.freq_hz))
				return 2;
			have_f = true;
			break;
		case O_BODY:
			if (force)
				return aalr_cli_usage("--body %s: force always holds the arm still; --body is "
						      "for point",
						      optarg);
			if (!strcmp(optarg, "rail"))
				m.c.body = SWIM_RAIL;
			else if (!strcmp(optarg, "held"))
				m.c.body = SWIM_HELD;
			else if (!strcmp(optarg, "planar"))
				m.c.body = SWIM_PLANAR;
			else
				return aalr_cli_usage("--body %s: want rail, held or planar", optarg);
			break;
		case O_HELP: return aalr_cli_help(force ? &force_doc : &point_doc);
		case O_VERSION: return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (!have_a || !have_f)
		return aalr_cli_usage("%s: %s is required (%s wants both --amplitude and --freq)",
				      cmd, have_a ? "--freq" : "--amplitude", cmd);
	if (stdout_once("--trace", m.trace, m.json) || run_allowed(&m) != 0)
		return 2;
	bool held = m.c.body == SWIM_HELD;
	struct trace_ctx tc = {.held = held};
	struct swim_run_opts o = {.cycles = cycles_for(&m, m.c.stroke.freq_hz)};
	struct swim_result r;

	if (m.trace) {
		if (aalr_cli_open_out("--trace", m.trace, &tc.f, err, sizeof(err)) != 0)
			return aalr_cli_usage("%s", err);
		fprintf(tc.f, held ? "t_s,goal_deg,servo_deg,kappa,paddle,fy_n,load_nm\n"
				   : "t_s,goal_deg,servo_deg,servo_dps,torque_nm,current_a,kappa,paddle,fx_n,speed_mps,x_m\n");
		o.trace = trace_row;
		o.arg = &tc;
		o.trace_every = (uint32_t)lround(m.trace_ms * 1e-3 / m.c.dt_s);
		if (o.trace_every == 0)
			o.trace_every = 1;
	}
	if (run_one(&m, &o, &r) != 0) {
		aalr_cli_close_out(tc.f);
		return 1;
	}
	if ((aalr_cli_close_out(tc.f) != 0 || tc.failed))
		return aalr_cli_fail("--trace %s: write failed", m.trace);
	const struct stroke_params *p = &m.c.stroke;
	static const char *bodies[] = {"rail", "held", "planar"};

	if (m.json) {
		printf("{\"model\":\"%s\",\"params_changed\":%d,\"amplitude_deg\":%g,\"freq_hz\":%g,\"accel_reg\":%.0f,\"offset_deg\":%g,"
		       "\"body\":\"%s\",\"dt_s\":%g,\"cycles\":%d,\"duration_s\":%.3f,",
		       cmd, m.params, p->amplitude_deg, p->freq_hz, m.accel_reg, p->offset_deg, bodies[m.c.body], m.c.dt_s,
		       r.cycles, r.duration_s);
		if (held)
			printf("\"fy_mean_n\":%.4f,\"fy_max_n\":%.4f,\"fy_min_n\":%.4f,", r.force_mean_n, r.force_max_n,
			       r.force_min_n);
		else
			printf("\"speed_mm_s\":%.2f,\"speed_min_mm_s\":%.1f,\"speed_max_mm_s\":%.1f,"
			       "\"forward_mm\":%.1f,\"back_mm\":%.1f,\"fx_mean_n\":%.3f,\"fx_max_n\":%.3f,\"fx_min_n\":%.3f,",
			       r.mean_speed_mps * 1e3, r.speed_min_mps * 1e3, r.speed_max_mps * 1e3, r.fwd_m * 1e3,
			       r.back_m * 1e3, r.force_mean_n, r.force_max_n, r.force_min_n);
		printf("\"torque_peak_nm\":%.2f,\"current_peak_a\":%.2f,\"reach_deg\":%.1f,\"hw_error\":%u,"
		       "\"triangle\":%s}\n",
		       r.torque_peak_nm, r.current_peak_a, r.reach_deg, r.hw_error, r.triangle ? "true" : "false");
	} else {
		if (m.params)
			printf("(model parameters changed by --param)\n");
		printf("%g deg peak to peak, %g Hz, %s, offset %g deg, %s; %d cycles (%.1f s), the last 2 measured\n",
		       p->amplitude_deg, p->freq_hz, m.accel_reg > 0 ? "accelerated" : "constant speed", p->offset_deg,
		       held ? "arm held still" : m.c.body == SWIM_PLANAR ? "swimming free" : "on the rail", r.cycles,
		       r.duration_s);
		if (m.accel_reg > 0)
			printf("  accel register %.0f = %.0f deg/s^2%s\n", m.accel_reg, p->accel_dps2,
			       r.triangle ? " (too low for the stroke: triangle profile)" : "");
		if (held) {
			printf("  propulsion force F_y of one arm: mean %.3f N, peak %+.3f N, trough %+.3f N\n",
			       r.force_mean_n, r.force_max_n, r.force_min_n);
		} else {
			printf("  mean speed %.1f mm/s (V %+.0f .. %+.0f mm/s); per cycle %.0f mm forward, %.0f mm back\n",
			       r.mean_speed_mps * 1e3, r.speed_min_mps * 1e3, r.speed_max_mps * 1e3, r.fwd_m * 1e3,
			       r.back_m * 1e3);
			printf("  propulsion force (four arms): mean %.2f N, %+.2f .. %+.2f N\n", r.force_mean_n,
			       r.force_min_n, r.force_max_n);
		}
		printf("  servo: peak torque %.2f N m, peak current %.2f A, swing reached %.1f of %g deg%s\n",
		       r.torque_peak_nm, r.current_peak_a, r.reach_deg, p->amplitude_deg,
		       r.hw_error ? " (hardware error latched)" : "");
	}
	if (fflush(stdout) != 0)
		return aalr_cli_fail("stdout: write failed");
	return 0;
}

int model_cmd_point(int argc, char **argv)
{
	return point_or_force(argc, argv, false);
}

int model_cmd_force(int argc, char **argv)
{
	return point_or_force(argc, argv, true);
}

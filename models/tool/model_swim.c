/* SPDX-License-Identifier: MIT */
/*
 * aalr-model sweep, point and force: the coupled robot (models/swim) offline.
 *
 * Every run starts from rest at the start of a power stroke and lasts
 * max(6 cycles, 5 s) unless --duration says otherwise; speeds are the mean
 * over the last two cycles (models.md section 9). The model is
 * deterministic: repetitions (--reps, for scripts written for the rig's five)
 * agree exactly.
 */
#include <errno.h>
#include <stddef.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_tool.h"
#include "swim.h"

#define MAX_POINTS 64

/* What the three commands share. */
struct common {
	struct swim_config c;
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

static int set_param(struct swim_config *c, const char *arg)
{
	const char *eq = strchr(arg, '=');

	for (size_t i = 0; eq && i < sizeof(tunables) / sizeof(tunables[0]); i++) {
		const struct tunable *t = &tunables[i];

		if (strlen(t->name) != (size_t)(eq - arg) || strncmp(arg, t->name, (size_t)(eq - arg)) != 0)
			continue;
		char opt[48];

		snprintf(opt, sizeof(opt), "param %s", t->name);
		return model_number(opt, eq + 1, t->lo, t->hi, (double *)((char *)c + t->off)) ? 0 : -1;
	}
	fprintf(stderr, "aalr-model: --param %s: want NAME=VALUE, NAME one of:\n", arg);
	for (size_t i = 0; i < sizeof(tunables) / sizeof(tunables[0]); i++)
		fprintf(stderr, "  %-15s %s\n", tunables[i].name, tunables[i].what);
	return -1;
}

enum { O_AMP = 1000, O_FREQ, O_ACCEL, O_OFFSET, O_REPS, O_DURATION, O_CSV, O_JSON, O_BODY, O_TRACE,
       O_TRACE_MS, O_DT, O_PARAM };

/* A value or LO:HI:STEP, each in [lo, hi]; at most MAX_POINTS values. */
static int range(const char *opt, const char *s, double lo, double hi, double *v, int *n)
{
	char buf[96], *p[3] = {NULL, NULL, NULL};
	double a, b, st;
	int k = 0;

	if (strlen(s) >= sizeof(buf)) {
		fprintf(stderr, "aalr-model: --%s %s: too long\n", opt, s);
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
		fprintf(stderr, "aalr-model: --%s %s: want a value or LO:HI:STEP\n", opt, s);
		return -1;
	}
	if (!model_number(opt, p[0], lo, hi, &a) || !model_number(opt, p[1], lo, hi, &b) ||
	    !model_number(opt, p[2], 1e-6, hi - lo > 0 ? hi - lo : 1, &st))
		return -1;
	double cnt = floor((b - a) / st + 1e-9) + 1;

	if (b < a || cnt > MAX_POINTS) {
		fprintf(stderr, "aalr-model: --%s %s: want LO <= HI and at most %d values\n", opt, s, MAX_POINTS);
		return -1;
	}
	*n = (int)cnt;
	for (int i = 0; i < *n; i++)
		v[i] = round((a + i * st) * 1e9) / 1e9; /* 0.3 + 4 * 0.1 prints as 0.7 */
	return 0;
}

/* The options every command takes; 1 handled, 0 not ours, -1 bad. */
static int common_opt(struct common *m, int ch, const char *arg)
{
	double v;

	switch (ch) {
	case O_ACCEL:
		if (!model_number("accel", arg, 0, 32767, &v))
			return -1;
		if (v != floor(v)) {
			fprintf(stderr, "aalr-model: --accel %s: want a register value, a whole number\n", arg);
			return -1;
		}
		m->accel_reg = v;
		m->c.stroke.accel_dps2 = stroke_accel_from_reg((uint32_t)v);
		return 1;
	case O_OFFSET:
		return model_number("offset", arg, -170, 170, &m->c.stroke.offset_deg) ? 1 : -1;
	case O_DURATION:
		return model_number("duration", arg, 1, 3600, &m->duration_s) ? 1 : -1;
	case O_DT:
		return model_number("dt", arg, 0.0001, 0.01, &m->c.dt_s) ? 1 : -1;
	case O_JSON:
		m->json = true;
		return 1;
	case O_PARAM:
		if (set_param(&m->c, arg) != 0)
			return -1;
		m->params++;
		return 1;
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
		fprintf(stderr, "aalr-model: %s\n", why ? why : "bad parameters");
		return -1;
	}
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
		{NULL, 0, NULL, 0},
	};
	struct common m = {0};
	double amp[MAX_POINTS], fr[MAX_POINTS], reps = 1;
	int na = 0, nf = 0, ch;
	const char *csv = NULL;

	swim_config_default(&m.c);
	range("amplitude", "60:120:10", 1, 180, amp, &na);
	range("freq", "0.3:1.0:0.1", 0.01, 5, fr, &nf);
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		int r = common_opt(&m, ch, optarg);

		if (r < 0)
			return 2;
		if (r > 0)
			continue;
		switch (ch) {
		case O_AMP:
			if (range("amplitude", optarg, 1, 180, amp, &na) != 0)
				return 2;
			break;
		case O_FREQ:
			if (range("freq", optarg, 0.01, 5, fr, &nf) != 0)
				return 2;
			break;
		case O_REPS:
			if (!model_number("reps", optarg, 1, 100, &reps) || reps != floor(reps)) {
				if (reps != floor(reps))
					fprintf(stderr, "aalr-model: --reps %s: want a whole number\n", optarg);
				return 2;
			}
			break;
		case O_CSV: csv = optarg; break;
		default:
			fprintf(stderr, "usage: aalr-model sweep [--amplitude A|LO:HI:STEP] [--freq F|LO:HI:STEP] "
					"[--accel REG] [--offset DEG] [--reps N] [--duration S] [--csv FILE] [--json]\n");
			return 2;
		}
	}
	if (optind != argc) {
		fprintf(stderr, "aalr-model sweep: unexpected argument '%s'\n", argv[optind]);
		return 2;
	}
	/* check every point's plan before running any */
	for (int i = 0; i < na; i++)
		for (int j = 0; j < nf; j++) {
			struct stroke_params p = m.c.stroke;
			struct stroke_plan plan;
			const char *why = NULL;

			p.amplitude_deg = amp[i];
			p.freq_hz = fr[j];
			if (stroke_plan(&p, &plan, &why) != 0) {
				fprintf(stderr, "aalr-model sweep: %g deg, %g Hz: %s\n", amp[i], fr[j], why);
				return 2;
			}
		}
	FILE *cf = NULL;

	if (csv) {
		cf = fopen(csv, "w");
		if (!cf) {
			fprintf(stderr, "aalr-model sweep: --csv %s: %s\n", csv, strerror(errno));
			return 1;
		}
		fprintf(cf, "amplitude_deg,freq_hz,accel_reg,offset_deg,rep,speed_mm_s,speed_min_mm_s,speed_max_mm_s,"
			    "duration_s,triangle\n");
	}
	static double speed[MAX_POINTS][MAX_POINTS];
	static int tri[MAX_POINTS][MAX_POINTS];

	for (int i = 0; i < na; i++)
		for (int j = 0; j < nf; j++) {
			double sum = 0;

			m.c.stroke.amplitude_deg = amp[i];
			m.c.stroke.freq_hz = fr[j];
			for (int k = 0; k < (int)reps; k++) {
				struct swim_result r;

				if (run_one(&m, &(struct swim_run_opts){.cycles = cycles_for(&m, fr[j])}, &r) != 0) {
					if (cf)
						fclose(cf);
					return 2;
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
	if (cf && fclose(cf) != 0) {
		fprintf(stderr, "aalr-model sweep: --csv %s: %s\n", csv, strerror(errno));
		return 1;
	}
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
		return 0;
	}
	printf("mean rail speed, mm/s (last 2 cycles); %s, offset %g deg%s%s\n",
	       m.accel_reg > 0 ? "accelerated" : "constant speed", m.c.stroke.offset_deg, reps > 1 ? ", mean of reps" : "",
	       m.params ? "; model parameters changed by --param" : "");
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
		{"param", required_argument, NULL, O_PARAM},    {NULL, 0, NULL, 0},
	};
	const char *cmd = force ? "force" : "point";
	struct common m = {.trace_ms = 1};
	bool have_a = false, have_f = false;
	int ch;

	swim_config_default(&m.c);
	if (force)
		m.c.body = SWIM_HELD;
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		int r = common_opt(&m, ch, optarg);

		if (r < 0)
			return 2;
		if (r > 0)
			continue;
		switch (ch) {
		case O_AMP:
			if (!model_number("amplitude", optarg, 1, 180, &m.c.stroke.amplitude_deg))
				return 2;
			have_a = true;
			break;
		case O_FREQ:
			if (!model_number("freq", optarg, 0.01, 5, &m.c.stroke.freq_hz))
				return 2;
			have_f = true;
			break;
		case O_BODY:
			if (force) {
				fprintf(stderr, "aalr-model force: the arm is always held; --body is for point\n");
				return 2;
			}
			if (!strcmp(optarg, "rail"))
				m.c.body = SWIM_RAIL;
			else if (!strcmp(optarg, "held"))
				m.c.body = SWIM_HELD;
			else if (!strcmp(optarg, "planar"))
				m.c.body = SWIM_PLANAR;
			else {
				fprintf(stderr, "aalr-model point: --body %s: want rail, held or planar\n", optarg);
				return 2;
			}
			break;
		default:
			fprintf(stderr, "usage: aalr-model %s --amplitude DEG --freq HZ [--accel REG] [--offset DEG]%s "
					"[--duration S] [--trace FILE] [--json]\n",
				cmd, force ? "" : " [--body rail|held|planar]");
			return 2;
		}
	}
	if (optind != argc) {
		fprintf(stderr, "aalr-model %s: unexpected argument '%s'\n", cmd, argv[optind]);
		return 2;
	}
	if (!have_a || !have_f) {
		fprintf(stderr, "aalr-model %s: --amplitude and --freq are required\n", cmd);
		return 2;
	}
	bool held = m.c.body == SWIM_HELD;
	struct trace_ctx tc = {.held = held};
	struct swim_run_opts o = {.cycles = cycles_for(&m, m.c.stroke.freq_hz)};
	struct swim_result r;

	if (m.trace) {
		/* check the parameters before creating the file */
		struct swim probe;
		const char *why = NULL;

		if (swim_init(&probe, &m.c, &why) != 0) {
			fprintf(stderr, "aalr-model %s: %s\n", cmd, why);
			return 2;
		}
		tc.f = fopen(m.trace, "w");
		if (!tc.f) {
			fprintf(stderr, "aalr-model %s: --trace %s: %s\n", cmd, m.trace, strerror(errno));
			return 1;
		}
		fprintf(tc.f, held ? "t_s,goal_deg,servo_deg,kappa,paddle,fy_n,load_nm\n"
				   : "t_s,goal_deg,servo_deg,servo_dps,torque_nm,current_a,kappa,paddle,fx_n,speed_mps,x_m\n");
		o.trace = trace_row;
		o.arg = &tc;
		o.trace_every = (uint32_t)lround(m.trace_ms * 1e-3 / m.c.dt_s);
		if (o.trace_every == 0)
			o.trace_every = 1;
	}
	if (run_one(&m, &o, &r) != 0) {
		if (tc.f)
			fclose(tc.f);
		return 2;
	}
	if (tc.f && (fclose(tc.f) != 0 || tc.failed)) {
		fprintf(stderr, "aalr-model %s: --trace %s: write failed\n", cmd, m.trace);
		return 1;
	}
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
		return 0;
	}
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
		printf("  propulsion force F_y of one arm: mean %.3f N, peak %+.3f N, trough %+.3f N\n", r.force_mean_n,
		       r.force_max_n, r.force_min_n);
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

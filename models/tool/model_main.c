/* SPDX-License-Identifier: MIT */
/*
 * aalr-model: the plant models offline.
 *
 *   aalr-model heat [--start C] [--ambient C] [--water|--rowing] [--duty D] [--target C] [--json]
 *   aalr-model stiffness [--step PHI] [--json]
 *   aalr-model sweep [--amplitude A|LO:HI:STEP] [--freq F|LO:HI:STEP] [--accel REG]
 *                    [--offset DEG] [--reps N] [--duration S] [--csv FILE] [--json]
 *   aalr-model point --amplitude DEG --freq HZ [--accel REG] [--offset DEG]
 *                    [--body rail|held|planar] [--duration S] [--trace FILE] [--json]
 *   aalr-model force --amplitude DEG --freq HZ [--accel REG] [--offset DEG] [--trace FILE] [--json]
 *
 * Readable tables by default, one JSON object with --json. Exit 0, or 2
 * for a usage error (with the reason on stderr).
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_tool.h"
#include "tmodel.h"

static void usage(FILE *f)
{
	fprintf(f, "usage: aalr-model heat [--start C] [--ambient C] [--water|--rowing] [--duty 0..1]\n"
		   "                       [--target C] [--json]\n"
		   "       aalr-model stiffness [--step PHI] [--json]\n"
		   "       aalr-model sweep [--amplitude A|LO:HI:STEP] [--freq F|LO:HI:STEP] [--accel REG]\n"
		   "                        [--offset DEG] [--reps N] [--duration S] [--csv FILE] [--json]\n"
		   "       aalr-model point --amplitude DEG --freq HZ [--accel REG] [--offset DEG]\n"
		   "                        [--body rail|held|planar] [--duration S] [--trace FILE] [--json]\n"
		   "       aalr-model force --amplitude DEG --freq HZ [--accel REG] [--offset DEG]\n"
		   "                        [--trace FILE] [--json]\n"
		   "  sweep, point and force also take --dt S and --param NAME=VALUE (a model\n"
		   "  parameter; --param help lists them)\n"
		   "  amplitude is peak to peak; --accel is the Profile Acceleration register\n"
		   "  (100 = 2146 deg/s^2, 0 = constant speed); offset shortens the power stroke\n");
}

struct heat_out {
	bool json;
	int rows;
};

static void heat_row(void *ctx, double t, const struct tmodel *m)
{
	struct heat_out *o = ctx;

	if (o->json)
		printf("%s{\"t_s\":%.0f,\"heater_c\":%.2f,\"gallium_c\":%.2f,\"cover_c\":%.2f,\"liquid\":%.3f}",
		       o->rows ? "," : "", t, m->t_heater, m->t_ga, m->t_cover, m->phi);
	else
		printf("%6.0f %9.2f %9.2f %9.2f %7.2f\n", t, m->t_heater, m->t_ga, m->t_cover, m->phi);
	o->rows++;
}

static void json_time(const char *key, double t, bool comma)
{
	if (t < 0)
		printf("\"%s\":null%s", key, comma ? "," : "");
	else
		printf("\"%s\":%.1f%s", key, t, comma ? "," : "");
}

static int cmd_heat(int argc, char **argv)
{
	static const struct option lo[] = {
		{"start", required_argument, NULL, 's'}, {"ambient", required_argument, NULL, 'a'},
		{"water", no_argument, NULL, 'w'},       {"rowing", no_argument, NULL, 'r'},
		{"duty", required_argument, NULL, 'd'},  {"target", required_argument, NULL, 't'},
		{"json", no_argument, NULL, 'j'},        {NULL, 0, NULL, 0},
	};
	struct tmodel_config c;
	struct tmodel_heat_events ev;
	struct heat_out o = {0};
	double duty = 1, target = 40;
	int ch;

	tmodel_config_default(&c);
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		bool ok = true;

		switch (ch) {
		case 's': ok = model_number("start", optarg, -20, 60, &c.start_c); break;
		case 'a': ok = model_number("ambient", optarg, -20, 60, &c.ambient_c); break;
		case 'w': c.h_w_m2k = TMODEL_H_WATER; break;
		case 'r': c.h_w_m2k = TMODEL_H_ROWING; break;
		case 'd': ok = model_number("duty", optarg, 0, 1, &duty); break;
		case 't': ok = model_number("target", optarg, -20, 80, &target); break;
		case 'j': o.json = true; break;
		default: usage(stderr); return 2;
		}
		if (!ok)
			return 2;
	}
	if (optind != argc) {
		fprintf(stderr, "aalr-model heat: unexpected argument '%s'\n", argv[optind]);
		return 2;
	}
	const char *medium = c.h_w_m2k == TMODEL_H_AIR     ? "air"
			     : c.h_w_m2k == TMODEL_H_WATER ? "water"
							   : "water, rowing";
	if (o.json)
		printf("{\"model\":\"heat\",\"joints\":3,\"string_w\":%.2f,\"start_c\":%.1f,\"ambient_c\":%.1f,"
		       "\"medium\":\"%s\",\"duty\":%.3f,\"target_c\":%.1f,\"curve\":[",
		       tmodel_string_power_w(&c, duty), c.start_c, c.ambient_c, medium, duty, target);
	else
		printf("three joints in series, %.1f W in the string, %.1f degC start, %.1f degC %s\n"
		       "%6s %9s %9s %9s %7s\n",
		       tmodel_string_power_w(&c, duty), c.start_c, c.ambient_c, medium, "t_s", "heater_C",
		       "gallium_C", "cover_C", "liquid");
	tmodel_heat_run(&c, duty, target, 600, 10, heat_row, &o, &ev);
	if (o.json) {
		printf("],");
		json_time("melt_start_s", ev.melt_s, true);
		json_time("all_liquid_s", ev.liquid_s, true);
		json_time("time_to_target_s", ev.reach_s, false);
		printf("}\n");
	} else {
		char line[160];

		tmodel_heat_describe(&ev, target, 600, line, sizeof(line));
		printf("%s\n", line);
	}
	return 0;
}

static int cmd_stiffness(int argc, char **argv)
{
	static const struct option lo[] = {
		{"step", required_argument, NULL, 's'},
		{"json", no_argument, NULL, 'j'},
		{NULL, 0, NULL, 0},
	};
	double step = 0.1;
	bool json = false;
	int ch;

	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (ch) {
		case 's':
			if (!model_number("step", optarg, 0.01, 1, &step))
				return 2;
			break;
		case 'j': json = true; break;
		default: usage(stderr); return 2;
		}
	}
	if (optind != argc) {
		fprintf(stderr, "aalr-model stiffness: unexpected argument '%s'\n", argv[optind]);
		return 2;
	}
	long n = lround(floor(1.0 / step + 1e-9));

	if (json)
		printf("{\"model\":\"stiffness\",\"rows\":[");
	else
		printf("%6s %16s %16s %10s\n", "liquid", "K_J_Nm_per_rad", "K_vert_Nm_per_rad", "yield_Nm");
	for (long i = 0; i <= n + 1; i++) {
		double phi = i > n ? 1.0 : i * step;
		struct tmodel_stiffness s;

		if (i > n && fabs(n * step - 1.0) < 1e-9)
			break; /* 1.0 was already a row */
		tmodel_joint_stiffness(phi, &s);
		if (json)
			printf("%s{\"liquid\":%.3f,\"k_j_nm_rad\":%.5f,\"k_vert_nm_rad\":%.3f,\"yield_nm\":%.5f}",
			       i ? "," : "", phi, s.k_rowing_nm_rad, s.k_vert_nm_rad, s.yield_nm);
		else
			printf("%6.2f %16.5f %16.3f %10.5f\n", phi, s.k_rowing_nm_rad, s.k_vert_nm_rad,
			       s.yield_nm);
	}
	if (json)
		printf("]}\n");
	return 0;
}

int main(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "-h") || !strcmp(argv[1], "--help")) {
		usage(argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	if (!strcmp(argv[1], "heat"))
		return cmd_heat(argc - 1, argv + 1);
	if (!strcmp(argv[1], "stiffness"))
		return cmd_stiffness(argc - 1, argv + 1);
	if (!strcmp(argv[1], "sweep"))
		return model_cmd_sweep(argc - 1, argv + 1);
	if (!strcmp(argv[1], "point"))
		return model_cmd_point(argc - 1, argv + 1);
	if (!strcmp(argv[1], "force"))
		return model_cmd_force(argc - 1, argv + 1);
	fprintf(stderr, "aalr-model: unknown command '%s'\n", argv[1]);
	usage(stderr);
	return 2;
}

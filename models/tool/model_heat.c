/* SPDX-License-Identifier: MIT */
/*
 * aalr-model heat, which is also the program aalr-heat (heat_main.c): the
 * heating curve of an arm's three joints (one heater string) from the VSJ
 * model, every 10 s, with when melting starts, when the gallium is all
 * liquid and when the cover reaches the target; or, with --autotune, the
 * relay tuner aalr-rt runs on the live joints, run on the model.
 */
#include <getopt.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "aalr_cli.h"
#include "model_tool.h"
#include "tautotune.h"
#include "tmodel.h"

#define HEAT_MAX_S 600
#define HEAT_EVERY_S 10
#define TUNE_DT_S 0.1

#define HEAT_OPTIONS                                                                               \
	"      --start C       every node's starting temperature, degC in [-20, 60] (default 10);\n" \
	"                      the gallium starts liquid above its melting point 29.76 degC,\n"      \
	"                      solid at or below it\n"                                               \
	"      --ambient C     air or water temperature, degC in [-20, 60] (default 20)\n"           \
	"      --water         in still water (h 600 W/m^2K; default: still air, 13.5)\n"           \
	"      --rowing        in water while rowing (h 2000 W/m^2K)\n"                             \
	"      --soc F         the 3S pack's state of charge, in [0, 1] (default 0.9)\n"             \
	"      --duty D        heater duty, in [0, 1] (default 1: full power)\n"                     \
	"      --target C      stop when the cover reaches this, degC in [-20, 80] (default 40);\n" \
	"                      the run is 600 s at most\n"                                            \
	"      --autotune C    instead of the curve: relay-tune the PID on the model at this\n"      \
	"                      cover setpoint, degC in [-20, 50] (50: the controller's thermal\n"    \
	"                      safety refuses targets above it), above --ambient; prints the gains\n" \
	"      --json          one JSON object (one line) on stdout instead of the table\n"

#define HEAT_NOTES                                                                                 \
	"Output: a header line, then t_s heater_C gallium_C cover_C liquid every 10 s\n"              \
	"(liquid is the gallium's liquid fraction, 0..1), then the summary line. With\n"            \
	"--autotune: the tuner's result and thermal.kp/ki/kd lines for the config; a tuner\n"        \
	"that cannot finish says why and what full power reaches here (exit 1).\n"

static const struct aalr_cli_doc heat_doc_model = {
	.summary = "heat: the heating curve of an arm's three gallium joints (the VSJ model)",
	.usage = "heat [OPTIONS]",
	.options = HEAT_OPTIONS,
	.example = "  aalr-model heat                    # 10 -> 40 degC in 20 degC air at full power\n"
		   "  aalr-model heat --water --json\n"
		   "  aalr-model heat --autotune 40\n",
	.notes = HEAT_NOTES "aalr-heat is the same program: aalr-heat ARGS = aalr-model heat ARGS.\n",
};

static const struct aalr_cli_doc heat_doc_own = {
	.summary = "an arm's three gallium joints heating (the VSJ model); the same program as "
		   "aalr-model heat",
	.usage = "[OPTIONS]",
	.options = HEAT_OPTIONS,
	.example = "  aalr-heat                          # 10 -> 40 degC in 20 degC air at full power\n"
		   "  aalr-heat --water --json\n"
		   "  aalr-heat --autotune 40\n",
	.notes = HEAT_NOTES "aalr-heat ARGS runs exactly aalr-model heat ARGS.\n",
};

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

static const char *medium_name(const struct tmodel_config *c)
{
	return c->h_w_m2k == TMODEL_H_AIR ? "air" : c->h_w_m2k == TMODEL_H_WATER ? "water" : "water, rowing";
}

static int autotune(const struct tmodel_config *c, double setpoint_c, bool json)
{
	struct tautotune_config tc = {.setpoint_c = setpoint_c, .hyst_c = 0.5, .duty_high = 1,
				      .duty_low = 0, .cycles = 3, .max_s = 3600,
				      .max_c = setpoint_c + 15};
	struct tpid_config pc = {0};
	struct tautotune a;
	struct tmodel m;
	char why[200];
	double ku = 0, tu = 0, top_c = tmodel_steady_cover_c(c, 1.0);

	if (tautotune_init(&a, &tc) != 0)
		return aalr_cli_fail("--autotune %g: the tuner refused its configuration", setpoint_c);
	tmodel_init(&m, c);
	while (tautotune_state(&a) == TAUTOTUNE_RUNNING)
		tmodel_step(&m, tautotune_step(&a, m.sensor_c, TUNE_DT_S), TUNE_DT_S);
	bool done = tautotune_state(&a) == TAUTOTUNE_DONE;

	tautotune_describe(&a, why, sizeof(why));
	if (done)
		tautotune_gains(&a, &pc, &ku, &tu);
	if (json) {
		printf("{\"model\":\"autotune\",\"setpoint_c\":%.1f,\"ambient_c\":%.1f,\"medium\":\"%s\","
		       "\"soc\":%.3f,\"full_power_cover_c\":%.2f,\"done\":%s,\"reason\":\"%s\"",
		       setpoint_c, c->ambient_c, medium_name(c), c->soc, top_c, done ? "true" : "false", why);
		if (done)
			printf(",\"ku_per_c\":%.4f,\"tu_s\":%.1f,\"kp\":%.4f,\"ki\":%.6f,\"kd\":%.3f", ku, tu,
			       pc.kp, pc.ki, pc.kd);
		printf("}\n");
	} else if (done) {
		printf("%s\nthermal.kp = %.4f\nthermal.ki = %.6f\nthermal.kd = %.3f\n", why, pc.kp, pc.ki,
		       pc.kd);
	}
	if (!done)
		return aalr_cli_fail("--autotune %g: %s; the model's cover tops out near %.1f degC at full "
				     "power in %.0f degC %s",
				     setpoint_c, why, top_c, c->ambient_c, medium_name(c));
	return 0;
}

int model_cmd_heat(int argc, char **argv, bool own_program)
{
	static const struct option lo[] = {
		{"start", required_argument, NULL, 's'},   {"ambient", required_argument, NULL, 'a'},
		{"water", no_argument, NULL, 'w'},         {"rowing", no_argument, NULL, 'r'},
		{"soc", required_argument, NULL, 'c'},     {"duty", required_argument, NULL, 'd'},
		{"target", required_argument, NULL, 't'},  {"autotune", required_argument, NULL, 'A'},
		{"json", no_argument, NULL, 'j'},          {"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},       {NULL, 0, NULL, 0},
	};
	const struct aalr_cli_doc *doc = own_program ? &heat_doc_own : &heat_doc_model;
	struct tmodel_config c;
	struct tmodel_heat_events ev;
	struct heat_out o = {0};
	double duty = 1, target = 40, tune_c = 0;
	bool water = false, rowing = false, tune = false, have_duty = false, have_target = false;
	int ch;

	tmodel_config_default(&c);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		bool ok = true;

		switch (ch) {
		case 's': ok = model_number("start", optarg, -20, 60, &c.start_c); break;
		case 'a': ok = model_number("ambient", optarg, -20, 60, &c.ambient_c); break;
		case 'w': water = true; c.h_w_m2k = TMODEL_H_WATER; break;
		case 'r': rowing = true; c.h_w_m2k = TMODEL_H_ROWING; break;
		case 'c': ok = model_number("soc", optarg, 0, 1, &c.soc); break;
		case 'd': ok = model_number("duty", optarg, 0, 1, &duty); have_duty = true; break;
		case 't': ok = model_number("target", optarg, -20, 80, &target); have_target = true; break;
		case 'A': ok = model_number("autotune", optarg, -20, 50, &tune_c); tune = true; break;
		case 'j': o.json = true; break;
		case 'h': return aalr_cli_help(doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
		if (!ok)
			return 2;
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (water && rowing)
		return aalr_cli_usage("--water with --rowing: one medium (--rowing is water while rowing)");
	if (tune && have_duty)
		return aalr_cli_usage("--autotune with --duty: the tuner switches the duty itself");
	if (tune && have_target)
		return aalr_cli_usage("--autotune with --target: the tuner's setpoint is --autotune's");
	if (tune && !(tune_c > c.ambient_c + 0.5))
		return aalr_cli_usage("--autotune %g with --ambient %g: the setpoint must be above the "
				      "ambient (by more than the tuner's 0.5 degC hysteresis)",
				      tune_c, c.ambient_c);
	if (tune)
		return autotune(&c, tune_c, o.json);

	if (o.json)
		printf("{\"model\":\"heat\",\"joints\":3,\"string_w\":%.2f,\"start_c\":%.1f,\"ambient_c\":%.1f,"
		       "\"medium\":\"%s\",\"soc\":%.3f,\"duty\":%.3f,\"target_c\":%.1f,\"curve\":[",
		       tmodel_string_power_w(&c, duty), c.start_c, c.ambient_c, medium_name(&c), c.soc, duty,
		       target);
	else
		printf("three joints in series, %.1f W in the string, %.1f degC start, %.1f degC %s\n"
		       "%6s %9s %9s %9s %7s\n",
		       tmodel_string_power_w(&c, duty), c.start_c, c.ambient_c, medium_name(&c), "t_s",
		       "heater_C", "gallium_C", "cover_C", "liquid");
	tmodel_heat_run(&c, duty, target, HEAT_MAX_S, HEAT_EVERY_S, heat_row, &o, &ev);
	if (o.json) {
		printf("],\"liquid_at_start\":%s,", ev.liquid_at_start ? "true" : "false");
		json_time("melt_start_s", ev.melt_s, true);
		json_time("all_liquid_s", ev.liquid_s, true);
		json_time("time_to_target_s", ev.reach_s, false);
		printf("}\n");
	} else {
		char line[160];

		tmodel_heat_describe(&ev, target, HEAT_MAX_S, line, sizeof(line));
		printf("%s\n", line);
	}
	if (fflush(stdout) != 0)
		return aalr_cli_fail("stdout: write failed");
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * aalr-heat: the heating curve of an arm's three joints (one heater string)
 * from the VSJ model: every 10 s, and when melting starts, when the gallium
 * is all liquid and when the cover reaches the target.
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tautotune.h"
#include "tmodel.h"

static void print_row(void *ctx, double t, const struct tmodel *m)
{
	(void)ctx;
	printf("%6.0f %9.2f %9.2f %9.2f %7.2f\n", t, m->t_heater, m->t_ga, m->t_cover, m->phi);
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"start", required_argument, NULL, 's'}, {"ambient", required_argument, NULL, 'a'},
		{"water", no_argument, NULL, 'w'}, {"rowing", no_argument, NULL, 'r'},
		{"soc", required_argument, NULL, 'c'}, {"target", required_argument, NULL, 't'},
		{"duty", required_argument, NULL, 'd'}, {"autotune", required_argument, NULL, 'A'},
		{"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0},
	};
	struct tmodel_config c;
	struct tmodel m;
	double target = 40, duty = 1, tune_c = 0;
	int ch;

	tmodel_config_default(&c);
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (ch) {
		case 's': c.start_c = atof(optarg); break;
		case 'a': c.ambient_c = atof(optarg); break;
		case 'w': c.h_w_m2k = TMODEL_H_WATER; break;
		case 'r': c.h_w_m2k = TMODEL_H_ROWING; break;
		case 'c': c.soc = atof(optarg); break;
		case 't': target = atof(optarg); break;
		case 'd': duty = atof(optarg); break;
		case 'A': tune_c = atof(optarg); break;
		case 'h':
			printf("usage: aalr-heat [--start C] [--ambient C] [--water|--rowing] [--soc 0..1]\n"
			       "                 [--target C] [--duty 0..1] [--autotune SETPOINT_C]\n"
			       "  --autotune: relay-tune the PID on the model at SETPOINT_C and print\n"
			       "  the gains (aalr-rt runs the same tuner on the live joints)\n");
			return 0;
		default: return 2;
		}
	}
	tmodel_init(&m, &c);
	if (tune_c > 0) {
		struct tautotune_config tc = {.setpoint_c = tune_c, .hyst_c = 0.5, .duty_high = 1,
					      .duty_low = 0, .cycles = 3, .max_s = 3600,
					      .max_c = tune_c + 15};
		struct tpid_config pc = {0};
		struct tautotune a;
		char why[200];
		double ku, tu;

		if (tautotune_init(&a, &tc) != 0)
			return 2;
		while (tautotune_state(&a) == TAUTOTUNE_RUNNING)
			tmodel_step(&m, tautotune_step(&a, m.sensor_c, 0.1), 0.1);
		printf("%s\n", tautotune_describe(&a, why, sizeof(why)));
		if (tautotune_state(&a) != TAUTOTUNE_DONE)
			return 1;
		tautotune_gains(&a, &pc, &ku, &tu);
		printf("thermal.kp = %.4f\nthermal.ki = %.6f\nthermal.kd = %.3f\n", pc.kp, pc.ki, pc.kd);
		return 0;
	}
	printf("three joints in series, %.1f W in the string, %.1f degC start, %.1f degC %s\n",
	       tmodel_string_power_w(&c, duty), c.start_c, c.ambient_c,
	       c.h_w_m2k == TMODEL_H_AIR ? "air" : c.h_w_m2k == TMODEL_H_WATER ? "water" : "water, rowing");
	printf("%6s %9s %9s %9s %7s\n", "t_s", "heater_C", "gallium_C", "cover_C", "liquid");
	struct tmodel_heat_events ev;

	tmodel_heat_run(&c, duty, target, 600, 10, print_row, NULL, &ev);
	char line[160];

	tmodel_heat_describe(&ev, target, 600, line, sizeof(line));
	printf("%s\n", line);
	return 0;
}

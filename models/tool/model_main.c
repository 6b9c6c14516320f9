/* SPDX-License-Identifier: MIT */
/*
 * aalr-model: the plant models offline.
 *
 *   aalr-model heat [--start C] [--ambient C] [--water|--rowing] [--soc F] [--duty D]
 *                   [--target C] [--autotune C] [--json]         (model_heat.c)
 *   aalr-model stiffness [--step PHI] [--json]
 *   aalr-model sweep|point|force ...                              (model_swim.c)
 *
 * Readable tables by default, one JSON object with --json. Exit 0, 1 when
 * something failed at run time, 2 for a usage error (one line on stderr).
 */
#include <getopt.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "aalr_cli.h"
#include "model_tool.h"
#include "tmodel.h"

static const struct aalr_cli_doc main_doc = {
	.summary = "the robot's plant models offline (heat, stiffness, rowing on the rail or held)",
	.usage = "COMMAND [OPTIONS]   (COMMAND --help for its options)",
	.options = "  commands:\n"
		   "      heat            the heating curve of an arm's three gallium joints, or\n"
		   "                      --autotune (aalr-heat is the same command)\n"
		   "      stiffness       a joint's stiffness by liquid fraction\n"
		   "      sweep           mean rail speed over a grid of amplitude x frequency\n"
		   "      point           one stroke on the rail, held, or free in the plane\n"
		   "      force           one arm held still: its propulsion force (the paper's Fig. 6)\n",
	.example = "  aalr-model heat\n"
		   "  aalr-model sweep --accel 100 --csv accel.csv\n"
		   "  aalr-model point --amplitude 110 --freq 1.0 --accel 100\n",
	.notes = "Every command prints a readable table, or with --json one JSON object on one\n"
		 "line of stdout (not JSON Lines: one object per run).\n",
};

static const struct aalr_cli_doc stiffness_doc = {
	.summary = "stiffness: a VSJ's stiffness and yield moment by the gallium's liquid fraction",
	.usage = "stiffness [--step PHI] [--json]",
	.options = "      --step PHI      liquid fraction between rows, in [0.01, 1] (default 0.1);\n"
		   "                      the rows are 0, PHI, 2 PHI, ... and always 1\n"
		   "      --json          one JSON object (one line) on stdout instead of the table\n",
	.example = "  aalr-model stiffness --step 0.25\n",
	.notes = "Columns: liquid (fraction 0..1), K_J_Nm_per_rad (bending in the rowing plane),\n"
		 "K_vert_Nm_per_rad (bending about the width axis), yield_Nm (the moment that\n"
		 "cracks the solid gallium; 0 when none is left).\n",
};

static int cmd_stiffness(int argc, char **argv)
{
	static const struct option lo[] = {
		{"step", required_argument, NULL, 's'},
		{"json", no_argument, NULL, 'j'},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	double step = 0.1;
	bool json = false;
	int ch;

	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 's':
			if (!model_number("step", optarg, 0.01, 1, &step))
				return 2;
			break;
		case 'j': json = true; break;
		case 'h': return aalr_cli_help(&stiffness_doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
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
	if (fflush(stdout) != 0)
		return aalr_cli_fail("stdout: write failed");
	return 0;
}

int main(int argc, char **argv)
{
	aalr_cli_begin(argv[0]);
	if (argc < 2)
		return aalr_cli_usage("want a command: heat, stiffness, sweep, point or force (see %s --help)",
				      aalr_cli_name());
	if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))
		return aalr_cli_help(&main_doc);
	if (!strcmp(argv[1], "--version"))
		return aalr_cli_version();
	if (!strcmp(argv[1], "heat"))
		return model_cmd_heat(argc - 1, argv + 1, false);
	if (!strcmp(argv[1], "stiffness"))
		return cmd_stiffness(argc - 1, argv + 1);
	if (!strcmp(argv[1], "sweep"))
		return model_cmd_sweep(argc - 1, argv + 1);
	if (!strcmp(argv[1], "point"))
		return model_cmd_point(argc - 1, argv + 1);
	if (!strcmp(argv[1], "force"))
		return model_cmd_force(argc - 1, argv + 1);
	if (argv[1][0] == '-')
		return aalr_cli_bad_option(argv[1]);
	return aalr_cli_usage("%s: unknown command, want heat, stiffness, sweep, point or force", argv[1]);
}

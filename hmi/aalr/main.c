/* SPDX-License-Identifier: MIT */
/*
 * aalr: the operator's program. A dispatcher: `aalr COMMAND ...` hands the
 * rest of the command line to the module that owns COMMAND (hmi/ctl,
 * hmi/simrun, hmi/plot, hmi/top), argv[0] being the command's name.
 *
 * Exit status (every command): 0 ok, 1 failed, 2 usage.
 */
#include <stdio.h>
#include <string.h>

#include "aalr_cli.h"
#include "aalr_ctl.h"
#include "aalr_plot.h"
#include "aalr_simrun.h"
#include "aalr_top.h"

static const struct aalr_cli_doc doc = {
	.summary = "the operator's program: run the simulated robot, command the supervisor, watch, plot",
	.usage = "COMMAND [OPTIONS] | --help | --version",
	.options =
	"Commands (each takes --help):\n"
	"  sim [SCRIPT] [--cold]   aalr-sim, aalr-rt and aalr-supervisor on config/sim.ini,\n"
	"                          SCRIPT run (default experiments/paper-quick.lua), plots\n"
	"  status                  mode, state, temperatures, arms, loop timing\n"
	"  mode aerial|aquatic     a mode transition (waits for it)\n"
	"  row --amplitude DEG --freq HZ [--accel REG] [--offset DEG]\n"
	"  stop                    stop rowing at a stroke end\n"
	"  heat TARGET_C|off [--zone N]\n"
	"  run SCRIPT              run an experiment script\n"
	"  abort                   abort the running script\n"
	"  reset                   reset a fault whose cause is gone\n"
	"  estop                   emergency stop\n"
	"  log                     follow the events\n"
	"  trials [RUN]            the trials of a run (default: the latest)\n"
	"  runs                    the run folders\n"
	"  top                     a live terminal view\n"
	"  plot RUN_DIR            PNG plots of a run\n"
	"Options:\n"
	"  -h, --help              this help\n"
	"      --version           the build's version\n",
	.example =
	"  build/bin/aalr sim\n"
	"  build/bin/aalr status --json\n",
	.notes = "Exit status: 0 ok, 1 failed, 2 usage.\n",
};

struct command {
	const char *name;
	int (*main)(int argc, char **argv);
};

static const struct command commands[] = {
	{"sim", aalr_simrun_main},   {"status", aalr_ctl_main}, {"mode", aalr_ctl_main},
	{"row", aalr_ctl_main},      {"stop", aalr_ctl_main},   {"heat", aalr_ctl_main},
	{"run", aalr_ctl_main},      {"abort", aalr_ctl_main},  {"reset", aalr_ctl_main},
	{"estop", aalr_ctl_main},    {"log", aalr_ctl_main},    {"trials", aalr_ctl_main},
	{"runs", aalr_ctl_main},     {"top", aalr_top_main},    {"plot", aalr_plot_main},
};

int main(int argc, char **argv)
{
	aalr_cli_begin(argv[0]);
	if (argc < 2)
		return aalr_cli_usage("COMMAND: required (aalr --help lists them)");
	if (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0)
		return aalr_cli_help(&doc);
	if (strcmp(argv[1], "--version") == 0)
		return aalr_cli_version();
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (strcmp(argv[1], commands[i].name) == 0)
			return commands[i].main(argc - 1, argv + 1);
	if (argv[1][0] == '-')
		return aalr_cli_usage("%s: unknown option", argv[1]);
	return aalr_cli_usage("%s: unknown command (aalr --help lists them)", argv[1]);
}

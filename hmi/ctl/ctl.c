/* SPDX-License-Identifier: MIT */
/*
 * The control-socket commands' command lines: the global options, each
 * command's own, their numbers (common/aalr_cli.h: strict and ranged, so
 * NaN and Inf never reach the socket), then the command. Every usage error
 * is found here, before anything connects.
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_cli.h"
#include "aalr_ctl.h"
#include "ctl_internal.h"

#define GLOBAL_OPTIONS                                                                         \
	"      --config FILE   the configuration whose [supervisor] socket is used (default:\n"  \
	"                      $AALR_CONFIG, then /etc/aalr/aalr.ini, then config/aalr.ini)\n"   \
	"      --socket PATH   the control socket (overrides the configuration's)\n"             \
	"      --json          machine output on stdout: one JSON object (JSON Lines, one\n"    \
	"                      object a line, for log and run --follow)\n"                        \
	"      --timeout S     the longest wait for each answer, s (default 10)\n"

enum opt_bit {
	O_AMPLITUDE = 1u << 0,
	O_FREQ = 1u << 1,
	O_ACCEL = 1u << 2,
	O_OFFSET = 1u << 3,
	O_ZONE = 1u << 4,
	O_FOLLOW = 1u << 5,
	O_COUNT = 1u << 6,
};

struct command {
	const char *name;
	unsigned opts;       /* enum opt_bit allowed */
	int operands;        /* 0 none, 1 one required, -1 one optional */
	int (*run)(struct ctl *g);
	struct aalr_cli_doc doc;
};

static const struct command commands[] = {
	{"status", 0, 0, ctl__simple,
	 {.summary = "status: the supervisor's mode, RT's state and faults, per zone temperature "
		     "and target, per arm goal/present/current, the stroke, loop timing",
	  .usage = "status [OPTIONS]",
	  .options = GLOBAL_OPTIONS,
	  .example = "  aalr status\n  aalr status --json | jq .zones\n",
	  .notes = "--json: the supervisor's status result, one object.\n"}},
	{"mode", 0, 1, ctl__mode,
	 {.summary = "mode: a mode transition, aerial or aquatic, waited for (progress while the "
		     "joints heat or freeze)",
	  .usage = "mode aerial|aquatic [OPTIONS]",
	  .options = GLOBAL_OPTIONS
	  "                      (mode: also the longest the transition is waited for;\n"
	  "                      default: until it ends)\n",
	  .example = "  aalr mode aquatic\n  aalr mode aerial --timeout 600\n",
	  .notes = "Progress (temperatures against the target, the time left at the rate the\n"
		   "joints are warming) on stderr when it is a terminal. --json: one object at the\n"
		   "end, {\"mode\", \"requested\", \"ok\", \"waited_s\"}. Exit 1 when the machine\n"
		   "refuses, faults or ends elsewhere, or --timeout passes (the transition goes on).\n"}},
	{"row", O_AMPLITUDE | O_FREQ | O_ACCEL | O_OFFSET, 0, ctl__simple,
	 {.summary = "row: start rowing, or change the stroke at the next stroke boundary "
		     "(aquatic mode)",
	  .usage = "row --amplitude DEG --freq HZ [--accel REG] [--offset DEG] [OPTIONS]",
	  .options = "      --amplitude DEG the stroke, peak to peak, deg (0.1 .. 180; required)\n"
		     "      --freq HZ       strokes a second, Hz (0.01 .. 5; required)\n"
		     "      --accel REG     Profile Acceleration, the paper's alpha (0 .. 32767;\n"
		     "                      default 0: constant speed within a stroke)\n"
		     "      --offset DEG    power/recovery asymmetry, deg (-180 .. 180; default 0)\n"
		     GLOBAL_OPTIONS,
	  .example = "  aalr row --amplitude 60 --freq 1\n"
		     "  aalr row --amplitude 90 --freq 0.5 --accel 20 --offset 10\n",
	  .notes = "The supervisor checks the stroke against the configuration's [envelope].\n"
		   "--json: {\"mode\"}.\n"}},
	{"stop", 0, 0, ctl__simple,
	 {.summary = "stop: stop rowing at the end of the current stroke",
	  .usage = "stop [OPTIONS]", .options = GLOBAL_OPTIONS, .example = "  aalr stop\n",
	  .notes = "--json: {\"mode\"}.\n"}},
	{"heat", O_ZONE, 1, ctl__simple,
	 {.summary = "heat: a zone's heater target, or off",
	  .usage = "heat TARGET_C|off [--zone N] [OPTIONS]",
	  .options = "      --zone N        the zone, 1 .. 4 (default: every zone)\n" GLOBAL_OPTIONS,
	  .example = "  aalr heat 40\n  aalr heat off --zone 2\n",
	  .notes = "TARGET_C: degC, 1 .. 100 (the supervisor refuses above the zones' "
		   "target_max_c).\n--json: {\"zone_mask\", \"target_c\"}.\n"}},
	{"run", O_FOLLOW, 1, ctl__run,
	 {.summary = "run: run an experiment script (Lua; experiments/README.md)",
	  .usage = "run SCRIPT|- [--follow] [OPTIONS]",
	  .options = "      --follow        print each trial's row as it finishes, until the "
		     "script ends\n"
		     "                      (the default when stdout is a terminal)\n" GLOBAL_OPTIONS
		     "                      (with --follow: also the longest the script is "
		     "followed)\n",
	  .example = "  aalr run experiments/paper-quick.lua\n"
		     "  aalr run - --follow --json < my.lua\n",
	  .notes = "SCRIPT is read here and sent as text (- reads stdin; at most 1 MiB).\n"
		   "Following, Ctrl-C stops following only: the script goes on (aalr abort).\n"
		   "--json: {\"started\"} without --follow; with it JSON Lines: one object per\n"
		   "trial (the trials fields), then {\"script\": \"done\"|\"aborted\", \"text\"}.\n"
		   "Exit 1 when the supervisor refuses it or, followed, it is aborted.\n"}},
	{"abort", 0, 0, ctl__simple,
	 {.summary = "abort: abort the running script (the robot to the script-abort safe state)",
	  .usage = "abort [OPTIONS]", .options = GLOBAL_OPTIONS, .example = "  aalr abort\n",
	  .notes = "--json: {\"aborted\"}.\n"}},
	{"reset", 0, 0, ctl__simple,
	 {.summary = "reset: reset a latched fault whose cause is gone (or leave estop)",
	  .usage = "reset [OPTIONS]", .options = GLOBAL_OPTIONS, .example = "  aalr reset\n",
	  .notes = "--json: {\"mode\"}.\n"}},
	{"estop", 0, 0, ctl__simple,
	 {.summary = "estop: emergency stop: torque off and heaters off at once",
	  .usage = "estop [OPTIONS]", .options = GLOBAL_OPTIONS, .example = "  aalr estop\n",
	  .notes = "Left only by aalr reset. --json: {\"mode\"}.\n"}},
	{"log", O_COUNT, 0, ctl__log,
	 {.summary = "log: follow the events (RT's events and every line the supervisor prints)",
	  .usage = "log [--count N] [OPTIONS]",
	  .options = "      --count N       stop after N events (1 .. 1000000; default: follow "
		     "until Ctrl-C)\n" GLOBAL_OPTIONS
		     "                      (log: also the longest it follows; default: no limit)\n",
	  .example = "  aalr log\n  aalr log --count 10 --json\n",
	  .notes = "--json: JSON Lines, one event's params a line: {\"source\": \"sup\", "
		   "\"text\"} or\n{\"source\": \"rt\", \"seq\", \"t_mono_ns\", \"kind\", "
		   "\"ref_seq\"}.\n"}},
	{"trials", 0, -1, ctl__trials,
	 {.summary = "trials: the trials of a run (its trials.csv)",
	  .usage = "trials [RUN] [OPTIONS]",
	  .options = GLOBAL_OPTIONS,
	  .example = "  aalr trials\n  aalr trials runs/session-20260101T120000Z --json\n",
	  .notes = "RUN: a run folder's name (in the supervisor's runs_dir, which it names as an\n"
		   "absolute path: found from any working directory) or a path (with a '/': read\n"
		   "as given, without asking the supervisor); default the latest.\n"
		   "--json: {\"run\": PATH, \"trials\": [{the trials.csv columns}]}.\n"}},
	{"runs", 0, 0, ctl__simple,
	 {.summary = "runs: the run folders, and the one being written",
	  .usage = "runs [OPTIONS]", .options = GLOBAL_OPTIONS, .example = "  aalr runs\n",
	  .notes = "--json: {\"runs_dir\", \"runs\": [NAME], \"current\": PATH|null}; runs_dir and\n"
		   "current are absolute (a relative [supervisor] runs_dir is the supervisor's\n"
		   "working directory's at its start).\n"}},
};

enum {
	L_CONFIG = 256, L_SOCKET, L_JSON, L_TIMEOUT, L_AMPLITUDE, L_FREQ, L_ACCEL, L_OFFSET,
	L_ZONE, L_FOLLOW, L_COUNT, L_HELP, L_VERSION,
};

static const struct option long_opts[] = {
	{"config", required_argument, NULL, L_CONFIG},
	{"socket", required_argument, NULL, L_SOCKET},
	{"json", no_argument, NULL, L_JSON},
	{"timeout", required_argument, NULL, L_TIMEOUT},
	{"amplitude", required_argument, NULL, L_AMPLITUDE},
	{"freq", required_argument, NULL, L_FREQ},
	{"accel", required_argument, NULL, L_ACCEL},
	{"offset", required_argument, NULL, L_OFFSET},
	{"zone", required_argument, NULL, L_ZONE},
	{"follow", no_argument, NULL, L_FOLLOW},
	{"count", required_argument, NULL, L_COUNT},
	{"help", no_argument, NULL, L_HELP},
	{"version", no_argument, NULL, L_VERSION},
	{NULL, 0, NULL, 0},
};

static const unsigned opt_bits[] = {
	[L_AMPLITUDE - L_CONFIG] = O_AMPLITUDE, [L_FREQ - L_CONFIG] = O_FREQ,
	[L_ACCEL - L_CONFIG] = O_ACCEL,		[L_OFFSET - L_CONFIG] = O_OFFSET,
	[L_ZONE - L_CONFIG] = O_ZONE,		[L_FOLLOW - L_CONFIG] = O_FOLLOW,
	[L_COUNT - L_CONFIG] = O_COUNT,
};

static int number(const char *flag, const char *text, double lo, double hi, double *out,
		  bool *have)
{
	char err[160];

	if (aalr_cli_parse_double(flag, text, lo, hi, out, err, sizeof(err)))
		return aalr_cli_usage("%s", err);
	if (have)
		*have = true;
	return 0;
}

static int integer(const char *flag, const char *text, uint64_t lo, uint64_t hi, uint64_t *out)
{
	char err[160];

	return aalr_cli_parse_u64(flag, text, lo, hi, out, err, sizeof(err))
		       ? aalr_cli_usage("%s", err)
		       : 0;
}

/* One option of @cmd: 0, or the usage error's exit code. */
static int option(struct ctl *g, const struct command *cmd, int ch, const char *arg,
		  const char *word)
{
	uint64_t u;
	double s;
	int rc = 0;

	if (ch >= L_AMPLITUDE && ch <= L_COUNT && !(cmd->opts & opt_bits[ch - L_CONFIG]))
		return aalr_cli_usage("--%s: not an option of %s (see aalr %s --help)",
				      long_opts[ch - L_CONFIG].name, cmd->name, cmd->name);
	switch (ch) {
	case L_CONFIG: g->config = arg; break;
	case L_SOCKET:
		if (!arg[0] || strlen(arg) >= 108)
			return aalr_cli_usage("--socket %s: want a path of 1 .. 107 bytes", arg);
		g->socket_opt = arg;
		break;
	case L_JSON: g->json = true; break;
	case L_TIMEOUT:
		rc = number("--timeout", arg, 0.001, 86400, &s, NULL);
		g->timeout_ms = (int)(s * 1000.0 + 0.5);
		g->timeout_set = true;
		break;
	case L_AMPLITUDE:
		rc = number("--amplitude", arg, 0.1, 180, &g->amplitude_deg, &g->have_amplitude);
		break;
	case L_FREQ: rc = number("--freq", arg, 0.01, 5, &g->freq_hz, &g->have_freq); break;
	case L_ACCEL:
		rc = integer("--accel", arg, 0, 32767, &u);
		g->accel_reg = (double)u;
		g->have_accel = true;
		break;
	case L_OFFSET:
		rc = number("--offset", arg, -180, 180, &g->offset_deg, &g->have_offset);
		break;
	case L_ZONE:
		rc = integer("--zone", arg, 1, 4, &u);
		g->zone = (long)u;
		break;
	case L_FOLLOW: g->follow = true; break;
	case L_COUNT: rc = integer("--count", arg, 1, 1000000, &g->count); break;
	default: return aalr_cli_bad_option(word);
	}
	return rc;
}

/* The operand's own checks, still before anything is sent. */
static int check_operands(const struct ctl *g, const struct command *cmd)
{
	double t;

	if (cmd->operands == 1 && !g->operand) {
		if (strcmp(cmd->name, "mode") == 0)
			return aalr_cli_usage("mode: want aerial or aquatic");
		if (strcmp(cmd->name, "heat") == 0)
			return aalr_cli_usage("heat: want TARGET_C (degC) or off");
		return aalr_cli_usage("%s: want SCRIPT (a file, or - for stdin)", cmd->name);
	}
	if (strcmp(cmd->name, "mode") == 0 && strcmp(g->operand, "aerial") != 0 &&
	    strcmp(g->operand, "aquatic") != 0)
		return aalr_cli_usage("mode %s: want aerial or aquatic", g->operand);
	if (strcmp(cmd->name, "heat") == 0 && strcmp(g->operand, "off") != 0 &&
	    number("TARGET_C", g->operand, 1, 100, &t, NULL))
		return 2;
	if (strcmp(cmd->name, "row") == 0 && !g->have_amplitude)
		return aalr_cli_usage("--amplitude: required (deg, peak to peak)");
	if (strcmp(cmd->name, "row") == 0 && !g->have_freq)
		return aalr_cli_usage("--freq: required (Hz)");
	if (strcmp(cmd->name, "run") == 0 && !g->operand[0])
		return aalr_cli_usage("run: want SCRIPT (a file, or - for stdin)");
	return 0;
}

static int parse(struct ctl *g, const struct command *cmd, int argc, char **argv)
{
	int ch, rc;

	opterr = 0;
	optind = 1;
	while ((ch = getopt_long(argc, argv, "+h", long_opts, NULL)) != -1 || optind < argc) {
		if (ch == -1) {
			/* an operand; options may follow it */
			const char *w = argv[optind++];

			if (cmd->operands == 0 || g->operand)
				return aalr_cli_bad_operand(w);
			g->operand = w;
			continue;
		}
		if (ch == 'h' || ch == L_HELP)
			return -1;
		if (ch == L_VERSION)
			return -2;
		if (ch == '?' || ch == ':')
			return aalr_cli_bad_option(argv[optind - 1]);
		rc = option(g, cmd, ch, optarg, argv[optind - 1]);
		if (rc)
			return rc;
	}
	return check_operands(g, cmd);
}

int aalr_ctl_main(int argc, char **argv)
{
	struct ctl g = {.timeout_ms = 10000};
	const struct command *cmd = NULL;
	int rc;

	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (strcmp(argv[0], commands[i].name) == 0)
			cmd = &commands[i];
	if (!cmd)
		return aalr_cli_usage("%s: unknown command (aalr --help lists them)", argv[0]);
	g.cmd = cmd->name;
	rc = parse(&g, cmd, argc, argv);
	if (rc == -1)
		return aalr_cli_help(&cmd->doc);
	if (rc == -2)
		return aalr_cli_version();
	if (rc)
		return rc;
	rc = ctl__resolve(&g);
	return rc ? rc : cmd->run(&g);
}

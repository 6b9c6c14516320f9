/* SPDX-License-Identifier: MIT */
/*
 * aalr-supervisor: the non-RT half (issue 15). Attaches aalr-rt's segment,
 * renews its lease, runs the mode machine and experiment scripts.
 *
 * Exit status: 0 stopped by a signal (or --exit-after-run and the script
 * done); 1 could not start (aalr-rt not running, another layout version,
 * the script unreadable) or the script was aborted; 2 usage or the
 * configuration refused or unreadable (as aalr-rt).
 */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_cli.h"
#include "sup_app.h"

static const struct aalr_cli_doc doc = {
	.summary = "the supervisor: aerial/aquatic modes, experiment scripts and the RT lease",
	.usage = "--config FILE [--name NAME] [--run SCRIPT] [--exit-after-run]",
	.options =
	"  -c, --config FILE     the configuration (the INI aalr-rt runs; its [supervisor]\n"
	"                        section); required\n"
	"  -n, --name NAME       the session's name (default: supervisor.name, \"session\")\n"
	"  -r, --run SCRIPT      run the Lua experiment script SCRIPT once attached\n"
	"      --exit-after-run  exit when the script ends (0 done, 1 aborted)\n"
	"  -h, --help            this help\n"
	"      --version         the build's version\n",
	.example =
	"  build/bin/aalr-supervisor --config config/sim.ini --run experiments/sweep.lua\n",
	.notes =
	"Running: \"aalr-supervisor: ready: shm NAME, lease renewed, pid P\" on stdout once it\n"
	"has attached aalr-rt's segment and renewed the lease (wait for it); then one line per\n"
	"mode transition, script mark/log and trial, each starting with the UTC time.\n"
	"Run log: supervisor.runs_dir (default runs/; a relative one is taken against the\n"
	"working directory at start and named absolute on the socket, so `aalr trials` finds\n"
	"it from anywhere) gets a folder <UTC>-NAME for the session and one per script run\n"
	"(telemetry.csv, events.log, trials.csv, meta.json);\n"
	"a restart after kill -9 resumes without losing or repeating a telemetry row.\n"
	"AALR_LOG_BACKEND=pwrite: the pwrite(2) writer instead of io_uring.\n"
	"At start a fault latched in RT puts the mode machine in FAULT; a script that ran when\n"
	"a previous supervisor died is never resumed. SIGTERM/SIGINT: a running script is\n"
	"aborted (stop at a stroke end, heat per supervisor.abort_heat), then exit 0.\n"
	"Exit status: 0 done, 1 could not start or the script was aborted, 2 usage or\n"
	"configuration refused.\n",
};

/* The config's text for meta.json (aalr_conf_load() read it already; a
 * file that changed in between is the one the run log then records).
 * NULL when unreadable: meta.json says null. At most 1 MiB. */
static char *config_text(const char *path)
{
	FILE *f = fopen(path, "rb");
	char *buf = f ? malloc(1024 * 1024 + 1) : NULL;
	size_t n = 0;

	if (buf) {
		n = fread(buf, 1, 1024 * 1024, f);
		buf[n] = '\0';
	}
	if (f)
		fclose(f);
	return buf;
}

struct opts {
	const char *config, *name, *run;
	bool exit_after_run;
};

static int parse(int argc, char **argv, struct opts *o)
{
	enum { OPT_VERSION = 256, OPT_EXIT };
	static const struct option longs[] = {
		{"config", required_argument, NULL, 'c'},
		{"name", required_argument, NULL, 'n'},
		{"run", required_argument, NULL, 'r'},
		{"exit-after-run", no_argument, NULL, OPT_EXIT},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, OPT_VERSION},
		{NULL, 0, NULL, 0},
	};
	int ch;

	opterr = 0;
	while ((ch = getopt_long(argc, argv, "c:n:r:h", longs, NULL)) != -1) {
		switch (ch) {
		case 'c': o->config = optarg; break;
		case 'n': o->name = optarg; break;
		case 'r': o->run = optarg; break;
		case OPT_EXIT: o->exit_after_run = true; break;
		case 'h': return aalr_cli_help(&doc) - 100;
		case OPT_VERSION: return aalr_cli_version() - 100;
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (!o->config)
		return aalr_cli_usage("--config FILE: required");
	if (o->name && !(o->name[0] && strlen(o->name) < 64 && !strchr(o->name, '/')))
		return aalr_cli_usage("--name %s: want 1 .. 63 characters without '/'", o->name);
	if (o->exit_after_run && !o->run)
		return aalr_cli_usage("--exit-after-run: only with --run SCRIPT");
	return 0;
}

int main(int argc, char **argv)
{
	static struct aalr_conf conf;
	static struct sup_app_config cfg;
	struct opts o = {0};
	struct sup_app *a;
	char err[512], *text;
	int rc;

	aalr_cli_begin(argv[0]);
	rc = parse(argc, argv, &o);
	if (rc)
		return rc < 0 ? rc + 100 : rc;
	rc = aalr_conf_load(&conf, o.config, err, sizeof(err));
	if (rc)
		return aalr_cli_usage("%s", err);
	if (sup_app_config_from(&cfg, &conf, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s: %s", o.config, err);
	cfg.name = o.name ? o.name : conf.supervisor.name;
	cfg.exit_after_run = o.exit_after_run;
	text = config_text(o.config);
	cfg.config_text = text;
	if (sup_app_open(&a, &cfg, err, sizeof(err)) != 0) {
		free(text);
		return aalr_cli_fail("%s", err);
	}
	sup_app_ready(a);
	if (o.run && sup_app_run_script(a, o.run, err, sizeof(err)) != 0) {
		sup_app_close(a);
		free(text);
		return aalr_cli_fail("%s", err);
	}
	rc = sup_app_loop(a);
	sup_app_close(a);
	free(text);
	if (rc < 0)
		return aalr_cli_fail("the loop: %s", strerror(-rc));
	return rc;
}

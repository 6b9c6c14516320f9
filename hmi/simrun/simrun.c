/* SPDX-License-Identifier: MIT */
/*
 * `aalr sim`: the simulated robot as three real processes (aalr-sim, aalr-rt,
 * aalr-supervisor), one experiment script through the supervisor, and aalr
 * itself as the lab assistant: it moves the robot between air, a tank and
 * an ice bath and closes the stiffness fixture while the probe runs,
 * through aalr-sim's command FIFO, telling the supervisor each medium
 * through its control socket.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "aalr_cli.h"
#include "aalr_conf.h"
#include "aalr_err.h"
#include "aalr_simrun.h"
#include "simrun_internal.h"
#include "sup_socket.h"

/* The default start: 1 K under the supervisor's freeze_below_c (26 degC),
 * so the start's way to aerial may leave the joints it never saw melted to
 * the probe at once (above it, it waits for 20 degC air to cool them: ~2
 * min from 29 degC), and ~5 K under gallium's melting point, so the melt
 * (mostly latent heat: ~128 s from 29 degC at full duty) stays short. */
#define START_BELOW_FREEZE_K 1.0
/*
 * The supervisor's dwell above the melted / below the frozen threshold in
 * aalr sim's copy, when the file's is longer (said on stdout). The robot's
 * 10 s (sim.ini) guard against a reading that crosses for a moment; the
 * simulated sensor has no noise (a lagged cover, in 1/16 degC steps every
 * 750 ms), and aalr-sim's truth had the gallium all liquid 7-10 s before
 * the cover read melt + margin and all solid ~7 s before the freeze's
 * evidence held, so four readings are enough here.
 */
#define DEMO_DWELL_S 3.0
/*
 * The lab's water. The trials swim in a tank at 20 degC, the coldest
 * ambient aalr-rt's heater safety credits (tsafe's, its bound 1 K colder
 * still), with the heaters on at the supervisor's aquatic target: the lab
 * tells the supervisor (the socket's `medium`) before each change it makes
 * on aalr-sim's FIFO, since in water a joint cools at full duty, which
 * tsafe takes for a failed heater while it believes the robot in air. Full
 * power holds the gallium at ~29.4 degC in that tank, under its melting
 * point but liquid (fully melted gallium supercools: nothing seeds it), so
 * the freeze needs colder water: once the heater is off for aerial
 * (TO_AERIAL.COOLING) the robot goes into an ice bath (ice and water:
 * 0 degC), where the gallium reaches its nucleation point (~20 K under the
 * melting point) and freezes.
 */
#define TANK_WATER_C 20.0
#define ICE_BATH_C 0.0
/* each call on the supervisor's socket: a connect, a request, its answer */
#define LAB_SOCKET_MS 5000
#define SIM_READY_MS 20000
#define RT_READY_MS 20000
#define SUP_READY_MS 30000
#define RT_STARTS 3
/* aalr-supervisor: a script's abort (stop at a stroke end) then exit;
 * aalr-rt: its own SIGTERM bounds add up to 8 s (rt/app/main.c). */
#define SUP_STOP_MS 20000
#define RT_STOP_MS 15000
#define SIM_STOP_MS 5000
#define KILL_MS 5000
#define PLOT_MS 120000
#define MAX_TRIALS 4096

enum { SIM, RT, SUP, N_CHILDREN };

static const struct aalr_cli_doc doc = {
	.summary = "sim: the simulated robot's three processes, an experiment script, the run folder",
	.usage = "sim [SCRIPT] [--cold] [--relaxed] [--config FILE] [--runs DIR] [--keep]",
	.options =
	"  SCRIPT              the Lua experiment (default experiments/paper-quick.lua, found\n"
	"                      in the working directory, the source tree or share/aalr/)\n"
	"      --cold          start the joints at [sim] ambient_c (default: 1 K under\n"
	"                      [supervisor] freeze_below_c, 25 degC, to keep the run short)\n"
	"      --config FILE   the simulated robot's configuration (default config/sim.ini)\n"
	"      --runs DIR      where the run folders go (default: the config's\n"
	"                      [supervisor] runs_dir, runs/)\n"
	"      --relaxed       a loaded development machine's timing, as the system tests\n"
	"                      run it: servo timeout 1 s, Bus Watchdog 2.54 s, 1000 overruns\n"
	"                      in a row before the overrun fault, a 2 s lease (make demo\n"
	"                      uses it: on a shared 2-core VM the shipped 60 ms / 100 ms\n"
	"                      latch SERVO_COMM within seconds)\n"
	"      --keep          keep the processes' logs and the config copy (a temp dir)\n"
	"                      after a good run too (a failed run always keeps them)\n",
	.example =
	"  build/bin/aalr sim\n"
	"  build/bin/aalr sim experiments/paper-full.lua --cold --runs /data/runs\n",
	.notes =
	"Starts aalr-sim, aalr-rt and aalr-supervisor (from aalr's own directory), each\n"
	"waited for by its ready line; runs SCRIPT through the supervisor, printing the\n"
	"mode transitions and each trial's row as it finishes; then the table of mean\n"
	"speeds beside the paper's, `aalr plot` of the run folder, and the folder's path.\n"
	"The lab assistant: once AQUATIC the robot goes into a 20 degC tank with the\n"
	"heaters on (`medium water 20` on aalr-sim's FIFO), once the heater is off for\n"
	"aerial into a 0 degC ice bath (the freeze), with the stiffness fixture closed\n"
	"for the probe (`clamp on`), and out of the water once frozen; before each\n"
	"change of medium it tells the supervisor (the socket's `medium`: aalr-rt's\n"
	"heater safety judges the joints' losses by it). The children's logs are\n"
	"copied into the run folder (aalr-sim.log, aalr-rt.log, aalr-supervisor.log),\n"
	"also when the run fails or is interrupted.\n"
	"Shutdown in order: supervisor, aalr-rt (ends a stroke, heaters off), aalr-sim;\n"
	"Ctrl-C first aborts the script into its safe state. Exit status: 0 the script\n"
	"done with every trial unfaulted, 1 anything failed (a child that did not come up\n"
	"or died is named with its last lines), 2 usage.\n",
};

struct opts {
	const char *script, *config, *runs;
	bool cold, keep, relaxed;
};

struct simrun {
	struct opts o;
	char bindir[PATH_MAX / 2];  /* aalr's directory: the three programs are there */
	char config[PATH_MAX];      /* the file given (or found) */
	char script[PATH_MAX];
	char work[64];              /* the temp dir: config copy, logs */
	char copy[PATH_MAX];
	char run_dir[PATH_MAX];     /* the script's run folder, once started */
	struct aalr_conf conf;
	struct simrun_child ch[N_CHILDREN];
	int sfd;
	struct timespec t0;
	int signals;
	bool failed, script_done, script_aborted;
	bool in_water, clamped;
	bool lab_stop;              /* the lab could not go on: the run ends */
	const char *untold;         /* a medium the supervisor did not answer, since untold_t0 */
	struct timespec untold_t0;
	struct sup_sock_client *cli; /* the supervisor's socket, once the lab used it */
	struct simrun_trial *trials;
	size_t n_trials;
	unsigned faulted;
};

static const char *const child_names[N_CHILDREN] = {"aalr-sim", "aalr-rt", "aalr-supervisor"};

static double since_s(const struct simrun *r)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)(t.tv_sec - r->t0.tv_sec) + (t.tv_nsec - r->t0.tv_nsec) / 1e9;
}

static void say(const struct simrun *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(const struct simrun *r, const char *fmt, ...)
{
	va_list ap;

	printf("[%6.1f s] ", since_s(r));
	va_start(ap, fmt);
	vprintf(fmt, ap);
	va_end(ap);
	putchar('\n');
	fflush(stdout);
}

/* ---- the command line ---- */

static int parse(int argc, char **argv, struct opts *o)
{
	enum { OPT_COLD = 256, OPT_CONFIG, OPT_RUNS, OPT_KEEP, OPT_VERSION, OPT_RELAXED };
	static const struct option longs[] = {
		{"cold", no_argument, NULL, OPT_COLD},
		{"config", required_argument, NULL, OPT_CONFIG},
		{"runs", required_argument, NULL, OPT_RUNS},
		{"keep", no_argument, NULL, OPT_KEEP},
		{"relaxed", no_argument, NULL, OPT_RELAXED},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, OPT_VERSION},
		{NULL, 0, NULL, 0},
	};
	int ch;

	opterr = 0;
	optind = 1;
	while ((ch = getopt_long(argc, argv, "h", longs, NULL)) != -1) {
		switch (ch) {
		case OPT_COLD: o->cold = true; break;
		case OPT_CONFIG: o->config = optarg; break;
		case OPT_RUNS: o->runs = optarg; break;
		case OPT_KEEP: o->keep = true; break;
		case OPT_RELAXED: o->relaxed = true; break;
		case 'h': return aalr_cli_help(&doc) - 100;
		case OPT_VERSION: return aalr_cli_version() - 100;
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
		if ((ch == OPT_CONFIG || ch == OPT_RUNS) && !optarg[0])
			return aalr_cli_usage("%s '': want a path",
					      ch == OPT_CONFIG ? "--config" : "--runs");
	}
	if (optind < argc)
		o->script = argv[optind++];
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (o->runs && strlen(o->runs) >= AALR_CONF_PATH_SIZE)
		return aalr_cli_usage("--runs %.40s...: longer than %d bytes", o->runs,
				      AALR_CONF_PATH_SIZE - 1);
	return 0;
}

/* The files, the configuration and its copy; usage errors before anything
 * is created (exit 2), or 0. */
static int prepare(struct simrun *r)
{
	char err[512];
	ssize_t n = readlink("/proc/self/exe", r->bindir, sizeof(r->bindir) - 1);
	char *slash;

	if (n <= 0)
		return aalr_cli_fail("/proc/self/exe: %s", strerror(errno));
	r->bindir[n] = '\0';
	slash = strrchr(r->bindir, '/');
	if (slash)
		*slash = '\0';
	if (r->o.config)
		snprintf(r->config, sizeof(r->config), "%s", r->o.config);
	else if (simrun__find("config/sim.ini", r->bindir, r->config, sizeof(r->config)) != 0)
		return aalr_cli_usage("config/sim.ini: not found (give --config FILE)");
	if (aalr_conf_load(&r->conf, r->config, err, sizeof(err)) != 0)
		return aalr_cli_usage("--config %s", err);
	if (r->o.script)
		snprintf(r->script, sizeof(r->script), "%s", r->o.script);
	else if (simrun__find("experiments/paper-quick.lua", r->bindir, r->script,
			      sizeof(r->script)) != 0)
		return aalr_cli_usage("experiments/paper-quick.lua: not found (give SCRIPT)");
	if (access(r->script, R_OK) != 0)
		return aalr_cli_usage("%s: %s", r->script, strerror(errno));
	r->conf.sim.initial_c = r->o.cold ? r->conf.sim.ambient_c
					  : r->conf.supervisor.freeze_below_c - START_BELOW_FREEZE_K;
	if (r->conf.supervisor.melted_dwell_s > DEMO_DWELL_S)
		r->conf.supervisor.melted_dwell_s = DEMO_DWELL_S;
	if (r->conf.supervisor.frozen_dwell_s > DEMO_DWELL_S)
		r->conf.supervisor.frozen_dwell_s = DEMO_DWELL_S;
	if (r->o.relaxed) {
		/* test_rt_sim's and test_sup_proc's values: a stall of a loaded
		 * machine is not taken for a dead servo or supervisor */
		r->conf.bus.servo_timeout_ms = 1000;
		r->conf.bus.watchdog_ms = 2540; /* its longest: the servo's 20 ms x 127 */
		r->conf.rt.overrun_fault_count = 1000;
		r->conf.lease.timeout_ms = 2000;
	}
	if (r->o.runs)
		snprintf(r->conf.supervisor.runs_dir, sizeof(r->conf.supervisor.runs_dir), "%s",
			 r->o.runs);
	snprintf(r->work, sizeof(r->work), "/tmp/aalr-sim-run-XXXXXX");
	if (!mkdtemp(r->work))
		return aalr_cli_fail("%s: %s", r->work, strerror(errno));
	snprintf(r->copy, sizeof(r->copy), "%s/sim.ini", r->work);
	if (simrun__config_copy(&r->conf, r->copy, err, sizeof(err)) != 0)
		return aalr_cli_fail("%s", err);
	return 0;
}

/* aalr-sim's words for [sim] medium */
static const char *medium_name(int m)
{
	return m == 0 ? "air" : m == 1 ? "water" : "rowing";
}

static void conditions(const struct simrun *r)
{
	const struct aalr_conf_sim *s = &r->conf.sim;

	printf("aalr sim: %s on %s (copy %s)\n", r->script, r->config, r->copy);
	if (r->o.cold)
		printf("world: the joints start cold, at the ambient %.1f degC (--cold)\n",
		       s->initial_c);
	else
		printf("world: the joints start solid at %.1f degC, 1 K under the supervisor's "
		       "freeze_below_c and %.1f K under\n"
		       "       gallium's melting point, to keep the run short (--cold: at the "
		       "ambient %.1f degC)\n",
		       s->initial_c, r->conf.supervisor.melt_c - s->initial_c, s->ambient_c);
	printf("dwell: melted and frozen each held %.0f s / %.0f s before the supervisor "
	       "moves on (at most %.0f s here, to keep the run short)\n",
	       r->conf.supervisor.melted_dwell_s, r->conf.supervisor.frozen_dwell_s, DEMO_DWELL_S);
	if (r->o.relaxed)
		printf("timing: --relaxed: servo timeout %u ms, Bus Watchdog %u ms, overrun fault "
		       "after %u in a row, lease %u ms (a loaded machine's stalls are not faults)\n",
		       r->conf.bus.servo_timeout_ms, r->conf.bus.watchdog_ms,
		       r->conf.rt.overrun_fault_count, r->conf.lease.timeout_ms);
	printf("world: the robot starts in %s at %.1f degC; once aquatic the lab puts it into a "
	       "%.0f degC tank\n"
	       "       with the heaters on at the aquatic target (full power cannot hold the "
	       "gallium above its\n"
	       "       melting point there; it stays liquid, supercooled: nothing seeds it), and "
	       "once the heater\n"
	       "       is off for aerial into a %.0f degC ice bath, where the gallium reaches its "
	       "nucleation point\n"
	       "       and freezes; the stiffness fixture closes for the probe, and the robot "
	       "leaves the water\n"
	       "       once frozen. The lab tells the supervisor each change of medium (aalr-rt's "
	       "heater safety\n"
	       "       judges the joints' losses by it)\n",
	       medium_name((int)s->medium), s->ambient_c, TANK_WATER_C, ICE_BATH_C);
	fflush(stdout);
}

/* ---- the lab assistant: the supervisor's socket, aalr-sim's command FIFO ---- */

static void lab(struct simrun *r, const char *cmd)
{
	char path[AALR_CONF_PATH_SIZE + 8], text[128];
	int fd, n;

	snprintf(path, sizeof(path), "%s/cmd", r->conf.sim.state_dir);
	n = snprintf(text, sizeof(text), "%s\n", cmd);
	fd = open(path, O_WRONLY | O_NONBLOCK | O_CLOEXEC);
	if (fd < 0 || write(fd, text, (size_t)n) != n)
		say(r, "lab: %s: could not send '%s': %s", path, cmd, strerror(errno));
	else
		say(r, "lab: %s", cmd);
	if (fd >= 0)
		close(fd);
}

/* The socket's `medium` {"medium": @medium, "ambient_c": @ambient_c} (the
 * temperature feeds the supervisor's thermal-model estimates): 0, or
 * -errno with the reason in @err (the supervisor's refusal in its words). */
static int tell_supervisor(struct simrun *r, const char *medium, double ambient_c, char *err,
			   size_t errlen)
{
	struct sup_rpc_error e = {0};
	json_t *params, *res = NULL;
	int rc;

	if (!r->cli) {
		rc = sup_sock_client_open(&r->cli, r->conf.supervisor.socket, LAB_SOCKET_MS, err,
					  errlen);
		if (rc)
			return rc;
	}
	params = json_pack("{s:s, s:f}", "medium", medium, "ambient_c", ambient_c);
	if (!params)
		return aalr_fail(err, errlen, -ENOMEM, "%s", strerror(ENOMEM));
	rc = sup_sock_client_call(r->cli, "medium", params, LAB_SOCKET_MS, &res, &e);
	json_decref(params);
	json_decref(res);
	if (rc == -EREMOTEIO)
		return aalr_fail(err, errlen, rc, "refused: %s", e.message);
	if (rc == -ETIMEDOUT)
		return aalr_fail(err, errlen, rc, "no answer within %d s", LAB_SOCKET_MS / 1000);
	if (rc)
		return aalr_fail(err, errlen, rc, "%s", strerror(-rc));
	return 0;
}

/*
 * The robot into @medium at @ambient_c (@plant false: where it is already):
 * the supervisor told first (RT's heater safety must take the new medium's
 * losses before the joints feel them; leaving the water, its
 * medium_grace_ns credits the lossier one), then aalr-sim. A refusal ends
 * the run with the plant unchanged: a robot in water that RT believes in
 * air trips its heater safety. A lost connection is judged later
 * (lab_owed()): a supervisor whose script has just ended exits without
 * answering.
 */
static void lab_medium(struct simrun *r, const char *medium, double ambient_c, bool plant)
{
	char cmd[64], err[256];
	int rc;

	if (r->lab_stop || r->untold)
		return;
	rc = tell_supervisor(r, medium, ambient_c, err, sizeof(err));
	if (rc == -EREMOTEIO) {
		fprintf(stderr, "%s: aalr-supervisor %s (medium %s): the robot stays where it is "
			"and the run ends\n", aalr_cli_name(), err, medium);
		r->failed = true;
		r->lab_stop = true;
		return;
	}
	if (rc) {
		say(r, "lab: aalr-supervisor did not answer 'medium %s' (%s: %s): the robot stays "
		       "where it is", medium, r->conf.supervisor.socket, err);
		r->untold = medium;
		clock_gettime(CLOCK_MONOTONIC, &r->untold_t0);
		return;
	}
	say(r, "lab: aalr-supervisor told: medium %s at %g degC", medium, ambient_c);
	if (!plant)
		return;
	snprintf(cmd, sizeof(cmd), "medium %s %g", medium, ambient_c);
	lab(r, cmd);
}

/*
 * What a lab assistant does at each transition: the fixture closed once the
 * arms are homed for the freeze (the probe that follows needs it: a free arm
 * loads the servo too little to read) and opened after the probe; the robot
 * into the tank once aquatic, into the ice bath once the heater is off for
 * aerial, and out of the water (back to the start's medium) once frozen,
 * before the probe: so a second cycle can melt the joints again, and so the
 * supervisor, still running its script's mode("aerial"), hears it.
 */
static void lab_react(struct simrun *r, const char *mode_line)
{
	if (!r->in_water && strstr(mode_line, "-> AQUATIC:")) {
		r->in_water = true;
		say(r, "lab: the robot is aquatic: into the %.0f degC tank", TANK_WATER_C);
		lab_medium(r, "water", TANK_WATER_C, true);
	}
	if (!r->clamped && strstr(mode_line, "-> TO_AERIAL.COOLING:")) {
		r->clamped = true;
		if (r->in_water) {
			say(r, "lab: the heater is off: into the %.0f degC ice bath for the freeze",
			    ICE_BATH_C);
			lab_medium(r, "water", ICE_BATH_C, true);
		}
		say(r, "lab: homed for the freeze: the arms into the stiffness fixture");
		lab(r, "clamp on");
	}
	if (r->in_water && (strstr(mode_line, "TO_AERIAL.COOLING -> ") ||
			    strstr(mode_line, "-> AERIAL:"))) {
		r->in_water = false;
		say(r, "lab: the joints are frozen: out of the water");
		lab_medium(r, medium_name((int)r->conf.sim.medium), r->conf.sim.ambient_c, true);
	}
	if (r->clamped && (strstr(mode_line, "TO_AERIAL.PROBING -> ") ||
			   strstr(mode_line, "-> FAULT:"))) {
		r->clamped = false;
		say(r, "lab: the probe is done: the arms out of the fixture");
		lab(r, "clamp off");
	}
}

/* ---- the children's lines ---- */

static void on_trial(struct simrun *r, const char *line)
{
	struct simrun_trial t;
	char row[256];

	if (simrun__trial_parse(line, &t) != 0) {
		say(r, "a trial line not understood: %s", line);
		r->failed = true;
		return;
	}
	if (t.faults)
		r->faulted++;
	simrun__trial_row(&t, row, sizeof(row));
	say(r, "%s", row);
	if (r->n_trials < MAX_TRIALS)
		r->trials[r->n_trials++] = t;
}

static void on_sup_line(struct simrun *r, const char *line)
{
	/* "2026-12-17T01:02:03.456Z WHAT: TEXT": without the time stamp */
	const char *text = line[0] >= '0' && line[0] <= '9' && strchr(line, ' ')
				   ? strchr(line, ' ') + 1 : line;

	if (!strncmp(line, "aalr-supervisor: ready: ", 24)) {
		r->ch[SUP].ready = true;
		return;
	}
	if (!strncmp(text, "trial: trial ", 13)) {
		on_trial(r, text);
		return;
	}
	if (!strncmp(text, "rt: ", 4) || !strncmp(text, "log: ", 5) ||
	    !strncmp(text, "supervisor: ", 12) || !strncmp(text, "script: ", 8) ||
	    !strncmp(text, "mode: ", 6))
		say(r, "%s", text);
	else if (r->ch[SUP].ready)
		say(r, "aalr-supervisor: %s", text);
	if (!strncmp(text, "mode: ", 6))
		lab_react(r, text);
	if (!strncmp(text, "script: started ", 16))
		(void)simrun__run_dir(r->conf.supervisor.runs_dir, text + 16, r->run_dir,
				      sizeof(r->run_dir));
	if (!strncmp(text, "script: done: ", 14))
		r->script_done = true;
	if (!strncmp(text, "script: aborted", 15))
		r->script_aborted = true;
}

static void on_line(void *ctx, struct simrun_child *c, const char *line)
{
	struct simrun *r = ctx;

	if (c == &r->ch[SUP])
		on_sup_line(r, line);
	else if (c == &r->ch[RT] && !strncmp(line, "aalr-rt: running at ", 20)) {
		c->ready = true;
		say(r, "%s", line);
	} else if (c == &r->ch[SIM] && !strncmp(line, "aalr-sim: ", 10) &&
		   strstr(line, " servo(s) on ") && !c->ready) {
		c->ready = true;
		say(r, "%s", line);
	} else if (c == &r->ch[SIM] && (!strncmp(line, "aalr-sim: ok: ", 14) ||
					!strncmp(line, "aalr-sim: refused: ", 19))) {
		say(r, "lab: %s", line);
		if (strstr(line, "refused: medium"))
			say(r, "lab: this aalr-sim cannot change the medium: the robot stays in "
			       "%s; melted gallium will not refreeze there, so a return to aerial "
			       "times out", medium_name((int)r->conf.sim.medium));
	}
}

/* ---- the loop ---- */

static long ms_since(const struct timespec *t0)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (long)(t.tv_sec - t0->tv_sec) * 1000 + (t.tv_nsec - t0->tv_nsec) / 1000000;
}


/* A medium the supervisor did not answer: no failure once it has ended
 * with its script (no one is left to tell), one when it still runs
 * LAB_SOCKET_MS later. True when the run must end. */
static bool lab_owed(struct simrun *r)
{
	if (!r->untold)
		return false;
	if (r->ch[SUP].reaped && r->script_done) {
		say(r, "lab: aalr-supervisor ended with its script before it heard 'medium %s'",
		    r->untold);
		r->untold = NULL;
		return false;
	}
	if (r->ch[SUP].reaped || ms_since(&r->untold_t0) < LAB_SOCKET_MS)
		return false;
	fprintf(stderr, "%s: aalr-supervisor runs on but could not be told the medium %s: the "
		"run ends\n", aalr_cli_name(), r->untold);
	r->untold = NULL;
	r->failed = true;
	return true;
}

static void on_signals(struct simrun *r)
{
	struct signalfd_siginfo si;

	while (read(r->sfd, &si, sizeof(si)) == (ssize_t)sizeof(si)) {
		r->signals++;
		say(r, "aalr sim: %s: %s", strsignal((int)si.ssi_signo),
		    r->signals == 1 ? "the robot to its safe state (the script aborted: stop at a "
				      "stroke end, heaters off), then everything stopped in order"
				    : "still stopping (every step is bounded)");
	}
}

/* Read and reap for at most @ms. */
static void pump(struct simrun *r, int ms)
{
	struct pollfd p[N_CHILDREN + 1];
	int who[N_CHILDREN + 1], n = 0;

	for (int i = 0; i < N_CHILDREN; i++)
		if (r->ch[i].out >= 0) {
			p[n] = (struct pollfd){.fd = r->ch[i].out, .events = POLLIN};
			who[n++] = i;
		}
	p[n] = (struct pollfd){.fd = r->sfd, .events = POLLIN};
	who[n++] = -1;
	if (poll(p, (nfds_t)n, ms) > 0)
		for (int k = 0; k < n; k++) {
			if (!p[k].revents)
				continue;
			if (who[k] < 0) {
				on_signals(r);
			} else if (simrun__child_read(&r->ch[who[k]], on_line, r) == -EPIPE) {
				close(r->ch[who[k]].out);
				r->ch[who[k]].out = -1;
			}
		}
	for (int i = 0; i < N_CHILDREN; i++)
		if (r->ch[i].pid > 0 && simrun__child_reap(&r->ch[i]) && r->ch[i].out >= 0)
			(void)simrun__child_read(&r->ch[i], on_line, r); /* its last words */
}

/* A child that ended without being asked: named, with its last lines. */
static bool died(struct simrun *r)
{
	char how[128];

	for (int i = 0; i < N_CHILDREN; i++) {
		struct simrun_child *c = &r->ch[i];

		if (!c->reaped || c->stopping || c->said)
			continue;
		if (i == SUP && c->ready && WIFEXITED(c->status) && (r->script_done || r->script_aborted))
			continue; /* --exit-after-run: it ended with the script */
		simrun__child_how(c, how, sizeof(how));
		fprintf(stderr, "%s: %s%s; its last lines:\n", aalr_cli_name(), how,
			c->ready ? "" : " before it was ready");
		simrun__child_tail(c, stderr);
		c->said = true;
		r->failed = true;
		return true;
	}
	return false;
}

static int start(struct simrun *r, int i, char *const argv[])
{
	char log[PATH_MAX], err[256];

	snprintf(log, sizeof(log), "%s/%s.log", r->work, child_names[i]);
	if (simrun__child_start(&r->ch[i], argv, log, err, sizeof(err)) != 0) {
		fprintf(stderr, "%s: %s: %s\n", aalr_cli_name(), child_names[i], err);
		r->failed = true;
		return -1;
	}
	return 0;
}

/* Wait for child @i's ready line within @ms; 0, -ECHILD (it ended: said
 * with its lines, unless @quiet), -ETIMEDOUT (said), -EINTR (a signal). */
static int await_ready(struct simrun *r, int i, long ms, bool quiet)
{
	struct simrun_child *c = &r->ch[i];
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		if (c->ready)
			return 0;
		if (r->signals)
			return -EINTR;
		if (c->reaped) {
			if (!quiet)
				(void)died(r);
			return -ECHILD;
		}
		if (ms_since(&t0) >= ms) {
			fprintf(stderr, "%s: %s did not say it was ready within %ld s; its last lines:\n",
				aalr_cli_name(), c->name, ms / 1000);
			simrun__child_tail(c, stderr);
			r->failed = true;
			return -ETIMEDOUT;
		}
		pump(r, 100);
	}
}

/* aalr-rt, again when a starved plant did not answer its first scan (as
 * the system tests do on a loaded machine). */
static int start_rt(struct simrun *r)
{
	char *argv[] = {NULL, "--config", r->copy, NULL};
	char prog[PATH_MAX];

	snprintf(prog, sizeof(prog), "%s/aalr-rt", r->bindir);
	argv[0] = prog;
	for (int attempt = 1;; attempt++) {
		const char *last;
		int rc;

		if (start(r, RT, argv) != 0)
			return -1;
		rc = await_ready(r, RT, RT_READY_MS, attempt < RT_STARTS);
		if (rc != -ECHILD || attempt == RT_STARTS)
			return rc;
		last = r->ch[RT].last[(r->ch[RT].n_lines + SIMRUN_LAST_LINES - 1) % SIMRUN_LAST_LINES];
		if (!r->ch[RT].n_lines || !strstr(last, " did not answer")) {
			(void)died(r);
			return rc;
		}
		say(r, "aalr-rt: %s: once more", last);
		simrun__child_close(&r->ch[RT]);
	}
}

static int start_all(struct simrun *r)
{
	char sim[PATH_MAX], sup[PATH_MAX];
	char *sim_argv[] = {sim, "--config", r->copy, "--truth-shm", r->conf.supervisor.truth_shm,
			    NULL};
	char *sup_argv[] = {sup, "--config", r->copy, "--run", r->script, "--exit-after-run", NULL};

	snprintf(sim, sizeof(sim), "%s/aalr-sim", r->bindir);
	snprintf(sup, sizeof(sup), "%s/aalr-supervisor", r->bindir);
	if (start(r, SIM, sim_argv) != 0 || await_ready(r, SIM, SIM_READY_MS, false) != 0)
		return -1;
	if (start_rt(r) != 0)
		return -1;
	if (start(r, SUP, sup_argv) != 0 || await_ready(r, SUP, SUP_READY_MS, false) != 0)
		return -1;
	say(r, "aalr-supervisor: ready: the script runs");
	/* where the robot starts (RT assumes air until told); it also proves
	 * the socket before the long melt */
	lab_medium(r, medium_name((int)r->conf.sim.medium), r->conf.sim.ambient_c, false);
	return r->lab_stop ? -1 : 0;
}

/* Until the supervisor ends (the script with it), a child dies or a signal. */
static void run_script(struct simrun *r)
{
	while (!r->ch[SUP].reaped && !r->signals && !r->lab_stop && !died(r) && !lab_owed(r))
		pump(r, 200);
	(void)lab_owed(r);
}

/* Pump until child @i is reaped or @ms passed: true when reaped. */
static bool reaped_within(struct simrun *r, int i, long ms)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (!r->ch[i].reaped && ms_since(&t0) < ms)
		pump(r, 50);
	return r->ch[i].reaped;
}

/* @sig, then reaped within @ms, else SIGKILL (said, a failure). */
static void stop(struct simrun *r, int i, int sig, long ms)
{
	struct simrun_child *c = &r->ch[i];

	if (c->pid <= 0)
		return;
	c->stopping = true;
	kill(c->pid, sig);
	if (reaped_within(r, i, ms))
		return;
	fprintf(stderr, "%s: %s did not stop within %ld s: killed\n", aalr_cli_name(), c->name,
		ms / 1000);
	r->failed = true;
	if (c->pid > 0)
		kill(c->pid, SIGKILL);
	(void)reaped_within(r, i, KILL_MS);
}

/* In order: the supervisor (a running script aborted into its safe state),
 * aalr-rt (its SIGTERM ends a stroke and turns the heaters off), aalr-sim. */
static void shutdown_all(struct simrun *r)
{
	char how[128];

	sup_sock_client_close(r->cli);
	r->cli = NULL;
	stop(r, SUP, SIGINT, SUP_STOP_MS);
	stop(r, RT, SIGTERM, RT_STOP_MS);
	stop(r, SIM, SIGTERM, SIM_STOP_MS);
	for (int i = 0; i < N_CHILDREN; i++) {
		struct simrun_child *c = &r->ch[i];

		if (!c->reaped || c->said || (WIFEXITED(c->status) && WEXITSTATUS(c->status) == 0))
			continue;
		if (i == SUP && WIFEXITED(c->status) && WEXITSTATUS(c->status) == 1 &&
		    r->script_aborted)
			continue; /* said already: the script was aborted */
		simrun__child_how(c, how, sizeof(how));
		fprintf(stderr, "%s: %s; its last lines:\n", aalr_cli_name(), how);
		simrun__child_tail(c, stderr);
		c->said = true;
		r->failed = true;
	}
	for (int i = 0; i < N_CHILDREN; i++)
		simrun__child_close(&r->ch[i]);
}

/* ---- after the run ---- */

/* The children's logs into the run folder, once they have ended (complete);
 * one that could not be copied is said here and named by the folder's
 * check. */
static void logs_to_run(struct simrun *r)
{
	char to[PATH_MAX + 32], err[2 * PATH_MAX];

	for (int i = 0; i < N_CHILDREN; i++) {
		snprintf(to, sizeof(to), "%s/%s.log", r->run_dir, child_names[i]);
		if (simrun__file_copy(r->ch[i].log_path, to, err, sizeof(err)) != 0)
			fprintf(stderr, "%s: %s's log: %s\n", aalr_cli_name(), child_names[i], err);
	}
}

/* The supervisor's four files and the children's three logs. */
static bool folder_complete(struct simrun *r)
{
	static const char *const files[] = {"telemetry.csv", "events.log", "trials.csv",
					    "meta.json", "aalr-sim.log", "aalr-rt.log",
					    "aalr-supervisor.log"};
	char path[PATH_MAX + 32];
	bool ok = true;

	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		snprintf(path, sizeof(path), "%s/%s", r->run_dir, files[i]);
		if (access(path, R_OK) != 0) {
			fprintf(stderr, "%s: the run folder lacks %s\n", aalr_cli_name(), files[i]);
			ok = false;
		}
	}
	return ok;
}

/* `aalr plot RUN_DIR` as a child (bounded); a tree whose aalr has no plot
 * yet skips the plots and says so. */
static void plots(struct simrun *r)
{
	char prog[PATH_MAX], log[PATH_MAX];
	char *argv[] = {prog, "plot", r->run_dir, NULL};
	struct simrun_child *c = &(struct simrun_child){.name = "aalr plot", .out = -1};
	struct timespec t0;
	char err[256];
	bool skipped = false;

	snprintf(prog, sizeof(prog), "%s/aalr", r->bindir);
	snprintf(log, sizeof(log), "%s/plot.log", r->work);
	if (simrun__child_start(c, argv, log, err, sizeof(err)) != 0) {
		fprintf(stderr, "%s: aalr plot: %s\n", aalr_cli_name(), err);
		r->failed = true;
		return;
	}
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		struct pollfd p = {.fd = c->out, .events = POLLIN};

		if (c->out >= 0 && poll(&p, 1, 100) > 0 &&
		    simrun__child_read(c, NULL, NULL) == -EPIPE) {
			close(c->out);
			c->out = -1;
		} else if (c->out < 0) {
			usleep(10000);
		}
		if (!c->reaped && c->pid > 0 && ms_since(&t0) >= PLOT_MS)
			kill(c->pid, SIGKILL);
	} while (!simrun__child_reap(c) || c->out >= 0);
	for (unsigned i = 0; i < c->n_lines && i < SIMRUN_LAST_LINES; i++)
		skipped = skipped || strstr(c->last[i], ": not built yet");
	if (skipped) {
		say(r, "plots: skipped (this tree's aalr plot is not built yet)");
	} else if (WIFEXITED(c->status) && WEXITSTATUS(c->status) == 0) {
		say(r, "plots: %s/*.png", r->run_dir);
	} else {
		fprintf(stderr, "%s: aalr plot %s failed; its last lines:\n", aalr_cli_name(),
			r->run_dir);
		simrun__child_tail(c, stderr);
		r->failed = true;
	}
	simrun__child_close(c);
}

static void report(struct simrun *r)
{
	if (r->n_trials) {
		putchar('\n');
		simrun__trial_table(r->trials, r->n_trials, stdout);
		putchar('\n');
	}
	if (r->faulted) {
		fprintf(stderr, "%s: %u trial(s) faulted\n", aalr_cli_name(), r->faulted);
		r->failed = true;
	}
	if (!r->run_dir[0]) {
		if (r->ch[SUP].ready && !r->signals) {
			fprintf(stderr, "%s: the script's run folder is unknown (none in %s)\n",
				aalr_cli_name(), r->conf.supervisor.runs_dir);
			r->failed = true;
		}
	} else {
		logs_to_run(r);
		if (!folder_complete(r))
			r->failed = true;
		else if (!r->signals && r->script_done)
			plots(r);
		printf("run folder: %s\n", r->run_dir);
	}
	if (!r->script_done && r->ch[SUP].ready) {
		fprintf(stderr, "%s: the script %s\n", aalr_cli_name(),
			r->script_aborted ? "was aborted" : "did not finish");
		r->failed = true;
	}
}

static void clean_work(struct simrun *r)
{
	static const char *const files[] = {"sim.ini", "aalr-sim.log", "aalr-rt.log",
					    "aalr-supervisor.log", "plot.log"};
	char path[PATH_MAX];

	if (r->o.keep || r->failed || r->signals) {
		printf("logs: %s (the config copy and each process's output)\n", r->work);
		return;
	}
	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		snprintf(path, sizeof(path), "%s/%s", r->work, files[i]);
		(void)unlink(path);
	}
	(void)rmdir(r->work);
}

static int signals_open(sigset_t *old)
{
	sigset_t set;

	sigemptyset(&set);
	sigaddset(&set, SIGINT);
	sigaddset(&set, SIGTERM);
	sigaddset(&set, SIGHUP);
	if (sigprocmask(SIG_BLOCK, &set, old) != 0)
		return -errno;
	signal(SIGPIPE, SIG_IGN);
	return signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
}

int aalr_simrun_main(int argc, char **argv)
{
	static struct simrun run;
	struct simrun *r = &run;
	sigset_t old;
	int rc;

	memset(r, 0, sizeof(*r));
	rc = parse(argc, argv, &r->o);
	if (rc)
		return rc < 0 ? rc + 100 : rc;
	clock_gettime(CLOCK_MONOTONIC, &r->t0);
	rc = prepare(r);
	if (rc)
		return rc;
	r->trials = calloc(MAX_TRIALS, sizeof(*r->trials));
	r->sfd = signals_open(&old);
	if (!r->trials || r->sfd < 0) {
		free(r->trials);
		return aalr_cli_fail("%s", r->sfd < 0 ? strerror(-r->sfd) : "out of memory");
	}
	for (int i = 0; i < N_CHILDREN; i++) {
		r->ch[i].name = child_names[i];
		r->ch[i].out = -1;
	}
	conditions(r);
	if (start_all(r) == 0)
		run_script(r);
	shutdown_all(r);
	report(r);
	close(r->sfd);
	sigprocmask(SIG_SETMASK, &old, NULL);
	free(r->trials);
	clean_work(r);
	if (r->signals)
		fprintf(stderr, "%s: interrupted\n", aalr_cli_name());
	return r->failed || r->signals ? 1 : 0;
}

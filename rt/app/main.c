/* SPDX-License-Identifier: MIT */
/*
 * aalr-rt: the controller process. The servo loop and the thermal PID in
 * one hard-periodic thread (rtapp_cycle), setpoints and telemetry over the
 * /aalr segment; the main thread only serves sealed-segment attachers and
 * waits for SIGTERM/SIGINT to stop the robot in order.
 *
 * Exit status: 0 stopped by a signal (or --check passed, or status read);
 * 1 could not start or run (the reason on stderr: RT refused, the segment
 * or port held, the bus not as configured), status with nobody running;
 * 2 usage or a configuration refused (nothing started).
 */
#include <errno.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "rtapp.h"

/* Shutdown's bounds: a stroke at the envelope's lowest rate lasts 20 s,
 * more than a SIGTERM should wait; past this the arms brake instead. */
#define STOP_STROKE_MS 5000
#define STOP_BRAKE_MS 2000
#define STOP_TORQUE_MS 1000

static const struct aalr_cli_doc doc = {
	.summary = "the controller: servo loop, thermal PID and safety in one real-time "
		   "thread, setpoints and telemetry over shared memory",
	.usage = "--config FILE [--allow-degraded] | --check FILE | status [--json] "
		 "[--config FILE]",
	.options =
	"  -c, --config FILE     the configuration (INI; config/aalr.ini, config/sim.ini,\n"
	"                        config/bench-rig.ini); required to run\n"
	"      --allow-degraded  run without real-time scheduling or the memory lock when\n"
	"                        refused (as [rt] allow_degraded = true; default: refuse)\n"
	"      --check FILE      validate FILE, print the effective configuration (every\n"
	"                        key, defaults included) and exit; nothing is started\n"
	"  -h, --help            this help; `aalr-rt status --help` for status's\n"
	"      --version         the build's version\n"
	"Commands:\n"
	"  status                the running controller's status block (read-only)\n",
	.example =
	"  build/bin/aalr-rt --check config/sim.ini\n"
	"  build/bin/aalr-rt --config config/sim.ini &\n"
	"  build/bin/aalr-rt status --json --config config/sim.ini\n",
	.notes =
	"Running: one line on stdout once the loop runs and the segment is published,\n"
	"\"aalr-rt: running at F Hz on CPU N, S servo(s), Z zone(s), shm NAME\" (wait for it).\n"
	"At start every servo is pinged (missing IDs and a wrong model refuse the start),\n"
	"its torque switched off, Operating Mode (position), Return Delay Time, the position\n"
	"limits, profiles off and the Bus Watchdog written; torque comes on only by a TORQUE\n"
	"setpoint (its goal the present position, then Torque Enable, with no wait in the\n"
	"loop). The Bus Watchdog is read at the slow rate: a trip latches servo-comm, and a\n"
	"fault reset arms it again. SIGTERM/SIGINT: heaters off, a rowing stroke on to its end (at most 5 s,\n"
	"then the arms brake), torque off, the segment removed; exit 0. A second aalr-rt on\n"
	"the same segment or port is refused (exit 1).\n"
	"Exit status: 0 done, 1 could not start or run, 2 usage or configuration refused\n"
	"(the line FILE:LINE: section.key: reason).\n",
};

static const struct aalr_cli_doc status_doc = {
	.summary = "status: the running aalr-rt's state, read from its shared memory (no "
		   "supervisor needed)",
	.usage = "status [--json] [--config FILE]",
	.options =
	"      --json            one JSON object instead of the table\n"
	"  -c, --config FILE     the configuration whose [shm] names the segment\n"
	"                        (default: /aalr over POSIX shared memory)\n"
	"  -h, --help            this help\n",
	.example = "  build/bin/aalr-rt status --json --config config/sim.ini\n",
	.notes =
	"JSON names (a contract): mode, fault.code (the name: none, servo-comm, servo-hw-error,\n"
	"port-lost, sensor, sensor-stale, min-temp, max-temp, heating-failed, runaway,\n"
	"disagree, heater-lease, invalid, lease, overrun, heater-io), fault.code_num,\n"
	"fault.reason, degraded, loop.cycles, loop.overruns, loop.period_us, loop.wake_p99_us,\n"
	"loop.wake_max_us, loop.step_p99_us, loop.step_max_us, stroke.*, arms[i].servo_id,\n"
	"arms[i].goal_deg and present_deg (servo angle, deg), velocity_deg_s, current_a,\n"
	"hw_error (Hardware Error Status bits), alert, torque_on, reply_ok, comm_errors,\n"
	"goal_clamps, heaters[i].zone, temp_c (null: no sample), target_c, duty (0..1),\n"
	"heater_on, fault, sample_age_ms, lease.age_ms (null: never renewed), lease.expired,\n"
	"telemetry.drops, events.drops, setpoints.applied/rejected/last_seq.\n"
	"Exit status: 0 printed, 1 aalr-rt is not running (or its segment unreadable),\n"
	"2 usage or configuration refused.\n",
};

static int load_conf(struct aalr_conf *c, const char *path)
{
	char err[320];

	if (aalr_conf_load(c, path, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	return 0;
}

static int64_t mono_ms(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000 + t.tv_nsec / 1000000;
}

/* ---- status ---- */

static int cmd_status(int argc, char **argv)
{
	static const struct option lo[] = {
		{"json", no_argument, NULL, 'j'},
		{"config", required_argument, NULL, 'c'},
		{"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0},
	};
	const char *config = NULL;
	bool json = false;
	struct aalr_conf conf;
	struct aalr_client_where where = {.name = AALR_SHM_DEFAULT_NAME};
	struct aalr_client cl;
	struct aalr_abi_status st;
	char err[320];
	int ch, ret;

	optind = 1;
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "+hc:", lo, NULL)) != -1) {
		switch (ch) {
		case 'j': json = true; break;
		case 'c': config = optarg; break;
		case 'h': return aalr_cli_help(&status_doc);
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (config) {
		ret = load_conf(&conf, config);
		if (ret)
			return ret;
		where.name = conf.shm.name;
		where.transport = conf.shm.transport == AALR_CONF_SHM_SEALED ? AALR_SHM_SEALED
									   : AALR_SHM_POSIX;
		where.socket_path = conf.shm.socket;
	}
	ret = aalr_client_attach(&cl, &where, 0, err, sizeof(err));
	if (ret == -ENOENT)
		return aalr_cli_fail("aalr-rt is not running (no segment %s)", where.name);
	if (ret == -ESTALE)
		return aalr_cli_fail("aalr-rt is not running (segment %s is stale: %s)", where.name,
				     err);
	if (ret)
		return aalr_cli_fail("%s", err);
	ret = aalr_client_status(&cl, &st);
	aalr_client_close(&cl);
	if (ret)
		return aalr_cli_fail("segment %s: the status block: %s", where.name, strerror(-ret));
	if (rtapp_print_status(stdout, &st, json) != 0 || aalr_cli_close_out(stdout) != 0)
		return aalr_cli_fail("stdout: %s", strerror(EIO));
	return 0;
}

/* ---- --check ---- */

static int cmd_check(const char *path)
{
	static struct aalr_conf conf;
	static struct rtapp_config cfg;
	char err[320];
	int ret = load_conf(&conf, path);

	if (ret)
		return ret;
	if (rtapp_config_from_conf(&cfg, &conf, false, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s: %s", path, err);
	if (rtapp_bus_budget_warning(&cfg, err, sizeof(err)))
		aalr_cli_warn("%s", err);
	if (aalr_conf_print(&conf, stdout) != 0 || aalr_cli_close_out(stdout) != 0)
		return aalr_cli_fail("stdout: %s", strerror(EIO));
	return 0;
}

/* ---- running ---- */

static struct aalr_conf conf;
static struct rtapp_config cfg;
static struct rtapp app;

/* Wait until the status block says @done (or @ms pass); true if it did. */
static bool wait_status(int ms, bool (*done)(const struct aalr_abi_status *st))
{
	int64_t until = mono_ms() + ms;
	struct aalr_abi_status st;

	for (;;) {
		if (aalr_status_read(&app.status, &st, 0, NULL) == 0 && done(&st))
			return true;
		if (mono_ms() >= until)
			return false;
		usleep(5000);
	}
}

static bool not_moving(const struct aalr_abi_status *st)
{
	return st->state != AALR_STATE_ROWING && st->state != AALR_STATE_STOPPING &&
	       st->state != AALR_STATE_HOMING;
}

static bool torque_all_off(const struct aalr_abi_status *st)
{
	for (uint32_t i = 0; i < st->n_arms && i < AALR_ABI_MAX_ARMS; i++)
		if (st->arms[i].now.torque_on)
			return false;
	return true;
}

/* Hand @cmd to the RT thread and wait (bounded) until a cycle took it. */
static void ask(enum rtapp_cmd cmd)
{
	int64_t until = mono_ms() + 500;

	atomic_store_explicit(&app.cmd, cmd, memory_order_release);
	while (atomic_load_explicit(&app.cmd, memory_order_acquire) != RTAPP_CMD_NONE &&
	       mono_ms() < until)
		usleep(1000);
}

/* SIGTERM/SIGINT: heaters off and the stroke to its end (STOP), a brake
 * if that takes too long, torque off; the caller then stops the task. */
static void stop_robot(void)
{
	ask(RTAPP_CMD_STOP);
	if (!wait_status(STOP_STROKE_MS, not_moving)) {
		ask(RTAPP_CMD_HOLD);
		(void)wait_status(STOP_BRAKE_MS, not_moving);
	}
	ask(RTAPP_CMD_TORQUE_OFF);
	(void)wait_status(STOP_TORQUE_MS, torque_all_off);
}

static int serve_and_wait(int sfd)
{
	int serve = aalr_shm_serve_fd(app.shm);

	for (;;) {
		struct pollfd p[2] = {{.fd = sfd, .events = POLLIN},
				      {.fd = serve, .events = POLLIN}};
		int n = poll(p, serve >= 0 ? 2 : 1, 1000);

		if (n < 0 && errno != EINTR)
			return -errno;
		if (n > 0 && (p[0].revents & POLLIN)) {
			struct signalfd_siginfo si;

			if (read(sfd, &si, sizeof(si)) == (ssize_t)sizeof(si))
				return (int)si.ssi_signo;
		}
		if (serve >= 0 && n > 0 && (p[1].revents & POLLIN))
			(void)aalr_shm_serve_one(app.shm); /* a refused peer got no fd */
	}
}

static int cmd_run(const char *path, bool allow_degraded)
{
	struct aalr_rt_process_report prep;
	struct aalr_rt_report rep;
	struct aalr_rt_task *task = NULL;
	sigset_t mask;
	char err[400];
	int ret, sfd;

	ret = load_conf(&conf, path);
	if (ret)
		return ret;
	if (rtapp_config_from_conf(&cfg, &conf, allow_degraded, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s: %s", path, err);
	if (cfg.cpu >= 0 && aalr_cli_check_cpu("rt.cpu", cfg.cpu, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s: %s", path, err);
	if (rtapp_bus_budget_warning(&cfg, err, sizeof(err)))
		aalr_cli_warn("%s", err);

	/* Signals to a descriptor, blocked in every thread started below. */
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	if (pthread_sigmask(SIG_BLOCK, &mask, NULL) != 0 ||
	    (sfd = signalfd(-1, &mask, SFD_CLOEXEC)) < 0)
		return aalr_cli_fail("signalfd: %s", strerror(errno));

	ret = aalr_rt_process_setup(&cfg.process, &prep, err, sizeof(err));
	if (ret)
		return aalr_cli_fail("real-time refused: %s", err);
	ret = rtapp_open(&app, &cfg, err, sizeof(err));
	if (ret)
		return aalr_cli_fail("%s", err);
	if (app.link_warning[0])
		aalr_cli_warn("%s", app.link_warning);
	atomic_store(&app.degraded, prep.degraded);
	ret = rtapp_publish(&app, err, sizeof(err));
	if (!ret)
		ret = aalr_rt_task_start(&task, &cfg.rt, rtapp_cycle, &app, &rep, err, sizeof(err));
	if (ret) {
		rtapp_close(&app);
		return aalr_cli_fail("%s", err);
	}
	atomic_store(&app.degraded, rep.degraded);
	if (rep.degraded)
		aalr_cli_warn("degraded: %s", rep.degraded_reason);
	if (cfg.cpu >= 0)
		printf("aalr-rt: running at %.0f Hz on CPU %d, %u servo(s), %u zone(s), shm %s\n",
		       1e9 / (double)cfg.rt.period_ns, cfg.cpu, cfg.n_arms, cfg.n_zones,
		       conf.shm.name);
	else
		printf("aalr-rt: running at %.0f Hz on any CPU, %u servo(s), %u zone(s), shm %s\n",
		       1e9 / (double)cfg.rt.period_ns, cfg.n_arms, cfg.n_zones, conf.shm.name);
	fflush(stdout);

	ret = serve_and_wait(sfd);
	stop_robot();
	aalr_rt_task_stop(task);
	rtapp_close(&app);
	close(sfd);
	if (ret < 0)
		return aalr_cli_fail("waiting for signals: %s", strerror(-ret));
	return 0;
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"config", required_argument, NULL, 'c'},
		{"check", required_argument, NULL, 'k'},
		{"allow-degraded", no_argument, NULL, 'd'},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	const char *config = NULL, *check = NULL;
	bool degraded = false;
	int ch;

	aalr_cli_begin(argv[0]);
	if (argc > 1 && !strcmp(argv[1], "status"))
		return cmd_status(argc - 1, argv + 1);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "+hc:", lo, NULL)) != -1) {
		switch (ch) {
		case 'c': config = optarg; break;
		case 'k': check = optarg; break;
		case 'd': degraded = true; break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (check && config)
		return aalr_cli_usage("--check with --config: --check FILE only validates FILE");
	if (check && degraded)
		return aalr_cli_usage("--check with --allow-degraded: --check starts nothing");
	if (check)
		return cmd_check(check);
	if (!config)
		return aalr_cli_usage("--config FILE: required (see --help)");
	return cmd_run(config, degraded);
}

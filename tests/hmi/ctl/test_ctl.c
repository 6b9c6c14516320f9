/* SPDX-License-Identifier: MIT */
/*
 * `aalr` ctl commands as a process against a running stack: aalr-sim,
 * aalr-rt and aalr-supervisor on a per-test copy of config/sim.ini
 * (test_sup_proc's fixture: the load-tolerant keys, readiness by each
 * program's ready line, every wait bounded), and without one. Each command
 * is run as `aalr CMD ... --config COPY` with its stdout and stderr
 * captured; --json output is parsed with jansson. What this build's mode
 * machine cannot reach on the sim (AERIAL, then AQUATIC: the stiffness
 * probe is not in the loop) is tested by its refusals.
 */
#include <limits.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <jansson.h>

#include "aalr_client.h"
#include "aalr_sim_proc.h"
#include "rt_proc.h"

#define WAIT_MS 30000
#define RUN_MS 300000 /* the longest one `aalr` command may take (mode: its --timeout first) */

struct sup_proc {
	pid_t pid;
	int out;
	char err_path[160];
};

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct sup_proc sup;
	struct aalr_client cl; /* read-only */
	bool attached;
	char shm[64];
	char runs[160];
	char sock[160];
	char script[160];
	char out_path[160], err_path[160], in_path[160];
	char out[65536], err[8192];
	pid_t bg;              /* an `aalr` in the background (log) */
	const char *aalr_cwd;  /* where `aalr` runs; NULL: the test's directory */
	const char *sup_cwd;   /* where aalr-supervisor runs; NULL: the test's */
};

static struct fx F;

static void read_text(const char *path, char *buf, size_t cap)
{
	FILE *f = fopen(path, "r");
	size_t n;

	buf[0] = '\0';
	if (!f)
		return;
	n = fread(buf, 1, cap - 1, f);
	buf[n] = '\0';
	fclose(f);
}

static void write_text(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	assert_non_null(f);
	assert_true(fputs(text, f) >= 0);
	assert_int_equal(fclose(f), 0);
}

/* ---- aalr as a child ---- */

/* Fork `aalr ARGS... --config COPY` (stdin from @in, NULL: /dev/null). */
static pid_t spawn(const char *in, const char *const *args)
{
	char *argv[32];
	int n = 0;
	pid_t pid;

	argv[n++] = AALR;
	for (; *args && n < 28; args++)
		argv[n++] = (char *)*args;
	argv[n++] = "--config";
	argv[n++] = F.sim.config;
	argv[n] = NULL;
	if (in)
		write_text(F.in_path, in);
	pid = fork();
	if (pid == 0) {
		int i = open(in ? F.in_path : "/dev/null", O_RDONLY);
		int o = open(F.out_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
		int e = open(F.err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		prctl(PR_SET_PDEATHSIG, SIGKILL);
		if (i < 0 || o < 0 || e < 0 || dup2(i, 0) < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0 ||
		    (F.aalr_cwd && chdir(F.aalr_cwd) != 0))
			_exit(126);
		execv(argv[0], argv);
		_exit(127);
	}
	assert_true(pid > 0);
	return pid;
}

/* Its exit code once it ended (within @ms, else killed: a failure). */
static int finish(pid_t pid, long ms)
{
	int st = aalr_reap_within(pid, ms);

	if (st == -1) {
		kill(pid, SIGKILL);
		(void)aalr_reap_within(pid, 5000);
	}
	read_text(F.out_path, F.out, sizeof(F.out));
	read_text(F.err_path, F.err, sizeof(F.err));
	if (!(st != -1 && WIFEXITED(st)))
		fail_msg("aalr did not exit within %ld ms (status %d)\nstdout: %s\nstderr: %s", ms,
			 st, F.out, F.err);
	return WEXITSTATUS(st);
}

/* Run `aalr WORDS...` (NULL-terminated) to its end: the exit code; its
 * output in F.out and F.err. */
static int aalr_in(const char *in, ...)
{
	const char *args[28];
	int n = 0;
	va_list ap;

	va_start(ap, in);
	while (n < 27 && (args[n] = va_arg(ap, const char *)))
		n++;
	va_end(ap);
	args[n] = NULL;
	return finish(spawn(in, args), RUN_MS);
}

#define aalr(...) aalr_in(NULL, __VA_ARGS__, (const char *)NULL)

/* F.out as one JSON object (its only line). */
static json_t *out_json(void)
{
	json_error_t je;
	json_t *j = json_loads(F.out, 0, &je);

	if (!j)
		fail_msg("stdout is not one JSON value: %s: %s", je.text, F.out);
	return j;
}

/* A string member of @o, "" when absent. */
static const char *ctl_str(const json_t *o, const char *key)
{
	const char *v = json_string_value(json_object_get(o, key));

	return v ? v : "";
}

static void expect(int rc, int want)
{
	if (rc != want)
		fail_msg("exit %d, want %d\nstdout: %s\nstderr: %s", rc, want, F.out, F.err);
}

static void err_starts(const char *prefix)
{
	if (strncmp(F.err, prefix, strlen(prefix)) != 0 || strchr(F.err, '\n') !=
							      F.err + strlen(F.err) - 1)
		fail_msg("stderr: want one line starting '%s', got '%s'", prefix, F.err);
}

/* ---- the stack ---- */

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

static int setup(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	F.sup.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-ctl-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	snprintf(F.sup.err_path, sizeof(F.sup.err_path), "%s/sup.err", F.sim.dir);
	snprintf(F.runs, sizeof(F.runs), "%s/runs", F.sim.dir);
	snprintf(F.sock, sizeof(F.sock), "%s/sup.sock", F.sim.dir);
	snprintf(F.script, sizeof(F.script), "%s/ctl.lua", F.sim.dir);
	snprintf(F.out_path, sizeof(F.out_path), "%s/aalr.out", F.sim.dir);
	snprintf(F.err_path, sizeof(F.err_path), "%s/aalr.err", F.sim.dir);
	snprintf(F.in_path, sizeof(F.in_path), "%s/aalr.in", F.sim.dir);
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	set("bus", "watchdog_ms", "1000");
	set("sim", "initial_c", "28");
	/* the commands against the machine without the stiffness fixture, as
	 * test_sup_proc's (test_sup_e2e and aalr sim close it and probe) */
	set("supervisor", "probe_on", "false");
	set("supervisor", "truth_shm", F.sim.truth_shm);
	set("supervisor", "runs_dir", F.runs);
	set("supervisor", "socket", F.sock);
	return 0;
}

static int teardown(void **state)
{
	char path[96];

	(void)state;
	if (F.bg > 0) {
		kill(F.bg, SIGKILL);
		(void)aalr_reap_within(F.bg, 5000);
		F.bg = 0;
	}
	if (F.sup.pid > 0) {
		kill(F.sup.pid, SIGKILL);
		(void)aalr_reap_within(F.sup.pid, 5000);
		F.sup.pid = 0;
	}
	if (F.sup.out >= 0)
		close(F.sup.out);
	if (F.attached)
		aalr_client_close(&F.cl);
	F.attached = false;
	rt_proc_cleanup(&F.rt);
	aalr_sim_proc_cleanup(&F.sim);
	snprintf(path, sizeof(path), "/dev/shm%s", F.shm);
	(void)unlink(path);
	return 0;
}

/* Lines of @fd until one contains @want (0), else -1 (EOF, the bound). */
static int await_line(int fd, const char *want, long ms)
{
	struct timespec t0;
	char line[1024];

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = ms - aalr_ms_since(&t0);

		if (left <= 0 || aalr_read_line(fd, line, sizeof(line), left) != 0)
			return -1;
		if (strstr(line, want))
			return 0;
	}
}

static void start_stack(void)
{
	char *rt_argv[] = {AALR_RT, "--config", F.sim.config, NULL};
	char *sim_extra[] = {"--priority", "70", NULL};
	char *sup_argv[] = {AALR_SUPERVISOR, "--config", F.sim.config, NULL};
	struct aalr_client_where w = {.name = F.shm};
	pid_t parent = getpid();
	char err[512];
	int out[2];

	assert_int_equal(aalr_sim_proc_start(&F.sim, AALR_SIM, sim_extra), 0);
	for (int attempt = 0;; attempt++) {
		if (rt_proc_start(&F.rt, rt_argv) == 0)
			break;
		read_text(F.rt.err_path, err, sizeof(err));
		if (attempt == 4 ||
		    !(strstr(err, " did not answer") || strstr(err, ": Connection timed out")))
			fail_msg("aalr-rt did not start: %s", err);
	}
	assert_int_equal(aalr_client_attach(&F.cl, &w, 0, err, sizeof(err)), 0);
	F.attached = true;
	assert_int_equal(pipe(out), 0);
	F.sup.pid = fork();
	if (F.sup.pid == 0) {
		int e = open(F.sup.err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
			_exit(125);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0 ||
		    (F.sup_cwd && chdir(F.sup_cwd) != 0))
			_exit(126);
		execv(sup_argv[0], sup_argv);
		_exit(127);
	}
	close(out[1]);
	F.sup.out = out[0];
	assert_true(F.sup.pid > 0);
	if (await_line(F.sup.out, "aalr-supervisor: ready: shm ", WAIT_MS) != 0) {
		read_text(F.sup.err_path, err, sizeof(err));
		fail_msg("aalr-supervisor not ready: %s", err);
	}
}

static void rt_status(struct aalr_abi_status *st)
{
	struct timespec t0;
	int ret;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while ((ret = aalr_client_status(&F.cl, st)) == -EAGAIN && aalr_ms_since(&t0) < WAIT_MS)
		usleep(1000);
	assert_int_equal(ret, 0);
}

/* `aalr status --json` until its mode is @want (bounded). */
static void await_mode(const char *want)
{
	struct timespec t0;
	char last[64] = "";

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (aalr_ms_since(&t0) < 2 * WAIT_MS) {
		json_t *j;

		expect(aalr("status", "--json"), 0);
		j = out_json();
		snprintf(last, sizeof(last), "%s",
			 json_string_value(json_object_get(j, "mode")) ?: "?");
		json_decref(j);
		if (strcmp(last, want) == 0)
			return;
		usleep(100000);
	}
	fail_msg("mode stayed '%s', want '%s'", last, want);
}

/* ---- tests ---- */

static void nothing_running_says_how_to_start_the_supervisor_and_exits_1(void **state)
{
	static const char *const cmds[][6] = {
		{"status"}, {"status", "--json"}, {"mode", "aquatic"},
		{"row", "--amplitude", "60", "--freq", "1"}, {"stop"}, {"heat", "40"},
		{"run", "-"}, {"abort"}, {"reset"}, {"estop"}, {"log"}, {"trials"}, {"runs"},
	};
	char want[512];

	(void)state;
	snprintf(want, sizeof(want),
		 "aalr: aalr-supervisor is not running (no socket at %s): start it with "
		 "`aalr-supervisor --config %s`\n",
		 F.sock, F.sim.config);
	for (size_t i = 0; i < sizeof(cmds) / sizeof(cmds[0]); i++) {
		int rc = finish(spawn("mark('x')\n", (const char *const *)cmds[i]), RUN_MS);

		if (rc != 1 || strcmp(F.err, want) != 0 || F.out[0])
			fail_msg("aalr %s: exit %d, stdout '%s', stderr '%s'", cmds[i][0], rc, F.out,
				 F.err);
	}
	/* --socket overrides the configuration's */
	expect(aalr("status", "--socket", "/nonexistent/aalr.sock"), 1);
	snprintf(want, sizeof(want),
		 "aalr: aalr-supervisor is not running (no socket at /nonexistent/aalr.sock): "
		 "start it with `aalr-supervisor --config %s`\n",
		 F.sim.config);
	assert_string_equal(F.err, want);
}

static void status_and_runs_answer_in_both_forms(void **state)
{
	json_t *j, *zones, *arms, *z;
	size_t i;

	(void)state;
	start_stack();
	expect(aalr("status", "--json"), 0);
	j = out_json();
	assert_true(json_is_string(json_object_get(j, "mode")));
	assert_true(json_is_boolean(json_object_get(j, "script")));
	assert_true(json_is_integer(json_object_get(json_object_get(j, "rt"), "state")));
	assert_int_equal(json_integer_value(json_object_get(json_object_get(j, "loop"),
							   "period_ns")),
			 4000000);
	assert_true(json_is_string(json_object_get(json_object_get(j, "loop"), "state_name")));
	assert_true(json_is_number(json_object_get(json_object_get(j, "stroke"), "freq_hz")));
	assert_true(fabs(json_number_value(json_object_get(j, "melt_c")) - 29.76) < 1e-9);
	assert_int_equal(json_integer_value(json_object_get(j, "trials")), 0);
	zones = json_object_get(j, "zones");
	arms = json_object_get(j, "arms");
	assert_int_equal(json_array_size(zones), 4);
	assert_int_equal(json_array_size(arms), 4);
	json_array_foreach(zones, i, z) {
		assert_int_equal(json_integer_value(json_object_get(z, "zone")), (json_int_t)i + 1);
		assert_true(json_is_number(json_object_get(z, "target_c")));
		assert_true(json_is_string(json_object_get(z, "fault_name")));
	}
	assert_true(json_is_number(json_object_get(json_array_get(arms, 3), "present_deg")));
	assert_true(json_is_string(json_object_get(json_object_get(j, "log"), "dir")));
	json_decref(j);

	expect(aalr("status"), 0);
	assert_non_null(strstr(F.out, "mode       "));
	assert_non_null(strstr(F.out, "loop       250 Hz, wake p99 "));
	assert_non_null(strstr(F.out, "\nzone 4 "));
	assert_non_null(strstr(F.out, "\narm 4 "));
	assert_string_equal(F.err, "");

	expect(aalr("runs", "--json"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "runs_dir")), F.runs);
	assert_int_equal(json_array_size(json_object_get(j, "runs")), 1);
	assert_true(json_is_string(json_object_get(j, "current")));
	json_decref(j);
	expect(aalr("runs"), 0);
	assert_true(strncmp(F.out, F.runs, strlen(F.runs)) == 0);
	assert_non_null(strstr(F.out, "(being written)"));
}

/* Not AQUATIC (this build's machine stays on its way to AERIAL on the sim):
 * row and mode aquatic are refused with the supervisor's words, exit 1,
 * and RT's stroke is what it was. */
static void a_refused_row_exits_1_with_the_message_and_changes_nothing(void **state)
{
	struct aalr_abi_status before, after;
	json_t *j;

	(void)state;
	start_stack();
	await_mode("to_aerial_cool");
	rt_status(&before);
	expect(aalr("row", "--amplitude", "60", "--freq", "1"), 1);
	assert_string_equal(F.err, "aalr: row: refused: row: Device or resource busy\n");
	assert_string_equal(F.out, "");
	expect(aalr("row", "--amplitude", "60", "--freq", "1", "--accel", "10", "--offset", "5",
		    "--json"),
	       1);
	j = out_json();
	assert_int_equal(json_integer_value(json_object_get(json_object_get(j, "error"), "code")),
			 1);
	assert_string_equal(json_string_value(
				    json_object_get(json_object_get(j, "error"), "message")),
			    "refused: row: Device or resource busy");
	json_decref(j);
	/* beyond sim.ini's envelope (max_amplitude_deg 120): the socket's check */
	expect(aalr("row", "--amplitude", "150", "--freq", "1"), 1);
	err_starts("aalr: row: invalid params: amplitude: ");
	expect(aalr("mode", "aquatic"), 1);
	err_starts("aalr: mode: refused: aquatic: ");
	rt_status(&after);
	assert_true(after.amplitude_deg == 0 && before.amplitude_deg == 0);
	assert_int_not_equal(after.state, AALR_STATE_ROWING);
	assert_int_equal(after.setpoints_rejected, before.setpoints_rejected);
	expect(aalr("status", "--json"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "mode")), "to_aerial_cool");
	json_decref(j);
}

static void heat_stop_estop_reset_and_mode_answer(void **state)
{
	json_t *j;

	(void)state;
	start_stack();
	await_mode("to_aerial_cool");
	expect(aalr("heat", "35", "--zone", "2", "--json"), 0);
	j = out_json();
	assert_int_equal(json_integer_value(json_object_get(j, "zone_mask")), 2);
	assert_true(json_number_value(json_object_get(j, "target_c")) == 35.0);
	json_decref(j);
	expect(aalr("heat", "off"), 0);
	assert_string_equal(F.out, "heat: off (zone mask 0xf)\n");
	/* a transition already on its way is waited for: --timeout ends the wait */
	expect(aalr("mode", "aerial", "--timeout", "1"), 1);
	err_starts("aalr: mode aerial: still to_aerial_cool after ");
	expect(aalr("estop", "--json"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "mode")), "estop");
	json_decref(j);
	expect(aalr("stop"), 1);
	err_starts("aalr: stop: refused: stop: ");
	expect(aalr("reset"), 0);
	assert_true(strncmp(F.out, "reset: accepted, mode ", 22) == 0);
}

static void run_follows_a_script_to_its_end_and_abort_stops_one(void **state)
{
	json_t *j;
	char *last;

	(void)state;
	start_stack();
	write_text(F.script, "mark('ctl')\nlog('from the test')\n");
	expect(aalr("run", F.script, "--follow"), 0);
	assert_non_null(strstr(F.out, "run: ctl.lua started\n"));
	assert_non_null(strstr(F.out, "script: done: 0 trial(s), 2 request(s)\n"));
	expect(aalr("run", F.script, "--follow", "--json"), 0);
	last = strrchr(F.out, '{');
	assert_non_null(last);
	j = json_loads(last, 0, NULL);
	assert_non_null(j);
	assert_string_equal(json_string_value(json_object_get(j, "script")), "done");
	json_decref(j);
	/* a failing script: followed, exit 1 with its reason */
	expect(aalr_in("error('boom')\n", "run", "-", "--follow", (const char *)NULL), 1);
	assert_string_equal(F.err, "aalr: run: aborted: stdin.lua:1: boom\n");
	/* not followed (stdout is no terminal): started, and it runs on */
	expect(aalr_in("wait(600)\n", "run", "-", "--json", (const char *)NULL), 0);
	j = out_json();
	assert_true(json_is_true(json_object_get(j, "started")));
	json_decref(j);
	expect(aalr_in("wait(1)\n", "run", "-", (const char *)NULL), 1);
	assert_string_equal(F.err, "aalr: run: refused: run: a script runs already\n");
	expect(aalr("abort", "--json"), 0);
	j = out_json();
	assert_true(json_is_true(json_object_get(j, "aborted")));
	json_decref(j);
	expect(aalr("abort"), 1);
	err_starts("aalr: abort: refused: abort: no script runs: ");
	expect(aalr("run", "/nonexistent/x.lua"), 1);
	assert_string_equal(F.err, "aalr: run: /nonexistent/x.lua: No such file or directory\n");
}

static void log_follows_events_and_stops_after_count(void **state)
{
	const char *const args[] = {"log", "--count", "2", "--json", NULL};
	struct timespec t0;
	char *line, *save = NULL;
	int st = -1, lines = 0;

	(void)state;
	start_stack();
	F.bg = spawn(NULL, args);
	/* each run prints lines (started, done): events until log has its 2 */
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (aalr_ms_since(&t0) < 2 * WAIT_MS) {
		st = aalr_reap_within(F.bg, 200);
		if (st != -1)
			break;
		write_text(F.script, "mark('tick')\n");
		{
			char *argv[] = {AALR, "run", F.script, "--config", F.sim.config, NULL};
			char err_path[200];

			snprintf(err_path, sizeof(err_path), "%s/tick.err", F.sim.dir);
			(void)rt_proc_run(argv, NULL, err_path, RUN_MS);
		}
	}
	F.bg = 0;
	assert_true(st != -1 && WIFEXITED(st));
	assert_int_equal(WEXITSTATUS(st), 0);
	read_text(F.out_path, F.out, sizeof(F.out));
	for (line = strtok_r(F.out, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
		json_t *j = json_loads(line, 0, NULL);

		assert_non_null(j);
		assert_true(json_is_string(json_object_get(j, "source")));
		json_decref(j);
		lines++;
	}
	assert_int_equal(lines, 2);
}

static void trials_reads_a_run_folder_by_path_by_name_and_the_latest(void **state)
{
	char dir[256], csv[300];
	json_t *j, *t;

	(void)state;
	start_stack();
	snprintf(dir, sizeof(dir), "%s/zz-recorded", F.runs);
	assert_int_equal(mkdir(dir, 0700), 0);
	snprintf(csv, sizeof(csv), "%s/trials.csv", dir);
	write_text(csv, "index,label,amplitude_deg,freq_hz,accel_dps2,offset_deg,settle_s,"
			"measure_s,start_mono_ns,end_mono_ns,seq_first,seq_last,speed_truth_mm_s,"
			"speed_pred_mm_s,n_zones,zone1_temp_degC,faults\n"
			"0,\"a110 \"\"f1\"\", r0\",110,1,0,0,2,5,100,200,10,20,42.5,,1,35.5,0\n"
			"1,\"\",60,0.5,214.577,10,2,5,300,400,30,40,13,12.5,1,36,2\n");
	expect(aalr("trials", dir, "--json"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "run")), dir);
	assert_int_equal(json_array_size(json_object_get(j, "trials")), 2);
	t = json_array_get(json_object_get(j, "trials"), 0);
	assert_string_equal(json_string_value(json_object_get(t, "label")), "a110 \"f1\", r0");
	assert_int_equal(json_integer_value(json_object_get(t, "amplitude_deg")), 110);
	assert_true(json_number_value(json_object_get(t, "speed_truth_mm_s")) == 42.5);
	assert_true(json_is_null(json_object_get(t, "speed_pred_mm_s")));
	t = json_array_get(json_object_get(j, "trials"), 1);
	assert_true(json_number_value(json_object_get(t, "accel_dps2")) == 214.577);
	assert_int_equal(json_integer_value(json_object_get(t, "faults")), 2);
	json_decref(j);
	expect(aalr("trials", "zz-recorded"), 0);
	assert_non_null(strstr(F.out, ": 2 trial(s)\n"));
	assert_non_null(strstr(F.out, "   42.5            -      0\n"));
	/* the latest: the session's own folder, no trial yet */
	expect(aalr("trials", "--json"), 0);
	j = out_json();
	assert_int_equal(json_array_size(json_object_get(j, "trials")), 0);
	json_decref(j);
	expect(aalr("trials", "no-such-run"), 1);
	err_starts("aalr: trials: ");
	assert_non_null(strstr(F.err, "no-such-run/trials.csv: No such file or directory"));
}

static void write_trials(const char *dir, const char *rows)
{
	char csv[PATH_MAX + 16];

	assert_int_equal(mkdir(dir, 0700), 0);
	snprintf(csv, sizeof(csv), "%s/trials.csv", dir);
	write_text(csv, rows);
}

/*
 * A relative runs_dir is the supervisor's working directory's. `aalr
 * trials` run from another directory (which holds a runs/ of its own with
 * a folder of the same name) reads the run the supervisor wrote, by name
 * and the latest, and `aalr runs` names the folders absolute.
 */
static void trials_finds_the_supervisors_run_from_another_working_directory(void **state)
{
	char elsewhere[200], dir[300], real[PATH_MAX], runs[PATH_MAX + 8], want[PATH_MAX + 64];
	json_t *j;

	(void)state;
	set("supervisor", "runs_dir", "runs");
	snprintf(elsewhere, sizeof(elsewhere), "%s/elsewhere", F.sim.dir);
	assert_int_equal(mkdir(elsewhere, 0700), 0);
	snprintf(dir, sizeof(dir), "%s/runs", elsewhere);
	assert_int_equal(mkdir(dir, 0700), 0);
	snprintf(dir, sizeof(dir), "%s/runs/zz-recorded", elsewhere);
	write_trials(dir, "index,label,amplitude_deg,freq_hz\n0,\"decoy\",1,1\n");
	F.sup_cwd = F.sim.dir;
	F.aalr_cwd = elsewhere;
	start_stack();
	assert_non_null(realpath(F.sim.dir, real));
	snprintf(runs, sizeof(runs), "%s/runs", real);
	snprintf(dir, sizeof(dir), "%s/runs/zz-recorded", F.sim.dir);
	write_trials(dir, "index,label,amplitude_deg,freq_hz\n0,\"a110\",110,1\n"
			  "1,\"a60\",60,0.5\n");

	expect(aalr("trials", "zz-recorded", "--json"), 0);
	j = out_json();
	snprintf(want, sizeof(want), "%s/zz-recorded", runs);
	assert_string_equal(json_string_value(json_object_get(j, "run")), want);
	assert_int_equal(json_array_size(json_object_get(j, "trials")), 2);
	assert_string_equal(ctl_str(json_array_get(json_object_get(j, "trials"), 0), "label"),
			    "a110");
	json_decref(j);
	expect(aalr("trials", "zz-recorded"), 0);
	snprintf(want, sizeof(want), "%s/zz-recorded: 2 trial(s)\n", runs);
	assert_int_equal(strncmp(F.out, want, strlen(want)), 0);

	/* the latest: the supervisor's session folder, no trial yet */
	expect(aalr("trials", "--json"), 0);
	j = out_json();
	snprintf(want, sizeof(want), "%s/latest", runs);
	assert_string_equal(json_string_value(json_object_get(j, "run")), want);
	assert_int_equal(json_array_size(json_object_get(j, "trials")), 0);
	json_decref(j);

	expect(aalr("runs", "--json"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "runs_dir")), runs);
	assert_int_equal(strncmp(ctl_str(j, "current"), runs, strlen(runs)), 0);
	assert_int_equal(ctl_str(j, "current")[strlen(runs)], '/');
	json_decref(j);
}

/*
 * The whole wait of a transition: joints started liquid in 5 degC water
 * supercool, recalesce and freeze, so the way to AERIAL completes (about
 * 90 s here) and `mode aerial` returns once it is there; then heating in
 * that water cannot melt them and `mode aquatic` ends in the machine's
 * fault, which it names (exit 1).
 */
static void mode_waits_for_aerial_then_names_the_fault_that_ends_aquatic(void **state)
{
	json_t *j;

	(void)state;
	set("sim", "medium", "water");
	set("sim", "ambient_c", "5");
	set("sim", "initial_c", "35");
	set("supervisor", "frozen_dwell_s", "1");
	start_stack();
	expect(aalr("mode", "aerial", "--json", "--timeout", "280"), 0);
	j = out_json();
	assert_string_equal(json_string_value(json_object_get(j, "mode")), "aerial");
	assert_string_equal(json_string_value(json_object_get(j, "requested")), "aerial");
	assert_true(json_is_true(json_object_get(j, "ok")));
	assert_true(json_number_value(json_object_get(j, "waited_s")) > 0);
	json_decref(j);
	expect(aalr("mode", "aquatic", "--timeout", "280"), 1);
	err_starts("aalr: mode aquatic: the machine is in fault: zone ");
	assert_non_null(strstr(F.err, "heating failed"));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			nothing_running_says_how_to_start_the_supervisor_and_exits_1, setup,
			teardown),
		cmocka_unit_test_setup_teardown(status_and_runs_answer_in_both_forms, setup,
						teardown),
		cmocka_unit_test_setup_teardown(
			a_refused_row_exits_1_with_the_message_and_changes_nothing, setup, teardown),
		cmocka_unit_test_setup_teardown(heat_stop_estop_reset_and_mode_answer, setup,
						teardown),
		cmocka_unit_test_setup_teardown(run_follows_a_script_to_its_end_and_abort_stops_one,
						setup, teardown),
		cmocka_unit_test_setup_teardown(log_follows_events_and_stops_after_count, setup,
						teardown),
		cmocka_unit_test_setup_teardown(
			trials_reads_a_run_folder_by_path_by_name_and_the_latest, setup, teardown),
		cmocka_unit_test_setup_teardown(
			trials_finds_the_supervisors_run_from_another_working_directory, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			mode_waits_for_aerial_then_names_the_fault_that_ends_aquatic, setup,
			teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * `aalr sim` as a process, on a per-test copy of config/sim.ini (every
 * /tmp/aalr-sim path, the segments and the socket the test's own; the
 * load-tolerant keys of test_sup_proc): a child that cannot start is named
 * with its last line, a script that fails makes it exit 1 with its run
 * folder written, SIGINT during a run stops every child with the heaters
 * off, the children's logs end in the run folder in both cases, and the
 * short demo rows in the 20 degC tank with the heaters on, the supervisor
 * told of each medium. Every wait is for a line or an exit, bounded; a child left
 * behind by a failed assertion is found by its config copy's path and
 * killed in the teardown.
 */
#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_sim_proc.h"

#define RUN_MS 120000   /* a whole aalr sim of these tests */
#define DEMO_MS 360000  /* the short demo: the start's probe, a melt (~2.5 min), trials */

struct aalr {
	pid_t pid;
	int out;
	char err_path[160];
	char log[65536];     /* its stdout so far */
	char work[64];       /* its temp dir, from its first line */
};

struct fx {
	struct aalr_sim_proc sim;
	struct aalr a;
	char shm[64];
	char runs[160];
	char script[160];
	char err[8192];
};

static struct fx F;

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

static int setup(void **state)
{
	char sock[160];

	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	F.a.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-simrun-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.a.err_path, sizeof(F.a.err_path), "%s/aalr.err", F.sim.dir);
	snprintf(F.runs, sizeof(F.runs), "%s/runs", F.sim.dir);
	snprintf(F.script, sizeof(F.script), "%s/t.lua", F.sim.dir);
	snprintf(sock, sizeof(sock), "%s/sup.sock", F.sim.dir);
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	set("bus", "watchdog_ms", "1000");
	set("supervisor", "truth_shm", F.sim.truth_shm);
	set("supervisor", "socket", sock);
	return 0;
}

/* Any process whose command line names @needle: killed (a teardown after a
 * failed assertion). The number found. */
static int kill_named(const char *needle, int sig)
{
	DIR *d = opendir("/proc");
	struct dirent *e;
	int found = 0;

	if (!d || !needle[0])
		return d ? (closedir(d), 0) : 0;
	while ((e = readdir(d))) {
		char path[300], cmd[4096];
		pid_t pid = (pid_t)atoi(e->d_name);
		ssize_t n;
		int fd;

		if (pid <= 0 || pid == getpid())
			continue;
		snprintf(path, sizeof(path), "/proc/%s/cmdline", e->d_name);
		fd = open(path, O_RDONLY | O_CLOEXEC);
		if (fd < 0)
			continue;
		n = read(fd, cmd, sizeof(cmd) - 1);
		close(fd);
		for (ssize_t i = 0; i < n; i++)
			if (!cmd[i])
				cmd[i] = ' ';
		cmd[n > 0 ? n : 0] = '\0';
		if (strstr(cmd, needle)) {
			found++;
			if (sig)
				kill(pid, sig);
		}
	}
	closedir(d);
	return found;
}

static int teardown(void **state)
{
	char cmd[200], path[96];

	(void)state;
	if (F.a.pid > 0) {
		kill(F.a.pid, SIGKILL);
		(void)aalr_reap_within(F.a.pid, 5000);
	}
	if (F.a.out >= 0)
		close(F.a.out);
	if (F.a.work[0]) {
		(void)kill_named(F.a.work, SIGKILL);
		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", F.a.work);
		(void)system(cmd);
	}
	aalr_sim_proc_cleanup(&F.sim);
	snprintf(path, sizeof(path), "/dev/shm%s", F.shm);
	(void)unlink(path);
	return 0;
}

static void write_script(const char *text)
{
	FILE *f = fopen(F.script, "w");

	assert_non_null(f);
	assert_true(fputs(text, f) >= 0);
	assert_int_equal(fclose(f), 0);
}

static void start_aalr(const char *config)
{
	char *argv[] = {AALR_BIN, "sim", F.script, "--config", (char *)config, "--runs", F.runs,
			"--keep", NULL};
	pid_t parent = getpid();
	int out[2];

	assert_int_equal(pipe(out), 0);
	F.a.pid = fork();
	if (F.a.pid == 0) {
		int e = open(F.a.err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
			_exit(125);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0)
			_exit(126);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	assert_true(F.a.pid > 0);
	F.a.out = out[0];
}

/* Its stdout until a line holds @want (0), or its end / the bound (-1);
 * the temp dir noted from the first line. */
static int await_line(const char *want, long ms)
{
	struct timespec t0;
	char line[1024];

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = ms - aalr_ms_since(&t0);
		size_t n = strlen(F.a.log);
		const char *w;

		if (left <= 0 || aalr_read_line(F.a.out, line, sizeof(line), left) != 0)
			return -1;
		snprintf(F.a.log + n, sizeof(F.a.log) - n, "%s\n", line);
		w = strstr(line, "(copy /tmp/aalr-sim-run-");
		if (w && !F.a.work[0])
			snprintf(F.a.work, sizeof(F.a.work), "%.*s", (int)strlen("/tmp/aalr-sim-run-XXXXXX"),
				 w + strlen("(copy "));
		if (want && strstr(line, want))
			return 0;
	}
}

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

/* Its exit code within @ms (the rest of its stdout read), else fail. */
static int finish_within(long ms)
{
	int status;

	(void)await_line(NULL, ms);
	status = aalr_reap_within(F.a.pid, 30000);
	read_text(F.a.err_path, F.err, sizeof(F.err));
	if (status == -1)
		fail_msg("aalr sim did not end:\n%s\nstderr:\n%s", F.a.log, F.err);
	F.a.pid = 0;
	if (!WIFEXITED(status))
		fail_msg("aalr sim: wait status 0x%x\n%s\nstderr:\n%s", (unsigned)status, F.a.log, F.err);
	return WEXITSTATUS(status);
}

static int finish(void)
{
	return finish_within(RUN_MS);
}

/* The folder's trials.csv: its data rows' speed_truth_mm_s into @v (up to
 * @cap); the row count. */
static int truth_speeds(const char *dir, double *v, int cap)
{
	char path[500], line[2048];
	FILE *f;
	int col = -1, n = 0;

	snprintf(path, sizeof(path), "%s/trials.csv", dir);
	f = fopen(path, "r");
	if (!f)
		fail_msg("%s: %s", path, strerror(errno));
	if (fgets(line, sizeof(line), f)) {
		char *save = NULL, *tok = strtok_r(line, ",\n", &save);

		for (int i = 0; tok; i++, tok = strtok_r(NULL, ",\n", &save))
			if (!strcmp(tok, "speed_truth_mm_s"))
				col = i;
	}
	if (col < 0)
		fail_msg("%s: no speed_truth_mm_s column", path);
	while (fgets(line, sizeof(line), f) && n < cap) {
		char *p = line;

		for (int i = 0; i < col && p; i++) {
			p = strchr(p, ',');
			p = p ? p + 1 : NULL;
		}
		v[n++] = p && *p != ',' ? strtod(p, NULL) : NAN;
	}
	fclose(f);
	return n;
}

/* The run folder aalr sim printed, into @dir (400 bytes). */
static void run_folder(char *dir)
{
	const char *p = strstr(F.a.log, "run folder: ");

	if (!p || sscanf(p, "run folder: %399s", dir) != 1)
		fail_msg("no run folder:\n%s\nstderr:\n%s", F.a.log, F.err);
}

/* The folder's copy of each child's log, each holding a line that child
 * says: what it wrote, not an empty file. */
static void logs_are_in(const char *dir)
{
	static const char *const logs[][2] = {
		{"aalr-sim.log", " servo(s) on "},
		{"aalr-rt.log", "aalr-rt: running at "},
		{"aalr-supervisor.log", "aalr-supervisor: ready: "},
	};
	static char text[1 << 16];
	char path[500];

	for (size_t i = 0; i < sizeof(logs) / sizeof(logs[0]); i++) {
		snprintf(path, sizeof(path), "%s/%s", dir, logs[i][0]);
		read_text(path, text, sizeof(text));
		if (!strstr(text, logs[i][1]))
			fail_msg("%s: no '%s' in it:\n%s", path, logs[i][1], text);
	}
}

/* aalr-rt refuses rt.cpu 7 on this machine (aalr-sim ignores [rt]): aalr sim
 * names it with its last line, stops aalr-sim and exits 1. */
static void a_child_that_cannot_start_is_named_with_its_last_line(void **state)
{
	(void)state;
	set("rt", "cpu", "7");
	write_script("mark('never')\n");
	start_aalr(F.sim.config);
	assert_int_equal(finish(), 1);
	if (!strstr(F.err, "aalr: aalr-rt exited with status 2 before it was ready; its last lines:\n"
			   "  | aalr-rt: ") || !strstr(F.err, "rt.cpu 7: no such CPU"))
		fail_msg("stderr:\n%s", F.err);
	assert_non_null(strstr(F.a.log, "aalr-sim: 4 servo(s) on "));
	assert_null(strstr(F.a.log, "script: "));
	assert_int_equal(kill_named(F.a.work, 0), 0);
}

/* A script that fails: the supervisor aborts it, aalr sim says so, leaves the
 * run folder with its four files and the children's logs, and exits 1. */
static void a_failing_script_exits_1_with_its_run_folder_and_the_childrens_logs(void **state)
{
	static const char *const files[] = {"telemetry.csv", "events.log", "trials.csv",
					    "meta.json"};
	static char text[1 << 16];
	char dir[400], path[500];

	(void)state;
	write_script("mark('here')\nerror('on purpose')\n");
	start_aalr(F.sim.config);
	assert_int_equal(finish(), 1);
	assert_non_null(strstr(F.a.log, "] script: mark here\n"));
	assert_non_null(strstr(F.a.log, "] script: aborted: "));
	assert_non_null(strstr(F.err, "aalr: the script was aborted\n"));
	run_folder(dir);
	assert_true(strncmp(dir, F.runs, strlen(F.runs)) == 0 && strstr(dir, "-t.lua"));
	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		snprintf(path, sizeof(path), "%s/%s", dir, files[i]);
		if (access(path, R_OK) != 0)
			fail_msg("%s: missing", path);
	}
	logs_are_in(dir);
	snprintf(path, sizeof(path), "%s/aalr-supervisor.log", dir);
	read_text(path, text, sizeof(text));
	assert_non_null(strstr(text, "script: aborted: "));
	assert_int_equal(kill_named(F.a.work, 0), 0);
}

/* Ctrl-C with the heaters on: the script aborted into its safe state, every
 * child gone, every heater line off (the file backend's "0"), the children's
 * logs in the run folder, exit 1. */
static void sigint_during_a_run_stops_every_child_with_the_heaters_off_and_keeps_their_logs(
	void **state)
{
	char path[200], text[16], dir[400];
	struct timespec t0;

	(void)state;
	/* again and again: on its way to AERIAL the mode machine turns them off */
	write_script("while true do\n  heat('all', 40)\n  mark('heating')\n  wait(0.2)\nend\n");
	start_aalr(F.sim.config);
	if (await_line("] script: mark heating", RUN_MS) != 0) {
		read_text(F.a.err_path, F.err, sizeof(F.err));
		fail_msg("no mark:\n%s\nstderr:\n%s", F.a.log, F.err);
	}
	assert_true(F.a.work[0] != '\0');
	assert_true(kill_named(F.a.work, 0) >= 2); /* aalr-rt and the supervisor */
	snprintf(path, sizeof(path), "%s/heater.1", F.sim.dir);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do { /* the PID turns the line on at its next period */
		usleep(10000);
		read_text(path, text, sizeof(text));
	} while (text[0] != '1' && aalr_ms_since(&t0) < RUN_MS);
	if (text[0] != '1')
		fail_msg("%s: '%s': the heater never came on\n%s", path, text, F.a.log);
	assert_int_equal(kill(F.a.pid, SIGINT), 0);
	assert_int_equal(finish(), 1);
	assert_non_null(strstr(F.a.log, "aalr sim: Interrupt: the robot to its safe state"));
	assert_non_null(strstr(F.a.log, "] script: aborted: "));
	assert_non_null(strstr(F.a.log, "] script: safe state: stop at a stroke end, every zone off"));
	assert_non_null(strstr(F.err, "aalr: interrupted\n"));
	assert_null(strstr(F.err, "killed"));
	assert_int_equal(kill_named(F.a.work, 0), 0);
	assert_int_equal(kill_named(F.sim.truth_shm, 0), 0);
	for (int z = 1; z <= 4; z++) {
		snprintf(path, sizeof(path), "%s/heater.%d", F.sim.dir, z);
		read_text(path, text, sizeof(text));
		if (text[0] != '0')
			fail_msg("%s: '%s', want 0 (off)", path, text);
	}
	run_folder(dir);
	logs_are_in(dir);
}

/* Column @name's index in the CSV header @line, or -1. */
static int csv_col(const char *line, const char *name)
{
	size_t n = strlen(name);
	int i = 0;

	for (const char *p = line; p; p = strchr(p, ','), p = p ? p + 1 : NULL, i++)
		if (!strncmp(p, name, n) && (p[n] == ',' || p[n] == '\n' || p[n] == '\0'))
			return i;
	return -1;
}

/* Cell @col of the CSV @line as a number (NaN when empty or absent). */
static double csv_num(const char *line, int col)
{
	const char *p = line;

	for (int i = 0; i < col && p; i++) {
		p = strchr(p, ',');
		p = p ? p + 1 : NULL;
	}
	return p && *p != ',' && *p != '\n' ? strtod(p, NULL) : NAN;
}

/*
 * Every zone's heater on at @target_c through each of the folder's @n
 * trials: in every telemetry row of a trial's seq range the zone's target
 * is @target_c and, over the range, its mean duty above zero.
 */
static void heaters_on_in_trials(const char *dir, int n, double target_c)
{
	static char line[8192];
	double first[4], last[4], duty[4][4] = {{0}};
	int rows[4] = {0}, tgt[4], dut[4], c_first, c_last, c_seq, k = 0;
	char path[500];
	FILE *f;

	assert_true(n <= 4);
	snprintf(path, sizeof(path), "%s/trials.csv", dir);
	f = fopen(path, "r");
	assert_non_null(f);
	assert_non_null(fgets(line, sizeof(line), f));
	c_first = csv_col(line, "seq_first");
	c_last = csv_col(line, "seq_last");
	assert_true(c_first >= 0 && c_last >= 0);
	while (k < n && fgets(line, sizeof(line), f)) {
		first[k] = csv_num(line, c_first);
		last[k] = csv_num(line, c_last);
		k++;
	}
	fclose(f);
	assert_int_equal(k, n);
	snprintf(path, sizeof(path), "%s/telemetry.csv", dir);
	f = fopen(path, "r");
	assert_non_null(f);
	assert_non_null(fgets(line, sizeof(line), f));
	c_seq = csv_col(line, "seq");
	for (int z = 0; z < 4; z++) {
		char name[32];

		snprintf(name, sizeof(name), "zone%d_target_degC", z + 1);
		tgt[z] = csv_col(line, name);
		snprintf(name, sizeof(name), "zone%d_duty_permille", z + 1);
		dut[z] = csv_col(line, name);
		assert_true(tgt[z] >= 0 && dut[z] >= 0);
	}
	while (fgets(line, sizeof(line), f)) {
		double seq = csv_num(line, c_seq);

		for (int t = 0; t < n; t++) {
			if (!(seq >= first[t] && seq <= last[t]))
				continue;
			rows[t]++;
			for (int z = 0; z < 4; z++) {
				if (csv_num(line, tgt[z]) != target_c)
					fail_msg("trial %d, seq %.0f: zone %d's target %g, want %g", t,
						 seq, z + 1, csv_num(line, tgt[z]), target_c);
				duty[t][z] += csv_num(line, dut[z]);
			}
		}
	}
	fclose(f);
	for (int t = 0; t < n; t++) {
		assert_true(rows[t] > 0);
		for (int z = 0; z < 4; z++)
			if (!(duty[t][z] / rows[t] > 0))
				fail_msg("trial %d: zone %d's mean duty %g permille, want > 0", t, z + 1,
					 duty[t][z] / rows[t]);
	}
}

/*
 * make demo's script, shortened: the start's way to aerial (the fixture for
 * the probe), aquatic (the melt, then into the 20 degC tank, the supervisor
 * told first), two short trials with the heaters on at the aquatic target.
 * Exit 0 (no trial faulted: aalr-rt's heater safety took the water's
 * losses), both trials' rows printed and in trials.csv with finite true
 * speeds, the table, the run folder's four files and the children's logs.
 */
static void the_short_demo_rows_in_the_20_degc_tank_with_the_heaters_on_and_a_complete_run_folder(
	void **state)
{
	static const char *const files[] = {"telemetry.csv", "events.log", "trials.csv",
					    "meta.json"};
	const char *told_water, *sim_water;
	char dir[400], path[500];
	double v[4];
	int rc;

	(void)state;
	write_script("mode('aerial')\n"
		     "mode('aquatic')\n"
		     "trial{amplitude = 110, freq = 1.0, settle = 2, measure = 3}\n"
		     "trial{amplitude = 110, freq = 1.0, accel = 2145.77, settle = 2, measure = 3}\n");
	start_aalr(F.sim.config);
	rc = finish_within(DEMO_MS);
	if (rc != 0) {
		/* whole: print_message() and fail_msg() cut at 1 KiB */
		fprintf(stderr, "%s\nstderr:\n%s\n", F.a.log, F.err);
		fail_msg("exit %d", rc);
	}
	assert_non_null(strstr(F.a.log, "] lab: clamp on\n"));
	/* where it starts, before the script's first mode change */
	told_water = strstr(F.a.log, "] lab: aalr-supervisor told: medium air at 20 degC\n");
	if (!told_water || told_water > strstr(F.a.log, "] mode: AERIAL -> TO_AQUATIC"))
		fail_msg("want the supervisor told 'air' at the start:\n%s", F.a.log);
	told_water = strstr(F.a.log, "] lab: aalr-supervisor told: medium water at 20 degC\n");
	sim_water = strstr(F.a.log, "] lab: medium water 20\n");
	if (!(told_water && sim_water && told_water < sim_water))
		fail_msg("want the supervisor told before aalr-sim's FIFO:\n%s", F.a.log);
	assert_non_null(strstr(F.a.log, "] rt: medium water at 20.0 degC (setpoint "));
	assert_non_null(strstr(F.a.log, "] lab: aalr-sim: ok: medium water 20\n"));
	assert_non_null(strstr(F.a.log, "] trial 0: 110 deg, 1.00 Hz, accel 0 deg/s^2, offset 0 deg: "));
	assert_non_null(strstr(F.a.log, "] trial 1: 110 deg, 1.00 Hz, accel 2145.77 deg/s^2, "
					"offset 0 deg: "));
	assert_non_null(strstr(F.a.log, "Mean swim speed per trial"));
	run_folder(dir);
	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		snprintf(path, sizeof(path), "%s/%s", dir, files[i]);
		if (access(path, R_OK) != 0)
			fail_msg("%s: missing", path);
	}
	logs_are_in(dir);
	assert_int_equal(truth_speeds(dir, v, 4), 2);
	for (int i = 0; i < 2; i++)
		if (!(isfinite(v[i]) && v[i] > 0))
			fail_msg("trial %d: speed_truth_mm_s %g, want finite and > 0\n%s", i, v[i],
				 F.a.log);
	heaters_on_in_trials(dir, 2, 40.0);
	assert_int_equal(kill_named(F.a.work, 0), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(a_child_that_cannot_start_is_named_with_its_last_line,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_failing_script_exits_1_with_its_run_folder_and_the_childrens_logs, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			sigint_during_a_run_stops_every_child_with_the_heaters_off_and_keeps_their_logs,
			setup, teardown),
		cmocka_unit_test_setup_teardown(
			the_short_demo_rows_in_the_20_degc_tank_with_the_heaters_on_and_a_complete_run_folder,
			setup, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

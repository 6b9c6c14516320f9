/* SPDX-License-Identifier: MIT */
/*
 * `aalr top` in a real terminal: a detached tmux session (its own server
 * socket, no user config) against aalr-sim and aalr-rt, then
 * aalr-supervisor, on a per-test copy of config/sim.ini (test_sup_proc's
 * fixture: the load-tolerant keys). What the screen holds is read with
 * capture-pane; every wait is for text to appear there, bounded. The pane
 * runs `aalr top; echo "top exited $?"; stty -a`, so after q or SIGTERM the
 * screen says the exit status and whether the terminal was given back in
 * canonical mode with echo (and tmux says whether the alternate screen was
 * left).
 */
#include <inttypes.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_sim_proc.h"
#include "rt_proc.h"

#define WAIT_MS 30000
#define TMUX_MS 10000 /* one tmux command */

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	pid_t sup;
	int sup_out; /* its stdout, read end: drained while we wait */
	char sup_err[160];
	char shm[64];
	char sock[160];
	char tmux_sock[64];
	bool tmux;
	char screen[16384]; /* the last capture */
};

static struct fx F;

/* ---- tmux ---- */

/* tmux -L SOCK -f /dev/null ARGS... with stdout into F.screen; its exit status (0 ok). */
static int tmux(const char *first, ...)
{
	char *argv[24] = {TMUX_BIN, "-L", F.tmux_sock, "-f", "/dev/null"};
	char out[192], err[192];
	int n = 5, status;
	va_list ap;
	FILE *f;
	size_t len;

	va_start(ap, first);
	for (const char *a = first; a && n < 23; a = va_arg(ap, const char *))
		argv[n++] = (char *)a;
	va_end(ap);
	argv[n] = NULL;
	snprintf(out, sizeof(out), "%s/tmux.out", F.sim.dir);
	snprintf(err, sizeof(err), "%s/tmux.err", F.sim.dir);
	status = rt_proc_run(argv, out, err, TMUX_MS);
	F.screen[0] = '\0';
	f = fopen(out, "r");
	if (f) {
		len = fread(F.screen, 1, sizeof(F.screen) - 1, f);
		F.screen[len] = '\0';
		fclose(f);
	}
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static void read_text(const char *path, char *buf, size_t cap);

static void sup_drain(void)
{
	char buf[4096];
	struct pollfd p = {.fd = F.sup_out, .events = POLLIN};

	while (F.sup_out >= 0 && poll(&p, 1, 0) == 1 && read(F.sup_out, buf, sizeof(buf)) > 0)
		;
}

static int capture(const char *target)
{
	return tmux("capture-pane", "-p", "-t", target, NULL);
}

/* Capture @target until it holds @want (0) or the bound passes (-1: F.screen
 * holds the last capture). */
static int await_screen(const char *target, const char *want)
{
	struct timespec t0, tick = {0, 50 * 1000 * 1000};

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		sup_drain();
		if (capture(target) == 0 && strstr(F.screen, want))
			return 0;
		if (aalr_ms_since(&t0) > WAIT_MS)
			return -1;
		nanosleep(&tick, NULL);
	}
}

static void expect_screen(const char *target, const char *want)
{
	if (await_screen(target, want) != 0)
		fail_msg("no '%s' on the screen of %s within %d ms; it shows:\n%s", want, target,
			 WAIT_MS, F.screen);
}

/* The number after "cycles " on the screen, or -1. */
static long long screen_cycles(void)
{
	const char *p = strstr(F.screen, "cycles ");

	return p ? strtoll(p + 7, NULL, 10) : -1;
}

static void open_top(const char *session, const char *extra)
{
	char cmd[512];

	snprintf(cmd, sizeof(cmd),
		 "%s top --config %s%s; echo \"top exited $?\"; stty -a | tr ' ;' '\\n\\n' | "
		 "grep -x -e '-*icanon' -e '-*echo' | tr '\\n' ' '; echo; sleep 600",
		 AALR_BIN, F.sim.config, extra);
	if (tmux("new-session", "-d", "-s", session, "-x", "120", "-y", "40", cmd, NULL) != 0)
		fail_msg("tmux new-session failed: %s", F.screen);
	F.tmux = true;
}

/* After the program ended: its status and a terminal given back. */
static void expect_exit_restored(const char *target)
{
	expect_screen(target, "top exited 0");
	expect_screen(target, "\nicanon echo\n");
	assert_int_equal(tmux("display-message", "-p", "-t", target, "#{alternate_on}", NULL), 0);
	assert_string_equal(F.screen, "0\n");
}

/* The pid of the pane's first child: aalr top, under the pane's sh. */
static long top_pid(const char *target)
{
	char path[96], children[64];
	long shell;

	assert_int_equal(tmux("display-message", "-p", "-t", target, "#{pane_pid}", NULL), 0);
	shell = strtol(F.screen, NULL, 10);
	assert_true(shell > 0);
	snprintf(path, sizeof(path), "/proc/%ld/task/%ld/children", shell, shell);
	read_text(path, children, sizeof(children));
	return strtol(children, NULL, 10);
}

/* Every mapping of /dev/shm@name in @pid's maps is read-only: the count of them. */
static int read_only_mappings(long pid, const char *name)
{
	char path[64], line[512], want[96];
	int n = 0;
	FILE *f;

	snprintf(path, sizeof(path), "/proc/%ld/maps", pid);
	snprintf(want, sizeof(want), "/dev/shm%s", name);
	f = fopen(path, "r");
	assert_non_null(f);
	while (fgets(line, sizeof(line), f)) {
		char perms[8] = "";

		if (!strstr(line, want))
			continue;
		assert_int_equal(sscanf(line, "%*s %7s", perms), 1);
		if (perms[1] != '-')
			fail_msg("aalr top maps %s writable: %s", want, line);
		n++;
	}
	fclose(f);
	return n;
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
	F.sup_out = -1;
	if (access(TMUX_BIN, X_OK) != 0)
		return 0; /* the test skips */
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-top-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.tmux_sock, sizeof(F.tmux_sock), "aalr-top-%d", (int)getpid());
	snprintf(F.sup_err, sizeof(F.sup_err), "%s/sup.err", F.sim.dir);
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	snprintf(F.sock, sizeof(F.sock), "%s/sup.sock", F.sim.dir);
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	set("bus", "watchdog_ms", "1000");
	set("supervisor", "truth_shm", F.sim.truth_shm);
	set("supervisor", "socket", F.sock);
	return 0;
}

static int teardown(void **state)
{
	char path[96];

	(void)state;
	if (F.tmux)
		(void)tmux("kill-server", NULL);
	F.tmux = false;
	if (F.sup > 0) {
		kill(F.sup, SIGKILL);
		(void)aalr_reap_within(F.sup, 5000);
		F.sup = 0;
	}
	if (F.sup_out >= 0)
		close(F.sup_out);
	F.sup_out = -1;
	rt_proc_cleanup(&F.rt);
	if (F.sim.dir[0])
		aalr_sim_proc_cleanup(&F.sim);
	snprintf(path, sizeof(path), "/dev/shm%s", F.shm);
	(void)unlink(path);
	return 0;
}

static void skip_without_tmux(void)
{
	if (access(TMUX_BIN, X_OK) != 0) {
		print_message("SKIP: no tmux at %s (tools/debian-packages.txt lists it)\n",
			      TMUX_BIN);
		skip();
	}
}

static void read_text(const char *path, char *buf, size_t cap)
{
	FILE *f = fopen(path, "r");
	size_t n = 0;

	if (f) {
		n = fread(buf, 1, cap - 1, f);
		fclose(f);
	}
	buf[n] = '\0';
}

/* aalr-sim, then aalr-rt (again when a starved sim made it refuse, as
 * test_sup_proc does). */
static void start_plant_and_rt(void)
{
	char *argv[] = {AALR_RT, "--config", F.sim.config, NULL};
	char *sim_extra[] = {"--priority", "70", NULL};
	char err[512];

	assert_int_equal(aalr_sim_proc_start(&F.sim, AALR_SIM, sim_extra), 0);
	for (int attempt = 0;; attempt++) {
		if (rt_proc_start(&F.rt, argv) == 0)
			break;
		read_text(F.rt.err_path, err, sizeof(err));
		if (attempt == 4 ||
		    !(strstr(err, " did not answer") || strstr(err, ": Connection timed out")))
			fail_msg("aalr-rt did not start: %s", err);
		print_message("aalr-rt refused to start, again: %s", err);
	}
}

/* aalr-supervisor, ready when it says so on its stdout. */
static void start_sup(void)
{
	char *argv[] = {AALR_SUPERVISOR, "--config", F.sim.config, NULL};
	pid_t parent = getpid();
	char line[1024], err[512];
	struct timespec t0;
	int out[2];

	assert_int_equal(pipe(out), 0);
	F.sup = fork();
	if (F.sup == 0) {
		int e = open(F.sup_err, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
			_exit(125);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0 || chdir(F.sim.dir) != 0)
			_exit(126);
		close(out[1]);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	F.sup_out = out[0];
	assert_true(F.sup > 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = WAIT_MS - aalr_ms_since(&t0);

		if (left <= 0 || aalr_read_line(F.sup_out, line, sizeof(line), left) != 0) {
			read_text(F.sup_err, err, sizeof(err));
			fail_msg("aalr-supervisor not ready: %s", err);
		}
		if (strstr(line, "aalr-supervisor: ready: shm "))
			return;
	}
}

/* ---- tests ---- */

static void top_shows_rt_then_the_supervisor_updates_survives_a_resize_and_quits_on_q(
	void **state)
{
	long long c1, c2;
	struct timespec t0;

	(void)state;
	skip_without_tmux();
	start_plant_and_rt();
	open_top("top", "");
	/* without the supervisor: RT's part and the reason */
	expect_screen("top", "aalr-supervisor is not running (no socket at ");
	expect_screen("top", "loop   250 Hz  cycles ");
	assert_non_null(strstr(F.screen, "zone  temp C"));
	assert_non_null(strstr(F.screen, "arm   servo"));
	/* it looks without touching: RT's segment is mapped read-only */
	assert_true(read_only_mappings(top_pid("top"), F.shm) >= 1);
	/* the supervisor comes: top finds it and shows its mode */
	start_sup();
	expect_screen("top", "supervisor  mode ");
	assert_null(strstr(F.screen, "aalr top   mode -"));
	/* a counter moves between two captures */
	c1 = screen_cycles();
	assert_true(c1 > 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		assert_true(aalr_ms_since(&t0) < WAIT_MS);
		sup_drain();
		assert_int_equal(capture("top"), 0);
		c2 = screen_cycles();
	} while (c2 == c1);
	assert_true(c2 > c1);
	/* heating asked over the socket: the zones' time to target is the
	 * supervisor's thermal model's, read from its status */
	{
		char *argv[] = {AALR_BIN, "heat", "40", "--config", F.sim.config, NULL};
		char out[192], err[192];

		snprintf(out, sizeof(out), "%s/heat.out", F.sim.dir);
		snprintf(err, sizeof(err), "%s/heat.err", F.sim.dir);
		assert_int_equal(rt_proc_run(argv, out, err, WAIT_MS), 0);
	}
	expect_screen("top", " s (model)");
	/* a smaller terminal: still drawn, from the top line */
	assert_int_equal(tmux("resize-window", "-t", "top", "-x", "72", "-y", "20", NULL), 0);
	assert_int_equal(tmux("display-message", "-p", "-t", "top", "#{pane_width}x#{pane_height}",
			      NULL),
			 0);
	assert_string_equal(F.screen, "72x20\n");
	expect_screen("top", "aalr top   mode ");
	expect_screen("top", "loop   250 Hz");
	assert_int_equal(strncmp(F.screen, "aalr top   mode ", 16), 0);
	/* and larger again */
	assert_int_equal(tmux("resize-window", "-t", "top", "-x", "140", "-y", "45", NULL), 0);
	expect_screen("top", "events (newest last)");
	assert_int_equal(strncmp(F.screen, "aalr top   mode ", 16), 0);
	/* the machine's steal, read from /proc/stat at each refresh: wide
	 * enough now for the loop line's end */
	expect_screen("top", " ms/s, ");
	assert_non_null(strstr(F.screen, "  steal "));
	assert_non_null(strstr(F.screen, " s total\n"));
	/* q: exit 0, the terminal as it was */
	assert_int_equal(tmux("send-keys", "-t", "top", "q", NULL), 0);
	expect_exit_restored("top");
}

static void sigterm_restores_the_terminal_and_exits_0(void **state)
{
	long top;

	(void)state;
	skip_without_tmux();
	open_top("term", " --hz 10");
	/* nothing runs: it says so for both and keeps going */
	expect_screen("term", "aalr-rt is not running");
	expect_screen("term", "aalr-supervisor is not running");
	top = top_pid("term");
	assert_true(top > 0);
	assert_int_equal(kill((pid_t)top, SIGTERM), 0);
	expect_exit_restored("term");
}

/* A terminal to draw on but a file for keys: getch() would return at once
 * and the loop spin, so it is refused as a pipe is. */
static void stdin_not_a_terminal_is_refused_with_exit_2(void **state)
{
	(void)state;
	skip_without_tmux();
	open_top("nokeys", " </dev/null");
	expect_screen("nokeys", "aalr: top: needs a terminal; use aalr status --json\n");
	expect_screen("nokeys", "top exited 2");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			top_shows_rt_then_the_supervisor_updates_survives_a_resize_and_quits_on_q,
			setup, teardown),
		cmocka_unit_test_setup_teardown(sigterm_restores_the_terminal_and_exits_0, setup,
						teardown),
		cmocka_unit_test_setup_teardown(stdin_not_a_terminal_is_refused_with_exit_2, setup,
						teardown),
	};

	unsetenv("TMUX");
	return cmocka_run_group_tests(tests, NULL, NULL);
}

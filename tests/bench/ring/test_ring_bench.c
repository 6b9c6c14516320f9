/* SPDX-License-Identifier: MIT */
/*
 * aalr-ringbench as a program (issue 13): a stop signal in the middle of a
 * run removes its shared-memory segment and takes the forked peer with it,
 * and an explicit count wins over --quick whatever the order.
 *
 * The program is the one this build made (AALR_RINGBENCH), or the one the
 * environment names (AALR_RINGBENCH=path), so that the same test can be run
 * against an older binary. Every wait is bounded, and the teardown kills
 * and reaps what a failed test left running.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_emu.h"
#include "aalr_reap.h"

#ifndef AALR_RINGBENCH
#error "AALR_RINGBENCH: the path of aalr-ringbench"
#endif

/* Bounds for a loaded 2-core machine, far above what the steps need. */
#define LINE_MS 60000
#define EXIT_MS 30000

struct bench_proc {
	pid_t pid;
	pid_t peer;       /* its forked peer, once seen (killed in the teardown) */
	int out;          /* the program's stdout (the peer holds it too) */
	char seg[96];     /* /dev/shm/aalr-ringbench-PID */
	char buf[65536];  /* what was read and not yet taken as lines */
	size_t len;
	bool eof;
};

static const char *bench_path(void)
{
	const char *env = getenv("AALR_RINGBENCH");

	return env && env[0] ? env : AALR_RINGBENCH;
}

static void bench_start(struct bench_proc *p, char *const args[])
{
	char *argv[32] = {(char *)"aalr-ringbench"};
	int fds[2];
	size_t n = 1;

	for (; args[n - 1] && n < 31; n++)
		argv[n] = args[n - 1];
	argv[n] = NULL;
	assert_int_equal(pipe(fds), 0);
	p->pid = fork();
	assert_true(p->pid >= 0);
	if (p->pid == 0) {
		dup2(fds[1], STDOUT_FILENO);
		close(fds[0]);
		close(fds[1]);
		aalr_emu_execv(bench_path(), argv);
		_exit(127);
	}
	close(fds[1]);
	p->out = fds[0];
	p->len = 0;
	p->eof = false;
	snprintf(p->seg, sizeof(p->seg), "/dev/shm/aalr-ringbench-%d", (int)p->pid);
}

static int64_t now_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Read what there is within @timeout_ms; false on timeout. */
static bool fill(struct bench_proc *p, int timeout_ms)
{
	int64_t end = now_ms() + timeout_ms;
	struct pollfd pfd = {.fd = p->out, .events = POLLIN};

	for (;;) {
		int64_t left = end - now_ms();
		ssize_t got;

		if (left <= 0)
			return false;
		if (poll(&pfd, 1, (int)left) <= 0)
			continue;
		got = read(p->out, p->buf + p->len, sizeof(p->buf) - 1 - p->len);
		if (got < 0 && errno == EINTR)
			continue;
		if (got <= 0)
			p->eof = true;
		else
			p->len += (size_t)got;
		p->buf[p->len] = '\0';
		return true;
	}
}

/* The next line of output into @line (no newline); false at EOF or after
 * @timeout_ms. */
static bool next_line(struct bench_proc *p, char *line, size_t size, int timeout_ms)
{
	int64_t end = now_ms() + timeout_ms;
	size_t n;
	char *nl;

	while (!(nl = memchr(p->buf, '\n', p->len))) {
		if (p->eof || p->len == sizeof(p->buf) - 1 || !fill(p, (int)(end - now_ms())))
			return false;
	}
	n = (size_t)(nl - p->buf) < size - 1 ? (size_t)(nl - p->buf) : size - 1;
	memcpy(line, p->buf, n);
	line[n] = '\0';
	p->len -= (size_t)(nl + 1 - p->buf);
	memmove(p->buf, nl + 1, p->len);
	return true;
}

/* Read to EOF: the program and its peer have both let go of stdout. */
static bool drain(struct bench_proc *p, int timeout_ms)
{
	int64_t end = now_ms() + timeout_ms;

	while (!p->eof) {
		p->len = 0;
		if (!fill(p, (int)(end - now_ms())))
			return false;
	}
	return true;
}

/* Until the kernel lists a child of @pid (the forked peer of an shm run);
 * its pid into *@child. */
static bool wait_for_child(pid_t pid, pid_t *child, int timeout_ms)
{
	struct timespec tick = {0, 10 * 1000 * 1000};
	char path[64], kids[64];
	int64_t end = now_ms() + timeout_ms;

	snprintf(path, sizeof(path), "/proc/%d/task/%d/children", (int)pid, (int)pid);
	while (now_ms() < end) {
		FILE *f = fopen(path, "r");
		bool some = f && fgets(kids, sizeof(kids), f) && kids[0] >= '0' && kids[0] <= '9';

		if (f)
			fclose(f);
		if (some) {
			int v = -1;

			*child = sscanf(kids, "%d", &v) == 1 ? (pid_t)v : -1;
			return true;
		}
		nanosleep(&tick, NULL);
	}
	return false;
}

static int setup(void **state)
{
	static struct bench_proc p;

	p = (struct bench_proc){.pid = -1, .peer = -1, .out = -1, .seg = ""};
	*state = &p;
	return 0;
}

/* Whatever a failed test left: kill, reap (bounded), remove the segment. */
static int teardown(void **state)
{
	struct bench_proc *p = *state;

	if (p->pid > 0) {
		kill(p->pid, SIGKILL);
		aalr_reap_bounded(p->pid, EXIT_MS);
	}
	/* A peer that outlived its parent (the old defect) is nobody's child
	 * of ours: it is only killed. */
	if (p->peer > 0)
		kill(p->peer, SIGKILL);
	if (p->seg[0])
		unlink(p->seg);
	if (p->out >= 0)
		close(p->out);
	return 0;
}

/*
 * A run whose first case prints its throughput line at once and then spends
 * seconds in latency round trips (2 x 5 M, then a second case) in the same
 * segment: the line is the sign that the segment exists and a run is on.
 */
static void stop_mid_run(void **state, const char *ipc, int sig)
{
	struct bench_proc *p = *state;
	char *args[] = {"--ipc", (char *)ipc, "--size", "16", "--records", "1000",
			"--samples", "5000000", "--runs", "1", "--json", NULL};
	char line[1024];
	int status;

	bench_start(p, args);
	assert_true(next_line(p, line, sizeof(line), LINE_MS));
	assert_non_null(strstr(line, "\"mode\":\"throughput\""));
	assert_int_equal(access(p->seg, F_OK), 0);
	if (strcmp(ipc, "shm") == 0)
		assert_true(wait_for_child(p->pid, &p->peer, LINE_MS));

	assert_int_equal(kill(p->pid, sig), 0);
	/* EOF: nobody holds stdout any more, the shm peer included. */
	assert_true(drain(p, EXIT_MS));
	p->peer = -1; /* gone: its pid is no longer ours to signal */
	status = aalr_reap_bounded(p->pid, EXIT_MS);
	p->pid = -1;
	assert_true(status != -1 && WIFSIGNALED(status));
	assert_int_equal(WTERMSIG(status), sig);
	assert_int_equal(access(p->seg, F_OK), -1);
	assert_int_equal(errno, ENOENT);
}

static void sigterm_mid_run_removes_the_segment_and_ends_the_forked_peer(void **state)
{
	/* The forked peer attaches the segment its parent created. */
	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	stop_mid_run(state, "shm", SIGTERM);
}

static void sigint_mid_run_removes_the_segment(void **state)
{
	stop_mid_run(state, "thread", SIGINT);
}

/* Run to the end; every JSON line must carry @want (e.g. "\"runs\":3"). */
static void run_and_expect(void **state, char *args[], const char *want, int lines_wanted)
{
	struct bench_proc *p = *state;
	char line[1024];
	int lines = 0, status;

	bench_start(p, args);
	while (next_line(p, line, sizeof(line), LINE_MS)) {
		assert_non_null(strstr(line, want));
		lines++;
	}
	assert_true(p->eof);
	status = aalr_reap_bounded(p->pid, EXIT_MS);
	p->pid = -1;
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
	assert_int_equal(lines, lines_wanted);
	close(p->out);
	p->out = -1;
}

#define SMALL "--ipc", "thread", "--size", "16", "--capacity", "1024", "--records", "1000", \
	      "--samples", "30", "--json"

static void an_explicit_runs_wins_over_quick_after_it(void **state)
{
	char *args[] = {"--quick", "--runs", "3", SMALL, NULL};

	run_and_expect(state, args, "\"runs\":3", 5);
}

static void an_explicit_runs_wins_over_quick_before_it(void **state)
{
	char *args[] = {"--runs", "3", "--quick", SMALL, NULL};

	run_and_expect(state, args, "\"runs\":3", 5);
}

static void quick_alone_sets_two_runs_and_explicit_records_stay(void **state)
{
	char *args[] = {"--mode", "throughput", "--quick", SMALL, NULL};

	run_and_expect(state, args, "\"runs\":2,\"records\":1000,", 3);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			sigterm_mid_run_removes_the_segment_and_ends_the_forked_peer, setup,
			teardown),
		cmocka_unit_test_setup_teardown(sigint_mid_run_removes_the_segment, setup,
						teardown),
		cmocka_unit_test_setup_teardown(an_explicit_runs_wins_over_quick_after_it,
						setup, teardown),
		cmocka_unit_test_setup_teardown(an_explicit_runs_wins_over_quick_before_it,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			quick_alone_sets_two_runs_and_explicit_records_stay, setup, teardown),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * Tests' helper: run aalr-dxl-sim as a process on a pty link.
 *
 * Readiness is the simulator's own line "aalr-dxl-sim: N servo(s) on PATH",
 * read from a pipe on its stdout: it is printed after the pty and the link
 * exist and just before the simulator starts serving, so a request sent after
 * it is answered (a link that merely exists may belong to a simulator that
 * is not reading yet). Every wait is bounded, and the child gets SIGTERM when
 * the test process dies (PR_SET_PDEATHSIG), so a failed assertion that skips
 * the stop cannot leave a simulator holding ctest's pipes open.
 */
#ifndef TESTS_DXL_SIM_PROC_H
#define TESTS_DXL_SIM_PROC_H

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_emu.h"
#include "aalr_reap.h"

/* Generous: a loaded 2-core CI machine with sanitizers. A hang still shows as
 * a failure in seconds, not at ctest's timeout. */
#define SIM_PROC_READY_MS 20000
#define SIM_PROC_STOP_MS 5000

struct sim_proc {
	pid_t pid;
	char link[64];
};

static inline long sim_proc__ms_since(const struct timespec *t0)
{
	return aalr_ms_since(t0);
}

/* SIGTERM, a bounded wait, then SIGKILL: never blocks for long. The wait
 * status, or -1 if the child could not be reaped. */
static inline int sim_proc__end(struct sim_proc *s)
{
	char lock[sizeof(s->link) + 8];
	int status;

	if (s->pid <= 0)
		return -1;
	kill(s->pid, SIGTERM);
	status = aalr_reap_within(s->pid, SIM_PROC_STOP_MS);
	if (status == -1) {
		kill(s->pid, SIGKILL);
		status = aalr_reap_within(s->pid, SIM_PROC_STOP_MS);
		/* a killed simulator leaves its link and lock file behind */
		unlink(s->link);
		snprintf(lock, sizeof(lock), "%s.lock", s->link);
		unlink(lock);
		if (status != -1)
			status = -1; /* it did not stop when asked: a failure */
	}
	s->pid = 0;
	return status;
}

/* Read the readiness line from @fd within the bound; 0 or -1. */
static inline int sim_proc__await_ready(int fd)
{
	static const char want[] = "aalr-dxl-sim: ";
	char line[256];

	if (aalr_read_line(fd, line, sizeof(line), SIM_PROC_READY_MS) != 0)
		return -1; /* it exited, or said nothing, before serving */
	return strncmp(line, want, sizeof(want) - 1) == 0 && strstr(line, " servo(s) on ") ? 0 : -1;
}

/* Start the simulator with IDs @ids and @extra arguments (NULL-terminated);
 * returns once it says it serves. A @s whose link is already named (a
 * restart) keeps it. 0, or -1 with nothing left running. */
static inline int sim_proc_start(struct sim_proc *s, const char *ids, char *const extra[])
{
	char *argv[24] = {AALR_DXL_SIM, "--ids", (char *)ids, "--link", s->link};
	static int serial;
	pid_t parent = getpid();
	int k = 5, out[2];

	if (!s->link[0])
		snprintf(s->link, sizeof(s->link), "/tmp/aalr-dxl-sim-%d-%d", (int)getpid(), serial++);
	argv[4] = s->link;
	for (int i = 0; extra && extra[i] && k < 23; i++)
		argv[k++] = extra[i];
	argv[k] = NULL;
	if (pipe(out) != 0)
		return -1;
	s->pid = fork();
	if (s->pid == 0) {
		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent)
			_exit(125);
		if (dup2(out[1], STDOUT_FILENO) < 0)
			_exit(126);
		close(out[1]);
		aalr_emu_execv(AALR_DXL_SIM, argv);
		_exit(127);
	}
	close(out[1]);
	if (s->pid < 0) {
		s->pid = 0;
		close(out[0]);
		return -1;
	}
	if (sim_proc__await_ready(out[0]) != 0) {
		close(out[0]);
		sim_proc__end(s);
		return -1;
	}
	/* Its later lines (the line rate) go nowhere: it ignores SIGPIPE. */
	close(out[0]);
	return 0;
}

/* Stop it (bounded); its exit status (0 when it shut down cleanly) or -1. */
static inline int sim_proc_stop(struct sim_proc *s)
{
	int status = sim_proc__end(s);

	if (status == -1 || !WIFEXITED(status))
		return -1;
	return WEXITSTATUS(status);
}

/* For teardowns: stop it if it still runs (after a failed assertion). */
static inline void sim_proc_cleanup(struct sim_proc *s)
{
	if (s->pid > 0)
		(void)sim_proc__end(s);
}

#endif /* TESTS_DXL_SIM_PROC_H */

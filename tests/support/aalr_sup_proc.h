/* SPDX-License-Identifier: MIT */
/*
 * Tests' helper: aalr-supervisor as a child process, its stdout on a pipe
 * the test reads line by line (every line kept in log, for a failure's
 * message), its stderr in a file. Readiness is a line the test names
 * ("aalr-supervisor: ready: shm ..."), never a sleep. Every wait is bounded;
 * the child gets SIGKILL when the test process dies (PR_SET_PDEATHSIG).
 * Set out = -1 and err_path before the first start.
 */
#ifndef TESTS_AALR_SUP_PROC_H
#define TESTS_AALR_SUP_PROC_H

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include "aalr_reap.h"

struct aalr_sup_proc {
	pid_t pid;
	int out;                /* its stdout, read end; -1 none */
	char err_path[160];     /* its stderr */
	char log[262144];       /* every line read so far */
};

/* fork + exec @argv (argv[0] a path); 0, or -1. */
static inline int aalr_sup_proc_start(struct aalr_sup_proc *s, char *const argv[])
{
	int out[2];
	pid_t parent = getpid();

	s->log[0] = '\0';
	if (pipe(out) != 0)
		return -1;
	s->pid = fork();
	if (s->pid == 0) {
		int e = open(s->err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
			_exit(125);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0)
			_exit(126);
		close(out[1]);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	s->out = out[0];
	return s->pid > 0 ? 0 : -1;
}

/* Lines until one contains @want (0) or EOF / @ms passes (-1). */
static inline int aalr_sup_proc_await(struct aalr_sup_proc *s, const char *want, long ms)
{
	struct timespec t0;
	char line[1024];

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = ms - aalr_ms_since(&t0);
		size_t n = strlen(s->log);

		if (left <= 0 || aalr_read_line(s->out, line, sizeof(line), left) != 0)
			return -1;
		snprintf(s->log + n, sizeof(s->log) - n, "%s\n", line);
		if (strstr(line, want))
			return 0;
	}
}

/* The rest of its stdout once it ended (EOF, at most 5 s), into log. */
static inline void aalr_sup_proc_read_rest(struct aalr_sup_proc *s)
{
	(void)aalr_sup_proc_await(s, "\x01never", 5000);
}

/* Its exit status within @ms; SIGKILL after it (-1). */
static inline int aalr_sup_proc_reap(struct aalr_sup_proc *s, long ms)
{
	int status;

	if (s->pid <= 0)
		return -1;
	status = aalr_reap_within(s->pid, ms);
	if (status == -1) {
		kill(s->pid, SIGKILL);
		(void)aalr_reap_within(s->pid, 5000);
	}
	s->pid = 0;
	return status;
}

/* Killed if still there, reaped, its pipe closed: the teardown's. */
static inline void aalr_sup_proc_cleanup(struct aalr_sup_proc *s)
{
	if (s->pid > 0) {
		kill(s->pid, SIGKILL);
		(void)aalr_reap_within(s->pid, 5000);
		s->pid = 0;
	}
	if (s->out >= 0)
		close(s->out);
	s->out = -1;
}

#endif /* TESTS_AALR_SUP_PROC_H */

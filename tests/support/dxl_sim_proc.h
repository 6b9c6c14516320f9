/* SPDX-License-Identifier: MIT */
/* Tests' helper: run aalr-dxl-sim as a process on a pty link. */
#ifndef TESTS_DXL_SIM_PROC_H
#define TESTS_DXL_SIM_PROC_H

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

struct sim_proc {
	pid_t pid;
	char link[64];
};

/* Start the simulator with IDs @ids and @extra arguments (NULL-terminated);
 * returns once its link exists. A @s whose link is already named (a
 * restart) keeps it. 0 or -1. */
static inline int sim_proc_start(struct sim_proc *s, const char *ids, char *const extra[])
{
	char *argv[24] = {AALR_DXL_SIM, "--ids", (char *)ids, "--link", s->link};
	static int serial;
	struct stat st;
	int k = 5;

	if (!s->link[0])
		snprintf(s->link, sizeof(s->link), "/tmp/aalr-dxl-sim-%d-%d", (int)getpid(), serial++);
	argv[4] = s->link;
	for (int i = 0; extra && extra[i] && k < 23; i++)
		argv[k++] = extra[i];
	argv[k] = NULL;
	s->pid = fork();
	if (s->pid == 0) {
		if (!freopen("/dev/null", "w", stdout))
			_exit(126);
		execv(AALR_DXL_SIM, argv);
		_exit(127);
	}
	if (s->pid < 0)
		return -1;
	for (int i = 0; i < 500 && lstat(s->link, &st) != 0; i++)
		usleep(10000);
	return lstat(s->link, &st) == 0 ? 0 : -1;
}

/* Stop it; its exit status (0 when it shut down cleanly) or -1. */
static inline int sim_proc_stop(struct sim_proc *s)
{
	int status;

	kill(s->pid, SIGTERM);
	if (waitpid(s->pid, &status, 0) != s->pid || !WIFEXITED(status))
		return -1;
	return WEXITSTATUS(status);
}

#endif /* TESTS_DXL_SIM_PROC_H */

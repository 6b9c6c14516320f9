/* SPDX-License-Identifier: MIT */
/* A bounded wait for a test's child process: a child that hangs is killed,
 * so a test never waits on it forever (CI runs on a loaded machine). */
#ifndef AALR_REAP_H
#define AALR_REAP_H

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>

/* Wait for @pid up to @timeout_ms (polled every 10 ms), then SIGKILL and
 * reap it. The wait status, or -1 on timeout or when @pid is not a child. */
static inline int aalr_reap_bounded(pid_t pid, int timeout_ms)
{
	struct timespec tick = {0, 10 * 1000 * 1000};
	int status = 0;

	for (int i = 0; i < timeout_ms / 10; i++) {
		pid_t r = waitpid(pid, &status, WNOHANG);

		if (r == pid)
			return status;
		if (r < 0)
			return -1;
		nanosleep(&tick, NULL);
	}
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	return -1;
}

#endif /* AALR_REAP_H */

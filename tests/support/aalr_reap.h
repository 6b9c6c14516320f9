/* SPDX-License-Identifier: MIT */
/* A bounded wait for a test's child process: a child that hangs is killed,
 * so a test never waits on it forever (CI runs on a loaded machine). */
#ifndef AALR_REAP_H
#define AALR_REAP_H

#include <errno.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>

/* Milliseconds of CLOCK_MONOTONIC since @t0. */
static inline long aalr_ms_since(const struct timespec *t0)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (long)(t.tv_sec - t0->tv_sec) * 1000 + (t.tv_nsec - t0->tv_nsec) / 1000000;
}

/* Reap @pid within @ms (polled every 2 ms); its wait status, or -1 if it is
 * still running after them or is not a child. It is left running. */
static inline int aalr_reap_within(pid_t pid, long ms)
{
	struct timespec t0, tick = {0, 2 * 1000 * 1000};
	int status;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		pid_t r = waitpid(pid, &status, WNOHANG);

		if (r == pid)
			return status;
		if ((r < 0 && errno != EINTR) || aalr_ms_since(&t0) >= ms)
			return -1;
		nanosleep(&tick, NULL);
	}
}

/* Wait for @pid up to @timeout_ms, then SIGKILL and reap it. The wait
 * status, or -1 on timeout or when @pid is not a child. */
static inline int aalr_reap_bounded(pid_t pid, int timeout_ms)
{
	int status = aalr_reap_within(pid, timeout_ms);

	if (status != -1)
		return status;
	if (kill(pid, SIGKILL) == 0)
		waitpid(pid, &status, 0);
	return -1;
}

#endif /* AALR_REAP_H */

/* SPDX-License-Identifier: MIT */
/* A bounded wait for a test's child process: a child that hangs is killed,
 * so a test never waits on it forever (CI runs on a loaded machine). */
#ifndef AALR_REAP_H
#define AALR_REAP_H

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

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

/* One line of a child's output from @fd within @ms (newline stripped):
 * 0, or -1 on EOF (it exited), an error, the bound, or a line that does
 * not fit @len. Byte by byte, so nothing after the line is consumed. */
static inline int aalr_read_line(int fd, char *line, size_t len, long ms)
{
	struct timespec t0;
	size_t n = 0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (n + 1 < len) {
		long left = ms - aalr_ms_since(&t0);
		struct pollfd p = {.fd = fd, .events = POLLIN};
		ssize_t r;

		if (left <= 0)
			return -1;
		if (poll(&p, 1, (int)left) < 0 && errno != EINTR)
			return -1;
		if (!(p.revents & (POLLIN | POLLHUP)))
			continue;
		r = read(fd, line + n, 1);
		if (r == 0)
			return -1;
		if (r < 0) {
			if (errno == EINTR || errno == EAGAIN)
				continue;
			return -1;
		}
		if (line[n] == '\n') {
			line[n] = '\0';
			return 0;
		}
		n++;
	}
	return -1;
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

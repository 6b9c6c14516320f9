/* SPDX-License-Identifier: MIT */
/*
 * gnuplot as a child: spawned from PATH without a shell, its script on
 * stdin from a file (a pipe could fill while gnuplot is busy), bounded in
 * time so a wedged gnuplot cannot hang `aalr plot`.
 */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"
#include "plot_internal.h"

extern char **environ;

static long ms_since(const struct timespec *t0)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (long)(t.tv_sec - t0->tv_sec) * 1000 + (t.tv_nsec - t0->tv_nsec) / 1000000;
}

/* The first line gnuplot wrote on stderr, for the message. */
static void first_line(const char *path, char *line, size_t len)
{
	FILE *f = fopen(path, "r");

	line[0] = '\0';
	if (!f)
		return;
	while (fgets(line, (int)len, f)) {
		line[strcspn(line, "\n")] = '\0';
		if (line[0] && strspn(line, " \t^") != strlen(line))
			break;
		line[0] = '\0';
	}
	fclose(f);
}

/* Reap @pid within @ms: its wait status, or -ETIMEDOUT (then killed and reaped). */
static int reap(pid_t pid, long ms)
{
	struct timespec t0, tick = {0, 5 * 1000 * 1000};
	int status;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		pid_t r = waitpid(pid, &status, WNOHANG);

		if (r == pid)
			return status;
		if (r < 0 && errno != EINTR)
			return -errno;
		if (ms_since(&t0) >= ms) {
			kill(pid, SIGKILL);
			while (waitpid(pid, &status, 0) < 0 && errno == EINTR)
				;
			return -ETIMEDOUT;
		}
		nanosleep(&tick, NULL);
	}
}

int plot__gp_run(const char *script_path, const char *stderr_path, long timeout_ms,
		 char *err, size_t errlen)
{
	char *const argv[] = {"gnuplot", NULL};
	posix_spawn_file_actions_t fa;
	char line[256];
	pid_t pid;
	int ret, status;

	ret = posix_spawn_file_actions_init(&fa);
	if (ret)
		return aalr_fail(err, errlen, -ret, "gnuplot: %s", strerror(ret));
	ret = posix_spawn_file_actions_addopen(&fa, 0, script_path, O_RDONLY, 0);
	if (!ret)
		ret = posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
	if (!ret)
		ret = posix_spawn_file_actions_addopen(&fa, 2, stderr_path,
						       O_WRONLY | O_CREAT | O_TRUNC, 0600);
	if (!ret)
		ret = posix_spawnp(&pid, "gnuplot", &fa, NULL, argv, environ);
	posix_spawn_file_actions_destroy(&fa);
	if (ret == ENOENT)
		return aalr_fail(err, errlen, -ENOENT,
				 "gnuplot not found on PATH (Debian: apt install gnuplot-nox; "
				 "make deps installs it)");
	if (ret)
		return aalr_fail(err, errlen, -ret, "gnuplot: %s", strerror(ret));
	status = reap(pid, timeout_ms);
	if (status == -ETIMEDOUT)
		return aalr_fail(err, errlen, -ETIMEDOUT, "gnuplot did not finish within %ld s",
				 timeout_ms / 1000);
	if (status < 0)
		return aalr_fail(err, errlen, status, "gnuplot: %s", strerror(-status));
	if (WIFEXITED(status) && WEXITSTATUS(status) == 0)
		return 0;
	first_line(stderr_path, line, sizeof(line));
	if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
		return aalr_fail(err, errlen, -ENOENT, "gnuplot could not be started");
	return aalr_fail(err, errlen, -EIO, "gnuplot failed (%s %d): %s",
			 WIFEXITED(status) ? "exit" : "signal",
			 WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
			 line[0] ? line : "no message");
}

void plot__gp_quote(FILE *f, const char *s)
{
	fputc('\'', f);
	for (; *s; s++) {
		unsigned char c = (unsigned char)*s;

		if (c == '\'')
			fputc('\'', f);
		/* A newline would end the string and start a gnuplot command
		 * (system(...)) taken from a folder's name. */
		fputc(c < 0x20 || c == 0x7f ? '?' : c, f);
	}
	fputc('\'', f);
}

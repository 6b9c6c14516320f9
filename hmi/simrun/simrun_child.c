/* SPDX-License-Identifier: MIT */
/* `aalr sim`'s children: started, read line by line, reaped. */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "aalr_err.h"
#include "simrun_internal.h"

int simrun__child_start(struct simrun_child *c, char *const argv[], const char *log_path,
			char *err, size_t errlen)
{
	pid_t parent = getpid();
	sigset_t none;
	int p[2];

	c->pid = 0;
	c->out = -1;
	c->part_len = 0;
	c->n_lines = 0;
	c->ready = c->stopping = c->reaped = c->said = false;
	c->status = 0;
	snprintf(c->log_path, sizeof(c->log_path), "%s", log_path);
	c->log = fopen(log_path, "w");
	if (!c->log)
		return aalr_fail(err, errlen, -errno, "%s: %s", log_path, strerror(errno));
	if (pipe2(p, O_CLOEXEC) != 0)
		return aalr_fail(err, errlen, -errno, "pipe: %s", strerror(errno));
	c->pid = fork();
	if (c->pid == 0) {
		/* aalr blocks the signals it reads through a signalfd; a child
		 * must not inherit the mask across exec */
		sigemptyset(&none);
		sigprocmask(SIG_SETMASK, &none, NULL);
		signal(SIGPIPE, SIG_DFL);
		if (setpgid(0, 0) != 0 || prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 ||
		    getppid() != parent)
			_exit(125);
		if (dup2(p[1], STDOUT_FILENO) < 0 || dup2(p[1], STDERR_FILENO) < 0)
			_exit(126);
		execv(argv[0], argv);
		dprintf(STDERR_FILENO, "%s: %s\n", argv[0], strerror(errno));
		_exit(127);
	}
	close(p[1]);
	if (c->pid < 0) {
		c->pid = 0;
		close(p[0]);
		return aalr_fail(err, errlen, -errno, "fork: %s", strerror(errno));
	}
	c->out = p[0];
	(void)fcntl(c->out, F_SETFL, O_NONBLOCK);
	return 0;
}

static void keep(struct simrun_child *c, const char *line)
{
	snprintf(c->last[c->n_lines % SIMRUN_LAST_LINES], SIMRUN_LINE_MAX, "%s", line);
	c->n_lines++;
	if (c->log) {
		fprintf(c->log, "%s\n", line);
		fflush(c->log);
	}
}

int simrun__child_read(struct simrun_child *c, void (*on_line)(void *ctx,
			struct simrun_child *c, const char *line), void *ctx)
{
	char buf[4096];

	for (;;) {
		ssize_t n = c->out >= 0 ? read(c->out, buf, sizeof(buf)) : 0;

		if (n == 0 && c->part_len) { /* a last line without its newline */
			c->part[c->part_len] = '\0';
			c->part_len = 0;
			keep(c, c->part);
			if (on_line)
				on_line(ctx, c, c->part);
		}
		if (n == 0)
			return -EPIPE;
		if (n < 0)
			return errno == EAGAIN || errno == EINTR ? 0 : -EPIPE;
		for (ssize_t i = 0; i < n; i++) {
			/* a line longer than the buffer is cut, not lost */
			if (buf[i] != '\n' && c->part_len + 1 < sizeof(c->part)) {
				c->part[c->part_len++] = buf[i];
				continue;
			}
			if (buf[i] != '\n')
				continue;
			c->part[c->part_len] = '\0';
			c->part_len = 0;
			keep(c, c->part);
			if (on_line)
				on_line(ctx, c, c->part);
		}
	}
}

bool simrun__child_reap(struct simrun_child *c)
{
	pid_t r;

	if (c->reaped)
		return true;
	if (c->pid <= 0)
		return false;
	r = waitpid(c->pid, &c->status, WNOHANG);
	if (r == c->pid || (r < 0 && errno == ECHILD)) {
		c->reaped = true;
		c->pid = 0;
	}
	return c->reaped;
}

void simrun__child_how(const struct simrun_child *c, char *buf, size_t len)
{
	if (!c->reaped)
		snprintf(buf, len, "%s is running", c->name);
	else if (WIFEXITED(c->status))
		snprintf(buf, len, "%s exited with status %d", c->name, WEXITSTATUS(c->status));
	else if (WIFSIGNALED(c->status))
		snprintf(buf, len, "%s was killed by signal %d (%s)", c->name, WTERMSIG(c->status),
			 strsignal(WTERMSIG(c->status)));
	else
		snprintf(buf, len, "%s ended (wait status 0x%x)", c->name, (unsigned)c->status);
}

void simrun__child_tail(const struct simrun_child *c, FILE *f)
{
	unsigned n = c->n_lines < SIMRUN_LAST_LINES ? c->n_lines : SIMRUN_LAST_LINES;

	if (!n)
		fprintf(f, "  | (no output)\n");
	for (unsigned i = c->n_lines - n; i < c->n_lines; i++)
		fprintf(f, "  | %s\n", c->last[i % SIMRUN_LAST_LINES]);
	fprintf(f, "  (all of it: %s)\n", c->log_path);
}

void simrun__child_close(struct simrun_child *c)
{
	if (c->out >= 0)
		close(c->out);
	c->out = -1;
	if (c->log)
		fclose(c->log);
	c->log = NULL;
}

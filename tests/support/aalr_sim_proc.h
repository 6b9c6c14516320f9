/* SPDX-License-Identifier: MIT */
/*
 * Tests' helper: run aalr-sim (the plant process) with a config file of the
 * test's own, and talk to it.
 *
 * Readiness is its line "aalr-sim: N servo(s) on PTY = LINK, Z zone(s) in
 * DIR" on a pipe from its stdout, printed once the pty, the link, the sensor
 * files, the FIFO and the truth segment exist and the plant steps. The pipe
 * stays open: each FIFO command is acknowledged there with one line ("ok:"
 * or "refused:"), which aalr_sim_proc_command() waits for, so a test knows
 * the fault is in place before it looks. Every wait is bounded; the child
 * gets SIGTERM when the test process dies (PR_SET_PDEATHSIG).
 *
 * aalr_sim_proc_config() writes config/sim.ini with every /tmp/aalr-sim
 * replaced by a fresh directory, so tests running at once do not meet.
 */
#ifndef TESTS_AALR_SIM_PROC_H
#define TESTS_AALR_SIM_PROC_H

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdbool.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_emu.h"
#include "aalr_reap.h"

#define AALR_SIM_PROC_READY_MS 20000
#define AALR_SIM_PROC_STOP_MS 5000

struct aalr_sim_proc {
	pid_t pid;
	int out;             /* its stdout, read end */
	char dir[64];        /* the state dir (= every path of the config) */
	char config[96];
	char truth_shm[64];
	char line[256];      /* the last line read */
};

static inline long aalr_sim_proc__ms_since(const struct timespec *t0)
{
	return aalr_ms_since(t0);
}

/* A fresh directory and sim.ini in it, from @src (config/sim.ini). 0 or -1. */
static inline int aalr_sim_proc_config(struct aalr_sim_proc *s, const char *src)
{
	static const char from[] = "/tmp/aalr-sim";
	char text[8192], *p;
	FILE *in, *out;
	size_t n;

	memset(s, 0, sizeof(*s));
	s->out = -1;
	snprintf(s->dir, sizeof(s->dir), "/tmp/aalr-sim-t-XXXXXX");
	if (!mkdtemp(s->dir))
		return -1;
	snprintf(s->config, sizeof(s->config), "%s/sim.ini", s->dir);
	snprintf(s->truth_shm, sizeof(s->truth_shm), "/aalr-sim-t-%d-%s", (int)getpid(),
		 s->dir + strlen("/tmp/aalr-sim-t-"));
	in = fopen(src, "r");
	if (!in)
		return -1;
	n = fread(text, 1, sizeof(text) - 1, in);
	fclose(in);
	text[n] = '\0';
	out = fopen(s->config, "w");
	if (!out)
		return -1;
	for (p = text; *p;) {
		char *hit = strstr(p, from);

		if (!hit) {
			fputs(p, out);
			break;
		}
		fwrite(p, 1, (size_t)(hit - p), out);
		fputs(s->dir, out);
		p = hit + strlen(from);
	}
	return fclose(out) == 0 ? 0 : -1;
}

/*
 * Set @key = @value in section [@section] of s->config: the key's line
 * replaced when the section has it, else added at the section's end (the
 * loader refuses a duplicate, so a test's override must replace). For a
 * test's own variations of sim.ini, aalr-rt's and aalr-sim's alike. 0, or -1
 * (no such section, a file error).
 */
static inline int aalr_sim_proc_set(struct aalr_sim_proc *s, const char *section,
				    const char *key, const char *value)
{
	char text[16384], out[16384], want[64], line[512];
	size_t n, o = 0, klen = strlen(key);
	bool in = false, done = false, seen = false;
	FILE *f = fopen(s->config, "r");
	char *p;

	if (!f)
		return -1;
	n = fread(text, 1, sizeof(text) - 1, f);
	fclose(f);
	text[n] = '\0';
	snprintf(want, sizeof(want), "[%s]", section);
	snprintf(line, sizeof(line), "%s = %s\n", key, value);
	for (p = text; *p && o < sizeof(out) - sizeof(line);) {
		char *e = strchr(p, '\n');
		size_t len = e ? (size_t)(e - p + 1) : strlen(p);
		const char *q = p + strspn(p, " \t");

		if (*q == '[') {
			if (in && !done) {
				memcpy(out + o, line, strlen(line));
				o += strlen(line);
				done = true;
			}
			in = strncmp(q, want, strlen(want)) == 0;
			seen = seen || in;
		} else if (in && !done && strncmp(q, key, klen) == 0 &&
			   (q[klen] == ' ' || q[klen] == '\t' || q[klen] == '=')) {
			memcpy(out + o, line, strlen(line));
			o += strlen(line);
			done = true;
			p += len;
			continue;
		}
		memcpy(out + o, p, len);
		o += len;
		p += len;
	}
	if (in && !done && o < sizeof(out) - sizeof(line)) {
		if (o && out[o - 1] != '\n')
			out[o++] = '\n';
		memcpy(out + o, line, strlen(line));
		o += strlen(line);
		done = true;
	}
	if (!seen || !done)
		return -1;
	f = fopen(s->config, "w");
	if (!f)
		return -1;
	if (fwrite(out, 1, o, f) != o) {
		fclose(f);
		return -1;
	}
	return fclose(f) == 0 ? 0 : -1;
}

/* Read one line from its stdout within @ms into s->line; 0, or -1 (timeout,
 * end of file). */
static inline int aalr_sim_proc_read_line(struct aalr_sim_proc *s, long ms)
{
	return aalr_read_line(s->out, s->line, sizeof(s->line), ms);
}

/* Start aalr-sim (@prog) on s->config with @extra arguments (NULL-terminated);
 * returns once it says it is ready. 0, or -1 with nothing left running. */
static inline int aalr_sim_proc_start(struct aalr_sim_proc *s, const char *prog,
				      char *const extra[])
{
	char *argv[32] = {(char *)prog, "--config", s->config, "--truth-shm", s->truth_shm};
	pid_t parent = getpid();
	int k = 5, out[2];

	for (int i = 0; extra && extra[i] && k < 31; i++)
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
		aalr_emu_execv(prog, argv);
		_exit(127);
	}
	close(out[1]);
	if (s->pid < 0) {
		s->pid = 0;
		close(out[0]);
		return -1;
	}
	s->out = out[0];
	if (aalr_sim_proc_read_line(s, AALR_SIM_PROC_READY_MS) == 0 &&
	    strncmp(s->line, "aalr-sim: ", 10) == 0 && strstr(s->line, " servo(s) on "))
		return 0;
	kill(s->pid, SIGKILL);
	aalr_reap_within(s->pid, AALR_SIM_PROC_STOP_MS);
	s->pid = 0;
	close(s->out);
	s->out = -1;
	return -1;
}

/* Write @cmd (no newline) into the FIFO and wait for its answer line;
 * 0 when it says "ok: CMD", 1 when "refused:", -1 otherwise. */
static inline int aalr_sim_proc_command(struct aalr_sim_proc *s, const char *cmd)
{
	char path[96], text[128];
	int fd, n;

	snprintf(path, sizeof(path), "%s/cmd", s->dir);
	n = snprintf(text, sizeof(text), "%s\n", cmd);
	fd = open(path, O_WRONLY | O_NONBLOCK | O_CLOEXEC);
	if (fd < 0)
		return -1;
	if (write(fd, text, (size_t)n) != n) {
		close(fd);
		return -1;
	}
	close(fd);
	if (aalr_sim_proc_read_line(s, AALR_SIM_PROC_READY_MS) != 0)
		return -1;
	if (strncmp(s->line, "aalr-sim: ok: ", 14) == 0 && strcmp(s->line + 14, cmd) == 0)
		return 0;
	return strncmp(s->line, "aalr-sim: refused: ", 19) == 0 ? 1 : -1;
}

/* SIGTERM, a bounded wait, SIGKILL: its exit status (0 when it shut down
 * cleanly), or -1. */
static inline int aalr_sim_proc_stop(struct aalr_sim_proc *s)
{
	int status;

	if (s->pid <= 0)
		return -1;
	kill(s->pid, SIGTERM);
	status = aalr_reap_within(s->pid, AALR_SIM_PROC_STOP_MS);
	if (status == -1) {
		kill(s->pid, SIGKILL);
		aalr_reap_within(s->pid, AALR_SIM_PROC_STOP_MS);
	}
	s->pid = 0;
	if (status == -1 || !WIFEXITED(status))
		return -1;
	return WEXITSTATUS(status);
}

/* For teardowns, after a failed assertion too: stop it, close the pipe,
 * remove the directory's files (a killed simulator leaves them). */
static inline void aalr_sim_proc_cleanup(struct aalr_sim_proc *s)
{
	char cmd[160];

	if (s->pid > 0)
		(void)aalr_sim_proc_stop(s);
	if (s->out >= 0)
		close(s->out);
	s->out = -1;
	if (s->truth_shm[0])
		shm_unlink(s->truth_shm); /* gone already unless it was killed */
	if (s->dir[0] && strncmp(s->dir, "/tmp/aalr-sim-t-", 16) == 0) {
		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", s->dir);
		if (system(cmd) != 0)
			s->dir[0] = '\0';
	}
}

#endif /* TESTS_AALR_SIM_PROC_H */

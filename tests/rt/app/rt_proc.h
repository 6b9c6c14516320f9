/* SPDX-License-Identifier: MIT */
/*
 * Tests' helper: aalr-rt as a real process against aalr-dxl-sim, with the
 * heater value files and DS18B20 w1_slave files a test writes itself under
 * its own directory, and a generated configuration.
 *
 * Readiness is aalr-rt's own line "aalr-rt: running ..." on a pipe from
 * its stdout, printed once the loop runs and the segment is published.
 * Every wait is bounded; the child gets SIGKILL if the test process dies
 * (PR_SET_PDEATHSIG), so a failed assertion leaves no controller behind.
 */
#ifndef TESTS_RT_PROC_H
#define TESTS_RT_PROC_H

#include <errno.h>
#include <fcntl.h>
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

#include "dxl.h"
#include "dxl_sim_proc.h"

#define RT_PROC_READY_MS 20000
/* SIGTERM's own bounds add up to 8 s (rt/app/main.c): more, then kill. */
#define RT_PROC_STOP_MS 15000

struct rt_proc {
	pid_t pid;
	char err_path[128];     /* its stderr */
};

static inline long rt_proc__ms_since(const struct timespec *t0)
{
	return sim_proc__ms_since(t0);
}

/* Read lines from @fd until one starts with @want (0), EOF or the bound (-1). */
static inline int rt_proc__await_line(int fd, const char *want, long ms)
{
	char line[512];
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = ms - rt_proc__ms_since(&t0);

		if (left <= 0 || aalr_read_line(fd, line, sizeof(line), left) != 0)
			return -1;
		if (!strncmp(line, want, strlen(want)))
			return 0;
	}
}

/* Run @argv (argv[0] the program) with stdout to @out_path (NULL:
 * /dev/null) and stderr to @err_path; its wait status, or -1 (it did not
 * end within @ms and was killed). */
static inline int rt_proc_run(char *const argv[], const char *out_path, const char *err_path,
			      long ms)
{
	pid_t pid = fork();
	int status;

	if (pid == 0) {
		int o = open(out_path ? out_path : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0600);
		int e = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		prctl(PR_SET_PDEATHSIG, SIGKILL);
		if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0)
			_exit(126);
		execv(argv[0], argv);
		_exit(127);
	}
	if (pid < 0)
		return -1;
	status = aalr_reap_within(pid, ms);
	if (status == -1) {
		kill(pid, SIGKILL);
		(void)aalr_reap_within(pid, 5000);
	}
	return status;
}

/* Start aalr-rt with @argv (argv[0] the program); returns once it says it
 * runs: 0, or -1 with nothing left running (its stderr in err_path). */
static inline int rt_proc_start(struct rt_proc *r, char *const argv[])
{
	int out[2];
	pid_t parent = getpid();

	if (pipe(out) != 0)
		return -1;
	r->pid = fork();
	if (r->pid == 0) {
		int e = open(r->err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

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
	if (r->pid < 0) {
		r->pid = 0;
		close(out[0]);
		return -1;
	}
	if (rt_proc__await_line(out[0], "aalr-rt: running", RT_PROC_READY_MS) != 0) {
		close(out[0]);
		kill(r->pid, SIGKILL);
		(void)aalr_reap_within(r->pid, 5000);
		r->pid = 0;
		return -1;
	}
	close(out[0]);
	return 0;
}

/* Send @sig and reap within the bound (SIGKILL after it); the wait
 * status, or -1 when it had to be killed. */
static inline int rt_proc_signal_stop(struct rt_proc *r, int sig)
{
	int status;

	if (r->pid <= 0)
		return -1;
	kill(r->pid, sig);
	status = aalr_reap_within(r->pid, RT_PROC_STOP_MS);
	if (status == -1) {
		kill(r->pid, SIGKILL);
		(void)aalr_reap_within(r->pid, 5000);
	}
	r->pid = 0;
	return status;
}

static inline void rt_proc_cleanup(struct rt_proc *r)
{
	if (r->pid > 0) {
		kill(r->pid, SIGKILL);
		(void)aalr_reap_within(r->pid, 5000);
		r->pid = 0;
	}
}

static inline int32_t rt_proc__le32(const uint8_t *p)
{
	return (int32_t)((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
			 (uint32_t)p[3] << 24);
}

/*
 * The emulator's servos power up at 0 deg, outside the arms' limits:
 * drive servos 1 .. @n on @link to 180 deg (the stroke's 0), wait until
 * each is there and still (so it does not coast on), and switch torque
 * off again, as an operator would have left the robot. 0 or -1 (within
 * 20 s). Every reply lost to a loaded machine is retried.
 */
static inline int rt_proc_place_servos(const char *link, uint8_t n)
{
	struct dxl_link_config lc = {.path = link, .baud = 1000000};
	uint8_t goal[4] = {0x00, 0x08, 0, 0}; /* 2048 */
	struct timespec t0;
	struct dxl_bus *b;
	char err[256];
	int ret = 0;

	if (dxl_bus_open(&b, &lc, NULL, err, sizeof(err)) != 0)
		return -1;
	dxl_bus_set_timing(b, 500, 20000);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (uint8_t id = 1; id <= n && !ret; id++) {
		while (dxl_bus_torque(b, id, true) != 0 ||
		       dxl_bus_write(b, id, DXL_ADDR_GOAL_POSITION, goal, 4) != 0)
			if (rt_proc__ms_since(&t0) > 20000) {
				ret = -1;
				break;
			}
	}
	for (uint8_t id = 1; id <= n && !ret; id++) {
		for (;;) {
			uint8_t p[8]; /* Present Velocity (128) and Position (132) */

			if (dxl_bus_read(b, id, DXL_ADDR_PRESENT_VELOCITY, 8, p) >= 0 &&
			    abs(rt_proc__le32(p + 4) - 2048) <= 1 && rt_proc__le32(p) == 0)
				break;
			if (rt_proc__ms_since(&t0) > 20000) {
				ret = -1;
				break;
			}
			usleep(10000);
		}
		while (!ret && dxl_bus_torque(b, id, false) != 0)
			if (rt_proc__ms_since(&t0) > 20000)
				ret = -1;
	}
	dxl_bus_close(b);
	return ret;
}

#endif /* TESTS_RT_PROC_H */

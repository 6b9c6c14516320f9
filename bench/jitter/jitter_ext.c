/* SPDX-License-Identifier: MIT */
/* aalr-jitter and the world: /proc/stat steal, stress-ng, cyclictest and
 * its histogram files. */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/wait.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "jitter.h"

double jx_steal_ms(int cpu)
{
	char want[16], line[512];
	unsigned long long v[8] = {0};
	double ms = -1;
	FILE *f = fopen("/proc/stat", "r");
	long hz = sysconf(_SC_CLK_TCK);

	if (!f)
		return -1;
	snprintf(want, sizeof(want), "cpu%d ", cpu);
	while (fgets(line, sizeof(line), f)) {
		if (strncmp(line, want, strlen(want)) != 0)
			continue;
		/* user nice system idle iowait irq softirq steal */
		if (sscanf(line + strlen(want), "%llu %llu %llu %llu %llu %llu %llu %llu", &v[0],
			   &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]) == 8)
			ms = (double)v[7] * 1000.0 / (double)(hz > 0 ? hz : 100);
		break;
	}
	fclose(f);
	return ms;
}

pid_t jx_load_start(int load)
{
	static char *cpu[] = {"stress-ng", "--cpu", "2", "--quiet", NULL};
	static char *mixed[] = {"stress-ng", "--cpu", "1", "--vm", "1", "--vm-bytes", "256M",
				"--hdd", "1", "--hdd-bytes", "128M", "--io", "1",
				"--switch", "1", "--temp-path", "/tmp", "--quiet", NULL};
	char **argv = load == LOAD_MIXED ? mixed : cpu;
	pid_t pid = fork();

	if (pid < 0)
		return -errno;
	if (pid == 0) {
		int null = open("/dev/null", O_WRONLY);

		setsid(); /* its own group: stopped as one */
		if (null >= 0) {
			dup2(null, 1);
			dup2(null, 2);
		}
		execvp(argv[0], argv);
		_exit(127);
	}
	return pid;
}

void jx_load_stop(pid_t pid)
{
	if (pid <= 0)
		return;
	kill(-pid, SIGTERM);
	waitpid(pid, NULL, 0);
	kill(-pid, SIGKILL); /* stragglers of the group, if any */
}

int jx_write_histfile(FILE *f, const struct aalr_rt_hist_snap *s, double avg_us)
{
	fprintf(f, "# Histogram\n");
	for (uint32_t i = 0; i < s->bins; i++)
		fprintf(f, "%06u %06" PRIu64 "\n", i, s->counts[i]);
	fprintf(f, "# Total: %09" PRIu64 "\n", s->samples - s->overflow);
	fprintf(f, "# Min Latencies: %05lld\n", (long long)(s->min_ns > 0 ? s->min_ns / 1000 : 0));
	fprintf(f, "# Avg Latencies: %05lld\n", (long long)(avg_us + 0.5));
	fprintf(f, "# Max Latencies: %05lld\n", (long long)(s->max_ns > 0 ? s->max_ns / 1000 : 0));
	fprintf(f, "# Histogram Overflows: %05" PRIu64 "\n", s->overflow);
	fprintf(f, "# Histogram Overflow at cycle number:\n# Thread 0:\n");
	return fflush(f) == 0 && !ferror(f) ? 0 : -EIO;
}

/* "# Key: value" lines of cyclictest's histogram file. */
static int summary_value(const char *line, const char *key, long long *out)
{
	size_t n = strlen(key);

	if (strncmp(line, key, n) != 0)
		return 0;
	return sscanf(line + n, " %lld", out) == 1;
}

int jx_read_histfile(const char *path, struct aalr_rt_hist_snap *s, double *avg_us)
{
	char line[4096];
	long long v, total = -1, mn = 0, mx = 0, avg = 0, over = 0;
	unsigned bin;
	unsigned long long count;
	FILE *f = fopen(path, "r");

	if (!f)
		return -errno;
	memset(s->counts, 0, s->bins * sizeof(*s->counts));
	while (fgets(line, sizeof(line), f)) {
		if (line[0] != '#') {
			/* "%06d %06lu": one column per thread; we run one. */
			if (sscanf(line, "%u %llu", &bin, &count) == 2 && bin < s->bins)
				s->counts[bin] = count;
			continue;
		}
		if (summary_value(line, "# Total:", &v))
			total = v;
		else if (summary_value(line, "# Min Latencies:", &v))
			mn = v;
		else if (summary_value(line, "# Avg Latencies:", &v))
			avg = v;
		else if (summary_value(line, "# Max Latencies:", &v))
			mx = v;
		else if (summary_value(line, "# Histogram Overflows:", &v))
			over = v;
	}
	fclose(f);
	if (total < 0)
		return -EINVAL;
	s->overflow = (uint64_t)over;
	s->samples = (uint64_t)total + (uint64_t)over;
	/* cyclictest prints whole microseconds. */
	s->min_ns = mn * 1000;
	s->max_ns = mx * 1000;
	s->sum_ns = avg * 1000 * (long long)s->samples;
	*avg_us = (double)avg;
	return 0;
}

static int64_t mono_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Wait for cyclictest, ticking; a false tick sends SIGINT (cyclictest then
 * ends its run and writes its histogram), and one that does not end within
 * 10 s of it is killed. */
static int wait_cyclictest(pid_t pid, int *status, jx_tick_fn tick, void *arg)
{
	const struct timespec step = {.tv_nsec = 100000000};
	int64_t t0 = mono_ms(), elapsed_ms = 0, stopped_ms = -1;

	for (;; elapsed_ms = mono_ms() - t0) {
		pid_t w = waitpid(pid, status, WNOHANG);

		if (w == pid)
			return 0;
		if (w < 0 && errno != EINTR)
			return -ECHILD;
		if (stopped_ms < 0 && tick && !tick(arg, elapsed_ms)) {
			kill(pid, SIGINT);
			stopped_ms = elapsed_ms;
		}
		if (stopped_ms >= 0 && elapsed_ms - stopped_ms > 10000) {
			kill(pid, SIGKILL);
			return waitpid(pid, status, 0) == pid ? 0 : -ECHILD;
		}
		nanosleep(&step, NULL);
	}
}

int jx_cyclictest(const struct jitter_opts *o, struct jitter_run *run, jx_tick_fn tick,
		  void *arg)
{
	char path[] = "/tmp/aalr-jitter-ct-XXXXXX", a_i[32], a_p[16], a_d[32], a_a[16],
	     a_h[16], a_hf[64], a_main[32];
	char *argv[] = {"cyclictest", "-m", "-q", "--policy=fifo", a_p, a_i, a_d, a_a, "-t", "1",
			a_h, a_hf, a_main, NULL};
	int fd = mkstemp(path), status, ret;
	double s0 = jx_steal_ms(o->cpu);
	pid_t pid;

	if (fd < 0)
		return -errno;
	close(fd);
	snprintf(a_p, sizeof(a_p), "-p%d", o->priority);
	snprintf(a_i, sizeof(a_i), "-i%lld", (long long)o->interval_us);
	if (o->duration_ms % 1000 == 0)
		snprintf(a_d, sizeof(a_d), "-D%lld", (long long)(o->duration_ms / 1000));
	else
		snprintf(a_d, sizeof(a_d), "-l%lld",
			 (long long)(o->duration_ms * 1000 / o->interval_us));
	snprintf(a_a, sizeof(a_a), "-a%d", o->cpu);
	snprintf(a_h, sizeof(a_h), "-h%u", o->hist_us);
	snprintf(a_hf, sizeof(a_hf), "--histfile=%s", path);
	/* Its non-RT main thread off the measured CPU, as ours is. */
	snprintf(a_main, sizeof(a_main), "--mainaffinity=%d", o->cpu == 0 ? 1 : 0);
	pid = fork();
	if (pid == 0) {
		int null = open("/dev/null", O_WRONLY);

		if (null >= 0)
			dup2(null, 1);
		execvp(argv[0], argv);
		_exit(127);
	}
	if (pid < 0 || wait_cyclictest(pid, &status, tick, arg) < 0) {
		int e = pid < 0 ? errno : ECHILD;

		unlink(path);
		(void)aalr_cli_fail("cannot run cyclictest: %s", strerror(e));
		return -e;
	}
	if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
		aalr_cli_progress_end();
		(void)aalr_cli_fail("cyclictest failed (%s %d)%s",
			      WIFEXITED(status) ? "exit" : "signal",
			      WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status),
			      WIFEXITED(status) && WEXITSTATUS(status) == 127
				      ? ": not installed (Debian rt-tests; make deps)"
				      : "");
		unlink(path);
		return -EIO;
	}
	run->steal_ms = jx_steal_ms(o->cpu) - s0;
	ret = jx_read_histfile(path, &run->wake, &run->avg_us);
	unlink(path);
	if (ret < 0)
		(void)aalr_cli_fail("cannot read cyclictest's histogram file");
	return ret;
}

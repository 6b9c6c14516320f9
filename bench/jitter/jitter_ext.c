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
#include <sys/wait.h>
#include <unistd.h>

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

int jx_write_histfile(const char *path, const struct aalr_rt_hist_snap *s, double avg_us)
{
	FILE *f = fopen(path, "w");

	if (!f)
		return -errno;
	fprintf(f, "# Histogram\n");
	for (uint32_t i = 0; i < s->bins; i++)
		fprintf(f, "%06u %06" PRIu64 "\n", i, s->counts[i]);
	fprintf(f, "# Total: %09" PRIu64 "\n", s->samples - s->overflow);
	fprintf(f, "# Min Latencies: %05lld\n", (long long)(s->min_ns > 0 ? s->min_ns / 1000 : 0));
	fprintf(f, "# Avg Latencies: %05lld\n", (long long)(avg_us + 0.5));
	fprintf(f, "# Max Latencies: %05lld\n", (long long)(s->max_ns > 0 ? s->max_ns / 1000 : 0));
	fprintf(f, "# Histogram Overflows: %05" PRIu64 "\n", s->overflow);
	fprintf(f, "# Histogram Overflow at cycle number:\n# Thread 0:\n");
	return fclose(f) == 0 ? 0 : -errno;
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

int jx_cyclictest(const struct jitter_opts *o, struct jitter_run *run)
{
	char path[] = "/tmp/aalr-jitter-ct-XXXXXX", a_i[32], a_p[16], a_d[16], a_a[16],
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
	snprintf(a_d, sizeof(a_d), "-D%d", o->duration_s);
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
	if (pid < 0 || waitpid(pid, &status, 0) != pid) {
		unlink(path);
		return -ECHILD;
	}
	if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
		fprintf(stderr, "aalr-jitter: cyclictest failed (exit %d)%s\n",
			WIFEXITED(status) ? WEXITSTATUS(status) : -1,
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
		fprintf(stderr, "aalr-jitter: cannot read cyclictest's histogram\n");
	return ret;
}

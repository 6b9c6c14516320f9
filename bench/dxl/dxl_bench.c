/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxlbench: the DYNAMIXEL codec's packets per second, and one
 * servo-loop transaction (read 10 bytes of current/velocity/position, write
 * 4 bytes of goal position) over a pty to aalr-dxl-sim, p50/p99/max.
 * Failed cycles are figures too (a loaded machine times some out): they
 * are counted and printed, and fail the run only with --strict.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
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
#include "aalr_cli.h"
#include "aalr_err.h"
#include "aalr_time.h"

/* The cycle reads Present Current .. Present Position and writes the
 * position it read back as Goal Position. */
#define CYCLE_READ                                                                                 \
	(DXL_ADDR_PRESENT_POSITION + DXL_SIZE_PRESENT_POSITION - DXL_ADDR_PRESENT_CURRENT)
#define CYCLE_POSITION (DXL_ADDR_PRESENT_POSITION - DXL_ADDR_PRESENT_CURRENT)

static int cmp(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;

	return x < y ? -1 : x > y;
}

/* Build a 4-servo sync write, and parse a 10-byte status, @n times each. */
static void codec(long n, double *build_per_s, double *parse_per_s)
{
	static const uint8_t ids[4] = {1, 2, 3, 4};
	uint8_t data[16], buf[128], status[64], params[11] = {0};
	struct dxl_parser p;
	struct dxl_frame f;
	volatile unsigned sink = 0;
	int64_t t0;
	int len;
	bool got;

	for (int i = 0; i < 16; i++)
		data[i] = (uint8_t)(i * 37);
	t0 = aalr_mono_ns();
	for (long i = 0; i < n; i++) {
		data[0] = (uint8_t)i;
		sink += (unsigned)dxl_build_sync_write(buf, sizeof(buf), DXL_ADDR_GOAL_POSITION,
						       DXL_SIZE_GOAL_POSITION, ids, data, 4);
	}
	*build_per_s = n * 1e9 / (double)(aalr_mono_ns() - t0);
	for (int i = 1; i < 11; i++)
		params[i] = (uint8_t)(0xF0 + i);
	len = dxl_build(status, sizeof(status), 1, DXL_INST_STATUS, params, 11);
	dxl_parser_reset(&p);
	t0 = aalr_mono_ns();
	for (long i = 0; i < n; i++) {
		dxl_parser_feed(&p, status, (size_t)len, &f, &got);
		sink += f.nparams;
	}
	*parse_per_s = n * 1e9 / (double)(aalr_mono_ns() - t0);
	(void)sink;
}

/* How long the simulator may take to say it serves: an ASan build on a
 * loaded 2-core machine starts slowly. */
#define SIM_READY_MS 30000

/* p99 of fewer than 100 samples is the maximum; 10 M cycles are 80 MB of
 * samples and some minutes of pty traffic. */
#define CYCLES_MIN 100
#define CYCLES_MAX 10000000

static const struct aalr_cli_doc doc = {
	.summary = "DYNAMIXEL codec packets per second, and servo-loop round trips to aalr-dxl-sim",
	.usage = "[--cycles N] [--json] [--sim PATH] [--strict]",
	.options = "      --cycles N      servo-loop transactions to time (count, in [100, 10000000];\n"
		   "                      default 20000)\n"
		   "      --json          JSON Lines on stdout instead of the text, one object per\n"
		   "                      bench (default: text)\n"
		   "      --sim PATH      the simulator to run (an executable file; default:\n"
		   "                      aalr-dxl-sim in the directory of this program)\n"
		   "      --strict        any failed cycle makes the exit status 1 (default: failed\n"
		   "                      cycles are a figure, exit 0)\n",
	.example = "  aalr-dxlbench\n"
		   "  aalr-dxlbench --cycles 100000 --json\n",
	.notes = "A cycle reads 10 bytes from address 126 (Present Current, Velocity, Position) and\n"
		 "writes 4 to address 116 (Goal Position), return delay 0, through a pty to the\n"
		 "simulator, which serves servo 1 on /tmp/aalr-dxlbench-PID while the bench runs.\n"
		 "failed: cycles that timed out (5 ms past the wire time) or erred; a loaded machine\n"
		 "misses deadlines.\n"
		 "p50/p99/max: the round trip of one cycle, in us.\n"
		 "--json prints JSON Lines, two objects: {\"bench\":\"codec\",...} and\n"
		 "{\"bench\":\"cycle\",...}. A pty moves bytes at memory speed: on a U2D2 add the\n"
		 "wire time (10 us/byte at 1 Mbps) and the FTDI latency timer.\n",
};

/* aalr-dxl-sim next to this program (not next to argv[0], which need not
 * name a path when the program was found through PATH). */
static void default_sim(char out[PATH_MAX])
{
	char self[PATH_MAX - 16];
	ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
	char *slash;

	if (n <= 0) {
		snprintf(out, PATH_MAX, "aalr-dxl-sim");
		return;
	}
	self[n] = '\0';
	slash = strrchr(self, '/');
	if (slash)
		*slash = '\0';
	snprintf(out, PATH_MAX, "%s/aalr-dxl-sim", self);
}

/* @path is a file this process may execute; else the reason. [init] */
static int check_exec(const char *path, char *err, size_t errlen)
{
	struct stat st;

	if (stat(path, &st) != 0)
		return aalr_fail(err, errlen, -errno, "cannot run %s: %s", path, strerror(errno));
	if (!S_ISREG(st.st_mode))
		return aalr_fail(err, errlen, -EACCES, "cannot run %s: not a regular file", path);
	if (access(path, X_OK) != 0)
		return aalr_fail(err, errlen, -errno, "cannot run %s: %s", path, strerror(errno));
	return 0;
}

/* "exited with status 3", "was killed by signal 9 (Killed)". */
static void describe_status(int status, char *out, size_t len)
{
	if (WIFEXITED(status))
		snprintf(out, len, "exited with status %d", WEXITSTATUS(status));
	else if (WIFSIGNALED(status))
		snprintf(out, len, "was killed by signal %d (%s)", WTERMSIG(status),
			 strsignal(WTERMSIG(status)));
	else
		snprintf(out, len, "stopped (status 0x%x)", (unsigned)status);
}

static void stop_sim(pid_t pid)
{
	int status;

	kill(pid, SIGTERM);
	/* Bounded: a simulator that ignores SIGTERM for 5 s is killed. */
	for (int i = 0; i < 500; i++) {
		if (waitpid(pid, &status, WNOHANG) != 0)
			return;
		usleep(10000);
	}
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
}

/* Wait, up to SIM_READY_MS, for the simulator's "servo(s) on" line on @fd:
 * 0, -EPIPE (it closed its output, i.e. it is gone), -ETIMEDOUT. */
static int wait_ready(int fd)
{
	char buf[1024];
	size_t have = 0;
	int64_t deadline = aalr_mono_ns() + (int64_t)SIM_READY_MS * 1000000;

	for (;;) {
		struct pollfd p = {.fd = fd, .events = POLLIN};
		int64_t left_ms = (deadline - aalr_mono_ns()) / 1000000;
		ssize_t n;

		if (left_ms <= 0)
			return -ETIMEDOUT;
		if (poll(&p, 1, (int)left_ms) < 0) {
			if (errno == EINTR)
				continue;
			return -errno;
		}
		if (p.revents == 0)
			continue;
		n = read(fd, buf + have, sizeof(buf) - 1 - have);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			return -EPIPE;
		have += (size_t)n;
		buf[have] = '\0';
		if (strstr(buf, "servo(s) on"))
			return 0;
		/* Keep the tail: the line may arrive in pieces. */
		if (have > sizeof(buf) / 2) {
			memmove(buf, buf + have - 64, 64);
			have = 64;
		}
	}
}

/* Start @sim serving servo 1 on @link and wait until it says it serves.
 * The parent tells "could not start" (exec failed: the child sends errno
 * over a close-on-exec pipe, which a successful exec closes empty) from
 * "started and exited". 0 and *pid, or -errno with the reason. [init] */
static int start_sim(const char *sim, const char *link, pid_t *out, char *err, size_t errlen)
{
	int ex[2], so[2], e = 0, status, ret;
	char how[96];
	pid_t pid;
	ssize_t n;

	if (pipe2(ex, O_CLOEXEC) != 0)
		return aalr_fail(err, errlen, -errno, "pipe: %s", strerror(errno));
	if (pipe2(so, O_CLOEXEC) != 0) {
		e = errno;
		close(ex[0]);
		close(ex[1]);
		return aalr_fail(err, errlen, -e, "pipe: %s", strerror(e));
	}
	pid = fork();
	if (pid < 0) {
		e = errno;
		close(ex[0]);
		close(ex[1]);
		close(so[0]);
		close(so[1]);
		return aalr_fail(err, errlen, -e, "fork: %s", strerror(e));
	}
	if (pid == 0) {
		/* Async-signal-safe calls only. The simulator goes (and takes its
		 * link with it) when the bench does, whatever ends the bench. */
		prctl(PR_SET_PDEATHSIG, SIGTERM);
		if (dup2(so[1], STDOUT_FILENO) >= 0)
			execl(sim, sim, "--ids", "1", "--link", link, (char *)NULL);
		e = errno;
		/* A short write leaves the parent an empty pipe: it then reports
		 * exit status 127, still not a run. */
		n = write(ex[1], &e, sizeof(e));
		(void)n;
		_exit(127);
	}
	close(ex[1]);
	close(so[1]);
	do
		n = read(ex[0], &e, sizeof(e));
	while (n < 0 && errno == EINTR);
	close(ex[0]);
	if (n == (ssize_t)sizeof(e)) {
		close(so[0]);
		waitpid(pid, &status, 0);
		return aalr_fail(err, errlen, -e, "cannot run %s: %s", sim, strerror(e));
	}
	ret = wait_ready(so[0]);
	/* The simulator ignores SIGPIPE: its later lines may go nowhere. */
	close(so[0]);
	if (ret == 0) {
		*out = pid;
		return 0;
	}
	if (ret == -ETIMEDOUT) {
		stop_sim(pid);
		return aalr_fail(err, errlen, ret, "%s did not say it serves within %d s", sim,
				 SIM_READY_MS / 1000);
	}
	/* Its output closed: it is exiting; wait for it, bounded. */
	for (int i = 0; i < 500; i++) {
		if (waitpid(pid, &status, WNOHANG) == pid) {
			describe_status(status, how, sizeof(how));
			return aalr_fail(err, errlen, -ECHILD, "%s %s before it served %s", sim,
					 how, link);
		}
		usleep(10000);
	}
	stop_sim(pid);
	return aalr_fail(err, errlen, -EPIPE, "%s closed its output before it served %s", sim,
			 link);
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"cycles", required_argument, NULL, 'n'}, {"json", no_argument, NULL, 'j'},
		{"sim", required_argument, NULL, 's'},    {"strict", no_argument, NULL, 'S'},
		{"help", no_argument, NULL, 'h'},         {"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	struct dxl_link_config cfg = {.baud = 1000000};
	char sim[PATH_MAX], link[64], err[PATH_MAX + 128];
	long cycles = 20000, fails = 0;
	bool json = false, strict = false, sim_given = false;
	double bps, pps;
	struct dxl_bus *b;
	int64_t *rtt;
	uint8_t v[CYCLE_READ], zero = 0;
	pid_t pid = -1;
	int ch;

	aalr_cli_begin(argv[0]);
	opterr = 0;
	default_sim(sim);
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'n': {
			uint64_t n;

			if (aalr_cli_parse_u64("--cycles", optarg, CYCLES_MIN, CYCLES_MAX, &n, err,
					       sizeof(err)) != 0)
				return aalr_cli_usage("%s", err);
			cycles = (long)n;
			break;
		}
		case 'S': strict = true; break;
		case 'j': json = true; break;
		case 's':
			if (!optarg[0] || strlen(optarg) >= sizeof(sim))
				return aalr_cli_usage("--sim '%.64s': want the path of an executable",
						      optarg);
			snprintf(sim, sizeof(sim), "%s", optarg);
			sim_given = true;
			break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	/* A simulator that cannot run is known before any work. */
	if (check_exec(sim, err, sizeof(err)) != 0)
		return aalr_cli_usage("--sim: %s%s", err, sim_given ? "" : " (the default)");
	rtt = calloc((size_t)cycles, sizeof(*rtt));
	if (!rtt)
		return aalr_cli_fail("out of memory for %ld cycles", cycles);

	snprintf(link, sizeof(link), "/tmp/aalr-dxlbench-%d", (int)getpid());
	if (start_sim(sim, link, &pid, err, sizeof(err)) != 0) {
		free(rtt);
		return aalr_cli_fail("%s", err);
	}
	cfg.path = link;
	if (dxl_bus_open(&b, &cfg, NULL, err, sizeof(err)) < 0) {
		stop_sim(pid);
		free(rtt);
		return aalr_cli_fail("cannot reach %s on %s: %s", sim, link, err);
	}
	/* The simulator and the bus first: a run that cannot reach a servo
	 * fails before the codec's seconds. The simulator idles in a 1 ms
	 * poll meanwhile. */
	codec(2000000, &bps, &pps);
	/* Each figure when it is measured: a reader of a pipe need not wait
	 * for the cycles. */
	if (!json)
		printf("codec: build 4-servo sync write %.2f M/s, parse 10-byte status %.2f M/s\n",
		       bps / 1e6, pps / 1e6);
	/* The servo loop's settings: no return delay. */
	dxl_bus_write(b, 1, DXL_ADDR_RETURN_DELAY_TIME, &zero, DXL_SIZE_RETURN_DELAY_TIME);
	dxl_bus_set_timing(b, 0, 5000);
	for (long i = 0; i < cycles; i++) {
		int64_t t0 = aalr_mono_ns();

		if (dxl_bus_read(b, 1, DXL_ADDR_PRESENT_CURRENT, sizeof(v), v) != 0 ||
		    dxl_bus_write(b, 1, DXL_ADDR_GOAL_POSITION, v + CYCLE_POSITION,
				  DXL_SIZE_GOAL_POSITION) != 0)
			fails++;
		rtt[i] = aalr_mono_ns() - t0;
		if ((i & 1023) == 0)
			aalr_cli_progress("cycle %ld of %ld, %ld failed", i, cycles, fails);
	}
	aalr_cli_progress_end();
	qsort(rtt, (size_t)cycles, sizeof(*rtt), cmp);
	dxl_bus_close(b);
	stop_sim(pid);
	if (json) {
		printf("{\"bench\":\"codec\",\"build_sync_write_per_s\":%.0f,\"parse_status_per_s\":%.0f}\n",
		       bps, pps);
		printf("{\"bench\":\"cycle\",\"ipc\":\"pty\",\"read_bytes\":10,\"write_bytes\":4,"
		       "\"cycles\":%ld,\"failed\":%ld,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f}\n",
		       cycles, fails, rtt[cycles / 2] / 1e3, rtt[cycles * 99 / 100] / 1e3,
		       rtt[cycles - 1] / 1e3);
	} else {
		printf("servo-loop cycle over a pty to aalr-dxl-sim (read 126/10 + write 116/4, RDT 0): "
		       "%ld cycles, %ld failed, p50 %.1f us, p99 %.1f us, max %.1f us\n",
		       cycles, fails, rtt[cycles / 2] / 1e3, rtt[cycles * 99 / 100] / 1e3,
		       rtt[cycles - 1] / 1e3);
		printf("(a pty moves bytes at memory speed: on a U2D2 add the wire time, 10 us/byte at "
		       "1 Mbps, and the FTDI latency timer)\n");
	}
	free(rtt);
	ch = aalr_cli_close_out(stdout);
	if (ch != 0)
		return aalr_cli_fail("stdout: %s", strerror(-ch));
	/* A benchmark prints figures: a deadline missed on a busy machine is one
	 * of them, not a failure, unless asked. */
	return strict && fails ? 1 : 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxlbench: the DYNAMIXEL codec's packets per second, and one
 * servo-loop transaction (read 10 bytes of current/velocity/position, write
 * 4 bytes of goal position) over a pty to aalr-dxl-sim, p50/p99/max.
 * Failed cycles are figures too (a loaded machine times some out): they
 * are counted and printed, and fail the run only with --strict.
 */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <libgen.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "dxl.h"
#include "aalr_cli.h"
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

static pid_t start_sim(const char *sim, const char *link)
{
	struct stat st;
	pid_t pid = fork();

	if (pid == 0) {
		if (!freopen("/dev/null", "w", stdout))
			_exit(126);
		execl(sim, sim, "--ids", "1", "--link", link, (char *)NULL);
		_exit(127);
	}
	/* Up to 30 s: an ASan build on a loaded 2-core machine starts slowly. */
	for (int i = 0; i < 3000 && lstat(link, &st) != 0; i++) {
		int status;

		if (pid > 0 && waitpid(pid, &status, WNOHANG) == pid) {
			fprintf(stderr, "aalr-dxlbench: %s exited (status 0x%x) before making %s\n", sim,
				(unsigned)status, link);
			return -1;
		}
		usleep(10000);
	}
	return pid;
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"cycles", required_argument, NULL, 'n'}, {"json", no_argument, NULL, 'j'},
		{"sim", required_argument, NULL, 's'}, {"help", no_argument, NULL, 'h'},
		{"strict", no_argument, NULL, 'S'},
		{NULL, 0, NULL, 0},
	};
	struct dxl_link_config cfg = {.baud = 1000000};
	char sim[PATH_MAX], self[PATH_MAX], link[64], err[256];
	long cycles = 20000, fails = 0;
	bool json = false, strict = false;
	double bps, pps;
	struct dxl_bus *b;
	int64_t *rtt;
	uint8_t v[CYCLE_READ], zero = 0;
	pid_t pid;
	int ch;

	snprintf(self, sizeof(self), "%s", argv[0]);
	snprintf(sim, sizeof(sim), "%s/aalr-dxl-sim", dirname(self));
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (ch) {
		case 'n': {
			uint64_t n;

			if (aalr_cli_parse_u64("--cycles", optarg, 10, 100000000, &n, err,
					       sizeof(err)) != 0) {
				fprintf(stderr, "aalr-dxlbench: %s\n", err);
				return 2;
			}
			cycles = (long)n;
			break;
		}
		case 'S': strict = true; break;
		case 'j': json = true; break;
		case 's': snprintf(sim, sizeof(sim), "%s", optarg); break;
		case 'h':
			printf("usage: aalr-dxlbench [--cycles N] [--json] [--sim PATH] [--strict]\n"
			       "  failed cycles are a figure (a loaded machine misses deadlines);\n"
			       "  --strict makes any failed cycle exit 1\n");
			return 0;
		default: return 2;
		}
	}
	codec(2000000, &bps, &pps);
	snprintf(link, sizeof(link), "/tmp/aalr-dxlbench-%d", (int)getpid());
	pid = start_sim(sim, link);
	cfg.path = link;
	if (pid < 0 || dxl_bus_open(&b, &cfg, NULL, err, sizeof(err)) < 0) {
		fprintf(stderr, "aalr-dxlbench: cannot reach %s on %s: %s\n", sim, link,
			pid < 0 ? "the simulator did not start" : err);
		if (pid > 0) {
			kill(pid, SIGTERM);
			waitpid(pid, NULL, 0);
		}
		return 1;
	}
	/* The servo loop's settings: no return delay. */
	dxl_bus_write(b, 1, DXL_ADDR_RETURN_DELAY_TIME, &zero, DXL_SIZE_RETURN_DELAY_TIME);
	dxl_bus_set_timing(b, 0, 5000);
	rtt = calloc((size_t)cycles, sizeof(*rtt));
	if (!rtt) {
		fprintf(stderr, "aalr-dxlbench: out of memory for %ld cycles\n", cycles);
		dxl_bus_close(b);
		kill(pid, SIGTERM);
		waitpid(pid, NULL, 0);
		return 1;
	}
	for (long i = 0; i < cycles; i++) {
		int64_t t0 = aalr_mono_ns();

		if (dxl_bus_read(b, 1, DXL_ADDR_PRESENT_CURRENT, sizeof(v), v) != 0 ||
		    dxl_bus_write(b, 1, DXL_ADDR_GOAL_POSITION, v + CYCLE_POSITION,
				  DXL_SIZE_GOAL_POSITION) != 0)
			fails++;
		rtt[i] = aalr_mono_ns() - t0;
	}
	qsort(rtt, (size_t)cycles, sizeof(*rtt), cmp);
	dxl_bus_close(b);
	kill(pid, SIGTERM);
	waitpid(pid, NULL, 0);
	if (json) {
		printf("{\"bench\":\"codec\",\"build_sync_write_per_s\":%.0f,\"parse_status_per_s\":%.0f}\n",
		       bps, pps);
		printf("{\"bench\":\"cycle\",\"ipc\":\"pty\",\"read_bytes\":10,\"write_bytes\":4,"
		       "\"cycles\":%ld,\"failed\":%ld,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f}\n",
		       cycles, fails, rtt[cycles / 2] / 1e3, rtt[cycles * 99 / 100] / 1e3,
		       rtt[cycles - 1] / 1e3);
	} else {
		printf("codec: build 4-servo sync write %.2f M/s, parse 10-byte status %.2f M/s\n",
		       bps / 1e6, pps / 1e6);
		printf("servo-loop cycle over a pty to aalr-dxl-sim (read 126/10 + write 116/4, RDT 0): "
		       "%ld cycles, %ld failed, p50 %.1f us, p99 %.1f us, max %.1f us\n",
		       cycles, fails, rtt[cycles / 2] / 1e3, rtt[cycles * 99 / 100] / 1e3,
		       rtt[cycles - 1] / 1e3);
		printf("(a pty moves bytes at memory speed: on a U2D2 add the wire time, 10 us/byte at "
		       "1 Mbps, and the FTDI latency timer)\n");
	}
	free(rtt);
	/* A benchmark prints figures: a deadline missed on a busy machine is one
	 * of them, not a failure, unless asked. */
	return strict && fails ? 1 : 0;
}

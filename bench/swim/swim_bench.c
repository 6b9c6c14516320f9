/* SPDX-License-Identifier: MIT */
/*
 * aalr-swimbench: how fast the coupled plant model runs offline, on one core.
 *
 *   step:      one run of 120 deg / 1 Hz for 30 s simulated, best of --repeat,
 *              as ns per 1 ms step and simulated-to-wall ratio;
 *   protocol:  the paper's whole protocol, 7 amplitudes (60..120) x 8 frequencies
 *              (0.3..1.0 Hz) x offsets 0/10/20 x constant/accelerated (Profile
 *              Acceleration 100 = 2146 deg/s^2) x 5 repetitions x 30 s of
 *              swimming, timed end to end, with the best speed of each group.
 *
 *   aalr-swimbench [--quick] [--cpu N] [--repeat N] [--json]
 *
 * --quick: one repetition of 6 s runs (a smoke test; its figures mean little).
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <sched.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "aalr_time.h"
#include "swim.h"

static double now_s(void)
{
	return (double)aalr_mono_ns() * 1e-9;
}

static int run(const struct swim_config *c, int cycles, struct swim_result *r)
{
	const char *why = NULL;
	int ret = swim_run(c, &(struct swim_run_opts){.cycles = cycles}, r, &why);

	if (ret != 0)
		fprintf(stderr, "aalr-swimbench: %s\n", why ? why : "run failed");
	return ret;
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"quick", no_argument, NULL, 'q'},       {"cpu", required_argument, NULL, 'c'},
		{"repeat", required_argument, NULL, 'r'}, {"json", no_argument, NULL, 'j'},
		{"help", no_argument, NULL, 'h'},         {NULL, 0, NULL, 0},
	};
	bool quick = false, json = false;
	int cpu = -1, repeat = 5, ch;

	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		char *end;

		switch (ch) {
		case 'q': quick = true; break;
		case 'j': json = true; break;
		case 'c':
			cpu = (int)strtol(optarg, &end, 10);
			if (*end || cpu < 0 || cpu >= CPU_SETSIZE) {
				fprintf(stderr, "aalr-swimbench: --cpu %s: want a CPU number\n", optarg);
				return 2;
			}
			break;
		case 'r':
			repeat = (int)strtol(optarg, &end, 10);
			if (*end || repeat < 1 || repeat > 1000) {
				fprintf(stderr, "aalr-swimbench: --repeat %s: want 1..1000\n", optarg);
				return 2;
			}
			break;
		case 'h':
			printf("usage: aalr-swimbench [--quick] [--cpu N] [--repeat N] [--json]\n");
			return 0;
		default:
			fprintf(stderr, "usage: aalr-swimbench [--quick] [--cpu N] [--repeat N] [--json]\n");
			return 2;
		}
	}
	if (optind != argc) {
		fprintf(stderr, "aalr-swimbench: unexpected argument '%s'\n", argv[optind]);
		return 2;
	}
	if (cpu >= 0) {
		cpu_set_t set;

		CPU_ZERO(&set);
		CPU_SET(cpu, &set);
		if (sched_setaffinity(0, sizeof(set), &set) != 0) {
			fprintf(stderr, "aalr-swimbench: --cpu %d: %s\n", cpu, strerror(errno));
			return 1;
		}
	}

	/* one run, best of repeat */
	struct swim_config c;
	struct swim_result r;
	double best = INFINITY, secs = quick ? 6 : 30;

	swim_config_default(&c);
	for (int i = 0; i < (quick ? 1 : repeat); i++) {
		double t0 = now_s();

		if (run(&c, (int)secs, &r) != 0)
			return 1;
		best = fmin(best, now_s() - t0);
	}
	double steps = secs / c.dt_s, ns_step = best / steps * 1e9, ratio = secs / best;

	/* the protocol */
	static const double offs[3] = {0, 10, 20};
	const int reps = quick ? 1 : 5;
	double t0 = now_s(), simulated = 0;
	double group_best[3][2] = {{0}};
	int group_amp[3][2] = {{0}}, runs = 0;
	double group_f[3][2] = {{0}};

	for (int o = 0; o < 3; o++)
		for (int acc = 0; acc < 2; acc++)
			for (int a = 60; a <= 120; a += 10)
				for (int fi = 3; fi <= 10; fi++)
					for (int rep = 0; rep < reps; rep++) {
						double f = fi / 10.0;
						int cycles = (int)lround(secs * f);

						swim_config_default(&c);
						c.stroke.amplitude_deg = a;
						c.stroke.freq_hz = f;
						c.stroke.offset_deg = offs[o];
						c.stroke.accel_dps2 = acc ? stroke_accel_from_reg(100) : 0;
						if (run(&c, cycles < 2 ? 2 : cycles, &r) != 0)
							return 1;
						simulated += r.duration_s;
						runs++;
						if (r.mean_speed_mps > group_best[o][acc]) {
							group_best[o][acc] = r.mean_speed_mps;
							group_amp[o][acc] = a;
							group_f[o][acc] = f;
						}
					}
	double wall = now_s() - t0;

	if (json) {
		printf("{\"bench\":\"swim\",\"quick\":%s,\"dt_s\":%.4f,\"step_ns\":%.1f,\"ratio\":%.0f,"
		       "\"protocol\":{\"runs\":%d,\"simulated_s\":%.0f,\"wall_s\":%.3f,\"ratio\":%.0f,\"best\":[",
		       quick ? "true" : "false", c.dt_s, ns_step, ratio, runs, simulated, wall, simulated / wall);
		for (int o = 0; o < 3; o++)
			for (int acc = 0; acc < 2; acc++)
				printf("%s{\"offset_deg\":%.0f,\"accel_reg\":%d,\"amplitude_deg\":%d,\"freq_hz\":%.1f,"
				       "\"speed_mm_s\":%.1f}",
				       o || acc ? "," : "", offs[o], acc ? 100 : 0, group_amp[o][acc], group_f[o][acc],
				       group_best[o][acc] * 1e3);
		printf("]}}\n");
		return 0;
	}
	printf("coupled model, 1 ms steps, one thread%s\n", cpu >= 0 ? " pinned" : "");
	printf("  one run (120 deg, 1 Hz, %.0f s): best of %d %.3f ms: %.1f ns per step, %.0fx real time\n",
	       secs, quick ? 1 : repeat, best * 1e3, ns_step, ratio);
	printf("  protocol: %d runs (7 x 8 x 3 offsets x 2 x %d reps x %.0f s), %.0f s simulated in %.2f s wall: "
	       "%.0fx real time\n",
	       runs, reps, secs, simulated, wall, simulated / wall);
	for (int o = 0; o < 3; o++)
		for (int acc = 0; acc < 2; acc++)
			printf("  best, offset %2.0f, %s: %.1f mm/s at %d deg, %.1f Hz\n", offs[o],
			       acc ? "accel 100" : "constant ", group_best[o][acc] * 1e3, group_amp[o][acc],
			       group_f[o][acc]);
	return 0;
}

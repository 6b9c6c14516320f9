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
 * --help says the flags; the text output's step lines come before the
 * protocol's, each when it is measured.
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

#include "aalr_cli.h"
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
		aalr_cli_fail("the model refused a run: %s", why ? why : strerror(-ret));
	return ret;
}

static const struct aalr_cli_doc doc = {
	.summary = "how fast the coupled plant model (models/swim) runs offline, on one core",
	.usage = "[--quick] [--cpu N] [--repeat N] [--json]",
	.options = "      --quick         6 s runs and one repetition of the protocol (a smoke test; "
		   "its\n"
		   "                      figures mean little; default: 30 s runs, 5 repetitions)\n"
		   "      --cpu N         pin to CPU N (a CPU this process may use; default: not "
		   "pinned)\n"
		   "      --repeat N      time the one run N times and keep the best (count, in [1, "
		   "1000];\n"
		   "                      default 5, 1 with --quick)\n"
		   "      --json          one JSON object on stdout instead of the text (default: "
		   "text)\n",
	.example = "  aalr-swimbench --cpu 1\n"
		   "  aalr-swimbench --quick --json\n",
	.notes = "step: one run of 120 deg / 1 Hz for 30 s simulated, best of --repeat: ns per "
		 "1 ms step and\n"
		 "  simulated-to-wall ratio (printed as soon as measured).\n"
		 "protocol: 7 amplitudes (60..120 deg) x 8 frequencies (0.3..1.0 Hz) x offsets "
		 "0/10/20 deg\n"
		 "  x constant/accelerated (Profile Acceleration 100 = 2146 deg/s^2) x 5 "
		 "repetitions x 30 s\n"
		 "  of swimming, timed end to end, then the best mean speed (mm/s) of each "
		 "offset/profile\n"
		 "  group with the amplitude and frequency it was reached at.\n",
};

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"quick", no_argument, NULL, 'q'},        {"cpu", required_argument, NULL, 'c'},
		{"repeat", required_argument, NULL, 'r'}, {"json", no_argument, NULL, 'j'},
		{"help", no_argument, NULL, 'h'},         {"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	bool quick = false, json = false;
	int cpu = -1, repeat = -1, ch;
	char err[256];

	aalr_cli_begin(argv[0]);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'q': quick = true; break;
		case 'j': json = true; break;
		case 'c': {
			int64_t n;

			if (aalr_cli_parse_i64("--cpu", optarg, 0, CPU_SETSIZE - 1, &n, err,
					       sizeof(err)) != 0)
				return aalr_cli_usage("%s", err);
			cpu = (int)n;
			break;
		}
		case 'r': {
			uint64_t n;

			if (aalr_cli_parse_u64("--repeat", optarg, 1, 1000, &n, err, sizeof(err)) != 0)
				return aalr_cli_usage("%s", err);
			repeat = (int)n;
			break;
		}
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind != argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (cpu >= 0 && aalr_cli_check_cpu("--cpu", cpu, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	/* --quick shortens the runs; an explicit --repeat still counts. */
	if (repeat < 0)
		repeat = quick ? 1 : 5;
	if (cpu >= 0) {
		cpu_set_t set;

		CPU_ZERO(&set);
		CPU_SET(cpu, &set);
		if (sched_setaffinity(0, sizeof(set), &set) != 0)
			return aalr_cli_fail("--cpu %d: cannot pin: %s", cpu, strerror(errno));
	}

	/* one run, best of repeat */
	struct swim_config c;
	struct swim_result r;
	double best = INFINITY, secs = quick ? 6 : 30;

	swim_config_default(&c);
	for (int i = 0; i < repeat; i++) {
		double t0 = now_s();

		if (run(&c, (int)secs, &r) != 0)
			return 1;
		best = fmin(best, now_s() - t0);
	}
	double steps = secs / c.dt_s, ns_step = best / steps * 1e9, ratio = secs / best;

	/* The step figure now, not after the protocol's seconds: a reader of a
	 * pipe sees each line when it is done. */
	if (!json) {
		printf("coupled model, 1 ms steps, one thread%s\n", cpu >= 0 ? " pinned" : "");
		printf("  one run (120 deg, 1 Hz, %.0f s): best of %d %.3f ms: %.1f ns per step, %.0fx "
		       "real time\n",
		       secs, repeat, best * 1e3, ns_step, ratio);
	}

	/* the protocol */
	static const double offs[3] = {0, 10, 20};
	const int reps = quick ? 1 : 5, total = 3 * 2 * 7 * 8 * reps;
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
						if (runs % 16 == 0)
							aalr_cli_progress("protocol: run %d of %d", runs,
									  total);
						if (r.mean_speed_mps > group_best[o][acc]) {
							group_best[o][acc] = r.mean_speed_mps;
							group_amp[o][acc] = a;
							group_f[o][acc] = f;
						}
					}
	double wall = now_s() - t0;

	aalr_cli_progress_end();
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
	} else {
		printf("  protocol: %d runs (7 x 8 x 3 offsets x 2 x %d reps x %.0f s), %.0f s simulated in "
		       "%.2f s wall: %.0fx real time\n",
		       runs, reps, secs, simulated, wall, simulated / wall);
		for (int o = 0; o < 3; o++)
			for (int acc = 0; acc < 2; acc++)
				printf("  best, offset %2.0f, %s: %.1f mm/s at %d deg, %.1f Hz\n", offs[o],
				       acc ? "accel 100" : "constant ", group_best[o][acc] * 1e3,
				       group_amp[o][acc], group_f[o][acc]);
	}
	ch = aalr_cli_close_out(stdout);
	if (ch != 0)
		return aalr_cli_fail("stdout: %s", strerror(-ch));
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* The supervisor's trial lines, read back, and the paper's speeds beside them. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "simrun_internal.h"

/* The number after " KEY=" in @line; 0 or -EINVAL. */
static int field(const char *line, const char *key, double *out)
{
	char want[40];
	const char *p;
	char *end;

	snprintf(want, sizeof(want), " %s=", key);
	p = strstr(line, want);
	if (!p)
		return -EINVAL;
	p += strlen(want);
	*out = strtod(p, &end);
	return end == p ? -EINVAL : 0;
}

/* " sweep=K/N sweep_left_s=S", or none of it. */
static int sweep_parse(const char *line, struct simrun_trial *t)
{
	const char *p = strstr(line, " sweep=");
	unsigned long k, n;
	char *end;

	t->sweep_k = t->sweep_n = 0;
	t->sweep_left_s = 0;
	if (!p)
		return 0;
	p += strlen(" sweep=");
	k = strtoul(p, &end, 10);
	if (end == p || *end != '/')
		return -EINVAL;
	p = end + 1;
	n = strtoul(p, &end, 10);
	if (end == p || !(k >= 1 && k <= n && n <= 1000000) ||
	    field(line, "sweep_left_s", &t->sweep_left_s) ||
	    !(t->sweep_left_s >= 0 && t->sweep_left_s < 1e9))
		return -EINVAL;
	t->sweep_k = (unsigned)k;
	t->sweep_n = (unsigned)n;
	return 0;
}

int simrun__trial_parse(const char *line, struct simrun_trial *t)
{
	const char *p = strstr(line, "trial: trial ");
	double index, faults;
	char *end;

	if (!p)
		return -EINVAL;
	index = strtod(p + strlen("trial: trial "), &end);
	if (end == p + strlen("trial: trial ") || !(index >= 0 && index < 1e9))
		return -EINVAL;
	if (field(line, "amplitude_deg", &t->amplitude_deg) || field(line, "freq_hz", &t->freq_hz) ||
	    field(line, "accel_dps2", &t->accel_dps2) || field(line, "offset_deg", &t->offset_deg) ||
	    field(line, "speed_truth_mm_s", &t->speed_truth_mm_s) ||
	    field(line, "speed_pred_mm_s", &t->speed_pred_mm_s) || field(line, "faults", &faults) ||
	    !(faults >= 0 && faults < 1e9))
		return -EINVAL;
	t->index = (unsigned)index;
	t->faults = (unsigned)faults;
	return sweep_parse(line, t);
}

static bool near(double a, double b, double tol)
{
	return fabs(a - b) <= tol;
}

/*
 * Hu et al. §IV-A (Fig. 9): the baseline 60 deg / 0.3 Hz (13 mm/s); the best
 * of the constant-speed grid, 120 deg / 1.0 Hz (42); the best accelerated,
 * 110 deg / 1.0 Hz at alpha = 100 (the Profile Acceleration register: 2145.77
 * deg/s^2; 46); the best with an offset, 110 deg / 1.0 Hz / 20 deg (77).
 * An accel within one register step (21.46 deg/s^2) counts as the same.
 */
double simrun__trial_paper_mm_s(const struct simrun_trial *t)
{
	static const struct {
		double amplitude_deg, freq_hz, accel_dps2, offset_deg, mm_s;
	} paper[] = {
		{60, 0.3, 0, 0, 13},
		{120, 1.0, 0, 0, 42},
		{110, 1.0, 2145.77, 0, 46},
		{110, 1.0, 0, 20, 77},
	};

	for (size_t i = 0; i < sizeof(paper) / sizeof(paper[0]); i++)
		if (near(t->amplitude_deg, paper[i].amplitude_deg, 0.05) &&
		    near(t->freq_hz, paper[i].freq_hz, 0.005) &&
		    near(t->accel_dps2, paper[i].accel_dps2, 21.4) &&
		    near(t->offset_deg, paper[i].offset_deg, 0.05))
			return paper[i].mm_s;
	return NAN;
}

void simrun__trial_row(const struct simrun_trial *t, char *buf, size_t len)
{
	double paper = simrun__trial_paper_mm_s(t);
	char p[32] = "", sw[64] = "";

	if (isfinite(paper))
		snprintf(p, sizeof(p), ", paper %.0f", paper);
	if (t->sweep_n)
		snprintf(sw, sizeof(sw), " [sweep %u of %u, about %.0f s left]", t->sweep_k,
			 t->sweep_n, t->sweep_left_s);
	snprintf(buf, len,
		 "trial %u: %g deg, %.2f Hz, accel %g deg/s^2, offset %g deg: %.1f mm/s "
		 "(model %.1f%s)%s%s",
		 t->index, t->amplitude_deg, t->freq_hz, t->accel_dps2, t->offset_deg,
		 t->speed_truth_mm_s, t->speed_pred_mm_s, p,
		 t->faults ? ", FAULTED" : "", sw);
}

void simrun__trial_table(const struct simrun_trial *t, size_t n, FILE *f)
{
	fprintf(f, "Mean swim speed per trial (truth: aalr-sim's body; model: models/swim on the\n"
		   "trial's own servo angles; paper: Hu et al. Fig. 9 where it reports the point)\n");
	fprintf(f, "%5s %9s %7s %10s %8s %10s %10s %10s %6s\n", "trial", "amp_deg", "freq_Hz",
		"accel_d/s2", "off_deg", "truth_mm/s", "model_mm/s", "paper_mm/s", "faults");
	for (size_t i = 0; i < n; i++) {
		double paper = simrun__trial_paper_mm_s(&t[i]);
		char p[16] = "-";

		if (isfinite(paper))
			snprintf(p, sizeof(p), "%.0f", paper);
		fprintf(f, "%5u %9g %7.2f %10g %8g %10.1f %10.1f %10s %6u\n", t[i].index,
			t[i].amplitude_deg, t[i].freq_hz, t[i].accel_dps2, t[i].offset_deg,
			t[i].speed_truth_mm_s, t[i].speed_pred_mm_s, p, t[i].faults);
	}
}

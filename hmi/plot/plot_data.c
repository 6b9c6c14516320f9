/* SPDX-License-Identifier: MIT */
/*
 * The run's numbers: trials.csv into memory (a few hundred rows at most),
 * telemetry.csv streamed once into gnuplot data files (it may hold hours
 * at 250 Hz), the latency histogram in 1 us bins.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "plot_internal.h"

static const char *const trial_cols[] = {
	"index",      "amplitude_deg", "freq_hz",	   "accel_dps2",      "offset_deg",
	"seq_first", "seq_last",      "speed_truth_mm_s", "speed_pred_mm_s",
};
#define N_TRIAL_COLS (sizeof(trial_cols) / sizeof(trial_cols[0]))

static int need_col(const struct plot__csv *c, const char *path, const char *name, int *col,
		    char *err, size_t errlen)
{
	*col = plot__csv_col(c, name);
	if (*col < 0)
		return aalr_fail(err, errlen, -EINVAL, "%s: no column '%s'", path, name);
	return 0;
}

int plot__trials_read(const char *path, struct plot__trials *t, char *err, size_t errlen)
{
	struct plot__csv c;
	int cols[N_TRIAL_COLS], ret;
	double v[N_TRIAL_COLS];
	size_t cap = 0;

	*t = (struct plot__trials){0};
	ret = plot__csv_open(&c, path, err, errlen);
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < N_TRIAL_COLS; i++) {
		ret = need_col(&c, path, trial_cols[i], &cols[i], err, errlen);
		if (ret < 0)
			goto out;
	}
	while ((ret = plot__csv_next(&c, cols, N_TRIAL_COLS, v)) == 1) {
		struct plot__trial *tr;

		if (!isfinite(v[0])) {
			c.bad++; /* a row without its index is not a trial */
			continue;
		}
		if (t->n == cap) {
			size_t ncap = cap ? 2 * cap : 32;
			struct plot__trial *nv = realloc(t->v, ncap * sizeof(*nv));

			if (!nv) {
				ret = aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
				goto out;
			}
			t->v = nv;
			cap = ncap;
		}
		tr = &t->v[t->n++];
		*tr = (struct plot__trial){v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]};
	}
	if (ret < 0)
		aalr_fail(err, errlen, ret, "%s: %s", path, strerror(-ret));
out:
	t->bad = c.bad;
	plot__csv_close(&c);
	if (ret < 0)
		plot__trials_free(t);
	return ret < 0 ? ret : 0;
}

void plot__trials_free(struct plot__trials *t)
{
	free(t->v);
	t->v = NULL;
	t->n = 0;
}

bool plot__trial_plain(const struct plot__trial *t)
{
	return !(t->accel_dps2 > 0) && !(fabs(t->offset_deg) > 0);
}

void plot__hist_free(struct plot__hist *h)
{
	free(h->counts);
	*h = (struct plot__hist){0};
}

int plot__hist_add(struct plot__hist *h, uint64_t us, uint64_t n)
{
	if (us > PLOT__HIST_MAX_US) {
		h->overflow += n;
		h->samples += n;
		return 0;
	}
	if (us >= h->bins) {
		size_t nb = h->bins ? h->bins : 256;
		uint64_t *nc;

		while (nb <= us)
			nb *= 2;
		nc = realloc(h->counts, nb * sizeof(*nc));
		if (!nc)
			return -ENOMEM;
		memset(nc + h->bins, 0, (nb - h->bins) * sizeof(*nc));
		h->counts = nc;
		h->bins = nb;
	}
	h->counts[us] += n;
	h->samples += n;
	return 0;
}

uint64_t plot__hist_quantile_us(const struct plot__hist *h, double q)
{
	uint64_t in_bins = h->samples - h->overflow, need, sum = 0;

	if (in_bins == 0)
		return 0;
	need = (uint64_t)ceil(q * (double)in_bins);
	for (size_t i = 0; i < h->bins; i++) {
		sum += h->counts[i];
		if (sum >= need && sum > 0)
			return i;
	}
	return h->bins ? h->bins - 1 : 0;
}

/* The telemetry columns we read, resolved from the header. */
struct tel_cols {
	unsigned n_zones, n_arms;
	int col[3 + 3 * PLOT__MAX_SERIES + 2 * PLOT__MAX_SERIES];
	size_t n;
};

enum { C_SEQ = 0, C_T = 1, C_LAT = 2, C_ZONE = 3 };
#define C_ARM (C_ZONE + 3 * PLOT__MAX_SERIES)

static int tel_columns(const struct plot__csv *c, const char *path, struct tel_cols *tc,
		       char *err, size_t errlen)
{
	static const char *const fixed[] = {"seq", "t_mono_s", "wake_latency_ns"};
	static const char *const zone[] = {"temp_degC", "target_degC", "duty_permille"};
	static const char *const arm[] = {"goal_deg", "present_deg"};
	char name[64];
	int ret;

	*tc = (struct tel_cols){.n = sizeof(tc->col) / sizeof(tc->col[0])};
	for (size_t i = 0; i < tc->n; i++)
		tc->col[i] = -1;
	for (unsigned i = 0; i < 3; i++)
		if ((ret = need_col(c, path, fixed[i], &tc->col[i], err, errlen)) < 0)
			return ret;
	/* Zones and arms are the ones the header has, counted from 1. */
	for (unsigned z = 0; z < PLOT__MAX_SERIES; z++) {
		snprintf(name, sizeof(name), "zone%u_temp_degC", z + 1);
		if (plot__csv_col(c, name) < 0)
			break;
		for (unsigned k = 0; k < 3; k++) {
			snprintf(name, sizeof(name), "zone%u_%s", z + 1, zone[k]);
			if ((ret = need_col(c, path, name, &tc->col[C_ZONE + 3 * z + k], err,
					    errlen)) < 0)
				return ret;
		}
		tc->n_zones++;
	}
	for (unsigned a = 0; a < PLOT__MAX_SERIES; a++) {
		snprintf(name, sizeof(name), "arm%u_present_deg", a + 1);
		if (plot__csv_col(c, name) < 0)
			break;
		for (unsigned k = 0; k < 2; k++) {
			snprintf(name, sizeof(name), "arm%u_%s", a + 1, arm[k]);
			if ((ret = need_col(c, path, name, &tc->col[C_ARM + 2 * a + k], err,
					    errlen)) < 0)
				return ret;
		}
		tc->n_arms++;
	}
	return 0;
}

static void put_num(FILE *f, double v)
{
	if (isfinite(v))
		fprintf(f, " %.9g", v);
	else
		fputs(" NaN", f);
}

static void lo_hi(double v, double *lo, double *hi)
{
	if (!isfinite(v))
		return;
	if (!(v >= *lo))
		*lo = v;
	if (!(v <= *hi))
		*hi = v;
}

static void thermal_row(FILE *f, const struct tel_cols *tc, const double *v, struct plot__tel *o)
{
	fprintf(f, "%.6f", v[C_T] - o->t0_s);
	for (unsigned z = 0; z < tc->n_zones; z++) {
		const double *zv = &v[C_ZONE + 3 * z];

		put_num(f, zv[0]);
		put_num(f, zv[1]);
		put_num(f, zv[2] / 10.0);
		lo_hi(zv[0], &o->temp_lo, &o->temp_hi);
		lo_hi(zv[1], &o->temp_lo, &o->temp_hi);
		if (isfinite(zv[2]) && !(zv[2] / 10.0 <= o->duty_hi))
			o->duty_hi = zv[2] / 10.0;
	}
	fputc('\n', f);
	o->thermal_points++;
}

static void track_row(FILE *f, const struct tel_cols *tc, const double *v, double t0,
		      struct plot__tel *o)
{
	fprintf(f, "%.6f", v[C_T] - t0);
	for (unsigned a = 0; a < tc->n_arms; a++) {
		put_num(f, v[C_ARM + 2 * a]);
		put_num(f, v[C_ARM + 2 * a + 1]);
		lo_hi(v[C_ARM + 2 * a], &o->track_lo, &o->track_hi);
		lo_hi(v[C_ARM + 2 * a + 1], &o->track_lo, &o->track_hi);
	}
	fputc('\n', f);
	o->track_points++;
	o->track_span_s = v[C_T] - t0;
}

int plot__tel_read(const char *path, FILE *thermal, FILE *tracking,
		   const struct plot__trial *track, bool no_hist, struct plot__tel *o,
		   char *err, size_t errlen)
{
	struct plot__csv c;
	struct tel_cols tc;
	double v[sizeof(tc.col) / sizeof(tc.col[0])], last_thermal = NAN, track_t0 = NAN;
	int ret;

	*o = (struct plot__tel){.t0_s = NAN, .temp_lo = NAN, .temp_hi = NAN,
				.track_lo = NAN, .track_hi = NAN};
	ret = plot__csv_open(&c, path, err, errlen);
	if (ret < 0)
		return ret;
	ret = tel_columns(&c, path, &tc, err, errlen);
	if (ret < 0)
		goto out;
	o->n_zones = tc.n_zones;
	o->n_arms = tc.n_arms;
	while ((ret = plot__csv_next(&c, tc.col, tc.n, v)) == 1) {
		if (!isfinite(v[C_SEQ]) || !isfinite(v[C_T])) {
			c.bad++;
			c.rows--;
			continue;
		}
		if (!isfinite(o->t0_s))
			o->t0_s = v[C_T];
		o->t_end_s = v[C_T];
		if (!no_hist && isfinite(v[C_LAT]) && v[C_LAT] >= 0 &&
		    plot__hist_add(&o->hist, (uint64_t)(v[C_LAT] / 1000.0), 1) < 0) {
			ret = aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
			goto out;
		}
		if (tc.n_zones && thermal &&
		    !(v[C_T] - last_thermal < PLOT__THERMAL_STEP_S)) {
			thermal_row(thermal, &tc, v, o);
			last_thermal = v[C_T];
		}
		if (track && tracking && tc.n_arms && v[C_SEQ] >= track->seq_first &&
		    v[C_SEQ] <= track->seq_last) {
			if (!isfinite(track_t0))
				track_t0 = v[C_T];
			track_row(tracking, &tc, v, track_t0, o);
		}
	}
	if (ret < 0)
		aalr_fail(err, errlen, ret, "%s: %s", path, strerror(-ret));
	else if ((thermal && ferror(thermal)) || (tracking && ferror(tracking)))
		ret = aalr_fail(err, errlen, -EIO, "cannot write the plot data (disk full?)");
out:
	o->rows = c.rows;
	o->bad = c.bad;
	plot__csv_close(&c);
	if (ret < 0)
		plot__hist_free(&o->hist);
	return ret < 0 ? ret : 0;
}

/* "# Key: value" of cyclictest's summary. */
static bool summary(const char *line, const char *key, long long *out)
{
	size_t n = strlen(key);

	return strncmp(line, key, n) == 0 && sscanf(line + n, " %lld", out) == 1;
}

int plot__histfile_read(const char *path, struct plot__hist *h, char *err, size_t errlen)
{
	char line[4096];
	long long v, total = -1, over = 0;
	unsigned long bin;
	unsigned long long count;
	FILE *f = fopen(path, "r");
	int ret = 0;

	*h = (struct plot__hist){0};
	if (!f)
		return aalr_fail(err, errlen, -errno, "--histfile %s: %s", path, strerror(errno));
	while (fgets(line, sizeof(line), f)) {
		if (line[0] == '#') {
			if (summary(line, "# Total:", &v))
				total = v;
			else if (summary(line, "# Histogram Overflows:", &v))
				over = v;
			continue;
		}
		/* "%06d %06lu": one count column per thread; the first is plotted. */
		if (sscanf(line, "%lu %llu", &bin, &count) != 2 || bin > 10000000ul)
			continue;
		if (count > 0 && (ret = plot__hist_add(h, bin, count)) < 0)
			break;
	}
	fclose(f);
	if (ret < 0) {
		plot__hist_free(h);
		return aalr_fail(err, errlen, ret, "--histfile %s: out of memory", path);
	}
	if (total < 0) {
		plot__hist_free(h);
		return aalr_fail(err, errlen, -EINVAL,
				 "--histfile %s: no '# Total:' line (not a cyclictest histogram)",
				 path);
	}
	h->overflow = over > 0 ? (uint64_t)over : 0;
	h->samples += h->overflow;
	return 0;
}

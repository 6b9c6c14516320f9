/* SPDX-License-Identifier: MIT */
/*
 * The figures: each writes its data and a gnuplot script into the job's
 * temporary folder and runs gnuplot once. Ranges are computed here (not
 * autoscaled) and the plot area is fixed, so where a point lands follows
 * from the data alone.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "plot_internal.h"

const struct plot__frame plot__frame_main = {0.09, 0.74, 0.11, 0.90};
const struct plot__frame plot__frame_temp = {0.09, 0.74, 0.42, 0.90};
const struct plot__frame plot__frame_duty = {0.09, 0.74, 0.09, 0.32};

const char *plot__colour(unsigned i)
{
	static const char *const c[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
					"#9467bd", "#8c564b", "#e377c2", "#17becf"};

	return c[i % (sizeof(c) / sizeof(c[0]))];
}

void plot__range(double lo, double hi, double *a, double *b)
{
	if (!isfinite(lo) || !isfinite(hi) || !(lo <= hi)) {
		*a = 0;
		*b = 1;
	} else if (hi - lo < 1e-9) {
		*a = lo - 1;
		*b = hi + 1;
	} else {
		*a = lo - 0.05 * (hi - lo);
		*b = hi + 0.05 * (hi - lo);
	}
}

static void set_frame(FILE *f, const struct plot__frame *fr)
{
	fprintf(f,
		"set lmargin at screen %g\nset rmargin at screen %g\n"
		"set bmargin at screen %g\nset tmargin at screen %g\n",
		fr->l, fr->r, fr->b, fr->t);
}

/* A script in the job's folder, its prelude written: the PNG of @name. */
static FILE *script_begin(const struct plot__job *j, const char *name, struct plot__result *r,
			  char *gp, size_t gplen)
{
	FILE *f;

	snprintf(gp, gplen, "%s/%s.gp", j->tmpdir, name);
	snprintf(r->png, sizeof(r->png), "%s/%s.png", j->outdir, name);
	f = fopen(gp, "w");
	if (!f)
		return NULL;
	fprintf(f, "set terminal png size %u,%u truecolor noenhanced\nset output ", j->width,
		j->height);
	plot__gp_quote(f, r->png);
	fprintf(f, "\nset datafile missing 'NaN'\nset grid\n"
		   "set key at screen %g, screen %g left top Left reverse\n",
		plot__frame_main.r + 0.02, plot__frame_main.t);
	set_frame(f, &plot__frame_main);
	return f;
}

/* Close the script and run it: 1 (a PNG), or -errno with r->what. */
static int script_run(const struct plot__job *j, FILE *f, const char *gp, struct plot__result *r)
{
	char err_path[4200], err[300];
	int ret;

	if (fclose(f) != 0)
		return aalr_fail(r->what, sizeof(r->what), -EIO, "%s: cannot write it", gp);
	snprintf(err_path, sizeof(err_path), "%s/gnuplot.err", j->tmpdir);
	ret = plot__gp_run(gp, err_path, PLOT__GP_TIMEOUT_MS, err, sizeof(err));
	if (ret < 0)
		return aalr_fail(r->what, sizeof(r->what), ret, "%s", err);
	return 1;
}

static FILE *data_open(const struct plot__job *j, const char *name, char *path, size_t len)
{
	snprintf(path, len, "%s/%s", j->tmpdir, name);
	return fopen(path, "w");
}

/* A figure whose files cannot be made: -EIO with the temp dir named. */
static int no_write(struct plot__result *r, const struct plot__job *j)
{
	return aalr_fail(r->what, sizeof(r->what), -EIO, "cannot write in %s", j->tmpdir);
}

/* A figure's data file NAME.dat and its script, both or neither: 0, or
 * no_write()'s -EIO with nothing left open. */
static int fig_open(const struct plot__job *j, const char *name, struct plot__result *r,
		    char *data, size_t dlen, char *gp, size_t glen, FILE **d, FILE **f)
{
	char dat[64];

	snprintf(dat, sizeof(dat), "%s.dat", name);
	*d = data_open(j, dat, data, dlen);
	*f = *d ? script_begin(j, name, r, gp, glen) : NULL;
	if (*f)
		return 0;
	if (*d)
		fclose(*d);
	*d = NULL;
	return no_write(r, j);
}

static void title(FILE *f, const char *what, const struct plot__job *j)
{
	char t[512];

	snprintf(t, sizeof(t), "%s (%s)", what, j->run_name);
	fputs("set title ", f);
	plot__gp_quote(f, t);
	fputc('\n', f);
}

static void ranges(FILE *f, double xlo, double xhi, double ylo, double yhi)
{
	double a, b, c, d;

	plot__range(xlo, xhi, &a, &b);
	plot__range(ylo, yhi, &c, &d);
	fprintf(f, "set xrange [%.9g:%.9g]\nset yrange [%.9g:%.9g]\n", a, b, c, d);
}

static void put(FILE *f, double v)
{
	if (isfinite(v))
		fprintf(f, " %.9g", v);
	else
		fputs(" NaN", f);
}

static int by_freq(const void *a, const void *b)
{
	const struct plot__trial *x = *(const struct plot__trial *const *)a;
	const struct plot__trial *y = *(const struct plot__trial *const *)b;

	return (x->freq_hz > y->freq_hz) - (x->freq_hz < y->freq_hz);
}

static int by_offset(const void *a, const void *b)
{
	const struct plot__trial *x = *(const struct plot__trial *const *)a;
	const struct plot__trial *y = *(const struct plot__trial *const *)b;

	return (x->offset_deg > y->offset_deg) - (x->offset_deg < y->offset_deg);
}

static bool has_speed(const struct plot__trial *t)
{
	return isfinite(t->truth_mm_s) || isfinite(t->pred_mm_s);
}

static void speed_lo_hi(const struct plot__trial *t, double *lo, double *hi)
{
	const double v[] = {t->truth_mm_s, t->pred_mm_s};

	for (int i = 0; i < 2; i++) {
		if (isfinite(v[i]) && v[i] < *lo)
			*lo = v[i];
		if (isfinite(v[i]) && v[i] > *hi)
			*hi = v[i];
	}
}

/* One series: the trials @sel, @n of them, in @f as "x truth pred" rows. */
static void block(FILE *f, const struct plot__trial **sel, size_t n, bool x_offset)
{
	for (size_t i = 0; i < n; i++) {
		put(f, x_offset ? sel[i]->offset_deg : sel[i]->freq_hz);
		put(f, sel[i]->truth_mm_s);
		put(f, sel[i]->pred_mm_s);
		fputc('\n', f);
	}
	fputs("\n\n", f);
}

/* The two lines (simulator, model) of series @k of @data. */
static void series(FILE *f, const char *data, unsigned k, const char *name, bool first)
{
	fputs(first ? "plot " : ", \\\n     ", f);
	plot__gp_quote(f, data);
	fprintf(f, " index %u using 1:2 with linespoints lw 2 pt 7 ps 1.5 lc rgb '%s' title ", k,
		plot__colour(k));
	fprintf(f, "'%s, simulator', \\\n     '' index %u using 1:3 with linespoints lw 1 dt 2 pt 6 "
		   "ps 1.5 lc rgb '%s' title '%s, model'",
		name, k, plot__colour(k), name);
}

int plot__fig_speed(const struct plot__job *j, const struct plot__trials *t,
		    struct plot__result *r)
{
	const struct plot__trial **sel = calloc(t->n + 1, sizeof(*sel));
	double amps[64], xlo = INFINITY, xhi = -INFINITY, ylo = 0, yhi = -INFINITY;
	char gp[4200], data[4200], name[64];
	size_t n_amps = 0, used = 0;
	FILE *f, *d;
	int ret;

	if (!sel)
		return aalr_fail(r->what, sizeof(r->what), -ENOMEM, "out of memory");
	for (size_t i = 0; i < t->n; i++) {
		const struct plot__trial *tr = &t->v[i];
		size_t a = 0;

		if (!plot__trial_plain(tr) || !has_speed(tr) || !isfinite(tr->amplitude_deg))
			continue;
		while (a < n_amps && amps[a] != tr->amplitude_deg)
			a++;
		if (a == n_amps && n_amps < sizeof(amps) / sizeof(amps[0]))
			amps[n_amps++] = tr->amplitude_deg;
	}
	if (n_amps == 0) {
		free(sel);
		snprintf(r->what, sizeof(r->what), "%s",
			 t->n ? "no constant-speed trials without an offset"
			      : "no trials in trials.csv");
		return 0;
	}
	if (fig_open(j, "speed_vs_freq", r, data, sizeof(data), gp, sizeof(gp), &d, &f) != 0) {
		free(sel);
		return -EIO;
	}
	title(f, "swim speed vs stroke frequency, per amplitude", j);
	fputs("set xlabel 'stroke frequency (Hz)'\nset ylabel 'mean swim speed (mm/s)'\n", f);
	for (size_t a = 0; a < n_amps; a++) {
		size_t n = 0;

		for (size_t i = 0; i < t->n; i++) {
			const struct plot__trial *tr = &t->v[i];

			if (plot__trial_plain(tr) && has_speed(tr) && tr->amplitude_deg == amps[a]) {
				sel[n++] = tr;
				xlo = fmin(xlo, tr->freq_hz);
				xhi = fmax(xhi, tr->freq_hz);
				speed_lo_hi(tr, &ylo, &yhi);
			}
		}
		qsort(sel, n, sizeof(*sel), by_freq);
		block(d, sel, n, false);
		used += n;
	}
	ranges(f, xlo, xhi, ylo, yhi);
	for (size_t a = 0; a < n_amps; a++) {
		snprintf(name, sizeof(name), "%g deg", amps[a]);
		series(f, data, (unsigned)a, name, a == 0);
	}
	fputc('\n', f);
	free(sel);
	if (fclose(d) != 0) {
		fclose(f);
		return aalr_fail(r->what, sizeof(r->what), -EIO, "%s: cannot write it", data);
	}
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "swim speed vs stroke frequency, %zu amplitude%s, %zu trial%s "
			 "(simulator and model)",
			 n_amps, n_amps == 1 ? "" : "s", used, used == 1 ? "" : "s");
	return ret;
}

static bool same_stroke(const struct plot__trial *a, const struct plot__trial *b)
{
	return a->amplitude_deg == b->amplitude_deg && a->freq_hz == b->freq_hz;
}

int plot__fig_offset(const struct plot__job *j, const struct plot__trials *t,
		     struct plot__result *r)
{
	const struct plot__trial **sel = calloc(t->n + 1, sizeof(*sel));
	const struct plot__trial *keys[PLOT__MAX_SERIES];
	double xlo = INFINITY, xhi = -INFINITY, ylo = 0, yhi = -INFINITY;
	char gp[4200], data[4200], name[64];
	size_t n_keys = 0, used = 0;
	FILE *f, *d;
	int ret;

	if (!sel)
		return aalr_fail(r->what, sizeof(r->what), -ENOMEM, "out of memory");
	for (size_t i = 0; i < t->n; i++) {
		const struct plot__trial *tr = &t->v[i];
		size_t k = 0;

		if (tr->accel_dps2 > 0 || !(fabs(tr->offset_deg) > 0) || !has_speed(tr))
			continue;
		while (k < n_keys && !same_stroke(keys[k], tr))
			k++;
		if (k == n_keys && n_keys < PLOT__MAX_SERIES)
			keys[n_keys++] = tr;
	}
	if (n_keys == 0) {
		free(sel);
		snprintf(r->what, sizeof(r->what), "no offset trials");
		return 0;
	}
	if (fig_open(j, "offset", r, data, sizeof(data), gp, sizeof(gp), &d, &f) != 0) {
		free(sel);
		return -EIO;
	}
	title(f, "the offset effect: swim speed vs stroke offset", j);
	fputs("set xlabel 'stroke offset, power/recovery asymmetry (deg)'\n"
	      "set ylabel 'mean swim speed (mm/s)'\n",
	      f);
	for (size_t k = 0; k < n_keys; k++) {
		size_t n = 0;

		for (size_t i = 0; i < t->n; i++) {
			const struct plot__trial *tr = &t->v[i];

			if (!(tr->accel_dps2 > 0) && has_speed(tr) && same_stroke(tr, keys[k]) &&
			    isfinite(tr->offset_deg)) {
				sel[n++] = tr;
				xlo = fmin(xlo, tr->offset_deg);
				xhi = fmax(xhi, tr->offset_deg);
				speed_lo_hi(tr, &ylo, &yhi);
			}
		}
		qsort(sel, n, sizeof(*sel), by_offset);
		block(d, sel, n, true);
		used += n;
	}
	ranges(f, xlo, xhi, ylo, yhi);
	for (size_t k = 0; k < n_keys; k++) {
		snprintf(name, sizeof(name), "%g deg %g Hz", keys[k]->amplitude_deg,
			 keys[k]->freq_hz);
		series(f, data, (unsigned)k, name, k == 0);
	}
	fputc('\n', f);
	free(sel);
	if (fclose(d) != 0) {
		fclose(f);
		return aalr_fail(r->what, sizeof(r->what), -EIO, "%s: cannot write it", data);
	}
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "the offset effect: swim speed vs offset, %zu stroke%s, %zu trials", n_keys,
			 n_keys == 1 ? "" : "s", used);
	return ret;
}

/* The constant-speed trial of @acc's stroke and offset, or NULL. */
static const struct plot__trial *constant_of(const struct plot__trials *t,
					     const struct plot__trial *acc)
{
	for (size_t i = 0; i < t->n; i++)
		if (!(t->v[i].accel_dps2 > 0) && same_stroke(&t->v[i], acc) &&
		    t->v[i].offset_deg == acc->offset_deg && has_speed(&t->v[i]))
			return &t->v[i];
	return NULL;
}

int plot__fig_accel(const struct plot__job *j, const struct plot__trials *t,
		    struct plot__result *r)
{
	double ylo = 0, yhi = -INFINITY;
	char gp[4200], data[4200];
	size_t n = 0;
	FILE *f, *d;
	int ret;

	for (size_t i = 0; i < t->n; i++)
		n += t->v[i].accel_dps2 > 0 && has_speed(&t->v[i]);
	if (n == 0) {
		snprintf(r->what, sizeof(r->what), "no accelerated trials");
		return 0;
	}
	if (fig_open(j, "accel", r, data, sizeof(data), gp, sizeof(gp), &d, &f) != 0)
		return -EIO;
	title(f, "the acceleration effect: constant-speed vs accelerated strokes", j);
	fputs("set ylabel 'mean swim speed (mm/s)'\nset xlabel 'stroke (amplitude, frequency, "
	      "acceleration)'\nset boxwidth 0.35\nset style fill solid 0.6\nset xtics (",
	      f);
	n = 0;
	for (size_t i = 0; i < t->n; i++) {
		const struct plot__trial *a = &t->v[i], *c;
		char label[96];

		if (!(a->accel_dps2 > 0) || !has_speed(a))
			continue;
		c = constant_of(t, a);
		fprintf(d, "%zu", n);
		put(d, c ? c->truth_mm_s : NAN);
		put(d, a->truth_mm_s);
		put(d, c ? c->pred_mm_s : NAN);
		put(d, a->pred_mm_s);
		fputc('\n', d);
		speed_lo_hi(a, &ylo, &yhi);
		if (c)
			speed_lo_hi(c, &ylo, &yhi);
		snprintf(label, sizeof(label), "%g deg %g Hz %g deg/s2", a->amplitude_deg, a->freq_hz,
			 a->accel_dps2);
		fprintf(f, "%s", n ? ", " : "");
		plot__gp_quote(f, label);
		fprintf(f, " %zu", n);
		n++;
	}
	fprintf(f, ")\nset xrange [-0.6:%g]\n", (double)n - 0.4);
	{
		double c0, c1;

		plot__range(ylo, yhi, &c0, &c1);
		fprintf(f, "set yrange [%.9g:%.9g]\n", c0, c1);
	}
	fputs("plot ", f);
	plot__gp_quote(f, data);
	fprintf(f,
		" using ($1-0.2):2 with boxes lc rgb '%s' title 'constant speed, simulator', \\\n"
		"     '' using ($1+0.2):3 with boxes lc rgb '%s' title 'accelerated, simulator', \\\n"
		"     '' using ($1-0.2):4 with points pt 7 ps 1.5 lc rgb '#000000' title 'model', \\\n"
		"     '' using ($1+0.2):5 with points pt 7 ps 1.5 lc rgb '#000000' notitle\n",
		plot__colour(0), plot__colour(1));
	if (fclose(d) != 0) {
		fclose(f);
		return aalr_fail(r->what, sizeof(r->what), -EIO, "%s: cannot write it", data);
	}
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "the acceleration effect: %zu accelerated trial%s beside constant speed", n,
			 n == 1 ? "" : "s");
	return ret;
}

int plot__fig_thermal(const struct plot__job *j, const struct plot__tel *tel, const char *data,
		      struct plot__result *r)
{
	char gp[4200];
	FILE *f;
	int ret;

	if (tel->n_zones == 0) {
		snprintf(r->what, sizeof(r->what), "no zones in telemetry.csv");
		return 0;
	}
	if (tel->thermal_points == 0) {
		snprintf(r->what, sizeof(r->what), "no telemetry rows");
		return 0;
	}
	f = script_begin(j, "thermal", r, gp, sizeof(gp));
	if (!f)
		return no_write(r, j);
	fputs("set multiplot\n", f);
	set_frame(f, &plot__frame_temp);
	title(f, "heating and cooling: joint temperatures and heater duty", j);
	fputs("set ylabel 'joint temperature (degC)'\nset xlabel ''\nset format x ''\n", f);
	ranges(f, 0, tel->t_end_s - tel->t0_s, fmin(tel->temp_lo, PLOT__MELT_C),
	       fmax(tel->temp_hi, PLOT__MELT_C));
	fprintf(f, "set arrow 1 from graph 0, first %g to graph 1, first %g nohead dt 3 lw 2 "
		   "lc rgb '#000000'\n"
		   "set label 1 'melting point %g degC' at graph 0.01, first %g offset 0,0.7\n",
		PLOT__MELT_C, PLOT__MELT_C, PLOT__MELT_C, PLOT__MELT_C);
	for (unsigned z = 0; z < tel->n_zones; z++) {
		fputs(z ? ", \\\n     " : "plot ", f);
		plot__gp_quote(f, data);
		fprintf(f, " using 1:%u with lines lw 2 lc rgb '%s' title 'zone %u', \\\n     '' "
			   "using 1:%u with lines lw 1 dt 2 lc rgb '%s' title 'zone %u target'",
			2 + 3 * z, plot__colour(z), z + 1, 3 + 3 * z, plot__colour(z), z + 1);
	}
	fputs("\nunset arrow 1\nunset label 1\nunset title\nset format x '%g'\n", f);
	set_frame(f, &plot__frame_duty);
	fputs("set ylabel 'heater duty (%)'\nset xlabel 'time since the first row (s)'\n"
	      "set key at screen 0.76, screen 0.32 left top Left reverse\n",
	      f);
	ranges(f, 0, tel->t_end_s - tel->t0_s, 0, fmax(tel->duty_hi, 100));
	for (unsigned z = 0; z < tel->n_zones; z++) {
		fputs(z ? ", \\\n     " : "plot ", f);
		plot__gp_quote(f, data);
		fprintf(f, " using 1:%u with steps lw 1 lc rgb '%s' title 'zone %u duty'", 4 + 3 * z,
			plot__colour(z), z + 1);
	}
	fputs("\nunset multiplot\n", f);
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "heating/cooling: %u zone%s' temperature vs time over %.1f s, the %.1f degC "
			 "melting point, heater duty",
			 tel->n_zones, tel->n_zones == 1 ? "" : "s", tel->t_end_s - tel->t0_s,
			 PLOT__MELT_C);
	return ret;
}

int plot__fig_tracking(const struct plot__job *j, const struct plot__tel *tel,
		       const struct plot__trial *trial, const char *data,
		       struct plot__result *r)
{
	char gp[4200], what[160];
	FILE *f;
	int ret;

	if (!trial) {
		snprintf(r->what, sizeof(r->what), "no trial with a telemetry span");
		return 0;
	}
	if (tel->n_arms == 0) {
		snprintf(r->what, sizeof(r->what), "no arms in telemetry.csv");
		return 0;
	}
	if (tel->track_points == 0) {
		snprintf(r->what, sizeof(r->what), "no telemetry rows in trial %g's span (seq %g..%g)",
			 trial->index, trial->seq_first, trial->seq_last);
		return 0;
	}
	f = script_begin(j, "tracking", r, gp, sizeof(gp));
	if (!f)
		return no_write(r, j);
	snprintf(what, sizeof(what), "servo tracking, trial %g (%g deg, %g Hz): goal vs present",
		 trial->index, trial->amplitude_deg, trial->freq_hz);
	title(f, what, j);
	fputs("set xlabel 'time since the trial started (s)'\nset ylabel 'arm angle (deg)'\n", f);
	ranges(f, 0, tel->track_span_s, tel->track_lo, tel->track_hi);
	for (unsigned a = 0; a < tel->n_arms; a++) {
		fputs(a ? ", \\\n     " : "plot ", f);
		plot__gp_quote(f, data);
		fprintf(f, " using 1:%u with lines lw 1 dt 2 lc rgb '%s' title 'arm %u goal', \\\n"
			   "     '' using 1:%u with lines lw 2 lc rgb '%s' title 'arm %u present'",
			2 + 2 * a, plot__colour(2 * a), a + 1, 3 + 2 * a, plot__colour(2 * a + 1),
			a + 1);
	}
	fputc('\n', f);
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "servo tracking: goal vs present of %u arm%s over trial %g (%.2f s)",
			 tel->n_arms, tel->n_arms == 1 ? "" : "s", trial->index, tel->track_span_s);
	return ret;
}

int plot__fig_latency(const struct plot__job *j, const struct plot__hist *h, const char *source,
		      struct plot__result *r)
{
	char gp[4200], data[4200], what[300];
	uint64_t top = 0, last = 0;
	FILE *f, *d;
	int ret;

	if (h->samples == h->overflow) {
		snprintf(r->what, sizeof(r->what), "no latency samples in %s", source);
		return 0;
	}
	d = data_open(j, "latency.dat", data, sizeof(data));
	if (!d)
		return no_write(r, j);
	for (size_t i = 0; i < h->bins; i++) {
		if (!h->counts[i])
			continue;
		fprintf(d, "%zu %llu\n", i, (unsigned long long)h->counts[i]);
		top = h->counts[i] > top ? h->counts[i] : top;
		last = i;
	}
	if (fclose(d) != 0)
		return aalr_fail(r->what, sizeof(r->what), -EIO, "%s: cannot write it", data);
	f = script_begin(j, "latency", r, gp, sizeof(gp));
	if (!f)
		return no_write(r, j);
	snprintf(what, sizeof(what),
		 "RT loop wake latency, %s: %llu samples, p99 %llu us, max %llu us, "
		 "%llu beyond the histogram",
		 source, (unsigned long long)h->samples,
		 (unsigned long long)plot__hist_quantile_us(h, 0.99), (unsigned long long)last,
		 (unsigned long long)h->overflow);
	title(f, what, j);
	fprintf(f, "set xlabel 'wake latency (us, 1 us bins)'\nset ylabel 'samples (log)'\n"
		   "set logscale y\nset xrange [0:%llu]\nset yrange [0.8:%g]\nplot ",
		(unsigned long long)last + 2, (double)top * 3.0);
	plot__gp_quote(f, data);
	fprintf(f, " using 1:2 with impulses lw 2 lc rgb '%s' title 'wake latency'\n",
		plot__colour(0));
	ret = script_run(j, f, gp, r);
	if (ret == 1)
		snprintf(r->what, sizeof(r->what),
			 "loop latency histogram (log y) from %s: %llu samples, max %llu us", source,
			 (unsigned long long)h->samples, (unsigned long long)last);
	return ret;
}

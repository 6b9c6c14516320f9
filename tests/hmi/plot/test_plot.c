/* SPDX-License-Identifier: MIT */
/*
 * hmi/plot: its CSV reader and histogram, then `aalr plot` as a process on
 * run folders written here with the logger's own row writers
 * (sup_log__tel_row, sup_log__trial_row), so the fixture cannot drift from
 * what aalr-supervisor records. The PNGs are decoded (png_pixels.c) and a
 * known curve is looked for where its data put it.
 */
#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_abi.h"
#include "aalr_emu.h"
#include "aalr_reap.h"
#include "logger_internal.h"
#include "plot_internal.h"
#include "png_pixels.h"
#include "sup_script.h"

#define W 900u
#define H 600u
#define RATE_HZ 250
#define TEL_ROWS 1000          /* 4 s */
#define TRACK_FIRST 251u
#define TRACK_LAST 750u

struct fx {
	char dir[64];
	char run[128];
	char out[160];
	char so[160], se[160];
	char stdout_text[16384], stderr_text[16384];
};

/* ---- the fixture: a run folder in the logger's own format ---- */

static double temp1_c(uint64_t seq)
{
	return 20.0 + 20.0 * (double)(seq - 1) / (TEL_ROWS - 1); /* 20 -> 40 degC */
}

static double goal_deg(uint64_t seq)
{
	return 20.0 * sin(2 * M_PI * (double)seq / RATE_HZ);
}

struct tel_opts {
	bool drop_latency_column;
	bool torn_last_row;
};

static void write_tel(const char *run, const struct tel_opts *o)
{
	char path[256], buf[8192];
	FILE *f;
	size_t n;

	snprintf(path, sizeof(path), "%s/telemetry.csv", run);
	f = fopen(path, "w");
	assert_non_null(f);
	n = sup_log__tel_header(buf, sizeof(buf), 2, 2);
	assert_true(n > 0);
	if (o->drop_latency_column) {
		char *p = strstr(buf, "wake_latency_ns");

		assert_non_null(p);
		memcpy(p, "wake_latency_xx", 15);
	}
	fwrite(buf, 1, n, f);
	for (uint64_t s = 1; s <= TEL_ROWS; s++) {
		struct aalr_abi_telemetry t = {
			.seq = s,
			.t_mono_ns = 5000000000ll + (int64_t)(s - 1) * (1000000000ll / RATE_HZ),
			.wake_latency_ns = (uint32_t)(s <= 900 ? 30000 + 500 : 80000 + 200),
			.step_ns = 12000,
			.state = AALR_STATE_ROWING,
		};

		for (int a = 0; a < 2; a++) {
			double g = a ? -goal_deg(s) : goal_deg(s);

			t.arms[a] = (struct aalr_abi_arm_sample){
				.goal_mdeg = (int32_t)lround(g * 1000),
				.present_mdeg = (int32_t)lround(0.9 * g * 1000),
				.current_ma = 100, .torque_on = 1, .reply_ok = 1};
		}
		t.zones[0] = (struct aalr_abi_zone_sample){
			.temp_mc = (int32_t)lround(temp1_c(s) * 1000), .target_mc = 40000,
			.duty_permille = 600, .heater_on = 1, .sample_age_ms = 100};
		t.zones[1] = (struct aalr_abi_zone_sample){
			.temp_mc = 30000, .target_mc = 30000, .duty_permille = 200,
			.sample_age_ms = UINT32_MAX};
		n = sup_log__tel_row(buf, sizeof(buf), &t, 2, 2);
		assert_true(n > 0);
		fwrite(buf, 1, s == TEL_ROWS && o->torn_last_row ? n / 2 : n, f);
	}
	assert_int_equal(fclose(f), 0);
}

struct trial_spec {
	double amp, freq, accel, offset, truth, pred;
};

/* The paper's grid, small: two amplitudes by three frequencies, then one
 * accelerated and one offset trial. */
static const struct trial_spec grid[] = {
	{30, 0.5, 0, 0, 12, 10.8}, {30, 1.0, 0, 0, 24, 21.6}, {30, 1.5, 0, 0, 36, 32.4},
	{60, 0.5, 0, 0, 24, 21.6}, {60, 1.0, 0, 0, 48, 43.2}, {60, 1.5, 0, 0, 72, 64.8},
	{60, 1.0, 500, 0, 55, 50},  {60, 1.0, 0, 10, 40, 42},
};

static void write_trials(const char *run, const struct trial_spec *spec, size_t n,
			 const char *drop_column)
{
	char path[256], buf[4096];
	FILE *f;
	size_t len;

	snprintf(path, sizeof(path), "%s/trials.csv", run);
	f = fopen(path, "w");
	assert_non_null(f);
	len = sup_log__trial_header(buf, sizeof(buf), 2);
	assert_true(len > 0);
	if (drop_column) {
		char *p = strstr(buf, drop_column);

		assert_non_null(p);
		p[0] = 'X';
	}
	fwrite(buf, 1, len, f);
	for (size_t i = 0; i < n; i++) {
		struct sup_script_trial t = {
			.index = (uint32_t)i,
			.p = {spec[i].amp, spec[i].freq, spec[i].accel, spec[i].offset},
			.settle_s = 1, .measure_s = 2,
			.seq_first = i == 0 ? TRACK_FIRST : 1, .seq_last = i == 0 ? TRACK_LAST : 2,
			.speed_truth_mm_s = spec[i].truth, .speed_pred_mm_s = spec[i].pred,
			.n_zones = 2, .temp_c = {35, 34},
		};

		snprintf(t.label, sizeof(t.label), "a \"grid\", trial %zu", i);
		len = sup_log__trial_row(buf, sizeof(buf), &t, 2);
		assert_true(len > 0);
		fwrite(buf, 1, len, f);
	}
	assert_int_equal(fclose(f), 0);
}

static int setup(void **state)
{
	struct fx *f = calloc(1, sizeof(*f));

	if (!f)
		return -1;
	snprintf(f->dir, sizeof(f->dir), "/tmp/test_plot-XXXXXX");
	if (!mkdtemp(f->dir)) {
		free(f);
		return -1;
	}
	snprintf(f->run, sizeof(f->run), "%s/20260101T000000Z-run", f->dir);
	snprintf(f->out, sizeof(f->out), "%s/20260101T000000Z-run/plots", f->dir);
	snprintf(f->so, sizeof(f->so), "%s/stdout", f->dir);
	snprintf(f->se, sizeof(f->se), "%s/stderr", f->dir);
	mkdir(f->run, 0755);
	*state = f;
	return 0;
}

static int rm_one(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path);
}

static int teardown(void **state)
{
	struct fx *f = *state;

	nftw(f->dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
	free(f);
	return 0;
}

static void slurp(const char *path, char *buf, size_t len)
{
	FILE *f = fopen(path, "r");
	size_t n = f ? fread(buf, 1, len - 1, f) : 0;

	buf[n] = '\0';
	if (f)
		fclose(f);
}

/* `aalr plot ARGS...`, bounded: its exit status, its output in f. */
static int run_plot(struct fx *f, ...)
{
	const char *argv[16] = {AALR_BIN, "plot"};
	size_t n = 2;
	va_list ap;
	pid_t pid;
	int st;

	va_start(ap, f);
	while (n < 15 && (argv[n] = va_arg(ap, const char *)) != NULL)
		n++;
	va_end(ap);
	argv[n] = NULL;
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		if (chdir(f->dir) != 0 || !freopen(f->so, "w", stdout) ||
		    !freopen(f->se, "w", stderr))
			_exit(126);
		aalr_emu_execv(AALR_BIN, (char *const *)argv);
		_exit(127);
	}
	st = aalr_reap_within(pid, 120000);
	if (st == -1) {
		kill(pid, SIGKILL);
		waitpid(pid, NULL, 0);
		fail_msg("aalr plot did not finish within 120 s");
	}
	slurp(f->so, f->stdout_text, sizeof(f->stdout_text));
	slurp(f->se, f->stderr_text, sizeof(f->stderr_text));
	assert_true(WIFEXITED(st));
	return WEXITSTATUS(st);
}

static void full_run(struct fx *f)
{
	write_tel(f->run, &(struct tel_opts){0});
	write_trials(f->run, grid, sizeof(grid) / sizeof(grid[0]), NULL);
}

static void load_png(const struct fx *f, const char *name, struct png_image *img)
{
	char path[256];

	snprintf(path, sizeof(path), "%s/%s.png", f->out, name);
	assert_int_equal(png_read(path, img), 0);
	assert_int_equal(img->width, W);
	assert_int_equal(img->height, H);
}

/* Pixel coordinates of data (@x, @y) in a plot area @fr with ranges around
 * [@x0, @x1] x [@y0, @y1] as plot__range() widens them. */
static void to_px(const struct plot__frame *fr, double x, double x0, double x1, double y,
		  double y0, double y1, int *px, int *py)
{
	double a, b, c, d;

	plot__range(x0, x1, &a, &b);
	plot__range(y0, y1, &c, &d);
	*px = (int)lround((fr->l + (x - a) / (b - a) * (fr->r - fr->l)) * (W - 1));
	*py = (int)lround((1 - (fr->b + (y - c) / (d - c) * (fr->t - fr->b))) * (H - 1));
}

/* A pixel of @hex within +-@r of (@px, @py). */
static bool colour_near(const struct png_image *img, int px, int py, const char *hex, int r)
{
	for (int y = py - r; y <= py + r; y++)
		for (int x = px - 1; x <= px + 1; x++)
			if (x >= 0 && y >= 0 && x < (int)img->width && y < (int)img->height &&
			    png_near(png_at(img, (uint32_t)x, (uint32_t)y), hex, 24))
				return true;
	return false;
}

/* ---- the module's parts ---- */

static void csv_split_unquotes_cells_and_refuses_an_open_quote(void **state)
{
	char line[] = "1,\"a \"\"b\"\", c\",,x";
	char bad[] = "1,\"open";
	char two[] = "1,2";
	char *cells[8];

	(void)state;
	assert_int_equal(plot__csv_split(line, cells, 8), 4);
	assert_string_equal(cells[0], "1");
	assert_string_equal(cells[1], "a \"b\", c");
	assert_string_equal(cells[2], "");
	assert_string_equal(cells[3], "x");
	assert_int_equal(plot__csv_split(bad, cells, 8), -EINVAL);
	assert_int_equal(plot__csv_split(two, cells, 1), -EINVAL);
}

static void csv_rows_that_are_short_not_numbers_or_torn_are_counted_and_skipped(void **state)
{
	struct fx *f = *state;
	char path[256], err[256];
	struct plot__csv c;
	int cols[2];
	double v[2];
	FILE *w;

	snprintf(path, sizeof(path), "%s/x.csv", f->dir);
	w = fopen(path, "w");
	assert_non_null(w);
	fputs("b,a\n1,2\n3\nx,4\n5,\n6,nan\n7,inf\n8,9", w);
	fclose(w);
	assert_int_equal(plot__csv_open(&c, path, err, sizeof(err)), 0);
	cols[0] = plot__csv_col(&c, "a");
	cols[1] = plot__csv_col(&c, "b");
	assert_int_equal(cols[0], 1);
	assert_int_equal(plot__csv_col(&c, "c"), -ENOENT);
	assert_int_equal(plot__csv_next(&c, cols, 2, v), 1);
	assert_true(v[0] == 2 && v[1] == 1);
	/* "3" (one cell) and "x,4" (not a number) are skipped. */
	assert_int_equal(plot__csv_next(&c, cols, 2, v), 1);
	assert_true(isnan(v[0]) && v[1] == 5); /* an empty cell is an absent sample */
	/* NaN and Inf are read as numbers: whether they plot is the figure's call. */
	assert_int_equal(plot__csv_next(&c, cols, 2, v), 1);
	assert_true(isnan(v[0]) && v[1] == 6);
	assert_int_equal(plot__csv_next(&c, cols, 2, v), 1);
	assert_true(isinf(v[0]) && v[1] == 7);
	/* "8,9" has no newline: a writer killed mid-row. */
	assert_int_equal(plot__csv_next(&c, cols, 2, v), 0);
	assert_int_equal(c.rows, 4);
	assert_int_equal(c.bad, 3);
	plot__csv_close(&c);
	snprintf(path, sizeof(path), "%s/none.csv", f->dir);
	assert_int_equal(plot__csv_open(&c, path, err, sizeof(err)), -ENOENT);
}

static void range_widens_one_value_by_one_and_refuses_nan_and_inf(void **state)
{
	double a, b;

	(void)state;
	plot__range(10, 30, &a, &b);
	assert_true(a == 9 && b == 31);
	plot__range(5, 5, &a, &b);
	assert_true(a == 4 && b == 6);
	plot__range(NAN, 5, &a, &b);
	assert_true(a == 0 && b == 1);
	plot__range(0, INFINITY, &a, &b);
	assert_true(a == 0 && b == 1);
	plot__range(3, 1, &a, &b);
	assert_true(a == 0 && b == 1);
}

static void hist_quantile_and_overflow_count_whole_microseconds(void **state)
{
	struct plot__hist h = {0};

	(void)state;
	assert_int_equal(plot__hist_quantile_us(&h, 0.99), 0);
	assert_int_equal(plot__hist_add(&h, 10, 98), 0);
	assert_int_equal(plot__hist_add(&h, 20, 1), 0);
	assert_int_equal(plot__hist_add(&h, 300, 1), 0);
	assert_int_equal(plot__hist_add(&h, PLOT__HIST_MAX_US + 1, 2), 0);
	assert_int_equal(h.samples, 102);
	assert_int_equal(h.overflow, 2);
	assert_int_equal(plot__hist_quantile_us(&h, 0.5), 10);
	assert_int_equal(plot__hist_quantile_us(&h, 0.99), 20);
	assert_int_equal(plot__hist_quantile_us(&h, 1.0), 300);
	plot__hist_free(&h);
}

static void histfile_reads_cyclictests_format_and_refuses_other_files(void **state)
{
	struct fx *f = *state;
	char path[256], err[256];
	struct plot__hist h;
	FILE *w;

	snprintf(path, sizeof(path), "%s/j.hist", f->dir);
	w = fopen(path, "w");
	assert_non_null(w);
	fputs("# Histogram\n000000 000000\n000012 000040\n000013 000002\n# Total: 000000042\n"
	      "# Min Latencies: 00012\n# Max Latencies: 00013\n# Histogram Overflows: 00003\n"
	      "# Histogram Overflow at cycle number:\n# Thread 0:\n",
	      w);
	fclose(w);
	assert_int_equal(plot__histfile_read(path, &h, err, sizeof(err)), 0);
	assert_int_equal(h.samples, 45);
	assert_int_equal(h.overflow, 3);
	assert_int_equal(h.counts[12], 40);
	assert_int_equal(h.counts[13], 2);
	plot__hist_free(&h);
	w = fopen(path, "w");
	assert_non_null(w);
	fputs("seq,t\n1,2\n", w);
	fclose(w);
	assert_int_equal(plot__histfile_read(path, &h, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "# Total:"));
}

/* ---- aalr plot ---- */

static void plot_writes_every_png_at_the_size_asked_and_lists_it(void **state)
{
	static const char *const names[] = {"speed_vs_freq", "offset", "accel",
					    "thermal",	     "tracking", "latency"};
	struct fx *f = *state;
	struct png_image img;
	char line[256];

	full_run(f);
	assert_int_equal(run_plot(f, f->run, "--size", "900x600", NULL), 0);
	for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
		snprintf(line, sizeof(line), "%s/%s.png: ", f->out, names[i]);
		if (!strstr(f->stdout_text, line))
			fail_msg("no line '%s' in:\n%s", line, f->stdout_text);
		load_png(f, names[i], &img);
		assert_int_equal(img.bit_depth, 8);
		png_free(&img);
	}
	assert_non_null(strstr(f->stdout_text, "from telemetry.csv: 1000 samples"));
	assert_string_equal(f->stderr_text, "");
}

static void the_thermal_curve_is_drawn_where_its_temperatures_put_it(void **state)
{
	struct fx *f = *state;
	const double span_s = (double)(TEL_ROWS - 1) / RATE_HZ;
	struct png_image img;
	int px, py, drawn = 0;

	full_run(f);
	assert_int_equal(run_plot(f, f->run, "--size", "900x600", NULL), 0);
	load_png(f, "thermal", &img);
	/* Zone 1 rises 20 -> 40 degC over the run; zone 1's target (40) is the
	 * range's top, 20 its bottom. */
	for (int k = 1; k <= 9; k++) {
		double t = span_s * k / 10.0, c = 20.0 + 20.0 * k / 10.0;

		to_px(&plot__frame_temp, t, 0, span_s, c, 20, 40, &px, &py);
		drawn += colour_near(&img, px, py, plot__colour(0), 3);
	}
	assert_int_equal(drawn, 9);
	/* Not a canvas painted all over: 10 degC below the curve it is absent. */
	to_px(&plot__frame_temp, span_s * 0.9, 0, span_s, 28.0, 20, 40, &px, &py);
	assert_false(colour_near(&img, px, py, plot__colour(0), 3));
	/* The melting point is drawn across the panel, in black. */
	to_px(&plot__frame_temp, span_s * 0.3, 0, span_s, PLOT__MELT_C, 20, 40, &px, &py);
	assert_true(colour_near(&img, px, py, "#000000", 3));
	png_free(&img);
}

static void the_speed_points_lie_where_the_trials_put_them(void **state)
{
	struct fx *f = *state;
	struct png_image img;
	int px, py;

	full_run(f);
	assert_int_equal(run_plot(f, f->run, "--size", "900x600", NULL), 0);
	load_png(f, "speed_vs_freq", &img);
	/* Constant-speed trials: freq 0.5 .. 1.5 Hz, speeds 0 (the axis starts
	 * there) .. 72 mm/s; 30 deg is colour 0, 60 deg colour 1. */
	for (size_t i = 0; i < 6; i++) {
		to_px(&plot__frame_main, grid[i].freq, 0.5, 1.5, grid[i].truth, 0, 72, &px, &py);
		if (!colour_near(&img, px, py, plot__colour(i < 3 ? 0 : 1), 2))
			fail_msg("trial %zu (%g Hz, %g mm/s) not at (%d, %d)", i, grid[i].freq,
				 grid[i].truth, px, py);
	}
	to_px(&plot__frame_main, 1.0, 0.5, 1.5, 60, 0, 72, &px, &py);
	assert_false(colour_near(&img, px, py, plot__colour(0), 2));
	png_free(&img);
}

static void the_tracking_plot_draws_arm_1_present_over_trial_0s_span(void **state)
{
	struct fx *f = *state;
	const double span_s = (double)(TRACK_LAST - TRACK_FIRST) / RATE_HZ;
	double lo = INFINITY, hi = -INFINITY;
	struct png_image img;
	int px, py, drawn = 0;

	full_run(f);
	assert_int_equal(run_plot(f, f->run, "--size", "900x600", NULL), 0);
	assert_non_null(strstr(f->stdout_text, "goal vs present of 2 arms over trial 0 (2.00 s)"));
	load_png(f, "tracking", &img);
	/* The range spans both arms' goals (+-20 deg, as the mdeg rows say). */
	for (uint64_t s = TRACK_FIRST; s <= TRACK_LAST; s++) {
		double g = (double)lround(goal_deg(s) * 1000) / 1000;

		lo = fmin(lo, fmin(g, -g));
		hi = fmax(hi, fmax(g, -g));
	}
	/* Arm 1's present (colour 1) is 0.9 of its goal; away from the
	 * crossings, where arm 2's curves are drawn over it. */
	for (uint64_t s = TRACK_FIRST + 20; s <= TRACK_LAST; s += 50) {
		double p = 0.9 * goal_deg(s);

		if (fabs(p) < 5)
			continue;
		to_px(&plot__frame_main, (double)(s - TRACK_FIRST) / RATE_HZ, 0, span_s, p, lo, hi,
		      &px, &py);
		if (!colour_near(&img, px, py, plot__colour(1), 3))
			fail_msg("arm 1 present at seq %llu (%.2f deg) not at (%d, %d)",
				 (unsigned long long)s, p, px, py);
		drawn++;
	}
	assert_true(drawn >= 6);
	png_free(&img);
}

static void a_run_with_one_trial_still_plots_and_says_what_it_lacks(void **state)
{
	struct fx *f = *state;
	struct png_image img;
	char png[256];
	int px, py;

	write_tel(f->run, &(struct tel_opts){0});
	write_trials(f->run, grid + 1, 1, NULL);
	assert_int_equal(run_plot(f, f->run, "--size", "900x600", NULL), 0);
	assert_non_null(strstr(f->stdout_text, "1 amplitude, 1 trial"));
	assert_non_null(strstr(f->stdout_text, "offset: no offset trials (not plotted)\n"));
	assert_non_null(strstr(f->stdout_text, "accel: no accelerated trials (not plotted)\n"));
	load_png(f, "speed_vs_freq", &img);
	/* One point: the ranges are +-1 around it (y from 0). */
	to_px(&plot__frame_main, 1.0, 1.0, 1.0, 24, 0, 24, &px, &py);
	assert_true(colour_near(&img, px, py, plot__colour(0), 2));
	png_free(&img);
	snprintf(png, sizeof(png), "%s/offset.png", f->out);
	assert_int_equal(access(png, F_OK), -1);
}

static void a_missing_trials_column_fails_naming_it_and_writes_nothing(void **state)
{
	struct fx *f = *state;

	write_tel(f->run, &(struct tel_opts){0});
	write_trials(f->run, grid, 3, "speed_truth_mm_s");
	assert_int_equal(run_plot(f, f->run, NULL), 1);
	assert_non_null(strstr(f->stderr_text, "trials.csv: no column 'speed_truth_mm_s'"));
	assert_string_equal(f->stdout_text, "");
	assert_int_equal(access(f->out, F_OK), -1);
}

static void a_missing_telemetry_column_fails_naming_it_and_writes_nothing(void **state)
{
	struct fx *f = *state;

	write_tel(f->run, &(struct tel_opts){.drop_latency_column = true});
	write_trials(f->run, grid, 3, NULL);
	assert_int_equal(run_plot(f, f->run, NULL), 1);
	assert_non_null(strstr(f->stderr_text, "telemetry.csv: no column 'wake_latency_ns'"));
	assert_int_equal(access(f->out, F_OK), -1);
}

static void a_killed_runs_torn_row_is_counted_and_the_rest_plotted(void **state)
{
	struct fx *f = *state;

	write_tel(f->run, &(struct tel_opts){.torn_last_row = true});
	write_trials(f->run, grid, 3, NULL);
	assert_int_equal(run_plot(f, f->run, "--out", f->out, NULL), 0);
	assert_non_null(strstr(f->stderr_text, "telemetry.csv: 1 malformed row skipped"));
	assert_non_null(strstr(f->stdout_text, "from telemetry.csv: 999 samples"));
}

static void histfile_is_the_latency_source_when_given(void **state)
{
	struct fx *f = *state;
	char hist[128], want[300];
	struct png_image img;
	FILE *w;
	int hits = 0;

	full_run(f);
	snprintf(hist, sizeof(hist), "%s/jitter.hist", f->dir);
	w = fopen(hist, "w");
	assert_non_null(w);
	fputs("# Histogram\n000005 001000\n000006 000010\n# Total: 000001010\n"
	      "# Histogram Overflows: 00000\n",
	      w);
	fclose(w);
	assert_int_equal(run_plot(f, f->run, "--histfile", hist, "--size", "900x600", NULL), 0);
	snprintf(want, sizeof(want), "latency.png: loop latency histogram (log y) from %s: 1010 "
				     "samples, max 6 us", hist);
	assert_non_null(strstr(f->stdout_text, want));
	load_png(f, "latency", &img);
	/* The impulse of bin 5 stands from the bottom: its colour at 5 us, low. */
	for (uint32_t y = H / 2; y < (uint32_t)((1 - plot__frame_main.b) * H) - 4; y++) {
		uint32_t x = (uint32_t)lround((plot__frame_main.l +
					       5.0 / 8.0 * (plot__frame_main.r - plot__frame_main.l)) *
					      (W - 1));

		hits += colour_near(&img, (int)x, (int)y, plot__colour(0), 0);
	}
	assert_true(hits > 20);
	png_free(&img);
	assert_int_equal(run_plot(f, f->run, "--histfile", f->run, NULL), 1);
}

static void a_folder_name_cannot_add_a_line_to_gnuplots_script(void **state)
{
	struct fx *f = *state;
	char run[100], out[100], pwned[100];

	/* The title carries the folder's name: a newline in it would end the
	 * string and run the next line as a gnuplot command. */
	snprintf(run, sizeof(run), "%s/x\nsystem('touch pwned')\ny", f->dir);
	assert_int_equal(mkdir(run, 0755), 0);
	snprintf(f->run, sizeof(f->run), "%s", run);
	full_run(f);
	snprintf(out, sizeof(out), "%s/out", f->dir);
	snprintf(pwned, sizeof(pwned), "%s/pwned", f->dir);
	assert_int_equal(run_plot(f, run, "--out", out, NULL), 0);
	assert_int_equal(access(pwned, F_OK), -1);
	/* Its own plots/ folder would be in the script as a path: refused. */
	assert_int_equal(run_plot(f, run, NULL), 1);
	assert_non_null(strstr(f->stderr_text, "RUN_DIR: a control character"));
	assert_int_equal(access(pwned, F_OK), -1);
}

static void not_a_run_folder_fails_with_one_line(void **state)
{
	struct fx *f = *state;
	char missing[200];

	assert_int_equal(run_plot(f, f->run, NULL), 1);
	assert_non_null(strstr(f->stderr_text, "no trials.csv or telemetry.csv"));
	snprintf(missing, sizeof(missing), "%s/nope", f->dir);
	assert_int_equal(run_plot(f, missing, NULL), 1);
	assert_non_null(strstr(f->stderr_text, "No such file or directory"));
	full_run(f);
	assert_int_equal(run_plot(f, f->run, "--trial", "99", NULL), 1);
	assert_non_null(strstr(f->stderr_text, "--trial 99: no such trial"));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(csv_split_unquotes_cells_and_refuses_an_open_quote),
		cmocka_unit_test_setup_teardown(
			csv_rows_that_are_short_not_numbers_or_torn_are_counted_and_skipped, setup,
			teardown),
		cmocka_unit_test(range_widens_one_value_by_one_and_refuses_nan_and_inf),
		cmocka_unit_test(hist_quantile_and_overflow_count_whole_microseconds),
		cmocka_unit_test_setup_teardown(
			histfile_reads_cyclictests_format_and_refuses_other_files, setup, teardown),
		cmocka_unit_test_setup_teardown(plot_writes_every_png_at_the_size_asked_and_lists_it,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			the_thermal_curve_is_drawn_where_its_temperatures_put_it, setup, teardown),
		cmocka_unit_test_setup_teardown(the_speed_points_lie_where_the_trials_put_them,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			the_tracking_plot_draws_arm_1_present_over_trial_0s_span, setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_run_with_one_trial_still_plots_and_says_what_it_lacks, setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_missing_trials_column_fails_naming_it_and_writes_nothing, setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_missing_telemetry_column_fails_naming_it_and_writes_nothing, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_killed_runs_torn_row_is_counted_and_the_rest_plotted, setup, teardown),
		cmocka_unit_test_setup_teardown(histfile_is_the_latency_source_when_given, setup,
						teardown),
		cmocka_unit_test_setup_teardown(a_folder_name_cannot_add_a_line_to_gnuplots_script,
						setup, teardown),
		cmocka_unit_test_setup_teardown(not_a_run_folder_fails_with_one_line, setup,
						teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

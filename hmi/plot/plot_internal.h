/* SPDX-License-Identifier: MIT */
/*
 * For hmi/plot's own files and its test only: the CSV reader, the run's
 * data, the gnuplot child and the figures. Everything here is [init] (a
 * command-line program's work: it allocates, reads and writes files).
 */
#ifndef PLOT_INTERNAL_H
#define PLOT_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define PLOT__MAX_SERIES 8u     /* zones and arms plotted */
#define PLOT__MELT_C 29.8       /* the joints' melting point (the paper's alloy) */
#define PLOT__GP_TIMEOUT_MS 60000L
#define PLOT__HIST_MAX_US 10000000u /* beyond 10 s a wake is an overflow */
#define PLOT__THERMAL_STEP_S 0.05 /* thermal curves: one point per 50 ms at most */

/* The plot area of every figure in screen fractions (left, right, bottom,
 * top; 0,0 is the image's bottom left), fixed rather than left to
 * gnuplot's automatic margins so a test can find a data point's pixel. */
struct plot__frame {
	double l, r, b, t;
};
extern const struct plot__frame plot__frame_main;    /* every single-panel figure */
extern const struct plot__frame plot__frame_temp;    /* thermal: temperatures */
extern const struct plot__frame plot__frame_duty;    /* thermal: heater duty */

/* Colour of series @i (zone i+1, arm i+1, amplitude i): "#rrggbb", static. */
const char *plot__colour(unsigned i);

/* An axis range around the data [@lo, @hi]: 5 % of the span beyond each
 * end, or +-1 around a single value (a run with one trial), [0, 1] when
 * either is not finite. */
void plot__range(double lo, double hi, double *a, double *b);

/* ---- CSV by header names (plot_csv.c) ---- */

struct plot__csv {
	FILE *f;
	char *line;
	size_t cap;
	char **names;       /* the header's cells */
	char **cells;       /* the current row's cells (into line) */
	size_t ncols;
	char *header;       /* storage of names */
	uint64_t rows;      /* good rows handed out */
	uint64_t bad;       /* rows skipped: wrong cell count, a torn last line,
	                       a needed cell that is not a number */
};

/* Open @path and read its header. 0; -ENOENT (no such file: @err not
 * set), -errno of fopen, -EINVAL (empty, no header line, or a header cell
 * in quotes that does not close), -ENOMEM. Close with plot__csv_close(). */
int plot__csv_open(struct plot__csv *c, const char *path, char *err, size_t errlen);
void plot__csv_close(struct plot__csv *c);

/* Column of header @name: its index, or -ENOENT. */
int plot__csv_col(const struct plot__csv *c, const char *name);

/*
 * The next good row, its @n cells at columns @cols parsed into @out as
 * numbers (an empty cell is NaN, a cell of column -1 is NaN): 1; 0 at the
 * end of the file; -errno on a read error. Rows with the wrong number of
 * cells, a last line without its newline (a killed writer) or a needed
 * cell that is not a whole number are skipped and counted in c->bad.
 */
int plot__csv_next(struct plot__csv *c, const int *cols, size_t n, double *out);

/* Split @line (no newline) into cells in place: quoted cells lose their
 * quotes ("" is one quote). The count, or -EINVAL (an unclosed quote, more
 * than @max cells). */
int plot__csv_split(char *line, char **cells, size_t max);

/* ---- the run's data (plot_data.c) ---- */

struct plot__trial {
	double index, amplitude_deg, freq_hz, accel_dps2, offset_deg;
	double seq_first, seq_last, truth_mm_s, pred_mm_s;
};

struct plot__trials {
	struct plot__trial *v;
	size_t n;
	uint64_t bad;
};

/* trials.csv of a run: 0; -ENOENT (no file; nothing set in @err);
 * -EINVAL (a needed column is missing, named in @err); -ENOMEM, -EIO. */
int plot__trials_read(const char *path, struct plot__trials *t, char *err, size_t errlen);
void plot__trials_free(struct plot__trials *t);

/* A constant-speed trial (accel 0 or absent) without an offset. */
bool plot__trial_plain(const struct plot__trial *t);

/* The latency histogram: counts[us] of 1 us bins. */
struct plot__hist {
	uint64_t *counts;
	size_t bins;
	uint64_t samples, overflow;
};
void plot__hist_free(struct plot__hist *h);
/* @n samples of @us microseconds: 0, -ENOMEM. */
int plot__hist_add(struct plot__hist *h, uint64_t us, uint64_t n);
/* The smallest bin at or below which @q of the samples lie (0 empty). */
uint64_t plot__hist_quantile_us(const struct plot__hist *h, double q);

/* What one pass over telemetry.csv produced. */
struct plot__tel {
	unsigned n_zones, n_arms;
	uint64_t rows, bad;
	uint64_t thermal_points, track_points;
	double t0_s, t_end_s;                 /* first and last row's t_mono_s */
	double temp_lo, temp_hi, duty_hi;     /* degC, degC, % over the written points */
	double track_lo, track_hi, track_span_s;
	struct plot__hist hist;               /* wake_latency_ns in us */
};

/*
 * Read telemetry.csv once: writes @thermal (t_s from the first row, then
 * per zone temp_degC target_degC duty_%), and, when @track is not NULL,
 * @tracking (t_s from the trial's first row, then per arm goal_deg
 * present_deg) for the rows of @track's seq span; fills the histogram
 * from wake_latency_ns unless @no_hist. 0; -ENOENT (no file); -EINVAL (a
 * needed column missing, named in @err); -ENOMEM, -EIO.
 */
int plot__tel_read(const char *path, FILE *thermal, FILE *tracking,
		   const struct plot__trial *track, bool no_hist, struct plot__tel *out,
		   char *err, size_t errlen);

/* cyclictest's --histfile (aalr-jitter --histfile writes it): the first
 * count column of each "BIN COUNT..." line, the overflow count of its
 * summary. 0; -errno of fopen; -EINVAL (no "# Total:" line: not such a
 * file), -ENOMEM. */
int plot__histfile_read(const char *path, struct plot__hist *h, char *err, size_t errlen);

/* ---- gnuplot (plot_gp.c) ---- */

/* Run gnuplot with @script_path as its stdin, its stderr into
 * @stderr_path, for at most @timeout_ms (then it is killed). 0; -ENOENT
 * (no gnuplot on PATH), -ETIMEDOUT, -EIO (it exited non-zero: its first
 * stderr line in @err), -errno of posix_spawn. */
int plot__gp_run(const char *script_path, const char *stderr_path, long timeout_ms,
		 char *err, size_t errlen);

/* @s as a gnuplot single-quoted string ('' for each quote, '?' for each
 * control character, so no text of ours can end a line of the script)
 * into @f. */
void plot__gp_quote(FILE *f, const char *s);

/* ---- figures (plot_figs.c) ---- */

struct plot__job {
	const char *tmpdir;         /* data and script files */
	const char *outdir;         /* PNGs */
	unsigned width, height;     /* pixels */
	const char *run_name;       /* in titles */
};

/* What a figure function did: 1 a PNG written (its path in @png, what it
 * shows in @what), 0 nothing to plot (why in @what), -errno (@what says
 * why). */
struct plot__result {
	char png[4096];
	char what[256];
};

int plot__fig_speed(const struct plot__job *j, const struct plot__trials *t,
		    struct plot__result *r);
int plot__fig_offset(const struct plot__job *j, const struct plot__trials *t,
		     struct plot__result *r);
int plot__fig_accel(const struct plot__job *j, const struct plot__trials *t,
		    struct plot__result *r);
int plot__fig_thermal(const struct plot__job *j, const struct plot__tel *tel,
		      const char *data, struct plot__result *r);
int plot__fig_tracking(const struct plot__job *j, const struct plot__tel *tel,
		       const struct plot__trial *trial, const char *data,
		       struct plot__result *r);
int plot__fig_latency(const struct plot__job *j, const struct plot__hist *h,
		      const char *source, struct plot__result *r);

#endif /* PLOT_INTERNAL_H */

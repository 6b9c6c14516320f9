/* SPDX-License-Identifier: MIT */
/*
 * `aalr plot RUN_DIR`: the run folder's trials and telemetry as PNGs.
 * Everything is read and checked before the first PNG is written, so a
 * run folder with a missing column changes nothing.
 */
#include <dirent.h>
#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_plot.h"
#include "plot_internal.h"

static const struct aalr_cli_doc doc = {
	.summary = "plot: PNG plots of a run folder (gnuplot)",
	.usage = "plot RUN_DIR [--out DIR] [--histfile FILE] [--trial N] [--size WxH]",
	.options =
	"  RUN_DIR              a run folder (runs/<time>-<name>/, or runs/latest) with\n"
	"                       trials.csv and/or telemetry.csv\n"
	"  --out DIR            where the PNGs go (default RUN_DIR/plots; created)\n"
	"  --histfile FILE      the latency histogram from this cyclictest-format file\n"
	"                       (aalr-jitter --histfile) instead of telemetry's\n"
	"                       wake_latency_ns column\n"
	"  --trial N            the trial (trials.csv index) of the servo-tracking plot\n"
	"                       (default: the first with a telemetry span)\n"
	"  --size WxH           image size in pixels, each 320 .. 8192 (default 1200x800)\n",
	.example =
	"  aalr plot runs/latest\n"
	"  aalr plot runs/latest --histfile jitter.hist --out /tmp/plots\n",
	.notes =
	"PNGs: speed_vs_freq (the paper's Fig. 9: one line per amplitude, simulator and\n"
	"model), offset, accel (when the run has such trials), thermal (temperatures vs\n"
	"time, the 29.8 degC melting point, heater duty), tracking (goal vs present),\n"
	"latency (wake latency histogram, log y). One line per PNG on stdout: its path\n"
	"and what it shows; a plot without data says why instead. Malformed rows (a\n"
	"killed run's torn last line) are skipped and counted on stderr; a missing\n"
	"column is an error (exit 1) before anything is written.\n",
};

struct plot_opts {
	const char *run_dir, *out, *histfile;
	bool have_trial;
	uint64_t trial;
	unsigned width, height;
};

static int parse_size(const char *text, struct plot_opts *o)
{
	char w[32], err[160];
	const char *x = strchr(text, 'x');
	uint64_t a, b;

	if (!x || (size_t)(x - text) >= sizeof(w))
		return aalr_cli_usage("--size %s: want WIDTHxHEIGHT in pixels, each in [320, 8192]",
				      text);
	memcpy(w, text, (size_t)(x - text));
	w[x - text] = '\0';
	if (aalr_cli_parse_u64("--size", w, 320, 8192, &a, err, sizeof(err)) ||
	    aalr_cli_parse_u64("--size", x + 1, 320, 8192, &b, err, sizeof(err)))
		return aalr_cli_usage("--size %s: want WIDTHxHEIGHT in pixels, each in [320, 8192]",
				      text);
	o->width = (unsigned)a;
	o->height = (unsigned)b;
	return 0;
}

/* 0, or the exit code of a usage error (or of --help). */
static int parse_args(int argc, char **argv, struct plot_opts *o, bool *done)
{
	static const struct option longs[] = {
		{"out", required_argument, NULL, 'o'},	  {"histfile", required_argument, NULL, 'F'},
		{"trial", required_argument, NULL, 'T'}, {"size", required_argument, NULL, 'S'},
		{"help", no_argument, NULL, 'H'},	  {"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	char err[160];
	int c, ret;

	*o = (struct plot_opts){.width = 1200, .height = 800};
	*done = false;
	opterr = 0;
	optind = 0; /* glibc: a full rescan, whatever ran getopt before */
	while ((c = getopt_long(argc, argv, ":h", longs, NULL)) != -1) {
		switch (c) {
		case 'o': o->out = optarg; break;
		case 'F': o->histfile = optarg; break;
		case 'T':
			if (aalr_cli_parse_u64("--trial", optarg, 0, 1000000, &o->trial, err,
					       sizeof(err)))
				return aalr_cli_usage("%s", err);
			o->have_trial = true;
			break;
		case 'S':
			if ((ret = parse_size(optarg, o)) != 0)
				return ret;
			break;
		case 'h':
		case 'H': *done = true; return aalr_cli_help(&doc);
		case 'V': *done = true; return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind >= argc)
		return aalr_cli_usage("RUN_DIR: required (aalr plot --help)");
	o->run_dir = argv[optind++];
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (o->run_dir[0] == '\0')
		return aalr_cli_usage("RUN_DIR: empty");
	if (o->out && o->out[0] == '\0')
		return aalr_cli_usage("--out '': want a folder");
	if (o->histfile && o->histfile[0] == '\0')
		return aalr_cli_usage("--histfile '': want a file");
	return 0;
}

/* The state of one `aalr plot`, released by cleanup(). */
struct plot_run {
	struct plot_opts o;
	char tmpdir[PATH_MAX];
	char outdir[PATH_MAX];
	char thermal[PATH_MAX + 32], tracking[PATH_MAX + 32];
	char name[256];
	struct plot__trials trials;
	bool have_trials, have_tel;
	const struct plot__trial *track;
	struct plot__tel tel;
	struct plot__hist jitter;
	bool have_jitter;
};

static void cleanup(struct plot_run *p)
{
	DIR *d;
	struct dirent *e;
	char path[PATH_MAX + 300];

	plot__trials_free(&p->trials);
	plot__hist_free(&p->tel.hist);
	plot__hist_free(&p->jitter);
	if (!p->tmpdir[0])
		return;
	d = opendir(p->tmpdir);
	while (d && (e = readdir(d))) {
		if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
			continue;
		snprintf(path, sizeof(path), "%s/%s", p->tmpdir, e->d_name);
		unlink(path);
	}
	if (d)
		closedir(d);
	rmdir(p->tmpdir);
}

/* The first trial with a telemetry span, or trial --trial N. */
static int pick_trial(struct plot_run *p)
{
	for (size_t i = 0; i < p->trials.n; i++) {
		const struct plot__trial *t = &p->trials.v[i];

		if (p->o.have_trial ? t->index == (double)p->o.trial
				    : isfinite(t->seq_first) && t->seq_last >= t->seq_first) {
			p->track = t;
			return 0;
		}
	}
	if (p->o.have_trial)
		return aalr_cli_fail("--trial %llu: no such trial in %s/trials.csv",
				     (unsigned long long)p->o.trial, p->o.run_dir);
	return 0;
}

static int read_trials(struct plot_run *p)
{
	char path[PATH_MAX + 16], err[PATH_MAX + 200];
	int ret;

	snprintf(path, sizeof(path), "%s/trials.csv", p->o.run_dir);
	ret = plot__trials_read(path, &p->trials, err, sizeof(err));
	if (ret == -ENOENT)
		return 0;
	if (ret < 0)
		return aalr_cli_fail("%s", err);
	p->have_trials = true;
	if (p->trials.bad)
		aalr_cli_warn("%s: %llu malformed row%s skipped", path,
			      (unsigned long long)p->trials.bad, p->trials.bad == 1 ? "" : "s");
	return pick_trial(p);
}

static int read_tel(struct plot_run *p)
{
	char path[PATH_MAX + 16], err[PATH_MAX + 200];
	FILE *th, *tr;
	int ret;

	snprintf(path, sizeof(path), "%s/telemetry.csv", p->o.run_dir);
	snprintf(p->thermal, sizeof(p->thermal), "%s/thermal.dat", p->tmpdir);
	snprintf(p->tracking, sizeof(p->tracking), "%s/tracking.dat", p->tmpdir);
	th = fopen(p->thermal, "w");
	tr = fopen(p->tracking, "w");
	if (!th || !tr) {
		if (th)
			fclose(th);
		if (tr)
			fclose(tr);
		return aalr_cli_fail("%s: cannot write there: %s", p->tmpdir, strerror(errno));
	}
	ret = plot__tel_read(path, th, tr, p->track, p->have_jitter, &p->tel, err, sizeof(err));
	if (fclose(th) != 0 && ret == 0)
		ret = -EIO;
	if (fclose(tr) != 0 && ret == 0)
		ret = -EIO;
	if (ret == -ENOENT)
		return 0;
	if (ret == -EIO && !err[0])
		snprintf(err, sizeof(err), "%s: cannot write the plot data", p->tmpdir);
	if (ret < 0)
		return aalr_cli_fail("%s", err);
	p->have_tel = true;
	if (p->tel.bad)
		aalr_cli_warn("%s: %llu malformed row%s skipped", path, (unsigned long long)p->tel.bad,
			      p->tel.bad == 1 ? "" : "s");
	return 0;
}

static bool has_control(const char *s)
{
	for (; *s; s++)
		if ((unsigned char)*s < 0x20 || *s == 0x7f)
			return true;
	return false;
}

static int prepare(struct plot_run *p)
{
	char err[PATH_MAX + 200], real[PATH_MAX];
	struct stat st;
	const char *tmp = getenv("TMPDIR"), *base;
	int ret;

	if (stat(p->o.run_dir, &st) != 0)
		return aalr_cli_fail("%s: %s", p->o.run_dir, strerror(errno));
	if (!S_ISDIR(st.st_mode))
		return aalr_cli_fail("%s: not a folder", p->o.run_dir);
	base = realpath(p->o.run_dir, real) ? strrchr(real, '/') : NULL;
	snprintf(p->name, sizeof(p->name), "%s", base && base[1] ? base + 1 : p->o.run_dir);
	if (p->o.histfile) {
		ret = plot__histfile_read(p->o.histfile, &p->jitter, err, sizeof(err));
		if (ret < 0)
			return aalr_cli_fail("%s", err);
		p->have_jitter = true;
	}
	if ((ret = read_trials(p)) != 0)
		return ret;
	snprintf(p->tmpdir, sizeof(p->tmpdir), "%s/aalr-plot-XXXXXX", tmp && *tmp && !has_control(tmp) ? tmp : "/tmp");
	if (!mkdtemp(p->tmpdir)) {
		ret = aalr_cli_fail("%s: %s", p->tmpdir, strerror(errno));
		p->tmpdir[0] = '\0';
		return ret;
	}
	if ((ret = read_tel(p)) != 0)
		return ret;
	if (!p->have_trials && !p->have_tel)
		return aalr_cli_fail("%s: no trials.csv or telemetry.csv (not a run folder?)",
				     p->o.run_dir);
	if (p->o.out)
		snprintf(p->outdir, sizeof(p->outdir), "%s", p->o.out);
	else
		snprintf(p->outdir, sizeof(p->outdir), "%s/plots", p->o.run_dir);
	/* The PNGs' paths go into gnuplot's script, where they cannot be quoted. */
	if (has_control(p->outdir))
		return aalr_cli_fail("%s: a control character in the PNGs' folder name",
				     p->o.out ? "--out" : "RUN_DIR");
	if (mkdir(p->outdir, 0755) != 0 && errno != EEXIST)
		return aalr_cli_fail("%s: %s", p->outdir, strerror(errno));
	return 0;
}

/* One figure's line; counts PNGs and failures. */
static void report(const char *name, int ret, const struct plot__result *r, int *pngs,
		   int *fails)
{
	if (ret == 1) {
		printf("%s: %s\n", r->png, r->what);
		(*pngs)++;
	} else if (ret == 0) {
		printf("%s: %s (not plotted)\n", name, r->what);
	} else {
		(void)aalr_cli_fail("%s: %s", name, r->what);
		(*fails)++;
	}
}

static int draw(struct plot_run *p)
{
	struct plot__job j = {p->tmpdir, p->outdir, p->o.width, p->o.height, p->name};
	struct plot__result r;
	struct plot__trials none = {0};
	const struct plot__trials *t = p->have_trials ? &p->trials : &none;
	int pngs = 0, fails = 0, ret;

	if (p->have_trials) {
		ret = plot__fig_speed(&j, t, &r);
		report("speed_vs_freq", ret, &r, &pngs, &fails);
		ret = plot__fig_offset(&j, t, &r);
		report("offset", ret, &r, &pngs, &fails);
		ret = plot__fig_accel(&j, t, &r);
		report("accel", ret, &r, &pngs, &fails);
	}
	if (p->have_tel) {
		ret = plot__fig_thermal(&j, &p->tel, p->thermal, &r);
		report("thermal", ret, &r, &pngs, &fails);
		ret = plot__fig_tracking(&j, &p->tel, p->track, p->tracking, &r);
		report("tracking", ret, &r, &pngs, &fails);
	}
	if (p->have_jitter || p->have_tel) {
		ret = plot__fig_latency(&j, p->have_jitter ? &p->jitter : &p->tel.hist,
					p->have_jitter ? p->o.histfile : "telemetry.csv", &r);
		report("latency", ret, &r, &pngs, &fails);
	}
	if (fails)
		return 1;
	if (pngs == 0)
		return aalr_cli_fail("%s: nothing to plot", p->o.run_dir);
	return 0;
}

int aalr_plot_main(int argc, char **argv)
{
	struct plot_run p = {0};
	bool done;
	int ret = parse_args(argc, argv, &p.o, &done);

	if (ret != 0 || done)
		return ret;
	ret = prepare(&p);
	if (ret == 0)
		ret = draw(&p);
	cleanup(&p);
	return ret;
}

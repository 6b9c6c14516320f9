/* SPDX-License-Identifier: MIT */
/*
 * hmi/simrun's own helpers, shared by its .c files only (not a public
 * header): the three children, the world's configuration copy, the trials.
 * Everything here is [init] (a command-line program's main thread).
 */
#ifndef AALR_SIMRUN_INTERNAL_H
#define AALR_SIMRUN_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <sys/types.h>

#include "aalr_conf.h"

#define SIMRUN_LAST_LINES 8
#define SIMRUN_LINE_MAX 1024

/* One child process: its stdout and stderr on one pipe, every line copied
 * to its log file, the last few kept for a message naming it. */
struct simrun_child {
	const char *name;            /* "aalr-sim", "aalr-rt", "aalr-supervisor" */
	pid_t pid;                   /* 0: not running (never started, or reaped) */
	int out;                     /* the pipe's read end, -1 when closed */
	FILE *log;
	char log_path[256];
	char part[SIMRUN_LINE_MAX];  /* a line not yet ended */
	size_t part_len;
	char last[SIMRUN_LAST_LINES][SIMRUN_LINE_MAX];
	unsigned n_lines;            /* lines seen, the ring's write position */
	bool ready;
	bool stopping;               /* we asked it to end: its exit is no failure */
	bool said;                   /* its end was reported */
	int status;                  /* wait status, once reaped */
	bool reaped;
};

/* Start @argv (argv[0] the program's path) as @c, in its own process group
 * (so a terminal's Ctrl-C reaches aalr only, which then stops the children
 * in order) and with SIGTERM when aalr dies; output to @log_path. 0 or
 * -errno with the reason in @err. */
int simrun__child_start(struct simrun_child *c, char *const argv[], const char *log_path,
			char *err, size_t errlen);

/* Read what @c has written: each whole line is logged, kept and handed to
 * @on_line. Returns 0, or -EPIPE once the pipe is at its end. */
int simrun__child_read(struct simrun_child *c, void (*on_line)(void *ctx,
			struct simrun_child *c, const char *line), void *ctx);

/* Reap @c if it has ended (no wait): true when it has (now or before). */
bool simrun__child_reap(struct simrun_child *c);

/* "NAME exited with status N" / "killed by signal S" into @buf. */
void simrun__child_how(const struct simrun_child *c, char *buf, size_t len);

/* Its last lines, oldest first, each "  | LINE\n", to @f. */
void simrun__child_tail(const struct simrun_child *c, FILE *f);

/* Close the pipe and the log (after the reap). */
void simrun__child_close(struct simrun_child *c);

/* ---- the world: paths and the configuration copy ---- */

/* @rel (e.g. "config/sim.ini") found relative to the working directory, the
 * source tree this binary was built from, or an installed tree
 * (BINDIR/../share/aalr/): its path in @out (@len bytes). 0 or -ENOENT. */
int simrun__find(const char *rel, const char *bindir, char *out, size_t len);

/* Write @c to @path as an INI file the three programs load (aalr_conf_print):
 * 0 or -errno with the reason. */
int simrun__config_copy(struct aalr_conf *c, const char *path, char *err, size_t errlen);

/* The folder aalr-supervisor opened under @runs_dir for the script it named
 * @name ("script: started NAME"): `latest` when it names one of @name's
 * ("<UTC>-NAME"), else the newest "<UTC>-NAME" (a script that ended before
 * we looked has moved `latest` on to the next session's folder). 0 and
 * "RUNS_DIR/FOLDER" in @out (@len bytes); -ENOENT (none), -ENAMETOOLONG
 * (longer than @len), with @out empty. */
int simrun__run_dir(const char *runs_dir, const char *name, char *out, size_t len);

/* @from's bytes into @to (created 0644, or truncated): 0 or -errno with
 * the reason naming the file. */
int simrun__file_copy(const char *from, const char *to, char *err, size_t errlen);

/* ---- trials ---- */

struct simrun_trial {
	unsigned index;
	double amplitude_deg, freq_hz, accel_dps2, offset_deg;
	double speed_truth_mm_s, speed_pred_mm_s;
	unsigned faults;
	unsigned sweep_k, sweep_n;   /* a sweep's trial K of N; 0 of 0 for a trial{} */
	double sweep_left_s;         /* the script's seconds left in the sweep after it */
};

/* Parse the supervisor's trial line ("... trial: trial N label=... ");
 * 0, or -EINVAL when a field is missing or a sweep=K/N is malformed
 * (K in 1..N; without one the trial is not a sweep's). NaN speeds parse
 * (as "nan"). */
int simrun__trial_parse(const char *line, struct simrun_trial *t);

/* The paper's reported mean speed at @t's point (mm/s), or NaN where it
 * reports none (Hu et al. §IV-A: 13, 42, 46, 77 mm/s). */
double simrun__trial_paper_mm_s(const struct simrun_trial *t);

/* One trial as a line for people (no newline). */
void simrun__trial_row(const struct simrun_trial *t, char *buf, size_t len);

/* The table of @n trials with the paper's values beside them, to @f. */
void simrun__trial_table(const struct simrun_trial *t, size_t n, FILE *f);

#endif /* AALR_SIMRUN_INTERNAL_H */

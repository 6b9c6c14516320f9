/* SPDX-License-Identifier: MIT */
/* For hmi/ctl's own files only. */
#ifndef AALR_CTL_INTERNAL_H
#define AALR_CTL_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "sup_socket.h"

/* What every command's options and operands decided. */
struct ctl {
	const char *cmd;            /* "status", "mode", ... */
	const char *config;         /* --config, $AALR_CONFIG or a default; NULL none found */
	const char *socket_opt;     /* --socket */
	char socket[128];           /* the control socket's path */
	bool json;
	bool follow;                /* run: print the trials as they finish */
	int timeout_ms;             /* --timeout: per answer (default 10 s) */
	bool timeout_set;           /* --timeout given: also bounds mode, run and log */
	const char *operand;        /* mode's, heat's, run's, trials' */
	/* row */
	double amplitude_deg, freq_hz, accel_reg, offset_deg;
	bool have_amplitude, have_freq, have_accel, have_offset;
	long zone;                  /* heat --zone; 0 all */
	uint64_t count;             /* log --count; 0 no limit */
	struct sup_sock_client *c;
};

/* ctl_conn.c */
/* The socket path from --socket, else the config's [supervisor] socket.
 * 0, or 1 with the reason printed (the exit code). [init] */
int ctl__resolve(struct ctl *g);
/* Connect: 0, or 1 with the reason printed ("aalr-supervisor is not
 * running (no socket at PATH): ..."). [init] */
int ctl__connect(struct ctl *g, struct sup_sock_client **out);
/* Call @method with @params (stolen; NULL none): 0 and *result (a new
 * reference), or 1 with the refusal printed (stderr, and with --json also
 * {"error": {...}} on stdout). */
int ctl__call(struct ctl *g, struct sup_sock_client *c, const char *method, json_t *params,
	      json_t **result);
/* Print @j as one compact JSON line on stdout; 0, or 1 when stdout failed. */
int ctl__print_json(const json_t *j);
/* Milliseconds left before @deadline_ns (CLOCK_MONOTONIC; 0: none, then
 * @cap_ms); 0 once passed. */
int ctl__left_ms(int64_t deadline_ns, int cap_ms);
int64_t ctl__now_ns(void);

/* ctl_show.c: the readable forms. */
void ctl__show_status(const json_t *st);
void ctl__show_event(const json_t *params);
void ctl__show_trial_header(void);
void ctl__show_trial(const json_t *t);
void ctl__show_runs(const json_t *r);
/* A number member of @o, NaN when absent or null. */
double ctl__num(const json_t *o, const char *key);
const char *ctl__str(const json_t *o, const char *key);

/* ctl_cmd.c: the commands; each returns the exit code. */
int ctl__simple(struct ctl *g);   /* status, stop, abort, reset, estop, runs, row, heat */
int ctl__mode(struct ctl *g);
int ctl__run(struct ctl *g);
int ctl__log(struct ctl *g);
int ctl__trials(struct ctl *g);

/* ctl_trials.c: trials.csv of a run folder as an array of objects (the
 * header's names as keys, numbers where a cell is one, null when empty).
 * 0, or -errno with the reason in @err. */
int ctl__trials_csv(const char *path, json_t **out, char *err, size_t errlen);

#endif /* AALR_CTL_INTERNAL_H */

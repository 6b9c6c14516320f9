/* SPDX-License-Identifier: MIT */
/* For supervisor/app's own files only. */
#ifndef SUP_APP_INTERNAL_H
#define SUP_APP_INTERNAL_H

#include <limits.h>

#include "aalr_client.h"
#include "aalr_seq.h"
#include "aalr_status.h"
#include "sim_truth.h"
#include "sup_app.h"
#include "sup_logger.h"
#include "sup_probe.h"
#include "sup_socket.h"
#include "swim.h"

#define SUP_APP__FAULT_TIMES 64u
/* The trials the socket's `trials` lists (the latest). */
#define SUP_APP__TRIALS 256u

struct sup_app {
	struct sup_app_config cfg;
	/* [supervisor] runs_dir made absolute at start-up: what the logger
	 * writes in and what the socket names (runs, status' log.dir), so a
	 * client in another working directory finds those folders */
	char runs_dir[PATH_MAX];
	struct aalr_client cl;
	bool attached;
	int epfd, tfd, sfd;
	int64_t tick_ns;
	struct modes m;
	struct modes_out out;
	/* the RT side */
	struct aalr_abi_status st;
	bool have_status;
	bool ready;
	bool stop;
	/* the sim's truth */
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	bool have_truth;
	double truth_speed_mps;  /* the last read; NaN none */
	/* telemetry */
	struct aalr_seq seq;
	struct aalr_abi_telemetry rec;  /* one popped when there is no logger */
	uint64_t last_tel_seq;
	/* the run log (NULL: none, the loop drains the ring itself) */
	struct sup_log *log;
	bool log_said_stop;        /* its stop printed, for this folder */
	uint64_t log_written_base, log_lost_base; /* closed folders' counts */
	uint64_t log_lines_base;
	struct sup_app_acc *hist;  /* SUP_APP_HISTORY */
	struct sup_app_acc sum;    /* the running sums */
	/* the plant model, driven by the measured angles */
	struct sup_app_model model;
	/* the joints' thermal model, driven by the PID's duty (time left) */
	struct sup_app_heat heat;
	/* the sweep under way (sweep_on), as its last progress said at sweep_ns */
	struct sup_script_progress sweep;
	bool sweep_on;
	int64_t sweep_ns;
	/* fault events' times, for the trials */
	int64_t fault_t[SUP_APP__FAULT_TIMES];
	uint32_t n_fault_t;
	/* the control socket (NULL: none configured) */
	struct sup_sock *sock;
	struct sup_script_trial trials[SUP_APP__TRIALS];
	uint32_t n_trials;
	/* the script */
	struct sup_script *script;
	int script_mode;           /* the mode() asked: enum sup_script_mode, -1 none */
	/* the stiffness probe (app_probe.c) */
	struct sup_probe probe;
	int probe_owner;           /* enum sup_app__probe_owner */
	bool probe_started;        /* sup_probe_begin() took the arms */
	int64_t probe_wanted_ns;
	int probe_rc;              /* a script's: 0 running, 1 done, -errno */
	double probe_k;            /* a script's answer: the weakest arm's K_J */
	bool probe_rigid;
	int exit_code;
	struct sup_app_counts counts;
};

/* app_loop.c */
/* One line on stdout, and as a note in the run log when there is one. */
void sup_app__say(struct sup_app *a, const char *what, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
void sup_app__handle_out(struct sup_app *a);
int sup_app__push_own(struct sup_app *a, struct aalr_abi_setpoint *sp);

/* app_trial.c */
/* Service the run log (or pop the ring without one): every record once
 * through sup_app__take(). */
void sup_app__drain(struct sup_app *a);
/* One telemetry record: the gap accounting, the trials' sums, the model. */
void sup_app__take(void *ctx, const struct aalr_abi_telemetry *t);
/* Before a folder switch: its counts into the totals. */
void sup_app__log_fold(struct sup_app *a);
uint32_t sup_app__faults_between(const struct sup_app *a, int64_t t0, int64_t t1);

/* app_loop.c: a script from text (@name its name in errors and the
 * folder); a script's end (its folder closed, the safe state done). */
int sup_app__run_text(struct sup_app *a, const char *name, const char *text, size_t len,
		      char *err, size_t errlen);
void sup_app__script_end(struct sup_app *a);

/* app_rpc.c: the control socket's server and its notifications. */
int sup_app__rpc_open(struct sup_app *a, char *err, size_t errlen);
void sup_app__rpc_event(struct sup_app *a, const struct aalr_abi_event *ev);
void sup_app__rpc_line(struct sup_app *a, const char *text);
void sup_app__rpc_tick(struct sup_app *a);

/* app_probe.c: who asked for the probe that runs. */
enum sup_app__probe_owner {
	SUP_APP__PROBE_NONE = 0,
	SUP_APP__PROBE_MODES,  /* TO_AERIAL.PROBING; its result goes to the machine */
	SUP_APP__PROBE_SCRIPT, /* probe_stiffness(); its result to the script */
};
void sup_app__probe_want(struct sup_app *a, enum sup_app__probe_owner owner);
/* Once per tick, after the status was read: begin, step, push, finish. */
void sup_app__probe_tick(struct sup_app *a);

/* app_host.c */
const char *sup_app__mode_name(uint32_t state);
int sup_app__heat(struct sup_app *a, uint32_t zone_mask, double target_c);
void sup_app__host(struct sup_app *a, struct sup_script_host *h);
void sup_app__abort_safe(struct sup_app *a, const char *reason);

#endif /* SUP_APP_INTERNAL_H */

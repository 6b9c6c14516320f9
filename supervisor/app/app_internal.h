/* SPDX-License-Identifier: MIT */
/* For supervisor/app's own files only. */
#ifndef SUP_APP_INTERNAL_H
#define SUP_APP_INTERNAL_H

#include "aalr_client.h"
#include "aalr_seq.h"
#include "aalr_status.h"
#include "sim_truth.h"
#include "sup_app.h"
#include "swim.h"

#define SUP_APP__FAULT_TIMES 64u

struct sup_app {
	struct sup_app_config cfg;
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
	struct aalr_abi_telemetry batch[SUP_APP_BATCH];
	uint64_t last_tel_seq;
	sup_app_sink_fn sink;
	void *sink_ctx;
	struct sup_app_acc *hist;  /* SUP_APP_HISTORY */
	struct sup_app_acc sum;    /* the running sums */
	/* the plant model, driven by the measured angles */
	struct sup_app_model model;
	/* fault events' times, for the trials */
	int64_t fault_t[SUP_APP__FAULT_TIMES];
	uint32_t n_fault_t;
	/* the script */
	struct sup_script *script;
	int script_mode;           /* the mode() asked: enum sup_script_mode, -1 none */
	int exit_code;
	struct sup_app_counts counts;
};

/* app_loop.c */
void sup_app__say(const char *what, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void sup_app__handle_out(struct sup_app *a);
int sup_app__push_own(struct sup_app *a, struct aalr_abi_setpoint *sp);

/* app_trial.c */
void sup_app__drain(struct sup_app *a);
uint32_t sup_app__faults_between(const struct sup_app *a, int64_t t0, int64_t t1);

/* app_host.c */
void sup_app__host(struct sup_app *a, struct sup_script_host *h);
void sup_app__abort_safe(struct sup_app *a, const char *reason);

#endif /* SUP_APP_INTERNAL_H */

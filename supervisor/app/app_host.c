/* SPDX-License-Identifier: MIT */
/* The script's robot (struct sup_script_host) on the real one: the mode
 * machine for mode/row/stop, setpoints beside it for heat, the status and
 * the telemetry history for sample and trial. Every callback returns at
 * once; the loop carries the rest. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "aalr_time.h"
#include "app_internal.h"

static int64_t h_now(void *ctx)
{
	(void)ctx;
	return aalr_mono_ns();
}

static int request(struct sup_app *a, enum modes_in kind)
{
	int rc = modes_request(&a->m, kind, aalr_mono_ns(), &a->out);

	sup_app__handle_out(a);
	return rc;
}

static int h_mode_begin(void *ctx, enum sup_script_mode m)
{
	struct sup_app *a = ctx;
	int rc = request(a, m == SUP_SCRIPT_AQUATIC ? MODES_IN_REQ_AQUATIC : MODES_IN_REQ_AERIAL);

	a->script_mode = rc == 0 ? (int)m : -1;
	return rc;
}

static int h_mode_poll(void *ctx)
{
	struct sup_app *a = ctx;
	uint32_t s = a->m.state;

	if (a->script_mode < 0)
		return -EINVAL;
	if (s == MODES_FAULT || s == MODES_FAULT_RESETTING || s == MODES_ESTOP ||
	    s == MODES_AQUATIC_HALTED)
		return -EIO;
	if (a->script_mode == SUP_SCRIPT_AQUATIC)
		return s == MODES_AQUATIC ? 1 : s == MODES_TO_AQUATIC ? 0 : -EIO;
	return s == MODES_AERIAL ? 1 : 0;
}

static int h_row(void *ctx, const struct sup_script_row *r)
{
	struct sup_app *a = ctx;
	struct modes_input in = {.kind = MODES_IN_REQ_ROW, .now_ns = aalr_mono_ns()};
	const char *why = NULL;
	int rc;

	if (sup_app_row_params(r, &a->cfg.conf.envelope, &in.row, &why) != 0) {
		sup_app__say(a, "script", "row refused: %s", why);
		return -EINVAL;
	}
	rc = modes_feed(&a->m, &in, &a->out);
	sup_app__handle_out(a);
	return rc;
}

static int h_stop(void *ctx)
{
	return request(ctx, MODES_IN_REQ_STOP);
}

int sup_app__heat(struct sup_app *a, uint32_t zone_mask, double target_c)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HEAT, .zone_mask = zone_mask,
				       .on = target_c > 0};

	for (uint32_t z = 0; z < AALR_ABI_MAX_ZONES; z++)
		sp.target_c[z] = (zone_mask >> z & 1u) && target_c > 0 ? target_c : 0;
	return sup_app__push_own(a, &sp);
}

static int h_heat(void *ctx, uint32_t zone_mask, double target_c)
{
	struct sup_app *a = ctx;
	uint32_t all = (1u << a->cfg.conf.n_zones) - 1u;

	if (!(zone_mask != 0 && (zone_mask & ~all) == 0))
		return -EINVAL;
	return sup_app__heat(a, zone_mask, target_c);
}

/* In AERIAL only: the arms are homed to the probe's held angle and the
 * joints should be rigid; elsewhere a probe would fight the machine. */
static int h_probe_begin(void *ctx)
{
	struct sup_app *a = ctx;

	if (a->m.state != MODES_AERIAL || a->probe_owner != SUP_APP__PROBE_NONE) {
		sup_app__say(a, "script", "probe_stiffness refused: only in AERIAL, none running");
		return -EBUSY;
	}
	sup_app__probe_want(a, SUP_APP__PROBE_SCRIPT);
	return 0;
}

static int h_probe_poll(void *ctx, double *k_nm_rad, bool *rigid)
{
	struct sup_app *a = ctx;

	if (a->probe_rc == 0 && a->probe_owner != SUP_APP__PROBE_SCRIPT)
		return -EIO; /* taken away before it ended */
	if (a->probe_rc != 1)
		return a->probe_rc;
	*k_nm_rad = a->probe_k;
	*rigid = a->probe_rigid;
	return 1;
}

/* sample().mode: the machine's states in sup_script_sample's 15 characters. */
static const char *const mode_names[MODES_STATE_COUNT] = {
	[MODES_START] = "start",
	[MODES_AERIAL] = "aerial",
	[MODES_TO_AQUATIC] = "to_aquatic",
	[MODES_AQUATIC] = "aquatic",
	[MODES_AQUATIC_HALTED] = "aquatic_halted",
	[MODES_TO_AERIAL_STOPPING] = "to_aerial_stop",
	[MODES_TO_AERIAL_HOMING] = "to_aerial_home",
	[MODES_TO_AERIAL_COOLING] = "to_aerial_cool",
	[MODES_TO_AERIAL_PROBING] = "to_aerial_probe",
	[MODES_FAULT] = "fault",
	[MODES_FAULT_RESETTING] = "fault_reset",
	[MODES_ESTOP] = "estop",
};
_Static_assert(sizeof("to_aerial_probe") <= sizeof(((struct sup_script_sample *)0)->mode),
	       "mode names fit");

const char *sup_app__mode_name(uint32_t state)
{
	return state < MODES_STATE_COUNT ? mode_names[state] : "?";
}

static int h_sample(void *ctx, struct sup_script_sample *out)
{
	struct sup_app *a = ctx;
	const struct aalr_abi_status *st = &a->st;

	memset(out, 0, sizeof(*out));
	out->t_ns = aalr_mono_ns();
	out->seq = a->last_tel_seq;
	snprintf(out->mode, sizeof(out->mode), "%s",
		 a->m.state < MODES_STATE_COUNT ? mode_names[a->m.state] : "?");
	out->angle_deg = out->speed_mm_s = NAN;
	if (!a->have_status)
		return 0;
	out->rowing = st->state == AALR_STATE_ROWING;
	out->fault = st->fault;
	if (st->n_arms > 0)
		out->angle_deg = a->cfg.conf.arms[0].direction *
				 (st->arms[0].now.present_mdeg / 1000.0 -
				  a->cfg.conf.arms[0].zero_offset_deg);
	out->speed_mm_s = 1000 * a->truth_speed_mps;
	out->n_zones = st->n_zones < SUP_SCRIPT_MAX_ZONES ? st->n_zones : SUP_SCRIPT_MAX_ZONES;
	for (uint32_t z = 0; z < out->n_zones; z++)
		out->temp_c[z] = st->zones[z].now.temp_mc == INT32_MAX
					 ? NAN : st->zones[z].now.temp_mc / 1000.0;
	return 0;
}

static int h_mark(void *ctx, const char *label)
{
	struct sup_app *a = ctx;

	sup_app__say(a, "script", "mark %s", label);
	return 0;
}

static int h_log(void *ctx, const char *text)
{
	struct sup_app *a = ctx;

	sup_app__say(a, "script", "log %s", text);
	return 0;
}

static int h_trial(void *ctx, struct sup_script_trial *t)
{
	struct sup_app *a = ctx;
	char line[768];

	/* the records up to the measurement's end may still sit in the ring */
	sup_app__drain(a);
	(void)sup_app_trial_means(a->hist, a->cfg.conf.n_zones, t);
	t->faults = sup_app__faults_between(a, t->start_ns, t->end_ns);
	sup_app_trial_line(t, line, sizeof(line));
	sup_app__say(a, "trial", "%s", line);
	if (a->log)
		(void)sup_log_trial(a->log, t); /* no room: counted in lines_lost */
	a->trials[a->n_trials++ % SUP_APP__TRIALS] = *t;
	a->counts.trials++;
	return 0;
}

/* A sweep's progress, kept for the status; its end clears it. */
static int h_progress(void *ctx, const struct sup_script_progress *p)
{
	struct sup_app *a = ctx;

	a->sweep = *p;
	a->sweep_ns = h_now(ctx);
	a->sweep_on = p->done < p->total;
	return 0;
}

void sup_app__abort_safe(struct sup_app *a, const char *reason)
{
	bool off = a->cfg.conf.supervisor.abort_heat == AALR_CONF_ABORT_HEAT_OFF;

	sup_app__say(a, "script", "aborted: %s", reason);
	sup_app__say(a, "script", "safe state: stop at a stroke end, %s",
		     off ? "every zone off" : "heat held");
	/* STOP is the machine's at a stroke end; refused (-EBUSY) where nothing rows */
	(void)request(a, MODES_IN_REQ_STOP);
	if (off && a->cfg.conf.n_zones)
		(void)sup_app__heat(a, (1u << a->cfg.conf.n_zones) - 1u, 0);
}

static void h_on_abort(void *ctx, const char *reason)
{
	sup_app__abort_safe(ctx, reason);
}

void sup_app__host(struct sup_app *a, struct sup_script_host *h)
{
	*h = (struct sup_script_host){
		.ctx = a,
		.now_ns = h_now,
		.mode_begin = h_mode_begin,
		.mode_poll = h_mode_poll,
		.row = h_row,
		.stop = h_stop,
		.heat = h_heat,
		.probe_begin = h_probe_begin,
		.probe_poll = h_probe_poll,
		.sample = h_sample,
		.mark = h_mark,
		.log = h_log,
		.trial = h_trial,
		.progress = h_progress,
		.on_abort = h_on_abort,
	};
}

/* SPDX-License-Identifier: MIT */
/*
 * The telemetry drain and what the trials need from it: prefix sums per
 * record (temperatures, the sim's true speed, the plant model's predicted
 * speed), so a trial's means over any seq range still in the history are
 * two look-ups, whatever the range.
 */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "app_internal.h"

/* The model steps 1 ms; a record more than this after the one before (a
 * gap, a supervisor that was away) starts it again from rest. */
#define MODEL_GAP_NS 100000000LL
#define MODEL_DT_NS 1000000LL

void sup_app_model_init(struct sup_app_model *m, const struct aalr_conf *c)
{
	const char *why = NULL;

	memset(m, 0, sizeof(*m));
	swim_config_default(&m->sc);
	m->sc.four_arms = true;
	m->sc.body = c->sim.body == AALR_CONF_BODY_PLANAR ? SWIM_PLANAR
		     : c->sim.body == AALR_CONF_BODY_HELD  ? SWIM_HELD : SWIM_RAIL;
	for (unsigned i = 0; i < AALR_ABI_MAX_ARMS; i++) {
		m->direction[i] = c->arms[i].direction;
		m->zero_offset_deg[i] = c->arms[i].zero_offset_deg;
	}
	m->on = c->n_arms == SWIM_MAX_ARMS && swim_init(&m->swim, &m->sc, &why) == 0;
}

/* Arm @i's stroke angle and rate from its servo's present position. */
static struct swim_servo_motion motion(const struct sup_app_model *m, unsigned i,
				       const struct aalr_abi_arm_sample *s)
{
	return (struct swim_servo_motion){
		.pos_deg = m->direction[i] * (s->present_mdeg / 1000.0 - m->zero_offset_deg[i]),
		.vel_dps = m->direction[i] * s->velocity_mdeg_s / 1000.0,
	};
}

double sup_app_model_step(struct sup_app_model *m, const struct aalr_abi_telemetry *t)
{
	struct swim_servo_motion mo[SWIM_MAX_ARMS];
	const char *why = NULL;
	int64_t dt;

	if (!m->on)
		return NAN;
	for (unsigned i = 0; i < SWIM_MAX_ARMS; i++) {
		if (!t->arms[i].reply_ok)
			return NAN;
		mo[i] = motion(m, i, &t->arms[i]);
	}
	dt = t->t_mono_ns - m->t_ns;
	if (m->t_ns == 0 || !(dt > 0 && dt <= MODEL_GAP_NS)) {
		(void)swim_init(&m->swim, &m->sc, &why); /* from rest: checked in init */
		m->t_ns = t->t_mono_ns;
		return NAN;
	}
	for (; m->t_ns + MODEL_DT_NS <= t->t_mono_ns; m->t_ns += MODEL_DT_NS)
		swim_couple_step(&m->swim, mo);
	return swim_speed_mps(&m->swim);
}

static void account(struct sup_app *a, const struct aalr_abi_telemetry *t)
{
	struct sup_app_acc *s = &a->sum;
	double pred = sup_app_model_step(&a->model, t);

	sup_app_heat_take(&a->heat, t, a->cfg.conf.n_zones);

	s->seq = t->seq;
	s->n += 1;
	if (isfinite(a->truth_speed_mps)) {
		s->truth_sum += a->truth_speed_mps;
		s->truth_n += 1;
	}
	if (isfinite(pred)) {
		s->pred_sum += pred;
		s->pred_n += 1;
	}
	for (unsigned z = 0; z < a->cfg.conf.n_zones && z < AALR_ABI_MAX_ZONES; z++)
		if (t->zones[z].temp_mc != INT32_MAX) {
			s->temp_sum[z] += t->zones[z].temp_mc / 1000.0;
			s->temp_n[z] += 1;
		}
	a->hist[t->seq % SUP_APP_HISTORY] = *s;
}

/* The sim's true speed, once per drain (the truth has no seq: each record
 * of this drain gets the speed read now). */
static void read_truth(struct sup_app *a)
{
	struct sim_truth t;

	a->truth_speed_mps = NAN;
	if (a->have_truth && aalr_status_read(&a->truth, &t, 0, NULL) == 0 &&
	    t.version == SIM_TRUTH_VERSION)
		a->truth_speed_mps = t.body_speed_mps;
}

void sup_app__take(void *ctx, const struct aalr_abi_telemetry *t)
{
	struct sup_app *a = ctx;

	if (aalr_seq_observe(&a->seq, t->seq, NULL) < 0)
		return; /* stale: counted in seq.stale */
	account(a, t);
	a->last_tel_seq = t->seq;
}

/* The logger's stop, said once per folder; its counts over every folder. */
static void log_check(struct sup_app *a)
{
	struct sup_log_status st;

	sup_log_status(a->log, &st);
	if (st.state == SUP_LOG_LOGGING) {
		a->log_said_stop = false;
	} else if (!a->log_said_stop) {
		a->log_said_stop = true;
		a->counts.log_stops++;
		sup_app__say(a, "log", "stopped: %s; telemetry counted, not written, from now on; "
				       "RT and the robot are unaffected", st.reason);
	}
	a->counts.log_written = a->log_written_base + st.records_written;
	a->counts.log_lost = a->log_lost_base + st.records_lost;
	a->counts.log_lines_lost = a->log_lines_base + st.lines_lost;
}

void sup_app__log_fold(struct sup_app *a)
{
	struct sup_log_status st;

	if (!a->log)
		return;
	sup_log_status(a->log, &st);
	a->log_written_base += st.records_written;
	a->log_lost_base += st.records_lost;
	a->log_lines_base += st.lines_lost;
}

void sup_app__drain(struct sup_app *a)
{
	read_truth(a);
	if (a->log) {
		/* ~64 records a call while buffers are free: a few calls empty
		 * a tick's worth; what stays waits for the next tick */
		for (int i = 0; i < 64 && sup_log_service(a->log) > 0; i++)
			;
		log_check(a);
	} else {
		for (uint32_t n = 0; n < AALR_ABI_TELEMETRY_CAPACITY &&
				     aalr_client_pop_telemetry(&a->cl, &a->rec) == 0; n++)
			sup_app__take(a, &a->rec);
	}
	a->counts.telemetry = a->seq.received;
	a->counts.telemetry_lost = a->seq.lost;
	a->counts.telemetry_gaps = a->seq.gaps;
	a->counts.telemetry_stale = a->seq.stale;
}

uint32_t sup_app__faults_between(const struct sup_app *a, int64_t t0, int64_t t1)
{
	uint32_t n = 0, have = a->n_fault_t < SUP_APP__FAULT_TIMES ? a->n_fault_t
								   : SUP_APP__FAULT_TIMES;

	for (uint32_t i = 0; i < have; i++)
		if (a->fault_t[i] >= t0 && a->fault_t[i] <= t1)
			n++;
	return n;
}

static double mean(double sum, double n)
{
	return n > 0 ? sum / n : NAN;
}

int sup_app_trial_means(const struct sup_app_acc *h, uint32_t n_zones, struct sup_script_trial *t)
{
	const struct sup_app_acc *lo = &h[t->seq_first % SUP_APP_HISTORY];
	const struct sup_app_acc *hi = &h[t->seq_last % SUP_APP_HISTORY];

	t->speed_truth_mm_s = t->speed_pred_mm_s = NAN;
	t->n_zones = n_zones < SUP_SCRIPT_MAX_ZONES ? n_zones : SUP_SCRIPT_MAX_ZONES;
	for (uint32_t z = 0; z < SUP_SCRIPT_MAX_ZONES; z++)
		t->temp_c[z] = NAN;
	if (!(t->seq_first > 0 && t->seq_last > t->seq_first && lo->seq == t->seq_first &&
	      hi->seq == t->seq_last && t->seq_last - t->seq_first < SUP_APP_HISTORY))
		return -ERANGE;
	t->speed_truth_mm_s = 1000 * mean(hi->truth_sum - lo->truth_sum, hi->truth_n - lo->truth_n);
	t->speed_pred_mm_s = 1000 * mean(hi->pred_sum - lo->pred_sum, hi->pred_n - lo->pred_n);
	for (uint32_t z = 0; z < t->n_zones && z < AALR_ABI_MAX_ZONES; z++)
		t->temp_c[z] = mean(hi->temp_sum[z] - lo->temp_sum[z], hi->temp_n[z] - lo->temp_n[z]);
	return 0;
}

void sup_app_trial_line(const struct sup_script_trial *t, char *buf, size_t len)
{
	char sweep[64] = "";
	size_t n;

	if (t->sweep_n)
		snprintf(sweep, sizeof(sweep), " sweep=%" PRIu32 "/%" PRIu32 " sweep_left_s=%.0f",
			 t->sweep_k, t->sweep_n, t->sweep_left_s);

	n = (size_t)snprintf(buf, len,
			     "trial %" PRIu32 " label=%s%s amplitude_deg=%g freq_hz=%g accel_dps2=%g "
			     "offset_deg=%g settle_s=%g measure_s=%g seq=%" PRIu64 "..%" PRIu64
			     " speed_truth_mm_s=%.3f speed_pred_mm_s=%.3f faults=%" PRIu32 " temp_c=",
			     t->index, t->label[0] ? t->label : "-", sweep, t->p.amplitude_deg, t->p.freq_hz,
			     t->p.accel_dps2, t->p.offset_deg, t->settle_s, t->measure_s, t->seq_first,
			     t->seq_last, t->speed_truth_mm_s, t->speed_pred_mm_s, t->faults);
	for (uint32_t z = 0; z < t->n_zones && n < len; z++)
		n += (size_t)snprintf(buf + n, len - n, "%s%.2f", z ? "," : "", t->temp_c[z]);
}

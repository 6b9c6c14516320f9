/* SPDX-License-Identifier: MIT */
/*
 * The text of the run folder's files. The ABI's fixed-point integers are
 * printed as decimals by integer arithmetic (mdeg -> deg with three
 * decimals, urad -> rad with six), so a row says exactly what RT sent.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "logger_internal.h"
#include "sup_script.h"

struct out {
	char *p;
	size_t cap, len;
	bool full;
};

static void put(struct out *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(struct out *o, const char *fmt, ...)
{
	va_list ap;
	int n;

	if (o->full)
		return;
	va_start(ap, fmt);
	n = vsnprintf(o->p + o->len, o->cap - o->len, fmt, ap);
	va_end(ap);
	if (n < 0 || (size_t)n >= o->cap - o->len) {
		o->full = true;
		return;
	}
	o->len += (size_t)n;
}

static size_t done(struct out *o)
{
	return o->full ? 0 : o->len;
}

/* @v / 10^@digits, every digit kept. */
static void put_fixed(struct out *o, int64_t v, unsigned digits)
{
	static const uint64_t scale[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000,
					 100000000, 1000000000};
	uint64_t a = v < 0 ? (uint64_t)0 - (uint64_t)v : (uint64_t)v;

	put(o, "%s%" PRIu64 ".%0*" PRIu64, v < 0 ? "-" : "", a / scale[digits], (int)digits,
	    a % scale[digits]);
}

/* NaN and Inf become an empty cell (pandas reads it as NaN). */
static void put_double(struct out *o, double v)
{
	if (isfinite(v))
		put(o, "%.9g", v);
}

size_t sup_log__tel_header(char *p, size_t cap, uint32_t n_arms, uint32_t n_zones)
{
	struct out o = {p, cap, 0, false};

	put(&o, "seq,t_mono_s,wake_latency_ns,step_ns,state,fault,phase_rad,strokes,overruns");
	for (uint32_t i = 1; i <= n_arms; i++)
		put(&o, ",arm%u_goal_deg,arm%u_present_deg,arm%u_velocity_deg_s,arm%u_current_A,"
			"arm%u_hw_error,arm%u_alert,arm%u_torque_on,arm%u_reply_ok",
		    i, i, i, i, i, i, i, i);
	for (uint32_t i = 1; i <= n_zones; i++)
		put(&o, ",zone%u_temp_degC,zone%u_target_degC,zone%u_duty_permille,"
			"zone%u_heater_on,zone%u_fault,zone%u_sample_age_s",
		    i, i, i, i, i, i);
	put(&o, "\n");
	return done(&o);
}

size_t sup_log__tel_row(char *p, size_t cap, const struct aalr_abi_telemetry *t,
			uint32_t n_arms, uint32_t n_zones)
{
	struct out o = {p, cap, 0, false};

	put(&o, "%" PRIu64 ",", t->seq);
	put_fixed(&o, t->t_mono_ns, 9);
	put(&o, ",%" PRIu32 ",%" PRIu32 ",%s,%s,", t->wake_latency_ns, t->step_ns,
	    aalr_abi_state_name(t->state), aalr_abi_fault_name(t->fault));
	put_fixed(&o, t->phase_urad, 6);
	put(&o, ",%" PRIu32 ",%" PRIu64, t->strokes, t->overruns);
	for (uint32_t i = 0; i < n_arms; i++) {
		const struct aalr_abi_arm_sample *a = &t->arms[i];

		put(&o, ",");
		put_fixed(&o, a->goal_mdeg, 3);
		put(&o, ",");
		put_fixed(&o, a->present_mdeg, 3);
		put(&o, ",");
		put_fixed(&o, a->velocity_mdeg_s, 3);
		put(&o, ",");
		put_fixed(&o, a->current_ma, 3);
		put(&o, ",%u,%u,%u,%u", a->hw_error, a->alert, a->torque_on, a->reply_ok);
	}
	for (uint32_t i = 0; i < n_zones; i++) {
		const struct aalr_abi_zone_sample *z = &t->zones[i];

		put(&o, ",");
		if (z->temp_mc != INT32_MAX)
			put_fixed(&o, z->temp_mc, 3);
		put(&o, ",");
		put_fixed(&o, z->target_mc, 3);
		put(&o, ",%u,%u,%s,", z->duty_permille, z->heater_on, aalr_abi_fault_name(z->fault));
		if (z->sample_age_ms != UINT32_MAX)
			put_fixed(&o, z->sample_age_ms, 3);
	}
	put(&o, "\n");
	return done(&o);
}

size_t sup_log__trial_header(char *p, size_t cap, uint32_t n_zones)
{
	struct out o = {p, cap, 0, false};

	put(&o, "index,label,amplitude_deg,freq_hz,accel_dps2,offset_deg,settle_s,measure_s,"
		"start_mono_ns,end_mono_ns,seq_first,seq_last,speed_truth_mm_s,speed_pred_mm_s,"
		"n_zones");
	for (uint32_t i = 1; i <= n_zones; i++)
		put(&o, ",zone%u_temp_degC", i);
	put(&o, ",faults\n");
	return done(&o);
}

/* A CSV cell in quotes when it needs them; control characters become '?'. */
static void put_cell(struct out *o, const char *s, size_t max)
{
	size_t n = strnlen(s, max);

	put(o, "\"");
	for (size_t i = 0; i < n; i++) {
		unsigned char c = (unsigned char)s[i];

		if (c == '"')
			put(o, "\"\"");
		else
			put(o, "%c", c < 0x20 || c == 0x7f ? '?' : (char)c);
	}
	put(o, "\"");
}

size_t sup_log__trial_row(char *p, size_t cap, const struct sup_script_trial *t, uint32_t n_zones)
{
	struct out o = {p, cap, 0, false};
	const double d[] = {t->p.amplitude_deg, t->p.freq_hz, t->p.accel_dps2,
			    t->p.offset_deg, t->settle_s, t->measure_s};

	put(&o, "%" PRIu32 ",", t->index);
	put_cell(&o, t->label, sizeof(t->label));
	for (size_t i = 0; i < sizeof(d) / sizeof(d[0]); i++) {
		put(&o, ",");
		put_double(&o, d[i]);
	}
	put(&o, ",%" PRId64 ",%" PRId64 ",%" PRIu64 ",%" PRIu64 ",", t->start_ns, t->end_ns,
	    t->seq_first, t->seq_last);
	put_double(&o, t->speed_truth_mm_s);
	put(&o, ",");
	put_double(&o, t->speed_pred_mm_s);
	put(&o, ",%" PRIu32, t->n_zones);
	for (uint32_t i = 0; i < n_zones; i++) {
		put(&o, ",");
		if (i < t->n_zones && i < SUP_SCRIPT_MAX_ZONES)
			put_double(&o, t->temp_c[i]);
	}
	put(&o, ",%" PRIu32 "\n", t->faults);
	return done(&o);
}

static const char *kind_name(uint32_t kind)
{
	static const char *const names[] = {
		[AALR_EV_FAULT] = "fault",		[AALR_EV_FAULT_CLEARED] = "fault-cleared",
		[AALR_EV_RESET_REFUSED] = "reset-refused", [AALR_EV_STATE] = "state",
		[AALR_EV_REJECTED] = "rejected",	[AALR_EV_ACCEPTED] = "accepted",
		[AALR_EV_STROKE] = "stroke",		[AALR_EV_INFO] = "info",
		[AALR_EV_UNREACHABLE] = "unreachable",
	};

	if (kind < sizeof(names) / sizeof(names[0]) && names[kind])
		return names[kind];
	return "?";
}

/* Text from a peer or a caller on one line: control characters become '?'. */
static void put_text(struct out *o, const char *s, size_t max)
{
	size_t n = strnlen(s, max);

	for (size_t i = 0; i < n; i++) {
		unsigned char c = (unsigned char)s[i];

		put(o, "%c", c < 0x20 || c == 0x7f ? '?' : (char)c);
	}
}

size_t sup_log__event_line(char *p, size_t cap, const struct aalr_abi_event *ev)
{
	struct out o = {p, cap, 0, false};

	put_fixed(&o, ev->t_mono_ns, 9);
	put(&o, " rt seq=%" PRIu64 " %s", ev->seq, kind_name(ev->kind));
	if (ev->kind == AALR_EV_FAULT || ev->kind == AALR_EV_FAULT_CLEARED ||
	    ev->kind == AALR_EV_RESET_REFUSED || ev->code)
		put(&o, " fault=%s", aalr_abi_fault_name(ev->code));
	if (ev->kind == AALR_EV_STATE)
		put(&o, " state=%s", aalr_abi_state_name(ev->value));
	else if (ev->value)
		put(&o, " value=%" PRIu32, ev->value);
	if (ev->index >= 0)
		put(&o, " index=%" PRId32, ev->index);
	if (ev->ref_seq)
		put(&o, " ref_seq=%" PRIu64, ev->ref_seq);
	if (ev->field[0]) {
		put(&o, " field=");
		put_text(&o, ev->field, sizeof(ev->field));
	}
	if (ev->reason[0]) {
		put(&o, ": ");
		put_text(&o, ev->reason, sizeof(ev->reason));
	}
	put(&o, "\n");
	return done(&o);
}

size_t sup_log__note_line(char *p, size_t cap, int64_t t_mono_ns, const char *text)
{
	struct out o = {p, cap, 0, false};

	put_fixed(&o, t_mono_ns, 9);
	put(&o, " sup ");
	put_text(&o, text, SUP_LOG_BUFFER_BYTES / 4);
	put(&o, "\n");
	return done(&o);
}

uint64_t sup_log_hash64(const void *p, size_t n)
{
	const unsigned char *b = p;
	uint64_t h = 0xcbf29ce484222325ull; /* FNV-1a offset basis */

	for (size_t i = 0; i < n; i++) {
		h ^= b[i];
		h *= 0x100000001b3ull; /* FNV 64-bit prime */
	}
	return h;
}

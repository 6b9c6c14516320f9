/* SPDX-License-Identifier: MIT */
/* What `aalr top` shows, from one status record and the supervisor's words. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "aalr_top.h"

/* The DS18B20's range; anything else (INT32_MAX included) is no reading. */
#define TEMP_MIN_MC (-55000)
#define TEMP_MAX_MC 125000
/* Rates from samples closer than this are mostly the sensor's 1/16 K step. */
#define RATE_MIN_DT_NS 500000000LL
/* A status older than this: the writer is stalled or gone. */
#define STALE_NS 1000000000LL

int aalr_top_model_init(struct aalr_top_model *m, double melt_c, double nucleation_c)
{
	if (!(isfinite(melt_c) && isfinite(nucleation_c) && nucleation_c < melt_c))
		return -EINVAL;
	memset(m, 0, sizeof(*m));
	m->melt_c = melt_c;
	m->nucleation_c = nucleation_c;
	for (unsigned z = 0; z < AALR_ABI_MAX_ZONES; z++)
		m->rate_c_s[z] = NAN;
	return 0;
}

static void clip_copy(char *dst, size_t cap, const char *src, size_t src_cap)
{
	size_t n = strnlen(src, src_cap);

	if (n >= cap)
		n = cap - 1;
	memcpy(dst, src, n);
	dst[n] = '\0';
	for (size_t i = 0; i < n; i++)
		if ((unsigned char)dst[i] < 0x20 || dst[i] == 0x7f)
			dst[i] = ' '; /* a control byte would move the cursor */
}

void aalr_top_sup_event(struct aalr_top_sup *s, const char *text)
{
	static const char started[] = "script: started ";

	clip_copy(s->events[s->n_events % AALR_TOP_EVENTS], AALR_TOP_COLS, text, AALR_TOP_COLS);
	s->n_events++;
	if (strncmp(text, started, sizeof(started) - 1) == 0)
		clip_copy(s->script_name, sizeof(s->script_name), text + sizeof(started) - 1,
			  AALR_TOP_COLS);
}

static __attribute__((format(printf, 3, 4))) void add(struct aalr_top_model *m, uint8_t attr,
						      const char *fmt, ...)
{
	va_list ap;

	if (m->n_lines >= AALR_TOP_LINES)
		return;
	va_start(ap, fmt);
	(void)vsnprintf(m->lines[m->n_lines].text, AALR_TOP_COLS, fmt, ap);
	va_end(ap);
	m->lines[m->n_lines++].attr = attr;
}

static bool temp_ok(int32_t mc)
{
	return mc >= TEMP_MIN_MC && mc <= TEMP_MAX_MC;
}

static void phase_step(struct aalr_top_model *m, unsigned z, int32_t mc)
{
	double c = mc / 1000.0;
	uint8_t *p = &m->phase[z];

	if (c >= m->melt_c)
		*p = AALR_TOP_PHASE_LIQUID;
	else if (*p == AALR_TOP_PHASE_LIQUID || *p == AALR_TOP_PHASE_SUPERCOOLED)
		*p = c > m->nucleation_c ? AALR_TOP_PHASE_SUPERCOOLED : AALR_TOP_PHASE_SOLID;
	else
		*p = AALR_TOP_PHASE_SOLID; /* first seen below the melting point */
}

static void rate_step(struct aalr_top_model *m, unsigned z, int32_t mc, int64_t t_ns)
{
	int64_t dt = t_ns - m->last_mono_ns[z];
	double inst;

	if (m->last_mono_ns[z] && dt >= 0 && dt < RATE_MIN_DT_NS)
		return;
	if (m->last_mono_ns[z] && dt > 0) {
		inst = (mc - m->last_temp_mc[z]) / 1000.0 / (dt / 1e9);
		/* a few seconds' smoothing at a few Hz: the ETA does not jump
		 * with every 1/16 K step */
		m->rate_c_s[z] = isnan(m->rate_c_s[z]) ? inst : 0.7 * m->rate_c_s[z] + 0.3 * inst;
	}
	m->last_temp_mc[z] = mc;
	m->last_mono_ns[z] = t_ns;
}

static const char *phase_name(uint8_t p)
{
	switch (p) {
	case AALR_TOP_PHASE_SOLID: return "solid";
	case AALR_TOP_PHASE_LIQUID: return "liquid";
	case AALR_TOP_PHASE_SUPERCOOLED: return "supercooled";
	default: return "-";
	}
}

/* "~N s (model)" from the supervisor's thermal model; without it "~N s
 * (rate)" at the current rate, "-" when off, there, or not heading for it. */
static void eta_text(char *buf, size_t len, const struct aalr_top_model *m, unsigned z,
		     int32_t temp_mc, int32_t target_mc, const struct aalr_top_sup *sup)
{
	double gap = (target_mc - temp_mc) / 1000.0, rate = m->rate_c_s[z], s;

	snprintf(buf, len, "-");
	if (sup && sup->up && sup->has_zone_left[z]) {
		snprintf(buf, len, "~%.0f s (model)", sup->zone_left_s[z]);
		return;
	}
	if (target_mc <= 0 || !temp_ok(temp_mc) || fabs(gap) < 0.25 || !isfinite(rate))
		return;
	s = gap / rate;
	if (s > 0 && s < 86400 && fabs(rate) > 0.002)
		snprintf(buf, len, "~%.0f s (rate)", s);
}

static void temp_text(char *buf, size_t len, int32_t mc)
{
	if (temp_ok(mc))
		snprintf(buf, len, "%.2f", mc / 1000.0);
	else
		snprintf(buf, len, "-");
}

static void steal_text(char *buf, size_t len, const struct aalr_top_steal *s)
{
	char rate[24] = "-";

	if (!s->tick_hz || !s->have) {
		snprintf(buf, len, "-");
		return;
	}
	if (isfinite(s->ms_per_s))
		snprintf(rate, sizeof(rate), "%.0f", s->ms_per_s);
	snprintf(buf, len, "%s ms/s, %.2f s total", rate, (double)s->total_ticks / s->tick_hz);
}

static void rt_lines(struct aalr_top_model *m, const struct aalr_abi_status *st, int64_t now)
{
	char reason[AALR_ABI_REASON_LEN], steal[48];
	int64_t age = now - st->now_mono_ns;
	double hz = st->period_ns ? 1e9 / st->period_ns : 0;

	clip_copy(reason, sizeof(reason), st->fault_reason, sizeof(st->fault_reason));
	add(m, st->fault ? AALR_TOP_BAD : AALR_TOP_PLAIN, "rt     %-9s fault %s%s%s  medium %s%s",
	    aalr_abi_state_name(st->state), st->fault ? aalr_abi_fault_name(st->fault) : "none",
	    st->fault ? ": " : "", st->fault ? reason : "",
	    st->medium == AALR_MEDIUM_WATER     ? "water"
	    : st->medium == AALR_MEDIUM_ROWING ? "rowing"
	    : st->medium == AALR_MEDIUM_AIR    ? "air"
					       : "?",
	    st->degraded ? "  DEGRADED (no real-time scheduling)" : "");
	if (age > STALE_NS)
		add(m, AALR_TOP_WARN,
		    "rt     STALE: the last status is %.1f s old (aalr-rt stalled or gone)", age / 1e9);
	steal_text(steal, sizeof(steal), &m->steal);
	add(m, st->overruns ? AALR_TOP_WARN : AALR_TOP_PLAIN,
	    "loop   %.0f Hz  cycles %llu  wake p99/max %.0f/%.0f us  step p99/max %.0f/%.0f us"
	    "  overruns %llu  steal %s",
	    hz, (unsigned long long)st->cycles, st->wake_p99_ns / 1e3, st->wake_max_ns / 1e3,
	    st->step_p99_ns / 1e3, st->step_max_ns / 1e3, (unsigned long long)st->overruns, steal);
	add(m, st->telemetry_drops || st->event_drops ? AALR_TOP_WARN : AALR_TOP_PLAIN,
	    "drops  telemetry %llu  events %llu   setpoints applied %llu rejected %llu   lease %s",
	    (unsigned long long)st->telemetry_drops, (unsigned long long)st->event_drops,
	    (unsigned long long)st->setpoints_applied, (unsigned long long)st->setpoints_rejected,
	    st->lease_expired ? "EXPIRED" : st->lease_age_ms == UINT32_MAX ? "never renewed" : "ok");
	add(m, AALR_TOP_PLAIN,
	    "stroke amplitude %.1f deg  freq %.2f Hz  offset %.1f deg  centre %.1f deg  accel %u"
	    "  strokes %u",
	    st->amplitude_deg, st->freq_hz, st->offset_deg, st->centre_deg, st->accel_reg,
	    st->strokes);
}

static void zone_lines(struct aalr_top_model *m, const struct aalr_abi_status *st,
		       const struct aalr_top_sup *sup)
{
	uint32_t n = st->n_zones < AALR_ABI_MAX_ZONES ? st->n_zones : AALR_ABI_MAX_ZONES;

	add(m, AALR_TOP_TITLE, "%s",
	    "zone  temp C   target C  phase        duty    heater  fault           to target");
	for (unsigned z = 0; z < n; z++) {
		const struct aalr_abi_zone_sample *s = &st->zones[z].now;
		char t[16], tg[16], eta[32];

		if (temp_ok(s->temp_mc)) {
			phase_step(m, z, s->temp_mc);
			rate_step(m, z, s->temp_mc, st->now_mono_ns);
		}
		temp_text(t, sizeof(t), s->temp_mc);
		if (s->target_mc > 0)
			temp_text(tg, sizeof(tg), s->target_mc);
		else
			snprintf(tg, sizeof(tg), "off");
		eta_text(eta, sizeof(eta), m, z, s->temp_mc, s->target_mc, sup);
		add(m, s->fault ? AALR_TOP_BAD : AALR_TOP_PLAIN,
		    "%-4u  %-7s  %-8s  %-11s  %5.1f%%  %-6s  %-14s  %s", z + 1, t, tg,
		    phase_name(m->phase[z]), s->duty_permille / 10.0, s->heater_on ? "on" : "off",
		    s->fault ? aalr_abi_fault_name(s->fault) : "-", eta);
	}
}

static void arm_lines(struct aalr_top_model *m, const struct aalr_abi_status *st)
{
	uint32_t n = st->n_arms < AALR_ABI_MAX_ARMS ? st->n_arms : AALR_ABI_MAX_ARMS;

	add(m, AALR_TOP_TITLE, "%s",
	    "arm   servo  goal deg   present deg  current mA  hw error  torque  reply  comm err  clamps");
	for (unsigned i = 0; i < n; i++) {
		const struct aalr_abi_arm_status *a = &st->arms[i];

		add(m, a->now.hw_error || a->now.alert ? AALR_TOP_BAD : AALR_TOP_PLAIN,
		    "%-4u  %-5u  %9.3f  %11.3f  %10d  0x%02x%s  %-6s  %-5s  %8u  %6u", i + 1,
		    a->servo_id, a->now.goal_mdeg / 1000.0, a->now.present_mdeg / 1000.0,
		    a->now.current_ma, a->now.hw_error, a->now.alert ? " ALERT" : "      ",
		    a->now.torque_on ? "on" : "off", a->now.reply_ok ? "ok" : "MISS", a->comm_errors,
		    a->goal_clamps);
	}
}

/* The sweep (trial K of N is the one under way) and the melt's time left. */
static void progress_lines(struct aalr_top_model *m, const struct aalr_top_sup *sup)
{
	char label[sizeof(sup->sweep_label)], dwell[48] = "";

	if (sup->sweep && sup->sweep_done < sup->sweep_total) {
		clip_copy(label, sizeof(label), sup->sweep_label, sizeof(sup->sweep_label));
		add(m, AALR_TOP_PLAIN, "sweep       trial %u of %u (%u done), ~%.0f s left, now %s",
		    sup->sweep_done + 1, sup->sweep_total, sup->sweep_done, sup->sweep_left_s,
		    label[0] ? label : "-");
	} else if (sup->sweep) {
		add(m, AALR_TOP_PLAIN, "sweep       all %u trials done, ~%.0f s left",
		    sup->sweep_total, sup->sweep_left_s);
	}
	if (sup->has_melt_dwell)
		snprintf(dwell, sizeof(dwell), ", then held %.0f s", sup->melt_dwell_s);
	if (sup->has_melt_left)
		add(m, AALR_TOP_PLAIN, "melting     every zone melted in ~%.0f s (the thermal model)%s",
		    sup->melt_left_s, dwell);
}

static void sup_lines(struct aalr_top_model *m, const struct aalr_top_sup *sup)
{
	if (!sup)
		return;
	if (!sup->up) {
		add(m, AALR_TOP_WARN, "supervisor  %s", sup->why[0] ? sup->why : "not connected");
	} else {
		add(m, AALR_TOP_PLAIN, "supervisor  mode %s  script %s%s%s  trials done %u",
		    sup->mode[0] ? sup->mode : "?", sup->script ? "running" : "none",
		    sup->script && sup->script_name[0] ? " " : "",
		    sup->script ? sup->script_name : "", sup->trials);
		progress_lines(m, sup);
		if (sup->last_trial[0])
			add(m, AALR_TOP_PLAIN, "last trial  %s", sup->last_trial);
	}
	add(m, AALR_TOP_TITLE, "events (newest last)");
	uint32_t have = sup->n_events < AALR_TOP_EVENTS ? sup->n_events : AALR_TOP_EVENTS;

	for (uint32_t i = sup->n_events - have; i < sup->n_events; i++)
		add(m, AALR_TOP_PLAIN, "  %s", sup->events[i % AALR_TOP_EVENTS]);
	if (!have)
		add(m, AALR_TOP_PLAIN, "  (none yet)");
}

uint32_t aalr_top_model_build(struct aalr_top_model *m, const struct aalr_abi_status *st,
			      const char *rt_why, const struct aalr_top_sup *sup,
			      int64_t now_mono_ns)
{
	m->n_lines = 0;
	add(m, AALR_TOP_TITLE, "aalr top   mode %s   (q quits, r redraws)",
	    sup && sup->up && sup->mode[0] ? sup->mode : "-");
	if (st) {
		rt_lines(m, st, now_mono_ns);
		zone_lines(m, st, sup);
		arm_lines(m, st);
	} else {
		add(m, AALR_TOP_WARN, "rt     %s", rt_why && rt_why[0] ? rt_why : "not attached");
	}
	sup_lines(m, sup);
	return m->n_lines;
}

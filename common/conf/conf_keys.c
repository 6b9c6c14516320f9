/* SPDX-License-Identifier: MIT */
/* The keys, their types, ranges and defaults, and the printer; see aalr_conf.h. */
#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_cli.h"
#include "aalr_err.h"
#include "conf_internal.h"

static const char *const bus_modes[] = {"split", "blocking", NULL};
static const char *const backends[] = {"gpio", "file", NULL};
static const char *const sensors[] = {"ds18b20", "ntc", NULL};
static const char *const transports[] = {"posix", "sealed", NULL};
static const char *const media[] = {"air", "water", "rowing", NULL};
static const char *const bodies[] = {"rail", "held", "planar", NULL};
static const char *const abort_heats[] = {"hold", "off", NULL};

/* The enums are stored through an int (conf__set); their values are the
 * word lists' indices. */
_Static_assert(sizeof(enum aalr_conf_bus_mode) == sizeof(int), "enum size");
_Static_assert(AALR_CONF_BUS_BLOCKING == 1 && AALR_CONF_HEATER_FILE == 1 &&
	       AALR_CONF_SENSOR_NTC == 1 && AALR_CONF_SHM_SEALED == 1 &&
	       AALR_CONF_MEDIUM_ROWING == 2 && AALR_CONF_BODY_PLANAR == 2 &&
	       AALR_CONF_ABORT_HEAT_OFF == 1, "word indices");

#define FIELD(S, f) offsetof(struct S, f), sizeof(((struct S *)0)->f)
#define NUM(sec, S, name, f, type, lo, hi, step, when, flags) \
	{CONF_SEC_##sec, name, type, FIELD(S, f), lo, hi, step, NULL, when, flags}
#define DBL(sec, S, f, lo, hi) NUM(sec, S, #f, f, CONF_DOUBLE, lo, hi, 0, CONF_ALWAYS, 0)
#define U32(sec, S, f, lo, hi) NUM(sec, S, #f, f, CONF_U32, lo, hi, 0, CONF_ALWAYS, 0)
#define I32(sec, S, f, lo, hi) NUM(sec, S, #f, f, CONF_I32, lo, hi, 0, CONF_ALWAYS, 0)
#define BOOL(sec, S, f) {CONF_SEC_##sec, #f, CONF_BOOL, FIELD(S, f), 0, 1, 0, NULL, CONF_ALWAYS, 0}
#define ENUM(sec, S, f, words, flags) \
	{CONF_SEC_##sec, #f, CONF_ENUM, FIELD(S, f), 0, 0, 0, words, CONF_ALWAYS, flags}
#define STR(sec, S, name, f, when, flags) \
	{CONF_SEC_##sec, name, CONF_STR, FIELD(S, f), 0, 0, 0, NULL, when, flags}

/*
 * Table order is print order, and the order the required keys are looked
 * for: a key that decides whether others apply (bus port/usb, backend,
 * sensor, transport) comes before them.
 */
const struct conf_key conf__keys[] = {
	U32(RT, aalr_conf_rt, period_us, 250, 20000),
	I32(RT, aalr_conf_rt, priority, 1, 98),
	I32(RT, aalr_conf_rt, cpu, -1, 63),
	I32(RT, aalr_conf_rt, dma_latency_us, -1, 0),
	BOOL(RT, aalr_conf_rt, allow_degraded),
	U32(RT, aalr_conf_rt, overrun_fault_count, 1, 1000),

	U32(LEASE, aalr_conf_lease, timeout_ms, 20, 60000),

	STR(BUS, aalr_conf_bus, "port", port, CONF_ALWAYS, CONF_ABSPATH),
	{CONF_SEC_BUS, "usb", CONF_USB, FIELD(aalr_conf_bus, usb_vid), 0, 0, 0, NULL, CONF_ALWAYS, 0},
	STR(BUS, aalr_conf_bus, "usb_serial", usb_serial, CONF_USB_SET, 0),
	NUM(BUS, aalr_conf_bus, "baud", baud, CONF_U32, 9600, 4500000, 0, CONF_ALWAYS, CONF_BAUD),
	U32(BUS, aalr_conf_bus, latency_timer_ms, 1, 255),
	U32(BUS, aalr_conf_bus, margin_us, 0, 100000),
	U32(BUS, aalr_conf_bus, servo_timeout_ms, 1, 1000),
	ENUM(BUS, aalr_conf_bus, mode, bus_modes, 0),
	NUM(BUS, aalr_conf_bus, "return_delay_us", return_delay_us, CONF_U32, 0, 508, 2,
	    CONF_ALWAYS, 0),
	NUM(BUS, aalr_conf_bus, "watchdog_ms", watchdog_ms, CONF_U32, 20, 2540, 20, CONF_ALWAYS, 0),

	NUM(ARM, aalr_conf_arm, "servo_id", servo_id, CONF_U32, 0, 252, 0, CONF_ALWAYS,
	    CONF_REQUIRED),
	NUM(ARM, aalr_conf_arm, "direction", direction, CONF_I32, -1, 1, 0, CONF_ALWAYS, CONF_UNIT),
	DBL(ARM, aalr_conf_arm, zero_offset_deg, 0, 360),
	NUM(ARM, aalr_conf_arm, "min_deg", min_deg, CONF_DOUBLE, -180, 180, 0, CONF_ALWAYS,
	    CONF_REQUIRED),
	NUM(ARM, aalr_conf_arm, "max_deg", max_deg, CONF_DOUBLE, -180, 180, 0, CONF_ALWAYS,
	    CONF_REQUIRED),
	U32(ARM, aalr_conf_arm, zone, 0, AALR_CONF_MAX_ZONES),

	DBL(ENVELOPE, aalr_conf_envelope, max_amplitude_deg, 2, 180),
	DBL(ENVELOPE, aalr_conf_envelope, max_freq_hz, 0.1, 5),
	U32(ENVELOPE, aalr_conf_envelope, max_accel_reg, 20, 32767),
	DBL(ENVELOPE, aalr_conf_envelope, max_offset_deg, 1, 90),
	DBL(ENVELOPE, aalr_conf_envelope, homing_speed_deg_s, 1, 432),

	ENUM(ZONE, aalr_conf_zone, backend, backends, CONF_REQUIRED),
	STR(ZONE, aalr_conf_zone, "chip", chip, CONF_GPIO, 0),
	NUM(ZONE, aalr_conf_zone, "line", line, CONF_U32, 0, 511, 0, CONF_GPIO, CONF_REQUIRED),
	STR(ZONE, aalr_conf_zone, "value_file", value_file, CONF_FILE,
	    CONF_REQUIRED | CONF_ABSPATH),
	ENUM(ZONE, aalr_conf_zone, sensor, sensors, CONF_REQUIRED),
	STR(ZONE, aalr_conf_zone, "sensor_path", sensor_path.path, CONF_ALWAYS,
	    CONF_REQUIRED | CONF_ABSPATH),
	STR(ZONE, aalr_conf_zone, "sensor_path2", sensor_path2.path, CONF_ALWAYS, CONF_ABSPATH),
	U32(ZONE, aalr_conf_zone, sensor_period_ms, 100, 10000),
	NUM(ZONE, aalr_conf_zone, "ntc_r_fixed_ohm", ntc_r_fixed_ohm, CONF_DOUBLE, 100, 1e6, 0,
	    CONF_NTC, 0),
	NUM(ZONE, aalr_conf_zone, "ntc_supply_v", ntc_supply_v, CONF_DOUBLE, 1, 5.5, 0, CONF_NTC, 0),
	NUM(ZONE, aalr_conf_zone, "ntc_r0_ohm", ntc_r0_ohm, CONF_DOUBLE, 100, 1e6, 0, CONF_NTC, 0),
	NUM(ZONE, aalr_conf_zone, "ntc_t0_c", ntc_t0_c, CONF_DOUBLE, 0, 50, 0, CONF_NTC, 0),
	NUM(ZONE, aalr_conf_zone, "ntc_beta", ntc_beta, CONF_DOUBLE, 1000, 10000, 0, CONF_NTC, 0),
	DBL(ZONE, aalr_conf_zone, kp, 0, 10),
	DBL(ZONE, aalr_conf_zone, ki, 0, 1),
	DBL(ZONE, aalr_conf_zone, kd, 0, 100),
	DBL(ZONE, aalr_conf_zone, d_filter_s, 0, 60),
	DBL(ZONE, aalr_conf_zone, duty_max, 0.05, 1),
	DBL(ZONE, aalr_conf_zone, ramp_c_per_s, 0, 10),
	DBL(ZONE, aalr_conf_zone, pid_rate_hz, 0.5, 100),
	U32(ZONE, aalr_conf_zone, window_ms, 100, 10000),
	U32(ZONE, aalr_conf_zone, min_on_ms, 0, 1000),
	U32(ZONE, aalr_conf_zone, min_off_ms, 0, 1000),
	DBL(ZONE, aalr_conf_zone, target_max_c, 0, 100),
	DBL(ZONE, aalr_conf_zone, min_c, -55, 50),
	DBL(ZONE, aalr_conf_zone, max_c, 0, 125),
	DBL(ZONE, aalr_conf_zone, reset_hyst_c, 0, 20),
	U32(ZONE, aalr_conf_zone, stale_ms, 200, 60000),
	DBL(ZONE, aalr_conf_zone, fail_margin_c, 0.1, 10),
	U32(ZONE, aalr_conf_zone, fail_ms, 100, 600000),
	DBL(ZONE, aalr_conf_zone, melt_band_c, 0, 5),
	DBL(ZONE, aalr_conf_zone, runaway_hyst_c, 0, 20),
	U32(ZONE, aalr_conf_zone, runaway_ms, 1000, 3600000),
	U32(ZONE, aalr_conf_zone, unreachable_ms, 1000, 3600000),
	DBL(ZONE, aalr_conf_zone, disagree_c, 0.5, 20),
	U32(ZONE, aalr_conf_zone, disagree_ms, 0, 600000),
	U32(ZONE, aalr_conf_zone, lease_ms, 10, 60000),
	U32(ZONE, aalr_conf_zone, medium_grace_ms, 0, 600000),
	DBL(ZONE, aalr_conf_zone, ambient_margin_c, 0, 20),

	STR(SHM, aalr_conf_shm, "name", name, CONF_ALWAYS, CONF_SHMNAME),
	STR(SHM, aalr_conf_shm, "group", group, CONF_ALWAYS, CONF_GROUP),
	ENUM(SHM, aalr_conf_shm, transport, transports, 0),
	STR(SHM, aalr_conf_shm, "socket", socket, CONF_SEALED, CONF_ABSPATH),

	DBL(SIM, aalr_conf_sim, initial_c, -20, 60),
	DBL(SIM, aalr_conf_sim, ambient_c, -20, 50),
	ENUM(SIM, aalr_conf_sim, medium, media, 0),
	ENUM(SIM, aalr_conf_sim, body, bodies, 0),
	BOOL(SIM, aalr_conf_sim, wire_pacing),
	U32(SIM, aalr_conf_sim, latency_timer_ms, 0, 255),
	BOOL(SIM, aalr_conf_sim, clamp),
	STR(SIM, aalr_conf_sim, "state_dir", state_dir, CONF_ALWAYS, CONF_ABSPATH),
	STR(SIM, aalr_conf_sim, "link", link, CONF_ALWAYS, CONF_ABSPATH),

	STR(SUPERVISOR, aalr_conf_supervisor, "socket", socket, CONF_ALWAYS, CONF_ABSPATH),
	STR(SUPERVISOR, aalr_conf_supervisor, "socket_group", socket_group, CONF_ALWAYS, CONF_GROUP),
	STR(SUPERVISOR, aalr_conf_supervisor, "runs_dir", runs_dir, CONF_ALWAYS, 0),
	STR(SUPERVISOR, aalr_conf_supervisor, "name", name, CONF_ALWAYS, 0),
	STR(SUPERVISOR, aalr_conf_supervisor, "truth_shm", truth_shm, CONF_ALWAYS, CONF_SHMNAME),
	DBL(SUPERVISOR, aalr_conf_supervisor, tick_hz, 1, 1000),
	ENUM(SUPERVISOR, aalr_conf_supervisor, abort_heat, abort_heats, 0),
	DBL(SUPERVISOR, aalr_conf_supervisor, melt_c, 20, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, aquatic_target_c, 20, 80),
	DBL(SUPERVISOR, aalr_conf_supervisor, melted_margin_k, 0.1, 20),
	DBL(SUPERVISOR, aalr_conf_supervisor, melted_dwell_s, 0, 3600),
	DBL(SUPERVISOR, aalr_conf_supervisor, to_aquatic_timeout_s, 1, 86400),
	DBL(SUPERVISOR, aalr_conf_supervisor, nucleation_c, -40, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, refreeze_margin_k, 0, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, recal_undercool_k, 0.5, 60),
	DBL(SUPERVISOR, aalr_conf_supervisor, recal_rise_k, 0.2, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, freeze_drop_k, 0, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, freeze_below_c, -40, 40),
	DBL(SUPERVISOR, aalr_conf_supervisor, frozen_dwell_s, 0, 3600),
	DBL(SUPERVISOR, aalr_conf_supervisor, stop_timeout_s, 0.1, 3600),
	DBL(SUPERVISOR, aalr_conf_supervisor, home_timeout_s, 0.1, 3600),
	DBL(SUPERVISOR, aalr_conf_supervisor, home_centre_deg, -180, 180),
	DBL(SUPERVISOR, aalr_conf_supervisor, freeze_timeout_s, 1, 86400),
	BOOL(SUPERVISOR, aalr_conf_supervisor, probe_on),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_rigid_nm_rad, 1e-6, 100),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_timeout_s, 0.1, 3600),
	DBL(SUPERVISOR, aalr_conf_supervisor, reset_timeout_s, 0.1, 600),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_deflection_deg, 1, 15),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_settle_s, 0, 60),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_measure_s, 0.01, 60),
	DBL(SUPERVISOR, aalr_conf_supervisor, probe_kt_nm_a, 0.01, 10),
};
const size_t conf__n_keys = sizeof(conf__keys) / sizeof(conf__keys[0]);
_Static_assert(sizeof(conf__keys) / sizeof(conf__keys[0]) <= CONF_MAX_KEYS, "key_seen");

static const char *const sec_names[CONF_SEC_COUNT] = {
	"rt", "lease", "bus", "arm", "envelope", "zone", "shm", "sim", "supervisor",
};

const char *conf__sec_name(enum conf_sec sec)
{
	return sec_names[sec];
}

bool conf__indexed(enum conf_sec sec)
{
	return sec == CONF_SEC_ARM || sec == CONF_SEC_ZONE;
}

/* rt, lease, bus, arm.1..4, envelope, zone.1..4, shm, sim, supervisor */
unsigned conf__instance(enum conf_sec sec, unsigned idx)
{
	static const unsigned base[CONF_SEC_COUNT] = {0, 1, 2, 3, 3 + AALR_CONF_MAX_ARMS,
		4 + AALR_CONF_MAX_ARMS, 4 + AALR_CONF_MAX_ARMS + AALR_CONF_MAX_ZONES,
		5 + AALR_CONF_MAX_ARMS + AALR_CONF_MAX_ZONES,
		6 + AALR_CONF_MAX_ARMS + AALR_CONF_MAX_ZONES};

	return base[sec] + (conf__indexed(sec) ? idx : 0);
}

const void *conf__cfield(const struct aalr_conf *c, const struct conf_key *k, unsigned idx)
{
	const char *base = NULL;

	switch (k->sec) {
	case CONF_SEC_RT: base = (const char *)&c->rt; break;
	case CONF_SEC_LEASE: base = (const char *)&c->lease; break;
	case CONF_SEC_BUS: base = (const char *)&c->bus; break;
	case CONF_SEC_ARM: base = (const char *)&c->arms[idx]; break;
	case CONF_SEC_ENVELOPE: base = (const char *)&c->envelope; break;
	case CONF_SEC_ZONE: base = (const char *)&c->zones[idx]; break;
	case CONF_SEC_SHM: base = (const char *)&c->shm; break;
	case CONF_SEC_SIM: base = (const char *)&c->sim; break;
	case CONF_SEC_SUPERVISOR: base = (const char *)&c->supervisor; break;
	case CONF_SEC_COUNT: break;
	}
	return base + k->off;
}

void *conf__field(struct aalr_conf *c, const struct conf_key *k, unsigned idx)
{
	return (void *)conf__cfield(c, k, idx);
}

const struct conf_key *conf__find(enum conf_sec sec, const char *name)
{
	for (size_t i = 0; i < conf__n_keys; i++)
		if (conf__keys[i].sec == sec && strcmp(conf__keys[i].name, name) == 0)
			return &conf__keys[i];
	return NULL;
}

size_t conf__key_index(const struct conf_key *k)
{
	return (size_t)(k - conf__keys);
}

bool conf__applies(const struct aalr_conf *c, const struct conf_key *k, unsigned idx)
{
	switch (k->when) {
	case CONF_ALWAYS: return true;
	case CONF_GPIO: return c->zones[idx].backend == AALR_CONF_HEATER_GPIO;
	case CONF_FILE: return c->zones[idx].backend == AALR_CONF_HEATER_FILE;
	case CONF_NTC: return c->zones[idx].sensor == AALR_CONF_SENSOR_NTC;
	case CONF_USB_SET: return c->bus.usb_vid || c->bus.usb_pid;
	case CONF_SEALED: return c->shm.transport == AALR_CONF_SHM_SEALED;
	}
	return false;
}

const char *conf__when_text(enum conf_when w)
{
	switch (w) {
	case CONF_GPIO: return "backend = gpio";
	case CONF_FILE: return "backend = file";
	case CONF_NTC: return "sensor = ntc";
	case CONF_USB_SET: return "usb";
	case CONF_SEALED: return "transport = sealed";
	case CONF_ALWAYS: break;
	}
	return "";
}

const char *conf__key_name(char *buf, size_t len, enum conf_sec sec, unsigned idx,
			   const struct conf_key *k)
{
	if (conf__indexed(sec))
		snprintf(buf, len, "%s.%u%s%s", sec_names[sec], idx + 1, k ? "." : "",
			 k ? k->name : "");
	else
		snprintf(buf, len, "%s%s%s", sec_names[sec], k ? "." : "", k ? k->name : "");
	return buf;
}

int conf__fail(struct conf_parse *p, int line, const char *fmt, ...)
{
	char what[512];
	va_list ap;

	if (p->ret)
		return p->ret;
	va_start(ap, fmt);
	vsnprintf(what, sizeof(what), fmt, ap);
	va_end(ap);
	if (line > 0)
		p->ret = aalr_fail(p->err, p->errlen, -EINVAL, "%s:%d: %s", p->name, line, what);
	else
		p->ret = aalr_fail(p->err, p->errlen, -EINVAL, "%s: %s", p->name, what);
	return p->ret;
}

/* struct modes_config's defaults (supervisor/modes), which this layer may
 * not link: test_sup_app compares the two. */
static void supervisor_default(struct aalr_conf_supervisor *s)
{
	snprintf(s->socket, sizeof(s->socket), "/run/aalr/supervisor.sock");
	snprintf(s->runs_dir, sizeof(s->runs_dir), "runs");
	snprintf(s->name, sizeof(s->name), "session");
	snprintf(s->truth_shm, sizeof(s->truth_shm), "/aalr-sim");
	s->tick_hz = 100;
	s->abort_heat = AALR_CONF_ABORT_HEAT_OFF;
	s->melt_c = 29.76;
	s->aquatic_target_c = 40;
	s->melted_margin_k = 2;
	s->melted_dwell_s = 10;
	s->to_aquatic_timeout_s = 600;
	s->nucleation_c = 29.76 - 20.0;
	s->refreeze_margin_k = 5;
	s->recal_undercool_k = 5;
	s->recal_rise_k = 3;
	s->freeze_drop_k = 2;
	s->freeze_below_c = 26;
	s->frozen_dwell_s = 10;
	s->stop_timeout_s = 15;
	s->home_timeout_s = 60;
	s->home_centre_deg = 0;
	s->freeze_timeout_s = 900;
	s->probe_on = true;
	s->probe_rigid_nm_rad = 0.03;
	s->probe_timeout_s = 60;
	s->reset_timeout_s = 5;
	s->probe_deflection_deg = 10;
	s->probe_settle_s = 0.5;
	s->probe_measure_s = 0.5;
	s->probe_kt_nm_a = 1.408;
}

void aalr_conf_default(struct aalr_conf *c)
{
	memset(c, 0, sizeof(*c));
	c->rt.period_us = 2000;
	c->rt.priority = 80;
	c->rt.cpu = 1;
	c->rt.dma_latency_us = -1;
	c->rt.overrun_fault_count = 3;
	c->lease.timeout_ms = 1000;
	c->bus.baud = 1000000;
	c->bus.latency_timer_ms = 1;
	c->bus.margin_us = 2000;
	c->bus.servo_timeout_ms = 20;
	c->bus.watchdog_ms = 100;
	for (unsigned i = 0; i < AALR_CONF_MAX_ARMS; i++) {
		c->arms[i].direction = 1;
		c->arms[i].zero_offset_deg = 180;
	}
	c->envelope = (struct aalr_conf_envelope){
		.max_amplitude_deg = 120, .max_freq_hz = 2, .max_accel_reg = 100,
		.max_offset_deg = 40, .homing_speed_deg_s = 30,
	};
	for (unsigned i = 0; i < AALR_CONF_MAX_ZONES; i++) {
		struct aalr_conf_zone *z = &c->zones[i];

		snprintf(z->chip, sizeof(z->chip), "pinctrl-rp1");
		z->sensor_period_ms = 1000;
		z->ntc_r_fixed_ohm = 10000;
		z->ntc_supply_v = 3.3;
		z->ntc_r0_ohm = 10000;
		z->ntc_t0_c = 25;
		z->ntc_beta = 3950;
		/* the gains test_thermal_loop holds the VSJ model with */
		z->kp = 0.25;
		z->ki = 0.002;
		z->kd = 2;
		z->d_filter_s = 2;
		z->duty_max = 1;
		z->pid_rate_hz = 10;
		z->window_ms = 1000;
		z->min_on_ms = 20;
		z->min_off_ms = 20;
		/* tsafe_config_default()'s (test_aalr_conf compares them) */
		z->target_max_c = 50;
		z->min_c = -20;
		z->max_c = 60;
		z->reset_hyst_c = 5;
		z->stale_ms = 3000;
		z->fail_margin_c = 0.5;
		z->fail_ms = 2000;
		z->melt_band_c = 1;
		z->runaway_hyst_c = 3;
		z->runaway_ms = 60000;
		z->unreachable_ms = 20000;
		z->disagree_c = 5;
		z->disagree_ms = 3000;
		z->lease_ms = 1000;
		z->medium_grace_ms = 10000;
		z->ambient_margin_c = 1;
	}
	snprintf(c->shm.name, sizeof(c->shm.name), "/aalr");
	snprintf(c->shm.socket, sizeof(c->shm.socket), "/run/aalr/shm.sock");
	c->sim.initial_c = 20;
	c->sim.ambient_c = 20;
	c->sim.wire_pacing = true;
	c->sim.latency_timer_ms = 1;
	snprintf(c->sim.state_dir, sizeof(c->sim.state_dir), "/tmp/aalr-sim");
	snprintf(c->sim.link, sizeof(c->sim.link), "/tmp/aalr-sim/dxl");
	supervisor_default(&c->supervisor);
}

/* ---- values ---- */

static const char *words_text(const char *const *words, char *buf, size_t len)
{
	size_t n = 0, used = 0;

	while (words[n])
		n++;
	buf[0] = '\0';
	for (size_t i = 0; i < n && used < len; i++)
		used += (size_t)snprintf(buf + used, len - used, "%s%s",
					 i == 0 ? "" : i + 1 == n ? (n > 2 ? ", or " : " or ") : ", ",
					 words[i]);
	return buf;
}

static bool group_name_ok(const char *s)
{
	if (!(islower((unsigned char)s[0]) || s[0] == '_'))
		return false;
	for (const char *q = s; *q; q++)
		if (!(islower((unsigned char)*q) || isdigit((unsigned char)*q) || *q == '_' ||
		      *q == '-'))
			return false;
	return true;
}

static int set_string(struct conf_parse *p, const struct conf_key *k, const char *v, char *dst,
		      const char *prefix)
{
	size_t n = strlen(v);

	if (n >= k->size)
		return conf__fail(p, p->line, "%s too long (at most %zu characters)", prefix,
				  k->size - 1);
	for (const char *q = v; *q; q++)
		if (isspace((unsigned char)*q) || iscntrl((unsigned char)*q))
			return conf__fail(p, p->line,
					  "%s %s: a blank or control character in it (comments "
					  "after a value start with ' ;')", prefix, v);
	if ((k->flags & CONF_ABSPATH) && v[0] != '/')
		return conf__fail(p, p->line, "%s %s: want an absolute path", prefix, v);
	if ((k->flags & CONF_SHMNAME) && !(v[0] == '/' && n >= 2 && n <= 63 && !strchr(v + 1, '/')))
		return conf__fail(p, p->line, "%s %s: want '/' and 1 .. 62 characters without '/'",
				  prefix, v);
	if ((k->flags & CONF_GROUP) && !group_name_ok(v))
		return conf__fail(p, p->line, "%s %s: want a group name ([a-z_][a-z0-9_-]*)", prefix,
				  v);
	memcpy(dst, v, n + 1);
	return 0;
}

static int hex4(const char *s, uint16_t *out)
{
	unsigned v = 0;

	for (int i = 0; i < 4; i++) {
		if (!isxdigit((unsigned char)s[i]))
			return -EINVAL;
		v = v * 16 + (unsigned)(isdigit((unsigned char)s[i]) ? s[i] - '0'
								: tolower((unsigned char)s[i]) - 'a' + 10);
	}
	*out = (uint16_t)v;
	return 0;
}

static int set_usb(struct conf_parse *p, const char *v, const char *prefix)
{
	uint16_t vid, pid;

	if (strlen(v) != 9 || v[4] != ':' || hex4(v, &vid) || hex4(v + 5, &pid) || !(vid || pid))
		return conf__fail(p, p->line, "%s %s: want VID:PID in hex (0403:6014 for a U2D2)",
				  prefix, v);
	p->work.bus.usb_vid = vid;
	p->work.bus.usb_pid = pid;
	return 0;
}

static const uint32_t bauds[] = {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000,
				 4500000};

static int check_integer(struct conf_parse *p, const struct conf_key *k, int64_t v,
			 const char *prefix, const char *text)
{
	bool baud_ok = false;

	if ((k->flags & CONF_UNIT) && v == 0)
		return conf__fail(p, p->line, "%s %s: want 1 or -1", prefix, text);
	if (k->step && v % k->step != 0)
		return conf__fail(p, p->line, "%s %s: want a multiple of %" PRIu32, prefix, text,
				  k->step);
	for (size_t i = 0; i < sizeof(bauds) / sizeof(bauds[0]); i++)
		baud_ok |= v == bauds[i];
	if ((k->flags & CONF_BAUD) && !baud_ok)
		return conf__fail(p, p->line,
				  "%s %s: not an XW540 rate (9600, 57600, 115200, 1000000, 2000000, "
				  "3000000, 4000000, 4500000)", prefix, text);
	return 0;
}

int conf__set(struct conf_parse *p, const struct conf_key *k, const char *v)
{
	void *dst = conf__field(&p->work, k, p->idx);
	char prefix[96], name[48], msg[512], words[64];
	int64_t i = 0;
	uint64_t u = 0;
	double d = 0;
	int e, ret;

	conf__key_name(name, sizeof(name), p->sec, p->idx, k);
	snprintf(prefix, sizeof(prefix), "%s:", name);
	if (!v[0])
		return conf__fail(p, p->line, "%s empty value", prefix);
	switch (k->type) {
	case CONF_BOOL:
		if (strcmp(v, "true") && strcmp(v, "false"))
			return conf__fail(p, p->line, "%s %s: want true or false", prefix, v);
		*(bool *)dst = strcmp(v, "true") == 0;
		return 0;
	case CONF_ENUM:
		for (e = 0; k->words[e]; e++)
			if (strcmp(v, k->words[e]) == 0) {
				memcpy(dst, &e, sizeof(e));
				return 0;
			}
		return conf__fail(p, p->line, "%s %s: want %s", prefix, v,
				  words_text(k->words, words, sizeof(words)));
	case CONF_STR:
		return set_string(p, k, v, dst, prefix);
	case CONF_USB:
		return set_usb(p, v, prefix);
	case CONF_DOUBLE:
		/* aalr_cli's reason reads "FLAG TEXT: want ...": the key is the flag. */
		ret = aalr_cli_parse_double(prefix, v, k->lo, k->hi, &d, msg, sizeof(msg));
		if (ret)
			return conf__fail(p, p->line, "%s", msg);
		*(double *)dst = d;
		return 0;
	case CONF_I32:
		ret = aalr_cli_parse_i64(prefix, v, (int64_t)k->lo, (int64_t)k->hi, &i, msg,
					 sizeof(msg));
		if (ret)
			return conf__fail(p, p->line, "%s", msg);
		if (check_integer(p, k, i, prefix, v))
			return p->ret;
		*(int32_t *)dst = (int32_t)i;
		return 0;
	case CONF_U32:
		ret = aalr_cli_parse_u64(prefix, v, (uint64_t)k->lo, (uint64_t)k->hi, &u, msg,
					 sizeof(msg));
		if (ret)
			return conf__fail(p, p->line, "%s", msg);
		if (check_integer(p, k, (int64_t)u, prefix, v))
			return p->ret;
		*(uint32_t *)dst = (uint32_t)u;
		return 0;
	}
	return conf__fail(p, p->line, "%s bad key type", prefix);
}

/* ---- print ---- */

/* The shortest %g that reads back to the same double. */
static void print_double(FILE *f, double v)
{
	char buf[40];

	for (int prec = 15; prec <= 17; prec++) {
		snprintf(buf, sizeof(buf), "%.*g", prec, v);
		if (strtod(buf, NULL) == v)
			break;
	}
	fputs(buf, f);
}

static void print_key(FILE *f, const struct aalr_conf *c, const struct conf_key *k, unsigned idx)
{
	const void *v = conf__cfield(c, k, idx);
	bool usb = c->bus.usb_vid || c->bus.usb_pid;
	int e;

	if (!conf__applies(c, k, idx))
		return;
	if ((k->type == CONF_STR && !((const char *)v)[0]) || (k->type == CONF_USB && !usb))
		return;
	fprintf(f, "%s = ", k->name);
	switch (k->type) {
	case CONF_BOOL: fputs(*(const bool *)v ? "true" : "false", f); break;
	case CONF_ENUM:
		memcpy(&e, v, sizeof(e));
		fputs(k->words[e], f);
		break;
	case CONF_STR: fputs(v, f); break;
	case CONF_USB: fprintf(f, "%04x:%04x", c->bus.usb_vid, c->bus.usb_pid); break;
	case CONF_DOUBLE: print_double(f, *(const double *)v); break;
	case CONF_I32: fprintf(f, "%" PRId32, *(const int32_t *)v); break;
	case CONF_U32: fprintf(f, "%" PRIu32, *(const uint32_t *)v); break;
	}
	fputc('\n', f);
}

static void print_section(FILE *f, const struct aalr_conf *c, enum conf_sec sec, unsigned idx)
{
	char name[32];

	fprintf(f, "\n[%s]\n", conf__key_name(name, sizeof(name), sec, idx, NULL));
	for (size_t i = 0; i < conf__n_keys; i++)
		if (conf__keys[i].sec == sec)
			print_key(f, c, &conf__keys[i], idx);
}

int aalr_conf_print(const struct aalr_conf *c, FILE *f)
{
	fputs("; the effective configuration: every key that applies, defaults included\n", f);
	for (int s = 0; s < CONF_SEC_COUNT; s++) {
		unsigned n = s == CONF_SEC_ARM ? AALR_CONF_MAX_ARMS
			   : s == CONF_SEC_ZONE ? AALR_CONF_MAX_ZONES : 1;

		for (unsigned i = 0; i < n; i++) {
			if ((s == CONF_SEC_ARM && !c->arms[i].present) ||
			    (s == CONF_SEC_ZONE && !c->zones[i].present))
				continue;
			print_section(f, c, (enum conf_sec)s, i);
		}
	}
	return fflush(f) == 0 && !ferror(f) ? 0 : -EIO;
}

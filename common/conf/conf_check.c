/* SPDX-License-Identifier: MIT */
/* After the last line: required keys, keys that do not apply, cross-checks. */
#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "conf_internal.h"

/* The line key @name of the instance had, 0 when the file has no such key. */
static int line_of(const struct conf_parse *p, enum conf_sec sec, unsigned idx, const char *name)
{
	const struct conf_key *k = conf__find(sec, name);

	return p->key_seen[conf__instance(sec, idx)][conf__key_index(k)];
}

/* Of two keys, the line of the one the file gave last: reading top down,
 * that is where the pair became inconsistent. */
static int later(const struct conf_parse *p, enum conf_sec sec, unsigned idx, const char *a,
		 const char *b)
{
	int la = line_of(p, sec, idx, a), lb = line_of(p, sec, idx, b);

	return la > lb ? la : lb;
}

/* The line of @a, or of @b when the file has no @a: a reason names @a first. */
static int first_of(const struct conf_parse *p, enum conf_sec sec, unsigned idx, const char *a,
		    const char *b)
{
	int la = line_of(p, sec, idx, a);

	return la ? la : line_of(p, sec, idx, b);
}

static const char *sname(char *buf, size_t len, enum conf_sec sec, unsigned idx)
{
	return conf__key_name(buf, len, sec, idx, NULL);
}

static int check_instance(struct conf_parse *p, enum conf_sec sec, unsigned idx)
{
	char name[48];

	for (size_t i = 0; i < conf__n_keys; i++) {
		const struct conf_key *k = &conf__keys[i];
		int seen = p->key_seen[conf__instance(sec, idx)][i];
		bool applies;

		if (k->sec != sec)
			continue;
		applies = conf__applies(&p->work, k, idx);
		conf__key_name(name, sizeof(name), sec, idx, k);
		if (seen && !applies)
			return conf__fail(p, seen, "%s: applies only with %s", name,
					  conf__when_text(k->when));
		if (!seen && applies && (k->flags & CONF_REQUIRED))
			return conf__fail(p, 0, "%s: missing (required%s%s)", name,
					  k->when == CONF_ALWAYS ? "" : " with ",
					  conf__when_text(k->when));
	}
	return 0;
}

static int check_bus(struct conf_parse *p)
{
	int port = line_of(p, CONF_SEC_BUS, 0, "port"), usb = line_of(p, CONF_SEC_BUS, 0, "usb");

	if (port && usb)
		return conf__fail(p, port > usb ? port : usb, "bus.%s: conflicts with bus.%s (give "
				  "one of them)", port > usb ? "port" : "usb", port > usb ? "usb" : "port");
	if (!port && !usb)
		return conf__fail(p, 0, "bus.port: missing (required: port, or usb)");
	return 0;
}

/* Every key the file gave where it applies, every required one there. */
static int check_keys(struct conf_parse *p)
{
	for (int s = 0; s < CONF_SEC_COUNT; s++) {
		unsigned n = s == CONF_SEC_ARM ? AALR_CONF_MAX_ARMS
			   : s == CONF_SEC_ZONE ? AALR_CONF_MAX_ZONES : 1;

		for (unsigned i = 0; i < n; i++) {
			if ((s == CONF_SEC_ARM && !p->work.arms[i].present) ||
			    (s == CONF_SEC_ZONE && !p->work.zones[i].present))
				continue;
			if (check_instance(p, (enum conf_sec)s, i))
				return p->ret;
		}
		if (s == CONF_SEC_BUS && check_bus(p))
			return p->ret;
	}
	return 0;
}

/* A time of @ms that must cover two RT periods. */
static int two_periods(struct conf_parse *p, enum conf_sec sec, const char *key, uint32_t ms)
{
	uint32_t period_us = p->work.rt.period_us;
	int a = line_of(p, sec, 0, key), b = line_of(p, CONF_SEC_RT, 0, "period_us");

	if (!((uint64_t)ms * 1000 >= 2ull * period_us))
		return conf__fail(p, a > b ? a : b, "%s.%s: %u is below 2 RT periods (rt.period_us "
				  "%u)", conf__sec_name(sec), key, (unsigned)ms, (unsigned)period_us);
	return 0;
}

static int check_timing(struct conf_parse *p)
{
	if (two_periods(p, CONF_SEC_BUS, "servo_timeout_ms", p->work.bus.servo_timeout_ms) ||
	    two_periods(p, CONF_SEC_BUS, "watchdog_ms", p->work.bus.watchdog_ms) ||
	    two_periods(p, CONF_SEC_LEASE, "timeout_ms", p->work.lease.timeout_ms))
		return p->ret;
	return 0;
}

static int check_arm(struct conf_parse *p, unsigned i)
{
	const struct aalr_conf_arm *a = &p->work.arms[i];
	double half = p->work.envelope.max_amplitude_deg / 2;
	double lo = a->zero_offset_deg + a->direction * a->min_deg;
	double hi = a->zero_offset_deg + a->direction * a->max_deg;
	int zl = line_of(p, CONF_SEC_ARM, i, "zero_offset_deg");
	char n[16];

	sname(n, sizeof(n), CONF_SEC_ARM, i);
	if (!(a->min_deg < a->max_deg))
		return conf__fail(p, first_of(p, CONF_SEC_ARM, i, "min_deg", "max_deg"),
				  "%s.min_deg: %g is not below %s.max_deg %g", n, a->min_deg, n,
				  a->max_deg);
	if (!(a->min_deg <= -half))
		return conf__fail(p, line_of(p, CONF_SEC_ARM, i, "min_deg"),
				  "%s.min_deg: %g does not hold envelope.max_amplitude_deg %g "
				  "centred (-%g)", n, a->min_deg, 2 * half, half);
	if (!(a->max_deg >= half))
		return conf__fail(p, line_of(p, CONF_SEC_ARM, i, "max_deg"),
				  "%s.max_deg: %g does not hold envelope.max_amplitude_deg %g "
				  "centred (+%g)", n, a->max_deg, 2 * half, half);
	if (!(lo >= 0 && lo <= 360 && hi >= 0 && hi <= 360))
		return conf__fail(p, zl ? zl : later(p, CONF_SEC_ARM, i, "min_deg", "max_deg"),
				  "%s.zero_offset_deg: %g puts min_deg .. max_deg at servo "
				  "positions %g .. %g deg, outside 0 .. 360", n, a->zero_offset_deg,
				  lo < hi ? lo : hi, lo < hi ? hi : lo);
	if (a->zone && !p->work.zones[a->zone - 1].present)
		return conf__fail(p, line_of(p, CONF_SEC_ARM, i, "zone"),
				  "%s.zone: %u: no [zone.%u] section", n, (unsigned)a->zone,
				  (unsigned)a->zone);
	for (unsigned j = 0; j < i; j++)
		if (p->work.arms[j].present && p->work.arms[j].servo_id == a->servo_id)
			return conf__fail(p, line_of(p, CONF_SEC_ARM, i, "servo_id"),
					  "%s.servo_id: %u: arm.%u has it too", n,
					  (unsigned)a->servo_id, j + 1);
	return 0;
}

/* "28-" and 12 lower-case hex digits: the DS18B20's family and serial. */
static bool w1_id_ok(const char *s, size_t n)
{
	if (n != 15 || strncmp(s, "28-", 3) != 0)
		return false;
	for (size_t i = 3; i < n; i++)
		if (!(isdigit((unsigned char)s[i]) || (s[i] >= 'a' && s[i] <= 'f')))
			return false;
	return true;
}

/* The last occurrence of @what in @s, so a root may hold anything. */
static const char *last_of(const char *s, const char *what)
{
	const char *hit = NULL;

	for (const char *q = strstr(s, what); q; q = strstr(q + 1, what))
		hit = q;
	return hit;
}

/* A small decimal number that is all of [s, s + n): 0 .. max, or -1. */
static int small_number(const char *s, size_t n, int max)
{
	int v = 0;

	if (n == 0 || n > 2 || (n == 2 && s[0] == '0'))
		return -1;
	for (size_t i = 0; i < n; i++) {
		if (!isdigit((unsigned char)s[i]))
			return -1;
		v = v * 10 + (s[i] - '0');
	}
	return v <= max ? v : -1;
}

static int split_w1(struct aalr_conf_sensor_path *sp)
{
	const char *mid = last_of(sp->path, "/bus/w1/devices/"), *id, *slash;

	if (!mid || mid == sp->path)
		return -EINVAL;
	id = mid + strlen("/bus/w1/devices/");
	slash = strchr(id, '/');
	if (!slash || !w1_id_ok(id, (size_t)(slash - id)))
		return -EINVAL;
	if (strcmp(slash + 1, "w1_slave") && strcmp(slash + 1, "temperature"))
		return -EINVAL;
	snprintf(sp->root, sizeof(sp->root), "%.*s", (int)(mid - sp->path), sp->path);
	snprintf(sp->w1_id, sizeof(sp->w1_id), "%.*s", (int)(slash - id), id);
	sp->w1_temperature_file = strcmp(slash + 1, "temperature") == 0;
	return 0;
}

static int split_iio(struct aalr_conf_sensor_path *sp)
{
	static const char dev[] = "/bus/iio/devices/iio:device", ch[] = "/in_voltage";
	const char *mid = last_of(sp->path, dev), *d, *c, *raw;
	int device, channel;

	if (!mid || mid == sp->path)
		return -EINVAL;
	d = mid + strlen(dev);
	c = strstr(d, ch);
	if (!c)
		return -EINVAL;
	raw = strstr(c + strlen(ch), "_raw");
	if (!raw || raw[4])
		return -EINVAL;
	device = small_number(d, (size_t)(c - d), 63);
	channel = small_number(c + strlen(ch), (size_t)(raw - c - strlen(ch)), 7);
	if (device < 0 || channel < 0)
		return -EINVAL;
	snprintf(sp->root, sizeof(sp->root), "%.*s", (int)(mid - sp->path), sp->path);
	sp->iio_device = device;
	sp->iio_channel = channel;
	return 0;
}

static int check_sensor_path(struct conf_parse *p, unsigned i, struct aalr_conf_sensor_path *sp,
			     const char *key)
{
	bool ds = p->work.zones[i].sensor == AALR_CONF_SENSOR_DS18B20;
	char n[16];

	if (!sp->path[0])
		return 0;
	if ((ds ? split_w1(sp) : split_iio(sp)) == 0)
		return 0;
	return conf__fail(p, line_of(p, CONF_SEC_ZONE, i, key), "%s.%s: %s: want %s",
			  sname(n, sizeof(n), CONF_SEC_ZONE, i), key, sp->path,
			  ds ? "ROOT/bus/w1/devices/28-XXXXXXXXXXXX/w1_slave (or .../temperature) "
			       "for sensor = ds18b20"
			     : "ROOT/bus/iio/devices/iio:deviceN/in_voltageM_raw for sensor = ntc");
}

static int check_zone_limits(struct conf_parse *p, unsigned i)
{
	const struct aalr_conf_zone *z = &p->work.zones[i];
	enum conf_sec Z = CONF_SEC_ZONE;
	int tl = line_of(p, Z, i, "target_max_c");
	char n[16];

	sname(n, sizeof(n), Z, i);
	if (!(z->min_c < z->max_c))
		return conf__fail(p, first_of(p, Z, i, "min_c", "max_c"),
				  "%s.min_c: %g is not below %s.max_c %g", n, z->min_c, n, z->max_c);
	if (!(z->target_max_c > z->min_c && z->target_max_c <= z->max_c))
		return conf__fail(p, tl ? tl : later(p, Z, i, "min_c", "max_c"),
				  "%s.target_max_c: %g is outside (min_c %g, max_c %g]", n,
				  z->target_max_c, z->min_c, z->max_c);
	if (!(z->min_c + z->reset_hyst_c < z->max_c - z->reset_hyst_c))
		return conf__fail(p, later(p, Z, i, "reset_hyst_c", "max_c"),
				  "%s.reset_hyst_c: %g leaves no reset band inside [min_c %g, max_c "
				  "%g]", n, z->reset_hyst_c, z->min_c, z->max_c);
	if (!((uint64_t)z->stale_ms >= 2ull * z->sensor_period_ms))
		return conf__fail(p, later(p, Z, i, "stale_ms", "sensor_period_ms"),
				  "%s.stale_ms: %u is below 2 sensor periods (sensor_period_ms %u)",
				  n, (unsigned)z->stale_ms, (unsigned)z->sensor_period_ms);
	if (!(z->pid_rate_hz * p->work.rt.period_us <= 1e6)) {
		int a = line_of(p, Z, i, "pid_rate_hz"), b = line_of(p, CONF_SEC_RT, 0, "period_us");

		return conf__fail(p, a > b ? a : b, "%s.pid_rate_hz: %g is above the RT rate "
				  "(rt.period_us %u)", n, z->pid_rate_hz,
				  (unsigned)p->work.rt.period_us);
	}
	if (!(z->lease_ms * z->pid_rate_hz >= 2000))
		return conf__fail(p, later(p, Z, i, "lease_ms", "pid_rate_hz"),
				  "%s.lease_ms: %u is below 2 PID periods (pid_rate_hz %g)", n,
				  (unsigned)z->lease_ms, z->pid_rate_hz);
	if (!(z->min_on_ms < z->window_ms && z->min_off_ms < z->window_ms))
		return conf__fail(p, later(p, Z, i, z->min_on_ms < z->window_ms ? "min_off_ms"
							  : "min_on_ms", "window_ms"),
				  "%s.%s: %u is not below window_ms %u", n,
				  z->min_on_ms < z->window_ms ? "min_off_ms" : "min_on_ms",
				  (unsigned)(z->min_on_ms < z->window_ms ? z->min_off_ms : z->min_on_ms),
				  (unsigned)z->window_ms);
	return 0;
}

static bool same_heater(const struct aalr_conf_zone *a, const struct aalr_conf_zone *b)
{
	if (a->backend != b->backend)
		return false;
	return a->backend == AALR_CONF_HEATER_GPIO
		       ? strcmp(a->chip, b->chip) == 0 && a->line == b->line
		       : strcmp(a->value_file, b->value_file) == 0;
}

static bool shares_sensor(const struct aalr_conf_zone *a, const char *path)
{
	return path[0] && (strcmp(a->sensor_path.path, path) == 0 ||
			   strcmp(a->sensor_path2.path, path) == 0);
}

static int check_zone(struct conf_parse *p, unsigned i)
{
	struct aalr_conf_zone *z = &p->work.zones[i];
	char n[16];

	sname(n, sizeof(n), CONF_SEC_ZONE, i);
	if (check_zone_limits(p, i) ||
	    check_sensor_path(p, i, &z->sensor_path, "sensor_path") ||
	    check_sensor_path(p, i, &z->sensor_path2, "sensor_path2"))
		return p->ret;
	if (strcmp(z->sensor_path.path, z->sensor_path2.path) == 0)
		return conf__fail(p, line_of(p, CONF_SEC_ZONE, i, "sensor_path2"),
				  "%s.sensor_path2: the same sensor as %s.sensor_path", n, n);
	for (unsigned j = 0; j < i; j++) {
		const struct aalr_conf_zone *o = &p->work.zones[j];

		if (!o->present)
			continue;
		if (same_heater(o, z))
			return conf__fail(p, line_of(p, CONF_SEC_ZONE, i,
						     z->backend == AALR_CONF_HEATER_GPIO ? "line"
										: "value_file"),
					  "%s.%s: zone.%u's heater too", n,
					  z->backend == AALR_CONF_HEATER_GPIO ? "line" : "value_file",
					  j + 1);
		if (shares_sensor(o, z->sensor_path.path) || shares_sensor(o, z->sensor_path2.path))
			return conf__fail(p, line_of(p, CONF_SEC_ZONE, i,
						     shares_sensor(o, z->sensor_path.path)
							     ? "sensor_path" : "sensor_path2"),
					  "%s.%s: zone.%u's sensor too", n,
					  shares_sensor(o, z->sensor_path.path) ? "sensor_path"
										: "sensor_path2",
					  j + 1);
	}
	return 0;
}

int conf__check(struct conf_parse *p)
{
	struct aalr_conf *c = &p->work;

	if (check_keys(p))
		return p->ret;
	for (unsigned i = 0; i < AALR_CONF_MAX_ARMS; i++)
		c->n_arms += c->arms[i].present;
	for (unsigned i = 0; i < AALR_CONF_MAX_ZONES; i++)
		c->n_zones += c->zones[i].present;
	if (c->n_arms == 0)
		return conf__fail(p, 0, "arm.1: missing (at least one [arm.N] section is required)");
	if (check_timing(p))
		return p->ret;
	for (unsigned i = 0; i < AALR_CONF_MAX_ARMS; i++)
		if (c->arms[i].present && check_arm(p, i))
			return p->ret;
	for (unsigned i = 0; i < AALR_CONF_MAX_ZONES; i++)
		if (c->zones[i].present && check_zone(p, i))
			return p->ret;
	return 0;
}

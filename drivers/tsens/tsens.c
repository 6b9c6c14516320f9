/* SPDX-License-Identifier: MIT */
/* Reading and judging the sysfs files; NTC conversion. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "tsens.h"

#define POWER_ON_MC 85000

const char *tsens_status_name(enum tsens_status s)
{
	static const char *const names[TSENS_STATUS_COUNT] = {
		[TSENS_OK] = "ok",
		[TSENS_CRC_BAD] = "crc NO",
		[TSENS_POWER_ON] = "85 degC power-on value",
		[TSENS_OUT_OF_RANGE] = "out of range",
		[TSENS_MALFORMED] = "malformed",
		[TSENS_MISSING] = "missing file",
		[TSENS_NTC_OPEN] = "NTC open",
		[TSENS_NTC_SHORT] = "NTC shorted",
		[TSENS_ALL_ZERO] = "all-zero scratchpad",
		[TSENS_TIMEOUT] = "read timed out",
		[TSENS_NO_SAMPLE] = "no sample yet",
		[TSENS_SENSOR_CRC] = "sensor fault: crc",
		[TSENS_SENSOR_INVALID] = "sensor fault: invalid readings",
		[TSENS_SENSOR_IO] = "sensor fault: i/o",
		[TSENS_SENSOR_NTC_OPEN] = "sensor fault: NTC open (mintemp)",
		[TSENS_SENSOR_NTC_SHORT] = "sensor fault: NTC shorted (maxtemp)",
		[TSENS_SENSOR_TIMEOUT] = "sensor fault: read timeout",
	};

	return (unsigned)s < TSENS_STATUS_COUNT ? names[s] : "unknown";
}

bool tsens_status_is_fault(enum tsens_status s)
{
	return s >= TSENS_SENSOR_CRC && s < TSENS_STATUS_COUNT;
}

/* The whole (small) file into @buf; its length, or -1 if unreadable. */
static ssize_t slurp(const char *path, char *buf, size_t cap)
{
	int fd = open(path, O_RDONLY | O_CLOEXEC);
	ssize_t n, total = 0;

	if (fd < 0)
		return -1;
	while ((size_t)total < cap - 1 && (n = read(fd, buf + total, cap - 1 - (size_t)total)) > 0)
		total += n;
	close(fd);
	buf[total] = '\0';
	return n < 0 ? -1 : total;
}

/* A whole decimal integer (optionally signed, then whitespace only). */
static bool parse_long(const char *s, long *v)
{
	char *end;

	errno = 0;
	*v = strtol(s, &end, 10);
	if (end == s || errno)
		return false;
	while (*end == ' ' || *end == '\n' || *end == '\r' || *end == '\t')
		end++;
	return *end == '\0';
}

static enum tsens_status judge(const struct tsens_config *c, long mC, int32_t *out)
{
	if (mC == POWER_ON_MC && c->kind == TSENS_DS18B20)
		return TSENS_POWER_ON;
	if (!(mC >= c->min_mC && mC <= c->max_mC))
		return TSENS_OUT_OF_RANGE;
	*out = (int32_t)mC;
	return TSENS_OK;
}

/*
 * The nine scratchpad bytes before the CRC all zero? A real DS18B20 never
 * sends that (byte 5 is 0xff, byte 7 0x10), but a data line held low reads
 * as zeros, and the CRC of zeros is 00, so w1 says YES.
 */
static bool scratchpad_all_zero(const char *line, const char *crc)
{
	int bytes = 0;

	for (const char *p = line; p < crc; p++) {
		if (*p == ' ' || *p == ':')
			continue;
		if (*p != '0')
			return false;
		bytes++;
	}
	return bytes > 0;
}

/* "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n72 01 ... t=23125\n" */
static enum tsens_status parse_w1_slave(const char *text, long *mC)
{
	const char *nl = strchr(text, '\n'), *crc = strstr(text, "crc="), *t;

	if (!nl || !crc || crc > nl)
		return TSENS_MALFORMED;
	if (nl - crc >= 3 && strncmp(nl - 2, "NO", 2) == 0)
		return TSENS_CRC_BAD;
	if (nl - crc < 4 || strncmp(nl - 3, "YES", 3) != 0)
		return TSENS_MALFORMED;
	if (scratchpad_all_zero(text, crc))
		return TSENS_ALL_ZERO;
	t = strstr(nl + 1, "t=");
	if (!t || !parse_long(t + 2, mC))
		return TSENS_MALFORMED;
	return TSENS_OK;
}

static enum tsens_status read_ds18b20(const struct tsens_config *c, int32_t *out)
{
	char path[256], text[256];
	enum tsens_status st;
	long mC;
	ssize_t n;

	snprintf(path, sizeof(path), "%s/bus/w1/devices/%s/%s", c->root, c->w1_id,
		 c->w1_temperature_file ? "temperature" : "w1_slave");
	n = slurp(path, text, sizeof(text));
	if (n < 0)
		return TSENS_MISSING;
	if (c->w1_temperature_file)
		st = parse_long(text, &mC) ? TSENS_OK : TSENS_MALFORMED;
	else
		st = parse_w1_slave(text, &mC);
	return st == TSENS_OK ? judge(c, mC, out) : st;
}

int tsens_ntc_resistance(const struct tsens_ntc *n, double v, double *ohm)
{
	/* The NTC from the node to ground, r_fixed from the supply to it. */
	if (!(v > 0.01 * n->supply_v && v < 0.99 * n->supply_v))
		return -EDOM;
	*ohm = n->r_fixed_ohm * v / (n->supply_v - v);
	return 0;
}

int tsens_ntc_temp_mC(const struct tsens_ntc *n, double ohm, int32_t *temp_mC)
{
	double inv_t, ln;

	if (!(ohm > 0 && isfinite(ohm)))
		return -EDOM;
	ln = log(ohm);
	if (n->beta > 0)
		inv_t = 1.0 / (n->t0_c + 273.15) + log(ohm / n->r0_ohm) / n->beta;
	else
		inv_t = n->sh_a + n->sh_b * ln + n->sh_c * ln * ln * ln;
	/* In range before the cast: converting an out-of-range double is
	 * undefined behaviour. */
	if (!(inv_t > 0 && (1.0 / inv_t - 273.15) * 1000.0 < (double)INT32_MAX))
		return -EDOM;
	*temp_mC = (int32_t)lround((1.0 / inv_t - 273.15) * 1000.0);
	return 0;
}

static enum tsens_status read_ntc(const struct tsens_config *c, int32_t *out)
{
	char path[256], text[64];
	double scale, ohm, v;
	long raw;
	int32_t mC;

	snprintf(path, sizeof(path), "%s/bus/iio/devices/iio:device%d/in_voltage%d_raw", c->root,
		 c->iio_device, c->iio_channel);
	if (slurp(path, text, sizeof(text)) < 0)
		return TSENS_MISSING;
	if (!parse_long(text, &raw))
		return TSENS_MALFORMED;
	snprintf(path, sizeof(path), "%s/bus/iio/devices/iio:device%d/in_voltage%d_scale", c->root,
		 c->iio_device, c->iio_channel);
	if (slurp(path, text, sizeof(text)) < 0)
		return TSENS_MISSING;
	if (sscanf(text, "%lf", &scale) != 1 || !(scale > 0 && isfinite(scale)))
		return TSENS_MALFORMED;
	/* IIO: raw x scale is millivolts. */
	v = raw * scale / 1000.0;
	if (tsens_ntc_resistance(&c->ntc, v, &ohm) != 0) {
		/* The NTC is the low side: without it the node floats up to
		 * the supply (infinitely cold), shorted it sits at ground. */
		if (v >= 0.99 * c->ntc.supply_v)
			return TSENS_NTC_OPEN;
		if (v <= 0.01 * c->ntc.supply_v)
			return TSENS_NTC_SHORT;
		return TSENS_MALFORMED;
	}
	if (tsens_ntc_temp_mC(&c->ntc, ohm, &mC) != 0)
		return TSENS_OUT_OF_RANGE;
	return judge(c, mC, out);
}

enum tsens_status tsens_read(const struct tsens_config *cfg, int32_t *temp_mC)
{
	int32_t v;
	enum tsens_status st;

	if (cfg->kind == TSENS_DS18B20 && cfg->w1_id)
		st = read_ds18b20(cfg, &v);
	else if (cfg->kind == TSENS_NTC_IIO)
		st = read_ntc(cfg, &v);
	else
		return TSENS_MISSING;
	if (st == TSENS_OK)
		*temp_mC = v;
	return st;
}

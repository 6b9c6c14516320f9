/* SPDX-License-Identifier: MIT */
/*
 * tsens: temperature sensors on sysfs, read in a non-RT thread.
 *
 * DS18B20 on 1-Wire (w1_slave with its "crc=.. YES/NO" and "t=" lines, or the
 * newer "temperature" file) and an NTC thermistor on an ADS1115 through IIO
 * (in_voltageN_raw x in_voltageN_scale, a divider, Beta or Steinhart-Hart).
 * The sysfs root is configurable, so tests and the simulator point it at a
 * directory tree. Invalid readings (CRC NO, the 85 degC power-on value,
 * out of range, truncated or missing file, open or shorted NTC) are
 * rejected with a reason and counted.
 *
 * Sysfs reads can block for 750 ms (a DS18B20 conversion): never in the RT
 * thread. A reader thread publishes each sample (value, monotonic time,
 * status) in one atomic word; the RT side only loads it. [init] functions
 * set up, tsens_read() is [any] but blocking, tsens_latest() is [rt].
 */
#ifndef TSENS_H
#define TSENS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

enum tsens_kind {
	TSENS_DS18B20 = 1,
	TSENS_NTC_IIO = 2,
};

/* Why a reading was refused (TSENS_OK: it was not). */
enum tsens_status {
	TSENS_OK = 0,
	TSENS_CRC_BAD,      /* w1_slave says crc=.. NO */
	TSENS_POWER_ON,     /* exactly 85.000 degC: the DS18B20's reset value */
	TSENS_OUT_OF_RANGE, /* outside [min_mC, max_mC] */
	TSENS_MALFORMED,    /* truncated or unparsable content */
	TSENS_MISSING,      /* the file cannot be opened or read */
	TSENS_OPEN_OR_SHORT,/* NTC divider voltage at a rail */
	TSENS_NO_SAMPLE,    /* tsens_latest(): nothing published yet */
	TSENS_STATUS_COUNT,
};

/* Name of @s ("crc NO", "85 degC power-on value", ...). */
const char *tsens_status_name(enum tsens_status s);

struct tsens_ntc {
	double r_fixed_ohm;  /* divider resistor, between supply and the sense node */
	double supply_v;     /* divider supply */
	/* Beta model when beta > 0: R(T) = r0 * exp(beta * (1/T - 1/T0)). */
	double r0_ohm, t0_c, beta;
	/* Steinhart-Hart otherwise: 1/T = a + b ln R + c (ln R)^3, T in K. */
	double sh_a, sh_b, sh_c;
};

struct tsens_config {
	enum tsens_kind kind;
	const char *root;        /* "/sys" on the robot; a test tree elsewhere */
	const char *w1_id;       /* DS18B20: "28-0123456789ab" */
	bool w1_temperature_file;/* DS18B20: read "temperature" instead of w1_slave */
	int iio_device;          /* NTC: iio:deviceN */
	int iio_channel;         /* NTC: in_voltageM */
	struct tsens_ntc ntc;
	int32_t min_mC, max_mC;  /* plausible range; anything else is refused */
};

/*
 * Read the sensor once (blocking: sysfs). Returns TSENS_OK with *@temp_mC
 * set, or the reason it refused the reading (nothing written). [init/any,
 * never rt]
 */
enum tsens_status tsens_read(const struct tsens_config *cfg, int32_t *temp_mC);

/* NTC conversion alone (tested apart): resistance from the divider voltage,
 * temperature from the resistance. 0 or -EDOM. [any] */
int tsens_ntc_resistance(const struct tsens_ntc *n, double v, double *ohm);
int tsens_ntc_temp_mC(const struct tsens_ntc *n, double ohm, int32_t *temp_mC);

struct tsens_reader;

/* Start a thread that reads @cfg every @period_ms and publishes. On success
 * *@out is set; stop with tsens_reader_stop(). 0 or -errno. [init] */
int tsens_reader_start(struct tsens_reader **out, const struct tsens_config *cfg,
		       uint32_t period_ms);
void tsens_reader_stop(struct tsens_reader *r);

/*
 * The latest good sample and its age now (ns), set whenever there has been
 * one; the return value is the status of the latest attempt (TSENS_OK when
 * it was good, TSENS_NO_SAMPLE before any). A refused reading does not
 * replace the last good value: its age keeps growing, which is what the
 * staleness check looks at. [rt]
 */
enum tsens_status tsens_latest(const struct tsens_reader *r, int32_t *temp_mC, int64_t *age_ns);

/* Readings refused so far, by reason (@counts has TSENS_STATUS_COUNT
 * entries), and readings accepted. [any] */
void tsens_reader_counts(const struct tsens_reader *r, uint64_t *counts, uint64_t *good);

#endif /* TSENS_H */

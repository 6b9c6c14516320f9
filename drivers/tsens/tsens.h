/* SPDX-License-Identifier: MIT */
/*
 * tsens: temperature sensors on sysfs, read in a non-RT thread.
 *
 * DS18B20 on 1-Wire (w1_slave with its "crc=.. YES/NO" and "t=" lines, or the
 * newer "temperature" file) and an NTC thermistor on an ADS1115 through IIO
 * (in_voltageN_raw x in_voltageN_scale, a divider, Beta or Steinhart-Hart).
 * The sysfs root is configurable, so tests and the simulator point it at a
 * directory tree. Invalid readings (CRC NO, an all-zero scratchpad, the
 * 85 degC power-on value, out of range, truncated or missing file, open or
 * shorted NTC, a read slower than its timeout) are rejected with a reason
 * and counted; consecutive ones latch a sensor fault.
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

/*
 * What a reading was (TSENS_OK: accepted). The ones before TSENS_NO_SAMPLE
 * are why one reading was refused; the TSENS_SENSOR_* ones are faults the
 * reader latched (see tsens_reader_start()), which only a new reader clears.
 */
enum tsens_status {
	TSENS_OK = 0,
	TSENS_CRC_BAD,      /* w1_slave says crc=.. NO */
	TSENS_POWER_ON,     /* exactly 85.000 degC: the DS18B20's reset value */
	TSENS_OUT_OF_RANGE, /* outside [min_mC, max_mC] */
	TSENS_MALFORMED,    /* truncated or unparsable content */
	TSENS_MISSING,      /* the file cannot be opened or read */
	TSENS_NTC_OPEN,     /* NTC divider at the supply rail: no NTC (reads as MINTEMP) */
	TSENS_NTC_SHORT,    /* NTC divider at ground: shorted NTC (reads as MAXTEMP) */
	TSENS_ALL_ZERO,     /* DS18B20 scratchpad all 00 (crc=00 YES, t=0): data line
			     * held low, so the CRC of nothing passes */
	TSENS_TIMEOUT,      /* the read took longer than read_timeout_ms; value dropped */
	TSENS_NO_SAMPLE,    /* tsens_latest(): no good sample yet */
	/* Latched faults, after fault_after consecutive refusals of that class
	 * (a timeout latches at once: a hung bus is not noise). */
	TSENS_SENSOR_CRC,       /* CRC_BAD */
	TSENS_SENSOR_INVALID,   /* POWER_ON, OUT_OF_RANGE, MALFORMED */
	TSENS_SENSOR_IO,        /* MISSING, ALL_ZERO */
	TSENS_SENSOR_NTC_OPEN,  /* NTC_OPEN: Marlin's MINTEMP */
	TSENS_SENSOR_NTC_SHORT, /* NTC_SHORT: Marlin's MAXTEMP */
	TSENS_SENSOR_TIMEOUT,   /* a read outstanding for longer than read_timeout_ms */
	TSENS_STATUS_COUNT,
};

/* A latched sensor fault (TSENS_SENSOR_*)? [any] */
bool tsens_status_is_fault(enum tsens_status s);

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
	int32_t min_mC, max_mC;  /* plausible range; anything else is refused;
				  * the reader needs both within +-524287 */
	/* Reader only. Consecutive refusals that latch a fault; 0: the default,
	 * TSENS_FAULT_AFTER_DEFAULT (Klipper's 4). */
	uint32_t fault_after;
	/* Reader only. A read outstanding for longer is a fault; 0: the
	 * default, TSENS_READ_TIMEOUT_MS_DEFAULT (a 12-bit DS18B20 conversion
	 * is 750 ms, and w1_therm may read twice). */
	uint32_t read_timeout_ms;
};

#define TSENS_FAULT_AFTER_DEFAULT 4u
#define TSENS_READ_TIMEOUT_MS_DEFAULT 2000u

/* tsens_latest()'s temperature before any good sample: hotter than any
 * limit, so a check that forgets the status turns the heater off. */
#define TSENS_NO_TEMP_MC INT32_MAX

/*
 * Read the sensor once (blocking: sysfs). Returns TSENS_OK with *@temp_mC
 * set, or the reason it refused the reading (nothing written). [init/any,
 * never rt]
 */
enum tsens_status tsens_read(const struct tsens_config *cfg, int32_t *temp_mC);

/* NTC conversion alone (tested apart): resistance from the divider voltage,
 * temperature from the resistance. 0 or -EDOM (voltage not strictly
 * inside 1 %..99 % of the supply, resistance not finite and positive, or a
 * temperature beyond int32 mC; NaN and Inf included). [any] */
int tsens_ntc_resistance(const struct tsens_ntc *n, double v, double *ohm);
int tsens_ntc_temp_mC(const struct tsens_ntc *n, double ohm, int32_t *temp_mC);

struct tsens_reader;

/*
 * Start a thread that reads @cfg every @period_ms and publishes. On success
 * *@out is set; stop with tsens_reader_stop(). Returns 0, -EINVAL (bad
 * configuration), -ENAMETOOLONG (root or w1_id too long), -ENOMEM or
 * pthread's -errno, with a one-line reason in @err. [init]
 *
 * The reader counts consecutive refusals; fault_after of them latch the
 * fault of the last one's class (TSENS_SENSOR_CRC, _INVALID, _IO,
 * _NTC_OPEN, _NTC_SHORT), and one read slower than read_timeout_ms latches
 * TSENS_SENSOR_TIMEOUT (its value is dropped). A latched fault stays for
 * the reader's lifetime and freezes the published value (its age grows):
 * the supervisor restarts the reader to clear it. Sample times are kept in
 * ms since the start, in 38 bits: a reader lives up to 8.7 years.
 */
int tsens_reader_start(struct tsens_reader **out, const struct tsens_config *cfg,
		       uint32_t period_ms, char *err, size_t errlen);

/*
 * Stop the reader and free the handle. Returns within read_timeout_ms even
 * if a read hangs in the kernel: that thread is then left to finish alone
 * (its result ignored; it frees its own share when its read returns, and
 * tsens_reader_orphans() counts it until then). Accepts NULL. [init]
 */
void tsens_reader_stop(struct tsens_reader *r);

/* Reader threads left running by tsens_reader_stop() that have not yet
 * exited (each one is a read stuck in the kernel). [any] */
unsigned tsens_reader_orphans(void);

/*
 * The latest good sample and its age now (ns). Always writes both: before
 * any good sample *@temp_mC = TSENS_NO_TEMP_MC and *@age_ns = INT64_MAX.
 * Returns a latched fault if there is one; TSENS_SENSOR_TIMEOUT while the
 * current read has been outstanding for longer than read_timeout_ms;
 * otherwise TSENS_NO_SAMPLE before any good sample, else the status of the
 * latest attempt (TSENS_OK when it was good). A refused reading does not
 * replace the last good value: its age keeps growing, which is what the
 * staleness check looks at. [rt]
 */
enum tsens_status tsens_latest(const struct tsens_reader *r, int32_t *temp_mC, int64_t *age_ns);

/* Readings refused so far, by reason (@counts has TSENS_STATUS_COUNT
 * entries), and readings accepted. [any] */
void tsens_reader_counts(const struct tsens_reader *r, uint64_t *counts, uint64_t *good);

#endif /* TSENS_H */

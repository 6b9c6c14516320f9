/* SPDX-License-Identifier: MIT */
/* Temperature sensors on a sysfs tree made by the test: every valid and
 * invalid form, the NTC maths, the reader thread and staleness. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tsens.h"

static char root[64];

static void put(const char *rel, const char *text)
{
	char path[256], dir[256];
	FILE *f;

	snprintf(path, sizeof(path), "%s/%s", root, rel);
	snprintf(dir, sizeof(dir), "%s", path);
	for (char *p = dir + strlen(root) + 1; (p = strchr(p, '/')); p++) {
		*p = '\0';
		mkdir(dir, 0755);
		*p = '/';
	}
	f = fopen(path, "w");
	assert_non_null(f);
	fputs(text, f);
	fclose(f);
}

static int setup(void **state)
{
	(void)state;
	snprintf(root, sizeof(root), "/tmp/tsens-XXXXXX");
	return mkdtemp(root) ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[128];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf %s", root);
	return system(cmd) == 0 ? 0 : -1;
}

static struct tsens_config w1(void)
{
	return (struct tsens_config){.kind = TSENS_DS18B20, .root = root, .w1_id = "28-00000a1b2c3d",
				     .min_mC = -55000, .max_mC = 125000};
}

#define W1 "bus/w1/devices/28-00000a1b2c3d/w1_slave"
#define LINE1 "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n"

static void ds18b20_w1_slave_forms(void **state)
{
	struct tsens_config c = w1();
	int32_t t = 0;

	(void)state;
	put(W1, LINE1 "72 01 4b 46 7f ff 0e 10 57 t=23125\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	assert_int_equal(t, 23125);
	put(W1, LINE1 "5e ff 4b 46 7f ff 02 10 56 t=-10125\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	assert_int_equal(t, -10125);
	t = 7;
	put(W1, "72 01 4b 46 7f ff 0e 10 57 : crc=57 NO\n72 01 4b 46 7f ff 0e 10 57 t=23125\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_CRC_BAD);
	put(W1, LINE1 "50 05 4b 46 7f ff 0c 10 1c t=85000\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_POWER_ON);
	put(W1, LINE1 "00 00 00 00 00 00 00 00 00 t=130000\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OUT_OF_RANGE);
	put(W1, LINE1);
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put(W1, LINE1 "72 01 t=2x3\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put(W1, "");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put(W1, "72 01 4b 46 7f ff 0e 10 57 : crc=57 YE");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	assert_int_equal(t, 7); /* refusals never wrote it */
	c.w1_id = "28-nosuchsensor";
	assert_int_equal(tsens_read(&c, &t), TSENS_MISSING);
	assert_string_equal(tsens_status_name(TSENS_POWER_ON), "85 degC power-on value");
}

static void ds18b20_temperature_file(void **state)
{
	struct tsens_config c = w1();
	int32_t t = 0;

	(void)state;
	c.w1_temperature_file = true;
	put("bus/w1/devices/28-00000a1b2c3d/temperature", "23125\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	assert_int_equal(t, 23125);
	put("bus/w1/devices/28-00000a1b2c3d/temperature", "hot\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put("bus/w1/devices/28-00000a1b2c3d/temperature", "85000\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_POWER_ON);
}

static struct tsens_config ntc(bool beta)
{
	struct tsens_config c = {.kind = TSENS_NTC_IIO, .root = root, .iio_device = 0,
				 .iio_channel = 1, .min_mC = -40000, .max_mC = 150000};

	c.ntc = (struct tsens_ntc){.r_fixed_ohm = 10000, .supply_v = 3.3};
	if (beta) {
		c.ntc.r0_ohm = 10000;
		c.ntc.t0_c = 25;
		c.ntc.beta = 3950;
	} else {
		/* A common 10 k NTC's Steinhart-Hart coefficients. */
		c.ntc.sh_a = 1.009249522e-3;
		c.ntc.sh_b = 2.378405444e-4;
		c.ntc.sh_c = 2.019202697e-7;
	}
	return c;
}

static void ntc_on_iio_with_beta_and_steinhart_hart(void **state)
{
	struct tsens_config c = ntc(true);
	int32_t t = 0;
	double ohm;

	(void)state;
	/* ADS1115 at +-4.096 V: 0.125 mV per LSB; 13200 LSB = 1.65 V = half
	 * the supply, so R = R_fixed = R0: 25 degC. */
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "13200\n");
	put("bus/iio/devices/iio:device0/in_voltage1_scale", "0.125000000\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	assert_int_equal(t, 25000);
	c = ntc(false);
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	{
		double l = log(10000.0);
		double want = 1.0 / (c.ntc.sh_a + c.ntc.sh_b * l + c.ntc.sh_c * l * l * l) - 273.15;

		assert_int_equal(t, (int32_t)lround(want * 1000)); /* 24.7 degC for this part */
	}
	/* Beta model at 10 k / 2 = 5 k: 1/T = 1/298.15 + ln(0.5)/3950. */
	c = ntc(true);
	assert_int_equal(tsens_ntc_temp_mC(&c.ntc, 5000, &t), 0);
	assert_int_equal(t, (int32_t)lround((1.0 / (1.0 / 298.15 + log(0.5) / 3950) - 273.15) * 1000));
	assert_int_equal(tsens_ntc_resistance(&c.ntc, 2.2, &ohm), 0);
	assert_true(fabs(ohm - 20000) < 1e-6);
	/* At a rail: open (no NTC) or shorted. */
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "26390\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_NTC_OPEN);
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "3\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_NTC_SHORT);
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "x\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "13200\n");
	put("bus/iio/devices/iio:device0/in_voltage1_scale", "-1\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	c.iio_channel = 3;
	assert_int_equal(tsens_read(&c, &t), TSENS_MISSING);
}

/* The RT side only loads the published word, every cycle, while the reader
 * thread keeps reading the sensor (its own allocations are not the RT side's). */
static void latest_never_allocates(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	int32_t t = 0;
	int64_t age = -1;
	int ok = 0;

	(void)state;
	put(W1, LINE1 "72 01 4b 46 7f ff 0e 10 57 t=31000\n");
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	for (int i = 0; i < 400 && tsens_latest(r, &t, &age) != TSENS_OK; i++)
		usleep(5000);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 100000; i++)
		ok += tsens_latest(r, &t, &age) == TSENS_OK;
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(ok, 100000);
	assert_int_equal(t, 31000);
	tsens_reader_stop(r);
}

static void reader_publishes_and_a_refusal_leaves_the_value_ageing(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	uint64_t counts[TSENS_STATUS_COUNT], good;
	int32_t t = 0;
	int64_t age = -1, age2;

	(void)state;
	c.fault_after = 10000; /* refusals here, not a fault */
	put(W1, LINE1 "72 01 4b 46 7f ff 0e 10 57 t=31000\n");
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	for (int i = 0; i < 200 && tsens_latest(r, &t, &age) != TSENS_OK; i++)
		usleep(5000);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_OK);
	assert_int_equal(t, 31000);
	assert_true(age >= 0 && age < 2000000000);
	put(W1, "72 01 4b 46 7f ff 0e 10 57 : crc=57 NO\n72 01 t=99000\n");
	for (int i = 0; i < 200 && tsens_latest(r, &t, &age) != TSENS_CRC_BAD; i++)
		usleep(5000);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_CRC_BAD);
	assert_int_equal(t, 31000); /* the last good value, still */
	usleep(50000);
	tsens_latest(r, &t, &age2);
	assert_true(age2 >= age + 40000000); /* and it grows: stale */
	tsens_reader_counts(r, counts, &good);
	assert_true(counts[TSENS_CRC_BAD] >= 1);
	assert_true(good >= 1);
	tsens_reader_stop(r);
	tsens_reader_stop(NULL);
}

static void a_reader_without_its_file_never_has_a_value(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	uint64_t counts[TSENS_STATUS_COUNT], good;
	int32_t t = 1234;
	int64_t age = 0;

	(void)state;
	c.w1_id = "28-absent";
	c.fault_after = 10000;
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	for (int i = 0; i < 2000; i++) {
		tsens_reader_counts(r, counts, &good);
		if (counts[TSENS_MISSING] >= 1)
			break;
		usleep(5000);
	}
	assert_true(counts[TSENS_MISSING] >= 1);
	/* Not the refusal: "nothing yet", and an age no staleness check passes. */
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_NO_SAMPLE);
	assert_int_equal(t, TSENS_NO_TEMP_MC);
	assert_true(age == INT64_MAX);
	tsens_reader_stop(r);
	c.w1_id = NULL;
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), -EINVAL);
}

#define ZERO9 "00 00 00 00 00 00 00 00 00"

static void an_all_zero_scratchpad_is_refused_and_a_real_zero_is_not(void **state)
{
	struct tsens_config c = w1();
	int32_t t = 7;

	(void)state;
	/* A data line held low: nine zero bytes, whose CRC is 00, so YES. */
	put(W1, ZERO9 " : crc=00 YES\n" ZERO9 " t=0\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_ALL_ZERO);
	assert_int_equal(t, 7);
	assert_string_equal(tsens_status_name(TSENS_ALL_ZERO), "all-zero scratchpad");
	/* 0.000 degC from a live sensor: config 7f, reserved ff .. 10. */
	put(W1, "00 00 4b 46 7f ff 10 10 8f : crc=8f YES\n00 00 4b 46 7f ff 10 10 8f t=0\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OK);
	assert_int_equal(t, 0);
}

static void an_ntc_scale_of_inf_or_nan_is_malformed(void **state)
{
	struct tsens_config c = ntc(true);
	int32_t t = 7;

	(void)state;
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "13200\n");
	put("bus/iio/devices/iio:device0/in_voltage1_scale", "inf\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	put("bus/iio/devices/iio:device0/in_voltage1_scale", "nan\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_MALFORMED);
	assert_int_equal(t, 7);
	/* A resistance so small the temperature overflows int32 mC: refused,
	 * not cast (undefined behaviour). */
	assert_int_equal(tsens_ntc_temp_mC(&c.ntc, 10000 * exp(3950 * (1e-9 - 1 / 298.15)), &t),
			 -EDOM);
	assert_int_equal(tsens_ntc_temp_mC(&c.ntc, NAN, &t), -EDOM);
	assert_int_equal(tsens_ntc_temp_mC(&c.ntc, INFINITY, &t), -EDOM);
	assert_int_equal(t, 7);
}

static void latest_before_any_good_sample_says_so_with_an_infinite_age(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	int32_t t = 0;
	int64_t age = 0; /* an age initialised to 0 must not look fresh */
	int nosample = 0;

	(void)state;
	c.fault_after = 10000;
	put(W1, "72 01 4b 46 7f ff 0e 10 57 : crc=57 NO\n72 01 t=23125\n");
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	/* Before and after the first refusal alike. */
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_NO_SAMPLE);
	assert_int_equal(t, TSENS_NO_TEMP_MC);
	assert_true(age == INT64_MAX);
	for (uint64_t counts[TSENS_STATUS_COUNT], good, i = 0; i < 2000; i++) {
		tsens_reader_counts(r, counts, &good);
		if (counts[TSENS_CRC_BAD] >= 2)
			break;
		usleep(5000);
	}
	t = 0;
	age = 0;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 10000; i++)
		nosample += tsens_latest(r, &t, &age) == TSENS_NO_SAMPLE;
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(nosample, 10000);
	assert_int_equal(t, TSENS_NO_TEMP_MC);
	assert_true(age == INT64_MAX);
	assert_string_equal(tsens_status_name(TSENS_NO_SAMPLE), "no sample yet");
	tsens_reader_stop(r);
}

/* The test is the sensor: w1_slave is a FIFO, so the reader's every read
 * waits for one feed() and the test steps it reading by reading. */
static char fifo[256];

static void make_fifo(void)
{
	put(W1, ""); /* the directories */
	snprintf(fifo, sizeof(fifo), "%s/%s", root, W1);
	assert_int_equal(unlink(fifo), 0);
	assert_int_equal(mkfifo(fifo, 0600), 0);
}

static uint64_t attempts(const struct tsens_reader *r)
{
	uint64_t counts[TSENS_STATUS_COUNT], good;

	tsens_reader_counts(r, counts, &good);
	for (int i = 0; i < TSENS_STATUS_COUNT; i++)
		good += counts[i];
	return good;
}

/* Hand @text to the reader's next read and wait until it has judged it. */
static void feed(const struct tsens_reader *r, const char *text)
{
	uint64_t before = attempts(r);
	int fd = -1;

	/* A non-blocking writer's open fails (ENXIO) until the reader opens. */
	for (int i = 0; i < 10000 && fd < 0; i++) {
		fd = open(fifo, O_WRONLY | O_NONBLOCK | O_CLOEXEC);
		if (fd < 0)
			usleep(1000);
	}
	assert_true(fd >= 0);
	assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
	close(fd);
	for (int i = 0; i < 10000 && attempts(r) == before; i++)
		usleep(1000);
	assert_int_equal(attempts(r), before + 1);
}

/* Let a reader blocked on the FIFO go: a regular file takes its name and
 * the FIFO's readers see end of file. */
static void unfifo(void)
{
	char tmp[300];
	int fd = open(fifo, O_RDWR | O_NONBLOCK | O_CLOEXEC); /* never blocks */
	FILE *f;

	assert_true(fd >= 0);
	snprintf(tmp, sizeof(tmp), "%s.new", fifo);
	f = fopen(tmp, "w");
	assert_non_null(f);
	fputs(LINE1 "72 01 t=20000\n", f);
	fclose(f);
	assert_int_equal(rename(tmp, fifo), 0);
	close(fd);
}

#define CRC_NO "72 01 4b 46 7f ff 0e 10 57 : crc=57 NO\n72 01 t=23125\n"
#define GOOD(t) LINE1 "72 01 4b 46 7f ff 0e 10 57 t=" #t "\n"

static void four_consecutive_refusals_latch_a_fault_and_a_good_reading_resets_the_count(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	int32_t t = 0;
	int64_t age = 0;

	(void)state;
	make_fifo();
	c.read_timeout_ms = 600000; /* the test's pace is not the sensor's */
	assert_int_equal(tsens_reader_start(&r, &c, 1, NULL, 0), 0);
	for (int i = 0; i < 3; i++)
		feed(r, CRC_NO);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_NO_SAMPLE);
	feed(r, GOOD(31000));
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_OK);
	assert_int_equal(t, 31000);
	for (int i = 0; i < 3; i++)
		feed(r, CRC_NO);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_CRC_BAD); /* 3: not yet */
	feed(r, CRC_NO);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_SENSOR_CRC); /* 4 */
	assert_int_equal(t, 31000);
	/* Latched: a good reading neither clears it nor refreshes the value. */
	feed(r, GOOD(32000));
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_SENSOR_CRC);
	assert_int_equal(t, 31000);
	assert_true(tsens_status_is_fault(TSENS_SENSOR_CRC));
	assert_false(tsens_status_is_fault(TSENS_CRC_BAD));
	assert_false(tsens_status_is_fault(TSENS_NO_SAMPLE));
	assert_string_equal(tsens_status_name(TSENS_SENSOR_CRC), "sensor fault: crc");
	unfifo();
	tsens_reader_stop(r);
	assert_int_equal(tsens_reader_orphans(), 0);
}

/* Each reason, read over and over, latches its class's fault. */
static enum tsens_status latched_fault(struct tsens_config *c)
{
	struct tsens_reader *r;
	enum tsens_status st = TSENS_OK;
	int32_t t;
	int64_t age;

	assert_int_equal(tsens_reader_start(&r, c, 1, NULL, 0), 0);
	for (int i = 0; i < 10000 && !tsens_status_is_fault(st); i++) {
		st = tsens_latest(r, &t, &age);
		if (!tsens_status_is_fault(st))
			usleep(1000);
	}
	tsens_reader_stop(r);
	return st;
}

static void each_refusal_class_latches_its_own_fault(void **state)
{
	struct tsens_config c = w1();

	(void)state;
	put(W1, CRC_NO);
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_CRC);
	put(W1, LINE1 "50 05 4b 46 7f ff 0c 10 1c t=85000\n");
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_INVALID);
	put(W1, LINE1 "72 01 t=2x3\n");
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_INVALID);
	put(W1, ZERO9 " : crc=00 YES\n" ZERO9 " t=0\n");
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_IO);
	c.fault_after = 2;
	c.w1_id = "28-absent";
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_IO);

	c = ntc(true);
	put("bus/iio/devices/iio:device0/in_voltage1_scale", "0.125000000\n");
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "26390\n");
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_NTC_OPEN);
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "3\n");
	assert_int_equal(latched_fault(&c), TSENS_SENSOR_NTC_SHORT);
	assert_string_equal(tsens_status_name(TSENS_SENSOR_NTC_OPEN),
			    "sensor fault: NTC open (mintemp)");
	assert_string_equal(tsens_status_name(TSENS_SENSOR_NTC_SHORT),
			    "sensor fault: NTC shorted (maxtemp)");
}

/* Wait until the RT side sees the read outstanding for too long: the
 * positive sign that the reader is stuck in open() on the FIFO. */
static void wait_timeout_seen_with(const struct tsens_reader *r, int32_t want_mC)
{
	enum tsens_status st = TSENS_OK;
	int32_t t = 0;
	int64_t age = 0;

	for (int i = 0; i < 20000 && st != TSENS_SENSOR_TIMEOUT; i++) {
		st = tsens_latest(r, &t, &age);
		if (st != TSENS_SENSOR_TIMEOUT)
			usleep(1000);
	}
	assert_int_equal(st, TSENS_SENSOR_TIMEOUT);
	assert_int_equal(t, want_mC);
	if (want_mC == TSENS_NO_TEMP_MC)
		assert_true(age == INT64_MAX);
	else
		assert_true(age >= 200000000); /* at least the timeout old */
}

static void wait_timeout_seen(const struct tsens_reader *r)
{
	wait_timeout_seen_with(r, TSENS_NO_TEMP_MC);
}

/* Unblock every reader still stuck on the FIFO until none is left. */
static void release_orphans(void)
{
	for (int i = 0; i < 10000 && tsens_reader_orphans() != 0; i++) {
		int fd = open(fifo, O_WRONLY | O_NONBLOCK | O_CLOEXEC);

		if (fd >= 0)
			close(fd);
		usleep(1000);
	}
	assert_int_equal(tsens_reader_orphans(), 0);
}

static void a_hung_read_is_a_timeout_fault_and_its_late_value_is_dropped(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	uint64_t counts[TSENS_STATUS_COUNT], good;
	int32_t t = 0;
	int64_t age = 0;

	(void)state;
	make_fifo();
	c.read_timeout_ms = 200;
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	wait_timeout_seen(r); /* while the read is still stuck */
	feed(r, GOOD(31000)); /* it returns, late, with a good value */
	tsens_reader_counts(r, counts, &good);
	assert_int_equal(counts[TSENS_TIMEOUT], 1);
	assert_int_equal(good, 0);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_SENSOR_TIMEOUT); /* latched */
	assert_int_equal(t, TSENS_NO_TEMP_MC);
	assert_true(age == INT64_MAX);
	assert_string_equal(tsens_status_name(TSENS_SENSOR_TIMEOUT), "sensor fault: read timeout");
	tsens_reader_stop(r);
	release_orphans();
}

static void stop_returns_while_a_read_hangs_and_the_thread_frees_its_own_share(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	int32_t t;
	int64_t age;
	int timeouts = 0;

	(void)state;
	make_fifo();
	c.read_timeout_ms = 200;
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	wait_timeout_seen(r);
	/* The timeout is seen by the RT side itself, allocation-free too. */
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 10000; i++)
		timeouts += tsens_latest(r, &t, &age) == TSENS_SENSOR_TIMEOUT;
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(timeouts, 10000);
	/* Before the fix this joined the thread, which never returns. */
	tsens_reader_stop(r);
	assert_int_equal(tsens_reader_orphans(), 1);
	/* The read returns after the handle is gone; the thread must touch
	 * only its own share, then free it (ASan checks both). */
	release_orphans();
}

static void a_sensor_that_hangs_after_good_readings_keeps_its_last_value_ageing(void **state)
{
	struct tsens_config c = w1();
	struct tsens_reader *r;
	char tmp[300];
	int32_t t = 0;
	int64_t age = 0;

	(void)state;
	c.read_timeout_ms = 200;
	put(W1, GOOD(31000));
	assert_int_equal(tsens_reader_start(&r, &c, 10, NULL, 0), 0);
	for (int i = 0; i < 10000 && tsens_latest(r, &t, &age) != TSENS_OK; i++)
		usleep(1000);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_OK);
	/* Now the bus hangs: the next read blocks on a FIFO. */
	snprintf(fifo, sizeof(fifo), "%s/%s", root, W1);
	snprintf(tmp, sizeof(tmp), "%s.fifo", fifo);
	assert_int_equal(mkfifo(tmp, 0600), 0);
	assert_int_equal(rename(tmp, fifo), 0);
	wait_timeout_seen_with(r, 31000);
	tsens_reader_stop(r);
	release_orphans();
}

static void reader_start_refuses_a_bad_configuration_with_a_reason(void **state)
{
	struct tsens_config c = w1(), bad;
	struct tsens_reader *r = NULL;
	char err[128], longroot[200];

	(void)state;
	assert_int_equal(tsens_reader_start(NULL, &c, 10, err, sizeof(err)), -EINVAL);
	assert_int_equal(tsens_reader_start(&r, NULL, 10, err, sizeof(err)), -EINVAL);
	assert_int_equal(tsens_reader_start(&r, &c, 0, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "tsens: period 0 ms not in [1, 3600000]");
	bad = c;
	bad.kind = 7;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	bad = c;
	bad.min_mC = bad.max_mC;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	bad = c;
	bad.max_mC = 600000; /* beyond the 20 bits the sample word holds */
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "tsens: range [-55000, 600000] mC not ordered within +-524287 mC");
	bad = c;
	bad.min_mC = INT32_MIN;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	bad = c;
	bad.fault_after = 10001;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	bad = c;
	bad.read_timeout_ms = 600001;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -EINVAL);
	bad = c;
	memset(longroot, 'a', sizeof(longroot) - 1);
	longroot[sizeof(longroot) - 1] = '\0';
	bad.root = longroot;
	assert_int_equal(tsens_reader_start(&r, &bad, 10, err, sizeof(err)), -ENAMETOOLONG);
	assert_null(r); /* never set on failure */
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
	const struct CMUnitTest tests[] = {
		T(ds18b20_w1_slave_forms),
		T(ds18b20_temperature_file),
		T(ntc_on_iio_with_beta_and_steinhart_hart),
		T(reader_publishes_and_a_refusal_leaves_the_value_ageing),
		T(a_reader_without_its_file_never_has_a_value),
		T(latest_never_allocates),
		T(an_all_zero_scratchpad_is_refused_and_a_real_zero_is_not),
		T(an_ntc_scale_of_inf_or_nan_is_malformed),
		T(latest_before_any_good_sample_says_so_with_an_infinite_age),
		T(four_consecutive_refusals_latch_a_fault_and_a_good_reading_resets_the_count),
		T(each_refusal_class_latches_its_own_fault),
		T(a_hung_read_is_a_timeout_fault_and_its_late_value_is_dropped),
		T(stop_returns_while_a_read_hangs_and_the_thread_frees_its_own_share),
		T(a_sensor_that_hangs_after_good_readings_keeps_its_last_value_ageing),
		T(reader_start_refuses_a_bad_configuration_with_a_reason),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

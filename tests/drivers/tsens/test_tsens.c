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
	assert_int_equal(tsens_read(&c, &t), TSENS_OPEN_OR_SHORT);
	put("bus/iio/devices/iio:device0/in_voltage1_raw", "3\n");
	assert_int_equal(tsens_read(&c, &t), TSENS_OPEN_OR_SHORT);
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
	assert_int_equal(tsens_reader_start(&r, &c, 10), 0);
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
	put(W1, LINE1 "72 01 4b 46 7f ff 0e 10 57 t=31000\n");
	assert_int_equal(tsens_reader_start(&r, &c, 10), 0);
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
	int32_t t = 1234;
	int64_t age = 42;

	(void)state;
	c.w1_id = "28-absent";
	assert_int_equal(tsens_reader_start(&r, &c, 10), 0);
	usleep(50000);
	assert_int_equal(tsens_latest(r, &t, &age), TSENS_MISSING);
	assert_int_equal(t, 1234);
	assert_int_equal(age, 42);
	tsens_reader_stop(r);
	c.w1_id = NULL;
	assert_int_equal(tsens_reader_start(&r, &c, 10), -EINVAL);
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
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

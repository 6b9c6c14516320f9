/* SPDX-License-Identifier: MIT */
/*
 * The serial link over a real pseudo-terminal (the emulator's path), port
 * listing and discovery through libserialport, deadlines.
 */
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "dxl.h"

static int64_t now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

struct pty {
	int master;
	char slave[64];
};

static int setup(void **state)
{
	struct pty *p = calloc(1, sizeof(*p));

	p->master = posix_openpt(O_RDWR | O_NOCTTY);
	if (p->master < 0 || grantpt(p->master) || unlockpt(p->master))
		return -1;
	snprintf(p->slave, sizeof(p->slave), "%s", ptsname(p->master));
	*state = p;
	return 0;
}

static int teardown(void **state)
{
	struct pty *p = *state;

	close(p->master);
	free(p);
	return 0;
}

static struct dxl_link *open_pty(struct pty *p, uint32_t baud, struct dxl_link_info *info)
{
	struct dxl_link_config cfg = {.path = p->slave, .baud = baud};
	struct dxl_link *l = NULL;
	char err[256];

	assert_int_equal(dxl_link_open(&l, &cfg, info, err, sizeof(err)), 0);
	return l;
}

static void a_pty_opens_through_termios(void **state)
{
	struct pty *p = *state;
	struct dxl_link_info info;
	struct dxl_link *l = open_pty(p, 4500000, &info);

	assert_true(info.pty);
	assert_string_equal(info.path, p->slave);
	assert_int_equal(info.latency_timer_ms, -1);
	assert_string_equal(info.warning, "");
	assert_int_equal(dxl_link_baud(l), 4500000);
	/* 10 bits per byte: 2.22 us at 4.5 Mbps, 10 us at 1 Mbps. */
	assert_int_equal(dxl_link_byte_ns(l), 2223);
	dxl_link_close(l);
	dxl_link_close(NULL);
}

static void bytes_cross_both_ways(void **state)
{
	struct pty *p = *state;
	struct dxl_link *l = open_pty(p, 1000000, NULL);
	uint8_t ping[16], in[64];
	int n = dxl_build_ping(ping, sizeof(ping), 1), got = 0;

	assert_int_equal(dxl_link_write(l, ping, (size_t)n, now_ns() + 100000000), 0);
	while (got < n) {
		ssize_t r = read(p->master, in + got, sizeof(in) - (size_t)got);

		assert_true(r > 0);
		got += (int)r;
	}
	assert_memory_equal(in, ping, (size_t)n);
	assert_int_equal(write(p->master, "\x01\x02\x03", 3), 3);
	got = dxl_link_read(l, in, sizeof(in), now_ns() + 1000000000);
	assert_int_equal(got, 3);
	assert_int_equal(in[2], 3);
	dxl_link_close(l);
}

static void a_read_gives_up_at_its_deadline(void **state)
{
	struct pty *p = *state;
	struct dxl_link *l = open_pty(p, 1000000, NULL);
	uint8_t in[8];
	int64_t t0 = now_ns(), dt;

	assert_int_equal(dxl_link_read(l, in, sizeof(in), t0 + 20000000), -ETIMEDOUT);
	dt = now_ns() - t0;
	assert_true(dt >= 20000000);
	assert_true(dt < 20000000 + 2000000000ll); /* bounded, with room for a loaded CI */
	/* A deadline already past returns at once. */
	assert_int_equal(dxl_link_read(l, in, sizeof(in), t0), -ETIMEDOUT);
	dxl_link_close(l);
}

static void late_bytes_are_discarded_before_the_next_transaction(void **state)
{
	struct pty *p = *state;
	struct dxl_link *l = open_pty(p, 1000000, NULL);
	uint8_t in[8];

	assert_int_equal(write(p->master, "late", 4), 4);
	usleep(10000); /* let the pty deliver them */
	assert_int_equal(dxl_link_discard_input(l), 0);
	assert_int_equal(dxl_link_read(l, in, sizeof(in), now_ns() + 20000000), -ETIMEDOUT);
	dxl_link_close(l);
}

static void bad_rates_and_paths_are_refused_with_a_reason(void **state)
{
	struct pty *p = *state;
	struct dxl_link_config cfg = {.path = p->slave, .baud = 250000};
	struct dxl_link *l = NULL;
	char err[256];

	assert_int_equal(dxl_link_open(&l, &cfg, NULL, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "250000"));
	cfg.baud = 57600;
	cfg.path = "/dev/no-such-port";
	assert_int_equal(dxl_link_open(&l, &cfg, NULL, err, sizeof(err)), -ENOENT);
	cfg.path = "/dev/null"; /* not a serial port libserialport knows */
	assert_true(dxl_link_open(&l, &cfg, NULL, err, sizeof(err)) < 0);
	assert_null(l);
}

static void listing_ports_works_without_any(void **state)
{
	struct dxl_port_desc ports[16];
	int n;

	(void)state;
	n = dxl_link_list(ports, 16);
	assert_true(n >= 0);
	for (int i = 0; i < n; i++)
		assert_true(strlen(ports[i].name) > 0);
}

static void the_u2d2_is_looked_for_by_its_usb_id(void **state)
{
	struct dxl_port_desc ports[16];
	struct dxl_link_config cfg = {.path = NULL, .baud = 1000000, .serial = "FT1234"};
	struct dxl_link *l = NULL;
	char err[256];
	int n = dxl_link_list(ports, 16);

	(void)state;
	for (int i = 0; i < n; i++)
		if (ports[i].vid == DXL_U2D2_VID && ports[i].pid == DXL_U2D2_PID) {
			skip(); /* a real U2D2 is plugged in */
			return;
		}
	assert_int_equal(dxl_link_open(&l, &cfg, NULL, err, sizeof(err)), -ENODEV);
	assert_non_null(strstr(err, "0403:6014"));
	assert_non_null(strstr(err, "FT1234"));
}

/* What rtapp locks before it opens anything: the path as configured, or
 * the adapter looked up by USB id; nothing is opened either way. */
static void find_gives_the_configured_path_or_the_adapter_by_usb_id(void **state)
{
	struct dxl_link_config by_path = {.path = "/dev/aalr-no-such-port", .baud = 1000000};
	struct dxl_link_config by_usb = {.vid = 0x1d50, .pid = 0x6018, .serial = "AALRNONE",
					 .baud = 1000000};
	char path[64] = "x", err[256];

	(void)state;
	assert_int_equal(dxl_link_find(&by_path, path, sizeof(path), err, sizeof(err)), 0);
	assert_string_equal(path, "/dev/aalr-no-such-port");
	assert_string_equal(err, "");
	assert_int_equal(dxl_link_find(&by_path, path, 8, err, sizeof(err)), -ENAMETOOLONG);
	assert_int_equal(dxl_link_find(&by_usb, path, sizeof(path), err, sizeof(err)), -ENODEV);
	assert_non_null(strstr(err, "no USB serial adapter 1d50:6018 with serial AALRNONE"));
	assert_int_equal(dxl_link_find(NULL, path, sizeof(path), err, sizeof(err)), -EINVAL);
	assert_int_equal(dxl_link_find(&by_path, NULL, sizeof(path), err, sizeof(err)), -EINVAL);
	assert_int_equal(dxl_link_find(&by_path, path, 0, err, sizeof(err)), -EINVAL);
}

#define T(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
	const struct CMUnitTest tests[] = {
		T(a_pty_opens_through_termios),
		T(bytes_cross_both_ways),
		T(a_read_gives_up_at_its_deadline),
		T(late_bytes_are_discarded_before_the_next_transaction),
		T(bad_rates_and_paths_are_refused_with_a_reason),
		cmocka_unit_test(listing_ports_works_without_any),
		cmocka_unit_test(the_u2d2_is_looked_for_by_its_usb_id),
		cmocka_unit_test(find_gives_the_configured_path_or_the_adapter_by_usb_id),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

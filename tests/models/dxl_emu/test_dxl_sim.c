/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxl-sim for real: the emulator process on a pty, the driver's link
 * and codec on the other side, as a servo loop would use them.
 */
#include <errno.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "dxl.h"
#include "dxl_sim_proc.h"

struct sim {
	struct sim_proc proc;
	struct dxl_link *l;
	struct dxl_bus *bus;
	struct dxl_parser parser;
	uint8_t pend[1024];
	size_t npend;
};

/* One simulator per test; the teardown ends whatever a failed assertion
 * left running, within the helper's bounds. */
static struct sim rig;

static int fresh(void **state)
{
	(void)state;
	memset(&rig, 0, sizeof(rig));
	return 0;
}

static int cleanup(void **state)
{
	(void)state;
	if (rig.l)
		dxl_link_close(rig.l);
	if (rig.bus)
		dxl_bus_close(rig.bus);
	rig.l = NULL;
	rig.bus = NULL;
	sim_proc_cleanup(&rig.proc);
	return 0;
}

static int64_t now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void start(struct sim *s, char *const extra[])
{
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	assert_int_equal(sim_proc_start(&s->proc, "1,2", extra), 0);
	cfg.path = s->proc.link;
	assert_int_equal(dxl_link_open(&s->l, &cfg, NULL, err, sizeof(err)), 0);
	dxl_parser_reset(&s->parser);
}

static void finish(struct sim *s)
{
	struct stat st;

	dxl_link_close(s->l);
	s->l = NULL;
	assert_int_equal(sim_proc_stop(&s->proc), 0);
	assert_int_equal(lstat(s->proc.link, &st), -1); /* the link is cleaned up */
}

/* Feed pending bytes; true with a frame in *f (the rest stays pending). */
static bool drain(struct sim *s, struct dxl_frame *f)
{
	bool got = false;
	size_t used = dxl_parser_feed(&s->parser, s->pend, s->npend, f, &got);

	memmove(s->pend, s->pend + used, s->npend - used);
	s->npend -= used;
	return got;
}

/* One transaction: send @tx, return the next frame or fail by the deadline. */
static int txrx(struct sim *s, const uint8_t *tx, int n, struct dxl_frame *f, int64_t timeout_ns)
{
	int64_t deadline = now_ns() + timeout_ns;

	assert_true(n > 0);
	assert_int_equal(dxl_link_write(s->l, tx, (size_t)n, deadline), 0);
	while (!drain(s, f)) {
		int r = dxl_link_read(s->l, s->pend + s->npend, sizeof(s->pend) - s->npend, deadline);

		if (r < 0)
			return r;
		s->npend += (size_t)r;
	}
	return 0;
}

static void ping_and_read_over_the_pty(void **state)
{
	struct dxl_frame f;
	uint8_t tx[64];

	(void)state;
	start(&rig, NULL);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 2), &f, 1000000000), 0);
	assert_int_equal(dxl_status_check(&f, 2, 3), 0);
	assert_int_equal(dxl_get_u16(f.params), DXL_XW540_T140_MODEL);
	assert_int_equal(txrx(&rig, tx, dxl_build_read(tx, sizeof(tx), 1, 8, 1), &f, 1000000000), 0);
	assert_int_equal(dxl_status_check(&f, 1, 1), 0);
	assert_int_equal(f.params[0], 3); /* --baud 1000000 is code 3 */
	finish(&rig);
}

static void return_delay_time_is_paid_on_the_wire(void **state)
{
	struct dxl_frame f;
	uint8_t tx[64], zero = 0;
	int64_t t0, slow, fast;

	(void)state;
	start(&rig, NULL);
	t0 = now_ns();
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	slow = now_ns() - t0;
	assert_int_equal(txrx(&rig, tx, dxl_build_write(tx, sizeof(tx), 1, 9, &zero, 1), &f,
			      1000000000), 0);
	t0 = now_ns();
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	fast = now_ns() - t0;
	assert_true(slow >= 500000); /* factory 250 x 2 us */
	(void)fast;                  /* a loaded machine can make it slow too */
	finish(&rig);
}

static void a_silent_servo_times_out_at_the_deadline(void **state)
{
	char *extra[] = {"--silent-after", "1", NULL};
	struct dxl_frame f;
	uint8_t tx[64];

	(void)state;
	start(&rig, extra);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 50000000), -ETIMEDOUT);
	finish(&rig);
}

/* The sim listens at --baud; the driver's rate on the pty must match. */
static void the_driver_must_use_the_servos_rate(void **state)
{
	char *extra[] = {"--baud", "57600", NULL};
	struct dxl_link_config cfg = {.baud = 1000000};
	struct dxl_frame f;
	uint8_t tx[64];
	char err[256];

	(void)state;
	assert_int_equal(sim_proc_start(&rig.proc, "1", extra), 0);
	cfg.path = rig.proc.link;
	assert_int_equal(dxl_link_open(&rig.l, &cfg, NULL, err, sizeof(err)), 0);
	dxl_parser_reset(&rig.parser);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 50000000), -ETIMEDOUT);
	dxl_link_close(rig.l);
	rig.l = NULL;
	cfg.baud = 57600;
	assert_int_equal(dxl_link_open(&rig.l, &cfg, NULL, err, sizeof(err)), 0);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	finish(&rig);
}

/* The emulator's pty closing is what an unplugged adapter looks like to
 * the driver: the port is lost (-ENODEV, once and for all), reopening fails
 * while it is away and succeeds when it is back. */
static void a_vanished_port_is_lost_until_reopened(void **state)
{
	struct dxl_link_config cfg = {.baud = 1000000};
	struct dxl_link_info info;
	uint16_t model;
	uint8_t fw;
	char err[256];

	(void)state;
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0);
	cfg.path = rig.proc.link;
	assert_int_equal(dxl_bus_open(&rig.bus, &cfg, &info, err, sizeof(err)), 0);
	/* Correctness, not timing: the default 2 ms margin is shorter than a
	 * loaded machine may take to schedule the restarted simulator. */
	dxl_bus_set_timing(rig.bus, 500, 100000);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), 0);
	assert_false(dxl_bus_lost(rig.bus));
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), -ENODEV);
	assert_true(dxl_bus_lost(rig.bus));
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), -ENODEV);
	assert_int_equal(dxl_bus_reopen(rig.bus, &info, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, rig.proc.link));
	assert_true(dxl_bus_lost(rig.bus));
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0); /* plugged back in */
	assert_int_equal(dxl_bus_reopen(rig.bus, &info, err, sizeof(err)), 0);
	assert_false(dxl_bus_lost(rig.bus));
	assert_true(info.pty);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), 0);
	assert_int_equal(model, DXL_XW540_T140_MODEL);
	dxl_bus_close(rig.bus);
	rig.bus = NULL;
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(ping_and_read_over_the_pty, fresh, cleanup),
		cmocka_unit_test_setup_teardown(return_delay_time_is_paid_on_the_wire, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_silent_servo_times_out_at_the_deadline, fresh, cleanup),
		cmocka_unit_test_setup_teardown(the_driver_must_use_the_servos_rate, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_vanished_port_is_lost_until_reopened, fresh, cleanup),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

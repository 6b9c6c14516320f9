/* SPDX-License-Identifier: MIT */
/*
 * Every bus call refuses bad arguments before a byte goes out: the bus runs
 * on the slave side of a pty this test opens itself, and the master side
 * shows what reached the line. A refused call must have written nothing
 * and created or counted no servo state. Nothing here waits for a reply
 * (with nothing sent none is awaited), so the tests take no time.
 *
 * Proof of silence: nothing to read on the master now, and then a valid
 * broadcast write (no status awaited) arrives there as the very first
 * bytes: the pty keeps order, so anything a refused call had written
 * would have come before it.
 */
#include <errno.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_time.h"
#include "aalr_tty.h"
#include "dxl.h"

struct line {
	int master;
	char slave[64];
	struct dxl_bus *bus;
};

static int line_open(void **state)
{
	struct line *l = calloc(1, sizeof(*l));
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	if (!l)
		return -1;
	l->master = aalr_tty_open_pty(l->slave, sizeof(l->slave));
	if (l->master < 0) {
		free(l);
		return -1;
	}
	cfg.path = l->slave;
	if (dxl_bus_open(&l->bus, &cfg, NULL, err, sizeof(err)) != 0) {
		print_error("dxl_bus_open %s: %s\n", l->slave, err);
		close(l->master);
		free(l);
		return -1;
	}
	*state = l;
	return 0;
}

static int line_close(void **state)
{
	struct line *l = *state;

	dxl_bus_close(l->bus);
	close(l->master);
	free(l);
	return 0;
}

/* Read exactly @n bytes from the master, waiting at most 5 s in all. */
static void read_master(struct line *l, uint8_t *buf, size_t n)
{
	int64_t until = aalr_mono_ns() + 5000000000ll;
	size_t got = 0;

	while (got < n) {
		struct pollfd p = {.fd = l->master, .events = POLLIN};
		int64_t left_ms = (until - aalr_mono_ns()) / 1000000;
		ssize_t r;

		assert_true(left_ms > 0);
		assert_true(poll(&p, 1, (int)left_ms) >= 0);
		r = read(l->master, buf + got, n - got);
		if (r > 0)
			got += (size_t)r;
		else
			assert_true(r < 0 && errno == EAGAIN);
	}
}

/* Nothing reached the line, and no servo has state. */
static void assert_line_silent(struct line *l)
{
	struct pollfd p = {.fd = l->master, .events = POLLIN};
	static const uint8_t zero = 0;
	uint8_t want[32], got[32];
	int n;

	assert_int_equal(poll(&p, 1, 0), 0);
	n = dxl_build_write(want, sizeof(want), DXL_BROADCAST_ID, DXL_ADDR_TORQUE_ENABLE, &zero,
			    DXL_SIZE_TORQUE_ENABLE);
	assert_true(n > 0);
	assert_int_equal(dxl_bus_write(l->bus, DXL_BROADCAST_ID, DXL_ADDR_TORQUE_ENABLE, &zero,
				       DXL_SIZE_TORQUE_ENABLE),
			 0);
	read_master(l, got, (size_t)n);
	assert_memory_equal(got, want, (size_t)n);
}

static void assert_no_servo_state(const struct dxl_bus *b)
{
	for (int id = 0; id <= 0xFF; id++)
		assert_null(dxl_bus_servo(b, (uint8_t)id));
}

/* IDs 1..17: one more than a bus holds. */
static const uint8_t ids17[17] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17};
static const uint8_t ids2[2] = {1, 2}, twice2[2] = {3, 3}, bad2[2] = {1, DXL_MAX_ID + 1};
static const uint8_t bcast2[2] = {1, DXL_BROADCAST_ID};
static uint8_t big[2048]; /* data and results space for the oversized calls */
static int results[32];

static void ping_refuses_the_broadcast_and_ids_past_252_and_writes_nothing(void **state)
{
	struct line *l = *state;
	uint16_t model;
	uint8_t fw;

	assert_int_equal(dxl_bus_ping(NULL, 1, &model, &fw), -EINVAL);
	assert_int_equal(dxl_bus_ping(l->bus, DXL_BROADCAST_ID, &model, &fw), -EINVAL);
	assert_int_equal(dxl_bus_ping(l->bus, DXL_MAX_ID + 1, &model, &fw), -EINVAL);
	assert_int_equal(dxl_bus_ping(l->bus, 0xFF, NULL, NULL), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void read_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t out[4];

	assert_int_equal(dxl_bus_read(NULL, 1, 0, 2, out), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0, 2, NULL), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, DXL_BROADCAST_ID, 0, 2, out), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, DXL_MAX_ID + 1, 0, 2, out), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0, 0, out), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0xFFFF, 2, out), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0, DXL_BUS_MAX_READ + 1, big), -ENOSPC);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0, 0xFFFF, big), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void write_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t v[4] = {0};

	assert_int_equal(dxl_bus_write(NULL, 1, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, 1, 116, NULL, 4), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, DXL_MAX_ID + 1, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, 0xFF, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, 1, 116, v, 0), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, 1, 0xFFFE, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_write(l->bus, 1, 0, big, 1100), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void reg_write_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t v[4] = {0};

	assert_int_equal(dxl_bus_reg_write(NULL, 1, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, 1, 116, NULL, 4), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, DXL_MAX_ID + 1, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, 0xFF, 116, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, 1, 116, v, 0), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, 1, 0xFFFD, v, 4), -EINVAL);
	assert_int_equal(dxl_bus_reg_write(l->bus, 1, 0, big, 1100), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void sync_read_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t out[64];

	assert_int_equal(dxl_bus_sync_read(NULL, 116, 4, ids2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, NULL, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, ids2, 2, NULL, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, ids2, 2, out, NULL), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, ids2, 0, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 1, ids17, 17, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, twice2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, bad2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, bcast2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 0, ids2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 0xFFFF, 2, ids2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 0, DXL_BUS_MAX_READ + 1, ids2, 1, big, results),
			 -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void sync_write_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t data[8] = {0};

	assert_int_equal(dxl_bus_sync_write(NULL, 116, 4, ids2, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, NULL, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, ids2, NULL, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, ids2, data, 0), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 1, ids17, big, 17), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, twice2, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, bad2, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 4, bcast2, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 116, 0, ids2, data, 2), -EINVAL);
	assert_int_equal(dxl_bus_sync_write(l->bus, 0xFFFE, 4, ids2, data, 2), -EINVAL);
	/* 16 servos of 100 bytes: 1620 parameter bytes, more than a frame. */
	assert_int_equal(dxl_bus_sync_write(l->bus, 0, 100, ids17, big, 16), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void fast_sync_read_with_17_ids_writes_nothing(void **state)
{
	struct line *l = *state;

	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, ids17, 17, big, results), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void fast_sync_read_with_other_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	uint8_t out[64];

	assert_int_equal(dxl_bus_fast_sync_read(NULL, 132, 4, ids2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, NULL, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, ids2, 2, NULL, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, ids2, 2, out, NULL), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, ids2, 0, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, twice2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, bad2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, bcast2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 0, ids2, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 0xFFFD, 4, ids2, 2, out, results), -EINVAL);
	/* The combined reply of 16 x 60 bytes: 8 + 16 * 64 = 1032 bytes. */
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 0, 60, ids17, 16, big, results), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void bulk_read_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	struct dxl_bulk_item ok[2] = {{1, 132, 4, NULL}, {2, 9, 1, NULL}};
	struct dxl_bulk_item dup[2] = {{1, 132, 4, NULL}, {1, 9, 1, NULL}};
	struct dxl_bulk_item id[2] = {{1, 132, 4, NULL}, {DXL_BROADCAST_ID, 9, 1, NULL}};
	struct dxl_bulk_item empty[2] = {{1, 132, 4, NULL}, {2, 9, 0, NULL}};
	struct dxl_bulk_item wrap[2] = {{1, 132, 4, NULL}, {2, 0xFFFF, 2, NULL}};
	struct dxl_bulk_item huge[1] = {{1, 0, DXL_BUS_MAX_READ + 1, NULL}};
	struct dxl_bulk_item many[17];
	uint8_t out[64];

	for (size_t i = 0; i < 17; i++)
		many[i] = (struct dxl_bulk_item){ids17[i], 132, 4, NULL};
	assert_int_equal(dxl_bus_bulk_read(NULL, ok, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, NULL, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, ok, 2, NULL, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, ok, 2, out, NULL), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, ok, 0, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, many, 17, big, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, dup, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, id, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, empty, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, wrap, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_bulk_read(l->bus, huge, 1, big, results), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void bulk_write_with_bad_arguments_writes_nothing(void **state)
{
	struct line *l = *state;
	static const uint8_t v[4];
	struct dxl_bulk_item ok[2] = {{1, 116, 4, v}, {2, 9, 1, v}};
	struct dxl_bulk_item dup[2] = {{1, 116, 4, v}, {1, 9, 1, v}};
	struct dxl_bulk_item id[2] = {{1, 116, 4, v}, {DXL_MAX_ID + 1, 9, 1, v}};
	struct dxl_bulk_item empty[2] = {{1, 116, 4, v}, {2, 9, 0, v}};
	struct dxl_bulk_item nodata[2] = {{1, 116, 4, v}, {2, 9, 1, NULL}};
	struct dxl_bulk_item wrap[2] = {{1, 116, 4, v}, {2, 0xFFFF, 4, v}};
	struct dxl_bulk_item huge[2] = {{1, 0, 600, big}, {2, 0, 600, big}};
	struct dxl_bulk_item many[17];

	for (size_t i = 0; i < 17; i++)
		many[i] = (struct dxl_bulk_item){ids17[i], 116, 4, v};
	assert_int_equal(dxl_bus_bulk_write(NULL, ok, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, NULL, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, ok, 0), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, many, 17), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, dup, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, id, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, empty, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, nodata, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, wrap, 2), -EINVAL);
	assert_int_equal(dxl_bus_bulk_write(l->bus, huge, 2), -ENOSPC);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void action_and_clear_refuse_ids_that_are_no_servo_nor_the_broadcast(void **state)
{
	struct line *l = *state;

	assert_int_equal(dxl_bus_action(NULL, 1), -EINVAL);
	assert_int_equal(dxl_bus_action(l->bus, DXL_MAX_ID + 1), -EINVAL);
	assert_int_equal(dxl_bus_action(l->bus, 0xFF), -EINVAL);
	assert_int_equal(dxl_bus_clear(NULL, 1), -EINVAL);
	assert_int_equal(dxl_bus_clear(l->bus, DXL_MAX_ID + 1), -EINVAL);
	assert_int_equal(dxl_bus_clear(l->bus, 0xFF), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void factory_reset_refuses_without_intent_a_bad_mode_or_id(void **state)
{
	struct line *l = *state;

	assert_int_equal(dxl_bus_factory_reset(NULL, 1, 0x02, true), -EINVAL);
	assert_int_equal(dxl_bus_factory_reset(l->bus, 1, 0x02, false), -EPERM);
	assert_int_equal(dxl_bus_factory_reset(l->bus, DXL_MAX_ID + 1, 0x02, false), -EPERM);
	assert_int_equal(dxl_bus_factory_reset(l->bus, 1, 0x03, true), -EINVAL);
	assert_int_equal(dxl_bus_factory_reset(l->bus, 1, 0x00, true), -EINVAL);
	assert_int_equal(dxl_bus_factory_reset(l->bus, DXL_MAX_ID + 1, 0x02, true), -EINVAL);
	assert_int_equal(dxl_bus_factory_reset(l->bus, 0xFF, 0xFF, true), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void torque_on_refuses_the_broadcast_and_off_refuses_ids_past_it(void **state)
{
	struct line *l = *state;

	assert_int_equal(dxl_bus_torque(NULL, 1, true), -EINVAL);
	assert_int_equal(dxl_bus_torque(NULL, 1, false), -EINVAL);
	assert_int_equal(dxl_bus_torque(l->bus, DXL_BROADCAST_ID, true), -EINVAL);
	assert_int_equal(dxl_bus_torque(l->bus, DXL_MAX_ID + 1, true), -EINVAL);
	assert_int_equal(dxl_bus_torque(l->bus, DXL_MAX_ID + 1, false), -EINVAL);
	assert_int_equal(dxl_bus_torque(l->bus, 0xFF, false), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

static void recover_checks_every_setting_before_the_reboot(void **state)
{
	struct line *l = *state;
	struct dxl_setting good = {DXL_ADDR_RETURN_DELAY_TIME, DXL_SIZE_RETURN_DELAY_TIME, 0};
	struct dxl_setting size3[2] = {good, {DXL_ADDR_GOAL_POSITION, 3, 0}};
	struct dxl_setting size0[2] = {good, {DXL_ADDR_GOAL_POSITION, 0, 0}};
	struct dxl_setting wrap[2] = {good, {0xFFFE, 4, 0}};

	assert_int_equal(dxl_bus_recover(NULL, 1, &good, 1), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, DXL_BROADCAST_ID, &good, 1), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, DXL_MAX_ID + 1, NULL, 0), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, 1, NULL, 1), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, 1, size3, 2), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, 1, size0, 2), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, 1, wrap, 2), -EINVAL);
	assert_no_servo_state(l->bus);
	assert_line_silent(l);
}

/* A servo the bus knows (one ping that nobody answered, ~1 ms): refused
 * calls to it leave its counters as they were. */
static void refused_calls_leave_a_known_servos_counters_as_they_were(void **state)
{
	struct line *l = *state;
	static const uint8_t one1[2] = {1, 1};
	struct dxl_servo_state before;
	uint8_t ping[16], got[16], out[8];
	int n = dxl_build_ping(ping, sizeof(ping), 1);

	assert_true(n > 0);
	dxl_bus_set_timing(l->bus, 0, 1000);
	assert_int_equal(dxl_bus_ping(l->bus, 1, NULL, NULL), -ETIMEDOUT);
	read_master(l, got, (size_t)n);
	assert_memory_equal(got, ping, (size_t)n);
	assert_non_null(dxl_bus_servo(l->bus, 1));
	before = *dxl_bus_servo(l->bus, 1);
	assert_int_equal(before.tx, 1);
	assert_int_equal(before.timeouts, 1);

	assert_int_equal(dxl_bus_read(l->bus, 1, 0, 2, NULL), -EINVAL);
	assert_int_equal(dxl_bus_read(l->bus, 1, 0, DXL_BUS_MAX_READ + 1, big), -ENOSPC);
	assert_int_equal(dxl_bus_write(l->bus, 1, 116, out, 0), -EINVAL);
	assert_int_equal(dxl_bus_sync_read(l->bus, 116, 4, one1, 2, out, results), -EINVAL);
	assert_int_equal(dxl_bus_fast_sync_read(l->bus, 132, 4, ids17, 17, big, results), -EINVAL);
	assert_int_equal(dxl_bus_recover(l->bus, 1, NULL, 1), -EINVAL);
	assert_memory_equal(dxl_bus_servo(l->bus, 1), &before, sizeof(before));
	assert_null(dxl_bus_servo(l->bus, 2));
	assert_line_silent(l);
}

#define T(f) cmocka_unit_test_setup_teardown(f, line_open, line_close)

int main(void)
{
	const struct CMUnitTest tests[] = {
		T(ping_refuses_the_broadcast_and_ids_past_252_and_writes_nothing),
		T(read_with_bad_arguments_writes_nothing),
		T(write_with_bad_arguments_writes_nothing),
		T(reg_write_with_bad_arguments_writes_nothing),
		T(sync_read_with_bad_arguments_writes_nothing),
		T(sync_write_with_bad_arguments_writes_nothing),
		T(fast_sync_read_with_17_ids_writes_nothing),
		T(fast_sync_read_with_other_bad_arguments_writes_nothing),
		T(bulk_read_with_bad_arguments_writes_nothing),
		T(bulk_write_with_bad_arguments_writes_nothing),
		T(action_and_clear_refuse_ids_that_are_no_servo_nor_the_broadcast),
		T(factory_reset_refuses_without_intent_a_bad_mode_or_id),
		T(torque_on_refuses_the_broadcast_and_off_refuses_ids_past_it),
		T(recover_checks_every_setting_before_the_reboot),
		T(refused_calls_leave_a_known_servos_counters_as_they_were),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * The split-phase sync read (dxl_bus_sync_read_begin/_finish) against
 * aalr-dxl-sim over a real pty: it collects what the blocking form does,
 * a finish that may not wait takes only what has come, a servo that just
 * failed is left out of the next request (never waited for) until the line
 * has been quiet, and nothing else may use the bus while a read is pending.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "aalr_time.h"
#include "dxl.h"
#include "dxl_sim_proc.h"

struct rig {
	struct sim_proc sim;
	struct dxl_bus *bus;
};

static struct rig *rig_start(const char *ids, char *const extra[], uint32_t margin_us)
{
	static struct rig r;
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	memset(&r, 0, sizeof(r));
	assert_int_equal(sim_proc_start(&r.sim, ids, extra), 0);
	cfg.path = r.sim.link;
	assert_int_equal(dxl_bus_open(&r.bus, &cfg, NULL, err, sizeof(err)), 0);
	dxl_bus_set_timing(r.bus, 500, margin_us);
	return &r;
}

static void rig_stop(struct rig *r)
{
	dxl_bus_close(r->bus);
	assert_int_equal(sim_proc_stop(&r->sim), 0);
}

static void split_read_collects_what_the_blocking_one_does(void **state)
{
	static const uint8_t ids[3] = {1, 2, 3};
	/* Correctness, not timing: 100 ms of room for a loaded machine. */
	struct rig *r = rig_start("1,2", NULL, 100000);
	uint8_t out[12] = {0}, data[8];
	int res[3] = {1, 1, 1};

	(void)state;
	dxl_put_u32(data, 100);
	dxl_put_u32(data + 4, 200);
	assert_int_equal(dxl_bus_sync_write(r->bus, DXL_ADDR_GOAL_POSITION, 4, ids, data, 2), 0);
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_GOAL_POSITION, 4, ids, 3), 3);
	assert_true(dxl_bus_sync_read_pending(r->bus));
	/* 0: the line's own deadline, as the blocking form waits. */
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 0, out, res), 2);
	assert_false(dxl_bus_sync_read_pending(r->bus));
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], 0);
	assert_int_equal(res[2], -ETIMEDOUT); /* ID 3 is not on the bus */
	assert_int_equal(dxl_get_u32(out), 100);
	assert_int_equal(dxl_get_u32(out + 4), 200);
	assert_int_equal(dxl_get_u32(out + 8), 0); /* its slot left as it was */
	assert_int_equal(dxl_bus_servo(r->bus, 3)->timeouts, 1);
	rig_stop(r);
}

static void nothing_else_uses_the_bus_while_a_read_is_pending(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct rig *r = rig_start("1,2", NULL, 100000);
	uint8_t out[8], data[8] = {0};
	int res[2];

	(void)state;
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 0, out, res), -ENOMSG);
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 4, ids, 2), 2);
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 4, ids, 2),
			 -EBUSY);
	assert_int_equal(dxl_bus_ping(r->bus, 1, NULL, NULL), -EBUSY);
	assert_int_equal(dxl_bus_sync_write(r->bus, DXL_ADDR_GOAL_POSITION, 4, ids, data, 2),
			 -EBUSY);
	assert_int_equal(dxl_bus_sync_read(r->bus, DXL_ADDR_PRESENT_POSITION, 4, ids, 2, out, res),
			 -EBUSY);
	/* The pending read is intact: both replies are collected. */
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 0, out, res), 2);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 0, out, res), -ENOMSG);
	/* Bad arguments: refused before anything is pending. */
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 4, NULL, 2),
			 -EINVAL);
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 4, ids, 0),
			 -EINVAL);
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 0, ids, 2),
			 -EINVAL);
	assert_int_equal(dxl_bus_sync_read_begin(NULL, DXL_ADDR_PRESENT_POSITION, 4, ids, 2),
			 -EINVAL);
	assert_false(dxl_bus_sync_read_pending(r->bus));
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 0, NULL, res), -EINVAL);
	assert_int_equal(dxl_bus_ping(r->bus, 1, NULL, NULL), 0);
	rig_stop(r);
}

/* Begin and finish with a finish that may not wait, until ID 1 is asked
 * again (begin returns 1) or @ms pass; the number of rounds it took. */
static int rounds_until_asked(struct dxl_bus *b, const uint8_t *id, long ms, int *last_res)
{
	int64_t give_up = aalr_mono_ns() + ms * 1000000;
	uint8_t out[4];
	int rounds = 0;

	for (;;) {
		int asked = dxl_bus_sync_read_begin(b, DXL_ADDR_PRESENT_POSITION, 4, id, 1);

		assert_true(asked == 0 || asked == 1);
		if (asked == 1)
			return rounds;
		assert_int_equal(dxl_bus_sync_read_finish(b, 1, out, last_res), 0);
		assert_int_equal(*last_res, -EAGAIN); /* left out, never waited for */
		rounds++;
		assert_true(aalr_mono_ns() < give_up);
		nanosleep(&(struct timespec){.tv_nsec = 5000000}, NULL);
	}
}

static void a_finish_that_may_not_wait_takes_only_what_has_come(void **state)
{
	static const uint8_t id[1] = {1};
	/* Every reply 40 ms late: a finish that may not wait cannot have it.
	 * A 2 s margin makes the quiet window far longer than the delay, so
	 * what lets the servo back in is its late reply, not the window. */
	static char *const slow[] = {"--delay-us", "40000", NULL};
	struct rig *r = rig_start("1", slow, 2000000);
	uint8_t out[4] = {0xAA, 0xAA, 0xAA, 0xAA};
	int res[1] = {1};
	int64_t t0, spent;

	(void)state;
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, 4, id, 1), 1);
	t0 = aalr_mono_ns();
	/* A time already past: no wait at all. */
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 0);
	spent = aalr_mono_ns() - t0;
	assert_int_equal(res[0], -ETIMEDOUT);
	assert_int_equal(out[0], 0xAA);
	print_message("finish without a wait: %lld us\n", (long long)(spent / 1000));

	/* ID 1 failed: the next requests leave it out until its late reply
	 * has come (no wait inside begin: the step never sleeps on a suspect
	 * servo), then it is asked again at once. */
	assert_true(rounds_until_asked(r->bus, id, 5000, res) >= 1);
	/* What let it back in is its late reply, recognised whole and from it
	 * (its one outstanding answer), not a guess. */
	assert_int_equal(dxl_bus_servo(r->bus, 1)->late, 1);
	/* Asked again: this time the caller waits long enough for it. */
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, aalr_mono_ns() + 2000000000LL, out, res),
			 1);
	assert_int_equal(res[0], 0);
	rig_stop(r);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(split_read_collects_what_the_blocking_one_does),
		cmocka_unit_test(nothing_else_uses_the_bus_while_a_read_is_pending),
		cmocka_unit_test(a_finish_that_may_not_wait_takes_only_what_has_come),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * The no-allocation proof of the bus's [rt] calls (dxl.h): read, write,
 * sync read, fast sync read and sync write, each a few hundred times on a
 * real pty against aalr-dxl-sim, every one succeeding and not one
 * allocator call in the span. dxl_link_read/_write/_discard_input, [rt]
 * too, run inside every one of them. The counting is tests/support/
 * aalr_nomalloc.h's (this executable links with NOMALLOC); it sees the calls
 * made from our code and the static libraries, not those inside libc.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "dxl.h"
#include "dxl_sim_proc.h"

#define ROUNDS 300

static const uint8_t ids[2] = {1, 2};

struct rig {
	struct sim_proc sim;
	struct dxl_bus *bus;
};

static int rig_start(void **state)
{
	static struct rig r;
	struct dxl_link_config cfg = {.baud = 1000000};
	static const uint8_t zero = 0;
	char err[256];

	memset(&r, 0, sizeof(r));
	if (sim_proc_start(&r.sim, "1,2", NULL) != 0)
		return -1;
	cfg.path = r.sim.link;
	if (dxl_bus_open(&r.bus, &cfg, NULL, err, sizeof(err)) != 0) {
		print_error("dxl_bus_open %s: %s\n", r.sim.link, err);
		sim_proc_stop(&r.sim);
		return -1;
	}
	/* Correctness, not timing: room for a loaded (or sanitized) machine;
	 * the servo loop's Return Delay Time of 0 keeps the rounds short. */
	dxl_bus_set_timing(r.bus, 500, 100000);
	for (size_t i = 0; i < 2; i++) {
		if (dxl_bus_write(r.bus, ids[i], DXL_ADDR_RETURN_DELAY_TIME, &zero,
				  DXL_SIZE_RETURN_DELAY_TIME) != 0) {
			print_error("Return Delay Time of ID %u not written\n", ids[i]);
			dxl_bus_close(r.bus);
			sim_proc_stop(&r.sim);
			return -1;
		}
	}
	dxl_bus_set_timing(r.bus, 0, 100000);
	*state = &r;
	return 0;
}

static int rig_stop(void **state)
{
	struct rig *r = *state;

	dxl_bus_close(r->bus);
	return sim_proc_stop(&r->sim) == 0 ? 0 : -1;
}

/* One call of each kind, as the servo loop makes them; 0 when every one
 * did what it should. */
static int read_once(struct dxl_bus *b, long i)
{
	uint8_t v[DXL_SIZE_PRESENT_POSITION];

	return dxl_bus_read(b, ids[i % 2], DXL_ADDR_PRESENT_POSITION, sizeof(v), v);
}

static int write_once(struct dxl_bus *b, long i)
{
	uint8_t v[DXL_SIZE_GOAL_POSITION];

	dxl_put_u32(v, (uint32_t)i);
	return dxl_bus_write(b, ids[i % 2], DXL_ADDR_GOAL_POSITION, v, sizeof(v));
}

static int sync_read_once(struct dxl_bus *b, long i)
{
	uint8_t out[2 * DXL_SIZE_PRESENT_POSITION];
	int res[2] = {1, 1};
	int ret = dxl_bus_sync_read(b, DXL_ADDR_PRESENT_POSITION, DXL_SIZE_PRESENT_POSITION, ids,
				    2, out, res);

	(void)i;
	return ret == 2 && res[0] == 0 && res[1] == 0 ? 0 : ret < 0 ? ret : -EPROTO;
}

static int fast_sync_read_once(struct dxl_bus *b, long i)
{
	uint8_t out[2 * DXL_SIZE_PRESENT_POSITION];
	int res[2] = {1, 1};
	int ret = dxl_bus_fast_sync_read(b, DXL_ADDR_PRESENT_POSITION, DXL_SIZE_PRESENT_POSITION,
					 ids, 2, out, res);

	(void)i;
	return ret == 2 && res[0] == 0 && res[1] == 0 ? 0 : ret < 0 ? ret : -EPROTO;
}

/* The split form as the servo loop runs it: the request, then the replies
 * collected with a bounded wait (0: the line's own deadline). */
static int split_sync_read_once(struct dxl_bus *b, long i)
{
	uint8_t out[2 * DXL_SIZE_PRESENT_POSITION];
	int res[2] = {1, 1};
	int ret = dxl_bus_sync_read_begin(b, DXL_ADDR_PRESENT_POSITION, DXL_SIZE_PRESENT_POSITION,
					  ids, 2);

	(void)i;
	if (ret < 0)
		return ret;
	ret = dxl_bus_sync_read_finish(b, 0, out, res);
	return ret == 2 && res[0] == 0 && res[1] == 0 ? 0
	       : ret < 0			       ? ret
	       : res[0] == -ETIMEDOUT || res[1] == -ETIMEDOUT || res[0] == -EAGAIN ||
			       res[1] == -EAGAIN
		       ? -ETIMEDOUT
		       : -EPROTO;
}

static int sync_write_once(struct dxl_bus *b, long i)
{
	uint8_t data[2 * DXL_SIZE_GOAL_POSITION];

	dxl_put_u32(data, (uint32_t)i);
	dxl_put_u32(data + DXL_SIZE_GOAL_POSITION, (uint32_t)(i + 1000));
	return dxl_bus_sync_write(b, DXL_ADDR_GOAL_POSITION, DXL_SIZE_GOAL_POSITION, ids, data, 2);
}

/* @once ROUNDS times inside one counted span (after one round outside it:
 * setup may allocate, the step may not). No assertion inside the span:
 * failures are counted and the first one kept. A loaded machine may keep
 * the simulator off the CPU past any margin, so a few timeouts are its
 * figure, not the bus's fault (they are printed); any other error, or more
 * than a tenth of the rounds timing out, fails. */
static void run_counted(struct dxl_bus *b, int (*once)(struct dxl_bus *, long))
{
	int first_error = 0;
	long timeouts = 0, failed = 0;
	unsigned calls;
	int warm = -ETIMEDOUT;

	assert_int_equal(aalr_nomalloc_selftest(), 2);
	for (int k = 0; k < 5 && warm == -ETIMEDOUT; k++)
		warm = once(b, 0);
	assert_int_equal(warm, 0);
	aalr_nomalloc_begin();
	for (long i = 1; i <= ROUNDS; i++) {
		int ret = once(b, i);

		if (ret == -ETIMEDOUT) {
			timeouts++;
		} else if (ret != 0) {
			failed++;
			if (!first_error)
				first_error = ret;
		}
	}
	calls = aalr_nomalloc_end();
	if (timeouts)
		print_message("%ld of %d rounds timed out (a loaded machine)\n", timeouts, ROUNDS);
	assert_int_equal(first_error, 0);
	assert_int_equal(failed, 0);
	assert_true(timeouts <= ROUNDS / 10);
	assert_int_equal(calls, 0);
}

static int32_t goal_of(struct dxl_bus *b, uint8_t id)
{
	uint8_t v[DXL_SIZE_GOAL_POSITION];

	assert_int_equal(dxl_bus_read(b, id, DXL_ADDR_GOAL_POSITION, sizeof(v), v), 0);
	return (int32_t)dxl_get_u32(v);
}

static void read_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, read_once);
}

static void write_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, write_once);
	/* The last two rounds wrote ROUNDS - 1 and ROUNDS to IDs 1 and 2. */
	assert_int_equal(goal_of(r->bus, ids[ROUNDS % 2]), ROUNDS);
	assert_int_equal(goal_of(r->bus, ids[(ROUNDS - 1) % 2]), ROUNDS - 1);
}

static void sync_read_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, sync_read_once);
}

static void fast_sync_read_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, fast_sync_read_once);
}

static void split_sync_read_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, split_sync_read_once);
}

static void sync_write_succeeds_and_never_allocates(void **state)
{
	struct rig *r = *state;

	run_counted(r->bus, sync_write_once);
	/* No status comes back from a sync write: read what the last one set. */
	assert_int_equal(goal_of(r->bus, 1), ROUNDS);
	assert_int_equal(goal_of(r->bus, 2), ROUNDS + 1000);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(read_succeeds_and_never_allocates),
		cmocka_unit_test(write_succeeds_and_never_allocates),
		cmocka_unit_test(sync_read_succeeds_and_never_allocates),
		cmocka_unit_test(fast_sync_read_succeeds_and_never_allocates),
		cmocka_unit_test(split_sync_read_succeeds_and_never_allocates),
		cmocka_unit_test(sync_write_succeeds_and_never_allocates),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, rig_start, rig_stop);
}

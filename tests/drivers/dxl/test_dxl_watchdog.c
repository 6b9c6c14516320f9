/* SPDX-License-Identifier: MIT */
/*
 * The bus's Bus Watchdog calls against aalr-dxl-sim on a pty: arm, read and
 * clear; a servo left without packets trips, stops taking goals and takes
 * them again only after a clear; bad arguments send nothing; the calls
 * allocate nothing.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "dxl.h"
#include "dxl_sim_proc.h"

struct rig {
	struct sim_proc sim;
	struct dxl_bus *bus;
};

static struct rig rig;

static int rig_start(void **state)
{
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	memset(&rig, 0, sizeof(rig));
	if (sim_proc_start(&rig.sim, "1,2", NULL) != 0)
		return -1;
	cfg.path = rig.sim.link;
	if (dxl_bus_open(&rig.bus, &cfg, NULL, err, sizeof(err)) != 0) {
		print_error("dxl_bus_open %s: %s\n", rig.sim.link, err);
		sim_proc_cleanup(&rig.sim);
		return -1;
	}
	/* Correctness, not timing: room for a loaded (or sanitized) machine. */
	dxl_bus_set_timing(rig.bus, 500, 500000);
	*state = &rig;
	return 0;
}

static int rig_stop(void **state)
{
	(void)state;
	if (rig.bus)
		dxl_bus_close(rig.bus);
	rig.bus = NULL;
	sim_proc_cleanup(&rig.sim);
	return 0;
}

static uint64_t tx_of(uint8_t id)
{
	const struct dxl_servo_state *s = dxl_bus_servo(rig.bus, id);

	return s ? s->tx : 0;
}

static int write_goal(uint8_t id, int32_t pulses)
{
	uint8_t v[4];

	dxl_put_u32(v, (uint32_t)pulses);
	return dxl_bus_write(rig.bus, id, DXL_ADDR_GOAL_POSITION, v, DXL_SIZE_GOAL_POSITION);
}

static void the_watchdog_reads_back_what_was_set_until_cleared(void **state)
{
	int8_t u = 99;

	(void)state;
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 0);
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, 5), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 5);
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, DXL_BUS_WATCHDOG_MAX_UNITS), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 127);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 2, &u), 0);
	assert_int_equal(u, 0); /* only ID 1 was armed */
	assert_int_equal(dxl_bus_watchdog_clear(rig.bus, 1), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 0);
	/* the broadcast arms both, without a status */
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, DXL_BROADCAST_ID, 100), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 2, &u), 0);
	assert_int_equal(u, 100);
	assert_int_equal(dxl_bus_watchdog_clear(rig.bus, DXL_BROADCAST_ID), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 0);
}

static void bad_watchdog_arguments_send_nothing_and_change_nothing(void **state)
{
	int8_t u = 42;
	uint64_t tx1, tx2;

	(void)state;
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0); /* known servos */
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 2, &u), 0);
	tx1 = tx_of(1);
	tx2 = tx_of(2);
	u = 42;
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, 128), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, 255), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_set(NULL, 1, 5), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, DXL_MAX_ID + 1, 5), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_clear(NULL, 1), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_clear(rig.bus, DXL_MAX_ID + 1), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, NULL), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_get(NULL, 1, &u), -EINVAL);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, DXL_BROADCAST_ID, &u), -EINVAL);
	assert_int_equal(u, 42);
	assert_int_equal(tx_of(1), tx1);
	assert_int_equal(tx_of(2), tx2);
	/* an absent servo times out and leaves @units_20ms alone */
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 7, &u), -ETIMEDOUT);
	assert_int_equal(u, 42);
}

/* Wait (bounded) for servo @id's watchdog to read -1, leaving the line
 * silent for 100 ms before each look: a trip needs 20 ms of silence, the
 * bound only absorbs a simulator the machine did not schedule. */
static int8_t await_trip(uint8_t id)
{
	const struct timespec quiet = {.tv_nsec = 100000000};
	int8_t u = 0;

	for (int i = 0; i < 100 && u != -1; i++) {
		nanosleep(&quiet, NULL);
		assert_int_equal(dxl_bus_watchdog_get(rig.bus, id, &u), 0);
	}
	return u;
}

static void a_silent_controller_trips_the_watchdog_and_goals_fail_until_cleared(void **state)
{
	const struct dxl_servo_state *s;
	int8_t u = 0;

	(void)state;
	assert_int_equal(dxl_bus_torque(rig.bus, 1, true), 0);
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, 1), 0); /* 20 ms */
	assert_int_equal(await_trip(1), -1);
	assert_int_equal(write_goal(1, 3000), -EREMOTEIO);
	s = dxl_bus_servo(rig.bus, 1);
	assert_int_equal(DXL_ERR_NUMBER(s->last_error), DXL_ERR_DATA_RANGE);
	/* a tripped watchdog is not re-armed over: clear first */
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 1, 5), -EREMOTEIO);
	assert_int_equal(DXL_ERR_NUMBER(s->last_error), DXL_ERR_DATA_RANGE);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, -1);
	assert_int_equal(dxl_bus_watchdog_clear(rig.bus, 1), 0);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 1, &u), 0);
	assert_int_equal(u, 0);
	assert_int_equal(write_goal(1, 3000), 0);
	/* ID 2, torque off, armed alike: not watched, never trips */
	assert_int_equal(dxl_bus_watchdog_set(rig.bus, 2, 1), 0);
	nanosleep(&(struct timespec){.tv_nsec = 200000000}, NULL);
	assert_int_equal(dxl_bus_watchdog_get(rig.bus, 2, &u), 0);
	assert_int_equal(u, 1);
	assert_int_equal(dxl_bus_torque(rig.bus, 1, false), 0);
	assert_int_equal(dxl_bus_watchdog_clear(rig.bus, DXL_BROADCAST_ID), 0);
}

static void the_watchdog_calls_allocate_nothing(void **state)
{
	int8_t u = 0;
	int rs, rg, rc;

	(void)state;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	rs = dxl_bus_watchdog_set(rig.bus, 1, 10);
	rg = dxl_bus_watchdog_get(rig.bus, 1, &u);
	rc = dxl_bus_watchdog_clear(rig.bus, 1);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(rs, 0);
	assert_int_equal(rg, 0);
	assert_int_equal(u, 10);
	assert_int_equal(rc, 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(the_watchdog_reads_back_what_was_set_until_cleared,
						rig_start, rig_stop),
		cmocka_unit_test_setup_teardown(bad_watchdog_arguments_send_nothing_and_change_nothing,
						rig_start, rig_stop),
		cmocka_unit_test_setup_teardown(
			a_silent_controller_trips_the_watchdog_and_goals_fail_until_cleared,
			rig_start, rig_stop),
		cmocka_unit_test_setup_teardown(the_watchdog_calls_allocate_nothing, rig_start,
						rig_stop),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

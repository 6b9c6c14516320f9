/* SPDX-License-Identifier: MIT */
/*
 * The bus against the emulator over a real pty (aalr-dxl-sim as a process):
 * ping, reads and writes, sync read/write of several IDs with one missing,
 * timeouts, CRC errors, the Alert bit from a sync read, recovery by reboot,
 * torque on without a jump.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "dxl.h"
#include "dxl_sim_proc.h"

struct rig {
	struct sim_proc sim;
	struct dxl_bus *bus;
};

static struct rig *rig_start(const char *ids, char *const extra[])
{
	static struct rig r;
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	memset(&r, 0, sizeof(r));
	assert_int_equal(sim_proc_start(&r.sim, ids, extra), 0);
	cfg.path = r.sim.link;
	assert_int_equal(dxl_bus_open(&r.bus, &cfg, NULL, err, sizeof(err)), 0);
	/* Correctness, not timing: room for a loaded (or sanitized) machine. */
	dxl_bus_set_timing(r.bus, 500, 100000);
	return &r;
}

static void rig_stop(struct rig *r)
{
	dxl_bus_close(r->bus);
	assert_int_equal(sim_proc_stop(&r->sim), 0);
}

static int32_t read_u32(struct dxl_bus *b, uint8_t id, uint16_t addr)
{
	uint8_t v[4];

	assert_int_equal(dxl_bus_read(b, id, addr, 4, v), 0);
	return (int32_t)dxl_get_u32(v);
}

static void ping_finds_the_model_and_marks_the_servo_known(void **state)
{
	struct rig *r = rig_start("1,2", NULL);
	uint16_t model = 0;
	uint8_t fw = 0;

	(void)state;
	assert_int_equal(dxl_bus_ping(r->bus, 2, &model, &fw), 0);
	assert_int_equal(model, DXL_XW540_T140_MODEL);
	assert_int_equal(fw, 46);
	assert_true(dxl_bus_servo(r->bus, 2)->known);
	assert_int_equal(dxl_bus_servo(r->bus, 2)->rx, 1);
	assert_null(dxl_bus_servo(r->bus, 1));
	rig_stop(r);
}

static void reads_and_writes_every_register_class(void **state)
{
	struct rig *r = rig_start("1", NULL);
	uint8_t v[4], one = 1, zero = 0;

	(void)state;
	dxl_put_u32(v, 1234);
	assert_int_equal(dxl_bus_write(r->bus, 1, 116, v, 4), 0);          /* RAM, 4 bytes */
	assert_int_equal(read_u32(r->bus, 1, 116), 1234);
	assert_int_equal(dxl_bus_write(r->bus, 1, 9, &zero, 1), 0);          /* EEPROM, torque off */
	assert_int_equal(dxl_bus_write(r->bus, 1, 64, &one, 1), 0);
	assert_int_equal(dxl_bus_write(r->bus, 1, 9, &one, 1), -EREMOTEIO);  /* EEPROM locked */
	assert_int_equal(DXL_ERR_NUMBER(dxl_bus_servo(r->bus, 1)->last_error), DXL_ERR_ACCESS);
	assert_int_equal(dxl_bus_write(r->bus, 1, 132, v, 4), -EREMOTEIO);   /* read-only */
	assert_int_equal(dxl_bus_read(r->bus, 1, 0, 2, v), 0);               /* EEPROM read */
	assert_int_equal(dxl_get_u16(v), DXL_XW540_T140_MODEL);
	assert_int_equal(dxl_bus_read(r->bus, 1, 65, 1, v), -EREMOTEIO);     /* undefined */
	rig_stop(r);
}

static void sync_read_keeps_the_servos_that_answer(void **state)
{
	static const uint8_t ids[3] = {1, 2, 3};
	struct rig *r = rig_start("1,2", NULL);
	uint8_t out[12], data[8];
	int res[3];

	(void)state;
	dxl_put_u32(data, 100);
	dxl_put_u32(data + 4, 200);
	assert_int_equal(dxl_bus_sync_write(r->bus, 116, 4, ids, data, 2), 0);
	assert_int_equal(dxl_bus_sync_read(r->bus, 116, 4, ids, 2, out, res), 2);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], 0);
	assert_int_equal(dxl_get_u32(out), 100);
	assert_int_equal(dxl_get_u32(out + 4), 200);
	/* ID 3 is not on the bus: only its slot fails. */
	assert_int_equal(dxl_bus_sync_read(r->bus, 116, 4, ids, 3, out, res), 2);
	assert_int_equal(res[2], -ETIMEDOUT);
	assert_int_equal(dxl_get_u32(out + 4), 200);
	assert_int_equal(dxl_bus_servo(r->bus, 3)->timeouts, 1);
	rig_stop(r);
}

static void bulk_and_fast_reads_and_bulk_write(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	static const uint8_t g1[4] = {0x10, 0x00, 0x00, 0x00}, rdt[1] = {7};
	struct dxl_bulk_item wr[2] = {{1, 116, 4, g1}, {2, 9, 1, rdt}};
	struct dxl_bulk_item rd[2] = {{1, 116, 4, NULL}, {2, 9, 1, NULL}};
	struct rig *r = rig_start("1,2", NULL);
	uint8_t out[8];
	int res[2];

	(void)state;
	assert_int_equal(dxl_bus_bulk_write(r->bus, wr, 2), 0);
	assert_int_equal(dxl_bus_bulk_read(r->bus, rd, 2, out, res), 2);
	assert_int_equal(dxl_get_u32(out), 16);
	assert_int_equal(out[4], 7);
	assert_int_equal(dxl_bus_fast_sync_read(r->bus, 0, 2, ids, 2, out, res), 2);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], 0);
	assert_int_equal(dxl_get_u16(out), DXL_XW540_T140_MODEL);
	assert_int_equal(dxl_get_u16(out + 2), DXL_XW540_T140_MODEL);
	assert_null(dxl_bus_servo(r->bus, DXL_BROADCAST_ID));
	rig_stop(r);
}

static void reg_write_action_clear_and_factory_reset(void **state)
{
	struct rig *r = rig_start("1", NULL);
	uint8_t v[4];

	(void)state;
	dxl_put_u32(v, 555);
	assert_int_equal(dxl_bus_reg_write(r->bus, 1, 116, v, 4), 0);
	assert_int_equal(read_u32(r->bus, 1, 116), 0);
	assert_int_equal(dxl_bus_action(r->bus, 1), 0);
	assert_int_equal(read_u32(r->bus, 1, 116), 555);
	assert_int_equal(dxl_bus_action(r->bus, 1), -EREMOTEIO); /* nothing registered */
	assert_int_equal(dxl_bus_clear(r->bus, 1), 0);
	assert_int_equal(dxl_bus_factory_reset(r->bus, 1, 0x02, false), -EPERM);
	assert_int_equal(dxl_bus_factory_reset(r->bus, 1, 0x02, true), 0);
	rig_stop(r);
}

static void a_missing_servo_times_out_by_the_deadline(void **state)
{
	struct rig *r = rig_start("1", NULL);
	struct timespec a, b;

	(void)state;
	dxl_bus_set_timing(r->bus, 500, 5000);
	clock_gettime(CLOCK_MONOTONIC, &a);
	assert_int_equal(dxl_bus_ping(r->bus, 9, NULL, NULL), -ETIMEDOUT);
	clock_gettime(CLOCK_MONOTONIC, &b);
	/* 5.5 ms and the bytes' time, give or take a loaded machine. */
	assert_true((b.tv_sec - a.tv_sec) * 1000000000 + (b.tv_nsec - a.tv_nsec) >= 5500000);
	assert_int_equal(dxl_bus_servo(r->bus, 9)->timeouts, 1);
	/* The bus is still good for the next one (with room for a loaded machine). */
	dxl_bus_set_timing(r->bus, 500, 100000);
	assert_int_equal(dxl_bus_ping(r->bus, 1, NULL, NULL), 0);
	rig_stop(r);
}

static void crc_errors_are_reported_and_counted(void **state)
{
	char *extra[] = {"--corrupt-every", "1", NULL};
	struct rig *r = rig_start("1", extra);

	(void)state;
	assert_int_equal(dxl_bus_ping(r->bus, 1, NULL, NULL), -EIO);
	assert_int_equal(dxl_bus_servo(r->bus, 1)->crc_errors, 1);
	rig_stop(r);
}

static void the_alert_bit_reaches_the_caller_from_a_sync_read(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	char *extra[] = {"--hw-error", "2:0x01", NULL};
	struct rig *r = rig_start("1,2", extra);
	uint8_t out[8];
	int res[2];

	(void)state;
	assert_int_equal(dxl_bus_sync_read(r->bus, 132, 4, ids, 2, out, res), 2);
	assert_false(dxl_bus_servo(r->bus, 1)->alert);
	assert_true(dxl_bus_servo(r->bus, 2)->alert);
	rig_stop(r);
}

static void recovery_reboots_reapplies_and_leaves_torque_off(void **state)
{
	char *extra[] = {"--hw-error", "1:0x20", NULL}; /* overload: shut down */
	struct rig *r = rig_start("1", extra);
	struct dxl_setting rdt0 = {9, 1, 0};
	uint8_t v[1];

	(void)state;
	assert_int_equal(dxl_bus_read(r->bus, 1, 70, 1, v), 0);
	assert_int_equal(v[0], 0x20);
	assert_int_equal(dxl_bus_servo(r->bus, 1)->hw_error, 0x20);
	assert_int_equal(dxl_bus_recover(r->bus, 1, &rdt0, 1), 0);
	assert_int_equal(dxl_bus_servo(r->bus, 1)->hw_error, 0);
	assert_false(dxl_bus_servo(r->bus, 1)->alert);
	assert_int_equal(dxl_bus_read(r->bus, 1, 64, 1, v), 0);
	assert_int_equal(v[0], 0); /* torque stays off until asked */
	assert_int_equal(dxl_bus_read(r->bus, 1, 9, 1, v), 0);
	assert_int_equal(v[0], 0);
	rig_stop(r);
}

static void torque_on_holds_where_the_servo_is(void **state)
{
	struct rig *r = rig_start("1", NULL);
	uint8_t v[4];

	(void)state;
	dxl_put_u32(v, 3000);
	assert_int_equal(dxl_bus_write(r->bus, 1, 116, v, 4), 0); /* a stale goal */
	assert_int_equal(dxl_bus_torque(r->bus, 1, true), 0);
	usleep(200000);
	assert_int_equal(read_u32(r->bus, 1, 116), read_u32(r->bus, 1, 132));
	assert_int_equal(read_u32(r->bus, 1, 132), 0); /* it did not go to 3000 */
	assert_int_equal(dxl_bus_torque(r->bus, 1, false), 0);
	rig_stop(r);
}

static void torque_on_is_refused_while_a_hardware_error_is_latched(void **state)
{
	char *extra[] = {"--hw-error", "1:0x20", NULL}; /* overload: shut down */
	struct rig *r = rig_start("1", extra);
	uint8_t v[1] = {0xEE};

	(void)state;
	assert_int_equal(dxl_bus_torque(r->bus, 1, true), -EIO);
	assert_int_equal(dxl_bus_servo(r->bus, 1)->hw_error, 0x20);
	assert_int_equal(dxl_bus_read(r->bus, 1, DXL_ADDR_TORQUE_ENABLE, 1, v), 0);
	assert_int_equal(v[0], 0);
	/* Off is always allowed; a reboot clears the shutdown, then on works. */
	assert_int_equal(dxl_bus_torque(r->bus, 1, false), 0);
	assert_int_equal(dxl_bus_recover(r->bus, 1, NULL, 0), 0);
	assert_int_equal(dxl_bus_torque(r->bus, 1, true), 0);
	assert_int_equal(dxl_bus_read(r->bus, 1, DXL_ADDR_TORQUE_ENABLE, 1, v), 0);
	assert_int_equal(v[0], 1);
	assert_int_equal(dxl_bus_torque(r->bus, 1, false), 0);
	rig_stop(r);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(ping_finds_the_model_and_marks_the_servo_known),
		cmocka_unit_test(reads_and_writes_every_register_class),
		cmocka_unit_test(sync_read_keeps_the_servos_that_answer),
		cmocka_unit_test(bulk_and_fast_reads_and_bulk_write),
		cmocka_unit_test(reg_write_action_clear_and_factory_reset),
		cmocka_unit_test(a_missing_servo_times_out_by_the_deadline),
		cmocka_unit_test(crc_errors_are_reported_and_counted),
		cmocka_unit_test(the_alert_bit_reaches_the_caller_from_a_sync_read),
		cmocka_unit_test(recovery_reboots_reapplies_and_leaves_torque_off),
		cmocka_unit_test(torque_on_holds_where_the_servo_is),
		cmocka_unit_test(torque_on_is_refused_while_a_hardware_error_is_latched),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

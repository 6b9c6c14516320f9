/* SPDX-License-Identifier: MIT */
/*
 * The XW540-T140 emulator in process: instructions in, status packets out,
 * parsed with the driver's own codec. Access rules, Status Return Level,
 * return delay, ID change, REG WRITE/ACTION, sync/bulk/fast reads and
 * writes, reboot and hardware errors, profiles, fault injection.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_proto.h"
#include "dxl_emu.h"

#define MAXF 8

struct bus {
	struct dxl_emu *emu;
	struct dxl_parser parser;
	uint8_t rx[4096];
	size_t rx_len;
	struct dxl_frame frames[MAXF];
	uint8_t store[MAXF][512]; /* frames' params, copied out of the parser */
	size_t nframes;
};

static struct bus *bus_new(const uint8_t *ids, size_t n)
{
	static struct bus b;

	memset(&b, 0, sizeof(b));
	assert_int_equal(dxl_emu_new(&b.emu, ids, n), 0);
	dxl_parser_reset(&b.parser);
	return &b;
}

static void bus_free(struct bus *b)
{
	dxl_emu_free(b->emu);
}

/* Send one instruction; collect and parse every reply it caused. */
static size_t xfer(struct bus *b, const uint8_t *tx, int n)
{
	assert_true(n > 0);
	b->nframes = 0;
	b->rx_len = 0;
	dxl_emu_receive(b->emu, tx, (size_t)n);
	for (size_t i = 0; i < dxl_emu_replies(b->emu); i++) {
		const struct dxl_emu_reply *r = dxl_emu_reply(b->emu, i);

		memcpy(b->rx + b->rx_len, r->data, r->len);
		b->rx_len += r->len;
	}
	dxl_emu_clear_replies(b->emu);
	for (size_t off = 0; off < b->rx_len && b->nframes < MAXF;) {
		struct dxl_frame f;
		bool got;

		off += dxl_parser_feed(&b->parser, b->rx + off, b->rx_len - off, &f, &got);
		if (got) {
			memcpy(b->store[b->nframes], f.params, f.nparams);
			f.params = b->store[b->nframes];
			b->frames[b->nframes++] = f;
		}
	}
	return b->nframes;
}

static uint8_t txb[512];

static int write1(struct bus *b, uint8_t id, uint16_t addr, uint8_t v)
{
	xfer(b, txb, dxl_build_write(txb, sizeof(txb), id, addr, &v, 1));
	return b->nframes ? b->frames[0].error : -1;
}

static int write_n(struct bus *b, uint8_t id, uint16_t addr, const uint8_t *v, uint16_t n)
{
	xfer(b, txb, dxl_build_write(txb, sizeof(txb), id, addr, v, n));
	return b->nframes ? b->frames[0].error : -1;
}

static int write4(struct bus *b, uint8_t id, uint16_t addr, int32_t v)
{
	uint8_t d[4];

	dxl_put_u32(d, (uint32_t)v);
	xfer(b, txb, dxl_build_write(txb, sizeof(txb), id, addr, d, 4));
	return b->nframes ? b->frames[0].error : -1;
}

static int32_t read4(struct bus *b, uint8_t id, uint16_t addr)
{
	assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), id, addr, 4)), 1);
	assert_int_equal(dxl_status_check(&b->frames[0], id, 4), 0);
	return (int32_t)dxl_get_u32(b->frames[0].params);
}

static void ping_answers_with_model_and_firmware(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct bus *b = bus_new(ids, 2);

	(void)state;
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 2)), 1);
	assert_int_equal(dxl_status_check(&b->frames[0], 2, 3), 0);
	assert_int_equal(dxl_get_u16(b->frames[0].params), DXL_XW540_T140_MODEL);
	assert_int_equal(b->frames[0].params[2], 46);
	/* Broadcast: every servo answers, in ID order. */
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), DXL_BROADCAST_ID)), 2);
	assert_int_equal(b->frames[0].id, 1);
	assert_int_equal(b->frames[1].id, 2);
	/* Nobody with ID 7. */
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 7)), 0);
	bus_free(b);
}

static void reads_return_the_table_and_refuse_undefined_addresses(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);

	(void)state;
	assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), 1, 0, 2)), 1);
	assert_int_equal(dxl_get_u16(b->frames[0].params), 1180);
	assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), 1, 65, 1)), 1);
	assert_int_equal(DXL_ERR_NUMBER(b->frames[0].error), DXL_ERR_ACCESS);
	assert_int_equal(b->frames[0].nparams, 0);
	/* Zero bytes, or beyond the table: refused, nothing read (the first
	 * was a fuzzer find). */
	{
		uint8_t p[4] = {0x00, 0x77, 0x00, 0x00};

		xfer(b, txb, dxl_build(txb, sizeof(txb), 1, DXL_INST_READ, p, 4));
		assert_int_equal(DXL_ERR_NUMBER(b->frames[0].error), DXL_ERR_DATA_LENGTH);
		assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), 1, 660, 8)), 1);
		assert_int_equal(DXL_ERR_NUMBER(b->frames[0].error), DXL_ERR_ACCESS);
	}
	/* The usual servo-loop block: current, velocity, position. */
	assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), 1, 126, 10)), 1);
	assert_int_equal(b->frames[0].nparams, 10);
	bus_free(b);
}

static void writes_follow_the_access_rules(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	uint8_t two[2] = {0, 0};

	(void)state;
	assert_int_equal(write4(b, 1, 116, 1000), 0);
	assert_int_equal(read4(b, 1, 116), 1000);
	assert_int_equal(write4(b, 1, 132, 5), DXL_ERR_ACCESS);       /* read-only */
	assert_int_equal(write1(b, 1, 7, 253), DXL_ERR_DATA_RANGE);    /* ID range */
	assert_int_equal(write4(b, 1, 116, 5000), DXL_ERR_DATA_LIMIT); /* beyond 4095 */
	xfer(b, txb, dxl_build_write(txb, sizeof(txb), 1, 116, two, 2));
	assert_int_equal(b->frames[0].error, DXL_ERR_DATA_LENGTH);     /* half an item */
	assert_int_equal(write1(b, 1, 64, 1), 0);                     /* torque on */
	assert_int_equal(write1(b, 1, 9, 0), DXL_ERR_ACCESS);          /* EEPROM locked */
	assert_int_equal(write1(b, 1, 64, 0), 0);
	assert_int_equal(write1(b, 1, 9, 0), 0);
	assert_int_equal(read4(b, 1, 116), 1000); /* the refused writes changed nothing */
	bus_free(b);
}

static void status_return_level_and_return_delay_are_honoured(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	const struct dxl_emu_reply *r;

	(void)state;
	dxl_emu_receive(b->emu, txb, (size_t)dxl_build_ping(txb, sizeof(txb), 1));
	r = dxl_emu_reply(b->emu, 0);
	assert_non_null(r);
	assert_int_equal(r->delay_ns, 500000); /* factory RDT 250 x 2 us */
	dxl_emu_clear_replies(b->emu);
	assert_int_equal(write1(b, 1, 9, 0), 0);
	dxl_emu_receive(b->emu, txb, (size_t)dxl_build_ping(txb, sizeof(txb), 1));
	assert_int_equal(dxl_emu_reply(b->emu, 0)->delay_ns, 0);
	dxl_emu_clear_replies(b->emu);
	assert_int_equal(write1(b, 1, 68, 1), 0);
	assert_int_equal(write1(b, 1, 116, 0), -1);  /* no ack at level 1 */
	assert_int_equal(read4(b, 1, 116), 0);       /* reads still answered */
	assert_int_equal(write1(b, 1, 68, 0), -1);
	assert_int_equal(xfer(b, txb, dxl_build_read(txb, sizeof(txb), 1, 116, 4)), 0);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 1);
	bus_free(b);
}

static void a_new_id_takes_effect_after_the_reply(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);

	(void)state;
	assert_int_equal(write1(b, 1, 7, 5), 0);
	assert_int_equal(b->frames[0].id, 1);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 0);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 5)), 1);
	bus_free(b);
}

static void reg_write_waits_for_action(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	uint8_t d[4];

	(void)state;
	dxl_put_u32(d, 777);
	xfer(b, txb, dxl_build_reg_write(txb, sizeof(txb), 1, 116, d, 4));
	assert_int_equal(b->frames[0].error, 0);
	assert_int_equal(read4(b, 1, 116), 0);
	xfer(b, txb, dxl_build_action(txb, sizeof(txb), 1));
	assert_int_equal(b->frames[0].error, 0);
	assert_int_equal(read4(b, 1, 116), 777);
	xfer(b, txb, dxl_build_action(txb, sizeof(txb), 1));
	assert_int_equal(b->frames[0].error, DXL_ERR_INSTRUCTION);
	bus_free(b);
}

static void sync_and_bulk_reads_answer_in_list_order(void **state)
{
	static const uint8_t ids[2] = {1, 2}, order[2] = {2, 1};
	struct bus *b = bus_new(ids, 2);
	struct dxl_bulk_item items[2] = {{1, 132, 4, NULL}, {2, 146, 1, NULL}};
	uint8_t data[8];

	(void)state;
	dxl_emu_poke(b->emu, 1, 132, 4, 111);
	dxl_emu_poke(b->emu, 2, 132, 4, 222);
	assert_int_equal(xfer(b, txb, dxl_build_sync_read(txb, sizeof(txb), 132, 4, order, 2, false)), 2);
	assert_int_equal(b->frames[0].id, 2);
	assert_int_equal(dxl_get_u32(b->frames[0].params), 222);
	assert_int_equal(b->frames[1].id, 1);
	assert_int_equal(dxl_get_u32(b->frames[1].params), 111);
	assert_int_equal(xfer(b, txb, dxl_build_bulk_read(txb, sizeof(txb), items, 2, false)), 2);
	assert_int_equal(dxl_status_check(&b->frames[0], 1, 4), 0);
	assert_int_equal(dxl_status_check(&b->frames[1], 2, 1), 0);
	assert_int_equal(b->frames[1].params[0], 30);
	/* An empty or out-of-table sync write changes nothing (a fuzzer find). */
	xfer(b, txb, dxl_build(txb, sizeof(txb), DXL_BROADCAST_ID, DXL_INST_SYNC_WRITE,
			       (const uint8_t[]){0x00, 0x9D, 0x00, 0x00, 0x01}, 5));
	assert_int_equal(b->nframes, 0);
	/* Sync write reaches both, answers nothing. */
	dxl_put_u32(data, 300);
	dxl_put_u32(data + 4, 400);
	assert_int_equal(xfer(b, txb, dxl_build_sync_write(txb, sizeof(txb), 116, 4, ids, data, 2)), 0);
	assert_int_equal(read4(b, 1, 116), 300);
	assert_int_equal(read4(b, 2, 116), 400);
	bus_free(b);
}

static void fast_sync_read_is_one_frame_with_running_crcs(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	static const uint16_t lens[2] = {4, 4};
	struct bus *b = bus_new(ids, 2);
	const struct dxl_emu_reply *r;
	const uint8_t *data;
	uint8_t err, id;

	(void)state;
	dxl_emu_poke(b->emu, 1, 132, 4, 2048);
	dxl_emu_poke(b->emu, 2, 132, 4, 1000);
	dxl_emu_raise_hw_error(b->emu, 2, 0x20);
	dxl_emu_receive(b->emu, txb, (size_t)dxl_build_sync_read(txb, sizeof(txb), 132, 4, ids, 2, true));
	assert_int_equal(dxl_emu_replies(b->emu), 1);
	r = dxl_emu_reply(b->emu, 0);
	/* Block 1's CRC is the running CRC of everything before it. */
	assert_int_equal(r->len, 7 + 1 + 6 + 2 + 6 + 2);
	assert_int_equal(dxl_get_u16(r->data + 14), dxl_crc16(0, r->data, 14));
	dxl_emu_clear_replies(b->emu);
	assert_int_equal(xfer(b, txb, dxl_build_sync_read(txb, sizeof(txb), 132, 4, ids, 2, true)), 1);
	assert_int_equal(dxl_fast_block(&b->frames[0], lens, 2, 0, &err, &id, &data), 0);
	assert_int_equal(id, 1);
	assert_int_equal(dxl_get_u32(data), 2048);
	assert_int_equal(dxl_fast_block(&b->frames[0], lens, 2, 1, &err, &id, &data), 0);
	assert_int_equal(id, 2);
	assert_true(err & DXL_ERR_ALERT);
	assert_int_equal(dxl_get_u32(data), 1000);
	bus_free(b);
}

/* A fuzzer find: an ID listed more often than there are servos. */
static void fast_sync_read_answers_each_servo_once(void **state)
{
	static const uint8_t ids[1] = {1};
	static const uint16_t lens[1] = {4};
	uint8_t p[4 + 12] = {132, 0, 4, 0};
	struct bus *b = bus_new(ids, 1);
	const uint8_t *data;
	uint8_t err, id;

	(void)state;
	memset(p + 4, 1, 12);
	assert_int_equal(xfer(b, txb, dxl_build(txb, sizeof(txb), DXL_BROADCAST_ID,
					       DXL_INST_FAST_SYNC_READ, p, sizeof(p))), 1);
	assert_int_equal(dxl_fast_block(&b->frames[0], lens, 1, 0, &err, &id, &data), 0);
	assert_int_equal(id, 1);
	bus_free(b);
}

static void hardware_errors_alert_shut_down_and_reboot_clears(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int32_t v;

	(void)state;
	assert_int_equal(write1(b, 1, 64, 1), 0);
	dxl_emu_raise_hw_error(b->emu, 1, 0x01); /* input voltage: not in Shutdown 0x34 */
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 1);
	assert_true(b->frames[0].error & DXL_ERR_ALERT);
	dxl_emu_peek(b->emu, 1, 64, 1, &v);
	assert_int_equal(v, 1);
	dxl_emu_raise_hw_error(b->emu, 1, 0x20); /* overload: shuts down */
	dxl_emu_peek(b->emu, 1, 64, 1, &v);
	assert_int_equal(v, 0);
	xfer(b, txb, dxl_build_reboot(txb, sizeof(txb), 1));
	assert_int_equal(b->nframes, 1);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 1);
	assert_int_equal(b->frames[0].error, 0);
	dxl_emu_peek(b->emu, 1, 70, 1, &v);
	assert_int_equal(v, 0);
	bus_free(b);
}

/* The plant's starting pose: a shaft placed by hand reads back where it was
 * put, torque on refuses it, and a reboot (a fault reset) leaves the shaft
 * where it is instead of teleporting it to 0. */
static void a_placed_shaft_stays_put_through_a_reboot(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct bus *b = bus_new(ids, 2);
	double pos, vel;
	int32_t v;

	(void)state;
	assert_int_equal(dxl_emu_place(b->emu, 1, 180.0), 0);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_PRESENT_POSITION, 4, &v);
	assert_int_equal(v, 2048);
	assert_int_equal(dxl_emu_motion(b->emu, 1, &pos, &vel), 0);
	assert_float_equal(pos * 180.0 / M_PI, 180.0, 1e-9);
	assert_int_equal(dxl_emu_place(b->emu, 9, 10.0), -ENOENT);
	assert_int_equal(dxl_emu_place(b->emu, 1, NAN), -EINVAL);
	assert_int_equal(dxl_emu_place(b->emu, 1, INFINITY), -EINVAL);
	assert_int_equal(dxl_emu_place(b->emu, 1, 360.0), -EINVAL);
	assert_int_equal(dxl_emu_place(b->emu, 1, -0.5), -EINVAL);
	assert_int_equal(write1(b, 2, 64, 1), 0);
	assert_int_equal(dxl_emu_place(b->emu, 2, 90.0), -EBUSY);
	dxl_emu_peek(b->emu, 2, DXL_ADDR_PRESENT_POSITION, 4, &v);
	assert_int_equal(v, 0); /* refused: nothing moved */
	for (int i = 0; i < 100; i++)
		dxl_emu_step(b->emu, 0.001);
	xfer(b, txb, dxl_build_reboot(txb, sizeof(txb), 1));
	assert_int_equal(b->nframes, 1);
	dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_PRESENT_POSITION, 4, &v);
	assert_int_equal(v, 2048);
	bus_free(b);
}

static void velocity_profile_reaches_the_goal_at_its_speed(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	double pos, vel, vmax = 0;
	int32_t present, traj, traj_max = 0;

	(void)state;
	assert_int_equal(write4(b, 1, 112, 100), 0); /* 22.9 rpm = 2.398 rad/s */
	assert_int_equal(write4(b, 1, 108, 20), 0);
	assert_int_equal(write1(b, 1, 64, 1), 0);
	assert_int_equal(write4(b, 1, 116, 2048), 0);
	for (int ms = 0; ms < 3000; ms++) {
		dxl_emu_step(b->emu, 0.001);
		dxl_emu_motion(b->emu, 1, &pos, &vel);
		dxl_emu_peek(b->emu, 1, 136, 4, &traj); /* Velocity Trajectory: the profile's own */
		vmax = fmax(vmax, vel);
		traj_max = traj > traj_max ? traj : traj_max;
	}
	/* the profile cruises at exactly Profile Velocity; the shaft (P loop,
	 * inertia, back-EMF) follows it within a few per cent and settles */
	assert_int_equal(traj_max, 100);
	assert_true(fabs(vmax / (100 * 0.229 * 2 * M_PI / 60) - 1) < 0.05);
	dxl_emu_peek(b->emu, 1, 132, 4, &present);
	assert_true(abs(present - 2048) <= 1);
	assert_true(fabs(pos - M_PI) < 2e-3);
	bus_free(b);
}

static void time_based_profile_takes_the_given_time(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int arrive = -1, prof_done = -1;
	int32_t present, moving, status;

	(void)state;
	assert_int_equal(write1(b, 1, 10, 0x04), 0);   /* time-based profile */
	assert_int_equal(write4(b, 1, 112, 1000), 0);  /* 1 s move */
	assert_int_equal(write4(b, 1, 108, 200), 0);   /* 0.2 s ramps */
	assert_int_equal(write1(b, 1, 64, 1), 0);
	assert_int_equal(write4(b, 1, 116, 1000), 0);
	for (int ms = 1; ms <= 2000 && arrive < 0; ms++) {
		dxl_emu_step(b->emu, 0.001);
		dxl_emu_peek(b->emu, 1, 122, 1, &moving);
		dxl_emu_peek(b->emu, 1, 123, 1, &status);
		if (prof_done < 0 && !(status & 0x02))
			prof_done = ms;
		if (!moving)
			arrive = ms;
	}
	/* the profile ends at 1 s to the step; the shaft stops moving soon after */
	assert_true(prof_done >= 999 && prof_done <= 1001);
	assert_true(arrive >= prof_done && arrive <= 1150);
	for (int ms = 0; ms < 1000; ms++)
		dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, 132, 4, &present);
	assert_true(abs(present - 1000) <= 1);
	dxl_emu_peek(b->emu, 1, 123, 1, &status);
	assert_int_equal(status, 0x01); /* in position, no profile */
	bus_free(b);
}

static void load_torque_deflects_and_shows_as_present_current(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int32_t cur, pos, hw, torque;

	(void)state;
	assert_int_equal(write1(b, 1, 64, 1), 0);
	dxl_emu_set_load(b->emu, 1, 1.0); /* 1 N m pushing the shaft forward */
	for (int ms = 0; ms < 1500; ms++)
		dxl_emu_step(b->emu, 0.001);
	/* the P loop holds it 1.0 * 885 / (6.9 * 800/128) = 20.5 pulses off,
	 * the motor pushing back with -1 N m: -1/1.408 A - I0 */
	dxl_emu_peek(b->emu, 1, 132, 4, &pos);
	assert_true(abs(pos - 21) <= 1);
	dxl_emu_peek(b->emu, 1, 126, 2, &cur);
	assert_true(abs((int16_t)cur - (int)lround(-(1.0 / 1.408 + 0.1) / 0.00269)) <= 2);
	/* beyond stall: the duty saturates, the current is clipped to the
	 * Current Limit, and after 2 s the Overload error turns torque off */
	dxl_emu_set_load(b->emu, 1, -100.0);
	for (int ms = 0; ms < 50; ms++)
		dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, 126, 2, &cur);
	assert_int_equal((int16_t)cur, 2047);
	for (int ms = 0; ms < 2100; ms++)
		dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, 70, 1, &hw);
	assert_int_equal(hw, 0x20);
	dxl_emu_peek(b->emu, 1, 64, 1, &torque);
	assert_int_equal(torque, 0);
	dxl_emu_peek(b->emu, 1, 126, 2, &cur);
	assert_int_equal(cur, 0);
	bus_free(b);
}

static void injected_faults_do_what_they_say(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	struct dxl_emu_faults f = {.drop_every = 2};
	int answered = 0;

	(void)state;
	dxl_emu_set_faults(b->emu, &f);
	for (int i = 0; i < 10; i++)
		answered += (int)xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1));
	assert_int_equal(answered, 5);
	f = (struct dxl_emu_faults){.corrupt_crc_every = 1};
	dxl_emu_set_faults(b->emu, &f);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 0);
	assert_true(b->parser.counts.crc_errors >= 1);
	f = (struct dxl_emu_faults){.split_reply_bytes = 3};
	dxl_emu_set_faults(b->emu, &f);
	dxl_emu_receive(b->emu, txb, (size_t)dxl_build_ping(txb, sizeof(txb), 1));
	assert_int_equal(dxl_emu_replies(b->emu), 5); /* 14 bytes in pieces of 3 */
	dxl_emu_clear_replies(b->emu);
	f = (struct dxl_emu_faults){.silent_after = 1, .extra_delay_us = 100};
	dxl_emu_set_faults(b->emu, &f);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 0); /* counted before */
	bus_free(b);
}

static void a_servo_at_another_rate_hears_nothing(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct bus *b = bus_new(ids, 2);

	(void)state;
	dxl_emu_poke(b->emu, 2, 8, 1, 3); /* ID 2 at 1 Mbps, ID 1 at the factory 57600 */
	dxl_emu_set_line_baud(b->emu, 1000000);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 0);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), DXL_BROADCAST_ID)), 1);
	assert_int_equal(b->frames[0].id, 2);
	dxl_emu_set_line_baud(b->emu, 57600);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 1);
	/* A new rate takes effect after the reply. */
	assert_int_equal(write1(b, 1, 8, 3), 0);
	assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 0);
	bus_free(b);
}

static void ram_writes_mid_move_keep_the_profile_and_gains_apply_at_once(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int32_t status, pos;
	int prof_done = -1;

	(void)state;
	assert_int_equal(write1(b, 1, 10, 0x04), 0);   /* time-based: 1 s move, 0.2 s ramps */
	assert_int_equal(write4(b, 1, 112, 1000), 0);
	assert_int_equal(write4(b, 1, 108, 200), 0);
	assert_int_equal(write1(b, 1, 64, 1), 0);
	assert_int_equal(write4(b, 1, 116, 1000), 0);
	for (int ms = 1; ms <= 1500 && prof_done < 0; ms++) {
		dxl_emu_step(b->emu, 0.001);
		if (ms == 500) { /* an unrelated RAM write mid-move: Position D Gain 0 */
			uint8_t zero[2] = {0, 0};

			assert_int_equal(write_n(b, 1, 80, zero, 2), 0);
		}
		dxl_emu_peek(b->emu, 1, 123, 1, &status);
		if (!(status & 0x02))
			prof_done = ms;
	}
	assert_true(prof_done >= 999 && prof_done <= 1001);
	/* a softer P gain under load: twice the deflection */
	dxl_emu_set_load(b->emu, 1, 1.0);
	for (int ms = 0; ms < 1500; ms++)
		dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, 132, 4, &pos);
	assert_true(abs(pos - 1021) <= 1);
	uint8_t gain[2] = {400 & 0xFF, 400 >> 8};

	assert_int_equal(write_n(b, 1, 84, gain, 2), 0);
	for (int ms = 0; ms < 1500; ms++)
		dxl_emu_step(b->emu, 0.001);
	dxl_emu_peek(b->emu, 1, 132, 4, &pos);
	assert_true(abs(pos - 1041) <= 1);
	bus_free(b);
}

static void current_heats_the_servo_until_it_shuts_down(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int32_t temp = 0, torque = 1, hw, hottest = 0;
	int seconds = 0;

	(void)state;
	assert_int_equal(write1(b, 1, 64, 1), 0);
	/* 6.5 N m: held at 94 % duty (below the 2 s overload), 4.7 A */
	dxl_emu_set_load(b->emu, 1, 6.5);
	for (int i = 0; i < 60000 && torque; i++) {
		dxl_emu_step(b->emu, 0.01);
		dxl_emu_peek(b->emu, 1, 146, 1, &temp);
		dxl_emu_peek(b->emu, 1, 64, 1, &torque);
		hottest = temp > hottest ? temp : hottest;
		seconds = i / 100;
	}
	/* Tripped at the Temperature Limit (80 degC), after a minute or two. */
	assert_int_equal(torque, 0);
	assert_true(hottest >= 80 && hottest <= 81);
	assert_true(seconds > 30 && seconds < 300);
	dxl_emu_peek(b->emu, 1, 70, 1, &hw);
	assert_int_equal(hw & 0x04, 0x04);
	bus_free(b);
}

/* An overload shutdown locks torque: Torque Enable = 1 is refused (Result
 * Fail, with the Alert bit) and reads back 0 until a REBOOT. */
static void torque_stays_off_during_a_shutdown_until_reboot(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	int32_t v;

	(void)state;
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 1), 0);
	dxl_emu_raise_hw_error(b->emu, 1, 0x20); /* overload */
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 1),
			 DXL_ERR_ALERT | DXL_ERR_RESULT_FAIL);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_TORQUE_ENABLE, 1, &v);
	assert_int_equal(v, 0);
	/* torque off is always allowed */
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 0), DXL_ERR_ALERT);
	xfer(b, txb, dxl_build_reboot(txb, sizeof(txb), 1));
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 1), 0);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_TORQUE_ENABLE, 1, &v);
	assert_int_equal(v, 1);
	bus_free(b);
}

static void step_ms(struct bus *b, int ms)
{
	for (int i = 0; i < ms; i++)
		dxl_emu_step(b->emu, 0.001);
}

/* Bus Watchdog 5 (100 ms): packets every 50 ms keep it quiet; 100 ms of
 * silence trips it to -1 and the servo stops; goal writes get Data Range
 * Error, and so does re-arming, until the host writes 0. */
static void the_bus_watchdog_trips_stops_and_holds_until_cleared(void **state)
{
	static const uint8_t ids[1] = {1};
	struct bus *b = bus_new(ids, 1);
	double pos, vel, pos2;
	int32_t v;

	(void)state;
	assert_int_equal(write1(b, 1, DXL_ADDR_OPERATING_MODE, 1), 0); /* velocity */
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 1), 0);
	assert_int_equal(write1(b, 1, DXL_ADDR_BUS_WATCHDOG, 5), 0);
	assert_int_equal(write4(b, 1, DXL_ADDR_GOAL_VELOCITY, 100), 0);
	for (int i = 0; i < 6; i++) {
		step_ms(b, 50);
		assert_int_equal(xfer(b, txb, dxl_build_ping(txb, sizeof(txb), 1)), 1);
	}
	dxl_emu_peek(b->emu, 1, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	assert_int_equal(v, 5);
	step_ms(b, 99);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	assert_int_equal(v, 5);
	step_ms(b, 2);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	assert_int_equal(v, 0xFF); /* -1 */
	dxl_emu_motion(b->emu, 1, &pos, &vel);
	assert_true(vel == 0.0);
	step_ms(b, 200);
	dxl_emu_motion(b->emu, 1, &pos2, &vel);
	assert_true(pos2 == pos);
	assert_int_equal(write4(b, 1, DXL_ADDR_GOAL_VELOCITY, 100), DXL_ERR_DATA_RANGE);
	assert_int_equal(write1(b, 1, DXL_ADDR_BUS_WATCHDOG, 5), DXL_ERR_DATA_RANGE);
	assert_int_equal(write1(b, 1, DXL_ADDR_BUS_WATCHDOG, 0xFF), DXL_ERR_DATA_RANGE);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_GOAL_VELOCITY, 4, &v);
	assert_int_equal(v, 0);
	assert_int_equal(write1(b, 1, DXL_ADDR_BUS_WATCHDOG, 0), 0);
	assert_int_equal(write4(b, 1, DXL_ADDR_GOAL_VELOCITY, 100), 0);
	step_ms(b, 500); /* 0: off */
	dxl_emu_motion(b->emu, 1, &pos, &vel);
	assert_true(vel > 0.0);
	bus_free(b);
}

/* In position mode the trip ends the move where the shaft is; a servo with
 * torque off is not watched at all. */
static void the_bus_watchdog_stops_a_move_and_ignores_torque_off(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct bus *b = bus_new(ids, 2);
	int32_t v, at;

	(void)state;
	assert_int_equal(write4(b, 1, DXL_ADDR_PROFILE_VELOCITY, 20), 0);
	assert_int_equal(write1(b, 1, DXL_ADDR_TORQUE_ENABLE, 1), 0);
	assert_int_equal(write1(b, 1, DXL_ADDR_BUS_WATCHDOG, 1), 0);
	assert_int_equal(write1(b, 2, DXL_ADDR_BUS_WATCHDOG, 1), 0);
	assert_int_equal(write4(b, 1, DXL_ADDR_GOAL_POSITION, 4000), 0);
	step_ms(b, 1000);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	assert_int_equal(v, 0xFF);
	dxl_emu_peek(b->emu, 2, DXL_ADDR_BUS_WATCHDOG, 1, &v);
	assert_int_equal(v, 1);
	dxl_emu_peek(b->emu, 1, DXL_ADDR_PRESENT_POSITION, 4, &at);
	assert_true(at < 1000); /* 20 ms of a slow profile, far from 4000 */
	dxl_emu_peek(b->emu, 1, DXL_ADDR_GOAL_POSITION, 4, &v);
	assert_true(v < 1000);
	bus_free(b);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(ping_answers_with_model_and_firmware),
		cmocka_unit_test(reads_return_the_table_and_refuse_undefined_addresses),
		cmocka_unit_test(writes_follow_the_access_rules),
		cmocka_unit_test(status_return_level_and_return_delay_are_honoured),
		cmocka_unit_test(a_new_id_takes_effect_after_the_reply),
		cmocka_unit_test(reg_write_waits_for_action),
		cmocka_unit_test(sync_and_bulk_reads_answer_in_list_order),
		cmocka_unit_test(fast_sync_read_is_one_frame_with_running_crcs),
		cmocka_unit_test(fast_sync_read_answers_each_servo_once),
		cmocka_unit_test(hardware_errors_alert_shut_down_and_reboot_clears),
		cmocka_unit_test(a_placed_shaft_stays_put_through_a_reboot),
		cmocka_unit_test(velocity_profile_reaches_the_goal_at_its_speed),
		cmocka_unit_test(time_based_profile_takes_the_given_time),
		cmocka_unit_test(load_torque_deflects_and_shows_as_present_current),
		cmocka_unit_test(ram_writes_mid_move_keep_the_profile_and_gains_apply_at_once),
		cmocka_unit_test(injected_faults_do_what_they_say),
		cmocka_unit_test(a_servo_at_another_rate_hears_nothing),
		cmocka_unit_test(current_heats_the_servo_until_it_shuts_down),
		cmocka_unit_test(torque_stays_off_during_a_shutdown_until_reboot),
		cmocka_unit_test(the_bus_watchdog_trips_stops_and_holds_until_cleared),
		cmocka_unit_test(the_bus_watchdog_stops_a_move_and_ignores_torque_off),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * A split sync read's late replies, scripted byte for byte: this test holds
 * the master side of the pty the bus runs on and writes each servo's status
 * itself, between the bus calls, so where a late reply lands (between a
 * finish and the next begin, or inside the next finish) is the script's,
 * not the scheduler's. No thread, no timing: the margin (2 s) makes the
 * bus's quiet window far longer than the test, so what lets a suspect
 * servo back in can only be its late reply being recognised.
 *
 * Bytes written to a pty's master reach the slave through the kernel's
 * flip buffer, a moment later: every write is followed by a bounded wait
 * until the slave's input queue (FIONREAD on a second descriptor of it,
 * which reads nothing) holds them.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_time.h"
#include "aalr_tty.h"
#include "dxl.h"

#define MARGIN_US 2000000u
#define WAIT_NS 2000000000LL /* any one wait for the pty, bounded */
#define LEN 4u

struct rig {
	int master, peek;
	char slave[64];
	struct dxl_bus *bus;
};

static int rig_open(void **state)
{
	struct rig *r = calloc(1, sizeof(*r));
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	if (!r)
		return -1;
	r->master = aalr_tty_open_pty(r->slave, sizeof(r->slave));
	if (r->master < 0) {
		free(r);
		return -1;
	}
	cfg.path = r->slave;
	if (dxl_bus_open(&r->bus, &cfg, NULL, err, sizeof(err)) != 0) {
		print_error("dxl_bus_open %s: %s\n", r->slave, err);
		close(r->master);
		free(r);
		return -1;
	}
	r->peek = open(r->slave, O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
	if (r->peek < 0) {
		dxl_bus_close(r->bus);
		close(r->master);
		free(r);
		return -1;
	}
	dxl_bus_set_timing(r->bus, 0, MARGIN_US);
	*state = r;
	return 0;
}

static int rig_close(void **state)
{
	struct rig *r = *state;

	dxl_bus_close(r->bus);
	close(r->peek);
	close(r->master);
	free(r);
	return 0;
}

/* How many bytes the slave side holds, unread. */
static int queued(struct rig *r)
{
	int n = 0;

	assert_int_equal(ioctl(r->peek, FIONREAD, &n), 0);
	return n;
}

/* Everything the bus sent so far, read off the master and dropped; its
 * byte count. Bounded: the bus's writes are done when its call returned. */
static size_t drain_instructions(struct rig *r)
{
	int64_t give_up = aalr_mono_ns() + WAIT_NS / 10;
	uint8_t buf[DXL_MAX_FRAME];
	size_t total = 0;

	while (aalr_mono_ns() < give_up) {
		struct pollfd p = {.fd = r->master, .events = POLLIN};
		ssize_t n;

		if (poll(&p, 1, 10) <= 0)
			continue;
		n = read(r->master, buf, sizeof(buf));
		if (n > 0)
			total += (size_t)n;
	}
	return total;
}

/* A status packet from @id carrying the 4 bytes of @value, written on the
 * line; returns its size once the bus's side holds it. */
static int reply(struct rig *r, uint8_t id, uint32_t value)
{
	uint8_t params[1 + LEN], frame[32];
	int before = queued(r), n;
	int64_t give_up = aalr_mono_ns() + WAIT_NS;

	params[0] = 0;
	dxl_put_u32(params + 1, value);
	n = dxl_build(frame, sizeof(frame), id, DXL_INST_STATUS, params, sizeof(params));
	assert_true(n > 0);
	assert_int_equal(write(r->master, frame, (size_t)n), n);
	while (queued(r) < before + n) {
		assert_true(aalr_mono_ns() < give_up);
		nanosleep(&(struct timespec){.tv_nsec = 1000000}, NULL);
	}
	return n;
}

/* One round's request, of @want servos: begin, then its instruction read
 * off the line. */
static void request(struct rig *r, const uint8_t *ids, size_t n, int want)
{
	assert_int_equal(dxl_bus_sync_read_begin(r->bus, DXL_ADDR_PRESENT_POSITION, LEN, ids, n),
			 want);
	if (want > 0)
		assert_true(drain_instructions(r) > 0);
}

/* Round one: IDs 1 and 2 asked, only 1 answers before the finish (which
 * may not wait): 2 timed out, suspect, its reply still on its way. */
static void id_2_misses_its_slot(struct rig *r, const uint8_t *ids)
{
	uint8_t out[2 * LEN];
	int res[2] = {1, 1};

	request(r, ids, 2, 2);
	reply(r, 1, 1111);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 1);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], -ETIMEDOUT);
	assert_int_equal(dxl_get_u32(out), 1111);
	assert_int_equal(dxl_bus_servo(r->bus, 2)->late, 0);
}

static void a_late_reply_between_finish_and_begin_lets_its_servo_back_in(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct rig *r = *state;
	uint8_t goals[2 * LEN] = {0};
	int late_bytes;

	id_2_misses_its_slot(r, ids);
	/* Its late reply comes while the cycle writes its goals. */
	late_bytes = reply(r, 2, 2222);
	assert_int_equal(dxl_bus_sync_write(r->bus, DXL_ADDR_GOAL_POSITION, LEN, ids, goals, 2), 0);
	/* A write waits for no reply and left it queued; the next begin
	 * recognises it and asks ID 2 again at once (before: the write's
	 * flush threw it away, and ID 2 stayed out for the whole window). */
	assert_int_equal(queued(r), late_bytes);
	request(r, ids, 2, 2);
	assert_int_equal(dxl_bus_servo(r->bus, 2)->late, 1);
	assert_int_equal(dxl_bus_servo(r->bus, 2)->timeouts, 1);
}

static void a_late_reply_inside_the_next_finish_lets_its_servo_back_in(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct rig *r = *state;
	uint8_t out[2 * LEN] = {0xAA, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA, 0xAA};
	int res[2] = {1, 1};

	id_2_misses_its_slot(r, ids);
	/* Nothing has come from ID 2: it is left out of round two. */
	request(r, ids, 2, 1);
	/* Its late reply lands in round two's finish, before ID 1's answer. */
	reply(r, 2, 2222);
	reply(r, 1, 1112);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 1);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], -EAGAIN);
	assert_int_equal(dxl_get_u32(out), 1112);
	/* Not taken for data: its slot is as it was. */
	assert_int_equal(dxl_get_u32(out + LEN), 0xAAAAAAAAu);
	/* It was ID 2's one outstanding reply: counted late, and ID 2 asked
	 * again in round three (before: taken for a stray, ID 2 distrusted
	 * again and the quiet window restarted for every suspect). */
	assert_int_equal(dxl_bus_servo(r->bus, 2)->late, 1);
	request(r, ids, 2, 2);
	reply(r, 1, 1113);
	reply(r, 2, 2223);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 2);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], 0);
	assert_int_equal(dxl_get_u32(out + LEN), 2223);
}

static void a_status_from_an_id_not_suspect_still_restarts_the_doubt(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct rig *r = *state;
	uint8_t out[2 * LEN];
	int res[2] = {1, 1};

	id_2_misses_its_slot(r, ids);
	request(r, ids, 2, 1);
	/* ID 3 was never asked: its status is another device's, not ID 2's
	 * late reply, and lets no one back in. */
	reply(r, 3, 3333);
	reply(r, 1, 1112);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 1);
	assert_int_equal(res[1], -EAGAIN);
	assert_int_equal(dxl_bus_servo(r->bus, 2)->late, 0);
	request(r, ids, 2, 1);
	assert_int_equal(dxl_bus_sync_read_finish(r->bus, 1, out, res), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			a_late_reply_between_finish_and_begin_lets_its_servo_back_in, rig_open,
			rig_close),
		cmocka_unit_test_setup_teardown(
			a_late_reply_inside_the_next_finish_lets_its_servo_back_in, rig_open,
			rig_close),
		cmocka_unit_test_setup_teardown(
			a_status_from_an_id_not_suspect_still_restarts_the_doubt, rig_open,
			rig_close),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

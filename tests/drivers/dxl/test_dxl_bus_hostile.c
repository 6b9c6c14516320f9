/* SPDX-License-Identifier: MIT */
/*
 * The bus against a scripted hostile servo: the bus runs on the slave side
 * of a pty this test opens, and a responder thread on the master side reads
 * each instruction and answers as the test's script says: some servos
 * silent, replies out of order, a bad CRC on one slot, replies late by a
 * set time, or a flood of garbage. What the emulator's fault switches
 * cannot do, this can.
 *
 * Every wait is bounded: the responder polls in 10 ms steps and checks its
 * stop flag, and the teardown (which cmocka runs after a failed assertion
 * too) stops and joins it.
 */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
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

/* Correctness, not timing: the bus's margin, and how late a late reply is
 * (just after the bus gave up on it, and well inside the quiet window
 * that follows: the scheduling slack of a loaded machine is on both
 * sides). */
#define MARGIN_US 200000u
/* The flood test's margin, and how many reply windows the bus waits at
 * most for a quiet line (QUIET_MAX_WINDOWS in dxl_bus.c). */
#define FLOOD_MARGIN_US 2000u
#define QUIET_WINDOWS 4
#define LATE_NS (((int64_t)MARGIN_US + 3000) * 1000)

enum script {
	ANSWER_ALL,       /* every servo of table_ids answers, in list order */
	REVERSED,         /* sync read replies in reverse order */
	BAD_CRC_FIRST,    /* the first sync read reply has a bad CRC */
	LATE_ONE,         /* request number late_at (from 0) is answered LATE_NS late */
	FLOOD,            /* garbage, as fast as the line takes it */
};

struct hostile {
	int master;
	char slave[64];
	struct dxl_bus *bus;
	pthread_t thread;
	bool started;
	atomic_bool stop;
	atomic_int script;
	atomic_int late_at;
	atomic_llong late_ns;  /* LATE_ONE: how late the late one is */
	atomic_llong delay_ns; /* LATE_ONE: how long the others take */
	atomic_int requests; /* instructions seen */
	pthread_mutex_t lock; /* the table, which writes change */
	bool present[256];   /* IDs that answer */
	uint8_t table[DXL_TABLE_END + 8];
};

/* Register @addr of the hostile servo before anything writes it. */
static uint8_t table_value(unsigned addr)
{
	return (uint8_t)(addr * 7u + 3u);
}

/* Register @addr as the servo has it now. */
static uint8_t cell(struct hostile *h, unsigned addr)
{
	uint8_t v;

	pthread_mutex_lock(&h->lock);
	v = h->table[addr];
	pthread_mutex_unlock(&h->lock);
	return v;
}

static void put_all(struct hostile *h, const uint8_t *buf, size_t n)
{
	size_t done = 0;

	while (done < n && !atomic_load(&h->stop)) {
		struct pollfd p = {.fd = h->master, .events = POLLOUT};
		ssize_t w;

		if (poll(&p, 1, 10) <= 0)
			continue;
		w = write(h->master, buf + done, n - done);
		if (w > 0)
			done += (size_t)w;
	}
}

/* A status packet from @id: error byte 0 and @len bytes of @data, into @buf. */
static size_t status(uint8_t *buf, size_t cap, uint8_t id, const uint8_t *data, size_t len)
{
	uint8_t params[DXL_BUS_MAX_READ + 1];
	int n;

	params[0] = 0;
	if (len)
		memcpy(params + 1, data, len);
	n = dxl_build(buf, cap, id, DXL_INST_STATUS, params, len + 1);
	return n > 0 ? (size_t)n : 0;
}

/* Sleep until @t_ns or the stop flag. */
static void sleep_until(struct hostile *h, int64_t t_ns)
{
	while (!atomic_load(&h->stop) && aalr_mono_ns() < t_ns) {
		int64_t left = t_ns - aalr_mono_ns();
		struct timespec ts = {0, left > 10000000 ? 10000000 : (left > 0 ? left : 0)};

		nanosleep(&ts, NULL);
	}
}

/* Answer one instruction @req that arrived at @t_ns, as the script says. */
static void answer(struct hostile *h, const struct dxl_frame *req, int64_t t_ns)
{
	uint8_t out[4 * DXL_MAX_FRAME];
	size_t n = 0;
	int k = atomic_fetch_add(&h->requests, 1);
	enum script sc = atomic_load(&h->script);

	if (sc == LATE_ONE)
		sleep_until(h, t_ns + (k == atomic_load(&h->late_at) ? atomic_load(&h->late_ns)
								    : atomic_load(&h->delay_ns)));
	switch (req->inst) {
	case DXL_INST_PING:
		if (h->present[req->id])
			n = status(out, sizeof(out), req->id, (const uint8_t[]){0x9C, 0x04, 46}, 3);
		break;
	case DXL_INST_READ: {
		uint16_t addr = dxl_get_u16(req->params), len = dxl_get_u16(req->params + 2);

		if (h->present[req->id] && addr + len <= DXL_TABLE_END)
			n = status(out, sizeof(out), req->id, h->table + addr, len);
		break;
	}
	case DXL_INST_WRITE: {
		uint16_t addr = dxl_get_u16(req->params);
		size_t len = req->nparams - 2u;

		if (h->present[req->id] && addr + len <= DXL_TABLE_END) {
			pthread_mutex_lock(&h->lock);
			memcpy(h->table + addr, req->params + 2, len);
			pthread_mutex_unlock(&h->lock);
			n = status(out, sizeof(out), req->id, NULL, 0);
		}
		break;
	}
	case DXL_INST_REBOOT:
		if (h->present[req->id])
			n = status(out, sizeof(out), req->id, NULL, 0);
		break;
	case DXL_INST_SYNC_READ: {
		uint16_t addr = dxl_get_u16(req->params), len = dxl_get_u16(req->params + 2);
		size_t nid = req->nparams - 4u;

		for (size_t i = 0; i < nid; i++) {
			uint8_t id = req->params[4 + (sc == REVERSED ? nid - 1 - i : i)];
			size_t m;

			if (!h->present[id] || addr + len > DXL_TABLE_END)
				continue;
			m = status(out + n, sizeof(out) - n, id, h->table + addr, len);
			if (sc == BAD_CRC_FIRST && i == 0)
				out[n + m - 1] ^= 0xFF;
			n += m;
		}
		break;
	}
	default:
		break;
	}
	/* All of a sync read's replies in one write: the bus gets them in
	 * one read, as from a USB adapter. */
	put_all(h, out, n);
}

static void *responder(void *arg)
{
	struct hostile *h = arg;
	struct dxl_parser p;
	uint8_t buf[DXL_MAX_FRAME];
	struct sched_param sp = {.sched_priority = 10};

	/* On time means on time, on a loaded machine too (best effort); a
	 * flood must not starve the bus it floods, nor the kernel's tty work. */
	if (atomic_load(&h->script) != FLOOD)
		(void)pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
	dxl_parser_reset(&p);
	while (!atomic_load(&h->stop)) {
		struct pollfd pf = {.fd = h->master, .events = POLLIN};
		ssize_t r;
		size_t off = 0;

		if (atomic_load(&h->script) == FLOOD) {
			memset(buf, 0xAA, sizeof(buf));
			put_all(h, buf, sizeof(buf));
			continue;
		}
		if (poll(&pf, 1, 10) <= 0)
			continue;
		r = read(h->master, buf, sizeof(buf));
		if (r <= 0)
			continue;
		while (off < (size_t)r) {
			struct dxl_frame f;
			bool got = false;
			int64_t t = aalr_mono_ns();

			off += dxl_parser_feed(&p, buf + off, (size_t)r - off, &f, &got);
			if (got)
				answer(h, &f, t);
		}
	}
	return NULL;
}

static int hostile_open(void **state)
{
	struct hostile *h = calloc(1, sizeof(*h));
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	if (!h)
		return -1;
	for (unsigned a = 0; a < sizeof(h->table); a++)
		h->table[a] = table_value(a);
	h->table[DXL_ADDR_HARDWARE_ERROR_STATUS] = 0;
	pthread_mutex_init(&h->lock, NULL);
	atomic_store(&h->late_ns, LATE_NS);
	h->master = aalr_tty_open_pty(h->slave, sizeof(h->slave));
	if (h->master < 0) {
		free(h);
		return -1;
	}
	cfg.path = h->slave;
	if (dxl_bus_open(&h->bus, &cfg, NULL, err, sizeof(err)) != 0) {
		print_error("dxl_bus_open %s: %s\n", h->slave, err);
		close(h->master);
		free(h);
		return -1;
	}
	dxl_bus_set_timing(h->bus, 0, MARGIN_US);
	*state = h;
	return 0;
}

static int hostile_close(void **state)
{
	struct hostile *h = *state;

	atomic_store(&h->stop, true);
	if (h->started)
		pthread_join(h->thread, NULL);
	dxl_bus_close(h->bus);
	close(h->master);
	pthread_mutex_destroy(&h->lock);
	free(h);
	return 0;
}

/* Start answering, as @sc says, for the IDs in @ids. */
static void hostile_run(struct hostile *h, enum script sc, const uint8_t *ids, size_t n)
{
	for (size_t i = 0; i < n; i++)
		h->present[ids[i]] = true;
	atomic_store(&h->script, sc);
	assert_int_equal(pthread_create(&h->thread, NULL, responder, h), 0);
	h->started = true;
}

static void a_silent_first_slot_costs_only_that_servo(void **state)
{
	static const uint8_t only2[1] = {2}, ids12[2] = {1, 2}, ids21[2] = {2, 1};
	struct hostile *h = *state;
	uint8_t out[8];
	int res[2];

	hostile_run(h, ANSWER_ALL, only2, 1);
	for (int i = 0; i < 5; i++) {
		memset(out, 0, sizeof(out));
		assert_int_equal(dxl_bus_sync_read(h->bus, 132, 4, ids12, 2, out, res), 1);
		assert_int_equal(res[0], -ETIMEDOUT);
		assert_int_equal(res[1], 0);
		assert_memory_equal(out + 4, h->table + 132, 4);
		assert_int_equal(dxl_bus_sync_read(h->bus, 132, 4, ids21, 2, out, res), 1);
		assert_int_equal(res[0], 0);
		assert_int_equal(res[1], -ETIMEDOUT);
		assert_memory_equal(out, h->table + 132, 4);
	}
	assert_int_equal(dxl_bus_servo(h->bus, 2)->rx, 10);
	assert_int_equal(dxl_bus_servo(h->bus, 2)->errors, 0);
	assert_int_equal(dxl_bus_servo(h->bus, 1)->timeouts, 10);
	assert_int_equal(dxl_bus_servo(h->bus, 1)->tx, 10);
}

static void replies_in_any_order_and_with_gaps_land_in_their_slots(void **state)
{
	static const uint8_t present[3] = {1, 3, 4}, ids[4] = {1, 2, 3, 4};
	struct hostile *h = *state;
	uint8_t out[16] = {0};
	int res[4];

	hostile_run(h, REVERSED, present, 3);
	assert_int_equal(dxl_bus_sync_read(h->bus, 126, 4, ids, 4, out, res), 3);
	assert_int_equal(res[0], 0);
	assert_int_equal(res[1], -ETIMEDOUT);
	assert_int_equal(res[2], 0);
	assert_int_equal(res[3], 0);
	assert_memory_equal(out, h->table + 126, 4);
	assert_memory_equal(out + 8, h->table + 126, 4);
	assert_memory_equal(out + 12, h->table + 126, 4);
	for (int i = 0; i < 4; i++)
		assert_int_equal(out[4 + i], 0); /* the silent slot is left alone */
	assert_int_equal(dxl_bus_servo(h->bus, 2)->timeouts, 1);
	assert_int_equal(dxl_bus_servo(h->bus, 4)->errors, 0);
}

static void a_bad_crc_in_one_slot_fails_only_that_servo_and_counts_as_a_crc_error(void **state)
{
	static const uint8_t ids[2] = {1, 2};
	struct hostile *h = *state;
	uint8_t out[8] = {0};
	int res[2];

	hostile_run(h, BAD_CRC_FIRST, ids, 2);
	assert_int_equal(dxl_bus_sync_read(h->bus, 132, 4, ids, 2, out, res), 1);
	assert_int_equal(res[0], -EIO);
	assert_int_equal(res[1], 0);
	assert_memory_equal(out + 4, h->table + 132, 4);
	assert_int_equal(dxl_bus_servo(h->bus, 1)->crc_errors, 1);
	assert_int_equal(dxl_bus_servo(h->bus, 1)->timeouts, 0);
	assert_int_equal(dxl_bus_servo(h->bus, 2)->errors, 0);
	assert_int_equal(dxl_bus_servo(h->bus, 2)->rx, 1);
}

/* One step of the transaction sequence: a 1-byte read at @addr, or (when
 * @write) a 1-byte write of @value there. */
struct step {
	uint16_t addr;
	bool write;
	uint8_t value;
};

static void a_late_reply_never_lands_in_the_next_register(void **state)
{
	/* Same ID, same length: only the timing tells the replies apart. */
	static const struct step seq[] = {
		{DXL_ADDR_TORQUE_ENABLE, false, 0}, {DXL_ADDR_BAUD_RATE, false, 0},
		{DXL_ADDR_SHUTDOWN, true, 0x15},    {DXL_ADDR_RETURN_DELAY_TIME, false, 0},
		{DXL_ADDR_SHUTDOWN, false, 0},      {DXL_ADDR_OPERATING_MODE, false, 0},
	};
	static const uint8_t id1[1] = {1};
	const size_t nseq = sizeof(seq) / sizeof(seq[0]);
	struct hostile *h = *state;
	int good = 0;

	hostile_run(h, LATE_ONE, id1, 1);
	/* Round r answers its step r late (round nseq: none late). */
	for (size_t r = 0; r <= nseq; r++) {
		atomic_store(&h->late_at, atomic_load(&h->requests) + (int)r);
		for (size_t i = 0; i < nseq; i++) {
			uint8_t v = 0xEE;
			int ret;

			if (seq[i].write) {
				ret = dxl_bus_write(h->bus, 1, seq[i].addr, &seq[i].value, 1);
				if (ret != 0)
					assert_int_equal(ret, -ETIMEDOUT);
				continue;
			}
			ret = dxl_bus_read(h->bus, 1, seq[i].addr, 1, &v);
			/* Its own value, or no value at all. */
			if (ret != 0)
				assert_int_equal(ret, -ETIMEDOUT);
			if (ret == 0) {
				uint8_t want = seq[i].addr == DXL_ADDR_SHUTDOWN ? 0x15
									 : table_value(seq[i].addr);

				assert_int_equal(v, want);
				good++;
			}
		}
	}
	assert_true(good > 0);
}

static void recovery_from_a_slowly_booting_servo_reads_nothing_one_off(void **state)
{
	static const uint8_t id1[1] = {1};
	struct dxl_setting settings[2] = {{DXL_ADDR_RETURN_DELAY_TIME, 1, 0},
					  {DXL_ADDR_SHUTDOWN, 1, 0x14}};
	struct hostile *h = *state;
	uint8_t v = 0;

	hostile_run(h, LATE_ONE, id1, 1);
	/* Request 0 is the REBOOT, 1 the first ping: answered late, as by a
	 * servo still booting, and every reply takes a while (within the
	 * deadline): a late reply taken for the next request would shift
	 * every later one by one. */
	atomic_store(&h->late_at, 1);
	atomic_store(&h->delay_ns, 5000000);
	/* Past the first ping's deadline and recover's 10 ms pause: inside
	 * the second ping's window. */
	atomic_store(&h->late_ns, ((int64_t)MARGIN_US + 18000) * 1000);
	assert_int_equal(dxl_bus_recover(h->bus, 1, settings, 2), 0);
	assert_int_equal(cell(h, DXL_ADDR_RETURN_DELAY_TIME), 0);
	assert_int_equal(cell(h, DXL_ADDR_SHUTDOWN), 0x14);
	assert_int_equal(dxl_bus_read(h->bus, 1, DXL_ADDR_BAUD_RATE, 1, &v), 0);
	assert_int_equal(v, table_value(DXL_ADDR_BAUD_RATE));
}

static void a_flood_of_garbage_cannot_hold_a_read_past_its_deadline(void **state)
{
	static const uint8_t id1[1] = {1};
	struct hostile *h = *state;
	int64_t worst = 0;
	uint8_t v[4];

	/* A short deadline, so that the flood outlasts it many times over. */
	dxl_bus_set_timing(h->bus, 0, FLOOD_MARGIN_US);
	hostile_run(h, FLOOD, id1, 1);
	for (int i = 0; i < 20; i++) {
		int64_t t0 = aalr_mono_ns(), took;

		/* The first read times out on its deadline; the later ones
		 * find the line never quiet and give up after their windows. */
		assert_int_equal(dxl_bus_read(h->bus, 1, 132, 4, v), -ETIMEDOUT);
		took = aalr_mono_ns() - t0;
		worst = took > worst ? took : worst;
	}
	print_message("flood: the slowest of 20 reads took %.1f ms\n", worst / 1e6);
	/* A bound on correctness, not timing: each read is due after its
	 * deadline (about the margin) or the quiet windows the line never
	 * gave, about 10 ms; a loaded 2-core machine (ASan, parallel suites)
	 * has been seen to add 230 ms, so the bound is 2 s: it catches a read
	 * held by the flood, not a slow one. The figure above is the measure. */
	assert_true(worst < (QUIET_WINDOWS + 1) * (int64_t)FLOOD_MARGIN_US * 1000 + 2000000000);
}

int main(void)
{
#define T(f) cmocka_unit_test_setup_teardown(f, hostile_open, hostile_close)
	const struct CMUnitTest tests[] = {
		T(a_silent_first_slot_costs_only_that_servo),
		T(replies_in_any_order_and_with_gaps_land_in_their_slots),
		T(a_bad_crc_in_one_slot_fails_only_that_servo_and_counts_as_a_crc_error),
		T(a_late_reply_never_lands_in_the_next_register),
		T(recovery_from_a_slowly_booting_servo_reads_nothing_one_off),
		T(a_flood_of_garbage_cannot_hold_a_read_past_its_deadline),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

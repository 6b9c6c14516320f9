/* SPDX-License-Identifier: MIT */
/* The ring between two threads: lossless and lossy streams, single and batch
 * operations. Also the TSan check of the ring's memory ordering. */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "aalr_ring.h"
#include "aalr_seq.h"

#define RECORDS 1000000u

struct rec {
	uint64_t seq;
	uint64_t check; /* a function of seq: a torn or stale slot shows */
	uint64_t pad[2];
};

static uint64_t check_of(uint64_t seq)
{
	return seq * 0x9E3779B97F4A7C15ull ^ 0x5555;
}

struct shared_run {
	void *mem;
	size_t size;
	int lossless;
	int batch;
	uint64_t produced;
	int attach_ret;
	_Atomic int done; /* set by the producer after its last push */
};

static void *producer(void *arg)
{
	struct shared_run *run = arg;
	struct aalr_ring r;
	struct rec batch[7];
	uint64_t seq = 0;

	/* No cmocka asserts off the main thread: report, let main assert. */
	run->attach_ret = aalr_ring_attach(&r, run->mem, run->size, AALR_RING_PRODUCER,
					   sizeof(struct rec), 0);
	while (run->attach_ret == 0 && seq < RECORDS) {
		uint32_t n = run->batch ? 1 + seq % 7 : 1;

		if (n > RECORDS - seq)
			n = (uint32_t)(RECORDS - seq);
		if (run->lossless) {
			while (aalr_ring_space(&r) < (int)n)
				sched_yield();
		}
		for (uint32_t i = 0; i < n; i++)
			batch[i] = (struct rec){seq + i, check_of(seq + i), {0, 0}};
		if (n == 1)
			(void)aalr_ring_push(&r, batch, sizeof(batch[0]));
		else
			(void)aalr_ring_push_n(&r, batch, n, sizeof(batch[0]));
		seq += n;
	}
	run->produced = seq;
	atomic_store_explicit(&run->done, 1, memory_order_release);
	return NULL;
}

/* The logger's way: peek a batch, release it later, in two steps. */
static int peek_then_release(struct aalr_ring *cons, struct rec *out, uint32_t *held)
{
	int n = aalr_ring_peek_n(cons, *held, out, 16, sizeof(out[0]));

	if (n < 0)
		return n;
	*held += (uint32_t)n;
	/* Release all but the last few peeked: their slots stay ours meanwhile,
	 * and the producer must not overwrite them. */
	if (*held > 8) {
		assert_int_equal(aalr_ring_release(cons, *held - 8), 0);
		*held = 8;
	}
	if (n == 0 && *held) {
		assert_int_equal(aalr_ring_release(cons, *held), 0);
		*held = 0;
	}
	return n;
}

static void run_stream(int lossless, int batch, uint32_t capacity)
{
	uint32_t held = 0;
	struct shared_run run = {0};
	struct aalr_ring_config cfg = {capacity, sizeof(struct rec), 0};
	struct aalr_ring cons;
	struct aalr_ring_stats st;
	struct aalr_seq t;
	struct rec out[16];
	pthread_t th;
	int last_pass = 0;

	run.size = aalr_ring_footprint(capacity, sizeof(struct rec));
	run.mem = aligned_alloc(128, (run.size + 127) / 128 * 128);
	run.lossless = lossless;
	run.batch = batch;
	assert_int_equal(aalr_ring_init(run.mem, run.size, &cfg), 0);
	assert_int_equal(aalr_ring_attach(&cons, run.mem, run.size, AALR_RING_CONSUMER,
					  sizeof(struct rec), capacity), 0);
	aalr_seq_reset(&t, 0);
	assert_int_equal(pthread_create(&th, NULL, producer, &run), 0);
	for (;;) {
		int n = batch == 2 ? peek_then_release(&cons, out, &held)
			: batch ? aalr_ring_pop_n(&cons, out, 16, sizeof(out[0]))
			      : (aalr_ring_pop(&cons, out, sizeof(out[0])) == 0 ? 1 : 0);

		assert_true(n >= 0);
		for (int i = 0; i < n; i++) {
			assert_int_equal(out[i].check, check_of(out[i].seq));
			assert_true(aalr_seq_observe(&t, out[i].seq, NULL) >= 0);
		}
		if (n == 0 && held == 0) {
			/* Empty after the producer finished: everything is in. */
			if (last_pass)
				break;
			last_pass = atomic_load_explicit(&run.done, memory_order_acquire);
			sched_yield();
		}
	}
	pthread_join(th, NULL);
	assert_int_equal(run.attach_ret, 0);
	aalr_ring_stats(&cons, &st);
	assert_int_equal(run.produced, RECORDS);
	assert_int_equal(st.corrupt_prod + st.corrupt_cons, 0);
	if (lossless) {
		assert_int_equal(st.drops, 0);
		assert_int_equal(t.received, RECORDS);
		assert_int_equal(t.lost, 0);
	} else {
		/* Lost in the middle = dropped; lost at the end never shows as a
		 * gap, so account for it from the last sequence received. */
		assert_int_equal(t.lost + (RECORDS - t.next), st.drops);
		assert_int_equal(t.received + st.drops, RECORDS);
	}
	assert_int_equal(t.stale, 0);
	free(run.mem);
}

static void lossless_single_records_arrive_in_order(void **state)
{
	(void)state;
	run_stream(1, 0, 1024);
}

static void lossless_batches_arrive_in_order(void **state)
{
	(void)state;
	run_stream(1, 1, 64);
}

static void lossless_peeks_and_releases_arrive_in_order_and_intact(void **state)
{
	(void)state;
	run_stream(1, 2, 32);
}

static void lossy_peeks_and_releases_lose_exactly_the_drops(void **state)
{
	(void)state;
	run_stream(0, 2, 32);
}

static void lossy_stream_loses_exactly_the_drops(void **state)
{
	(void)state;
	run_stream(0, 0, 16);
}

static void lossy_batches_lose_exactly_the_drops(void **state)
{
	(void)state;
	run_stream(0, 1, 16);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(lossless_single_records_arrive_in_order),
		cmocka_unit_test(lossless_batches_arrive_in_order),
		cmocka_unit_test(lossless_peeks_and_releases_arrive_in_order_and_intact),
		cmocka_unit_test(lossy_peeks_and_releases_lose_exactly_the_drops),
		cmocka_unit_test(lossy_stream_loses_exactly_the_drops),
		cmocka_unit_test(lossy_batches_lose_exactly_the_drops),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* Single-threaded behaviour of the SPSC ring: edges, wrap, batches, drops,
 * hostile shared memory. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "aalr_ring.h"
#include "aalr_seq.h"
#include "ring_layout.h"

struct rec {
	uint64_t seq;
	uint64_t value;
};

struct fixture {
	void *mem;
	size_t size;
	struct aalr_ring prod;
	struct aalr_ring cons;
};

static struct fixture *make(uint32_t capacity, uint32_t record_size, uint32_t initial)
{
	struct fixture *f = calloc(1, sizeof(*f));
	struct aalr_ring_config cfg = {capacity, record_size, initial};

	assert_non_null(f);
	f->size = aalr_ring_footprint(capacity, record_size);
	assert_true(f->size > 0);
	f->mem = aligned_alloc(128, (f->size + 127) / 128 * 128);
	assert_non_null(f->mem);
	assert_int_equal(aalr_ring_init(f->mem, f->size, &cfg), 0);
	assert_int_equal(aalr_ring_attach(&f->prod, f->mem, f->size, AALR_RING_PRODUCER,
					  record_size, capacity), 0);
	assert_int_equal(aalr_ring_attach(&f->cons, f->mem, f->size, AALR_RING_CONSUMER,
					  record_size, capacity), 0);
	return f;
}

static void drop(struct fixture *f)
{
	free(f->mem);
	free(f);
}

static struct ring_shared *shared(struct fixture *f)
{
	return f->mem;
}

static void footprint_rejects_bad_geometry(void **state)
{
	(void)state;
	assert_int_equal(aalr_ring_footprint(0, 16), 0);
	assert_int_equal(aalr_ring_footprint(1, 16), 0);
	assert_int_equal(aalr_ring_footprint(3, 16), 0);
	assert_int_equal(aalr_ring_footprint(1000, 16), 0);
	assert_int_equal(aalr_ring_footprint(AALR_RING_MAX_CAPACITY * 2, 16), 0);
	assert_int_equal(aalr_ring_footprint(4, 0), 0);
	assert_int_equal(aalr_ring_footprint(4, 12), 0);
	assert_int_equal(aalr_ring_footprint(4, AALR_RING_MAX_RECORD + 8), 0);
	assert_int_equal(aalr_ring_footprint(4, 16), sizeof(struct ring_shared) + 64);
}

static void init_rejects_small_or_misaligned_memory(void **state)
{
	struct aalr_ring_config cfg = {8, 16, 0};
	size_t need = aalr_ring_footprint(8, 16);
	unsigned char *mem = aligned_alloc(128, need + 128);

	(void)state;
	assert_int_equal(aalr_ring_init(mem, need - 1, &cfg), -ENOSPC);
	assert_int_equal(aalr_ring_init(mem + 8, need, &cfg), -EINVAL);
	cfg.capacity = 6;
	assert_int_equal(aalr_ring_init(mem, need, &cfg), -EINVAL);
	free(mem);
}

static void attach_validates_the_shared_header(void **state)
{
	struct fixture *f = make(8, 16, 0);
	struct aalr_ring r;

	(void)state;
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 32, 0),
			 -EMSGSIZE);
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 0, 16),
			 -EMSGSIZE);
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size - 1, AALR_RING_CONSUMER, 0, 0),
			 -EMSGSIZE);
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, 7, 0, 0), -EINVAL);

	shared(f)->version = 2;
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 0, 0),
			 -EPROTONOSUPPORT);
	shared(f)->version = RING_VERSION;

	shared(f)->geom.capacity = 12;
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 0, 0),
			 -EBADMSG);
	shared(f)->geom.capacity = 8;

	atomic_store(&shared(f)->tail, 9);
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 0, 0),
			 -EPROTO);
	atomic_store(&shared(f)->tail, 0);

	shared(f)->magic ^= 1;
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_CONSUMER, 0, 0),
			 -EBADMSG);
	shared(f)->magic ^= 1;
	assert_int_equal(aalr_ring_attach(&r, f->mem, f->size, AALR_RING_OBSERVER, 16, 8), 0);
	drop(f);
}

static void pop_returns_eagain_when_empty(void **state)
{
	struct fixture *f = make(4, 16, 0);
	struct rec out[4];

	(void)state;
	assert_int_equal(aalr_ring_pop(&f->cons, out, sizeof(out[0])), -EAGAIN);
	assert_int_equal(aalr_ring_pop_n(&f->cons, out, 4, sizeof(out[0])), 0);
	assert_int_equal(aalr_ring_count(&f->cons), 0);
	assert_int_equal(aalr_ring_space(&f->prod), 4);
	drop(f);
}

static void push_returns_eagain_when_full_and_counts_one_drop(void **state)
{
	struct fixture *f = make(4, 16, 0);
	struct aalr_ring_stats st;
	struct rec r = {0, 0}, out;

	(void)state;
	for (uint64_t i = 0; i < 4; i++) {
		r.seq = i;
		assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	}
	assert_int_equal(aalr_ring_count(&f->prod), 4);
	assert_int_equal(aalr_ring_space(&f->prod), 0);
	r.seq = 4;
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), -EAGAIN);
	aalr_ring_stats(&f->cons, &st);
	assert_int_equal(st.drops, 1);
	assert_int_equal(st.count, 4);

	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), 0);
	assert_int_equal(out.seq, 0);
	r.seq = 5;
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	for (uint64_t want = 1; want <= 5; want++) {
		if (want == 4)
			continue;
		assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), 0);
		assert_int_equal(out.seq, want);
	}
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EAGAIN);
	aalr_ring_stats(&f->prod, &st);
	assert_int_equal(st.drops, 1);
	assert_int_equal(st.corrupt_prod + st.corrupt_cons, 0);
	drop(f);
}

/* Indices start 3 below 2^32 and run through the wrap many times. */
static void indices_wrap_past_uint32_max_in_order(void **state)
{
	struct fixture *f = make(4, 16, UINT32_MAX - 2);
	struct rec r = {0, 0}, out;
	uint64_t next_in = 0, next_out = 0;

	(void)state;
	for (int round = 0; round < 50; round++) {
		int burst = 1 + round % 4;

		for (int i = 0; i < burst; i++) {
			r.seq = next_in;
			r.value = ~next_in;
			assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
			next_in++;
		}
		assert_int_equal(aalr_ring_count(&f->cons), burst);
		for (int i = 0; i < burst; i++) {
			assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), 0);
			assert_int_equal(out.seq, next_out);
			assert_int_equal(out.value, ~next_out);
			next_out++;
		}
	}
	/* The indices really did wrap. */
	assert_true(atomic_load(&shared(f)->tail) < 1000);
	/* Full exactly at the wrap: 4 records straddling 2^32 still fit. */
	for (int i = 0; i < 4; i++)
		assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), -EAGAIN);
	assert_int_equal(aalr_ring_count(&f->cons), 4);
	drop(f);
}

static void full_and_empty_hold_across_the_wrap(void **state)
{
	struct fixture *f = make(8, 8, UINT32_MAX - 3);
	uint64_t v = 7, out;

	(void)state;
	for (int i = 0; i < 8; i++)
		assert_int_equal(aalr_ring_push(&f->prod, &v, sizeof(v)), 0);
	assert_int_equal(aalr_ring_push(&f->prod, &v, sizeof(v)), -EAGAIN);
	for (int i = 0; i < 8; i++)
		assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), 0);
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EAGAIN);
	assert_int_equal(atomic_load(&shared(f)->head), 4u);
	drop(f);
}

static void batch_push_takes_what_fits_and_drops_the_rest(void **state)
{
	struct fixture *f = make(8, 16, 0);
	struct rec in[12], out[12];
	struct aalr_ring_stats st;

	(void)state;
	for (int i = 0; i < 12; i++)
		in[i] = (struct rec){(uint64_t)i, (uint64_t)i * 3};
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 5, sizeof(in[0])), 5);
	assert_int_equal(aalr_ring_push_n(&f->prod, in + 5, 7, sizeof(in[0])), 3);
	aalr_ring_stats(&f->prod, &st);
	assert_int_equal(st.drops, 4);
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 2, sizeof(in[0])), -EAGAIN);
	aalr_ring_stats(&f->prod, &st);
	assert_int_equal(st.drops, 6);
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 0, sizeof(in[0])), -EAGAIN);

	assert_int_equal(aalr_ring_pop_n(&f->cons, out, 3, sizeof(out[0])), 3);
	assert_int_equal(aalr_ring_pop_n(&f->cons, out + 3, 12, sizeof(out[0])), 5);
	for (int i = 0; i < 8; i++) {
		assert_int_equal(out[i].seq, (uint64_t)i);
		assert_int_equal(out[i].value, (uint64_t)i * 3);
	}
	assert_int_equal(aalr_ring_pop_n(&f->cons, out, 12, sizeof(out[0])), 0);
	drop(f);
}

/* Head at slot 6 of 8: a batch of 5 runs 6,7 then 0,1,2 on both sides. */
static void batches_split_at_the_end_of_the_slot_array(void **state)
{
	struct fixture *f = make(8, 16, 6);
	struct rec in[5], out[5];

	(void)state;
	for (int i = 0; i < 5; i++)
		in[i] = (struct rec){(uint64_t)i + 100, (uint64_t)i};
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 5, sizeof(in[0])), 5);
	memcpy(&out[0], f->prod.slots + 6 * 16, 16);
	assert_int_equal(out[0].seq, 100);
	memcpy(&out[0], f->prod.slots + 0 * 16, 16);
	assert_int_equal(out[0].seq, 102);
	memset(out, 0, sizeof(out));
	assert_int_equal(aalr_ring_pop_n(&f->cons, out, 5, sizeof(out[0])), 5);
	assert_memory_equal(in, out, sizeof(in));
	drop(f);
}

static void hostile_tail_is_refused_and_counted(void **state)
{
	struct fixture *f = make(8, 16, 0);
	struct rec r = {1, 2}, out, batch[4];
	struct aalr_ring_stats st;
	unsigned char poison[sizeof(out)];

	(void)state;
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), 0);
	/* Claims 9 records in a ring of 8. */
	atomic_store(&shared(f)->tail, 1 + 9);
	memset(&out, 0xA5, sizeof(out));
	memcpy(poison, &out, sizeof(out));
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EBADMSG);
	assert_memory_equal(&out, poison, sizeof(out));
	assert_int_equal(aalr_ring_pop_n(&f->cons, batch, 4, sizeof(batch[0])), -EBADMSG);
	/* A tail behind the head (huge unsigned distance) too. */
	atomic_store(&shared(f)->tail, 0);
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EBADMSG);
	assert_int_equal(aalr_ring_count(&f->cons), -EBADMSG);
	aalr_ring_stats(&f->cons, &st);
	assert_int_equal(st.corrupt_cons, 3);
	assert_int_equal(st.corrupt_prod, 0);
	assert_int_equal(atomic_load(&shared(f)->head), 1);
	drop(f);
}

static void hostile_head_is_refused_and_counted(void **state)
{
	struct fixture *f = make(4, 16, 0);
	struct rec r = {1, 2};
	struct aalr_ring_stats st;

	(void)state;
	for (int i = 0; i < 4; i++)
		assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	/* A head ahead of the tail would let the producer overwrite unread slots. */
	atomic_store(&shared(f)->head, 7);
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), -EBADMSG);
	assert_int_equal(aalr_ring_push_n(&f->prod, &r, 1, sizeof(r)), -EBADMSG);
	assert_int_equal(aalr_ring_space(&f->prod), -EBADMSG);
	aalr_ring_stats(&f->prod, &st);
	assert_int_equal(st.corrupt_prod, 3);
	assert_int_equal(st.drops, 0);
	assert_int_equal(atomic_load(&shared(f)->tail), 4);
	drop(f);
}

static void geometry_changed_after_attach_is_refused(void **state)
{
	struct fixture *f = make(4, 16, 0);
	struct rec r = {1, 2}, out;
	struct aalr_ring_stats st;

	(void)state;
	shared(f)->geom.record_size = 4096;
	/* An empty ring reads nothing, so it can only say empty. */
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EAGAIN);
	for (int i = 0; i < 4; i++)
		assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), -EBADMSG);
	/* Records waiting: the consumer checks before it reads. */
	assert_int_equal(aalr_ring_pop(&f->cons, &out, sizeof(out)), -EBADMSG);
	shared(f)->geom.record_size = 16;
	shared(f)->geom.capacity = 1u << 20;
	assert_int_equal(aalr_ring_pop_n(&f->cons, &out, 1, sizeof(out)), -EBADMSG);
	aalr_ring_stats(&f->cons, &st);
	assert_int_equal(st.corrupt_cons, 2);
	assert_int_equal(st.corrupt_prod, 1);
	drop(f);
}

static void each_role_may_only_do_its_own_operations(void **state)
{
	struct fixture *f = make(4, 16, 0);
	struct aalr_ring obs;
	struct rec r = {1, 2};

	(void)state;
	assert_int_equal(aalr_ring_attach(&obs, f->mem, f->size, AALR_RING_OBSERVER, 0, 0), 0);
	assert_int_equal(aalr_ring_pop(&f->prod, &r, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_pop_n(&f->prod, &r, 1, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_push(&f->cons, &r, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_push_n(&f->cons, &r, 1, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_space(&f->cons), -EPERM);
	assert_int_equal(aalr_ring_push(&obs, &r, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_pop(&obs, &r, sizeof(r)), -EPERM);
	assert_int_equal(aalr_ring_push(&f->prod, &r, sizeof(r)), 0);
	assert_int_equal(aalr_ring_count(&obs), 1);
	drop(f);
}

static void a_record_of_the_wrong_size_is_refused(void **state)
{
	struct fixture *f = make(4, 16, 0);
	uint64_t small = 1, big[4] = {0};
	struct aalr_ring_stats st;

	(void)state;
	assert_int_equal(aalr_ring_push(&f->prod, &small, sizeof(small)), -EINVAL);
	assert_int_equal(aalr_ring_push_n(&f->prod, big, 1, sizeof(big)), -EINVAL);
	assert_int_equal(aalr_ring_push(&f->prod, big, 16), 0);
	/* A consumer buffer of the wrong type is never written. */
	assert_int_equal(aalr_ring_pop(&f->cons, &small, sizeof(small)), -EINVAL);
	assert_int_equal(small, 1);
	assert_int_equal(aalr_ring_pop_n(&f->cons, big, 1, sizeof(big)), -EINVAL);
	assert_int_equal(aalr_ring_count(&f->cons), 1);
	aalr_ring_stats(&f->prod, &st);
	assert_int_equal(st.drops, 0);
	drop(f);
}

/* The producer numbers every record it produces; the consumer's tracker
 * then reports exactly the ring's drops, gap by gap. */
static void consumer_gaps_equal_producer_drops_exactly(void **state)
{
	struct fixture *f = make(16, 16, 0);
	struct aalr_seq t;
	struct aalr_seq_gap gap;
	struct aalr_ring_stats st;
	struct rec r = {0, 0}, out;
	uint64_t seq = 0, gap_events = 0, gap_records = 0;

	(void)state;
	aalr_seq_reset(&t, 0);
	for (int round = 0; round < 100; round++) {
		int produce = 5 + (round * 7) % 30;

		for (int i = 0; i < produce; i++) {
			r.seq = seq++;
			(void)aalr_ring_push(&f->prod, &r, sizeof(r));
		}
		while (aalr_ring_pop(&f->cons, &out, sizeof(out)) == 0) {
			int ret = aalr_seq_observe(&t, out.seq, &gap);

			assert_true(ret == 0 || ret == 1);
			if (ret == 1) {
				gap_events++;
				gap_records += gap.count;
				assert_int_equal(gap.first + gap.count, out.seq);
			}
		}
	}
	aalr_ring_stats(&f->prod, &st);
	assert_true(st.drops > 0);
	/* The last records were pushed after the final drop, so none is open. */
	assert_int_equal(t.next, seq);
	assert_int_equal(t.lost, st.drops);
	assert_int_equal(gap_records, st.drops);
	assert_int_equal(t.gaps, gap_events);
	assert_int_equal(t.received + t.lost, seq);
	drop(f);
}

/* ---- hostile indices: every shared index, every call, guarded memory ---- */

#define GUARD_BYTES 256u
#define GUARD_BYTE 0xC7
#define NEVER_PUSHED 0xEE

/* A 4-slot ring of struct rec between two guard zones, the padding in front
 * of the slot array poisoned too, and every slot pre-filled with a pattern no
 * push writes: whatever the ring hands out is either a pushed record or
 * visibly that pattern. */
struct guarded {
	unsigned char *block;
	unsigned char *mem;
	size_t size;
	size_t block_size;
	struct aalr_ring prod;
	struct aalr_ring cons;
	uint32_t base;    /* initial index */
	uint64_t pushed;  /* records pushed so far; record i has seq i */
	uint64_t popped;  /* next seq the consumer must see */
};

static struct rec tagged(uint64_t seq)
{
	return (struct rec){seq, seq ^ 0x5eed5eed5eed5eedull};
}

static struct guarded *guarded_make(uint32_t base)
{
	struct guarded *g = calloc(1, sizeof(*g));
	struct aalr_ring_config cfg = {4, sizeof(struct rec), base};
	struct ring_shared *s;
	size_t pad0;

	assert_non_null(g);
	g->size = aalr_ring_footprint(4, sizeof(struct rec));
	g->block_size = (GUARD_BYTES + g->size + GUARD_BYTES + 127) / 128 * 128;
	g->block = aligned_alloc(128, g->block_size);
	assert_non_null(g->block);
	memset(g->block, GUARD_BYTE, g->block_size);
	g->mem = g->block + GUARD_BYTES;
	assert_int_equal(aalr_ring_init(g->mem, g->size, &cfg), 0);
	s = (struct ring_shared *)g->mem;
	pad0 = offsetof(struct ring_shared, corrupt_cons) + sizeof(s->corrupt_cons);
	memset(g->mem + pad0, GUARD_BYTE, offsetof(struct ring_shared, slots) - pad0);
	memset(s->slots, NEVER_PUSHED, 4 * sizeof(struct rec));
	assert_int_equal(aalr_ring_attach(&g->prod, g->mem, g->size, AALR_RING_PRODUCER,
					  sizeof(struct rec), 4), 0);
	assert_int_equal(aalr_ring_attach(&g->cons, g->mem, g->size, AALR_RING_CONSUMER,
					  sizeof(struct rec), 4), 0);
	g->base = base;
	return g;
}

static void guarded_check(const struct guarded *g)
{
	const struct ring_shared *s = (const struct ring_shared *)g->mem;
	size_t pad0 = offsetof(struct ring_shared, corrupt_cons) + sizeof(s->corrupt_cons);

	for (size_t i = 0; i < GUARD_BYTES; i++)
		assert_int_equal(g->block[i], GUARD_BYTE);
	for (size_t i = GUARD_BYTES + g->size; i < g->block_size; i++)
		assert_int_equal(g->block[i], GUARD_BYTE);
	for (size_t i = pad0; i < offsetof(struct ring_shared, slots); i++)
		assert_int_equal(g->mem[i], GUARD_BYTE);
	assert_true(s->magic == RING_MAGIC);
	assert_int_equal(s->geom.capacity, 4);
	assert_int_equal(s->geom.record_size, sizeof(struct rec));
}

static void guarded_drop(struct guarded *g)
{
	free(g->block);
	free(g);
}

static void push_tagged(struct guarded *g, uint32_t n)
{
	for (uint32_t i = 0; i < n; i++) {
		struct rec r = tagged(g->pushed++);

		assert_int_equal(aalr_ring_push(&g->prod, &r, sizeof(r)), 0);
	}
}

static bool is_never_pushed(const struct rec *r)
{
	unsigned char pattern[sizeof(*r)];

	memset(pattern, NEVER_PUSHED, sizeof(pattern));
	return memcmp(r, pattern, sizeof(pattern)) == 0;
}

/* A record pushed and already delivered before @before. */
static bool is_stale(const struct rec *r, uint64_t before)
{
	struct rec want = tagged(r->seq);

	return r->seq < before && memcmp(r, &want, sizeof(want)) == 0;
}

/* @n records came out: each must be the next one pushed, in order. */
static void expect_delivered(struct guarded *g, const struct rec *out, int n)
{
	for (int i = 0; i < n; i++) {
		struct rec want = tagged(g->popped++);

		assert_true(g->popped <= g->pushed);
		assert_memory_equal(&out[i], &want, sizeof(want));
	}
}

enum hostile_call {
	CALL_PUSH, CALL_PUSH_N, CALL_SPACE, CALL_POP, CALL_POP_N,
	CALL_COUNT_PROD, CALL_COUNT_CONS, CALL_COUNT_OBS, N_CALLS
};

static const char *const call_name[N_CALLS] = {
	"push", "push_n(16)", "space", "pop", "pop_n(16)",
	"count(producer)", "count(consumer)", "count(observer)",
};

/*
 * The state every case starts from: 3 pushed, 1 popped, so head = base + 1,
 * tail = base + 3. The producer's cached head is still base (its pushes never
 * had to look), the consumer's cached tail is base + 3 (its pop looked).
 * Accepted windows (the contract in aalr_ring.h): the producer takes a head
 * in [base, base + 3], the consumer a tail in [base + 3, base + 5].
 */
static struct guarded *hostile_start(uint32_t base)
{
	struct guarded *g = guarded_make(base);
	struct rec out;

	push_tagged(g, 3);
	assert_int_equal(aalr_ring_pop(&g->cons, &out, sizeof(out)), 0);
	expect_delivered(g, &out, 1);
	return g;
}

static bool in_window(uint32_t v, uint32_t lo, uint32_t hi)
{
	return (uint32_t)(v - lo) <= (uint32_t)(hi - lo);
}

/* One hostile word, one call: the exact result, the counters, the guards and
 * what was delivered. */
static void run_hostile_case(uint32_t base, bool hit_head, uint32_t v, enum hostile_call c)
{
	struct guarded *g = hostile_start(base);
	struct ring_shared *s = (struct ring_shared *)g->mem;
	uint32_t h = base + 1, t = base + 3;
	bool head_ok = !hit_head || in_window(v, base, t);
	bool tail_ok = hit_head || in_window(v, t, h + 4);
	uint32_t seen_head = hit_head ? v : h, seen_tail = hit_head ? t : v;
	struct rec batch[16], out;
	struct aalr_ring observer;
	struct aalr_ring_stats st;
	uint64_t corrupt_prod = 0, corrupt_cons = 0;
	int ret;

	print_message("%s: %s = base%+lld (v=%u)\n", call_name[c], hit_head ? "head" : "tail",
		      (long long)(int32_t)(v - base), v);
	assert_int_equal(aalr_ring_attach(&observer, g->mem, g->size, AALR_RING_OBSERVER, 0, 0),
			 0);
	atomic_store(hit_head ? &s->head : &s->tail, v);
	memset(batch, 0, sizeof(batch));
	switch (c) {
	case CALL_PUSH: {
		struct rec r = tagged(g->pushed);

		/* One free slot by the producer's own view: it need not look. */
		assert_int_equal(aalr_ring_push(&g->prod, &r, sizeof(r)), 0);
		g->pushed++;
		assert_int_equal(atomic_load(&s->tail), t + 1);
		break;
	}
	case CALL_PUSH_N:
		for (int i = 0; i < 16; i++)
			batch[i] = tagged(g->pushed + (uint64_t)i);
		ret = aalr_ring_push_n(&g->prod, batch, 16, sizeof(batch[0]));
		if (head_ok) {
			int space = 4 - (int)(t - seen_head);

			assert_int_equal(ret, space > 0 ? space : -EAGAIN);
			if (space > 0)
				g->pushed += (uint64_t)space;
			assert_int_equal(atomic_load(&s->tail), t + (space > 0 ? space : 0));
		} else {
			assert_int_equal(ret, -EBADMSG);
			corrupt_prod = 1;
		}
		break;
	case CALL_SPACE:
		ret = aalr_ring_space(&g->prod);
		if (head_ok) {
			assert_int_equal(ret, 4 - (int)(t - seen_head));
		} else {
			assert_int_equal(ret, -EBADMSG);
			corrupt_prod = 1;
		}
		break;
	case CALL_POP:
		/* The consumer knows of two records: it does not look at the tail. */
		memset(&out, 0, sizeof(out));
		assert_int_equal(aalr_ring_pop(&g->cons, &out, sizeof(out)), 0);
		expect_delivered(g, &out, 1);
		break;
	case CALL_POP_N:
		ret = aalr_ring_pop_n(&g->cons, batch, 16, sizeof(batch[0]));
		if (tail_ok) {
			int ready = (int)(seen_tail - h), real = (int)(t - h);

			assert_int_equal(ret, ready);
			expect_delivered(g, batch, real);
			/* A tail moved ahead within range is a push to the consumer:
			 * it gets what those slots hold, from inside the slot array:
			 * visibly never pushed, or a record it already had. */
			for (int i = real; i < ready; i++)
				assert_true(is_never_pushed(&batch[i]) ||
					    is_stale(&batch[i], g->popped - (uint64_t)real));
		} else {
			assert_int_equal(ret, -EBADMSG);
			corrupt_cons = 1;
			for (int i = 0; i < 16; i++)
				assert_true(batch[i].seq == 0 && batch[i].value == 0);
		}
		break;
	case CALL_COUNT_PROD:
		ret = aalr_ring_count(&g->prod);
		assert_int_equal(ret, head_ok ? (int)(t - seen_head) : -EBADMSG);
		break;
	case CALL_COUNT_CONS:
		ret = aalr_ring_count(&g->cons);
		assert_int_equal(ret, tail_ok ? (int)(seen_tail - h) : -EBADMSG);
		break;
	case CALL_COUNT_OBS: {
		uint32_t d = seen_tail - seen_head;

		assert_int_equal(aalr_ring_count(&observer), d <= 4 ? (int)d : -EBADMSG);
		break;
	}
	default:
		fail();
	}
	aalr_ring_stats(&observer, &st);
	assert_int_equal(st.corrupt_prod, corrupt_prod);
	assert_int_equal(st.corrupt_cons, corrupt_cons);
	guarded_check(g);
	guarded_drop(g);
}

static void hostile_values(uint32_t base, bool hit_head, uint32_t *v, size_t *n)
{
	uint32_t own = hit_head ? base + 1 : base + 3, other = hit_head ? base + 3 : base + 1;
	const uint32_t k[] = {1, 2, 3, 4, 5, 12, 16, 1u << 31};
	size_t i = 0;

	for (size_t j = 0; j < sizeof(k) / sizeof(k[0]); j++) {
		v[i++] = own + k[j];
		v[i++] = own - k[j];
		v[i++] = other + k[j];
		v[i++] = other - k[j];
	}
	v[i++] = own;
	v[i++] = 0;
	v[i++] = UINT32_MAX;
	v[i++] = 4;
	v[i++] = 8;
	v[i++] = 4u << 20;
	v[i++] = UINT32_MAX - 3; /* -4: a capacity multiple modulo 2^32 */
	*n = i;
}

static void every_hostile_index_value_is_bounded_for_every_call(void **state)
{
	const uint32_t bases[] = {0, UINT32_MAX - 1, 1000};
	uint32_t v[64];
	size_t n;

	(void)state;
	for (size_t b = 0; b < sizeof(bases) / sizeof(bases[0]); b++)
		for (int which = 0; which < 2; which++) {
			hostile_values(bases[b], which == 0, v, &n);
			for (size_t i = 0; i < n; i++)
				for (int c = 0; c < N_CALLS; c++)
					run_hostile_case(bases[b], which == 0, v[i], c);
		}
}

/* The first case: tail = head - 12 on a 4-slot ring, then push_n(16)
 * wrote 768 bytes past the slot array. The producer's tail is its own. */
static void a_hostile_own_tail_cannot_make_push_n_write_past_the_slots(void **state)
{
	struct guarded *g = guarded_make(0);
	struct ring_shared *s = (struct ring_shared *)g->mem;
	struct rec batch[16];
	struct aalr_ring_stats st;

	(void)state;
	atomic_store(&s->tail, atomic_load(&s->head) - 12);
	for (int i = 0; i < 16; i++)
		batch[i] = tagged((uint64_t)i);
	assert_int_equal(aalr_ring_push_n(&g->prod, batch, 16, sizeof(batch[0])), 4);
	g->pushed = 4;
	/* Publishing repaired the word. */
	assert_int_equal(atomic_load(&s->tail), 4);
	assert_int_equal(aalr_ring_pop_n(&g->cons, batch, 16, sizeof(batch[0])), 4);
	expect_delivered(g, batch, 4);
	aalr_ring_stats(&g->prod, &st);
	assert_int_equal(st.drops, 12);
	guarded_check(g);
	guarded_drop(g);
}

/* The second case: head = tail + 5 on an empty ring; pop_n(16) read
 * 832 bytes past the slots and pop delivered stale records forever. */
static void a_hostile_own_head_delivers_nothing_and_the_producer_counts_it(void **state)
{
	struct guarded *g = guarded_make(0);
	struct ring_shared *s = (struct ring_shared *)g->mem;
	struct rec batch[16], out;
	struct aalr_ring_stats st;

	(void)state;
	atomic_store(&s->head, atomic_load(&s->tail) + 5);
	memset(batch, 0, sizeof(batch));
	assert_int_equal(aalr_ring_pop_n(&g->cons, batch, 16, sizeof(batch[0])), 0);
	for (int i = 0; i < 3; i++)
		assert_int_equal(aalr_ring_pop(&g->cons, &out, sizeof(out)), -EAGAIN);
	/* The producer sees a head ahead of its tail: refused and counted. */
	assert_int_equal(aalr_ring_space(&g->prod), -EBADMSG);
	aalr_ring_stats(&g->prod, &st);
	assert_int_equal(st.corrupt_prod, 1);
	assert_int_equal(st.corrupt_cons, 0);
	for (int i = 0; i < 16; i++)
		assert_true(batch[i].seq == 0 && batch[i].value == 0);
	guarded_check(g);
	guarded_drop(g);
}

/* After the producer repairs a tail pushed ahead of it, the consumer, which
 * may have seen the hostile value, sees the tail go back: refused. */
static void a_tail_that_goes_back_is_refused_and_counted(void **state)
{
	struct guarded *g = guarded_make(0);
	struct ring_shared *s = (struct ring_shared *)g->mem;
	struct rec batch[4];

	(void)state;
	push_tagged(g, 1);
	assert_int_equal(aalr_ring_count(&g->cons), 1);
	assert_int_equal(aalr_ring_pop_n(&g->cons, batch, 4, sizeof(batch[0])), 1);
	expect_delivered(g, batch, 1);
	atomic_store(&s->tail, 3);
	assert_int_equal(aalr_ring_count(&g->cons), 2);
	assert_int_equal(aalr_ring_pop_n(&g->cons, batch, 1, sizeof(batch[0])), 1);
	assert_true(is_never_pushed(&batch[0]));
	push_tagged(g, 1); /* publishes the true tail, 2 */
	assert_int_equal(aalr_ring_pop_n(&g->cons, batch, 4, sizeof(batch[0])), -EBADMSG);
	assert_int_equal(aalr_ring_count(&g->cons), -EBADMSG);
	guarded_check(g);
	guarded_drop(g);
}

static void peek_copies_without_releasing_and_release_frees_the_slots(void **state)
{
	struct fixture *f = make(4, sizeof(struct rec), UINT32_MAX - 1);
	struct rec in[4] = {{1, 10}, {2, 20}, {3, 30}, {4, 40}}, out[4], one;

	(void)state;
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 4, sizeof(in[0])), 4);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 0, out, 2, sizeof(out[0])), 2);
	assert_int_equal(out[0].seq, 1);
	assert_int_equal(out[1].seq, 2);
	/* Nothing freed: the ring is still full, and the same records come again. */
	assert_int_equal(aalr_ring_count(&f->cons), 4);
	assert_int_equal(aalr_ring_push(&f->prod, &in[0], sizeof(in[0])), -EAGAIN);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 2, out, 4, sizeof(out[0])), 2);
	assert_int_equal(out[0].seq, 3);
	assert_int_equal(out[1].seq, 4);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 4, out, 4, sizeof(out[0])), 0);
	assert_int_equal(aalr_ring_release(&f->cons, 3), 0);
	assert_int_equal(aalr_ring_count(&f->cons), 1);
	/* The freed slots take new records across the index wrap. */
	assert_int_equal(aalr_ring_push(&f->prod, &(struct rec){5, 50}, sizeof(one)), 0);
	assert_int_equal(aalr_ring_pop(&f->cons, &one, sizeof(one)), 0);
	assert_int_equal(one.seq, 4);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 0, &one, 1, sizeof(one)), 1);
	assert_int_equal(one.seq, 5);
	drop(f);
}

static void release_and_peek_refuse_more_than_the_ring_holds(void **state)
{
	struct fixture *f = make(8, sizeof(struct rec), 0);
	struct rec in[2] = {{1, 10}, {2, 20}}, out[2];

	(void)state;
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 2, sizeof(in[0])), 2);
	assert_int_equal(aalr_ring_release(&f->cons, 3), -EINVAL);
	assert_int_equal(aalr_ring_count(&f->cons), 2);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 3, out, 1, sizeof(out[0])), -EINVAL);
	assert_int_equal(aalr_ring_peek_n(&f->cons, UINT32_MAX, out, 2, sizeof(out[0])), -EINVAL);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 0, out, 2, 8), -EINVAL);
	assert_int_equal(aalr_ring_peek_n(&f->prod, 0, out, 2, sizeof(out[0])), -EPERM);
	assert_int_equal(aalr_ring_release(&f->prod, 1), -EPERM);
	assert_int_equal(aalr_ring_release(&f->cons, 0), 0);
	assert_int_equal(aalr_ring_release(&f->cons, 2), 0);
	assert_int_equal(aalr_ring_count(&f->cons), 0);
	drop(f);
}

static void a_consumer_that_dies_before_release_leaves_the_records_for_the_next(void **state)
{
	struct fixture *f = make(8, sizeof(struct rec), 0);
	struct rec in[3] = {{1, 10}, {2, 20}, {3, 30}}, out[3];
	struct aalr_ring next;

	(void)state;
	assert_int_equal(aalr_ring_push_n(&f->prod, in, 3, sizeof(in[0])), 3);
	assert_int_equal(aalr_ring_peek_n(&f->cons, 0, out, 3, sizeof(out[0])), 3);
	assert_int_equal(aalr_ring_release(&f->cons, 1), 0);
	/* f->cons is gone without releasing 2 and 3: a new handle starts at 2. */
	assert_int_equal(aalr_ring_attach(&next, f->mem, f->size, AALR_RING_CONSUMER,
					  sizeof(struct rec), 8), 0);
	assert_int_equal(aalr_ring_pop_n(&next, out, 3, sizeof(out[0])), 2);
	assert_int_equal(out[0].seq, 2);
	assert_int_equal(out[1].seq, 3);
	drop(f);
}

static void a_hostile_tail_makes_peek_and_release_refuse_and_count(void **state)
{
	struct fixture *f = make(8, sizeof(struct rec), 0);
	struct rec out[2];
	struct aalr_ring_stats st;

	(void)state;
	atomic_store(&shared(f)->tail, 9); /* more than a capacity ahead */
	assert_int_equal(aalr_ring_peek_n(&f->cons, 0, out, 2, sizeof(out[0])), -EBADMSG);
	assert_int_equal(aalr_ring_release(&f->cons, 1), -EBADMSG);
	aalr_ring_stats(&f->cons, &st);
	assert_int_equal(st.corrupt_cons, 2);
	drop(f);
}

static void push_and_pop_never_allocate(void **state)
{
	struct fixture *f = make(64, 64, 0);
	unsigned char rec[64] = {1}, batch[64 * 8];

	(void)state;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 10000; i++) {
		(void)aalr_ring_push(&f->prod, rec, sizeof(rec));
		(void)aalr_ring_push_n(&f->prod, batch, 8, sizeof(rec));
		(void)aalr_ring_pop(&f->cons, rec, sizeof(rec));
		(void)aalr_ring_pop_n(&f->cons, batch, 8, sizeof(rec));
		(void)aalr_ring_space(&f->prod);
		(void)aalr_ring_count(&f->cons);
		(void)aalr_ring_push_n(&f->prod, batch, 8, sizeof(rec));
		(void)aalr_ring_peek_n(&f->cons, 4, batch, 4, sizeof(rec));
		(void)aalr_ring_release(&f->cons, 8);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	drop(f);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(footprint_rejects_bad_geometry),
		cmocka_unit_test(init_rejects_small_or_misaligned_memory),
		cmocka_unit_test(attach_validates_the_shared_header),
		cmocka_unit_test(pop_returns_eagain_when_empty),
		cmocka_unit_test(push_returns_eagain_when_full_and_counts_one_drop),
		cmocka_unit_test(indices_wrap_past_uint32_max_in_order),
		cmocka_unit_test(full_and_empty_hold_across_the_wrap),
		cmocka_unit_test(batch_push_takes_what_fits_and_drops_the_rest),
		cmocka_unit_test(batches_split_at_the_end_of_the_slot_array),
		cmocka_unit_test(hostile_tail_is_refused_and_counted),
		cmocka_unit_test(hostile_head_is_refused_and_counted),
		cmocka_unit_test(geometry_changed_after_attach_is_refused),
		cmocka_unit_test(each_role_may_only_do_its_own_operations),
		cmocka_unit_test(a_record_of_the_wrong_size_is_refused),
		cmocka_unit_test(consumer_gaps_equal_producer_drops_exactly),
		cmocka_unit_test(every_hostile_index_value_is_bounded_for_every_call),
		cmocka_unit_test(a_hostile_own_tail_cannot_make_push_n_write_past_the_slots),
		cmocka_unit_test(a_hostile_own_head_delivers_nothing_and_the_producer_counts_it),
		cmocka_unit_test(a_tail_that_goes_back_is_refused_and_counted),
		cmocka_unit_test(peek_copies_without_releasing_and_release_frees_the_slots),
		cmocka_unit_test(release_and_peek_refuse_more_than_the_ring_holds),
		cmocka_unit_test(a_consumer_that_dies_before_release_leaves_the_records_for_the_next),
		cmocka_unit_test(a_hostile_tail_makes_peek_and_release_refuse_and_count),
		cmocka_unit_test(push_and_pop_never_allocate),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

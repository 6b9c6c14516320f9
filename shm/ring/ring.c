/* SPDX-License-Identifier: MIT */
/*
 * SPSC ring: free-running 32-bit indices, slot = index & mask. With a
 * power-of-two capacity `tail - head` (mod 2^32) is the fill level even
 * across the wrap, so no slot is wasted and no index is ever reset.
 *
 * Each side keeps its own index in its handle (the shared copy is output
 * only: a peer may overwrite it) and a cached copy of the opposite index, so
 * the other side's cache line is touched only when the cached view says the
 * ring is full (producer) or empty (consumer). The cached copy is also the
 * reference that the next reading of the opposite index must not go behind.
 *
 * Invariant of a handle: 0 <= tail - head <= capacity for (own, cached), so
 * every slot range copied is at most @capacity records from a masked index.
 */
#include "aalr_ring.h"
#include "ring_layout.h"

#include <errno.h>
#include <string.h>

#define unlikely(x) __builtin_expect(!!(x), 0)

static bool geometry_ok(uint32_t capacity, uint32_t record_size)
{
	return capacity >= 2 && capacity <= AALR_RING_MAX_CAPACITY &&
	       (capacity & (capacity - 1)) == 0 && record_size >= 8 &&
	       record_size <= AALR_RING_MAX_RECORD && record_size % 8 == 0;
}

size_t aalr_ring_footprint(uint32_t capacity, uint32_t record_size)
{
	if (!geometry_ok(capacity, record_size))
		return 0;
	return sizeof(struct ring_shared) + (size_t)capacity * record_size;
}

/* Counters have a single writer: a plain load + store, no locked RMW. */
static void count_one(_Atomic uint64_t *c, uint64_t n)
{
	atomic_store_explicit(c, atomic_load_explicit(c, memory_order_relaxed) + n,
			      memory_order_relaxed);
}

int aalr_ring_init(void *mem, size_t mem_size, const struct aalr_ring_config *cfg)
{
	struct ring_shared *s = mem;
	size_t need;

	if (!mem || !cfg || (uintptr_t)mem % RING_ALIGN)
		return -EINVAL;
	need = aalr_ring_footprint(cfg->capacity, cfg->record_size);
	if (!need)
		return -EINVAL;
	if (mem_size < need)
		return -ENOSPC;

	memset(s, 0, sizeof(*s));
	s->magic = RING_MAGIC;
	s->version = RING_VERSION;
	s->geom.capacity = cfg->capacity;
	s->geom.record_size = cfg->record_size;
	s->footprint = need;
	atomic_store_explicit(&s->tail, cfg->initial_index, memory_order_relaxed);
	atomic_store_explicit(&s->head, cfg->initial_index, memory_order_relaxed);
	return 0;
}

int aalr_ring_attach(struct aalr_ring *r, void *mem, size_t mem_size,
		     enum aalr_ring_role role, uint32_t expect_record_size,
		     uint32_t expect_capacity)
{
	struct ring_shared *s = mem;
	uint32_t capacity, record_size, head, tail;

	if (!r || !mem || (uintptr_t)mem % RING_ALIGN)
		return -EINVAL;
	if (role != AALR_RING_PRODUCER && role != AALR_RING_CONSUMER &&
	    role != AALR_RING_OBSERVER)
		return -EINVAL;
	if (mem_size < sizeof(*s))
		return -EMSGSIZE;
	if (s->magic != RING_MAGIC)
		return -EBADMSG;
	if (s->version != RING_VERSION)
		return -EPROTONOSUPPORT;

	/* Read the geometry once; every later use is of these checked copies. */
	capacity = s->geom.capacity;
	record_size = s->geom.record_size;
	if (!geometry_ok(capacity, record_size) ||
	    s->footprint != aalr_ring_footprint(capacity, record_size))
		return -EBADMSG;
	if (s->footprint > mem_size)
		return -EMSGSIZE;
	if ((expect_record_size && expect_record_size != record_size) ||
	    (expect_capacity && expect_capacity != capacity))
		return -EMSGSIZE;

	/* Acquire pairs with the release stores in push/pop of a peer that is
	 * already running, so the starting view is a consistent one. */
	head = atomic_load_explicit(&s->head, memory_order_acquire);
	tail = atomic_load_explicit(&s->tail, memory_order_acquire);
	if ((uint32_t)(tail - head) > capacity)
		return -EPROTO;

	r->shared = s;
	r->own_shared = role == AALR_RING_CONSUMER ? &s->head : &s->tail;
	r->other_shared = role == AALR_RING_CONSUMER ? &s->tail : &s->head;
	r->geometry = &s->geom;
	r->slots = s->slots;
	r->capacity = capacity;
	r->mask = capacity - 1;
	r->record_size = record_size;
	r->role = role;
	r->prefetch_write = role == AALR_RING_PRODUCER && aalr_cpu_has_prefetch_write();
	r->own = role == AALR_RING_CONSUMER ? head : tail;
	r->cached = role == AALR_RING_CONSUMER ? tail : head;
	return 0;
}

/* Producer's slow path: re-read the head. Returns free slots or -EBADMSG. */
static int prod_refresh(struct aalr_ring *r)
{
	struct ring_shared *s = r->shared;
	uint32_t tail = aalr_ring__own(r), head;

	if (unlikely(!aalr_ring__geometry_ok(r)))
		goto corrupt;
	/*
	 * Acquire pairs with the consumer's release store of head in
	 * cons_publish() and aalr_ring_pop(): the consumer has finished copying
	 * every slot below head out before we overwrite any of them.
	 */
	head = atomic_load_explicit(&s->head, memory_order_acquire);
	/* The head moves forward only, and never past our tail: it lies in
	 * [cached, tail], which also bounds tail - head by the capacity. */
	if (unlikely((uint32_t)(head - r->cached) > (uint32_t)(tail - r->cached)))
		goto corrupt;
	r->cached = head;
	return (int)(r->capacity - (tail - head));
corrupt:
	count_one(&s->corrupt_prod, 1);
	return -EBADMSG;
}

static void prod_publish(struct aalr_ring *r, uint32_t tail)
{
	/*
	 * Release pairs with the consumer's acquire load of tail in
	 * cons_refresh() and aalr_ring_pop(): the records are in their slots
	 * before the index that covers them becomes visible.
	 */
	aalr_ring__advance(r, tail, 0);
}

int aalr_ring__push_slow(struct aalr_ring *r, const void *rec, uint32_t size)
{
	uint32_t tail;

	if (unlikely(r->role != AALR_RING_PRODUCER))
		return -EPERM;
	if (unlikely(size != r->record_size))
		return -EINVAL;
	tail = aalr_ring__own(r);
	if (unlikely(tail - r->cached >= r->capacity)) {
		int space = prod_refresh(r);

		if (space < 0)
			return space;
		if (space == 0) {
			count_one(&((struct ring_shared *)r->shared)->drops, 1);
			return -EAGAIN;
		}
	}
	memcpy(aalr_ring__slot(r, tail), rec, r->record_size);
	prod_publish(r, tail + 1);
	return 0;
}

/* Copy @n records between the ring at @index and @flat, in at most two runs. */
static void copy_run(const struct aalr_ring *r, uint32_t index, uint32_t n,
		     unsigned char *flat, bool to_ring)
{
	uint32_t first = r->capacity - (index & r->mask);
	size_t rs = r->record_size;

	if (first > n)
		first = n;
	if (to_ring) {
		memcpy(aalr_ring__slot(r, index), flat, first * rs);
		memcpy(r->slots, flat + first * rs, (n - first) * rs);
	} else {
		memcpy(flat, aalr_ring__slot(r, index), first * rs);
		memcpy(flat + first * rs, r->slots, (n - first) * rs);
	}
}

/* aalr_ring_push()'s write-prefetch for a batch of @n records from @tail:
 * once per cache line, 1 KiB ahead, only into slots known to be free. */
static void prefetch_ahead(const struct aalr_ring *r, uint32_t tail, uint32_t n)
{
	uint32_t ahead = AALR_RING__PREFETCH_BYTES / r->record_size + 1;
	uint32_t step = r->record_size >= 64 ? 1 : 64 / r->record_size;

	if (!r->prefetch_write)
		return;
	for (uint32_t i = 0; i < n; i += step) {
		uint32_t index = tail + i + ahead;

		if (index - r->cached < r->capacity)
			aalr_cpu_prefetch_write(aalr_ring__slot(r, index));
	}
}

int aalr_ring_push_n(struct aalr_ring *r, const void *recs, uint32_t n, uint32_t size)
{
	uint32_t space, k, tail;

	if (unlikely(r->role != AALR_RING_PRODUCER))
		return -EPERM;
	if (unlikely(size != r->record_size))
		return -EINVAL;
	tail = aalr_ring__own(r);
	space = r->capacity - (tail - r->cached);
	if (space < n) {
		int fresh = prod_refresh(r);

		if (fresh < 0)
			return fresh;
		space = (uint32_t)fresh;
	}
	k = n < space ? n : space;
	if (k < n)
		count_one(&((struct ring_shared *)r->shared)->drops, n - k);
	if (k == 0)
		return -EAGAIN;
	copy_run(r, tail, k, (unsigned char *)recs, true);
	prefetch_ahead(r, tail, k);
	prod_publish(r, tail + k);
	return (int)k;
}

int aalr_ring_space(struct aalr_ring *r)
{
	if (r->role != AALR_RING_PRODUCER)
		return -EPERM;
	return prod_refresh(r);
}

/* Consumer's slow path: re-read the tail. Returns records ready or -EBADMSG. */
static int cons_refresh(struct aalr_ring *r)
{
	struct ring_shared *s = r->shared;
	uint32_t head = aalr_ring__own(r), tail;

	if (unlikely(!aalr_ring__geometry_ok(r)))
		goto corrupt;
	/*
	 * Acquire pairs with the producer's release store of tail in
	 * prod_publish() and aalr_ring_push(): every slot below tail is
	 * completely written.
	 */
	tail = atomic_load_explicit(&s->tail, memory_order_acquire);
	/* The tail moves forward only, and never more than @capacity ahead of
	 * our head: it lies in [cached, head + capacity]. */
	if (unlikely((uint32_t)(tail - r->cached) > (uint32_t)(head + r->capacity - r->cached)))
		goto corrupt;
	r->cached = tail;
	return (int)(tail - head);
corrupt:
	count_one(&s->corrupt_cons, 1);
	return -EBADMSG;
}

static void cons_publish(struct aalr_ring *r, uint32_t head)
{
	/*
	 * Release pairs with the producer's acquire load of head in
	 * prod_refresh() and aalr_ring_push(): our copies out of the slots are
	 * complete before the producer may reuse them.
	 */
	aalr_ring__advance(r, head, 0);
}

int aalr_ring__pop_slow(struct aalr_ring *r, void *out, uint32_t size)
{
	uint32_t head;

	if (unlikely(r->role != AALR_RING_CONSUMER))
		return -EPERM;
	if (unlikely(size != r->record_size))
		return -EINVAL;
	head = aalr_ring__own(r);
	if (r->cached == head) {
		int ready = cons_refresh(r);

		if (ready <= 0)
			return ready < 0 ? ready : -EAGAIN;
	}
	memcpy(out, aalr_ring__slot(r, head), r->record_size);
	cons_publish(r, head + 1);
	return 0;
}

int aalr_ring_pop_n(struct aalr_ring *r, void *out, uint32_t max, uint32_t size)
{
	uint32_t ready, k, head;

	if (unlikely(r->role != AALR_RING_CONSUMER))
		return -EPERM;
	if (unlikely(size != r->record_size))
		return -EINVAL;
	head = aalr_ring__own(r);
	ready = r->cached - head;
	if (ready < max) {
		int fresh = cons_refresh(r);

		if (fresh < 0)
			return fresh;
		ready = (uint32_t)fresh;
	}
	k = max < ready ? max : ready;
	if (k == 0)
		return 0;
	copy_run(r, head, k, out, false);
	cons_publish(r, head + k);
	return (int)k;
}

/* Records ready beyond our head, refreshing the tail only when the cached
 * view holds fewer than @want. */
static int cons_ready(struct aalr_ring *r, uint32_t want)
{
	uint32_t ready = r->cached - aalr_ring__own(r);

	if (ready >= want)
		return (int)ready;
	return cons_refresh(r);
}

int aalr_ring_peek_n(struct aalr_ring *r, uint32_t skip, void *out, uint32_t max, uint32_t size)
{
	int ready;
	uint32_t k;

	if (unlikely(r->role != AALR_RING_CONSUMER))
		return -EPERM;
	if (unlikely(size != r->record_size))
		return -EINVAL;
	ready = cons_ready(r, skip + max < skip ? UINT32_MAX : skip + max);
	if (ready < 0)
		return ready;
	if ((uint32_t)ready < skip)
		return -EINVAL;
	k = (uint32_t)ready - skip;
	if (k > max)
		k = max;
	if (k)
		copy_run(r, aalr_ring__own(r) + skip, k, out, false);
	return (int)k;
}

int aalr_ring_release(struct aalr_ring *r, uint32_t n)
{
	int ready;

	if (unlikely(r->role != AALR_RING_CONSUMER))
		return -EPERM;
	ready = cons_ready(r, n);
	if (ready < 0)
		return ready;
	if ((uint32_t)ready < n)
		return -EINVAL;
	cons_publish(r, aalr_ring__own(r) + n);
	return 0;
}

int aalr_ring_count(const struct aalr_ring *r)
{
	const struct ring_shared *s = r->shared;
	uint32_t head = atomic_load_explicit(&s->head, memory_order_acquire);
	uint32_t tail = atomic_load_explicit(&s->tail, memory_order_acquire);

	/* The windows of prod_refresh() and cons_refresh(), without counting. */
	if (r->role == AALR_RING_PRODUCER) {
		tail = r->own;
		if ((uint32_t)(head - r->cached) > (uint32_t)(tail - r->cached))
			return -EBADMSG;
	} else if (r->role == AALR_RING_CONSUMER) {
		head = r->own;
		if ((uint32_t)(tail - r->cached) > (uint32_t)(head + r->capacity - r->cached))
			return -EBADMSG;
	}
	if ((uint32_t)(tail - head) > r->capacity)
		return -EBADMSG;
	return (int)(tail - head);
}

void aalr_ring_stats(const struct aalr_ring *r, struct aalr_ring_stats *st)
{
	struct ring_shared *s = r->shared;
	int count = aalr_ring_count(r);

	st->capacity = r->capacity;
	st->record_size = r->record_size;
	st->count = count < 0 ? 0 : (uint32_t)count;
	st->drops = atomic_load_explicit(&s->drops, memory_order_relaxed);
	st->corrupt_prod = atomic_load_explicit(&s->corrupt_prod, memory_order_relaxed);
	st->corrupt_cons = atomic_load_explicit(&s->corrupt_cons, memory_order_relaxed);
}

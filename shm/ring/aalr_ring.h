/* SPDX-License-Identifier: MIT */
/*
 * aalr_ring: single-producer single-consumer ring of fixed-size records.
 *
 * Exactly one producer and one consumer, possibly in different processes;
 * no lock is needed and none is taken. A second producer or consumer on the
 * same ring is a bug this module cannot detect.
 *
 * The ring lives in caller-provided memory (typically a region of the aalr
 * shared-memory segment): aalr_ring_footprint() says how much, aalr_ring_init()
 * formats it, and each side aalr_ring_attach()es its own handle. The shared
 * part holds only integers (geometry, free-running 32-bit indices, counters),
 * never pointers, so it works at any mapping address.
 *
 * A full ring never waits: push returns -EAGAIN and the drop is counted in the
 * shared header. Neither side trusts the shared memory, its own index
 * included (anyone who maps the ring can write any word of it): each handle
 * keeps its own index privately and only publishes it to the shared word,
 * never reads it back; the other side's index is accepted only if it moved
 * forward from its last value and stays within `capacity` of ours. Anything
 * else, or a header whose geometry changed after attach, is counted as
 * corruption and refused; slot addresses are always masked and copy lengths
 * bounded by the capacity, so nothing is read or written out of the slots.
 * A tail moved forward by a third party within `capacity` is, to the
 * consumer, the same as a push: it gets what those slots hold (in bounds),
 * and the producer's next publication moves the tail back, which the
 * consumer then refuses and counts.
 *
 * Context tags: [init] setup only, [rt] safe in the RT thread (no allocation,
 * no syscalls, bounded time), [any] either.
 */
#ifndef AALR_RING_H
#define AALR_RING_H

#include <errno.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "aalr_cpu.h"

/* Largest accepted record, bytes; bigger records belong in files. */
#define AALR_RING_MAX_RECORD 4096u
/* Largest accepted capacity, records (2^24). */
#define AALR_RING_MAX_CAPACITY (1u << 24)

struct aalr_ring_config {
	uint32_t capacity;      /* records; a power of two, 2 .. 2^24 */
	uint32_t record_size;   /* bytes; a multiple of 8, 8 .. 4096 */
	uint32_t initial_index; /* start value of both indices (tests use it
	                           to exercise the 32-bit wrap); normally 0 */
};

enum aalr_ring_role {
	AALR_RING_PRODUCER = 1,
	AALR_RING_CONSUMER = 2,
	AALR_RING_OBSERVER = 3, /* read-only: count and stats, no push/pop */
};

/* The geometry as the shared header holds it (a layout detail, not API). */
struct aalr_ring__geometry {
	uint32_t capacity;
	uint32_t record_size;
};

/*
 * A process-local handle on a ring. Transparent so that it can be embedded
 * in a statically allocated RT context (no allocation at attach) and so that
 * the single-record push and pop fast paths inline below; the fields are
 * private: use the functions.
 */
struct aalr_ring {
	uint32_t own;           /* producer: tail; consumer: head (the true one) */
	uint32_t cached;        /* producer: last head seen; consumer: last tail */
	uint32_t capacity;      /* validated copies of the geometry */
	uint32_t mask;
	uint32_t record_size;
	enum aalr_ring_role role;
	bool prefetch_write;    /* producer: the CPU has a write prefetch */
	unsigned char *slots;
	/* Written, never read: a peer may overwrite it, so @own is the truth. */
	_Atomic uint32_t *own_shared;         /* producer: tail; consumer: head */
	const _Atomic uint32_t *other_shared; /* producer: head; consumer: tail */
	const struct aalr_ring__geometry *geometry; /* the shared copy */
	void *shared;           /* the formatted memory */
};

/* Counters; all of them live in the shared memory, so any side sees them. */
struct aalr_ring_stats {
	uint32_t capacity;
	uint32_t record_size;
	uint32_t count;          /* records waiting, as seen now */
	uint64_t drops;          /* records refused because the ring was full */
	uint64_t corrupt_prod;   /* hostile head or geometry seen by the producer */
	uint64_t corrupt_cons;   /* hostile tail or geometry seen by the consumer */
};

/*
 * Bytes of memory a ring with this geometry needs, or 0 when the geometry is
 * invalid (see struct aalr_ring_config). The memory must be 128-byte aligned.
 * [any]
 */
size_t aalr_ring_footprint(uint32_t capacity, uint32_t record_size);

/*
 * Format @mem (of @mem_size bytes) as an empty ring. Nobody may be attached.
 * Returns 0, -EINVAL (bad geometry or misaligned @mem) or -ENOSPC (@mem_size
 * smaller than the footprint). [init]
 */
int aalr_ring_init(void *mem, size_t mem_size, const struct aalr_ring_config *cfg);

/*
 * Attach @r to the ring formatted in @mem for @role, after validating the
 * shared header: magic, version, geometry, footprint within @mem_size, and
 * indices no more than `capacity` apart. @expect_record_size and
 * @expect_capacity, when non-zero, must match the header. The handle holds
 * no resources; there is no detach.
 * Returns 0, -EINVAL (bad arguments), -EBADMSG (not a ring: bad magic or
 * impossible geometry), -EPROTONOSUPPORT (other layout version), -EMSGSIZE
 * (footprint beyond @mem_size or not the expected geometry), -EPROTO
 * (indices inconsistent). [init]
 */
int aalr_ring_attach(struct aalr_ring *r, void *mem, size_t mem_size,
		     enum aalr_ring_role role, uint32_t expect_record_size,
		     uint32_t expect_capacity);

/*
 * Record sizes: every push and pop states the size of the caller's record
 * (normally sizeof(*rec)), which must be the ring's record size; a mismatch
 * is refused with -EINVAL, so a buffer of the wrong type is never overrun.
 * Given as a compile-time constant, it also lets the copy inline.
 */

/*
 * Copy one record of @size bytes from @rec into the ring.
 * Returns 0, -EAGAIN (full: the record is dropped and counted), -EBADMSG
 * (the shared head or geometry is corrupt: counted, nothing written),
 * -EINVAL (@size is not the record size) or -EPERM (not the producer
 * handle). [rt]
 */
static inline int aalr_ring_push(struct aalr_ring *r, const void *rec, uint32_t size);
/*
 * Copy up to @n records (contiguous, @size bytes each) into the ring with
 * one index publication. Records that do not fit are dropped and counted,
 * exactly as @n single pushes would.
 * Returns the number pushed (1 .. @n), -EAGAIN when none fit (or @n is 0),
 * -EBADMSG, -EINVAL or -EPERM as aalr_ring_push(). [rt]
 */
int aalr_ring_push_n(struct aalr_ring *r, const void *recs, uint32_t n, uint32_t size);

/*
 * Free slots the producer can fill now, refreshing its view of the head.
 * Lets a producer that must not lose records wait without counting drops.
 * Returns 0 .. capacity, -EBADMSG or -EPERM. [rt]
 */
int aalr_ring_space(struct aalr_ring *r);

/*
 * Copy the oldest record into @out (room for @size bytes) and release its
 * slot. Returns 0, -EAGAIN (empty), -EBADMSG (the shared tail or geometry
 * is corrupt: counted, nothing consumed, @out untouched), -EINVAL (@size is
 * not the record size) or -EPERM (not the consumer handle). [rt]
 */
static inline int aalr_ring_pop(struct aalr_ring *r, void *out, uint32_t size);
/*
 * Copy up to @max records into @out (room for @max records of @size bytes)
 * and release them with one index publication.
 * Returns the number popped (0 when empty), -EBADMSG, -EINVAL or -EPERM.
 * [rt]
 */
int aalr_ring_pop_n(struct aalr_ring *r, void *out, uint32_t max, uint32_t size);

/*
 * Peek and release: a consumer that must not lose a record across its own
 * death (the logger: a record leaves the ring only once its bytes are in
 * the kernel's page cache) copies records out without freeing their slots,
 * then releases them when they are safe. A consumer that dies in between
 * leaves them in the ring, and the next one to attach reads them again.
 *
 * Copy up to @max records into @out (room for @max records of @size bytes),
 * starting @skip records after the oldest unreleased one (the ones the
 * caller has peeked and not yet released), without releasing any.
 * Returns the number copied (0 when none lies beyond @skip), -EINVAL (@size
 * is not the record size, or @skip is more than the ring holds), -EBADMSG
 * or -EPERM as aalr_ring_pop_n(). [rt]
 */
int aalr_ring_peek_n(struct aalr_ring *r, uint32_t skip, void *out, uint32_t max, uint32_t size);

/*
 * Free the @n oldest records (normally ones peeked already) with one index
 * publication, as if they had been popped. Returns 0, -EINVAL (@n is more
 * than the ring holds: nothing released), -EBADMSG or -EPERM. [rt]
 */
int aalr_ring_release(struct aalr_ring *r, uint32_t n);

/*
 * Records waiting, as seen now (0 .. capacity), or -EBADMSG when the
 * indices are inconsistent (not counted). The producer and the consumer
 * use their private index and the other side's shared one; an observer
 * has only the shared pair. [any]
 */
int aalr_ring_count(const struct aalr_ring *r);

/* Snapshot of the counters and geometry. [any] */
void aalr_ring_stats(const struct aalr_ring *r, struct aalr_ring_stats *st);

/* ---- inline fast paths; internal, don't call the aalr_ring__ functions ---- */

int aalr_ring__push_slow(struct aalr_ring *r, const void *rec, uint32_t size);
int aalr_ring__pop_slow(struct aalr_ring *r, void *out, uint32_t size);

/* How far ahead the producer claims slot lines for writing. */
#define AALR_RING__PREFETCH_BYTES 1024u

/* This side's own index: the private copy, never the shared word. */
static inline uint32_t aalr_ring__own(const struct aalr_ring *r)
{
	return r->own;
}

/* Make @own + @n this side's index. Release: see the callers. */
static inline void aalr_ring__advance(struct aalr_ring *r, uint32_t own, uint32_t n)
{
	r->own = own + n;
	atomic_store_explicit(r->own_shared, own + n, memory_order_release);
}

static inline unsigned char *aalr_ring__slot(const struct aalr_ring *r, uint32_t index)
{
	return r->slots + (size_t)(index & r->mask) * r->record_size;
}

/* The shared header's geometry still matches the validated copies. */
static inline bool aalr_ring__geometry_ok(const struct aalr_ring *r)
{
	return r->geometry->capacity == r->capacity &&
	       r->geometry->record_size == r->record_size;
}

static inline int aalr_ring_push(struct aalr_ring *r, const void *rec, uint32_t size)
{
	uint32_t own;

	if (__builtin_expect(r->role != AALR_RING_PRODUCER || size != r->record_size, 0))
		return aalr_ring__push_slow(r, rec, size);
	own = aalr_ring__own(r);
	if (own - r->cached >= r->capacity) {
		/*
		 * The cached head says full: look again. Acquire pairs with the
		 * consumer's release store of the head in aalr_ring_pop(): it has
		 * copied those records out before we reuse their slots.
		 */
		uint32_t head = atomic_load_explicit(r->other_shared, memory_order_acquire);

		/* Still full, or a hostile head: the slow path counts it. The
		 * cached head is exactly @capacity behind @own here, so any head
		 * that is not full also lies in (cached, own]: moved forward,
		 * within range. */
		if (own - head >= r->capacity || !aalr_ring__geometry_ok(r))
			return aalr_ring__push_slow(r, rec, size);
		r->cached = head;
	}
	/* size == record_size here: a constant @size makes the slot a shift. */
	memcpy(r->slots + (size_t)(own & r->mask) * size, rec, size);
	/*
	 * Claim the line of a slot 1 KiB ahead now, if the cached head says it
	 * is free already: the consumer read it a lap ago, and taking it back
	 * then costs a cache-line transfer that would otherwise stall the
	 * store buffer at the store itself. Never a slot still unread.
	 */
	if (r->prefetch_write) {
		uint32_t ahead = own + AALR_RING__PREFETCH_BYTES / size + 1;

		if (ahead - r->cached < r->capacity)
			aalr_cpu_prefetch_write(r->slots + (size_t)(ahead & r->mask) * size);
	}
	/* Release pairs with the consumer's acquire load of the tail in
	 * aalr_ring_pop(): the record is in its slot before the tail covers it. */
	aalr_ring__advance(r, own, 1);
	return 0;
}

static inline int aalr_ring_pop(struct aalr_ring *r, void *out, uint32_t size)
{
	uint32_t own;

	if (__builtin_expect(r->role != AALR_RING_CONSUMER || size != r->record_size, 0))
		return aalr_ring__pop_slow(r, out, size);
	own = aalr_ring__own(r);
	if (r->cached == own) {
		/*
		 * The cached tail says empty: look again. Acquire pairs with the
		 * producer's release store of the tail in aalr_ring_push(): every
		 * slot below the tail is completely written.
		 */
		uint32_t tail = atomic_load_explicit(r->other_shared, memory_order_acquire);

		if (tail == own)
			return -EAGAIN;
		/* A hostile tail: the slow path counts it and refuses. With the
		 * cached tail equal to @own, a tail behind it wraps above
		 * @capacity too. */
		if (tail - own > r->capacity || !aalr_ring__geometry_ok(r))
			return aalr_ring__pop_slow(r, out, size);
		r->cached = tail;
	}
	memcpy(out, r->slots + (size_t)(own & r->mask) * size, size);
	/* Release pairs with the producer's acquire load of the head in
	 * aalr_ring_push(): the copy out is complete before the slot is reused. */
	aalr_ring__advance(r, own, 1);
	return 0;
}

#endif /* AALR_RING_H */

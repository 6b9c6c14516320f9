/* SPDX-License-Identifier: MIT */
/*
 * Seqlock after H.-J. Boehm, "Can seqlocks get along with programming
 * language memory models?" (MSPC 2012): relaxed atomic payload accesses
 * bracketed by fences, so the reader's racing loads are not data races.
 */
#include "aalr_status.h"
#include "aalr_cpu.h"
#include "status_layout.h"

#include <errno.h>
#include <stdalign.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <string.h>

size_t aalr_status_footprint(uint32_t payload_size)
{
	if (payload_size == 0 || payload_size % 8 ||
	    payload_size > AALR_STATUS_MAX_PAYLOAD)
		return 0;
	return sizeof(struct status_shared) + payload_size;
}

int aalr_status_init(void *mem, size_t mem_size, uint32_t payload_size)
{
	struct status_shared *s = mem;
	size_t need = aalr_status_footprint(payload_size);

	if (!mem || !need || (uintptr_t)mem % 64)
		return -EINVAL;
	if (mem_size < need)
		return -ENOSPC;
	memset(s, 0, need);
	s->magic = STATUS_MAGIC;
	s->version = STATUS_VERSION;
	s->payload_size = payload_size;
	s->footprint = need;
	return 0;
}

int aalr_status_attach(struct aalr_status *st, void *mem, size_t mem_size,
		       uint32_t expect_payload_size)
{
	struct status_shared *s = mem;
	uint32_t size;

	if (!st || !mem || (uintptr_t)mem % 64)
		return -EINVAL;
	if (mem_size < sizeof(*s))
		return -EMSGSIZE;
	if (s->magic != STATUS_MAGIC)
		return -EBADMSG;
	if (s->version != STATUS_VERSION)
		return -EPROTONOSUPPORT;
	size = s->payload_size;
	if (!aalr_status_footprint(size) || s->footprint != aalr_status_footprint(size))
		return -EBADMSG;
	if (s->footprint > mem_size || (expect_payload_size && expect_payload_size != size))
		return -EMSGSIZE;
	st->shared = s;
	st->payload_size = size;
	return 0;
}

void aalr_status_write(struct aalr_status *st, const void *payload)
{
	struct status_shared *s = st->shared;
	uint64_t seq = atomic_load_explicit(&s->seq, memory_order_relaxed) | 1u;
	size_t n = st->payload_size / 8;
	uint64_t w;

	atomic_store_explicit(&s->seq, seq, memory_order_relaxed);
	/*
	 * Release fence pairs with the reader's acquire fence before its second
	 * sequence load: a reader that sees any word of this write also sees the
	 * odd sequence, so it retries.
	 */
	atomic_thread_fence(memory_order_release);
	for (size_t i = 0; i < n; i++) {
		memcpy(&w, (const unsigned char *)payload + 8 * i, 8);
		atomic_store_explicit(&s->words[i], w, memory_order_relaxed);
	}
	/*
	 * Release store pairs with the reader's acquire load of seq at the
	 * start of a try: seeing this even value means seeing every word.
	 */
	atomic_store_explicit(&s->seq, seq + 1, memory_order_release);
}

static bool read_once(struct status_shared *s, unsigned char *out, size_t n,
		      uint64_t *seq_out)
{
	uint64_t before, after, w;

	/* Acquire pairs with the writer's final release store of seq. */
	before = atomic_load_explicit(&s->seq, memory_order_acquire);
	if (before & 1u)
		return false;
	for (size_t i = 0; i < n; i++) {
		w = atomic_load_explicit(&s->words[i], memory_order_relaxed);
		memcpy(out + 8 * i, &w, 8);
	}
	/* Acquire fence pairs with the writer's release fence after it made
	 * the sequence odd: if any word came from a newer write, `after`
	 * shows that write's odd (or later) sequence. */
	atomic_thread_fence(memory_order_acquire);
	after = atomic_load_explicit(&s->seq, memory_order_relaxed);
	*seq_out = before;
	return before == after;
}

int aalr_status_read(const struct aalr_status *st, void *out, unsigned tries,
		     uint64_t *generation)
{
	struct status_shared *s = st->shared;
	uint64_t seq;

	if (s->payload_size != st->payload_size)
		return -EBADMSG;
	if (tries == 0)
		tries = AALR_STATUS_READ_TRIES;
	for (unsigned t = 0; t < tries; t++) {
		if (!read_once(s, out, st->payload_size / 8, &seq)) {
			aalr_cpu_relax();
			continue;
		}
		if (seq == 0)
			return -ENODATA;
		if (generation)
			*generation = seq / 2;
		return 0;
	}
	return -EAGAIN;
}

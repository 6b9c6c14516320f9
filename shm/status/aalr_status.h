/* SPDX-License-Identifier: MIT */
/*
 * aalr_status: the "latest state" block. One writer, any number of readers,
 * in any processes; readers never write, so they work on a read-only mapping.
 *
 * A sequence lock: the writer makes the sequence odd, stores the payload and
 * makes it even again; a reader copies the payload between two reads of the
 * sequence and retries when they differ or are odd. Every payload word is
 * accessed atomically (relaxed), so a reader racing the writer is defined
 * behaviour and never returns a torn record: it returns a consistent copy or
 * an error. The writer never waits for readers.
 *
 * Context tags: [init] setup only, [rt] safe in the RT thread, [any] either.
 */
#ifndef AALR_STATUS_H
#define AALR_STATUS_H

#include <stddef.h>
#include <stdint.h>

#define AALR_STATUS_MAX_PAYLOAD 4096u

/* Default number of attempts for aalr_status_read() before giving up. */
#define AALR_STATUS_READ_TRIES 1000u

/* Process-local handle; transparent for embedding, fields private. */
struct aalr_status {
	void *shared;
	uint32_t payload_size; /* validated copy, bytes */
};

/*
 * Bytes a block with @payload_size bytes of payload needs (64-byte aligned
 * memory), or 0 when @payload_size is 0, not a multiple of 8 or above
 * AALR_STATUS_MAX_PAYLOAD. [any]
 */
size_t aalr_status_footprint(uint32_t payload_size);

/*
 * Format @mem as a block that has never been written. Returns 0, -EINVAL or
 * -ENOSPC (@mem_size below the footprint). [init]
 */
int aalr_status_init(void *mem, size_t mem_size, uint32_t payload_size);

/*
 * Attach @st to the block in @mem after checking magic, version, payload
 * size (must equal @expect_payload_size when that is non-zero) and
 * footprint. Returns 0, -EINVAL, -EBADMSG (not a status block),
 * -EPROTONOSUPPORT (other version) or -EMSGSIZE (size mismatch). [init]
 */
int aalr_status_attach(struct aalr_status *st, void *mem, size_t mem_size,
		       uint32_t expect_payload_size);

/*
 * Publish @payload (payload_size bytes). Only one writer per block. [rt]
 */
void aalr_status_write(struct aalr_status *st, const void *payload);

/*
 * Copy the latest complete payload into @out (payload_size bytes), trying
 * at most @tries times (0 means AALR_STATUS_READ_TRIES). On success
 * @generation, when not NULL, receives the number of writes so far (it
 * grows by one per write; equal generations mean equal payloads).
 * Returns 0, -ENODATA (never written), -EAGAIN (the writer was busy on every
 * try, or died mid-write; @out holds no meaningful data) or -EBADMSG (the
 * shared header changed after attach). [any]
 */
int aalr_status_read(const struct aalr_status *st, void *out, unsigned tries,
		     uint64_t *generation);

#endif /* AALR_STATUS_H */

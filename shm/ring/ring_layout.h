/* SPDX-License-Identifier: MIT */
/*
 * Shared-memory layout of an aalr_ring. For shm/ring's own use only: other
 * modules go through aalr_ring.h. Tests include it to play the hostile peer.
 */
#ifndef AALR_RING_LAYOUT_H
#define AALR_RING_LAYOUT_H

#include <stdalign.h>
#include <stdatomic.h>
#include <stdint.h>

#include "aalr_ring.h"

#define RING_MAGIC 0x474e4952524c4141ull /* "AALRRING" little-endian */
#define RING_VERSION 1u

/*
 * 128 bytes, not 64: x86's adjacent-line prefetcher pulls cache lines in
 * pairs, so indices 64 bytes apart still ping-pong between cores.
 */
#define RING_ALIGN 128

struct ring_shared {
	/* Written once by aalr_ring_init(), read-only afterwards. */
	uint64_t magic;
	uint32_t version;
	uint32_t reserved;
	struct aalr_ring__geometry geom;
	uint64_t footprint;

	/* Written by the producer only. */
	alignas(RING_ALIGN) _Atomic uint32_t tail;
	_Atomic uint64_t drops;
	_Atomic uint64_t corrupt_prod;

	/* Written by the consumer only. */
	alignas(RING_ALIGN) _Atomic uint32_t head;
	_Atomic uint64_t corrupt_cons;

	alignas(RING_ALIGN) unsigned char slots[];
};

#endif /* AALR_RING_LAYOUT_H */

/* SPDX-License-Identifier: MIT */
/*
 * Shared-memory layout of an aalr_status block. For shm/status's own use
 * only: other modules go through aalr_status.h. It is a header so that the
 * ABI's layout check (shm/abi/abi_layout.c) can pin its offsets.
 */
#ifndef AALR_STATUS_LAYOUT_H
#define AALR_STATUS_LAYOUT_H

#include <stdalign.h>
#include <stdatomic.h>
#include <stdint.h>

#define STATUS_MAGIC 0x5554415453414141ull /* "AAASTATU" little-endian */
#define STATUS_VERSION 1u

struct status_shared {
	uint64_t magic;
	uint32_t version;
	uint32_t payload_size;
	uint64_t footprint;
	/* Even: stable; odd: a write is in progress; value / 2: writes done. */
	alignas(64) _Atomic uint64_t seq;
	alignas(64) _Atomic uint64_t words[];
};

#endif /* AALR_STATUS_LAYOUT_H */

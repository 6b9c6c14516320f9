/* SPDX-License-Identifier: MIT */
/*
 * Layout of the aalr segment header. For shm/region's own use only: other
 * modules go through aalr_shm.h. Tests include it to forge hostile segments.
 */
#ifndef AALR_SHM_LAYOUT_H
#define AALR_SHM_LAYOUT_H

#include <stdatomic.h>
#include <stdint.h>

#include "aalr_shm.h"

#define SHM_MAGIC 0x004d4853524c4141ull /* "AALRSHM\0" little-endian */

enum { STATE_INITIALISING = 0, STATE_READY = 1 };

struct shm_region_entry {
	uint32_t id;
	uint32_t kind;
	uint64_t offset;
	uint64_t size;
};

/*
 * The fields up to boot_id keep their place in every layout version, so that
 * any version can tell whether a segment is stale and whose it is.
 */
struct shm_header {
	uint64_t magic;
	uint32_t layout_version;
	uint32_t header_size;
	uint64_t total_size;
	int32_t creator_pid;
	uint32_t creator_uid;
	uint64_t creator_start_ticks; /* /proc/<pid>/stat field 22 */
	char boot_id[40];             /* /proc/sys/kernel/random/boot_id */
	uint64_t created_realtime_ns;
	_Atomic uint32_t state;
	uint32_t n_regions;
	struct shm_region_entry regions[AALR_SHM_MAX_REGIONS];
};

#endif /* AALR_SHM_LAYOUT_H */

/* SPDX-License-Identifier: MIT */
/*
 * aalr_shm: the shared-memory segment that the RT process, the supervisor
 * and viewers share: a POSIX one (default name "/aalr") or a sealed memfd
 * handed over a UNIX socket (enum aalr_shm_transport).
 *
 * The owner (aalr-rt) creates it with O_CREAT|O_EXCL and mode 0600, or 0660
 * with a configured group, formats its regions (rings, status block) and
 * then publishes it. Others attach it read-write or read-only. The segment
 * starts with a header: magic, layout version, total size, the offset, size
 * and kind of every region, creator pid and start time, boot id, creation
 * time. It holds offsets, never pointers.
 *
 * Attach validates all of it and refuses, with a one-line reason in the
 * caller's err buffer (the [init] convention of common/aalr_err.h: @err of
 * @errlen bytes, may be NULL; "" on success), a segment that is not aalr's,
 * of another layout version or size, too open (any access for others;
 * group access without a configured group), owned by another user, not yet
 * published, or stale: created by a process that is gone or in another boot. Only the owner replaces a stale
 * segment, and only in aalr_shm_create(); attach never reuses one.
 *
 * Handles are not shared between threads without external locking; the
 * memory they map is what the rings and status block synchronise.
 * All functions are [init] (they allocate, open and map) except
 * aalr_shm_region(), aalr_shm_info(), aalr_shm_serve_fd() and
 * aalr_shm_creator_alive(), [any]
 * (the last reads /proc: not [rt]).
 */
#ifndef AALR_SHM_H
#define AALR_SHM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#define AALR_SHM_DEFAULT_NAME "/aalr"
#define AALR_SHM_LAYOUT_VERSION 1u
#define AALR_SHM_MAX_REGIONS 16u
/* Every region starts at a multiple of this many bytes. */
#define AALR_SHM_REGION_ALIGN 128u

/* What a region holds; checked on attach like its size. */
enum aalr_shm_kind {
	AALR_SHM_KIND_RAW = 1,
	AALR_SHM_KIND_RING = 2,
	AALR_SHM_KIND_STATUS = 3,
};

struct aalr_shm_region_spec {
	uint32_t id;   /* caller's name for the region, unique in a layout */
	uint32_t kind; /* enum aalr_shm_kind */
	uint64_t size; /* bytes, e.g. aalr_ring_footprint() */
};

/*
 * How attachers reach the segment.
 * POSIX: a name in /dev/shm. Anyone who can open it read-write can also
 * ftruncate it, and the creator then dies of SIGBUS on its next access.
 * SEALED: a memfd, sized and then sealed against shrinking and growing
 * (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL), that has no name: the creator
 * hands its fd over a UNIX socket at @socket_path (SCM_RIGHTS), after
 * checking the peer's credentials (SO_PEERCRED) against the same owner and
 * group rules as attach. Nobody can take the mapping away from the creator.
 * The creator must run aalr_shm_serve_one() for each attacher, from a non-RT
 * thread or its main loop (poll aalr_shm_serve_fd()).
 */
enum aalr_shm_transport {
	AALR_SHM_POSIX = 0,
	AALR_SHM_SEALED = 1,
};

#define AALR_SHM_DEFAULT_SOCKET "/run/aalr/shm.sock"

struct aalr_shm_config {
	const char *name; /* "/name"; AALR_SHM_DEFAULT_NAME when NULL. SEALED:
			     the memfd's name, for /proc/<pid>/fd and reports */
	enum aalr_shm_transport transport; /* POSIX when zero-initialised */
	/* SEALED: where the creator listens; AALR_SHM_DEFAULT_SOCKET when NULL.
	 * Created with the segment's mode (0600, 0660 with a group). */
	const char *socket_path;
	/* The layout: created as given, and required exactly on attach. */
	const struct aalr_shm_region_spec *regions;
	uint32_t n_regions;
	/* Group access: create gives the segment to @group with mode 0660;
	 * attach accepts 0660 only when it belongs to @group. */
	bool use_group;
	gid_t group;
	/* Attach: the owner the segment must have; the effective uid when
	 * @owner_set is false. */
	bool owner_set;
	uid_t owner;
};

enum aalr_shm_access {
	AALR_SHM_READ_WRITE = 1,
	AALR_SHM_READ_ONLY = 2,
};

/* The header's facts, for reports. */
struct aalr_shm_info {
	char name[64];
	uint32_t layout_version;
	uint64_t total_size;
	uint32_t n_regions;
	int32_t creator_pid;
	uint32_t creator_uid;
	uint64_t created_realtime_ns;
	char boot_id[40];
	bool read_only; /* this handle's mapping */
	bool creator;   /* this handle created the segment */
	int32_t replaced_pid; /* create: pid of the stale creator it replaced, -1 when
			       * that creator died before sizing it, 0 when none */
};

struct aalr_shm;

/*
 * Create the segment for @cfg's layout, zero-filled and mapped read-write,
 * in the "initialising" state: attach refuses it (-EAGAIN) until
 * aalr_shm_publish(). A stale segment of the same name owned by this user
 * is unlinked and replaced (aalr_shm_info()'s replaced_pid says whose it was).
 * On success *@out is set; free it with aalr_shm_close(), which also
 * unlinks the name. Returns 0 or:
 *   -EINVAL  bad name or layout (no regions, duplicate ids, zero size)
 *   -EEXIST  a live creator holds the name, or it is not an aalr segment
 *   -EPERM   the existing segment belongs to another user
 *   -errno   from shm_open, fchmod, fchown, ftruncate or mmap
 */
int aalr_shm_create(struct aalr_shm **out, const struct aalr_shm_config *cfg, char *err,
		    size_t errlen);

/*
 * SEALED creator: the listening socket's fd, to poll for POLLIN in a
 * non-RT thread or the main loop. Owned by the handle. Returns the fd or
 * -EPERM (not a sealed creator's handle). [any]
 */
int aalr_shm_serve_fd(const struct aalr_shm *s);

/*
 * SEALED creator: accept one waiting attacher and hand it the segment's fd
 * (read-only attachers get a read-only one) if its uid is the creator's, or
 * it is in the configured group. Never blocks on accept (the socket is
 * non-blocking); a peer that connects and then says nothing holds the call
 * for at most 500 ms. Not for the RT thread. Returns 0 (fd handed over) or:
 *   -EAGAIN  nobody waiting
 *   -EACCES  the peer's credentials do not pass: it got no fd
 *   -EPROTO  the peer sent a bad request or none in time
 *   -EPERM   not a sealed creator's handle
 *   -errno   from accept4 or sendmsg
 * [init]
 */
int aalr_shm_serve_one(struct aalr_shm *s);

/* Mark a created segment ready for attach (after formatting its regions).
 * Returns 0 or -EPERM (not the creator's handle). */
int aalr_shm_publish(struct aalr_shm *s);

/*
 * Attach the segment named in @cfg with @access after validating it (see
 * the top of this file). On success *@out is set; free it with
 * aalr_shm_close(). Returns 0 or:
 *   -ENOENT           no such segment
 *   -EACCES           mode too open, or shm_open refused
 *   -EPERM            wrong owner or wrong group
 *   -EBADMSG          not an aalr segment (bad magic) or a corrupt region table
 *   -EPROTONOSUPPORT  other layout version
 *   -EMSGSIZE         total size or a region's size/kind not as expected
 *   -ESTALE           its creator is gone or it is from another boot
 *   -EAGAIN           not published yet
 *   -EINVAL           bad arguments
 * SEALED: the fd comes from the socket (see enum aalr_shm_transport), then
 * every check above runs on it; also:
 *   -ENOENT           nobody serves the socket
 *   -EPERM            the server is not the expected owner, or refused us
 *   -EACCES           the fd is not sealed against shrinking and growing
 *   -ETIMEDOUT        the creator did not answer within 500 ms
 *   -EPROTO           the creator's answer made no sense
 */
int aalr_shm_attach(struct aalr_shm **out, const struct aalr_shm_config *cfg,
		    enum aalr_shm_access access, char *err, size_t errlen);

/*
 * Address and size of region @id, or NULL when the layout has no such
 * region. Valid until aalr_shm_close(); read-only handles map it read-only.
 * [any]
 */
void *aalr_shm_region(const struct aalr_shm *s, uint32_t id, size_t *size);

/* Copy the header's facts into @info. [any] */
void aalr_shm_info(const struct aalr_shm *s, struct aalr_shm_info *info);

/* Whether the process that created the segment still runs (same pid, same
 * start time, same boot). [any, not rt: reads /proc] */
bool aalr_shm_creator_alive(const struct aalr_shm *s);

/* Unmap; the creator also unlinks the name (SEALED: the socket) if it
 * still refers to its segment. Accepts NULL. [init] */
void aalr_shm_close(struct aalr_shm *s);

#endif /* AALR_SHM_H */

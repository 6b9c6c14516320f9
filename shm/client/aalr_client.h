/* SPDX-License-Identifier: MIT */
/*
 * aalr_client: the other side of aalr-rt's /aalr segment, for the
 * supervisor, the HMI, loggers and tests: attach, push setpoints, pop
 * events and telemetry, renew the lease, read the status block. Links shm
 * only (never rt/ or drivers/).
 *
 * Each ring has one producer and one consumer (aalr_ring.h), so a client
 * takes only the roles it asks for (flags below): one supervisor pushes
 * setpoints, pops events and renews the lease; one logger pops telemetry;
 * any number of read-only viewers read the status block.
 *
 * The creator (aalr-rt) uses aalr_client_format() and
 * aalr_client_shm_config() to make the same layout.
 *
 * [init]: attach, close, format. [any]: the rest (no allocation, no
 * system call but the clock).
 */
#ifndef AALR_CLIENT_H
#define AALR_CLIENT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"
#include "aalr_ring.h"
#include "aalr_shm.h"
#include "aalr_status.h"

/* The roles a client takes (OR them); none of them: a read-only viewer
 * (status and lease only, the mapping read-only). */
#define AALR_CLIENT_SETPOINTS 1u /* the setpoint ring's producer; renews the lease */
#define AALR_CLIENT_EVENTS 2u    /* the event ring's consumer */
#define AALR_CLIENT_TELEMETRY 4u /* the telemetry ring's consumer */

struct aalr_client {
	struct aalr_shm *shm;
	unsigned roles;
	struct aalr_ring setpoints, events, telemetry; /* per role */
	struct aalr_status status;
	struct aalr_abi_lease *lease;
	uint64_t seq;                /* the last setpoint seq pushed */
};

/* Where the segment is: name (NULL: "/aalr"), transport, socket (SEALED;
 * NULL: the default). */
struct aalr_client_where {
	const char *name;
	enum aalr_shm_transport transport;
	const char *socket_path;
};

/* @cfg for the ABI's layout at @w, into @specs (AALR_ABI_N_REGIONS).
 * [any] */
void aalr_client_shm_config(struct aalr_shm_config *cfg, const struct aalr_client_where *w,
			    struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS]);

/* The creator's: format every region of a segment just created with
 * aalr_client_shm_config()'s layout (before aalr_shm_publish()). 0 or
 * -EMSGSIZE (a region missing or too small), with @err. [init] */
int aalr_client_format(struct aalr_shm *s, char *err, size_t errlen);

/*
 * Attach the segment at @w with @roles (read-write when any role, else
 * read-only) and attach each ring of a role, the status block and the
 * lease. 0, or aalr_shm_attach()'s codes (-ENOENT: nobody runs), or
 * -EPROTO (a region is not what the ABI says), with @err; @c is then
 * unusable and needs no close. [init]
 */
int aalr_client_attach(struct aalr_client *c, const struct aalr_client_where *w, unsigned roles,
		       char *err, size_t errlen);

/* Detach. Accepts a client whose attach failed (zeroed). [init] */
void aalr_client_close(struct aalr_client *c);

/* Push @sp with the next seq and the clock filled in (@sp->seq and
 * sent_mono_ns are overwritten). Returns the seq (> 0), or -EAGAIN (the
 * ring is full: nothing pushed, the seq not used), -EPERM (no SETPOINTS
 * role), -EBADMSG (the ring is corrupt). [any] */
int64_t aalr_client_push(struct aalr_client *c, struct aalr_abi_setpoint *sp);

/* Renew the lease: counter + 1, the clock, our pid. 0 or -EPERM (no
 * SETPOINTS role). [any] */
int aalr_client_renew_lease(struct aalr_client *c);

/* Pop the oldest event / telemetry record: 0, -EAGAIN (none), -EPERM (not
 * the role), -EBADMSG. [any] */
int aalr_client_pop_event(struct aalr_client *c, struct aalr_abi_event *ev);
int aalr_client_pop_telemetry(struct aalr_client *c, struct aalr_abi_telemetry *t);

/* The ring's drop counter as the producer counts it (records refused
 * because nobody drained the ring). [any] */
uint64_t aalr_client_telemetry_drops(const struct aalr_client *c);

/* The latest status: 0, -ENODATA (never written), -EAGAIN (the writer
 * was busy every try), -EBADMSG. [any] */
int aalr_client_status(const struct aalr_client *c, struct aalr_abi_status *st);

#endif /* AALR_CLIENT_H */

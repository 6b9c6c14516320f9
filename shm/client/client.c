/* SPDX-License-Identifier: MIT */
#include "aalr_client.h"

#include <errno.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"

void aalr_client_shm_config(struct aalr_shm_config *cfg, const struct aalr_client_where *w,
			    struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS])
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->name = w && w->name ? w->name : AALR_SHM_DEFAULT_NAME;
	cfg->transport = w ? w->transport : AALR_SHM_POSIX;
	cfg->socket_path = w ? w->socket_path : NULL;
	cfg->n_regions = aalr_abi_layout(specs);
	cfg->regions = specs;
}

static const struct {
	uint32_t id, capacity, record;
} rings[] = {
	{AALR_ABI_SETPOINTS, AALR_ABI_SETPOINT_CAPACITY, sizeof(struct aalr_abi_setpoint)},
	{AALR_ABI_TELEMETRY, AALR_ABI_TELEMETRY_CAPACITY, sizeof(struct aalr_abi_telemetry)},
	{AALR_ABI_EVENTS, AALR_ABI_EVENT_CAPACITY, sizeof(struct aalr_abi_event)},
};

int aalr_client_format(struct aalr_shm *s, char *err, size_t errlen)
{
	size_t size;
	void *mem;

	for (size_t i = 0; i < sizeof(rings) / sizeof(rings[0]); i++) {
		struct aalr_ring_config rc = {.capacity = rings[i].capacity,
					      .record_size = rings[i].record};

		mem = aalr_shm_region(s, rings[i].id, &size);
		if (!mem || aalr_ring_init(mem, size, &rc) != 0)
			return aalr_fail(err, errlen, -EMSGSIZE, "region %u: not a ring of %u x %u",
					 rings[i].id, rings[i].capacity, rings[i].record);
	}
	mem = aalr_shm_region(s, AALR_ABI_STATUS, &size);
	if (!mem || aalr_status_init(mem, size, sizeof(struct aalr_abi_status)) != 0)
		return aalr_fail(err, errlen, -EMSGSIZE, "the status region is too small");
	mem = aalr_shm_region(s, AALR_ABI_LEASE, &size);
	if (!mem || size < sizeof(struct aalr_abi_lease))
		return aalr_fail(err, errlen, -EMSGSIZE, "the lease region is too small");
	memset(mem, 0, sizeof(struct aalr_abi_lease));
	return aalr_fail(err, errlen, 0, "%s", "");
}

static int ring_attach(struct aalr_client *c, struct aalr_ring *r, uint32_t id,
		       enum aalr_ring_role role, uint32_t record, uint32_t capacity)
{
	size_t size;
	void *mem = aalr_shm_region(c->shm, id, &size);

	return mem ? aalr_ring_attach(r, mem, size, role, record, capacity) : -EPROTO;
}

int aalr_client_attach(struct aalr_client *c, const struct aalr_client_where *w, unsigned roles,
		       char *err, size_t errlen)
{
	struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS];
	struct aalr_shm_config cfg;
	size_t size;
	void *mem;
	int ret;

	memset(c, 0, sizeof(*c));
	aalr_client_shm_config(&cfg, w, specs);
	ret = aalr_shm_attach(&c->shm, &cfg, roles ? AALR_SHM_READ_WRITE : AALR_SHM_READ_ONLY, err,
			      errlen);
	if (ret != 0) {
		c->shm = NULL;
		return ret;
	}
	c->roles = roles;
	if ((roles & AALR_CLIENT_SETPOINTS) &&
	    ring_attach(c, &c->setpoints, AALR_ABI_SETPOINTS, AALR_RING_PRODUCER,
			sizeof(struct aalr_abi_setpoint), AALR_ABI_SETPOINT_CAPACITY) != 0)
		goto bad;
	if ((roles & AALR_CLIENT_EVENTS) &&
	    ring_attach(c, &c->events, AALR_ABI_EVENTS, AALR_RING_CONSUMER,
			sizeof(struct aalr_abi_event), AALR_ABI_EVENT_CAPACITY) != 0)
		goto bad;
	/* Everyone may read the telemetry ring's drop count; only the logger
	 * consumes it. */
	if (ring_attach(c, &c->telemetry, AALR_ABI_TELEMETRY,
			(roles & AALR_CLIENT_TELEMETRY) ? AALR_RING_CONSUMER : AALR_RING_OBSERVER,
			sizeof(struct aalr_abi_telemetry), AALR_ABI_TELEMETRY_CAPACITY) != 0)
		goto bad;
	mem = aalr_shm_region(c->shm, AALR_ABI_STATUS, &size);
	if (!mem || aalr_status_attach(&c->status, mem, size, sizeof(struct aalr_abi_status)) != 0)
		goto bad;
	c->lease = aalr_shm_region(c->shm, AALR_ABI_LEASE, &size);
	if (!c->lease || size < sizeof(*c->lease))
		goto bad;
	return aalr_fail(err, errlen, 0, "%s", "");
bad:
	aalr_client_close(c);
	return aalr_fail(err, errlen, -EPROTO, "%s: a region is not what ABI %u says",
			 cfg.name, AALR_ABI_VERSION);
}

void aalr_client_close(struct aalr_client *c)
{
	if (!c)
		return;
	aalr_shm_close(c->shm);
	memset(c, 0, sizeof(*c));
}

static int64_t mono_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

int64_t aalr_client_push(struct aalr_client *c, struct aalr_abi_setpoint *sp)
{
	int ret;

	if (!(c->roles & AALR_CLIENT_SETPOINTS))
		return -EPERM;
	sp->seq = c->seq + 1;
	sp->sent_mono_ns = mono_ns();
	ret = aalr_ring_push(&c->setpoints, sp, sizeof(*sp));
	if (ret != 0)
		return ret;
	return (int64_t)++c->seq;
}

int aalr_client_renew_lease(struct aalr_client *c)
{
	if (!(c->roles & AALR_CLIENT_SETPOINTS))
		return -EPERM;
	atomic_fetch_add_explicit(&c->lease->counter, 1, memory_order_release);
	atomic_store_explicit(&c->lease->renewed_mono_ns, mono_ns(), memory_order_relaxed);
	atomic_store_explicit(&c->lease->holder_pid, (int32_t)getpid(), memory_order_relaxed);
	return 0;
}

int aalr_client_pop_event(struct aalr_client *c, struct aalr_abi_event *ev)
{
	if (!(c->roles & AALR_CLIENT_EVENTS))
		return -EPERM;
	return aalr_ring_pop(&c->events, ev, sizeof(*ev));
}

int aalr_client_pop_telemetry(struct aalr_client *c, struct aalr_abi_telemetry *t)
{
	if (!(c->roles & AALR_CLIENT_TELEMETRY))
		return -EPERM;
	return aalr_ring_pop(&c->telemetry, t, sizeof(*t));
}

uint64_t aalr_client_telemetry_drops(const struct aalr_client *c)
{
	struct aalr_ring_stats st;

	aalr_ring_stats(&c->telemetry, &st);
	return st.drops;
}

int aalr_client_status(const struct aalr_client *c, struct aalr_abi_status *st)
{
	return aalr_status_read(&c->status, st, 0, NULL);
}

/* SPDX-License-Identifier: MIT */
/* The process-wide setup before any thread starts; see aalr_rt.h. */
#include <errno.h>
#include <string.h>

#include "aalr_err.h"
#include "rt_internal.h"

/*
 * What the one setup of this process obtained. Written only before any
 * thread exists (aalr_rt_process_setup()'s contract) and read by task
 * starts after it, which pthread_create() orders. The pid tells a forked
 * child, whose memory is not locked (mlockall's locks are not inherited),
 * from the process that set up.
 */
static struct {
	long pid;                          /* 0: not set up */
	struct aalr_rt_process_report rep;
} setup;

void aalr_rt_process_config_default(struct aalr_rt_process_config *cfg)
{
	*cfg = (struct aalr_rt_process_config){
		.lock_memory = true,
		.prefault_heap_bytes = 8 * 1024 * 1024,
		.allow_degraded = false,
	};
}

static bool set_up_here(void)
{
	return setup.pid != 0 && setup.pid == aalr_rt__os_pid();
}

int aalr_rt__process_report(struct aalr_rt_process_report *rep)
{
	if (!set_up_here())
		return -EINVAL;
	*rep = setup.rep;
	return 0;
}

/* mlockall: refused, it is the error, or with allow_degraded a note in @r. */
static int lock_memory(const struct aalr_rt_process_config *c, struct aalr_rt_process_report *r,
		       char *err, size_t len)
{
	int ret = aalr_rt__os_lock_memory();

	if (ret == 0) {
		r->memory_locked = true;
		return 0;
	}
	if (!c->allow_degraded)
		return aalr_fail(err, len, -ENOMEM,
				 "mlockall refused (%s): raise the memlock limit "
				 "(ulimit -l unlimited, LimitMEMLOCK=infinity) or run "
				 "as root, or allow degraded mode",
				 strerror(-ret));
	r->degraded = true;
	strcpy(r->degraded_reason, "memory not locked");
	return 0;
}

int aalr_rt_process_setup(const struct aalr_rt_process_config *cfg,
			  struct aalr_rt_process_report *rep, char *err, size_t errlen)
{
	struct aalr_rt_process_report got = {0};
	int ret;

	if (!cfg)
		return aalr_fail(err, errlen, -EINVAL, "aalr_rt_process_setup: NULL configuration");
	if (set_up_here()) {
		if (rep)
			*rep = setup.rep;
		return aalr_fail(err, errlen, -EALREADY,
				 "aalr_rt_process_setup() already ran in this process: "
				 "call it once, in main, before any thread starts");
	}
	if (cfg->lock_memory) {
		ret = lock_memory(cfg, &got, err, errlen);
		if (ret < 0)
			return ret;
		aalr_rt__os_malloc_no_trim();
		aalr_rt__os_prefault_heap(cfg->prefault_heap_bytes);
	}
	setup.rep = got;
	setup.pid = aalr_rt__os_pid();
	if (rep)
		*rep = got;
	return 0;
}

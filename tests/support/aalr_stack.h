/* SPDX-License-Identifier: MIT */
/*
 * Tests' helper for the system tests that run aalr-sim and aalr-rt as real
 * processes (rt/app/rt_proc.h, aalr_sim_proc.h): the plant's ground truth
 * read-only, and aalr-rt started on the plant with the retry a service
 * manager would give it. Needs the include paths of aalr_shm.h,
 * aalr_status.h, sim_truth.h (models/sim) and rt_proc.h (tests/rt/app).
 */
#ifndef TESTS_AALR_STACK_H
#define TESTS_AALR_STACK_H

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "aalr_reap.h"
#include "aalr_shm.h"
#include "aalr_status.h"
#include "rt_proc.h"
#include "sim_truth.h"

/* The file's first @cap - 1 bytes into @buf ("" when it cannot be read). */
static inline void aalr_stack_read_text(const char *path, char *buf, size_t cap)
{
	FILE *f = fopen(path, "r");
	size_t n;

	buf[0] = '\0';
	if (!f)
		return;
	n = fread(buf, 1, cap - 1, f);
	buf[n] = '\0';
	fclose(f);
}

/* aalr-sim's truth segment @name, read-only, into *@shm and @st: 0, or
 * -errno with the reason in @err. */
static inline int aalr_stack_truth_attach(const char *name, struct aalr_shm **shm,
					  struct aalr_status *st, char *err, size_t errlen)
{
	const struct aalr_shm_region_spec spec = {
		.id = SIM_TRUTH_REGION_ID, .kind = AALR_SHM_KIND_STATUS,
		.size = aalr_status_footprint(sizeof(struct sim_truth)),
	};
	const struct aalr_shm_config cfg = {.name = name, .regions = &spec, .n_regions = 1};
	size_t size;
	void *mem;
	int rc = aalr_shm_attach(shm, &cfg, AALR_SHM_READ_ONLY, err, errlen);

	if (rc)
		return rc;
	mem = aalr_shm_region(*shm, SIM_TRUTH_REGION_ID, &size);
	if (!mem) {
		snprintf(err, errlen, "%s: no truth region", name);
		return -ENOENT;
	}
	rc = aalr_status_attach(st, mem, size, sizeof(struct sim_truth));
	if (rc)
		snprintf(err, errlen, "%s: truth region: %s", name, strerror(-rc));
	return rc;
}

/* The plant's latest truth: a writer preempted mid-write makes a read give
 * up with -EAGAIN, so again, within @ms. 0 (the version checked), -EAGAIN
 * after the bound, -EPROTO for another version. */
static inline int aalr_stack_truth(struct aalr_status *st, struct sim_truth *t, long ms)
{
	struct timespec t0;
	int rc;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while ((rc = aalr_status_read(st, t, 0, NULL)) == -EAGAIN && aalr_ms_since(&t0) < ms)
		usleep(1000);
	if (rc)
		return rc;
	return t->version == SIM_TRUTH_VERSION ? 0 : -EPROTO;
}

/* aalr-rt from @argv, ready. It refuses to start when a servo does not
 * answer its pings or settings in time, rightly; on a loaded machine the
 * sim can miss them, and a service manager (systemd's Restart=) starts it
 * again: so does this, @attempts times at most, and only for those
 * refusals. 0, or -1 with its stderr in @err. */
static inline int aalr_stack_start_rt(struct rt_proc *rt, char *const argv[], int attempts,
				      char *err, size_t errlen)
{
	for (int attempt = 1;; attempt++) {
		if (rt_proc_start(rt, argv) == 0)
			return 0;
		aalr_stack_read_text(rt->err_path, err, errlen);
		if (attempt >= attempts ||
		    !(strstr(err, " did not answer") || strstr(err, ": Connection timed out")))
			return -1;
		fprintf(stderr, "aalr-rt refused to start, again: %s", err);
	}
}

#endif /* TESTS_AALR_STACK_H */

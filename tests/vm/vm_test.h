/* SPDX-License-Identifier: MIT */
/* What the VM tests share: the environment the guest runner sets, and the
 * console requests the host harness (tools/vm/run.sh) acts on. */
#ifndef VM_TEST_H
#define VM_TEST_H

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static inline const char *vm_env(const char *name, const char *dflt)
{
	const char *v = getenv(name);

	return v && *v ? v : dflt;
}

/* Ask the host for something ("unplug", "replug"): one line on the console. */
static inline void vm_request(const char *what)
{
	fprintf(stdout, "AALR-VM-REQUEST %s\n", what);
	fflush(stdout);
}

static inline double vm_now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static inline void vm_sleep_ms(long ms)
{
	struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};

	nanosleep(&ts, NULL);
}

#endif /* VM_TEST_H */

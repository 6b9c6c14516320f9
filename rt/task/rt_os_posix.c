/* SPDX-License-Identifier: MIT */
/*
 * The OS calls of the RT task, POSIX flavour (PREEMPT_RT or stock kernel).
 * A Xenomai Cobalt or EVL backend is another file with these functions,
 * chosen by CMake; nothing else in rt/task calls the OS on the RT path.
 */
#include <errno.h>
#include <fcntl.h>
#include <malloc.h>
#include <sched.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>
#include <unistd.h>

#include "rt_internal.h"

int64_t aalr_rt__os_now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return aalr_rt__ns_from_ts(&ts);
}

void aalr_rt__os_sleep_until_ns(int64_t t_ns)
{
	struct timespec ts = aalr_rt__ts_from_ns(t_ns);

	/* Absolute: a signal only interrupts, it never shifts the release. */
	while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
		;
}

int aalr_rt__os_lock_memory(void)
{
	return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : -errno;
}

void aalr_rt__os_malloc_no_trim(void)
{
	/* Freed memory stays in the heap (no trim) and no allocation gets its
	 * own mmap, so a locked, prefaulted heap stays locked and faulted. */
	mallopt(M_TRIM_THRESHOLD, -1);
	mallopt(M_MMAP_MAX, 0);
}

void aalr_rt__os_prefault_heap(size_t bytes)
{
	long page = sysconf(_SC_PAGESIZE);
	volatile char *p = malloc(bytes);

	if (!p)
		return;
	/* With trimming off the touched pages stay in the (locked) heap when
	 * freed, ready for later allocations. */
	for (size_t i = 0; i < bytes; i += (size_t)page)
		p[i] = 0;
	free((void *)p);
}

long aalr_rt__os_pid(void)
{
	return (long)getpid();
}

int aalr_rt__os_dma_latency_hold(void)
{
	int32_t zero = 0;
	int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);

	if (fd < 0)
		return -errno;
	/* The request holds while the fd stays open (PM QoS). */
	if (write(fd, &zero, sizeof(zero)) != (ssize_t)sizeof(zero)) {
		int err = errno ? -errno : -EIO;

		close(fd);
		return err;
	}
	return fd;
}

void aalr_rt__os_timer_slack_min(void)
{
	/* SCHED_OTHER threads get 50 us of nanosleep slack by default. */
	prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
}

int aalr_rt__os_policy(enum aalr_rt_policy p)
{
	return p == AALR_RT_RR ? SCHED_RR : p == AALR_RT_OTHER ? SCHED_OTHER : SCHED_FIFO;
}

enum aalr_rt_policy aalr_rt__os_policy_from(int sched_policy)
{
	return sched_policy == SCHED_FIFO ? AALR_RT_FIFO
	       : sched_policy == SCHED_RR ? AALR_RT_RR
					  : AALR_RT_OTHER;
}

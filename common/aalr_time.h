/* SPDX-License-Identifier: MIT */
/*
 * CLOCK_MONOTONIC in nanoseconds: deadlines, timestamps and timing outside
 * the RT task (whose own clock calls go through rt/task's OS backend). One
 * vDSO call, no allocation: fine on the RT path too. [any]
 */
#ifndef AALR_TIME_H
#define AALR_TIME_H

#include <stdint.h>
#include <time.h>

static inline int64_t aalr_mono_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

#endif /* AALR_TIME_H */

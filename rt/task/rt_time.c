/* SPDX-License-Identifier: MIT */
#include "rt_internal.h"

struct timespec aalr_rt__ts_from_ns(int64_t ns)
{
	struct timespec ts;
	int64_t sec = ns / NSEC_PER_SEC, rem = ns % NSEC_PER_SEC;

	/* C division truncates toward zero: borrow a second for negatives. */
	if (rem < 0) {
		rem += NSEC_PER_SEC;
		sec -= 1;
	}
	ts.tv_sec = (time_t)sec;
	ts.tv_nsec = (long)rem;
	return ts;
}

int64_t aalr_rt__ns_from_ts(const struct timespec *ts)
{
	return (int64_t)ts->tv_sec * NSEC_PER_SEC + ts->tv_nsec;
}

void aalr_rt__sched_init(struct rt_sched *s, int64_t start_ns, int64_t period_ns)
{
	s->start_ns = start_ns;
	s->period_ns = period_ns;
	s->k = 1;
}

int64_t aalr_rt__sched_next_ns(const struct rt_sched *s)
{
	return s->start_ns + (int64_t)s->k * s->period_ns;
}

uint64_t aalr_rt__sched_advance(struct rt_sched *s, int64_t end_ns)
{
	int64_t next;
	uint64_t skipped = 0;

	s->k++;
	next = aalr_rt__sched_next_ns(s);
	if (end_ns > next) {
		/* Releases at or before end_ns are gone: jump past them at once
		 * rather than running them back to back. */
		skipped = (uint64_t)((end_ns - next) / s->period_ns) + 1;
		s->k += skipped;
	}
	return skipped;
}

/* SPDX-License-Identifier: MIT */
/* The machine's steal time for `aalr top`, from /proc/stat's cpu line. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "aalr_top.h"

/* steal is the 8th counter: user nice system idle iowait irq softirq steal */
#define STEAL_FIELD 8u

/* One decimal counter at @*p (before @end), spaces before it skipped: 0 and
 * @*p past it, -EINVAL for none, a non-digit in it, or a value beyond 64 bits. */
static int counter(const char **p, const char *end, uint64_t *v)
{
	const char *q = *p;
	uint64_t x = 0;

	while (q < end && *q == ' ')
		q++;
	if (!(q < end && *q >= '0' && *q <= '9'))
		return -EINVAL;
	for (; q < end && *q >= '0' && *q <= '9'; q++) {
		unsigned d = (unsigned)(*q - '0');

		if (x > (UINT64_MAX - d) / 10)
			return -EINVAL;
		x = x * 10 + d;
	}
	if (q < end && *q != ' ')
		return -EINVAL;
	*p = q;
	*v = x;
	return 0;
}

int aalr_top_steal_parse(const char *text, size_t len, uint64_t *steal_ticks)
{
	/* a line cut by the reader's buffer could end inside the counter */
	const char *end = memchr(text, '\n', len), *p = text + 4;
	uint64_t v, steal = 0;
	unsigned n = 0;

	if (!end || end - text < 4 || memcmp(text, "cpu ", 4) != 0)
		return -EINVAL;
	while (p < end) {
		while (p < end && *p == ' ')
			p++;
		if (p == end)
			break;
		if (counter(&p, end, &v))
			return -EINVAL;
		if (++n == STEAL_FIELD)
			steal = v;
	}
	if (n < STEAL_FIELD)
		return -EINVAL;
	*steal_ticks = steal;
	return 0;
}

int aalr_top_steal_init(struct aalr_top_steal *s, long tick_hz)
{
	if (!(tick_hz >= 1 && tick_hz <= 1000000))
		return -EINVAL;
	memset(s, 0, sizeof(*s));
	s->tick_hz = (uint32_t)tick_hz;
	s->ms_per_s = NAN;
	return 0;
}

void aalr_top_steal_sample(struct aalr_top_steal *s, uint64_t ticks, int64_t now_ns)
{
	int64_t dt = now_ns - s->last_ns;

	if (!s->tick_hz)
		return;
	s->ms_per_s = NAN;
	if (s->have && ticks >= s->last_ticks && dt > 0) {
		uint64_t d = ticks - s->last_ticks;

		s->ms_per_s = (double)d * 1000.0 / s->tick_hz / (dt / 1e9);
		s->total_ticks += d;
	} else if (s->have && ticks >= s->last_ticks) {
		return; /* no time passed: the next interval takes these ticks */
	}
	/* a count gone backwards (a CPU taken offline takes its share away) is
	 * no data, and the new baseline */
	s->have = true;
	s->last_ticks = ticks;
	s->last_ns = now_ns;
}

void aalr_top_steal_none(struct aalr_top_steal *s)
{
	s->ms_per_s = NAN;
}

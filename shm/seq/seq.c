/* SPDX-License-Identifier: MIT */
#include "aalr_seq.h"

#include <errno.h>
#include <string.h>

void aalr_seq_reset(struct aalr_seq *t, uint64_t first)
{
	memset(t, 0, sizeof(*t));
	t->next = first;
	t->started = true;
}

void aalr_seq_reset_any(struct aalr_seq *t)
{
	memset(t, 0, sizeof(*t));
}

int aalr_seq_observe(struct aalr_seq *t, uint64_t seq, struct aalr_seq_gap *gap)
{
	int ret = 0;

	if (!t->started) {
		t->started = true;
		t->next = seq;
	}
	if (seq < t->next) {
		t->stale++;
		return -ERANGE;
	}
	if (seq > t->next) {
		if (gap) {
			gap->first = t->next;
			gap->count = seq - t->next;
		}
		t->lost += seq - t->next;
		t->gaps++;
		ret = 1;
	}
	t->received++;
	t->next = seq + 1;
	return ret;
}

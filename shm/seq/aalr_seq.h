/* SPDX-License-Identifier: MIT */
/*
 * aalr_seq: exact accounting of a sequenced record stream.
 *
 * Every record that crosses a ring carries a 64-bit sequence number that the
 * producer assigns when it produces the record, whether or not the push
 * succeeds. A consumer feeds each sequence number it receives to
 * aalr_seq_observe(), which reports each gap as an exact range, so the
 * records lost (ring drops included) are known one by one, and duplicates or
 * reordering are detected rather than miscounted.
 *
 * Plain data, one consumer per tracker. [any] for every function.
 */
#ifndef AALR_SEQ_H
#define AALR_SEQ_H

#include <stdbool.h>
#include <stdint.h>

struct aalr_seq {
	uint64_t next;     /* the sequence number expected next */
	uint64_t received; /* records accepted (in order or after a gap) */
	uint64_t lost;     /* records missing, the sum of all gap counts */
	uint64_t gaps;     /* gap events */
	uint64_t stale;    /* duplicates or records older than `next` */
	bool started;      /* false until the first record when any start is ok */
};

/* A run of missing records: first .. first + count - 1. */
struct aalr_seq_gap {
	uint64_t first;
	uint64_t count;
};

/* Reset @t to expect @first as the next sequence number. */
void aalr_seq_reset(struct aalr_seq *t, uint64_t first);

/* Reset @t to accept whatever number arrives first (joining a running stream). */
void aalr_seq_reset_any(struct aalr_seq *t);

/*
 * Account for a received record numbered @seq.
 * Returns 0 (the expected one), 1 (a gap precedes it: @gap, when not NULL,
 * receives the exact missing range; the record itself is accepted) or
 * -ERANGE (older than expected: a duplicate or reordered record, counted in
 * `stale` and not accepted).
 */
int aalr_seq_observe(struct aalr_seq *t, uint64_t seq, struct aalr_seq_gap *gap);

#endif /* AALR_SEQ_H */

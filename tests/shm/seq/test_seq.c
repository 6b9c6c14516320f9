/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "aalr_seq.h"

/* Every third record missing, every tenth repeated: all accounted, nothing allocated. */
static void observing_never_allocates(void **state)
{
	struct aalr_seq t;
	struct aalr_seq_gap gap;

	(void)state;
	aalr_seq_reset(&t, 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (uint64_t s = 0; s < 30000; s++) {
		if (s % 3 == 2)
			continue;
		(void)aalr_seq_observe(&t, s, &gap);
		if (s % 10 == 0)
			(void)aalr_seq_observe(&t, s, &gap);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(t.received, 20000);
	/* 29999 is missing too, but no later record has shown it yet. */
	assert_int_equal(t.lost, 9999);
	assert_int_equal(t.stale, 2000);
}

static void in_order_stream_reports_nothing_lost(void **state)
{
	struct aalr_seq t;

	(void)state;
	aalr_seq_reset(&t, 10);
	for (uint64_t s = 10; s < 20; s++)
		assert_int_equal(aalr_seq_observe(&t, s, NULL), 0);
	assert_int_equal(t.received, 10);
	assert_int_equal(t.lost, 0);
	assert_int_equal(t.gaps, 0);
	assert_int_equal(t.next, 20);
}

static void gap_is_reported_as_an_exact_range(void **state)
{
	struct aalr_seq t;
	struct aalr_seq_gap gap = {0, 0};

	(void)state;
	aalr_seq_reset(&t, 0);
	assert_int_equal(aalr_seq_observe(&t, 0, &gap), 0);
	assert_int_equal(aalr_seq_observe(&t, 5, &gap), 1);
	assert_int_equal(gap.first, 1);
	assert_int_equal(gap.count, 4);
	assert_int_equal(aalr_seq_observe(&t, 6, &gap), 0);
	assert_int_equal(aalr_seq_observe(&t, 1000006, &gap), 1);
	assert_int_equal(gap.first, 7);
	assert_int_equal(gap.count, 999999);
	assert_int_equal(t.lost, 1000003);
	assert_int_equal(t.gaps, 2);
	assert_int_equal(t.received, 4);
}

static void missing_first_records_are_a_gap_from_the_expected_start(void **state)
{
	struct aalr_seq t;
	struct aalr_seq_gap gap;

	(void)state;
	aalr_seq_reset(&t, 0);
	assert_int_equal(aalr_seq_observe(&t, 3, &gap), 1);
	assert_int_equal(gap.first, 0);
	assert_int_equal(gap.count, 3);
}

static void duplicates_and_old_records_are_stale_not_lost(void **state)
{
	struct aalr_seq t;

	(void)state;
	aalr_seq_reset(&t, 0);
	assert_int_equal(aalr_seq_observe(&t, 0, NULL), 0);
	assert_int_equal(aalr_seq_observe(&t, 1, NULL), 0);
	assert_int_equal(aalr_seq_observe(&t, 1, NULL), -ERANGE);
	assert_int_equal(aalr_seq_observe(&t, 0, NULL), -ERANGE);
	assert_int_equal(aalr_seq_observe(&t, 2, NULL), 0);
	assert_int_equal(t.stale, 2);
	assert_int_equal(t.received, 3);
	assert_int_equal(t.lost, 0);
}

static void any_start_accepts_the_first_number_seen(void **state)
{
	struct aalr_seq t;

	(void)state;
	aalr_seq_reset_any(&t);
	assert_int_equal(aalr_seq_observe(&t, 123456789, NULL), 0);
	assert_int_equal(aalr_seq_observe(&t, 123456790, NULL), 0);
	assert_int_equal(t.lost, 0);
	assert_int_equal(t.next, 123456791);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(in_order_stream_reports_nothing_lost),
		cmocka_unit_test(gap_is_reported_as_an_exact_range),
		cmocka_unit_test(missing_first_records_are_a_gap_from_the_expected_start),
		cmocka_unit_test(duplicates_and_old_records_are_stale_not_lost),
		cmocka_unit_test(any_start_accepts_the_first_number_seen),
		cmocka_unit_test(observing_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

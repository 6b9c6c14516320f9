/* SPDX-License-Identifier: MIT */
/* hmi/simrun's reading of the supervisor's trial lines, and the paper's points. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "simrun_internal.h"

#define LINE(amp, freq, accel, off, truth, pred, faults)                                         \
	"2026-12-17T01:02:03.456Z trial: trial 3 label=- amplitude_deg=" amp " freq_hz=" freq     \
	" accel_dps2=" accel " offset_deg=" off " settle_s=4 measure_s=6 seq=100..2600"           \
	" speed_truth_mm_s=" truth " speed_pred_mm_s=" pred " faults=" faults                     \
	" temp_c=35.10,35.20,35.00,35.30"

static void a_trial_line_gives_its_stroke_speeds_and_faults(void **state)
{
	struct simrun_trial t;

	(void)state;
	assert_int_equal(simrun__trial_parse(LINE("120", "1", "0", "0", "43.125", "42.500", "0"),
					     &t), 0);
	assert_int_equal(t.index, 3);
	assert_true(t.amplitude_deg == 120 && t.freq_hz == 1 && t.accel_dps2 == 0 &&
		    t.offset_deg == 0);
	assert_true(t.speed_truth_mm_s == 43.125 && t.speed_pred_mm_s == 42.5);
	assert_int_equal(t.faults, 0);
}

static void a_trial_without_truth_reads_nan_and_its_faults_count(void **state)
{
	struct simrun_trial t;

	(void)state;
	assert_int_equal(simrun__trial_parse(LINE("60", "0.3", "0", "0", "nan", "inf", "2"), &t),
			 0);
	assert_true(isnan(t.speed_truth_mm_s));
	assert_true(isinf(t.speed_pred_mm_s));
	assert_int_equal(t.faults, 2);
}

/* A sweep's trial: K of N and the seconds left after it, shown on its row;
 * a malformed sweep= is refused, none at all is a trial{}. */
#define SWEEP_LINE(sweep)                                                                         \
	"2026-12-17T01:02:03.456Z trial: trial 5 label=a60 f1 x0 o0 r1" sweep " amplitude_deg=60"  \
	" freq_hz=1 accel_dps2=0 offset_deg=0 settle_s=3 measure_s=4 seq=1..2"                    \
	" speed_truth_mm_s=31.900 speed_pred_mm_s=31.100 faults=0 temp_c=35.10"

static void a_sweeps_trial_line_gives_k_of_n_and_the_time_left(void **state)
{
	struct simrun_trial t;
	char row[256];

	(void)state;
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=2/4 sweep_left_s=16"), &t), 0);
	assert_int_equal(t.sweep_k, 2);
	assert_int_equal(t.sweep_n, 4);
	assert_true(t.sweep_left_s == 16);
	simrun__trial_row(&t, row, sizeof(row));
	assert_string_equal(row, "trial 5: 60 deg, 1.00 Hz, accel 0 deg/s^2, offset 0 deg: 31.9 mm/s "
				 "(model 31.1) [sweep 2 of 4, about 16 s left]");
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(""), &t), 0);
	assert_int_equal(t.sweep_n, 0);
	simrun__trial_row(&t, row, sizeof(row));
	assert_null(strstr(row, "sweep"));
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=5/4 sweep_left_s=0"), &t), -EINVAL);
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=0/4 sweep_left_s=0"), &t), -EINVAL);
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=2-4 sweep_left_s=0"), &t), -EINVAL);
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=2/4"), &t), -EINVAL);
	assert_int_equal(simrun__trial_parse(SWEEP_LINE(" sweep=2/4 sweep_left_s=nan"), &t), -EINVAL);
}

static void a_line_missing_a_field_is_refused(void **state)
{
	struct simrun_trial t;

	(void)state;
	assert_int_equal(simrun__trial_parse("trial: trial 1 label=- amplitude_deg=60", &t),
			 -EINVAL);
	assert_int_equal(simrun__trial_parse("mode: START -> AERIAL", &t), -EINVAL);
	assert_int_equal(simrun__trial_parse(LINE("60", "0.3", "0", "0", "1", "1", "x"), &t),
			 -EINVAL);
	assert_int_equal(simrun__trial_parse(LINE("60", "0.3", "0", "0", "1", "1", "nan"), &t),
			 -EINVAL);
}

static void the_paper_reports_four_points_and_no_other(void **state)
{
	struct simrun_trial t = {0};

	(void)state;
	t = (struct simrun_trial){.amplitude_deg = 60, .freq_hz = 0.3};
	assert_true(simrun__trial_paper_mm_s(&t) == 13);
	t = (struct simrun_trial){.amplitude_deg = 120, .freq_hz = 1.0};
	assert_true(simrun__trial_paper_mm_s(&t) == 42);
	/* alpha = 100 is a Profile Acceleration register: 2145.77 deg/s^2 */
	t = (struct simrun_trial){.amplitude_deg = 110, .freq_hz = 1.0, .accel_dps2 = 2145.77};
	assert_true(simrun__trial_paper_mm_s(&t) == 46);
	t = (struct simrun_trial){.amplitude_deg = 110, .freq_hz = 1.0, .offset_deg = 20};
	assert_true(simrun__trial_paper_mm_s(&t) == 77);
	t = (struct simrun_trial){.amplitude_deg = 110, .freq_hz = 1.0};
	assert_true(isnan(simrun__trial_paper_mm_s(&t)));
	t = (struct simrun_trial){.amplitude_deg = 110, .freq_hz = 1.0, .accel_dps2 = 100};
	assert_true(isnan(simrun__trial_paper_mm_s(&t)));
	t = (struct simrun_trial){.amplitude_deg = NAN, .freq_hz = 0.3};
	assert_true(isnan(simrun__trial_paper_mm_s(&t)));
	t = (struct simrun_trial){.amplitude_deg = 60, .freq_hz = INFINITY};
	assert_true(isnan(simrun__trial_paper_mm_s(&t)));
}

static void a_row_names_the_point_and_the_paper_beside_it(void **state)
{
	struct simrun_trial t = {.index = 2, .amplitude_deg = 110, .freq_hz = 1, .offset_deg = 20,
				 .speed_truth_mm_s = 49.46, .speed_pred_mm_s = 48.04};
	char row[256];

	(void)state;
	simrun__trial_row(&t, row, sizeof(row));
	assert_string_equal(row, "trial 2: 110 deg, 1.00 Hz, accel 0 deg/s^2, offset 20 deg: "
				 "49.5 mm/s (model 48.0, paper 77)");
	t.faults = 1;
	t.offset_deg = 0;
	simrun__trial_row(&t, row, sizeof(row));
	assert_string_equal(row, "trial 2: 110 deg, 1.00 Hz, accel 0 deg/s^2, offset 0 deg: "
				 "49.5 mm/s (model 48.0), FAULTED");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(a_trial_line_gives_its_stroke_speeds_and_faults),
		cmocka_unit_test(a_trial_without_truth_reads_nan_and_its_faults_count),
		cmocka_unit_test(a_sweeps_trial_line_gives_k_of_n_and_the_time_left),
		cmocka_unit_test(a_line_missing_a_field_is_refused),
		cmocka_unit_test(the_paper_reports_four_points_and_no_other),
		cmocka_unit_test(a_row_names_the_point_and_the_paper_beside_it),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

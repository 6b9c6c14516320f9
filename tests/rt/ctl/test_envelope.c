/* SPDX-License-Identifier: MIT */
/*
 * The envelope at its boundaries: the defaults valid, every limit of the
 * configuration and every stroke parameter just inside and just outside,
 * NaN and both infinities everywhere, the paper's grid and every stroke the
 * models and the demo row inside the defaults, and no allocation.
 */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "envelope.h"

static const double bad_values[] = {NAN, INFINITY, -INFINITY};

static struct envelope def(void)
{
	struct envelope e;

	envelope_default(&e);
	return e;
}

static struct stroke_params stroke(double amp, double f, double accel, double offset, double centre)
{
	return (struct stroke_params){.amplitude_deg = amp, .freq_hz = f, .accel_dps2 = accel,
				      .offset_deg = offset, .centre_deg = centre};
}

/* A stroke well inside the defaults, to vary one parameter at a time. */
static struct stroke_params mid(void)
{
	return stroke(100, 0.5, 0, 0, 0);
}

static void check_stroke_is(const struct envelope *e, struct stroke_params p, int want,
			    const char *why_has)
{
	const char *why = "unset";
	int got = envelope_check_stroke(e, &p, &why);

	if (got != want || (want == 0 && why != NULL) ||
	    (why_has && (!why || !strstr(why, why_has)))) {
		fprintf(stderr, "stroke %g deg %g Hz accel %g offset %g centre %g: got %d (%s), want %d (%s)\n",
			p.amplitude_deg, p.freq_hz, p.accel_dps2, p.offset_deg, p.centre_deg, got,
			why ? why : "NULL", want, why_has ? why_has : "-");
		fail();
	}
}

static void inside(const struct envelope *e, struct stroke_params p)
{
	check_stroke_is(e, p, 0, NULL);
}

static void outside(const struct envelope *e, struct stroke_params p, const char *why_has)
{
	check_stroke_is(e, p, -ERANGE, why_has);
}

static void config_is(const struct envelope *e, int want, const char *why_has)
{
	const char *why = "unset";
	int got = envelope_check_config(e, &why);

	if (got != want || (want == 0 && why != NULL) ||
	    (why_has && (!why || !strstr(why, why_has)))) {
		fprintf(stderr, "config: got %d (%s), want %d (%s)\n", got, why ? why : "NULL", want,
			why_has ? why_has : "-");
		fail();
	}
}

/* @x nudged by a relative 1e-9 (at least 1e-12) up or down. */
static double above(double x)
{
	return x + fmax(fabs(x) * 1e-9, 1e-12);
}

static double below(double x)
{
	return x - fmax(fabs(x) * 1e-9, 1e-12);
}

static double reg(double r)
{
	return r * STROKE_ACCEL_REG_DPS2;
}

static void the_defaults_are_a_valid_envelope_within_the_generator(void **state)
{
	struct envelope e = def();

	(void)state;
	config_is(&e, 0, NULL);
	assert_int_equal(envelope_check_config(&e, NULL), 0);
	assert_true(e.amplitude_max_deg <= STROKE_MAX_AMPLITUDE_DEG);
	assert_true(e.freq_max_hz <= STROKE_MAX_FREQ_HZ);
	assert_true(e.centre_max_abs_deg <= STROKE_MAX_CENTRE_DEG);
	assert_true(e.amplitude_min_deg == 1 && e.amplitude_max_deg == 120);
	assert_true(e.freq_min_hz == 0.05 && e.freq_max_hz == 2);
	assert_int_equal(e.accel_reg_min, 20);
	assert_int_equal(e.accel_reg_max, 100);
	assert_true(e.offset_min_deg == 0 && e.offset_max_deg == 40);
	assert_true(e.centre_max_abs_deg == 10);
	assert_true(e.pos_min_deg == -65 && e.pos_max_deg == 65);
	assert_true(e.mean_speed_max_dps == 432);
	inside(&e, mid());
}

static void each_configuration_limit_just_inside_and_just_outside(void **state)
{
	struct envelope e;

	(void)state;
	/* amplitude (0, 180], min < max */
	e = def(); e.amplitude_max_deg = STROKE_MAX_AMPLITUDE_DEG;
	config_is(&e, 0, NULL);
	e.amplitude_max_deg = above(STROKE_MAX_AMPLITUDE_DEG);
	config_is(&e, -EINVAL, "amplitude");
	e = def(); e.amplitude_min_deg = 1e-9;
	config_is(&e, 0, NULL);
	e.amplitude_min_deg = 0;
	config_is(&e, -EINVAL, "amplitude");
	e = def(); e.amplitude_min_deg = e.amplitude_max_deg;
	config_is(&e, -EINVAL, "amplitude_min_deg < amplitude_max_deg");
	/* freq (0, 5], min < max */
	e = def(); e.freq_max_hz = STROKE_MAX_FREQ_HZ;
	config_is(&e, 0, NULL);
	e.freq_max_hz = above(STROKE_MAX_FREQ_HZ);
	config_is(&e, -EINVAL, "freq");
	e = def(); e.freq_min_hz = 1e-9;
	config_is(&e, 0, NULL);
	e.freq_min_hz = 0;
	config_is(&e, -EINVAL, "freq");
	e = def(); e.freq_min_hz = e.freq_max_hz;
	config_is(&e, -EINVAL, "freq");
	/* accel registers: min <= max <= 32767 (one alpha alone is a choice) */
	e = def(); e.accel_reg_max = ENVELOPE_ACCEL_REG_LIMIT;
	config_is(&e, 0, NULL);
	e.accel_reg_max = ENVELOPE_ACCEL_REG_LIMIT + 1;
	config_is(&e, -EINVAL, "accel");
	e = def(); e.accel_reg_min = e.accel_reg_max;
	config_is(&e, 0, NULL);
	e.accel_reg_min = e.accel_reg_max + 1;
	config_is(&e, -EINVAL, "accel");
	/* offset (-180, 180), min < max */
	e = def(); e.offset_min_deg = nextafter(-180, 0); e.offset_max_deg = nextafter(180, 0);
	config_is(&e, 0, NULL);
	e.offset_min_deg = -180;
	config_is(&e, -EINVAL, "offset");
	e = def(); e.offset_max_deg = 180;
	config_is(&e, -EINVAL, "offset");
	e = def(); e.offset_min_deg = e.offset_max_deg;
	config_is(&e, -EINVAL, "offset");
	/* centre [0, 90] */
	e = def(); e.centre_max_abs_deg = 0;
	config_is(&e, 0, NULL);
	e.centre_max_abs_deg = -1e-12;
	config_is(&e, -EINVAL, "centre_max_abs_deg");
	e.centre_max_abs_deg = STROKE_MAX_CENTRE_DEG;
	config_is(&e, 0, NULL);
	e.centre_max_abs_deg = above(STROKE_MAX_CENTRE_DEG);
	config_is(&e, -EINVAL, "centre_max_abs_deg");
	/* positions [-180, 180], min < max */
	e = def(); e.pos_min_deg = -180; e.pos_max_deg = 180;
	config_is(&e, 0, NULL);
	e.pos_min_deg = below(-180);
	config_is(&e, -EINVAL, "position");
	e = def(); e.pos_max_deg = above(180);
	config_is(&e, -EINVAL, "position");
	e = def(); e.pos_min_deg = e.pos_max_deg;
	config_is(&e, -EINVAL, "position");
	/* speed > 0 */
	e = def(); e.mean_speed_max_dps = 1e-9;
	config_is(&e, 0, NULL);
	e.mean_speed_max_dps = 0;
	config_is(&e, -EINVAL, "mean_speed_max_dps");
}

static void nan_and_infinities_in_any_limit_are_refused(void **state)
{
	struct envelope e;

	(void)state;
	for (size_t i = 0; i < sizeof(bad_values) / sizeof(bad_values[0]); i++) {
		double v = bad_values[i];
		double *f[11];

		e = def();
		f[0] = &e.amplitude_min_deg;
		f[1] = &e.amplitude_max_deg;
		f[2] = &e.freq_min_hz;
		f[3] = &e.freq_max_hz;
		f[4] = &e.offset_min_deg;
		f[5] = &e.offset_max_deg;
		f[6] = &e.centre_max_abs_deg;
		f[7] = &e.pos_min_deg;
		f[8] = &e.pos_max_deg;
		f[9] = &e.mean_speed_max_dps;
		f[10] = NULL;
		for (int k = 0; f[k]; k++) {
			const char *why = NULL;
			double keep = *f[k];

			*f[k] = v;
			if (envelope_check_config(&e, &why) != -EINVAL || !why) {
				fprintf(stderr, "config field %d = %g accepted\n", k, v);
				fail();
			}
			*f[k] = keep;
		}
		config_is(&e, 0, NULL);
	}
}

/* A broken envelope (not checked, or checked and ignored) refuses every
 * stroke and every goal, never lets one through. */
static void a_nan_limit_lets_nothing_through(void **state)
{
	struct envelope e = def();

	(void)state;
	e.amplitude_max_deg = NAN;
	outside(&e, mid(), "amplitude_deg");
	e = def();
	e.mean_speed_max_dps = NAN;
	outside(&e, mid(), "mean speed");
	e = def();
	e.pos_max_deg = NAN;
	assert_false(envelope_goal_ok(&e, 0));
	outside(&e, mid(), "extremes");
}

static void each_stroke_parameter_just_inside_and_just_outside(void **state)
{
	struct envelope e = def();
	struct stroke_params p;

	(void)state;
	/* amplitude [1, 120] */
	p = mid(); p.amplitude_deg = 120;
	inside(&e, p);
	p.amplitude_deg = above(120);
	outside(&e, p, "amplitude_deg is outside the envelope");
	p.amplitude_deg = 1;
	inside(&e, p);
	p.amplitude_deg = below(1);
	outside(&e, p, "amplitude_deg");
	/* freq [0.05, 2] (100 deg at 2 Hz: 400 deg/s, under the speed limit) */
	p = mid(); p.freq_hz = 2;
	inside(&e, p);
	p.freq_hz = above(2);
	outside(&e, p, "freq_hz is outside the envelope");
	p.freq_hz = 0.05;
	inside(&e, p);
	p.freq_hz = below(0.05);
	outside(&e, p, "freq_hz");
	/* accel: 0, or the nearest register in [20, 100] */
	p = mid(); p.accel_dps2 = 0;
	inside(&e, p);
	p.accel_dps2 = reg(20);
	inside(&e, p);
	p.accel_dps2 = reg(19.51);
	inside(&e, p);
	p.accel_dps2 = reg(19.49);
	outside(&e, p, "accel_dps2 is outside the envelope");
	p.accel_dps2 = reg(100);
	inside(&e, p);
	p.accel_dps2 = reg(100.49);
	inside(&e, p);
	p.accel_dps2 = reg(100.51);
	outside(&e, p, "accel_dps2");
	p.accel_dps2 = 1e-9;
	outside(&e, p, "accel_dps2");
	/* offset [0, 40] */
	p = mid(); p.offset_deg = 40;
	inside(&e, p);
	p.offset_deg = above(40);
	outside(&e, p, "offset_deg is outside the envelope");
	p.offset_deg = 0;
	inside(&e, p);
	p.offset_deg = -1e-12;
	outside(&e, p, "offset_deg");
	/* centre [-10, 10] */
	p = mid(); p.centre_deg = 10;
	inside(&e, p);
	p.centre_deg = above(10);
	outside(&e, p, "centre_deg is outside the envelope");
	p.centre_deg = -10;
	inside(&e, p);
	p.centre_deg = below(-10);
	outside(&e, p, "centre_deg");
	/* extremes within [-65, 65]: 120 deg may shift 5 deg each way */
	p = mid(); p.amplitude_deg = 120; p.centre_deg = 5;
	inside(&e, p);
	p.centre_deg = 5 + 1e-9;
	outside(&e, p, "extremes");
	p.centre_deg = -5;
	inside(&e, p);
	p.centre_deg = -5 - 1e-9;
	outside(&e, p, "extremes");
	/* mean speed <= 432 deg/s: 108 deg in a 0.25 s stroke (2 Hz) is 432 */
	p = stroke(108, 2, 0, 0, 0);
	inside(&e, p);
	p.amplitude_deg = above(108);
	outside(&e, p, "mean speed");
	/* the shorter stroke counts: offset 40 at 1.3 Hz, 120 deg (401 deg/s) */
	inside(&e, stroke(120, 1.3, 0, 40, 0));
	outside(&e, stroke(120, 2, 0, 0, 0), "mean speed");
	/* 100 deg at 2 Hz: 400 deg/s each way; offset 20, a 450 deg/s power
	 * stroke; offset -20 (allowed here), a 450 deg/s recovery */
	inside(&e, stroke(100, 2, 0, 0, 0));
	outside(&e, stroke(100, 2, 0, 20, 0), "mean speed");
	e.offset_min_deg = -40;
	outside(&e, stroke(100, 2, 0, -20, 0), "mean speed");
	inside(&e, stroke(100, 1, 0, -20, 0));
}

/* Not strokes at all: stroke_plan()'s -EINVAL and its reason. */
static void nan_and_infinities_in_any_stroke_parameter_are_invalid(void **state)
{
	struct envelope e = def();

	(void)state;
	for (size_t i = 0; i < sizeof(bad_values) / sizeof(bad_values[0]); i++) {
		double v = bad_values[i];
		struct stroke_params p;

		p = mid(); p.amplitude_deg = v;
		check_stroke_is(&e, p, -EINVAL, "amplitude_deg");
		p = mid(); p.freq_hz = v;
		check_stroke_is(&e, p, -EINVAL, "freq_hz");
		p = mid(); p.accel_dps2 = v;
		check_stroke_is(&e, p, -EINVAL, "accel_dps2");
		p = mid(); p.offset_deg = v;
		check_stroke_is(&e, p, -EINVAL, "offset_deg");
		p = mid(); p.centre_deg = v;
		check_stroke_is(&e, p, -EINVAL, "centre_deg");
	}
	/* beyond the generator's own limits is invalid too, not out of range */
	check_stroke_is(&e, stroke(181, 0.5, 0, 0, 0), -EINVAL, "amplitude_deg");
	check_stroke_is(&e, stroke(100, 6, 0, 0, 0), -EINVAL, "freq_hz");
	check_stroke_is(&e, stroke(100, 0.5, -1, 0, 0), -EINVAL, "accel_dps2");
	assert_int_equal(envelope_check_stroke(&e, &(struct stroke_params){0}, NULL), -EINVAL);
}

static void goals_inside_the_position_limits_only(void **state)
{
	struct envelope e = def();

	(void)state;
	assert_true(envelope_goal_ok(&e, 0));
	assert_true(envelope_goal_ok(&e, 65));
	assert_true(envelope_goal_ok(&e, -65));
	assert_false(envelope_goal_ok(&e, above(65)));
	assert_false(envelope_goal_ok(&e, below(-65)));
	for (size_t i = 0; i < sizeof(bad_values) / sizeof(bad_values[0]); i++)
		assert_false(envelope_goal_ok(&e, bad_values[i]));
}

/* The paper's sweeps (amplitude 60..120 x 0.3..1.0 Hz; accel 0 or alpha
 * 100, offsets 0/10/20), and beyond: up to 1.3 Hz, register 20, offset 40. */
static void the_papers_grid_is_inside_the_defaults(void **state)
{
	static const double offsets[] = {0, 10, 20, 40};
	static const double regs[] = {0, 20, 100};
	struct envelope e = def();
	int n = 0;

	(void)state;
	for (int a = 60; a <= 120; a += 10)
		for (int f = 3; f <= 13; f++)
			for (int o = 0; o < 4; o++)
				for (int r = 0; r < 3; r++) {
					inside(&e, stroke(a, f / 10.0, reg(regs[r]), offsets[o], 0));
					n++;
				}
	assert_int_equal(n, 7 * 11 * 4 * 3);
}

/* Every stroke tests/models/swim, aalr-model's ctests and `make demo` row. */
static void every_stroke_the_models_and_the_demo_row_is_inside(void **state)
{
	struct envelope e = def();

	(void)state;
	inside(&e, stroke(110, 1.0, reg(100), 0, 0));   /* make demo, aalr_model_point_accel */
	inside(&e, stroke(110, 1.0, 2146.0, 0, 0));     /* test_swim's ALPHA */
	inside(&e, stroke(120, 1.0, 2146.0, 0, 0));
	inside(&e, stroke(110, 1.0, 0, 20, 0));         /* the offset-20 point, aalr_model_param */
	inside(&e, stroke(100, 0.7, 0, 10, 0));         /* determinism */
	inside(&e, stroke(90, 0.8, 0, 0, 0));           /* planar vs rail */
	inside(&e, stroke(120, 1.0, 0, 0, 0));          /* swim_config_default */
	inside(&e, stroke(60, 0.2, 0, 0, 0));           /* held-arm forces */
	inside(&e, stroke(120, 0.3, 0, 0, 0));
	inside(&e, stroke(30, 2.0, 0, 0, 0));           /* 5 s need 10 cycles */
	inside(&e, stroke(2, 0.1, 0, 0, 0));            /* the yaw-damping check */
	for (int o = 0; o <= 20; o += 10)               /* the swimbench protocol */
		for (int acc = 0; acc < 2; acc++)
			inside(&e, stroke(120, 1.0, acc ? reg(100) : 0, o, 0));
}

static void checking_strokes_and_goals_never_allocates(void **state)
{
	struct envelope e = def();
	const char *why = NULL;
	unsigned ok = 0;

	(void)state;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 20000; i++) {
		struct stroke_params p = stroke(50 + (i % 90), 0.2 + (i % 17) * 0.1, (i % 3) ? reg(i % 120) : 0,
						(i % 50) - 5, (i % 21) - 10);

		ok += envelope_check_config(&e, &why) == 0;
		ok += envelope_check_stroke(&e, &p, &why) == 0;
		ok += envelope_goal_ok(&e, (i % 200) - 100.0);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(ok > 20000); /* the loop ran, some inside, some not */
	assert_true(ok < 60000);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_defaults_are_a_valid_envelope_within_the_generator),
		cmocka_unit_test(each_configuration_limit_just_inside_and_just_outside),
		cmocka_unit_test(nan_and_infinities_in_any_limit_are_refused),
		cmocka_unit_test(a_nan_limit_lets_nothing_through),
		cmocka_unit_test(each_stroke_parameter_just_inside_and_just_outside),
		cmocka_unit_test(nan_and_infinities_in_any_stroke_parameter_are_invalid),
		cmocka_unit_test(goals_inside_the_position_limits_only),
		cmocka_unit_test(the_papers_grid_is_inside_the_defaults),
		cmocka_unit_test(every_stroke_the_models_and_the_demo_row_is_inside),
		cmocka_unit_test(checking_strokes_and_goals_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

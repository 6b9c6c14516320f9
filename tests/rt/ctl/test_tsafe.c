/* SPDX-License-Identifier: MIT */
/* Every heater safety check at its boundary with a simulated clock: just
 * under, no fault; just over, the heater off at that step, latched, with
 * the check and its setting named; reset refused while the cause persists.
 * The heating-failed check on scripted readings (the plant model's runs are
 * test_heater_scenarios). */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tsafe.h"

#define S 1000000000ll
#define MS 1000000ll

static struct tsafe_config cfg;

static int setup(void **state)
{
	(void)state;
	tsafe_config_default(&cfg);
	return 0;
}

static struct tsafe_input at(int64_t now, double t)
{
	return (struct tsafe_input){.now_ns = now, .temp_c = t, .age_ns = 100 * MS,
				    .target_c = 40, .duty = 0.2, .duty_max = 1,
				    .medium = TOBSERVE_AIR, .ambient_c = 20};
}

static char why[300];

static void init_refuses_nonsense(void **state)
{
	struct tsafe s;
	struct tsafe_config c = cfg;

	(void)state;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), 0);
	c.min_c = 70;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.lease_ns = 0;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	/* Issue 11: max_c = NaN was accepted, and then 500 degC passed. */
	c = cfg;
	c.max_c = NAN;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.max_c = INFINITY;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.min_c = -INFINITY;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.min_c = NAN;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.fail_margin_c = NAN;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.disagree_c = INFINITY;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.reset_hyst_c = NAN;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.target_margin_c = 100;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.model.heater_w = NAN;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.model.g_out_w_k[TOBSERVE_ROWING] = INFINITY;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	c = cfg;
	c.model.ga_latent_j_kg = 0;
	assert_int_equal(tsafe_init(&s, &c, 0, NULL), -EINVAL);
	{
		const char *w = NULL;
		struct tsafe before;

		c = cfg;
		c.max_c = NAN;
		assert_int_equal(tsafe_init(&s, &cfg, 0, &w), 0);
		assert_null(w);
		before = s;
		assert_int_equal(tsafe_init(&s, &c, 0, &w), -EINVAL);
		assert_string_equal(w, "min_c and max_c must be finite, min_c below max_c");
		assert_memory_equal(&s, &before, sizeof(s)); /* nothing changed */
		c = cfg;
		c.model.heater_w = INFINITY;
		assert_int_equal(tsafe_init(&s, &c, 0, &w), -EINVAL);
		assert_non_null(strstr(w, "model:"));
	}
}

/* The defaults are the VSJ's (derivation in tsafe.c and tobserve.c). */
static void the_defaults_are_derived_from_the_joint(void **state)
{
	struct tsafe s;

	(void)state;
	assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
	assert_true(cfg.min_c == -20 && cfg.max_c == 60 && cfg.target_margin_c == 10);
	assert_true(cfg.reset_hyst_c == 5 && cfg.disagree_ns == 3 * S && cfg.lease_ns == 1 * S);
	assert_true(fabs(cfg.model.heater_w - 3.94) < 0.01);
	assert_true(fabs(cfg.model.c_heater_j_k - 4.99) < 0.01);
	assert_true(fabs(cfg.model.c_cover_j_k - 3.21) < 0.01);
	assert_true(fabs(cfg.model.g_gc_w_k - 0.64) < 1e-9);
	assert_true(fabs(cfg.model.g_out_w_k[TOBSERVE_AIR] - 0.0334) < 0.0001);
	assert_true(fabs(cfg.model.g_out_w_k[TOBSERVE_WATER] - 0.537) < 0.001);
	assert_true(fabs(cfg.model.g_out_w_k[TOBSERVE_ROWING] - 0.710) < 0.001);
	assert_true(fabs(cfg.model.ga_mass_kg * cfg.model.ga_latent_j_kg - 454.2) < 0.1);
	assert_true(cfg.model.melt_c == 29.76);
}

static void max_and_min_temperature(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 60.0);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	assert_true(tsafe_check(&s, &in));
	in.temp_c = 60.01;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "max_temp: 60.0 degC above max_c 60.0"));
	in.temp_c = 30; /* latched: fine inputs do not clear it */
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, -20.01);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MIN_TEMP);
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, INFINITY);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_INVALID);
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 30);
	in.redundant = true;
	in.temp2_c = 61;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
}

/* Issue 11: `temp_c > max_c` let a NaN through, heating allowed. Every
 * input that is not a finite, valid value trips, on its own. */
static void a_nan_or_inf_input_trips(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY};
	struct tsafe s;

	(void)state;
	for (size_t k = 0; k < 3; k++) {
		for (int field = 0; field < 7; field++) {
			struct tsafe_input in = at(0, 30);

			in.redundant = field == 1;
			in.temp2_c = field == 1 ? bad[k] : 30;
			if (field == 0)
				in.temp_c = bad[k];
			if (field == 2)
				in.ambient_c = bad[k];
			if (field == 3)
				in.duty = bad[k];
			if (field == 4)
				in.target_c = bad[k];
			if (field == 5)
				in.duty_max = bad[k];
			if (field == 6)
				in.supply_v = bad[k];
			assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
			assert_false(tsafe_check(&s, &in));
			assert_int_equal(tsafe_fault(&s), TSAFE_INVALID);
			assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "invalid_input"));
		}
	}
	{
		struct tsafe_input in = at(0, 30);

		in.medium = (enum tobserve_medium)7;
		assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
		assert_false(tsafe_check(&s, &in));
		assert_int_equal(tsafe_fault(&s), TSAFE_INVALID);
		in = at(0, 30);
		in.duty = 1.5;
		assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
		assert_false(tsafe_check(&s, &in));
		in = at(0, 30);
		in.supply_v = -1;
		assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
		assert_false(tsafe_check(&s, &in));
		assert_int_equal(tsafe_fault(&s), TSAFE_INVALID);
	}
}

static void stale_sensor(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 30);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.age_ns = 3 * S;
	assert_true(tsafe_check(&s, &in));
	in.age_ns = 3 * S + 1;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_STALE);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "stale after 3.00 s"));
}

/* Issue 11: one 100 ms glitch latched; now they must disagree for
 * disagree_ns (3 s). */
static void redundant_sensors_must_disagree_for_a_while(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 30);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.redundant = true;
	in.age2_ns = 100 * MS;
	in.temp2_c = 35; /* 5.0 apart: not more than disagree_c */
	assert_true(tsafe_check(&s, &in));
	in.now_ns = 100 * MS;
	in.temp2_c = 36; /* one glitch */
	tsafe_renew(&s, in.now_ns);
	assert_true(tsafe_check(&s, &in));
	for (t = 200 * MS; t < 10 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp2_c = 30.5;
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
	for (int64_t t0 = t; t < t0 + 3 * S; t += 100 * MS) {
		in.now_ns = t;
		in.temp2_c = 36;
		tsafe_renew(&s, t);
		assert_true(tsafe_check(&s, &in));
	}
	in.now_ns = t;
	tsafe_renew(&s, t);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_DISAGREE);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "6.0 degC apart"));
}

static void lease_runs_out_without_fresh_pid_output(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 30);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.now_ns = 1 * S;
	assert_true(tsafe_check(&s, &in));
	in.now_ns = 1 * S + 1;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_fault(&s), TSAFE_LEASE);
}

/* Issue 11: the lease was looked at only when the PID ran, so a frozen PID
 * never tripped it. tsafe_check_cycle() runs every RT cycle on its own. */
static void the_lease_is_checked_every_cycle_without_the_pid(void **state)
{
	struct tsafe s;
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	tsafe_renew(&s, 5 * S);
	for (t = 5 * S; t <= 6 * S; t += MS)
		assert_true(tsafe_check_cycle(&s, t));
	assert_false(tsafe_check_cycle(&s, t));
	assert_int_equal(tsafe_fault(&s), TSAFE_LEASE);
	assert_false(tsafe_check_cycle(&s, t + MS));
	tsafe_renew(&s, t); /* latched: a late renewal does not clear it */
	assert_false(tsafe_check_cycle(&s, t + 2 * MS));
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "lease"));
}

/* Issue 11: +Inf, 100 degC, -5 degC (with min 0) or -Inf were taken. */
static void a_target_outside_min_to_max_minus_margin_is_refused(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY, 100, 50.01, -20.01, -1e300};
	const char *w = NULL;

	(void)state;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		w = NULL;
		assert_int_equal(tsafe_target_check(&cfg, bad[k], &w), -EINVAL);
		assert_non_null(w);
	}
	assert_int_equal(tsafe_target_check(&cfg, NAN, &w), -EINVAL);
	assert_string_equal(w, "target not a finite number");
	assert_int_equal(tsafe_target_check(&cfg, 100, &w), -EINVAL);
	assert_string_equal(w, "target above max_c - target_margin_c");
	assert_int_equal(tsafe_target_check(&cfg, -25, &w), -EINVAL);
	assert_string_equal(w, "target below min_c");
	assert_int_equal(tsafe_target_check(&cfg, 50, &w), 0);
	assert_null(w);
	assert_int_equal(tsafe_target_check(&cfg, 40, NULL), 0);
	assert_int_equal(tsafe_target_check(&cfg, -20, NULL), 0);
}

/* Feed @s readings from @read(t) at the PID rate with @duty from @from_ns
 * for @span_ns; returns the time it tripped, or -1. */
static int64_t feed(struct tsafe *s, struct tsafe_input *in, double (*read)(double t_s),
		    int64_t from_ns, int64_t span_ns)
{
	for (int64_t t = from_ns; t < from_ns + span_ns; t += 100 * MS) {
		in->now_ns = t;
		in->temp_c = read((double)t / 1e9);
		tsafe_renew(s, t);
		if (!tsafe_check(s, in))
			return t;
	}
	return -1;
}

/* Heating at 0.3 degC/s from 10 to 25 degC, then stuck there. */
static double rise_then_stuck_at_25(double t)
{
	return t < 50 ? 10 + 0.3 * t : 25;
}

/* Issue 11: after a gain window that saw progress a plateau disarmed the
 * check, so a sensor that stopped following (off the joint, or the heater
 * gone) at full duty went on for ever. A plateau away from the melting point
 * at full duty trips HEATING_FAILED within seconds of the model's bound
 * passing it. */
static void a_plateau_away_from_the_melting_point_trips_heating_failed(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 10);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 1;
	t = feed(&s, &in, rise_then_stuck_at_25, 0, 300 * S);
	assert_true(t > 50 * S && t < 80 * S);
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)),
			       "plateau away from the melting point"));
	/* The PID's maximum below 0.9 (issue 11: the old check never ran): the
	 * bound is at the applied duty, so 0.85 trips the same way. */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 10);
	in.duty = 0.85;
	in.duty_max = 0.85;
	t = feed(&s, &in, rise_then_stuck_at_25, 0, 300 * S);
	assert_true(t > 50 * S && t < 90 * S);
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
}

/* At the melting point the cover sits at ~29.4 degC. */
static double rise_then_melt_plateau(double t)
{
	return t < 64 ? 10 + 0.3 * t : 29.2;
}

/* The melt holds the cover for ~110 s in a normal heat: legitimate for as
 * long as the latent heat (454 J) at the bound's 3.94 W explains, with the
 * bound's margins; past that, HEATING_FAILED naming the melt. */
static void a_melt_plateau_is_legitimate_only_as_long_as_the_latent_heat_explains(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 10);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 1;
	t = feed(&s, &in, rise_then_melt_plateau, 0, 600 * S);
	print_message("melt plateau from 64 s tripped at %.1f s\n", (double)t / 1e9);
	assert_true(t > (64 + 115) * S && t < (64 + 240) * S);
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)),
			       "plateau at the melting point longer than the latent heat"));
}

static double held_then_falling(double t)
{
	return t < 20 ? 40 : 40 - 0.1 * (t - 20);
}

/* Holding 40, the reading falls while the PID heats hard: HEATING_FAILED. */
static void a_fall_while_heating_hard_trips(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 40);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 0.25;
	assert_int_equal(feed(&s, &in, held_then_falling, 0, 20 * S), -1);
	in.duty = 1;
	t = feed(&s, &in, held_then_falling, 20 * S, 120 * S);
	assert_true(t > 20 * S && t < 35 * S);
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "fell while heating"));
	/* The same fall with the heater off (target 0) is no heater fault. */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 40);
	in.target_c = 0;
	in.duty = 0;
	assert_int_equal(feed(&s, &in, held_then_falling, 0, 200 * S), -1);
}

static double flat_26(double t)
{
	(void)t;
	return 26;
}

/* A working heater losing to 20 degC water: full duty, flat at 26, below
 * 40. Not a fault (not runaway either): "target unreachable". */
static void a_working_heater_losing_to_the_water_is_unreachable_not_a_fault(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 26);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 1;
	in.medium = TOBSERVE_WATER;
	assert_int_equal(feed(&s, &in, flat_26, 0, 15 * S), -1);
	assert_false(tsafe_unreachable(&s));
	assert_int_equal(feed(&s, &in, flat_26, 15 * S, 600 * S), -1);
	assert_true(tsafe_unreachable(&s));
	assert_int_equal(tsafe_fault(&s), TSAFE_OK);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "target unreachable"));
	assert_true(tsafe_bound_c(&s) < 26);
	/* The same in air is a heater that does not work. */
	tsafe_init(&s, &cfg, 0, NULL);
	in.medium = TOBSERVE_AIR;
	assert_true(feed(&s, &in, flat_26, 0, 600 * S) > 0);
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
	assert_false(tsafe_unreachable(&s));
}

/* From 39.6 degC (reached: within 0.5 of 40) drifting down 0.02 degC/s to
 * 36.9 (the bound, at duty 0.2, falls faster: no heater fault), then flat. */
static double drifting_to_36_9(double t)
{
	return fmax(39.6 - 0.02 * t, 36.9);
}

/* Reached, then more than runaway_hyst_c below for runaway_ns while the PID
 * is not heating hard: RUNAWAY. Heating hard there is the observer's. */
static void dropping_below_the_target_too_long_is_a_runaway(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 39.5);
	int64_t t;

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 0.2;
	t = feed(&s, &in, drifting_to_36_9, 0, 300 * S);
	/* below 37 from 130.1 s; more than 60 s later */
	print_message("runaway at %.1f s\n", (double)t / 1e9);
	assert_true(t >= 190 * S && t <= 190 * S + 300 * MS);
	assert_int_equal(tsafe_fault(&s), TSAFE_RUNAWAY);
	assert_non_null(strstr(tsafe_describe(&s, why, sizeof(why)), "runaway: 3.1 degC"));
	/* A new target is first reached, not a runaway. */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 39);
	in.duty = 0.2;
	assert_int_equal(feed(&s, &in, drifting_to_36_9, 0, 100 * MS), -1);
	in.target_c = 50;
	assert_int_equal(feed(&s, &in, drifting_to_36_9, 100 * MS, 300 * S), -1);
	/* Heating hard below the target is not a runaway (it is the observer's:
	 * in water a heater at its maximum losing). */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 39);
	in.duty = 1;
	in.medium = TOBSERVE_ROWING;
	assert_int_equal(feed(&s, &in, drifting_to_36_9, 0, 300 * S), -1);
}

static double held_40_then_drifting_to_38_5(double t)
{
	return t < 10 ? 40 : fmax(40 - 0.02 * (t - 10), 38.5);
}

static double held_42_then_drifting_to_38_5(double t)
{
	return t < 10 ? 42 : fmax(42 - 0.02 * (t - 10), 38.5);
}

/* Issue 11: a target raised by less than runaway_hyst_c did not re-arm the
 * climb, so the old "reached" stood for the new target and a reading that
 * had not yet climbed counted toward a runaway. Any change re-arms
 * (Marlin's rule): the new target must be reached first. */
static void any_target_change_rearms_the_climb(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 40);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	in.duty = 0.15;
	assert_int_equal(feed(&s, &in, held_40_then_drifting_to_38_5, 0, 10 * S), -1);
	in.target_c = 42; /* +2: within runaway_hyst_c */
	assert_int_equal(feed(&s, &in, held_40_then_drifting_to_38_5, 10 * S, 300 * S), -1);
	assert_int_equal(tsafe_fault(&s), TSAFE_OK);
	/* Had 42 been reached, the same fall is a runaway. */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, 42);
	in.duty = 0.15;
	in.target_c = 42;
	assert_true(feed(&s, &in, held_42_then_drifting_to_38_5, 0, 300 * S) > 0);
	assert_int_equal(tsafe_fault(&s), TSAFE_RUNAWAY);
}

/* Issue 11: a reset was taken at 59.99 after a 60 degC trip; now only below
 * max_c - reset_hyst_c (55). */
static void reset_is_refused_while_the_cause_persists(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 61);

	(void)state;
	tsafe_init(&s, &cfg, 0, NULL);
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	assert_int_equal(tsafe_fault(&s), TSAFE_MAX_TEMP);
	in.temp_c = 59.99;
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	in.temp_c = 55.01;
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	in.temp_c = NAN;
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	in.temp_c = 30;
	in.redundant = true;
	in.temp2_c = 57;
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	in.redundant = false;
	in.temp_c = 55;
	assert_int_equal(tsafe_reset(&s, &in), 0);
	assert_int_equal(tsafe_fault(&s), TSAFE_OK);
	assert_true(tsafe_check(&s, &in));
	assert_string_equal(tsafe_describe(&s, why, sizeof(why)), "ok");
	/* The same after a min_temp trip, from below. */
	tsafe_init(&s, &cfg, 0, NULL);
	in = at(0, -21);
	assert_false(tsafe_check(&s, &in));
	in.temp_c = -15.01;
	assert_int_equal(tsafe_reset(&s, &in), -EBUSY);
	in.temp_c = -15;
	assert_int_equal(tsafe_reset(&s, &in), 0);
}

/* Five minutes at the PID rate with the lease checked every 1 ms cycle: a
 * heat-up with a redundant sensor, a refused target, an overheat that
 * trips, a reset refused while it is hot and taken once it has cooled,
 * holding again, then a sensor that reads the air (HEATING_FAILED), water
 * where the target is unreachable, a NaN; no allocator call on any path. */
static void checking_tripping_and_resetting_never_allocates(void **state)
{
	struct tsafe s;
	struct tsafe_input in = at(0, 20);
	unsigned trips = 0, refused = 0, resets = 0, ok = 0, cycles = 0;
	const char *w;

	(void)state;
	assert_int_equal(tsafe_init(&s, &cfg, 0, NULL), 0);
	in.redundant = true;
	in.age2_ns = 100 * MS;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	assert_int_equal(tsafe_target_check(&cfg, NAN, &w), -EINVAL);
	for (int64_t t = 0; t < 300 * S; t += MS) {
		double secs = (double)t / S;

		cycles += tsafe_check_cycle(&s, t);
		if (t % (100 * MS))
			continue;
		in.now_ns = t;
		/* 20 -> 40 degC in 40 s, hold, 62 degC for a while from 150 s */
		in.temp_c = secs < 40 ? 20 + 0.5 * secs : (secs >= 150 && secs < 170) ? 62 : 40;
		in.temp2_c = in.temp_c + 0.5;
		in.duty = secs < 40 ? 1 : 0.2;
		tsafe_renew(&s, t);
		if (tsafe_check(&s, &in)) {
			ok++;
			continue;
		}
		trips += tsafe_fault(&s) != TSAFE_OK;
		if (tsafe_reset(&s, &in) == 0)
			resets++;
		else
			refused++;
	}
	/* The sensor off the joint, reading the air, at full duty. */
	in.redundant = false;
	in.duty = 1;
	for (int64_t t = 300 * S; t < 400 * S && tsafe_check(&s, &in); t += 100 * MS) {
		in.now_ns = t;
		in.temp_c = 20;
		tsafe_renew(&s, t);
	}
	assert_int_equal(tsafe_fault(&s), TSAFE_HEATING_FAILED);
	in.temp_c = 26;
	in.medium = TOBSERVE_WATER;
	assert_int_equal(tsafe_reset(&s, &in), 0);
	for (int64_t t = 400 * S; t < 500 * S; t += 100 * MS) {
		in.now_ns = t;
		tsafe_renew(&s, t);
		(void)tsafe_check(&s, &in);
	}
	assert_true(tsafe_unreachable(&s) && tsafe_bound_c(&s) < 26);
	in.temp_c = NAN;
	assert_false(tsafe_check(&s, &in));
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(trips > 0 && refused > 0 && resets == 1);
	print_message("ok %u, cycles %u, trips %u\n", ok, cycles, trips);
	assert_true(ok > 2000 && cycles > 250000);
	assert_int_equal(tsafe_fault(&s), TSAFE_INVALID);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(init_refuses_nonsense),
		cmocka_unit_test(the_defaults_are_derived_from_the_joint),
		cmocka_unit_test(max_and_min_temperature),
		cmocka_unit_test(a_nan_or_inf_input_trips),
		cmocka_unit_test(stale_sensor),
		cmocka_unit_test(redundant_sensors_must_disagree_for_a_while),
		cmocka_unit_test(lease_runs_out_without_fresh_pid_output),
		cmocka_unit_test(the_lease_is_checked_every_cycle_without_the_pid),
		cmocka_unit_test(a_target_outside_min_to_max_minus_margin_is_refused),
		cmocka_unit_test(a_plateau_away_from_the_melting_point_trips_heating_failed),
		cmocka_unit_test(a_melt_plateau_is_legitimate_only_as_long_as_the_latent_heat_explains),
		cmocka_unit_test(a_fall_while_heating_hard_trips),
		cmocka_unit_test(a_working_heater_losing_to_the_water_is_unreachable_not_a_fault),
		cmocka_unit_test(dropping_below_the_target_too_long_is_a_runaway),
		cmocka_unit_test(any_target_change_rearms_the_climb),
		cmocka_unit_test(reset_is_refused_while_the_cause_persists),
		cmocka_unit_test(checking_tripping_and_resetting_never_allocates),
	};

	return cmocka_run_group_tests(tests, setup, NULL);
}

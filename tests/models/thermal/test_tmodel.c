/* SPDX-License-Identifier: MIT */
/* The VSJ heat model against models.md's expected results (within 5 %). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tmodel.h"

#define DT 0.05

static bool within(double v, double want, double frac)
{
	return fabs(v - want) <= frac * fabs(want);
}

/* The simulator steps the joints beside the servos. */
static void stepping_never_allocates(void **state)
{
	struct tmodel_config c;
	struct tmodel m;

	(void)state;
	tmodel_config_default(&c);
	tmodel_init(&m, &c);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 20000; i++)
		tmodel_step(&m, i % 4 ? 1.0 : 0.0, DT);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(m.t_cover > c.start_c);
}

static void the_string_power_matches_the_electrical_check(void **state)
{
	struct tmodel_config c;

	(void)state;
	tmodel_config_default(&c);
	/* 90 % charge: 1.81 A, 15.7 W in the string, 5.2 W per joint. */
	assert_true(within(tmodel_string_power_w(&c, 1.0), 15.7, 0.01));
	assert_true(tmodel_string_power_w(&c, 0.0) == 0);
	c.soc = 0.5;
	assert_true(tmodel_string_power_w(&c, 1.0) < 15.7);
}

/* 10 degC, 20 degC air, full power: melting 58 s, liquid 179 s, cover 40 degC 201 s. */
static void heating_in_air_takes_about_200_s(void **state)
{
	struct tmodel_config c;
	struct tmodel m;
	double melt = -1, liquid = -1, c40 = -1, plateau_lo = 99, plateau_hi = 0;

	(void)state;
	tmodel_config_default(&c);
	tmodel_init(&m, &c);
	for (int i = 1; i <= 18000; i++) { /* 900 s */
		double t = i * DT;

		tmodel_step(&m, 1.0, DT);
		if (melt < 0 && m.phi > 0)
			melt = t;
		if (liquid < 0 && m.phi >= 1)
			liquid = t;
		if (c40 < 0 && m.t_cover >= 40)
			c40 = t;
		if (t > 80 && t < 150) { /* the cover's melting plateau */
			plateau_lo = fmin(plateau_lo, m.t_cover);
			plateau_hi = fmax(plateau_hi, m.t_cover);
		}
	}
	assert_true(within(melt, 58, 0.05));
	assert_true(within(liquid, 179, 0.05));
	assert_true(within(c40, 201, 0.05));
	assert_true(plateau_hi - plateau_lo < 1.0 && plateau_lo > 28.5 && plateau_hi < 29.8);
	/* Left on for 900 s: heater layer 124, cover 112 degC and rising (the
	 * over-temperature check is needed). */
	assert_true(within(m.t_heater, 124, 0.05) && within(m.t_cover, 112, 0.05));
}

/* Full power cannot melt the gallium in 20 degC water: 29.4 still, 27.9 rowing. */
static void water_holds_the_gallium_below_its_melting_point(void **state)
{
	struct tmodel_config c;
	struct tmodel m;

	(void)state;
	tmodel_config_default(&c);
	c.h_w_m2k = TMODEL_H_WATER;
	tmodel_init(&m, &c);
	for (int i = 0; i < 40000; i++)
		tmodel_step(&m, 1.0, DT);
	assert_true(fabs(m.t_ga - 29.4) < 0.2);
	assert_true(m.phi == 0);
	c.h_w_m2k = TMODEL_H_ROWING;
	tmodel_init(&m, &c);
	for (int i = 0; i < 40000; i++)
		tmodel_step(&m, 1.0, DT);
	assert_true(fabs(m.t_ga - 27.9) < 0.2);
}

/* After a full melt: liquid far below T_m in 20 degC air (supercooled); in
 * 5 degC water it nucleates at ~47 s and is solid at ~85 s, recalescing. */
static void liquid_gallium_supercools_then_freezes_with_recalescence(void **state)
{
	struct tmodel_config c;
	struct tmodel m, air, water;
	double nucleate = -1, solid = -1, jump = 0, before = 0;

	(void)state;
	tmodel_config_default(&c);
	tmodel_init(&m, &c);
	while (m.t_cover < 40)
		tmodel_step(&m, 1.0, DT);
	assert_true(m.phi == 1);
	air = m;
	water = m;
	water.cfg.ambient_c = 5;
	water.cfg.h_w_m2k = TMODEL_H_WATER;
	for (int i = 0; i < 20000; i++)
		tmodel_step(&air, 0, DT);
	assert_true(air.phi == 1 && air.t_ga < TMODEL_MELT_C - 8);
	for (int i = 1; i <= 4000; i++) {
		double t = i * DT;

		before = water.t_ga;
		tmodel_step(&water, 0, DT);
		if (nucleate < 0 && water.seed) {
			nucleate = t;
			jump = water.t_ga - before;
		}
		if (solid < 0 && water.phi <= 0)
			solid = t;
	}
	assert_true(within(nucleate, 47, 0.05));
	assert_true(within(solid, 85, 0.05));
	assert_true(jump > 15); /* back up toward 29.76 degC at once */
}

/* models.md prints the stiffness table to two significant figures; the model
 * must round to those figures (half a unit in the last printed place). */
static bool rounds_to(double v, double printed, double last_place)
{
	return fabs(v - printed) <= 0.5 * last_place + 1e-12;
}

static void stiffness_falls_as_the_gallium_melts(void **state)
{
	(void)state;
	struct tmodel_stiffness s0, s5, s1;

	tmodel_joint_stiffness(0.0, &s0);
	tmodel_joint_stiffness(0.5, &s5);
	tmodel_joint_stiffness(1.0, &s1);

	assert_true(rounds_to(s0.k_rowing_nm_rad, 0.054, 0.001));
	assert_true(rounds_to(s5.k_rowing_nm_rad, 0.016, 0.001));
	assert_true(rounds_to(s1.k_rowing_nm_rad, 0.006, 0.001));
	assert_true(rounds_to(s0.yield_nm, 0.029, 0.001));
	assert_true(rounds_to(s5.yield_nm, 0.017, 0.001));
	assert_true(s1.yield_nm == 0.0);
	assert_true(rounds_to(s0.k_vert_nm_rad, 49.2, 0.1));
	assert_true(rounds_to(s5.k_vert_nm_rad, 24.6, 0.1));
	assert_true(rounds_to(s1.k_vert_nm_rad, 0.10, 0.01));

	/* monotone in phi; out-of-range fractions clamp */
	struct tmodel_stiffness lo, hi;
	tmodel_joint_stiffness(-1.0, &lo);
	tmodel_joint_stiffness(2.0, &hi);
	assert_true(lo.k_rowing_nm_rad == s0.k_rowing_nm_rad);
	assert_true(hi.k_rowing_nm_rad == s1.k_rowing_nm_rad);
	double prev = 1e9;
	for (int i = 0; i <= 20; i++) {
		struct tmodel_stiffness s;
		tmodel_joint_stiffness(i / 20.0, &s);
		assert_true(s.k_rowing_nm_rad <= prev);
		prev = s.k_rowing_nm_rad;
	}
}

/* The initial phase follows the initial temperature (issue 13: `heat
 * --start 35` began solid above T_m, `--start 50` never became "all
 * liquid"): above T_m liquid, below solid, at exactly T_m start_liquid. */
static void the_initial_phase_follows_the_initial_temperature(void **state)
{
	static const struct {
		double start_c, start_liquid, phi;
	} cases[] = {
		{35, 0, 1},         /* above: liquid whatever start_liquid says */
		{50, 0, 1},
		{29.77, 0, 1},
		{TMODEL_MELT_C, 0, 0},   /* at T_m: the default is solid */
		{TMODEL_MELT_C, 0.5, 0.5},
		{TMODEL_MELT_C, 1, 1},
		{TMODEL_MELT_C, NAN, 0}, /* a bad fraction is solid */
		{TMODEL_MELT_C, INFINITY, 0},
		{TMODEL_MELT_C, 2, 0},
		{29.75, 1, 0},      /* below: solid (no supercooled start) */
		{10, 1, 0},
		{-20, 0, 0},
	};
	struct tmodel_config c;
	struct tmodel m;

	(void)state;
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		tmodel_config_default(&c);
		c.start_c = cases[i].start_c;
		c.start_liquid = cases[i].start_liquid;
		tmodel_init(&m, &c);
		assert_true(m.phi == cases[i].phi);
		assert_true(m.seed == (cases[i].phi < 1));
		assert_true(m.t_ga == cases[i].start_c);
	}
}

/* From 50 degC the heating run starts liquid and says so; from 35 the
 * gallium is not first pulled down to T_m to melt (the cover keeps rising). */
static void a_heating_run_from_above_the_melting_point_starts_liquid(void **state)
{
	struct tmodel_config c;
	struct tmodel_heat_events ev;
	struct tmodel m;
	char line[160];

	(void)state;
	tmodel_config_default(&c);
	c.start_c = 50;
	tmodel_heat_run(&c, 1.0, 55, 600, 0, NULL, NULL, &ev);
	assert_true(ev.liquid_at_start);
	assert_true(ev.melt_s == 0 && ev.liquid_s == 0);
	assert_true(ev.reach_s > 0);
	tmodel_heat_describe(&ev, 55, 600, line, sizeof(line));
	assert_string_equal(strstr(line, "liquid from the start, cover at 55 degC ") == line ? "ok" : line, "ok");

	c.start_c = 35;
	tmodel_init(&m, &c);
	for (int i = 0; i < 200; i++) { /* 10 s at full power */
		tmodel_step(&m, 1.0, DT);
		assert_true(m.phi == 1);
		assert_true(m.t_ga > TMODEL_MELT_C + 4);
	}
}

/* Where full power leaves the cover: the long run's end, in still water
 * (below T_m: no melting ever, issue 13's autotune message) and in air. */
static void the_steady_cover_temperature_is_where_a_long_run_ends(void **state)
{
	static const double h[] = {TMODEL_H_AIR, TMODEL_H_WATER, TMODEL_H_ROWING};
	struct tmodel_config c;
	struct tmodel m;

	(void)state;
	for (int k = 0; k < 3; k++) {
		tmodel_config_default(&c);
		c.h_w_m2k = h[k];
		tmodel_init(&m, &c);
		for (int i = 0; i < 200000; i++) /* 10000 s */
			tmodel_step(&m, 1.0, DT);
		assert_true(fabs(m.t_cover - tmodel_steady_cover_c(&c, 1.0)) < 0.05);
	}
	tmodel_config_default(&c);
	c.h_w_m2k = TMODEL_H_WATER;
	assert_true(tmodel_steady_cover_c(&c, 1.0) < TMODEL_MELT_C);
	assert_true(tmodel_steady_cover_c(&c, 0.0) == c.ambient_c);
	c.h_w_m2k = TMODEL_H_AIR;
	assert_true(tmodel_steady_cover_c(&c, 1.0) > 112);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_string_power_matches_the_electrical_check),
		cmocka_unit_test(heating_in_air_takes_about_200_s),
		cmocka_unit_test(stepping_never_allocates),
		cmocka_unit_test(water_holds_the_gallium_below_its_melting_point),
		cmocka_unit_test(liquid_gallium_supercools_then_freezes_with_recalescence),
		cmocka_unit_test(stiffness_falls_as_the_gallium_melts),
		cmocka_unit_test(the_initial_phase_follows_the_initial_temperature),
		cmocka_unit_test(a_heating_run_from_above_the_melting_point_starts_liquid),
		cmocka_unit_test(the_steady_cover_temperature_is_where_a_long_run_ends),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

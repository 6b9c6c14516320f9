/* SPDX-License-Identifier: MIT */
/* The heater's lower-bound model of a VSJ: its config checks, its heater
 * power, a lower bound of the plant model's sensor in every medium, the
 * latent heat's plateau, the lift, and no allocation in its step. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "tmodel.h"
#include "tobserve.h"

static void init_refuses_nonsense(void **state)
{
	struct tobserve_config c;
	struct tobserve o;

	(void)state;
	tobserve_config_default(&c);
	assert_int_equal(tobserve_init(&o, &c), 0);
	c.heater_w = NAN;
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
	tobserve_config_default(&c);
	c.g_out_w_k[TOBSERVE_WATER] = 0;
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
	tobserve_config_default(&c);
	c.melt_c = INFINITY;
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
	tobserve_config_default(&c);
	c.sensor_tau_min_s = 9; /* above the max */
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
	tobserve_config_default(&c);
	c.power_margin = 1.5;
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
	tobserve_config_default(&c);
	c.supercool_k = -1;
	assert_int_equal(tobserve_init(&o, &c), -EINVAL);
}

/* The string's power from the supply, 90 % of it; the 20 % pack without. */
static void the_heater_power_comes_from_the_supply_or_the_lowest_pack(void **state)
{
	struct tobserve_config c;
	struct tmodel_config mc;
	double v;

	(void)state;
	tobserve_config_default(&c);
	tmodel_config_default(&mc);
	v = 1.0 + 6.0 * sqrt(tmodel_string_power_w(&mc, 1) / 4.8);
	assert_true(fabs(tobserve_heater_w(&c, v) - 0.9 * tmodel_string_power_w(&mc, 1) / 3) < 1e-9);
	assert_true(tobserve_heater_w(&c, 0) == c.heater_w);
	assert_true(tobserve_heater_w(&c, NAN) == c.heater_w);
	assert_true(tobserve_heater_w(&c, 0.5) == 0); /* below the driver's drop */
	mc.soc = 0.2;
	assert_true(fabs(c.heater_w - tmodel_string_power_w(&mc, 1) / 3) < 0.01);
}

/* Full power from cold, in each medium, the model's sensor read each 100 ms:
 * the bound never passes it (the lift keeps it within a hair), and in air
 * it stays within a few degrees (it is useful, not just low). */
static void the_bound_stays_below_the_plant_in_every_medium(void **state)
{
	static const double h[] = {TMODEL_H_AIR, TMODEL_H_WATER, TMODEL_H_ROWING};
	struct tobserve_config c;

	(void)state;
	tobserve_config_default(&c);
	for (int k = 0; k < TOBSERVE_MEDIA; k++) {
		struct tmodel_config mc;
		struct tmodel m;
		struct tobserve o;
		double worst = 1e9, gap_end = 0;

		tmodel_config_default(&mc);
		mc.h_w_m2k = h[k];
		tmodel_init(&m, &mc);
		assert_int_equal(tobserve_init(&o, &c), 0);
		for (int i = 0; i < 6000; i++) {
			double b = tobserve_step(&o, 1, c.heater_w, (enum tobserve_medium)k, 20,
						 m.sensor_c, 0.1);

			worst = fmin(worst, m.sensor_c - b);
			gap_end = m.sensor_c - b;
			tmodel_step(&m, 1, 0.1);
		}
		print_message("medium %d: reading - bound >= %.3f, at 600 s %.2f degC\n", k, worst,
			      gap_end);
		assert_true(worst >= -0.05);
	}
}

/* From solid at the melting point with no reading above the bound: the
 * bound holds at T_m for the latent heat at the power, then rises. */
static void the_latent_heat_holds_the_bound_for_its_time(void **state)
{
	struct tobserve_config c;
	struct tobserve o;
	double t_s = 0;

	(void)state;
	tobserve_config_default(&c);
	assert_int_equal(tobserve_init(&o, &c), 0);
	tobserve_start(&o, 29.7);
	while (o.phi < 1 && t_s < 1000) {
		(void)tobserve_step(&o, 1, c.heater_w, TOBSERVE_AIR, 29.7, -100, 0.1);
		t_s += 0.1;
	}
	print_message("melted in %.1f s at %.2f W\n", t_s, c.heater_w);
	/* 454 J at 3.94 W is 115 s; the joint's sensible heat and losses add */
	assert_true(t_s > 115 && t_s < 160);
}

/* A reading above the bound lifts it; one below never pulls it down. */
static void the_bound_is_lifted_never_pulled_down(void **state)
{
	struct tobserve_config c;
	struct tobserve o;
	double b;

	(void)state;
	tobserve_config_default(&c);
	assert_int_equal(tobserve_init(&o, &c), 0);
	tobserve_start(&o, 20);
	b = tobserve_step(&o, 0, c.heater_w, TOBSERVE_AIR, 20, 25, 0.1);
	assert_true(fabs(b - 20) < 1e-9);
	b = tobserve_step(&o, 0, c.heater_w, TOBSERVE_AIR, 20, 0, 0.1);
	assert_true(b > 24.9 && b <= 25);
	/* Non-finite or nonsense steps assume the least: no power, no time. */
	b = tobserve_step(&o, NAN, NAN, (enum tobserve_medium)9, 20, 0, -1);
	assert_true(b > 24.9 && b <= 25);
}

static void stepping_never_allocates(void **state)
{
	struct tobserve_config c;
	struct tobserve o;
	double b = 0;

	(void)state;
	tobserve_config_default(&c);
	assert_int_equal(tobserve_init(&o, &c), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	tobserve_start(&o, 10);
	for (int i = 0; i < 20000; i++)
		b += tobserve_step(&o, (i / 1000) % 2, tobserve_heater_w(&c, i % 3 ? 11.5 : 0),
				   (enum tobserve_medium)(i / 5000 % TOBSERVE_MEDIA), 20,
				   10 + i * 0.001, 0.1);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_true(isfinite(b));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(init_refuses_nonsense),
		cmocka_unit_test(the_heater_power_comes_from_the_supply_or_the_lowest_pack),
		cmocka_unit_test(the_bound_stays_below_the_plant_in_every_medium),
		cmocka_unit_test(the_latent_heat_holds_the_bound_for_its_time),
		cmocka_unit_test(the_bound_is_lifted_never_pulled_down),
		cmocka_unit_test(stepping_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

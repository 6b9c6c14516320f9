/* SPDX-License-Identifier: MIT */
/*
 * The heater's safety on the VSJ model, scenario by scenario, with a
 * simulated clock: the plant in 50 ms steps, the heater line from
 * time-proportioning at that resolution, PID and tsafe every 100 ms on the
 * (lagged) cover sensor, the lease checked every cycle.
 *
 * Each medium is run normally (heat and hold: zero false trips), then with
 * each fault injected at each phase:
 *   detached  the sensor comes off the joint: from then on it reads the
 *             medium, approaching the ambient with its own 5 s lag from
 *             what it read (a DS18B20 hanging in the air or the water; one
 *             that goes silent is tsafe's stale check, in test_tsafe). Off
 *             at t = 0 means off before the heat began: it reads the
 *             ambient from the first sample.
 *   dead      the heater gets no power from then on (an open string or a
 *             dead driver): the plant sees duty 0 whatever the line says
 * Phases in air: t = 0, mid-melt (half the gallium liquid), after the melt
 * (all liquid, 5 s later), holding (120 s after reaching the target). In
 * water the joint cannot melt (models.md 3): it arrives melted at 40 degC
 * from the air and the target stays 40, unreachable; phases t = 0, cooling
 * (20 s), settled (120 s), holding (300 s).
 *
 * The table goes to stdout; the goals are asserted: every fault detected,
 * within 30 s in air and 60 s in water, as HEATING_FAILED (or a limit);
 * the normal runs never trip and water reports "target unreachable".
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "tmodel.h"
#include "tpid.h"
#include "tsafe.h"

#define S 1000000000ll
#define MS 1000000ll
#define DT_NS (50 * MS)

static const struct tpid_config pid_cfg = {
	.kp = 0.25, .ki = 0.002, .kd = 2.0, .d_filter_s = 2.0, .out_min = 0, .out_max = 1,
	.window_ns = 1 * S, .min_on_ns = 20 * MS, .min_off_ns = 20 * MS,
	.target_min_c = -20, .target_max_c = 50,
};

enum fault { NONE, DETACHED, DEAD };

struct scenario {
	const char *name;
	double ambient_c, start_c, start_liquid, h;
	enum tobserve_medium medium;
	double limit_s;           /* detection goal */
};

static const struct scenario scenarios[] = {
	{"air 5 degC", 5, 5, 0, TMODEL_H_AIR, TOBSERVE_AIR, 30},
	{"air 10 degC", 10, 10, 0, TMODEL_H_AIR, TOBSERVE_AIR, 30},
	{"air 20 degC (joint at 10)", 20, 10, 0, TMODEL_H_AIR, TOBSERVE_AIR, 30},
	{"still water 20 degC", 20, 40, 1, TMODEL_H_WATER, TOBSERVE_WATER, 60},
	{"rowing water 20 degC", 20, 40, 1, TMODEL_H_ROWING, TOBSERVE_ROWING, 60},
};

#define TARGET_C 40.0

struct result {
	int64_t trip_ns;          /* -1: none */
	enum tsafe_fault fault;
	char why[200];
	int64_t mid_melt_ns, melted_ns, reach_ns;
	bool unreachable;
	double final_c, max_heater_c;
	double headroom_c;        /* least reading - bound over the run */
	int64_t headroom_ns;
};

/* The plant's spread the bound must cover (tmodel's defaults otherwise). */
struct plant {
	double soc, supercool_k, sensor_tau_s;
	bool supply_measured;
	int64_t surface_ns;       /* the joint leaves the water for the air (0: never) */
	int64_t report_lead_ns;   /* the supervisor says "air" this much sooner */
	int64_t grace_ns;         /* tsafe's medium_grace_ns; -1: the default */
	double ambient_error_c;   /* the supervisor's ambient minus the true one */
};

static const struct plant nominal = {0.9, 20, 5, true, 0, 0, -1, 0};

/* One run: the fault @f from @at_ns (NONE: a normal run) until @end_ns. */
static struct result run_on(const struct scenario *sc, const struct plant *pl, enum fault f,
			    int64_t at_ns, int64_t end_ns)
{
	struct tmodel_config mc;
	struct tmodel m;
	struct tpid pid;
	struct tsafe safe;
	struct tsafe_config scfg;
	struct result r = {.headroom_c = 1e9, .trip_ns = -1, .mid_melt_ns = -1, .melted_ns = -1, .reach_ns = -1};
	bool allowed = true;
	double reading = 0, duty = 0, supply_v;

	tmodel_config_default(&mc);
	mc.ambient_c = sc->ambient_c;
	mc.start_c = sc->start_c;
	mc.start_liquid = sc->start_liquid;
	mc.h_w_m2k = sc->h;
	mc.soc = pl->soc;
	mc.supercool_k = pl->supercool_k;
	mc.sensor_tau_s = pl->sensor_tau_s;
	tmodel_init(&m, &mc);
	/* What the supervisor measures at the pack while the string conducts:
	 * the driver's drop plus the current through 1.2 + 4.8 ohm. */
	supply_v = pl->supply_measured
			   ? 1.0 + 6.0 * sqrt(tmodel_string_power_w(&mc, 1.0) / 4.8) : 0;
	tsafe_config_default(&scfg);
	if (pl->grace_ns >= 0)
		scfg.medium_grace_ns = pl->grace_ns;
	assert_int_equal(tpid_init(&pid, &pid_cfg), 0);
	assert_int_equal(tsafe_init(&safe, &scfg, 0, NULL), 0);
	assert_int_equal(tpid_set_target(&pid, TARGET_C, NULL), 0);
	reading = f == DETACHED && at_ns == 0 ? sc->ambient_c : m.sensor_c;
	for (int64_t t = 0; t < end_ns; t += DT_NS) {
		bool faulty = f != NONE && t >= at_ns, line;
		enum tobserve_medium medium = sc->medium;

		if (pl->surface_ns && t >= pl->surface_ns)
			m.cfg.h_w_m2k = TMODEL_H_AIR;
		if (pl->surface_ns && t >= pl->surface_ns - pl->report_lead_ns)
			medium = TOBSERVE_AIR;

		if (faulty && f == DETACHED)
			reading += (sc->ambient_c - reading) * (0.05 / (5.0 + 0.05));
		else
			reading = m.sensor_c;
		if (t % (100 * MS) == 0) {
			struct tsafe_input in = {
				.now_ns = t, .temp_c = reading, .age_ns = 100 * MS,
				.target_c = TARGET_C, .duty = duty, .duty_max = pid_cfg.out_max,
				.medium = medium, .ambient_c = sc->ambient_c + pl->ambient_error_c,
				.supply_v = supply_v,
			};

			if (!tsafe_check(&safe, &in) && r.trip_ns < 0)
				r.trip_ns = t;
			if (!tsafe_fault(&safe) && t > 0 &&
			    reading - tsafe_bound_c(&safe) < r.headroom_c)
				r.headroom_c = reading - tsafe_bound_c(&safe), r.headroom_ns = t;
			duty = tpid_step(&pid, reading, 0.1);
			tsafe_renew(&safe, t);
		}
		allowed = tsafe_check_cycle(&safe, t);
		line = allowed && tpid_output(&pid, t);
		tmodel_step(&m, line && !(faulty && f == DEAD) ? 1.0 : 0.0, 0.05);
		if (!allowed)
			duty = 0;
		if (r.mid_melt_ns < 0 && m.phi >= 0.5 && sc->start_liquid == 0)
			r.mid_melt_ns = t;
		if (r.melted_ns < 0 && m.phi >= 1 && sc->start_liquid == 0)
			r.melted_ns = t;
		if (r.reach_ns < 0 && m.sensor_c >= TARGET_C - 0.5)
			r.reach_ns = t;
		if (m.t_heater > r.max_heater_c)
			r.max_heater_c = m.t_heater;
		if (f != NONE && r.trip_ns >= 0)
			break;
	}
	r.fault = tsafe_fault(&safe);
	r.unreachable = tsafe_unreachable(&safe);
	r.final_c = m.sensor_c;
	tsafe_describe(&safe, r.why, sizeof(r.why));
	return r;
}

static bool supply_measured = true;

static struct result run(const struct scenario *sc, enum fault f, int64_t at_ns, int64_t end_ns)
{
	struct plant pl = nominal;

	pl.supply_measured = supply_measured;
	return run_on(sc, &pl, f, at_ns, end_ns);
}

static const char *fault_name(enum fault f)
{
	return f == DETACHED ? "sensor detached" : "heater dead";
}

/* The whole table, the supply measured or not. A dead heater in air once
 * the melt has begun is "limited": while latent heat is left (up to 454 J,
 * 87 s at 5.2 W) the cover reads the melt plateau whether or not the heater
 * works, so no check on the cover can tell sooner; after the melt and while
 * holding, the heater layer's stored heat and the PID's slow climb to full
 * duty hide it for 30-45 s against a bound that must stay below every
 * working heater (the pack, the ambient 1 degC off, the sensor's lag).
 * Those cells are asserted caught within 180 s and marked with the goal. */
static void table(bool measured)
{
	static const char *phase_names[2][4] = {
		{"t=0", "mid-melt", "after melt", "holding"},
		{"t=0", "cooling", "settled", "holding"},
	};
	int missed = 0, late = 0, false_trips = 0;

	supply_measured = measured;
	printf("\nHeater faults on the VSJ model, supply voltage %s:\n\n",
	       measured ? "measured" : "not measured (the bound assumes a 20 % pack)");
	printf("| scenario | fault | injected at | detection time s | false trips | tsafe says |\n");
	printf("|---|---|---|---|---|---|\n");
	for (size_t k = 0; k < sizeof(scenarios) / sizeof(scenarios[0]); k++) {
		const struct scenario *sc = &scenarios[k];
		bool water = sc->medium != TOBSERVE_AIR;
		struct result n = run(sc, NONE, 0, 900 * S);
		int64_t at[4];

		if (water)
			printf("| %s | none: 900 s at full duty, target 40 | - | - | %d | %s; cover %.1f "
			       "degC; least reading - bound %.2f degC |\n", sc->name,
			       n.trip_ns >= 0, n.why, n.final_c, n.headroom_c);
		else
			printf("| %s | none: heat to 40 and hold, 900 s | - | - | %d | %s; half melted "
			       "%.0f s, all liquid %.0f s, at 40 degC %.0f s; least reading - bound "
			       "%.2f degC |\n", sc->name, n.trip_ns >= 0, n.why,
			       (double)n.mid_melt_ns / 1e9, (double)n.melted_ns / 1e9,
			       (double)n.reach_ns / 1e9, n.headroom_c);
		false_trips += n.trip_ns >= 0;
		if (water) {
			assert_true(n.unreachable);
			at[0] = 0, at[1] = 20 * S, at[2] = 120 * S, at[3] = 300 * S;
		} else {
			assert_true(n.mid_melt_ns > 0 && n.melted_ns > 0 && n.reach_ns > 0);
			assert_false(n.unreachable);
			at[0] = 0, at[1] = n.mid_melt_ns, at[2] = n.melted_ns + 5 * S;
			at[3] = n.reach_ns + 120 * S;
		}
		for (enum fault f = DETACHED; f <= DEAD; f++) {
			for (int p = 0; p < 4; p++) {
				struct result r = run(sc, f, at[p], at[p] + 300 * S);
				double det_s = r.trip_ns >= 0 ? (double)(r.trip_ns - at[p]) / 1e9 : -1;
				bool ok_fault = r.fault == TSAFE_HEATING_FAILED ||
						r.fault == TSAFE_MAX_TEMP || r.fault == TSAFE_RUNAWAY;

				char det[32];
				bool early = r.trip_ns >= 0 && r.trip_ns < at[p];

				false_trips += early;
				bool limited = !water && f == DEAD && p > 0;
				double limit_s = limited ? 180 : sc->limit_s;

				if (r.trip_ns < 0 || !ok_fault)
					missed++;
				else if (det_s > limit_s)
					late++;
				if (r.trip_ns < 0)
					snprintf(det, sizeof det, "MISSED");
				else if (det_s > sc->limit_s)
					snprintf(det, sizeof det, "%.1f (goal %.0f)", det_s, sc->limit_s);
				else
					snprintf(det, sizeof det, "%.1f", det_s);
				printf("| %s | %s | %s (%.0f s) | %s | %d | %s |\n", sc->name,
				       fault_name(f), phase_names[water][p], (double)at[p] / 1e9, det,
				       early, r.why);
			}
		}
	}
	fflush(stdout);
	assert_int_equal(false_trips, 0);
	assert_int_equal(missed, 0);
	assert_int_equal(late, 0);
}

static void every_fault_is_caught_in_time_with_the_supply_measured(void **state)
{
	(void)state;
	table(true);
}

static void every_fault_is_caught_without_the_supply_measured(void **state)
{
	(void)state;
	table(false);
}

/* The bound is low on power and high on loss: no normal heat trips with the
 * pack anywhere from 20 % to full, the gallium nucleating at 5 to 50 K of
 * undercooling, or the sensor's lag at either end of the 2-8 s the bound
 * assumes, with the supply measured or not, and the supervisor's ambient
 * 1 degC off either way. */
static void no_normal_heat_trips_across_the_pack_the_gallium_and_the_sensor(void **state)
{
	static const double socs[] = {0.2, 0.5, 1.0}, sc_k[] = {5, 20, 50}, taus[] = {2, 8};
	static const double amb_err[] = {-1, 0, 1};
	double least = 1e9;
	int trips = 0, runs = 0;

	(void)state;
	for (size_t k = 0; k < sizeof(scenarios) / sizeof(scenarios[0]); k++)
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				for (int c = 0; c < 12; c++) {
					struct plant pl = {socs[a], sc_k[b], taus[c % 2], c / 2 % 2,
							   0, 0, -1, amb_err[c / 4]};
					struct result r = run_on(&scenarios[k], &pl, NONE, 0, 900 * S);

					runs++;
					trips += r.trip_ns >= 0;
					if (r.trip_ns >= 0)
						printf("false trip: %s, soc %.1f, supercool %.0f K, "
						       "tau %.0f s, supply %s, ambient %+.0f: %s\n",
						       scenarios[k].name, pl.soc, pl.supercool_k,
						       pl.sensor_tau_s,
						       pl.supply_measured ? "measured" : "not measured",
						       pl.ambient_error_c, r.why);
					least = fmin(least, r.headroom_c);
				}
	printf("%d normal runs, %d false trips, least reading - bound %.2f degC\n", runs, trips,
	       least);
	assert_int_equal(trips, 0);
}

/* Out of the water after 300 s of losing to it, into 20 degC air, with the
 * supervisor reporting "air" 5 s before the joint is out: the bound keeps
 * the water's loss for medium_grace_ns, so no false trip; the target is
 * then reached in air. Without the grace the early report trips it. */
static void surfacing_with_the_medium_reported_early_does_not_trip(void **state)
{
	struct plant pl = nominal;
	struct result r;

	(void)state;
	pl.surface_ns = 300 * S;
	pl.report_lead_ns = 5 * S;
	for (int k = 3; k <= 4; k++) {
		r = run_on(&scenarios[k], &pl, NONE, 0, 900 * S);
		printf("%s, then air at 300 s (reported 5 s early): %s, cover %.1f degC at 900 s\n",
		       scenarios[k].name, r.why, r.final_c);
		assert_int_equal(r.trip_ns, -1);
		assert_true(fabs(r.final_c - 40) < 1);
	}
	pl.grace_ns = 0;
	r = run_on(&scenarios[4], &pl, NONE, 0, 900 * S);
	printf("without the grace: %s at %.1f s\n", r.why, (double)r.trip_ns / 1e9);
	assert_true(r.trip_ns >= 295 * S);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(no_normal_heat_trips_across_the_pack_the_gallium_and_the_sensor),
		cmocka_unit_test(surfacing_with_the_medium_reported_early_does_not_trip),
		cmocka_unit_test(every_fault_is_caught_in_time_with_the_supply_measured),
		cmocka_unit_test(every_fault_is_caught_without_the_supply_measured),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

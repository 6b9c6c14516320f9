/* SPDX-License-Identifier: MIT */
/* sup_app's pure parts: the config, the script's stroke as the ABI means
 * it, a trial's means over the telemetry history, the trial line. */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>
#include <sys/wait.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_conf.h"
#include "aalr_nomalloc.h"
#include "modes.h"
#include "sup_app.h"

static void conf_default(struct aalr_conf *c)
{
	aalr_conf_default(c);
	c->supervisor.probe_on = false;
}

static void the_config_defaults_are_the_mode_machines_defaults(void **state)
{
	struct aalr_conf c;
	struct modes_config want;
	struct sup_app_config cfg;
	char err[256] = "";

	(void)state;
	conf_default(&c);
	modes_config_default(&want);
	want.probe_on = 0;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), 0);
	assert_memory_equal(&cfg.modes, &want, sizeof(want));
	/* and aalr_conf_default() has the probe on, as modes_config_default() */
	aalr_conf_default(&c);
	assert_true(c.supervisor.probe_on);
}

static void probe_on_is_taken_and_the_probe_config_comes_from_the_supervisor_section(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY, 0.5, 16};
	struct aalr_conf c;
	struct sup_app_config cfg;
	char err[256] = "";

	(void)state;
	aalr_conf_default(&c);
	c.supervisor.home_centre_deg = 2;
	c.supervisor.probe_timeout_s = 60;
	c.supervisor.probe_rigid_nm_rad = 0.02;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), 0);
	assert_int_equal(cfg.modes.probe_on, 1);
	assert_float_equal(cfg.probe.held_deg, 2, 0);          /* where modes homes the arms */
	assert_float_equal(cfg.probe.timeout_s, 54, 1e-9);     /* before the machine's 60 s */
	assert_float_equal(cfg.probe.rigid_nm_rad, 0.02, 0);   /* the machine's threshold */
	assert_float_equal(cfg.probe.deflection_deg, c.supervisor.probe_deflection_deg, 0);
	assert_float_equal(cfg.probe.kt_nm_a, c.supervisor.probe_kt_nm_a, 0);
	c.supervisor.probe_timeout_s = 3600;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), 0);
	assert_float_equal(cfg.probe.timeout_s, 600, 0);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		aalr_conf_default(&c);
		c.supervisor.probe_deflection_deg = bad[i];
		err[0] = '\0';
		assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), -EINVAL);
		assert_non_null(strstr(err, "supervisor.probe_*: "));
	}
}

static void a_tick_that_renews_the_lease_fewer_than_4_times_is_refused(void **state)
{
	struct aalr_conf c;
	struct sup_app_config cfg;
	char err[256] = "";

	(void)state;
	conf_default(&c);
	c.lease.timeout_ms = 2000;
	c.supervisor.tick_hz = 1.9;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "supervisor.tick_hz: 1.9 Hz renews the lease fewer than 4 times in "
				 "lease.timeout_ms 2000");
	c.supervisor.tick_hz = 2;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), 0);
}

static void a_mode_machine_number_nan_or_inf_is_refused_by_name(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY};
	struct aalr_conf c;
	struct sup_app_config cfg;
	char err[256];

	(void)state;
	for (size_t i = 0; i < 3; i++) {
		conf_default(&c);
		c.supervisor.freeze_timeout_s = bad[i];
		err[0] = '\0';
		assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), -EINVAL);
		assert_non_null(strstr(err, "supervisor: modes.freeze_timeout_s: "));
	}
}

static void heat_max_is_the_lowest_zone_target_max(void **state)
{
	struct aalr_conf c;
	struct sup_app_config cfg;
	char err[256] = "";

	(void)state;
	conf_default(&c);
	c.zones[0].present = c.zones[1].present = true;
	c.zones[0].target_max_c = 50;
	c.zones[1].target_max_c = 45;
	assert_int_equal(sup_app_config_from(&cfg, &c, err, sizeof(err)), 0);
	assert_true(cfg.script.heat_max_c == 45);
}

static struct aalr_conf_envelope env(void)
{
	struct aalr_conf c;

	aalr_conf_default(&c);
	return c.envelope; /* 120 deg, 2 Hz, reg 100, 40 deg */
}

static void accel_becomes_the_nearest_register_value(void **state)
{
	struct aalr_conf_envelope e = env();
	struct sup_script_row r = {.amplitude_deg = 110, .freq_hz = 1, .accel_dps2 = 2145.77,
				   .offset_deg = -20};
	struct modes_row_params p;
	const char *why = NULL;

	(void)state;
	assert_int_equal(sup_app_row_params(&r, &e, &p, &why), 0);
	assert_int_equal(p.accel_reg, 100);
	assert_true(p.amplitude_deg == 110 && p.freq_hz == 1 && p.offset_deg == -20 &&
		    p.centre_deg == 0);
	r.accel_dps2 = 0;
	assert_int_equal(sup_app_row_params(&r, &e, &p, &why), 0);
	assert_int_equal(p.accel_reg, 0);
	r.accel_dps2 = 32.2; /* 1.5 units */
	assert_int_equal(sup_app_row_params(&r, &e, &p, &why), 0);
	assert_int_equal(p.accel_reg, 2);
}

static void an_accel_that_rounds_to_constant_speed_is_refused(void **state)
{
	struct aalr_conf_envelope e = env();
	struct sup_script_row r = {.amplitude_deg = 60, .freq_hz = 0.5, .accel_dps2 = 10};
	struct modes_row_params p = {.accel_reg = 77};
	const char *why = NULL;

	(void)state;
	assert_int_equal(sup_app_row_params(&r, &e, &p, &why), -EINVAL);
	assert_string_equal(why, "accel below half of one register unit (10.7 deg/s^2): use 0 for "
				 "constant speed");
	assert_int_equal(p.accel_reg, 77);
}

static void a_stroke_beyond_the_envelope_or_not_finite_is_refused(void **state)
{
	static const double bad[] = {NAN, INFINITY, -INFINITY};
	struct aalr_conf_envelope e = env();
	const struct sup_script_row ok = {.amplitude_deg = 60, .freq_hz = 0.5, .offset_deg = 10};
	struct modes_row_params p;
	const char *why;

	(void)state;
	for (int field = 0; field < 4; field++) {
		for (size_t i = 0; i < 4; i++) {
			struct sup_script_row r = ok;
			double v = i < 3 ? bad[i] : (double[]){121, 2.01, 2146.6, -40.5}[field];

			if (field == 0)
				r.amplitude_deg = v;
			else if (field == 1)
				r.freq_hz = v;
			else if (field == 2)
				r.accel_dps2 = v;
			else
				r.offset_deg = v;
			why = NULL;
			assert_int_equal(sup_app_row_params(&r, &e, &p, &why), -EINVAL);
			assert_non_null(strstr(why, (const char *[]){"amplitude", "freq", "accel",
								      "offset"}[field]));
		}
	}
}

/* History: records 1 .. 40, each with truth 0.1 m/s, prediction 0.2 m/s
 * from record 21 on (none before), zone 1 at 30 + seq/10 degC. */
static struct sup_app_acc *history(void)
{
	struct sup_app_acc *h = calloc(SUP_APP_HISTORY, sizeof(*h));
	struct sup_app_acc s = {0};

	assert_non_null(h);
	for (uint64_t seq = 1; seq <= 40; seq++) {
		s.seq = seq;
		s.n += 1;
		s.truth_sum += 0.1;
		s.truth_n += 1;
		if (seq > 20) {
			s.pred_sum += 0.2;
			s.pred_n += 1;
		}
		s.temp_sum[0] += 30 + seq / 10.0;
		s.temp_n[0] += 1;
		h[seq % SUP_APP_HISTORY] = s;
	}
	return h;
}

static void a_trials_means_are_over_its_own_records(void **state)
{
	struct sup_app_acc *h = history();
	struct sup_script_trial t = {.seq_first = 10, .seq_last = 30};

	(void)state;
	assert_int_equal(sup_app_trial_means(h, 1, &t), 0);
	assert_float_equal(t.speed_truth_mm_s, 100.0, 1e-9);
	/* records 11 .. 30: prediction on 21 .. 30 only */
	assert_float_equal(t.speed_pred_mm_s, 200.0, 1e-9);
	assert_int_equal(t.n_zones, 1);
	assert_float_equal(t.temp_c[0], 30 + 2.05, 1e-9); /* mean of 1.1 .. 3.0 */
	t = (struct sup_script_trial){.seq_first = 2, .seq_last = 15};
	assert_int_equal(sup_app_trial_means(h, 1, &t), 0);
	assert_true(isnan(t.speed_pred_mm_s)); /* no prediction in the span */
	free(h);
}

static void a_trial_outside_the_history_gets_nan_and_erange(void **state)
{
	struct sup_app_acc *h = history();
	struct sup_script_trial t = {.seq_first = 30, .seq_last = 50};

	(void)state;
	assert_int_equal(sup_app_trial_means(h, 1, &t), -ERANGE);
	assert_true(isnan(t.speed_truth_mm_s) && isnan(t.speed_pred_mm_s) && isnan(t.temp_c[0]));
	t = (struct sup_script_trial){.seq_first = 20, .seq_last = 20};
	assert_int_equal(sup_app_trial_means(h, 1, &t), -ERANGE);
	t = (struct sup_script_trial){.seq_first = 0, .seq_last = 20};
	assert_int_equal(sup_app_trial_means(h, 1, &t), -ERANGE);
	free(h);
}

static void a_trial_is_one_line_of_key_value_pairs(void **state)
{
	struct sup_script_trial t = {
		.index = 3, .label = "a60f0.5",
		.p = {.amplitude_deg = 60, .freq_hz = 0.5, .accel_dps2 = 0, .offset_deg = 10},
		.settle_s = 2, .measure_s = 3, .seq_first = 100, .seq_last = 1600,
		.speed_truth_mm_s = 12.3456, .speed_pred_mm_s = NAN, .n_zones = 2,
		.temp_c = {40.126, 39.5}, .faults = 1,
	};
	char line[512];

	(void)state;
	sup_app_trial_line(&t, line, sizeof(line));
	assert_string_equal(line, "trial 3 label=a60f0.5 amplitude_deg=60 freq_hz=0.5 "
				  "accel_dps2=0 offset_deg=10 settle_s=2 measure_s=3 seq=100..1600 "
				  "speed_truth_mm_s=12.346 speed_pred_mm_s=nan faults=1 "
				  "temp_c=40.13,39.50");
}

/* A sweep's trial says which of how many it is. */
static void a_sweeps_trial_line_says_k_of_n(void **state)
{
	struct sup_script_trial t = {
		.index = 7, .label = "a60 f1 x0 o0 r1", .p = {.amplitude_deg = 60, .freq_hz = 1},
		.settle_s = 3, .measure_s = 4, .seq_first = 1, .seq_last = 2, .sweep_k = 2,
		.sweep_n = 4, .sweep_left_s = 12, .speed_truth_mm_s = NAN, .speed_pred_mm_s = NAN,
	};
	char line[512];

	(void)state;
	sup_app_trial_line(&t, line, sizeof(line));
	assert_string_equal(line, "trial 7 label=a60 f1 x0 o0 r1 sweep=2/4 sweep_left_s=12 amplitude_deg=60 freq_hz=1 "
				  "accel_dps2=0 offset_deg=0 settle_s=3 measure_s=4 seq=1..2 "
				  "speed_truth_mm_s=nan speed_pred_mm_s=nan faults=0 temp_c=");
}

/* ---- the heating's time left (the thermal model) ---- */

/* A DS18B20 as aalr-sim serves it: a new 1/16 degC reading every 750 ms. */
struct heat_rig {
	struct tmodel plant;
	struct sup_app_heat *h;
	struct aalr_abi_telemetry r;
	int32_t reading_mc;
	uint64_t seq;
};

static void rig_run(struct heat_rig *g, double duty, double secs)
{
	for (int64_t n = (int64_t)(secs * 250); n > 0; n--) {
		g->seq++;
		tmodel_step(&g->plant, duty, 0.004);
		if (g->seq % 188 == 1)
			g->reading_mc = (int32_t)lround(g->plant.sensor_c * 16) * 1000 / 16;
		memset(&g->r, 0, sizeof(g->r));
		g->r.seq = g->seq;
		g->r.t_mono_ns = (int64_t)g->seq * 4000000;
		g->r.zones[0].temp_mc = g->reading_mc;
		g->r.zones[0].duty_permille = (uint16_t)lround(duty * 1000);
		sup_app_heat_take(g->h, &g->r, 1);
	}
}

static void rig_init(struct heat_rig *g, double start_c, double ambient_c, double h_w_m2k)
{
	struct tmodel_config c;

	memset(g, 0, sizeof(*g));
	tmodel_config_default(&c);
	c.start_c = start_c;
	c.ambient_c = ambient_c;
	c.h_w_m2k = h_w_m2k;
	tmodel_init(&g->plant, &c);
	g->reading_mc = (int32_t)lround(start_c * 1000);
	g->h = calloc(1, sizeof(*g->h));
	assert_non_null(g->h);
	sup_app_heat_init(g->h);
}

/* The plant's own time from now to @target_c at full power. */
static double plant_left_s(const struct tmodel *p, double target_c)
{
	struct tmodel m = *p;

	for (double t = 0; t < 3600; t += 0.004) {
		if (m.sensor_c >= target_c)
			return t;
		tmodel_step(&m, 1.0, 0.004);
	}
	return NAN;
}

/* Half a minute into a melt in air from 25 degC the forecast to 31.8 degC
 * (the melted threshold: the latent heat still ahead) is the plant's own
 * to within 3 %, though the sensor has shown only the cover's first rise. */
static void the_model_forecasts_a_melts_time_left_from_the_duty_and_the_readings(void **state)
{
	struct heat_rig g;
	double want, got;

	(void)state;
	rig_init(&g, 25.0, 20.0, TMODEL_H_AIR);
	rig_run(&g, 1.0, 30);
	want = plant_left_s(&g.plant, 31.8);
	got = sup_app_heat_left_s(g.h, 0, 31.8);
	print_message("plant %.1f s, forecast %.1f s, resyncs %u\n", want, got, g.h->resyncs[0]);
	assert_true(want > 60);
	assert_true(fabs(got - want) <= 0.03 * want);
	assert_int_equal(g.h->resyncs[0], 1); /* the first reading only */
	/* a zone at its target: 0; a NaN target, a zone never read: NaN */
	assert_true(sup_app_heat_left_s(g.h, 0, 20.0) == 0);
	assert_true(isnan(sup_app_heat_left_s(g.h, 0, NAN)));
	assert_true(isnan(sup_app_heat_left_s(g.h, 1, 31.8)));
	assert_true(isnan(sup_app_heat_left_s(g.h, AALR_ABI_MAX_ZONES, 31.8)));
	free(g.h);
}

/* In 20 degC water while rowing full power holds the cover far below 40:
 * out of reach is NaN (not an hour), and in air it is reachable again. */
static void a_target_full_power_cannot_reach_in_this_medium_has_no_time_left(void **state)
{
	struct heat_rig g;

	(void)state;
	rig_init(&g, 35.0, 20.0, TMODEL_H_ROWING);
	sup_app_heat_medium(g.h, AALR_MEDIUM_ROWING, 20.0);
	rig_run(&g, 1.0, 2);
	assert_true(isnan(sup_app_heat_left_s(g.h, 0, 40.0)));
	sup_app_heat_medium(g.h, AALR_MEDIUM_AIR, NAN);
	assert_true(sup_app_heat_left_s(g.h, 0, 40.0) > 0);
	/* a medium or an ambient out of range leaves what was said */
	sup_app_heat_medium(g.h, 7, 80.0);
	assert_int_equal(g.h->medium, AALR_MEDIUM_AIR);
	assert_true(g.h->ambient_c == 20.0);
	sup_app_heat_medium(g.h, AALR_MEDIUM_WATER, INFINITY);
	assert_int_equal(g.h->medium, AALR_MEDIUM_WATER);
	assert_true(g.h->ambient_c == 20.0);
	free(g.h);
}

/* A reading the model does not expect (here the plant dropped into cold
 * water the model was not told of) restarts the model at the reading; a
 * gap of more than 5 s does too; a zone without a reading is left alone. */
static void a_reading_far_from_the_model_or_after_a_gap_restarts_it_there(void **state)
{
	struct heat_rig g;

	(void)state;
	rig_init(&g, 35.0, 20.0, TMODEL_H_AIR);
	rig_run(&g, 0.0, 1);
	assert_int_equal(g.h->resyncs[0], 1);
	g.plant.cfg.h_w_m2k = TMODEL_H_ROWING;
	g.plant.cfg.ambient_c = 2.0;
	rig_run(&g, 0.0, 30);
	assert_true(g.h->resyncs[0] >= 2);
	assert_true(fabs(g.h->m[0].sensor_c - g.reading_mc / 1000.0) <= SUP_APP_HEAT_RESYNC_K);
	uint32_t before = g.h->resyncs[0];

	g.seq += 250 * 6; /* 6 s without a record */
	rig_run(&g, 0.0, 0.004);
	assert_int_equal(g.h->resyncs[0], before + 1);
	g.r.zones[0].temp_mc = INT32_MAX;
	g.r.t_mono_ns += 4000000;
	sup_app_heat_take(g.h, &g.r, 1);
	assert_int_equal(g.h->resyncs[0], before + 1);
	free(g.h);
}

/* sim.ini's four arms: directions 1, -1, 1, -1 at zero 180 deg. */
static void four_arms(struct aalr_conf *c)
{
	conf_default(c);
	c->n_arms = 4;
	for (int i = 0; i < 4; i++) {
		c->arms[i].present = true;
		c->arms[i].direction = i % 2 ? -1 : 1;
		c->arms[i].zero_offset_deg = 180;
	}
}

/* A record at @t_s of a rowing trace: the stroke angle 30 cos(2 pi 0.8 t)
 * deg on every arm, as the servos would report it. */
static void rowing_record(struct aalr_abi_telemetry *r, uint64_t seq, double t_s)
{
	const double w = 2 * M_PI * 0.8;

	memset(r, 0, sizeof(*r));
	r->seq = seq;
	r->t_mono_ns = (int64_t)llround(t_s * 1e9) + 1000000000LL;
	for (int i = 0; i < 4; i++) {
		int dir = i % 2 ? -1 : 1;
		double th = 30 * cos(w * t_s), om = -30 * w * sin(w * t_s);

		r->arms[i].present_mdeg = (int32_t)lround((180 + dir * th) * 1000);
		r->arms[i].velocity_mdeg_s = (int32_t)lround(dir * om * 1000);
		r->arms[i].reply_ok = 1;
	}
}

static void the_model_predicts_a_finite_speed_from_a_measured_rowing_trace(void **state)
{
	struct aalr_conf c;
	struct sup_app_model *m = calloc(1, sizeof(*m));
	struct aalr_abi_telemetry r;
	double v, sum = 0;
	int n = 0;

	(void)state;
	assert_non_null(m);
	four_arms(&c);
	sup_app_model_init(m, &c);
	assert_true(m->on);
	/* the first record starts the model: nothing to say yet */
	rowing_record(&r, 1, 0);
	assert_true(isnan(sup_app_model_step(m, &r)));
	for (uint64_t k = 1; k <= 5000; k++) { /* 10 s at 500 Hz */
		rowing_record(&r, k + 1, k * 0.002);
		v = sup_app_model_step(m, &r);
		assert_true(isfinite(v));
		if (k > 2500) {
			sum += v;
			n++;
		}
	}
	assert_true(fabs(sum / n) > 1e-4); /* the body moves */
	free(m);
}

static void the_model_says_nan_for_a_missing_reply_and_restarts_after_a_gap(void **state)
{
	struct aalr_conf c;
	struct sup_app_model *m = calloc(1, sizeof(*m));
	struct aalr_abi_telemetry r;

	(void)state;
	assert_non_null(m);
	four_arms(&c);
	sup_app_model_init(m, &c);
	rowing_record(&r, 1, 0);
	(void)sup_app_model_step(m, &r);
	rowing_record(&r, 2, 0.002);
	assert_true(isfinite(sup_app_model_step(m, &r)));
	rowing_record(&r, 3, 0.004);
	r.arms[2].reply_ok = 0;
	assert_true(isnan(sup_app_model_step(m, &r)));
	rowing_record(&r, 100, 0.5); /* 0.496 s later: from rest again */
	assert_true(isnan(sup_app_model_step(m, &r)));
	assert_true(m->swim.steps == 0);
	rowing_record(&r, 101, 0.502);
	assert_true(isfinite(sup_app_model_step(m, &r)));
	/* three arms: no model */
	c.n_arms = 3;
	sup_app_model_init(m, &c);
	assert_false(m->on);
	assert_true(isnan(sup_app_model_step(m, &r)));
	free(m);
}

/* What runs every tick and in a script's call allocates nothing. */
static void the_per_record_and_per_call_parts_allocate_nothing(void **state)
{
	struct aalr_conf c;
	struct sup_app_model *m = calloc(1, sizeof(*m));
	struct sup_app_heat *hm = calloc(1, sizeof(*hm));
	struct sup_app_acc *h = history();
	struct aalr_abi_telemetry r;
	struct aalr_conf_envelope e = env();
	const struct sup_script_row row = {.amplitude_deg = 60, .freq_hz = 0.5, .accel_dps2 = 500};
	struct modes_row_params p;
	struct sup_script_trial t = {.seq_first = 10, .seq_last = 30, .n_zones = 1};
	const char *why;
	char line[512];

	(void)state;
	assert_non_null(m);
	assert_non_null(hm);
	sup_app_heat_init(hm);
	four_arms(&c);
	sup_app_model_init(m, &c);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (uint64_t k = 0; k < 1000; k++) {
		rowing_record(&r, k + 1, k * 0.002);
		(void)sup_app_model_step(m, &r);
	}
	(void)sup_app_row_params(&row, &e, &p, &why);
	(void)sup_app_trial_means(h, 1, &t);
	sup_app_trial_line(&t, line, sizeof(line));
	for (uint64_t k = 0; k < 1000; k++) {
		r.seq = k + 1;
		r.t_mono_ns = (int64_t)k * 4000000;
		r.zones[0].temp_mc = 25000 + (int32_t)k;
		r.zones[0].duty_permille = 1000;
		sup_app_heat_take(hm, &r, 1);
	}
	(void)sup_app_heat_left_s(hm, 0, 31.8);
	assert_int_equal(aalr_nomalloc_end(), 0);
	free(hm);
	free(h);
	free(m);
}

static void the_preemption_model_is_read_from_the_kernels_version(void **state)
{
	(void)state;
	assert_string_equal(sup_app_preemption_model("#1 SMP PREEMPT_RT Debian 6.1.0-rt", false),
			    "PREEMPT_RT");
	assert_string_equal(sup_app_preemption_model("#1 SMP PREEMPT_DYNAMIC Debian 6.1.119", false),
			    "PREEMPT_DYNAMIC");
	assert_string_equal(sup_app_preemption_model("#1 SMP PREEMPT Thu Jan 1", false), "PREEMPT");
	assert_string_equal(sup_app_preemption_model("#1 SMP Debian 6.1.119", false),
			    "none or voluntary");
	assert_string_equal(sup_app_preemption_model("#1 SMP Debian 6.1.119", true), "PREEMPT_RT");
	assert_string_equal(sup_app_preemption_model(NULL, false), "none or voluntary");
}

struct rt_thread_arg {
	int fd; /* read end: the thread ends when it closes */
	pid_t tid;
	pthread_mutex_t lock;
	pthread_cond_t ready;
};

static void *rt_thread(void *p)
{
	struct rt_thread_arg *a = p;
	char c;

	pthread_mutex_lock(&a->lock);
	a->tid = gettid();
	pthread_cond_signal(&a->ready);
	pthread_mutex_unlock(&a->lock);
	(void)read(a->fd, &c, 1);
	return NULL;
}

/* The report names the SCHED_FIFO thread among a process's threads, with
 * its priority and affinity as the kernel has them; without one, the main
 * thread (a degraded run's policy). */
static void the_rt_thread_is_found_among_the_processes_threads(void **state)
{
	struct rt_thread_arg a = {.lock = PTHREAD_MUTEX_INITIALIZER, .ready = PTHREAD_COND_INITIALIZER};
	struct sup_app_rt_thread t;
	struct sched_param sp = {.sched_priority = 7};
	cpu_set_t one;
	pthread_t th;
	int fds[2], rc;
	pid_t gone;

	(void)state;
	assert_int_equal(sup_app_rt_thread_find(0, &t), -EINVAL);
	gone = fork();
	if (gone == 0)
		_exit(0);
	assert_int_equal(waitpid(gone, NULL, 0), gone);
	assert_int_equal(sup_app_rt_thread_find(gone, &t), -ESRCH);

	memset(&t, 0, sizeof(t));
	assert_int_equal(sup_app_rt_thread_find(getpid(), &t), 0);
	if (sched_getscheduler(0) == SCHED_OTHER) {
		assert_int_equal(t.tid, getpid());
		assert_string_equal(t.policy, "SCHED_OTHER");
		assert_int_equal(t.priority, 0);
	}
	assert_true(t.affinity[0] != '\0');

	assert_int_equal(pipe(fds), 0);
	a.fd = fds[0];
	assert_int_equal(pthread_create(&th, NULL, rt_thread, &a), 0);
	pthread_mutex_lock(&a.lock);
	while (a.tid == 0)
		pthread_cond_wait(&a.ready, &a.lock);
	pthread_mutex_unlock(&a.lock);
	CPU_ZERO(&one);
	CPU_SET(0, &one);
	rc = pthread_setschedparam(th, SCHED_FIFO, &sp);
	if (rc == 0)
		rc = pthread_setaffinity_np(th, sizeof(one), &one);
	if (rc == 0)
		rc = sup_app_rt_thread_find(getpid(), &t);
	close(fds[1]);
	pthread_join(th, NULL);
	close(fds[0]);
	if (rc == EPERM) {
		print_message("SCHED_FIFO not permitted here: the RT case not run\n");
		skip();
	}
	assert_int_equal(rc, 0);
	assert_int_equal(t.tid, a.tid);
	assert_string_equal(t.policy, "SCHED_FIFO");
	assert_int_equal(t.priority, 7);
	assert_string_equal(t.affinity, "0");
	assert_int_equal(t.cpu, 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_config_defaults_are_the_mode_machines_defaults),
		cmocka_unit_test(probe_on_is_taken_and_the_probe_config_comes_from_the_supervisor_section),
		cmocka_unit_test(the_preemption_model_is_read_from_the_kernels_version),
		cmocka_unit_test(the_rt_thread_is_found_among_the_processes_threads),
		cmocka_unit_test(a_tick_that_renews_the_lease_fewer_than_4_times_is_refused),
		cmocka_unit_test(a_mode_machine_number_nan_or_inf_is_refused_by_name),
		cmocka_unit_test(heat_max_is_the_lowest_zone_target_max),
		cmocka_unit_test(accel_becomes_the_nearest_register_value),
		cmocka_unit_test(an_accel_that_rounds_to_constant_speed_is_refused),
		cmocka_unit_test(a_stroke_beyond_the_envelope_or_not_finite_is_refused),
		cmocka_unit_test(a_trials_means_are_over_its_own_records),
		cmocka_unit_test(a_trial_outside_the_history_gets_nan_and_erange),
		cmocka_unit_test(a_trial_is_one_line_of_key_value_pairs),
		cmocka_unit_test(a_sweeps_trial_line_says_k_of_n),
		cmocka_unit_test(the_model_forecasts_a_melts_time_left_from_the_duty_and_the_readings),
		cmocka_unit_test(a_target_full_power_cannot_reach_in_this_medium_has_no_time_left),
		cmocka_unit_test(a_reading_far_from_the_model_or_after_a_gap_restarts_it_there),
		cmocka_unit_test(the_model_predicts_a_finite_speed_from_a_measured_rowing_trace),
		cmocka_unit_test(the_model_says_nan_for_a_missing_reply_and_restarts_after_a_gap),
		cmocka_unit_test(the_per_record_and_per_call_parts_allocate_nothing),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

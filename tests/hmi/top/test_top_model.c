/* SPDX-License-Identifier: MIT */
/*
 * hmi/top's model of the screen, without a terminal: what a status record
 * and the supervisor's words become, line by line; the phase a zone is
 * shown in; the time left to a target; the supervisor's notifications as
 * event lines.
 */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <jansson.h>

#include "aalr_nomalloc.h"
#include "aalr_top.h"
#include "top_internal.h"

#define S_NS 1000000000LL

static struct aalr_top_model M;

static void record(struct aalr_abi_status *st)
{
	memset(st, 0, sizeof(*st));
	st->abi_version = AALR_ABI_VERSION;
	st->state = AALR_STATE_ROWING;
	st->medium = AALR_MEDIUM_WATER;
	st->now_mono_ns = 100 * S_NS;
	st->cycles = 123456;
	st->overruns = 0;
	st->period_ns = 4000000;
	st->wake_p99_ns = 85000;
	st->wake_max_ns = 1234000;
	st->step_p99_ns = 300000;
	st->step_max_ns = 900000;
	st->n_arms = 1;
	st->n_zones = 1;
	st->amplitude_deg = 60;
	st->freq_hz = 1;
	st->strokes = 42;
	st->lease_age_ms = 120;
	st->arms[0].servo_id = 1;
	st->arms[0].now = (struct aalr_abi_arm_sample){
		.goal_mdeg = 12345, .present_mdeg = 12100, .current_ma = 120, .torque_on = 1,
		.reply_ok = 1};
	st->zones[0].now = (struct aalr_abi_zone_sample){
		.temp_mc = 30120, .target_mc = 40000, .duty_permille = 450, .heater_on = 1};
}

/* The line that starts with @prefix, or a failure. */
static const char *line(const char *prefix)
{
	for (uint32_t i = 0; i < M.n_lines; i++)
		if (strncmp(M.lines[i].text, prefix, strlen(prefix)) == 0)
			return M.lines[i].text;
	fail_msg("no line starting '%s'", prefix);
	return NULL;
}

static bool has_line(const char *prefix)
{
	for (uint32_t i = 0; i < M.n_lines; i++)
		if (strncmp(M.lines[i].text, prefix, strlen(prefix)) == 0)
			return true;
	return false;
}

static int setup(void **state)
{
	(void)state;
	return aalr_top_model_init(&M, 29.76, 9.76);
}

static void a_status_record_shows_every_part_with_its_units(void **state)
{
	struct aalr_abi_status st;
	struct aalr_top_sup sup = {.up = true, .mode = "aquatic", .script = true,
				   .script_name = "paper-quick.lua", .trials = 3};
	uint32_t n;

	(void)state;
	record(&st);
	n = aalr_top_model_build(&M, &st, NULL, &sup, 100 * S_NS);
	assert_int_equal(n, M.n_lines);
	assert_int_equal(n, 12);
	assert_string_equal(M.lines[0].text, "aalr top   mode aquatic   (q quits, r redraws)");
	assert_int_equal(M.lines[0].attr, AALR_TOP_TITLE);
	assert_string_equal(line("rt "), "rt     rowing    fault none  medium water");
	assert_string_equal(line("loop "), "loop   250 Hz  cycles 123456  wake p99/max 85/1234 us"
					   "  step p99/max 300/900 us  overruns 0  steal -");
	assert_string_equal(line("drops "), "drops  telemetry 0  events 0   setpoints applied 0 "
					    "rejected 0   lease ok");
	assert_string_equal(line("stroke "), "stroke amplitude 60.0 deg  freq 1.00 Hz  offset 0.0 "
					     "deg  centre 0.0 deg  accel 0  strokes 42");
	assert_string_equal(line("1     30"), "1     30.12    40.00     liquid        45.0%  on    "
					      "  -               -");
	assert_string_equal(line("1     1 "), "1     1         12.345       12.100         120  "
					      "0x00        on      ok            0       0");
	assert_string_equal(line("supervisor "), "supervisor  mode aquatic  script running "
						 "paper-quick.lua  trials done 3");
	assert_string_equal(line("  (none"), "  (none yet)");
}

static void a_fault_is_named_with_its_reason_and_marked_bad(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	st.state = AALR_STATE_FAULT;
	st.fault = AALR_FAULT_SERVO_COMM;
	/* a reason that fills its field without a NUL is cut at the field */
	memset(st.fault_reason, 'x', sizeof(st.fault_reason));
	st.degraded = 1;
	aalr_top_model_build(&M, &st, NULL, NULL, 100 * S_NS);
	assert_non_null(strstr(line("rt "), "fault servo-comm: xxxx"));
	assert_non_null(strstr(line("rt "), "DEGRADED"));
	assert_int_equal(M.lines[1].attr, AALR_TOP_BAD);
	assert_true(strlen(line("rt ")) < AALR_TOP_COLS);
}

static void counts_beyond_the_abi_are_clipped_and_no_reading_shows_as_a_dash(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	st.n_zones = 99;
	st.n_arms = UINT32_MAX;
	st.zones[0].now.temp_mc = INT32_MAX;
	st.zones[1].now.temp_mc = 126000; /* beyond the DS18B20 */
	st.zones[2].now.temp_mc = -56000;
	aalr_top_model_build(&M, &st, NULL, NULL, 100 * S_NS);
	assert_string_equal(line("1     -"), "1     -        40.00     -             45.0%  on    "
					     "  -               -");
	assert_true(has_line("4     "));
	assert_false(has_line("5     "));
	assert_non_null(strstr(line("2     -"), "off"));
	assert_non_null(strstr(line("3     -"), "off"));
}

static void non_finite_stroke_numbers_are_shown_as_they_are(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	st.amplitude_deg = NAN;
	st.freq_hz = INFINITY;
	st.offset_deg = -INFINITY;
	aalr_top_model_build(&M, &st, NULL, NULL, 100 * S_NS);
	assert_non_null(strstr(line("stroke "), "amplitude nan deg  freq inf Hz  offset -inf deg"));
}

static void a_status_older_than_a_second_is_called_stale(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	aalr_top_model_build(&M, &st, NULL, NULL, 101 * S_NS);
	assert_false(has_line("rt     STALE"));
	aalr_top_model_build(&M, &st, NULL, NULL, 102 * S_NS + 500000000);
	assert_string_equal(line("rt     STALE"), "rt     STALE: the last status is 2.5 s old "
						 "(aalr-rt stalled or gone)");
}

static void without_rt_or_supervisor_the_view_says_why(void **state)
{
	struct aalr_top_sup sup = {.why = "aalr-supervisor is not running (no socket at /x)"};

	(void)state;
	aalr_top_model_build(&M, NULL, "aalr-rt is not running (no segment): /aalr: gone", &sup,
			     0);
	assert_string_equal(M.lines[0].text, "aalr top   mode -   (q quits, r redraws)");
	assert_string_equal(M.lines[1].text, "rt     aalr-rt is not running (no segment): /aalr: gone");
	assert_int_equal(M.lines[1].attr, AALR_TOP_WARN);
	assert_string_equal(line("supervisor "),
			    "supervisor  aalr-supervisor is not running (no socket at /x)");
	assert_false(has_line("zone "));
}

static void a_zone_cooled_below_melting_stays_liquid_until_nucleation(void **state)
{
	struct aalr_abi_status st;
	static const struct {
		int32_t mc;
		const char *phase;
	} steps[] = {
		{25000, "solid"},  {29760, "liquid"}, {20000, "supercooled"},
		{9770, "supercooled"}, {9760, "solid"}, {20000, "solid"}, {31000, "liquid"},
	};

	(void)state;
	record(&st);
	for (size_t i = 0; i < sizeof(steps) / sizeof(steps[0]); i++) {
		st.zones[0].now.temp_mc = steps[i].mc;
		aalr_top_model_build(&M, &st, NULL, NULL, st.now_mono_ns);
		assert_non_null(strstr(line("1     "), steps[i].phase));
		if (strcmp(steps[i].phase, "solid") == 0)
			assert_null(strstr(line("1     "), "liquid"));
	}
}

static void the_time_to_target_follows_the_heating_rate(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	st.zones[0].now.temp_mc = 30000;
	aalr_top_model_build(&M, &st, NULL, NULL, st.now_mono_ns);
	assert_non_null(strstr(line("1     30.00"), "  -")); /* one sample: no rate */
	/* +1 K in 1 s, 9 K to go: 9 s */
	st.now_mono_ns += S_NS;
	st.zones[0].now.temp_mc = 31000;
	aalr_top_model_build(&M, &st, NULL, NULL, st.now_mono_ns);
	assert_non_null(strstr(line("1     31.00"), "~9 s"));
	/* samples closer than 0.5 s do not count */
	st.now_mono_ns += S_NS / 10;
	st.zones[0].now.temp_mc = 39000;
	aalr_top_model_build(&M, &st, NULL, NULL, st.now_mono_ns);
	assert_non_null(strstr(line("1     39.00"), "~1 s"));
	/* off: no time left to show */
	st.zones[0].now.target_mc = 0;
	aalr_top_model_build(&M, &st, NULL, NULL, st.now_mono_ns);
	assert_non_null(strstr(line("1     39.00"), "off"));
	assert_null(strstr(line("1     39.00"), "~"));
}

static void the_model_refuses_non_finite_or_inverted_temperatures(void **state)
{
	struct aalr_top_model m;

	(void)state;
	memset(&m, 0x5a, sizeof(m));
	assert_int_equal(aalr_top_model_init(&m, NAN, 9.76), -EINVAL);
	assert_int_equal(aalr_top_model_init(&m, 29.76, NAN), -EINVAL);
	assert_int_equal(aalr_top_model_init(&m, INFINITY, 9.76), -EINVAL);
	assert_int_equal(aalr_top_model_init(&m, 29.76, -INFINITY), -EINVAL);
	assert_int_equal(aalr_top_model_init(&m, 29.76, 29.76), -EINVAL);
	assert_int_equal(aalr_top_model_init(&m, 9.76, 29.76), -EINVAL);
	assert_int_equal(((unsigned char *)&m)[0], 0x5a);
	assert_int_equal(aalr_top_model_init(&m, 29.76, 9.76), 0);
}

static void events_keep_the_last_eight_newest_last_without_control_bytes(void **state)
{
	static struct aalr_top_sup sup = {.up = true, .mode = "aerial"};
	char text[32];

	(void)state;
	for (int i = 1; i <= 10; i++) {
		snprintf(text, sizeof(text), "line %d", i);
		aalr_top_sup_event(&sup, text);
	}
	aalr_top_sup_event(&sup, "script: started e2e.lua\x1b[2J");
	aalr_top_model_build(&M, NULL, "", &sup, 0);
	assert_int_equal(sup.n_events, 11);
	assert_string_equal(sup.script_name, "e2e.lua [2J");
	assert_false(has_line("  line 3"));
	assert_string_equal(M.lines[M.n_lines - 8].text, "  line 4");
	assert_string_equal(M.lines[M.n_lines - 1].text, "  script: started e2e.lua [2J");
}

static void notifications_become_event_lines_and_strokes_are_left_out(void **state)
{
	char buf[AALR_TOP_COLS];
	json_t *p;

	(void)state;
	p = json_pack("{s:s, s:s}", "source", "sup", "text", "mode: AERIAL -> TO_AQUATIC");
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), 0);
	assert_string_equal(buf, "mode: AERIAL -> TO_AQUATIC");
	json_decref(p);
	p = json_pack("{s:s, s:i, s:i, s:i, s:i}", "source", "rt", "seq", 7, "t_mono_ns", 1,
		      "kind", AALR_EV_FAULT, "ref_seq", 0);
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), 0);
	assert_string_equal(buf, "rt: fault (event 7, setpoint 0)");
	json_decref(p);
	p = json_pack("{s:s, s:i, s:i, s:i}", "source", "rt", "seq", 8, "kind", 99, "ref_seq", 3);
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), 0);
	assert_string_equal(buf, "rt: ? (event 8, setpoint 3)");
	json_decref(p);
	p = json_pack("{s:s, s:i, s:i}", "source", "rt", "seq", 9, "kind", AALR_EV_STROKE);
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), -ENOENT);
	json_decref(p);
	p = json_pack("{s:s}", "source", "rt");
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), -EINVAL);
	json_decref(p);
	p = json_pack("[i]", 1);
	assert_int_equal(top_sup__event_text(p, buf, sizeof(buf)), -EINVAL);
	json_decref(p);
}

static void the_last_trial_is_summarised_with_its_speed(void **state)
{
	char buf[AALR_TOP_COLS];
	uint32_t n = 99;
	json_t *t;

	(void)state;
	t = json_array();
	assert_int_equal(top_sup__trial_text(t, buf, sizeof(buf), &n), -ENOENT);
	assert_int_equal(n, 0);
	json_array_append_new(t, json_pack("{s:i}", "index", 0));
	json_array_append_new(
		t, json_pack("{s:i, s:s, s:f, s:f, s:f, s:f, s:f, s:n, s:i}", "index", 1, "label",
			     "a60-f1", "amplitude_deg", 60.0, "freq_hz", 1.0, "accel_dps2", 0.0,
			     "offset_deg", 0.0, "speed_truth_mm_s", 42.25, "speed_pred_mm_s",
			     "faults", 0));
	assert_int_equal(top_sup__trial_text(t, buf, sizeof(buf), &n), 0);
	assert_int_equal(n, 2);
	assert_string_equal(buf, "#1 a60-f1  amplitude 60.0 deg  freq 1.00 Hz  accel 0 deg/s2  "
				 "offset 0.0 deg  speed 42.2 mm/s (predicted 0.0)  faults 0");
	json_decref(t);
	t = json_pack("{s:i}", "index", 0);
	assert_int_equal(top_sup__trial_text(t, buf, sizeof(buf), &n), -EINVAL);
	json_decref(t);
}

/* The first @len bytes of a /proc/stat: the steal counter, or the refusal. */
static int parse(const char *text, uint64_t *ticks)
{
	return aalr_top_steal_parse(text, strlen(text), ticks);
}

static void the_steal_is_the_cpu_lines_eighth_counter(void **state)
{
	/* this machine's head of /proc/stat, steal made non-zero */
	static const char stat[] = "cpu  3995794 44632 2900573 3328628 20697 0 46022 1234 0 0\n"
				   "cpu0 1961271 20727 1426033 1735710 4499 0 19616 999 0 0\n"
				   "intr 1 2 3";
	uint64_t ticks = 77;

	(void)state;
	assert_int_equal(parse(stat, &ticks), 0);
	assert_int_equal(ticks, 1234);
	/* a kernel without guest counters: the eight are enough */
	assert_int_equal(parse("cpu 1 2 3 4 5 6 7 8\n", &ticks), 0);
	assert_int_equal(ticks, 8);
	assert_int_equal(parse("cpu 0 0 0 0 0 0 0 18446744073709551615 0\n", &ticks), 0);
	assert_true(ticks == UINT64_MAX);
	/* the buffer need not end in a NUL: its length bounds the line */
	assert_int_equal(aalr_top_steal_parse("cpu 1 2 3 4 5 6 7 9\nXX", 20, &ticks), 0);
	assert_int_equal(ticks, 9);
}

static void a_bad_or_short_stat_line_is_refused_and_changes_nothing(void **state)
{
	static const char *const bad[] = {
		"",
		"\n",
		"cpu\n",
		"cpu \n",
		"cpu 1 2 3 4 5 6 7\n",           /* no steal counter */
		"cpu 1 2 3 4 5 6 7 8",            /* cut before its end: 8 may be 80 */
		"cpu0 1 2 3 4 5 6 7 8\n",        /* one CPU's, not the machine's */
		"intr 1 2 3 4 5 6 7 8\n",
		"cpu 1 2 3 4 5 6 7 x8\n",
		"cpu 1 2 3 4 5 6 7 -8\n",
		"cpu 1 2 3 4 5 6 7 8.5\n",
		"cpu 1 2 3 4 5 6 7 nan\n",
		"cpu 1 2 3 4 5 6 7 inf\n",
		"cpu 1 2 3 4 5 6 7 8 nan\n",     /* a later counter that is none */
		"cpu 1 2 3 4 5 6 7 18446744073709551616\n", /* beyond 64 bits */
		"cpu\t1 2 3 4 5 6 7 8\n",
	};
	uint64_t ticks = 77;

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		if (parse(bad[i], &ticks) != -EINVAL)
			fail_msg("'%s' was not refused", bad[i]);
		assert_int_equal(ticks, 77);
	}
	/* the newline beyond the length given is not there */
	assert_int_equal(aalr_top_steal_parse("cpu 1 2 3 4 5 6 7 8\n", 19, &ticks), -EINVAL);
	assert_int_equal(ticks, 77);
}

static void the_steal_clock_rate_must_be_a_positive_count_of_ticks(void **state)
{
	struct aalr_top_steal s;

	(void)state;
	memset(&s, 0x5a, sizeof(s));
	assert_int_equal(aalr_top_steal_init(&s, -1), -EINVAL); /* sysconf's failure */
	assert_int_equal(aalr_top_steal_init(&s, 0), -EINVAL);
	assert_int_equal(aalr_top_steal_init(&s, 1000001), -EINVAL);
	assert_int_equal(((unsigned char *)&s)[0], 0x5a);
	assert_int_equal(aalr_top_steal_init(&s, 100), 0);
	assert_int_equal(s.tick_hz, 100);
	assert_false(s.have);
	assert_true(isnan(s.ms_per_s));
}

static const char *loop_line(struct aalr_abi_status *st, int64_t now_ns)
{
	st->now_mono_ns = now_ns;
	aalr_top_model_build(&M, st, NULL, NULL, now_ns);
	return strstr(line("loop "), "steal ");
}

static void the_loop_line_shows_the_last_intervals_steal_and_the_total(void **state)
{
	struct aalr_abi_status st;
	int64_t t = 100 * S_NS;

	(void)state;
	record(&st);
	/* never initialised (sysconf failed): nothing to say */
	aalr_top_steal_sample(&M.steal, 1000, t);
	assert_string_equal(loop_line(&st, t), "steal -");
	assert_int_equal(aalr_top_steal_init(&M.steal, 100), 0);
	assert_string_equal(loop_line(&st, t), "steal -");
	/* the first sample: a baseline, no interval yet */
	aalr_top_steal_sample(&M.steal, 1000, t);
	assert_string_equal(loop_line(&st, t), "steal - ms/s, 0.00 s total");
	/* 10 ticks (100 ms) in 0.25 s */
	t += S_NS / 4;
	aalr_top_steal_sample(&M.steal, 1010, t);
	assert_string_equal(loop_line(&st, t), "steal 400 ms/s, 0.10 s total");
	/* none in the next 0.5 s */
	t += S_NS / 2;
	aalr_top_steal_sample(&M.steal, 1010, t);
	assert_string_equal(loop_line(&st, t), "steal 0 ms/s, 0.10 s total");
	/* two CPUs' worth: 2 s of steal in 1 s */
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 1210, t);
	assert_string_equal(loop_line(&st, t), "steal 2000 ms/s, 2.10 s total");
}

static void a_steal_count_that_goes_backwards_or_is_missing_is_no_data(void **state)
{
	struct aalr_abi_status st;
	int64_t t = 100 * S_NS;

	(void)state;
	record(&st);
	assert_int_equal(aalr_top_steal_init(&M.steal, 100), 0);
	aalr_top_steal_sample(&M.steal, 1000, t);
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 1010, t);
	assert_string_equal(loop_line(&st, t), "steal 100 ms/s, 0.10 s total");
	/* backwards: no data, the total kept, and a new baseline */
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 500, t);
	assert_string_equal(loop_line(&st, t), "steal - ms/s, 0.10 s total");
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 505, t);
	assert_string_equal(loop_line(&st, t), "steal 50 ms/s, 0.15 s total");
	/* a refresh without a reading: no data; the next spans both intervals */
	t += S_NS;
	aalr_top_steal_none(&M.steal);
	assert_string_equal(loop_line(&st, t), "steal - ms/s, 0.15 s total");
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 525, t);
	assert_string_equal(loop_line(&st, t), "steal 100 ms/s, 0.35 s total");
	/* a sample at the last one's time: no interval, its ticks wait for the next */
	aalr_top_steal_sample(&M.steal, 530, t);
	assert_string_equal(loop_line(&st, t), "steal - ms/s, 0.35 s total");
	t += S_NS;
	aalr_top_steal_sample(&M.steal, 530, t);
	assert_string_equal(loop_line(&st, t), "steal 50 ms/s, 0.40 s total");
}

static json_t *loads(const char *text)
{
	json_error_t je;
	json_t *j = json_loads(text, 0, &je);

	if (!j)
		fail_msg("bad JSON in the test: %s: %s", je.text, text);
	return j;
}

/* The status result's progress parts as the supervisor sends them. */
static const char progress_json[] =
	"{\"mode\": \"to_aquatic\", \"script\": true,"
	" \"sweep\": {\"done\": 2, \"total\": 12, \"left_s\": 95.4,"
	" \"label\": \"a110 f1 x0 o0 r1\"},"
	" \"zones\": [{\"zone\": 1, \"temp_c\": 25.5, \"left_s\": 120.2},"
	" {\"zone\": 2, \"temp_c\": 25.5, \"left_s\": null}],"
	" \"melt_left_s\": 148.0, \"melted_dwell_s\": 10.0}";

static void the_sweep_and_the_models_times_left_are_read_from_the_status(void **state)
{
	static struct aalr_top_sup sup = {.up = true, .mode = "to_aquatic"};
	json_t *j = loads(progress_json);

	(void)state;
	assert_int_equal(top_sup__progress(j, &sup), 0);
	json_decref(j);
	assert_true(sup.sweep);
	assert_int_equal(sup.sweep_done, 2);
	assert_int_equal(sup.sweep_total, 12);
	assert_true(sup.sweep_left_s == 95.4);
	assert_string_equal(sup.sweep_label, "a110 f1 x0 o0 r1");
	assert_true(sup.has_zone_left[0] && sup.zone_left_s[0] == 120.2);
	assert_false(sup.has_zone_left[1]);
	assert_false(sup.has_zone_left[2]);
	assert_true(sup.has_melt_left && sup.melt_left_s == 148.0);
	assert_true(sup.has_melt_dwell && sup.melt_dwell_s == 10.0);
	/* no sweep, nothing left to say: each part back to none */
	j = loads("{\"sweep\": null, \"zones\": [{\"left_s\": null}], \"melt_left_s\": null}");
	assert_int_equal(top_sup__progress(j, &sup), 0);
	json_decref(j);
	assert_false(sup.sweep);
	assert_false(sup.has_zone_left[0]);
	assert_false(sup.has_melt_left);
	assert_false(sup.has_melt_dwell);
	/* a supervisor of before the progress fields: none of them */
	j = loads("{\"mode\": \"aerial\", \"zones\": [{\"zone\": 1}]}");
	assert_int_equal(top_sup__progress(j, &sup), 0);
	json_decref(j);
	assert_false(sup.sweep || sup.has_zone_left[0] || sup.has_melt_left);
}

static void progress_out_of_shape_is_not_shown_and_the_rest_is_kept(void **state)
{
	static const char *const bad_sweeps[] = {
		"{\"done\": 13, \"total\": 12, \"left_s\": 1, \"label\": \"x\"}",
		"{\"done\": 0, \"total\": 0, \"left_s\": 1, \"label\": \"x\"}",
		"{\"done\": -1, \"total\": 12, \"left_s\": 1, \"label\": \"x\"}",
		"{\"done\": 1.5, \"total\": 12, \"left_s\": 1, \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 2000000, \"left_s\": 1, \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 12, \"left_s\": -0.5, \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 12, \"left_s\": 1.7e308, \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 12, \"left_s\": \"95\", \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 12, \"left_s\": null, \"label\": \"x\"}",
		"{\"done\": 1, \"total\": 12, \"left_s\": 1}",
		"{\"done\": 1, \"total\": 12, \"left_s\": 1, \"label\": 7}",
		"\"trial 2 of 12\"",
		"[2, 12]",
	};
	/* below 0, beyond TOP_SUP_MAX_S (1e7), not a number */
	static const char *const bad_seconds[] = {"-1", "-1e-9", "10000000.5", "1.7e308",
						  "\"120\"", "true", "{}", "[1]"};
	static struct aalr_top_sup sup;
	char text[512], doc[256];
	json_t *j;

	(void)state;
	for (size_t i = 0; i < sizeof(bad_sweeps) / sizeof(bad_sweeps[0]); i++) {
		snprintf(text, sizeof(text),
			 "{\"sweep\": %s, \"zones\": [{\"left_s\": 30}], \"melt_left_s\": 40}",
			 bad_sweeps[i]);
		sup.sweep = true;
		j = loads(text);
		if (top_sup__progress(j, &sup) != -EINVAL)
			fail_msg("sweep %s was not refused", bad_sweeps[i]);
		json_decref(j);
		assert_false(sup.sweep);
		assert_true(sup.has_zone_left[0] && sup.zone_left_s[0] == 30);
		assert_true(sup.has_melt_left && sup.melt_left_s == 40);
	}
	for (size_t i = 0; i < sizeof(bad_seconds) / sizeof(bad_seconds[0]); i++) {
		snprintf(doc, sizeof(doc),
			 "{\"zones\": [{\"left_s\": %s}, {\"left_s\": 5}], \"melt_left_s\": 40}",
			 bad_seconds[i]);
		j = loads(doc);
		assert_int_equal(top_sup__progress(j, &sup), -EINVAL);
		json_decref(j);
		assert_false(sup.has_zone_left[0]);
		assert_true(sup.has_zone_left[1] && sup.zone_left_s[1] == 5);
		assert_true(sup.has_melt_left);
		snprintf(doc, sizeof(doc), "{\"zones\": [{\"left_s\": 5}], \"melt_left_s\": %s}",
			 bad_seconds[i]);
		j = loads(doc);
		assert_int_equal(top_sup__progress(j, &sup), -EINVAL);
		json_decref(j);
		assert_false(sup.has_melt_left);
		assert_true(sup.has_zone_left[0]);
	}
	/* the bounds themselves are in */
	j = loads("{\"zones\": [{\"left_s\": 0}], \"melt_left_s\": 1e7}");
	assert_int_equal(top_sup__progress(j, &sup), 0);
	json_decref(j);
	assert_true(sup.has_zone_left[0] && sup.zone_left_s[0] == 0);
	assert_true(sup.has_melt_left && sup.melt_left_s == 1e7);
	/* NaN and Inf cannot arrive: jansson refuses them as JSON (and a real
	 * cannot be made of them), so the socket's line is a parse error */
	assert_null(json_loads("{\"melt_left_s\": NaN}", 0, NULL));
	assert_null(json_loads("{\"melt_left_s\": Infinity}", 0, NULL));
	assert_null(json_loads("{\"melt_left_s\": 1e999}", 0, NULL));
	assert_null(json_real(NAN));
	assert_null(json_real(INFINITY));
	/* zones of another shape, a status that is no object */
	j = loads("{\"zones\": {\"left_s\": 5}, \"melt_left_s\": 40}");
	assert_int_equal(top_sup__progress(j, &sup), -EINVAL);
	json_decref(j);
	assert_false(sup.has_zone_left[0]);
	assert_true(sup.has_melt_left);
	j = loads("{\"zones\": [7, {\"left_s\": 5}]}");
	assert_int_equal(top_sup__progress(j, &sup), -EINVAL);
	json_decref(j);
	assert_false(sup.has_zone_left[0]);
	assert_true(sup.has_zone_left[1]);
	j = loads("[1]");
	assert_int_equal(top_sup__progress(j, &sup), -EINVAL);
	json_decref(j);
	assert_false(sup.sweep || sup.has_zone_left[1] || sup.has_melt_left);
}

static void the_view_shows_the_sweep_the_models_eta_and_the_melts_time_left(void **state)
{
	static struct aalr_top_sup sup = {.up = true, .mode = "to_aquatic", .script = true};
	struct aalr_abi_status st;
	json_t *j = loads(progress_json);

	(void)state;
	assert_int_equal(top_sup__progress(j, &sup), 0);
	json_decref(j);
	record(&st);
	st.n_zones = 2;
	st.zones[0].now = (struct aalr_abi_zone_sample){.temp_mc = 25500, .target_mc = 40000};
	st.zones[1].now = (struct aalr_abi_zone_sample){.temp_mc = 25500, .target_mc = 40000};
	aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
	/* +0.5 K/s seen in both zones: zone 2 has no model estimate, so the rate */
	st.now_mono_ns += S_NS;
	st.zones[0].now.temp_mc = st.zones[1].now.temp_mc = 26000;
	aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
	assert_string_equal(line("1     26"), "1     26.00    40.00     solid          0.0%  off   "
					      "  -               ~120 s (model)");
	assert_string_equal(line("2     26"), "2     26.00    40.00     solid          0.0%  off   "
					      "  -               ~28 s (rate)");
	assert_string_equal(line("sweep "), "sweep       trial 3 of 12 (2 done), ~95 s left, now "
					    "a110 f1 x0 o0 r1");
	assert_string_equal(line("melting "), "melting     every zone melted in ~148 s (the "
					      "thermal model), then held 10 s");
	/* the supervisor line, then the progress, then the last trial */
	assert_ptr_equal(line("sweep "), line("supervisor ") + sizeof(M.lines[0]));
	/* the sweep's last trial done; a label with control bytes blanked */
	sup.sweep_done = 12;
	aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
	assert_string_equal(line("sweep "), "sweep       all 12 trials done, ~95 s left");
	sup.sweep_done = 0;
	snprintf(sup.sweep_label, sizeof(sup.sweep_label), "a1\x1b[2J\n");
	sup.has_melt_dwell = false;
	aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
	assert_string_equal(line("sweep "), "sweep       trial 1 of 12 (0 done), ~95 s left, now "
					    "a1 [2J ");
	assert_string_equal(line("melting "), "melting     every zone melted in ~148 s (the "
					      "thermal model)");
	/* the supervisor gone: what it said last is not shown as if current */
	sup.up = false;
	aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
	assert_false(has_line("sweep "));
	assert_false(has_line("melting "));
	assert_non_null(strstr(line("1     26"), "~28 s (rate)"));
}

static void building_the_view_allocates_nothing(void **state)
{
	static struct aalr_top_sup sup = {.up = true, .mode = "aquatic", .last_trial = "#1",
					  .sweep = true, .sweep_done = 1, .sweep_total = 4,
					  .sweep_left_s = 30, .sweep_label = "a60 f1",
					  .has_zone_left = {true, false, true}, .zone_left_s = {12},
					  .has_melt_left = true, .melt_left_s = 40,
					  .has_melt_dwell = true, .melt_dwell_s = 10};
	struct aalr_abi_status st;

	(void)state;
	record(&st);
	st.n_zones = 4;
	st.n_arms = 4;
	st.fault = AALR_FAULT_RUNAWAY;
	aalr_top_sup_event(&sup, "warm-up");
	assert_int_equal(aalr_top_steal_init(&M.steal, 100), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 100; i++) {
		char stat[64];
		uint64_t ticks = 0;

		snprintf(stat, sizeof(stat), "cpu  1 2 3 4 5 6 7 %d 0 0\n", i % 50);
		if (aalr_top_steal_parse(stat, strlen(stat), &ticks) == 0)
			aalr_top_steal_sample(&M.steal, ticks, st.now_mono_ns);
		else
			aalr_top_steal_none(&M.steal);
		st.now_mono_ns += S_NS;
		st.zones[0].now.temp_mc += 10;
		aalr_top_sup_event(&sup, "script: started x.lua");
		(void)aalr_top_model_build(&M, &st, NULL, &sup, st.now_mono_ns);
		(void)aalr_top_model_build(&M, NULL, "gone", NULL, st.now_mono_ns);
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup(a_status_record_shows_every_part_with_its_units, setup),
		cmocka_unit_test_setup(a_fault_is_named_with_its_reason_and_marked_bad, setup),
		cmocka_unit_test_setup(
			counts_beyond_the_abi_are_clipped_and_no_reading_shows_as_a_dash, setup),
		cmocka_unit_test_setup(non_finite_stroke_numbers_are_shown_as_they_are, setup),
		cmocka_unit_test_setup(a_status_older_than_a_second_is_called_stale, setup),
		cmocka_unit_test_setup(without_rt_or_supervisor_the_view_says_why, setup),
		cmocka_unit_test_setup(a_zone_cooled_below_melting_stays_liquid_until_nucleation,
				       setup),
		cmocka_unit_test_setup(the_time_to_target_follows_the_heating_rate, setup),
		cmocka_unit_test(the_model_refuses_non_finite_or_inverted_temperatures),
		cmocka_unit_test_setup(
			events_keep_the_last_eight_newest_last_without_control_bytes, setup),
		cmocka_unit_test(notifications_become_event_lines_and_strokes_are_left_out),
		cmocka_unit_test(the_last_trial_is_summarised_with_its_speed),
		cmocka_unit_test(the_steal_is_the_cpu_lines_eighth_counter),
		cmocka_unit_test(a_bad_or_short_stat_line_is_refused_and_changes_nothing),
		cmocka_unit_test(the_steal_clock_rate_must_be_a_positive_count_of_ticks),
		cmocka_unit_test_setup(the_loop_line_shows_the_last_intervals_steal_and_the_total,
				       setup),
		cmocka_unit_test_setup(a_steal_count_that_goes_backwards_or_is_missing_is_no_data,
				       setup),
		cmocka_unit_test(the_sweep_and_the_models_times_left_are_read_from_the_status),
		cmocka_unit_test(progress_out_of_shape_is_not_shown_and_the_rest_is_kept),
		cmocka_unit_test_setup(
			the_view_shows_the_sweep_the_models_eta_and_the_melts_time_left, setup),
		cmocka_unit_test_setup(building_the_view_allocates_nothing, setup),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

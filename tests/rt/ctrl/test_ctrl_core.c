/* SPDX-License-Identifier: MIT */
/* rt/ctrl: the controller's step driven cycle by cycle with synthetic
 * inputs (ctrl_rig.h), every decision asserted on its outputs and events. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "ctrl_internal.h"
#include "ctrl_rig.h"

static int setup(void **state)
{
	(void)state;
	rig_config(&R.cfg);
	return rig_start() == 0 ? 0 : -1;
}

static double t_s(void)
{
	return (double)(R.now - RIG_T0) * 1e-9;
}

static double rel_of_raw(int32_t raw)
{
	return raw * 360.0 / 4096.0 - 180.0;
}

/* The goal the core must send for stroke angle @rel on arm 0 (zero 180, +1). */
static int32_t goal_of_rel(double rel)
{
	return raw_of_deg(180.0 + rel);
}

/* A generator as the core drives it, started in the same cycle. */
static struct stroke_gen ref;

static void ref_start(const struct stroke_params *p, double from_rel)
{
	struct stroke_gen_config gc = {.approach_dps = R.cfg.homing_dps,
				       .approach_dps2 = R.cfg.homing_dps2};

	stroke_gen_init(&ref, &gc, from_rel);
	assert_int_equal(stroke_gen_start(&ref, p, t_s(), NULL), 0);
}

static int32_t ref_goal(void)
{
	struct stroke_sample s;

	stroke_gen_step(&ref, t_s(), &s);
	return goal_of_rel(s.pos_deg);
}

static const struct stroke_params p110 = {.amplitude_deg = 110, .freq_hz = 1};

/* Torque on at @raw, then row @p from there; the reference follows. */
static void row_from(int32_t raw, const struct stroke_params *p)
{
	struct aalr_abi_setpoint sp = rig_row_sp(p->amplitude_deg, p->freq_hz);

	R.servo[0].pos_raw = raw;
	assert_int_equal(rig_torque(1, 1), 0);
	assert_int_equal(rig_push(&sp), 0);
	ref_start(p, rel_of_raw(raw));
	assert_int_equal(R.out.arm[0].goal_raw, ref_goal());
}

static void torque_on_holds_the_present_position_without_a_jump(void **state)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_TORQUE);

	(void)state;
	R.servo[0].pos_raw = 2100;
	sp.arm_mask = 1;
	sp.on = 1;
	rig_feedback();
	assert_int_equal(ctrl_setpoint(&R.c, &sp), 0);
	ctrl_step(&R.c, &R.out);
	/* The switch and its goal in one output: the goal is where this
	 * cycle's reply says the limp arm is, sent before Torque Enable. */
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_ON);
	assert_true(R.out.arm[0].send_goal);
	assert_int_equal(R.out.arm[0].goal_raw, 2100);
	rig_carry_out();
	assert_int_equal(rig_answer(sp.seq)->kind, AALR_EV_ACCEPTED);
	rig_cycle();
	assert_true(R.out.arm[0].send_goal);
	assert_int_equal(R.out.arm[0].goal_raw, 2100);
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_NONE);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	rig_cycles(100);
	assert_int_equal(R.servo[0].min_sent, 2100);
	assert_int_equal(R.servo[0].max_sent, 2100);
	assert_int_equal(R.servo[0].torque_on_requests, 1);
}

/* Outside its limits the arm is never switched on: holding it there would
 * clamp its first goal, a jump to the limit. */
static void torque_on_outside_the_limits_is_not_sent(void **state)
{
	(void)state;
	R.servo[0].pos_raw = raw_of_deg(100); /* limits 115 .. 245 */
	assert_int_equal(rig_torque(1, 1), 0);
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_NONE);
	assert_false(R.out.arm[0].send_goal);
	assert_int_equal(R.servo[0].sent, 0);
	assert_int_equal(R.servo[0].torque_on_requests, 0);
	assert_false(R.c.arm[0].torque_on);
	assert_int_equal(rig_count(AALR_EV_INFO, 0, NULL), 1);
}

/* Four arms in one setpoint: each switched in the same cycle, each with
 * its own present as its goal, with nothing to wait for (the process
 * sends the goals and one Sync Write of Torque Enable). An arm whose slot
 * carried another read that cycle waits for the next reply instead of
 * using an old one. */
static void torque_on_for_four_arms_goes_out_in_one_cycle_each_at_its_present(void **state)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_TORQUE);
	static const int32_t at[4] = {2000, 2050, 2100, 2150};

	(void)state;
	rig_config(&R.cfg);
	R.cfg.n_arms = 4;
	for (uint32_t i = 1; i < 4; i++) {
		R.cfg.arm[i] = R.cfg.arm[0];
		R.cfg.arm[i].servo_id = (uint8_t)(i + 1);
	}
	assert_int_equal(rig_start(), 0);
	for (uint32_t i = 0; i < 4; i++)
		R.servo[i].pos_raw = at[i];
	R.servo[3].nodata = true;
	sp.arm_mask = 0xF;
	sp.on = 1;
	assert_int_equal(rig_push(&sp), 0);
	for (uint32_t i = 0; i < 3; i++) {
		assert_int_equal(R.out.arm[i].torque, CTRL_TORQUE_ON);
		assert_true(R.out.arm[i].send_goal);
		assert_int_equal(R.out.arm[i].goal_raw, at[i]);
	}
	assert_int_equal(R.out.arm[3].torque, CTRL_TORQUE_NONE);
	assert_false(R.out.arm[3].send_goal);
	R.servo[3].nodata = false;
	R.servo[3].pos_raw = 2160; /* where the next reply finds it */
	rig_cycle();
	assert_int_equal(R.out.arm[3].torque, CTRL_TORQUE_ON);
	assert_int_equal(R.out.arm[3].goal_raw, 2160);
	rig_cycles(50);
	for (uint32_t i = 0; i < 4; i++) {
		assert_true(R.c.arm[i].torque_on);
		assert_int_equal(R.servo[i].torque_on_requests, 1);
		assert_int_equal(R.servo[i].min_sent, i == 3 ? 2160 : at[i]);
		assert_int_equal(R.servo[i].max_sent, i == 3 ? 2160 : at[i]);
	}
}

/* No good reply for CTRL_TORQUE_WAIT_CYCLES (or an Alert in the reply it
 * would go out with): nothing is sent, torque stays off, an INFO says why;
 * a missed reply or two are waited out; a Torque Enable that does not
 * read back 1 is switched off again (the servo may have taken it while its
 * answer was lost). */
static void torque_on_without_a_good_reply_or_read_back_stays_off(void **state)
{
	(void)state;
	R.cfg.servo_timeout_ns = S; /* the wait ends before SERVO_COMM would */
	assert_int_equal(rig_start(), 0);
	R.servo[0].silent = true;
	assert_int_equal(rig_torque(1, 1), 0);
	assert_true(R.c.arm[0].torque_pending); /* waiting */
	rig_cycles(CTRL_TORQUE_WAIT_CYCLES - 2);
	assert_true(R.c.arm[0].torque_pending);
	assert_int_equal(rig_count(AALR_EV_INFO, 0, NULL), 0);
	rig_cycle();
	assert_int_equal(R.servo[0].torque_on_requests, 0);
	assert_false(R.c.arm[0].torque_on || R.c.arm[0].torque_pending);
	assert_int_equal(rig_count(AALR_EV_INFO, 0, NULL), 1);
	R.servo[0].silent = false;
	R.servo[0].alert = true;
	assert_int_equal(rig_torque(1, 1), 0);
	assert_int_equal(R.servo[0].torque_on_requests, 0);
	assert_false(R.c.arm[0].torque_on || R.c.arm[0].torque_pending);
	assert_int_equal(rig_count(AALR_EV_INFO, 0, NULL), 2);
	R.servo[0].alert = false;
	R.servo[0].hw_bits = 0;
	rig_cycle();
	/* sent, but its read-back failed */
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_TORQUE);

	sp.arm_mask = 1;
	sp.on = 1;
	rig_feedback();
	assert_int_equal(ctrl_setpoint(&R.c, &sp), 0);
	ctrl_step(&R.c, &R.out);
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_ON);
	assert_int_equal(ctrl_torque_done(&R.c, 0, -ETIMEDOUT, R.out.arm[0].goal_raw), 0);
	rig_cycle();
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_OFF);
	assert_false(R.c.arm[0].torque_on);
	assert_int_equal(rig_count(AALR_EV_INFO, 0, NULL), 3);
}

static void a_110_deg_1_hz_stroke_follows_the_generator_within_the_limits(void **state)
{
	int32_t lo = raw_of_deg(180 - 55), hi = raw_of_deg(180 + 55);

	(void)state;
	row_from(2048, &p110);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_ROWING);
	for (int k = 0; k < 3000; k++) {
		rig_cycle();
		assert_true(R.out.arm[0].send_goal);
		assert_int_equal(R.out.arm[0].goal_raw, ref_goal());
	}
	/* Sampled every 2 ms at up to 220 deg/s: within 0.44 deg of the ends. */
	assert_in_range(R.servo[0].min_sent, lo, lo + 5);
	assert_in_range(R.servo[0].max_sent, hi - 5, hi);
	assert_true(R.c.strokes >= 7); /* 6 s less the approach's 1.9 s */
	assert_int_equal(R.c.arm[0].clamps, 0);
}

static void a_stroke_beyond_the_arms_limits_is_refused(void **state)
{
	struct aalr_abi_setpoint sp;

	(void)state;
	rig_config(&R.cfg);
	R.cfg.arm[0].max_deg = 230; /* the stroke's top is 235 */
	assert_int_equal(rig_start(), 0);
	assert_int_equal(rig_torque(1, 1), 0);
	sp = rig_row_sp(110, 1);
	assert_int_equal(rig_push(&sp), -ERANGE);
	assert_string_equal(rig_answer(sp.seq)->field, "amplitude_deg");
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
}

static void a_parameter_change_takes_effect_at_the_next_stroke_boundary(void **state)
{
	struct stroke_params p60 = {.amplitude_deg = 60, .freq_hz = 1};
	struct aalr_abi_setpoint sp = rig_row_sp(60, 1);
	struct stroke_gen old;
	struct stroke_sample s;
	uint32_t boundary_stroke;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(1300); /* the approach (about 1.9 s), then into the strokes */
	assert_int_equal(R.c.gen.phase, STROKE_RECOVERY);
	(void)ref_goal();
	old = ref;
	boundary_stroke = ref.stroke + 1;
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(stroke_gen_set(&ref, &p60, NULL), 0);
	assert_int_equal(R.out.arm[0].goal_raw, ref_goal());
	assert_int_equal(rig_count(AALR_EV_STROKE, 0, NULL), 0);
	for (int k = 0; k < 1000; k++) {
		rig_cycle();
		stroke_gen_step(&ref, t_s(), &s);
		assert_int_equal(R.out.arm[0].goal_raw, goal_of_rel(s.pos_deg));
		if (s.stroke < boundary_stroke) {
			/* Until the boundary, the stroke the arm was rowing. */
			stroke_gen_step(&old, t_s(), &s);
			assert_int_equal(R.out.arm[0].goal_raw, goal_of_rel(s.pos_deg));
			assert_int_equal(rig_count(AALR_EV_STROKE, 0, NULL), 0);
			assert_true(R.c.row.amplitude_deg == 110);
		} else {
			assert_int_equal(rig_count(AALR_EV_STROKE, 0, NULL), 1);
			assert_true(R.c.row.amplitude_deg == 60);
		}
	}
	assert_true(ref.stroke > boundary_stroke);
}

static void stop_ends_at_a_stroke_end_then_holds(void **state)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_STOP);
	struct stroke_sample s;
	int32_t last = 0, end_hi = raw_of_deg(235), end_lo = raw_of_deg(125);
	int k;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(1300);
	assert_int_equal(R.c.gen.phase, STROKE_RECOVERY);
	assert_int_equal(rig_push(&sp), 0);
	(void)ref_goal();
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_STOPPING);
	for (k = 0; k < 1000 && ctrl_state(&R.c) == AALR_STATE_STOPPING; k++) {
		rig_cycle();
		stroke_gen_step(&ref, t_s(), &s);
		if (ctrl_state(&R.c) == AALR_STATE_STOPPING)
			assert_int_equal(R.out.arm[0].goal_raw, goal_of_rel(s.pos_deg));
	}
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	assert_true(k <= 1 + 500 / 2 + 1); /* within one stroke of 0.5 s */
	last = R.out.arm[0].goal_raw;
	assert_true(last == end_hi || last == end_lo);
	for (k = 0; k < 500; k++) {
		rig_cycle();
		assert_int_equal(R.out.arm[0].goal_raw, last);
	}
}

static void hold_brakes_and_a_braking_overshoot_is_clamped_to_the_limits(void **state)
{
	struct aalr_abi_setpoint sp;
	int32_t lim = raw_of_deg(236);

	(void)state;
	rig_config(&R.cfg);
	R.cfg.arm[0].max_deg = 236; /* one degree above the stroke's top */
	R.cfg.hold_decel_dps2 = 500;
	assert_int_equal(rig_start(), 0);
	/* Constant speed: the arm turns round at full speed at the ends. */
	row_from(2048, &p110);
	while (!(R.c.gen.phase == STROKE_RECOVERY && R.out.arm[0].goal_raw > raw_of_deg(230)))
		rig_cycle();
	sp = rig_sp(AALR_SP_HOLD);
	assert_int_equal(rig_push(&sp), 0);
	rig_cycles(500);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	assert_int_equal(R.servo[0].max_sent, lim);
	assert_true(R.c.arm[0].clamps > 0);
	struct aalr_abi_status st;

	ctrl_status(&R.c, &st);
	assert_int_equal(st.arms[0].goal_clamps, R.c.arm[0].clamps);
}

static void home_moves_each_arm_to_the_centre_at_the_homing_speed(void **state)
{
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_HOME);
	int32_t prev;
	int k;

	(void)state;

	R.servo[0].pos_raw = raw_of_deg(200);
	assert_int_equal(rig_torque(1, 1), 0);
	sp.centre_deg = 0;
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOMING);
	prev = R.out.arm[0].goal_raw;
	for (k = 0; k < 2000 && ctrl_state(&R.c) == AALR_STATE_HOMING; k++) {
		rig_cycle();
		/* 30 deg/s is 0.06 deg (0.7 tick) per 2 ms cycle. */
		assert_true(abs(R.out.arm[0].goal_raw - prev) <= 1);
		prev = R.out.arm[0].goal_raw;
	}
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	assert_int_equal(R.out.arm[0].goal_raw, 2048);
}

/* The robot: four arms, two mounted the other way round, one generator. */
static void four_arms_row_together_each_as_it_is_mounted(void **state)
{
	static const double zero[4] = {180, 180, 90, 270};
	static const int dir[4] = {1, -1, 1, -1};
	struct aalr_abi_setpoint sp;
	struct stroke_sample s;

	(void)state;
	R.cfg.n_arms = 4;
	for (uint32_t i = 0; i < 4; i++)
		R.cfg.arm[i] = (struct ctrl_arm_config){
			.servo_id = (uint8_t)(i + 1), .direction = dir[i], .zero_offset_deg = zero[i],
			.min_deg = zero[i] - 65, .max_deg = zero[i] + 65, .zone = 0};
	assert_int_equal(rig_start(), 0);
	for (uint32_t i = 0; i < 4; i++)
		R.servo[i].pos_raw = raw_of_deg(zero[i] + dir[i] * (i == 2 ? 20.0 : 0.0));
	assert_int_equal(rig_torque(0x5, 1), 0); /* arms 0 and 2 */
	assert_true(R.servo[0].torque && R.servo[2].torque);
	assert_false(R.servo[1].torque || R.servo[3].torque);
	sp = rig_row_sp(110, 1);
	assert_int_equal(rig_push(&sp), -EBUSY); /* arms 1 and 3 are off */
	assert_int_equal(rig_torque(0xA, 1), 0);
	sp = rig_row_sp(110, 1);
	assert_int_equal(rig_push(&sp), -EBUSY); /* arm 2 holds 20 deg away */
	assert_string_equal(rig_answer(sp.seq)->reason, "the arms hold apart: home them first");
	sp = rig_sp(AALR_SP_HOME);
	assert_int_equal(rig_push(&sp), 0);
	for (int k = 0; k < 3000 && ctrl_state(&R.c) == AALR_STATE_HOMING; k++)
		rig_cycle();
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	for (uint32_t i = 0; i < 4; i++)
		assert_int_equal(R.out.arm[i].goal_raw, raw_of_deg(zero[i]));
	sp = rig_row_sp(110, 1);
	assert_int_equal(rig_push(&sp), 0);
	ref_start(&p110, 0);
	for (int k = 0; k < 2500; k++) {
		rig_cycle();
		stroke_gen_step(&ref, t_s(), &s);
		for (uint32_t i = 0; i < 4; i++) {
			assert_true(R.out.arm[i].send_goal);
			assert_int_equal(R.out.arm[i].goal_raw, raw_of_deg(zero[i] + dir[i] * s.pos_deg));
		}
	}
	for (uint32_t i = 0; i < 4; i++) {
		assert_true(R.servo[i].min_sent >= raw_of_deg(zero[i] - 55));
		assert_true(R.servo[i].max_sent <= raw_of_deg(zero[i] + 55));
		assert_int_equal(R.c.arm[i].clamps, 0);
	}
	/* Torque off on one arm while rowing: the others go on, it gets nothing. */
	assert_int_equal(rig_torque(0x2, 0), 0);
	uint32_t sent1 = R.servo[1].sent;

	rig_cycles(100);
	assert_int_equal(R.servo[1].sent, sent1);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_ROWING);
}

struct bad_row {
	double amplitude, freq, offset, centre;
	uint32_t accel;
	int rc;
	const char *field;
};

static void non_finite_and_out_of_envelope_setpoints_are_refused_and_change_nothing(void **state)
{
	static const struct bad_row bad[] = {
		{NAN, 1, 0, 0, 0, -EINVAL, "amplitude_deg"},
		{INFINITY, 1, 0, 0, 0, -EINVAL, "amplitude_deg"},
		{110, NAN, 0, 0, 0, -EINVAL, "freq_hz"},
		{110, -INFINITY, 0, 0, 0, -EINVAL, "freq_hz"},
		{110, 1, NAN, 0, 0, -EINVAL, "offset_deg"},
		{110, 1, 0, INFINITY, 0, -EINVAL, "centre_deg"},
		{170, 1, 0, 0, 0, -ERANGE, "amplitude_deg"},
		{110, 3, 0, 0, 0, -ERANGE, "freq_hz"},
		{110, 1, 60, 0, 0, -ERANGE, "offset_deg"},
		{110, 1, 0, 0, 5, -ERANGE, "accel_reg"},
		{110, 1, 0, 0, 40000, -EINVAL, "accel_reg"},
		{110, 1, 0, 9, 0, -ERANGE, "amplitude_deg"}, /* top at 64 + the arm: 244 ok; bottom -46 ok */
		{120, 1, 0, 10, 0, -ERANGE, "amplitude_deg"}, /* top at 70: beyond +-65 */
		{0, 1, 0, 0, 0, -EINVAL, "amplitude_deg"},
	};
	struct stroke_sample s;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(100);
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		struct aalr_abi_setpoint sp = rig_row_sp(bad[k].amplitude, bad[k].freq);
		const struct aalr_abi_event *e;
		int rc;

		if (k == 11)
			continue; /* a stroke that fits: not a refusal case */
		sp.offset_deg = bad[k].offset;
		sp.centre_deg = bad[k].centre;
		sp.accel_reg = bad[k].accel;
		rc = rig_push(&sp);
		stroke_gen_step(&ref, t_s(), &s);
		if (R.out.arm[0].goal_raw != goal_of_rel(s.pos_deg))
			fail_msg("case %zu: goal %d want %d (state %u)", k, R.out.arm[0].goal_raw,
				 goal_of_rel(s.pos_deg), ctrl_state(&R.c));
		e = rig_answer(sp.seq);
		assert_non_null(e);
		if (rc != bad[k].rc || strcmp(e->field, bad[k].field) != 0)
			fail_msg("case %zu: rc %d field %s (%s)", k, rc, e->field, e->reason);
		assert_int_equal(e->kind, AALR_EV_REJECTED);
		assert_true(e->reason[0] != '\0');
	}
	/* Heat targets and HOME's centre the same way. */
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_HEAT);
	const double targets[] = {NAN, INFINITY, -INFINITY, 55, -30};
	const int codes[] = {-EINVAL, -EINVAL, -EINVAL, -ERANGE, -ERANGE};

	for (size_t k = 0; k < 5; k++) {
		assert_int_equal(rig_heat(1, targets[k], 1), codes[k]);
		assert_string_equal(rig_answer(R.sp_seq)->field, "target_c[0]");
		assert_false(R.c.zone[0].heating);
		stroke_gen_step(&ref, t_s(), &s);
		assert_int_equal(R.out.arm[0].goal_raw, goal_of_rel(s.pos_deg));
	}
	for (int k = 0; k < 2; k++) {
		sp = rig_sp(AALR_SP_HOME);
		sp.centre_deg = k ? NAN : 30;
		assert_int_equal(rig_push(&sp), k ? -EINVAL : -ERANGE);
		assert_string_equal(rig_answer(sp.seq)->field, "centre_deg");
	}
	/* Nothing changed: the same stroke, and nothing sent beyond it. */
	for (int k = 0; k < 2000; k++) {
		rig_cycle();
		stroke_gen_step(&ref, t_s(), &s);
		assert_int_equal(R.out.arm[0].goal_raw, goal_of_rel(s.pos_deg));
	}
	assert_in_range(R.servo[0].min_sent, raw_of_deg(125), raw_of_deg(125) + 5);
	assert_in_range(R.servo[0].max_sent, raw_of_deg(235) - 5, raw_of_deg(235));
	assert_true(R.c.row.amplitude_deg == 110);
	assert_int_equal(R.c.sp_rejected, 13 + 5 + 2);
}

static void masks_beyond_the_configured_arms_and_zones_are_refused(void **state)
{
	struct {
		uint32_t kind, arm_mask, zone_mask, on;
		const char *field;
	} bad[] = {
		{AALR_SP_TORQUE, 0x2, 0, 1, "arm_mask"}, {AALR_SP_TORQUE, 0, 0, 1, "arm_mask"},
		{AALR_SP_TORQUE, 0x80000001u, 0, 0, "arm_mask"}, {AALR_SP_TORQUE, 1, 0, 2, "on"},
		{AALR_SP_HEAT, 0, 0x2, 1, "zone_mask"}, {AALR_SP_HEAT, 0, 0, 0, "zone_mask"},
		{AALR_SP_HEAT, 0, 1, 7, "on"},         {99, 1, 1, 1, "kind"},
		{0, 1, 1, 1, "kind"},                   {AALR_SP_MEDIUM, 0, 0, 0, "medium"},
	};

	(void)state;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		struct aalr_abi_setpoint sp = rig_sp(bad[k].kind);

		sp.arm_mask = bad[k].arm_mask;
		sp.zone_mask = bad[k].zone_mask;
		sp.on = bad[k].on;
		sp.medium = 3;
		sp.target_c[0] = sp.target_c[1] = 30;
		assert_int_equal(rig_push(&sp), -EINVAL);
		assert_string_equal(rig_answer(sp.seq)->field, bad[k].field);
	}
	assert_int_equal(R.servo[0].torque_on_requests, 0);
	assert_false(R.c.zone[0].heating);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_IDLE);
}

/* Heating at 40 degC; the heater's on-cycles seen. */
static void heat_to(double target_c)
{
	assert_int_equal(rig_heat(1, target_c, 1), 0);
	rig_cycles(600);
	assert_true(R.c.zone[0].heating);
	assert_true(R.c.zone[0].duty > 0);
}

static void a_silent_servo_latches_servo_comm_within_the_timeout_and_two_periods(void **state)
{
	const struct aalr_abi_event *e = NULL;
	int64_t silent_at, latched_at = 0;

	(void)state;
	row_from(2048, &p110);
	heat_to(40);
	R.servo[0].silent = true;
	silent_at = R.now; /* the last good reply came in this cycle */
	for (int k = 0; k < 100 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++) {
		rig_cycle();
		latched_at = R.now;
	}
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	assert_true(latched_at - silent_at > R.cfg.servo_timeout_ns);
	assert_true(latched_at - silent_at <= R.cfg.servo_timeout_ns + 2 * R.cfg.period_ns);
	/* The same cycle: heater off, torque off requested, no goal. */
	assert_false(R.out.heater_on[0]);
	assert_false(R.c.zone[0].heating);
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_OFF);
	assert_false(R.out.arm[0].send_goal);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_FAULT);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "ID 1: no good reply for 2", 25), 0);
	assert_non_null(strstr(ctrl_fault_reason(&R.c), "(last: timeout)"));
	uint32_t sent = R.servo[0].sent;

	rig_cycles(500);
	assert_int_equal(rig_count(AALR_EV_FAULT, 0, &e), 1);
	assert_int_equal(e->code, AALR_FAULT_SERVO_COMM);
	assert_int_equal(e->index, 0);
	assert_int_equal(R.servo[0].sent, sent);
	assert_int_equal(R.servo[0].torque_off_requests, 1);
}

/*
 * The loop itself stalled (a cycle woke 98 ms late, its reply good; the
 * next release, on time, 2 ms after that cycle's request, found no reply):
 * the servo was given 2 ms, not 100, so no SERVO_COMM. aalr-rt on sim.ini
 * latched "no good reply for 100 ms (last: ok)" there on a loaded machine,
 * timing the silence from the stalled cycle's deadline. A servo that then
 * stays silent on time latches within its timeout and two periods as ever.
 */
static void a_stall_of_the_loop_itself_is_not_charged_to_the_servo(void **state)
{
	const int64_t p = R.cfg.period_ns;
	int64_t silent_from, latched_at = 0;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(10);
	R.wake_latency_ns = (uint32_t)(98 * MS);
	rig_cycle(); /* its request went out at its wake, 98 ms after its deadline */
	R.wake_latency_ns = 20000;
	R.servo[0].silent = true;
	R.now += 49 * p - p; /* the releases it missed */
	R.overrun = true;
	rig_cycle();
	R.overrun = false;
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_int_equal(R.c.arm[0].last_result, -ETIMEDOUT);
	silent_from = R.now - 2 * MS; /* when the stalled cycle asked */
	for (int k = 0; k < 100 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++) {
		rig_cycle();
		latched_at = R.now;
	}
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	assert_true(latched_at - silent_from > R.cfg.servo_timeout_ns);
	assert_true(latched_at - silent_from <= R.cfg.servo_timeout_ns + 2 * p);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "ID 1: no good reply for 2", 25), 0);
}

/*
 * The same for the heater's lease: the loop itself stalled 1.5 s (longer
 * than the 1 s lease) while heating; in the first cycle after it the PID,
 * due, runs before the lease is judged, so no HEATER_LEASE. aalr-rt on
 * sim.ini latched "zone 1: the PID stopped renewing the heater's lease"
 * there on a loaded machine (test_ctl, once in six runs under stress-ng):
 * the lease was checked before the PID that renews it had its turn.
 */
static void a_stall_of_the_loop_itself_is_not_charged_to_the_heaters_lease(void **state)
{
	const int64_t p = R.cfg.period_ns;

	(void)state;
	row_from(2048, &p110);
	heat_to(40);
	R.now += 1500 * MS - p;
	R.overrun = true;
	rig_cycle();
	R.overrun = false;
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_int_equal(R.c.zone[0].fault, AALR_FAULT_NONE);
	rig_cycles(100);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_true(R.c.zone[0].heating);
}

/* A cycle whose slot carried another read (-ENODATA) has no reply of the
 * arm: its record says reply_ok 0, not the last cycle's 1 (a consumer
 * averaging fresh samples, such as the stiffness probe, would count the
 * last one twice). */
static void a_slot_without_news_is_not_a_reply_in_the_record(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(10);
	ctrl_status(&R.c, &st);
	assert_int_equal(st.arms[0].now.reply_ok, 1);
	assert_int_equal(R.out.telemetry.arms[0].reply_ok, 1);
	R.servo[0].nodata = true;
	rig_cycle();
	ctrl_status(&R.c, &st);
	assert_int_equal(st.arms[0].now.reply_ok, 0);
	assert_int_equal(R.out.telemetry.arms[0].reply_ok, 0);
	R.servo[0].nodata = false;
	rig_cycle();
	assert_int_equal(R.out.telemetry.arms[0].reply_ok, 1);
}

/* -ENODATA (the split slot read Hardware Error Status instead): no news,
 * so no miss and the last reply stands; but not a good reply either, so a
 * servo that gave nothing else for the timeout still latches SERVO_COMM. */
static void a_slot_without_news_is_no_miss_but_the_timeout_still_runs(void **state)
{
	struct aalr_abi_status st;
	uint32_t errors;
	int32_t pos;

	(void)state;
	row_from(2048, &p110);
	rig_cycles(10);
	errors = R.c.arm[0].comm_errors;
	pos = R.c.arm[0].position_raw;
	R.servo[0].nodata = true;
	R.servo[0].pos_raw = pos + 500; /* what a read would have said */
	rig_cycle();
	assert_int_equal(R.c.arm[0].comm_errors, errors);
	assert_int_equal(R.c.arm[0].position_raw, pos);
	ctrl_status(&R.c, &st);
	assert_int_equal(st.arms[0].now.present_mdeg, (int32_t)lround(pos * 360000.0 / 4096));
	R.servo[0].nodata = false;
	rig_cycle();
	assert_int_equal(R.c.arm[0].comm_errors, errors);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	R.servo[0].nodata = true;
	for (int k = 0; k < 100 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	assert_int_equal(R.c.arm[0].comm_errors, errors);
}

/* A tripped Bus Watchdog (the servo heard nothing for its timeout, and now
 * refuses every goal, which no Sync Write reply says): seen at the arm's
 * next slow read, latched as SERVO_COMM naming the servo, torque off
 * requested and the heater off in that cycle. A reset re-arms every
 * watchdog; one that does not take latches again at its next read. */
static void a_tripped_bus_watchdog_latches_servo_comm_at_the_next_slow_read(void **state)
{
	uint32_t every = R.cfg.hw_error_read_every, k;
	const struct aalr_abi_event *e = NULL;
	struct aalr_abi_setpoint sp;

	(void)state;
	R.cfg.n_arms = 2;
	R.cfg.arm[1] = R.cfg.arm[0];
	R.cfg.arm[1].servo_id = 2;
	assert_int_equal(rig_start(), 0);
	assert_int_equal(rig_torque(3, 1), 0);
	assert_int_equal(rig_heat(1, 40, 1), 0);
	rig_cycles(3 * every);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	R.servo[1].watchdog = -1;
	for (k = 0; k < 3 * every && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	/* one arm in turn every @every cycles: within two turns */
	assert_true(k <= 2 * every + 1);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	assert_string_equal(ctrl_fault_reason(&R.c),
			    "ID 2: Bus Watchdog tripped (reads -1): the servo takes no goal");
	assert_int_equal(rig_count(AALR_EV_FAULT, AALR_FAULT_SERVO_COMM, &e), 1);
	assert_int_equal(e->index, 1);
	assert_int_equal(R.out.arm[1].torque, CTRL_TORQUE_OFF);
	assert_false(R.out.arm[1].send_goal);
	assert_false(R.out.heater_on[0]);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_FAULT);
	assert_int_equal(R.servo[1].rearms, 0);
	R.servo[1].rearm_ignored = true;
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_true(R.out.rearm_watchdogs);
	assert_int_equal(R.servo[0].rearms, 1);
	assert_int_equal(R.servo[1].rearms, 1);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	rig_cycle();
	assert_false(R.out.rearm_watchdogs); /* once */
	for (k = 0; k < 3 * every && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	assert_string_equal(ctrl_fault_reason(&R.c),
			    "ID 2: Bus Watchdog tripped (reads -1): the servo takes no goal");
	/* re-armed this time: no fault at any read after it */
	R.servo[1].rearm_ignored = false;
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	rig_cycles(5 * every);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_int_equal(R.servo[1].watchdog, 5);
}

/* Every value outside the armed range trips it, not only -1: 0 (a servo
 * that rebooted and lost its RAM settings) and bytes no servo reports; the
 * range's ends do not. */
static void bus_watchdog_values_outside_1_to_127_latch_and_the_ends_do_not(void **state)
{
	static const struct {
		int8_t v;
		const char *why;
	} bad[] = {
		{0, "ID 1: Bus Watchdog not armed (reads 0): the servo takes no goal"},
		{-2, "ID 1: Bus Watchdog not armed (reads -2): the servo takes no goal"},
		{-128, "ID 1: Bus Watchdog not armed (reads -128): the servo takes no goal"},
	};
	static const int8_t good[] = {1, 127};

	(void)state;
	for (size_t k = 0; k < sizeof(good) / sizeof(good[0]); k++) {
		assert_int_equal(rig_start(), 0);
		assert_int_equal(rig_torque(1, 1), 0);
		R.servo[0].watchdog = good[k];
		rig_cycles(3 * R.cfg.hw_error_read_every);
		assert_true(R.c.arm[0].watchdog_seen);
		assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	}
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_int_equal(rig_start(), 0);
		assert_int_equal(rig_torque(1, 1), 0);
		R.servo[0].watchdog = bad[k].v;
		rig_cycles(3 * R.cfg.hw_error_read_every);
		assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
		assert_string_equal(ctrl_fault_reason(&R.c), bad[k].why);
	}
}

/* A value without its valid flag is no reading: a failed read, or a
 * watchdog the process did not arm (watchdog_ms = 0), trips nothing. */
static void a_bus_watchdog_value_without_its_valid_flag_trips_nothing(void **state)
{
	(void)state;
	assert_int_equal(rig_torque(1, 1), 0);
	R.servo[0].watchdog_read = false;
	R.servo[0].watchdog = -1;
	rig_cycles(5 * R.cfg.hw_error_read_every);
	assert_true(R.servo[0].hw_reads >= 4);
	assert_false(R.c.arm[0].watchdog_seen);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_true(R.c.arm[0].torque_on);
}

static void an_alert_asks_for_the_hardware_error_and_latches_its_decoded_bits(void **state)
{
	const struct aalr_abi_event *e = NULL;
	struct aalr_abi_setpoint sp;

	(void)state;
	R.cfg.hw_error_read_every = 0; /* only the Alert asks */
	assert_int_equal(rig_start(), 0);
	row_from(2048, &p110);
	rig_cycles(10);
	R.servo[0].alert = true;
	R.servo[0].hw_bits = 0x21;
	rig_cycle();
	assert_true(R.out.arm[0].read_hw_error);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	rig_cycle(); /* the read's byte comes in */
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_HW_ERROR);
	assert_string_equal(ctrl_fault_reason(&R.c),
			    "ID 1: hardware error bits 0x21 (input voltage, overload)");
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_OFF);
	rig_cycles(1000);
	assert_int_equal(R.servo[0].torque_on_requests, 1); /* the test's own */
	/* One read for the Alert's edge, not one a cycle while it stays. */
	assert_int_equal(R.servo[0].hw_reads, 1);
	assert_int_equal(rig_count(AALR_EV_FAULT, 0, &e), 1);
	/* Reset is refused while the servo reports it, torque on too. */
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	e = rig_answer(sp.seq);
	assert_int_equal(e->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(e->code, AALR_FAULT_SERVO_HW_ERROR);
	assert_int_equal(rig_torque(1, 1), -EBUSY);
	assert_int_equal(R.servo[0].torque_on_requests, 1);
	/* Rebooted: the Alert gone and the bits read 0. */
	R.servo[0].alert = false;
	R.servo[0].hw_bits = 0;
	R.servo[0].hw_read_asked = true;
	rig_cycle();
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(rig_count(AALR_EV_FAULT_CLEARED, AALR_FAULT_SERVO_HW_ERROR, NULL), 1);
	rig_cycles(100);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_IDLE);
	assert_int_equal(R.servo[0].torque_on_requests, 1); /* never by itself */
}

static void a_periodic_read_finds_hardware_error_bits_without_an_alert(void **state)
{
	(void)state;
	R.cfg.hw_error_read_every = 10;
	assert_int_equal(rig_start(), 0);

	assert_int_equal(rig_torque(1, 1), 0);
	R.servo[0].hw_bits = 0x04;
	rig_cycles(12);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_HW_ERROR);
	assert_string_equal(ctrl_fault_reason(&R.c), "ID 1: hardware error bits 0x04 (overheating)");
}

static void a_frozen_sensor_latches_stale_and_a_sensor_fault_latches_sensor(void **state)
{
	int k;

	(void)state;
	heat_to(40);
	R.sensor_frozen[0] = true;
	for (k = 0; k < 5000 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SENSOR_STALE);
	/* Stale after 3 s, seen at the next 100 ms PID period. */
	assert_true(k * 2 >= 3000 && k * 2 <= 3100 + 2);
	assert_false(R.out.heater_on[0]);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "zone 1: sensor stale", 20), 0);

	rig_config(&R.cfg);
	assert_int_equal(rig_start(), 0);
	heat_to(40);
	R.sensor_status[0] = TSENS_SENSOR_CRC;
	rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SENSOR);
	assert_false(R.out.heater_on[0]);
	assert_int_equal(R.c.zone[0].fault, AALR_FAULT_SENSOR);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "zone 1: sensor 1 latched a fault: ", 34), 0);
	/* Stale follows (no good sample any more): posted, the zone keeps its first. */
	R.sensor_frozen[0] = true;
	rig_cycles(2000);
	assert_int_equal(rig_count(AALR_EV_FAULT, AALR_FAULT_SENSOR, NULL), 1);
	assert_int_equal(rig_count(AALR_EV_FAULT, AALR_FAULT_SENSOR_STALE, NULL), 1);
	assert_int_equal(R.c.zone[0].fault, AALR_FAULT_SENSOR);
	assert_int_equal(R.out.telemetry.zones[0].fault, AALR_FAULT_SENSOR);
}

static void heat_is_refused_before_the_first_sample(void **state)
{
	(void)state;
	R.sensor_status[0] = TSENS_NO_SAMPLE;
	R.sensor_frozen[0] = true;
	R.sample_ns[0] = INT64_MIN / 2;
	rig_inputs();
	R.in.zone[0].sensor[0].age_ns = INT64_MAX;
	R.in.zone[0].sensor[0].temp_mC = TSENS_NO_TEMP_MC;
	ctrl_feedback(&R.c, &R.in);
	ctrl_step(&R.c, &R.out);
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_HEAT);

	sp.zone_mask = 1;
	sp.on = 1;
	sp.target_c[0] = 35;
	assert_int_equal(ctrl_setpoint(&R.c, &sp), -EBUSY);
	ctrl_step(&R.c, &R.out);
	rig_carry_out();
	assert_string_equal(rig_answer(sp.seq)->reason, "no sensor sample yet");
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
}

static void the_heater_checks_map_to_their_fault_codes(void **state)
{
	static const struct {
		double temp_c, supply_v;
		uint32_t code;
	} cases[] = {
		{61, 0, AALR_FAULT_MAX_TEMP},
		{-21, 0, AALR_FAULT_MIN_TEMP},
		{25, NAN, AALR_FAULT_INVALID},
		{25, INFINITY, AALR_FAULT_INVALID},
	};

	(void)state;
	for (size_t k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
		rig_config(&R.cfg);
		assert_int_equal(rig_start(), 0);
		heat_to(40);
		R.temp_c[0] = cases[k].temp_c;
		R.supply_v = cases[k].supply_v;
		rig_cycles(60);
		if (ctrl_fault(&R.c) != cases[k].code)
			fail_msg("case %zu: fault %u (%s)", k, ctrl_fault(&R.c), ctrl_fault_reason(&R.c));
		assert_false(R.out.heater_on[0]);
		assert_int_equal(R.c.zone[0].fault, cases[k].code);
	}
}

static void every_heater_check_has_its_fault_code_and_class(void **state)
{
	static const struct {
		enum tsafe_fault f;
		uint32_t code;
	} map[] = {
		{TSAFE_OK, AALR_FAULT_NONE},
		{TSAFE_MIN_TEMP, AALR_FAULT_MIN_TEMP},
		{TSAFE_MAX_TEMP, AALR_FAULT_MAX_TEMP},
		{TSAFE_STALE, AALR_FAULT_SENSOR_STALE},
		{TSAFE_HEATING_FAILED, AALR_FAULT_HEATING_FAILED},
		{TSAFE_RUNAWAY, AALR_FAULT_RUNAWAY},
		{TSAFE_DISAGREE, AALR_FAULT_DISAGREE},
		{TSAFE_LEASE, AALR_FAULT_HEATER_LEASE},
		{TSAFE_INVALID, AALR_FAULT_INVALID},
	};

	(void)state;
	for (size_t k = 0; k < sizeof(map) / sizeof(map[0]); k++) {
		assert_int_equal(ctrl__tsafe_code(map[k].f), map[k].code);
		if (k > 0 && map[k].code != AALR_FAULT_INVALID)
			assert_int_equal(ctrl_fault_class(map[k].code), CTRL_CLASS_THERMAL);
	}
	assert_int_equal(ctrl_fault_class(AALR_FAULT_SERVO_COMM), CTRL_CLASS_SERVO);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_SERVO_HW_ERROR), CTRL_CLASS_SERVO);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_PORT_LOST), CTRL_CLASS_SERVO);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_INVALID), CTRL_CLASS_SERVO);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_SENSOR), CTRL_CLASS_THERMAL);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_HEATER_IO), CTRL_CLASS_THERMAL);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_LEASE), CTRL_CLASS_LEASE);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_OVERRUN), CTRL_CLASS_OVERRUN);
	assert_int_equal(ctrl_fault_class(AALR_FAULT_COUNT + 7), CTRL_CLASS_SERVO);
}

static void two_sensors_apart_latch_disagree(void **state)
{
	int k;

	(void)state;
	R.cfg.zone[0].n_sensors = 2;
	assert_int_equal(rig_start(), 0);
	heat_to(40);
	R.temp2_offset_c[0] = 6; /* disagree_c 5 */
	for (k = 0; k < 3000 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_DISAGREE);
	assert_true(k * 2 >= 3000); /* disagree_ns 3 s */
	assert_false(R.out.heater_on[0]);
}

static void a_heater_write_failure_latches_heater_io(void **state)
{
	(void)state;
	heat_to(40);
	R.heater_io_error[0] = true;
	rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_HEATER_IO);
	assert_false(R.out.heater_on[0]);
	struct aalr_abi_setpoint sp = rig_sp(AALR_SP_FAULT_RESET);

	assert_int_equal(rig_push(&sp), -EBUSY);
	assert_int_equal(rig_answer(sp.seq)->code, AALR_FAULT_HEATER_IO);
	R.heater_io_error[0] = false;
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
}

static void a_detached_sensor_reading_ambient_at_full_duty_latches_heating_failed(void **state)
{
	int k;
	bool was_on = false;

	(void)state;
	R.temp_c[0] = 20; /* the medium's, whatever the heater does */
	assert_int_equal(rig_heat(1, 40, 1), 0);
	for (k = 0; k < 60 * 500 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++) {
		rig_cycle();
		was_on = was_on || R.out.heater_on[0];
	}
	assert_true(was_on);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_HEATING_FAILED);
	assert_false(R.out.heater_on[0]);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "zone 1: heating failed: ", 24), 0);
}

static void an_expired_lease_stops_at_the_stroke_end_then_holds(void **state)
{
	struct aalr_abi_setpoint sp;
	int64_t last_renewal = 0;
	int32_t held;
	int k;

	(void)state;
	R.cfg.lease_timeout_ns = 1 * S;
	assert_int_equal(rig_start(), 0);
	row_from(2048, &p110);
	heat_to(40);
	rig_cycles(123);
	R.renew_lease = false;
	last_renewal = (R.now / (100 * MS)) * 100 * MS;
	for (k = 0; k < 1000 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_LEASE);
	assert_true(R.now - last_renewal > 1 * S && R.now - last_renewal <= 1 * S + R.cfg.period_ns);
	assert_false(R.out.heater_on[0]);
	assert_int_equal(strncmp(ctrl_fault_reason(&R.c), "supervisor lease: not renewed for 100", 37), 0);
	/* On to the stroke end (goals still sent), then holding there. */
	for (k = 0; k < 500 && R.c.motion == CTRL_MOTION_GEN; k++) {
		rig_cycle();
		assert_true(R.out.arm[0].send_goal);
	}
	assert_int_equal(R.c.motion, CTRL_MOTION_HOLD);
	held = R.out.arm[0].goal_raw;
	assert_true(held == raw_of_deg(235) || held == raw_of_deg(125));
	rig_cycles(200);
	assert_int_equal(R.out.arm[0].goal_raw, held);
	/* Reset refused while it stays expired, accepted once renewed. */
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	assert_int_equal(rig_answer(sp.seq)->code, AALR_FAULT_LEASE);
	R.renew_lease = true;
	rig_cycles(100);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	assert_false(R.c.zone[0].heating); /* not by itself */
}

static void a_lease_never_renewed_expires_after_the_start_up_grace(void **state)
{
	int k;

	(void)state;
	R.cfg.lease_timeout_ns = 1 * S;
	R.cfg.lease_grace_ns = 2 * S;
	assert_int_equal(rig_start(), 0);
	R.renew_lease = false;
	for (k = 1; k < 2000 && ctrl_fault(&R.c) == AALR_FAULT_NONE; k++)
		rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_LEASE);
	assert_int_equal(R.now - RIG_T0, 2 * S + R.cfg.period_ns);
	struct aalr_abi_status st;

	ctrl_status(&R.c, &st);
	assert_int_equal(st.lease_age_ms, UINT32_MAX);
	assert_int_equal(st.lease_expired, 1);
}

static void reset_is_refused_while_the_servo_is_silent_and_accepted_after(void **state)
{
	struct aalr_abi_setpoint sp;
	const struct aalr_abi_event *e = NULL;

	(void)state;

	assert_int_equal(rig_torque(1, 1), 0);
	R.servo[0].silent = true;
	rig_cycles(20);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	e = rig_answer(sp.seq);
	assert_int_equal(e->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(e->code, AALR_FAULT_SERVO_COMM);
	assert_string_equal(e->reason, "a servo still does not answer");
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SERVO_COMM);
	R.servo[0].silent = false;
	rig_cycle();
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_string_equal(ctrl_fault_reason(&R.c), "");
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_IDLE);
	assert_int_equal(rig_torque(1, 1), 0);
	assert_int_equal(ctrl_state(&R.c), AALR_STATE_HOLD);
	/* A second time it latches and is posted again. */
	R.servo[0].silent = true;
	rig_cycles(20);
	assert_int_equal(rig_count(AALR_EV_FAULT, AALR_FAULT_SERVO_COMM, NULL), 2);
}

static void a_lost_port_latches_port_lost_until_it_is_back(void **state)
{
	struct aalr_abi_setpoint sp;

	(void)state;
	row_from(2048, &p110);
	heat_to(40);
	R.port_lost = true;
	rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_PORT_LOST);
	assert_string_equal(ctrl_fault_reason(&R.c), "the serial port is lost");
	assert_false(R.out.heater_on[0]);
	assert_false(R.out.arm[0].send_goal);
	assert_int_equal(R.out.arm[0].torque, CTRL_TORQUE_OFF);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	R.port_lost = false;
	rig_cycle();
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
}

static void reset_after_max_temp_waits_for_the_hysteresis(void **state)
{
	struct aalr_abi_setpoint sp;
	const struct aalr_abi_event *e;

	(void)state;
	heat_to(40);
	R.temp_c[0] = 61; /* max_c 60 */
	rig_cycles(60);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_MAX_TEMP);
	assert_string_equal(ctrl_fault_reason(&R.c), "zone 1: above max_c, 61.0 degC against 60.0 degC");
	R.temp_c[0] = 57; /* inside, but not below max_c - reset_hyst_c = 55 */
	rig_cycles(60);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	e = rig_answer(sp.seq);
	assert_int_equal(e->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(e->code, AALR_FAULT_MAX_TEMP);
	assert_int_equal(e->index, 0);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_MAX_TEMP);
	assert_int_equal(tsafe_fault(&R.c.zone[0].safe), TSAFE_MAX_TEMP); /* the copy was refused, not the zone */
	R.temp_c[0] = 50;
	rig_cycles(60);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(tsafe_fault(&R.c.zone[0].safe), TSAFE_OK);
	assert_int_equal(R.c.zone[0].fault, AALR_FAULT_NONE);
	assert_false(R.c.zone[0].heating);
	rig_cycles(600);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_int_equal(rig_heat(1, 40, 1), 0);
}

static void consecutive_overruns_latch_overrun(void **state)
{
	(void)state;

	assert_int_equal(rig_torque(1, 1), 0);
	for (int round = 0; round < 3; round++) {
		R.overrun = true;
		rig_cycles(4);
		R.overrun = false;
		rig_cycle();
	}
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
	assert_int_equal(R.c.overruns, 12);
	R.overrun = true;
	rig_cycles(5);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_OVERRUN);
	assert_string_equal(ctrl_fault_reason(&R.c), "5 consecutive periods overrun");
	assert_int_equal(R.out.telemetry.overruns, 17);
	/* HOLD: torque stays on, the goal too. */
	assert_true(R.out.arm[0].send_goal);
	assert_int_equal(R.out.arm[0].goal_raw, 2048);
}

static void the_strongest_action_of_several_faults_holds(void **state)
{
	(void)state;
	row_from(2048, &p110);
	rig_cycles(100);
	R.sensor_status[0] = TSENS_SENSOR_IO; /* thermal: hold */
	rig_cycle();
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SENSOR);
	assert_int_equal(R.c.motion, CTRL_MOTION_BRAKE);
	assert_true(R.out.arm[0].send_goal);
	R.servo[0].silent = true; /* servo: torque off */
	rig_cycles(20);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_SENSOR); /* the first stays the fault */
	assert_int_equal(rig_count(AALR_EV_FAULT, AALR_FAULT_SERVO_COMM, NULL), 1);
	assert_false(R.out.arm[0].send_goal);
	assert_int_equal(R.servo[0].torque_off_requests, 1);
}

static void telemetry_and_status_carry_the_cycle(void **state)
{
	struct aalr_abi_status st;
	const struct aalr_abi_telemetry *t = &R.out.telemetry;

	(void)state;
	R.temp_c[0] = 27.5;
	row_from(raw_of_deg(180), &p110);
	heat_to(40);
	rig_cycles(123);
	assert_false(R.tel_gap);
	assert_int_equal(t->seq, R.c.cycles);
	assert_int_equal(t->t_mono_ns, R.now);
	assert_int_equal(t->state, AALR_STATE_ROWING);
	assert_int_equal(t->wake_latency_ns, 20000);
	assert_int_equal(t->step_ns, 5000);
	assert_int_equal(t->arms[0].goal_mdeg, (int32_t)lround(R.out.arm[0].goal_raw * 360000.0 / 4096));
	assert_int_equal(t->arms[0].present_mdeg, (int32_t)lround(R.in.arm[0].position_raw * 360000.0 / 4096));
	assert_int_equal(t->arms[0].current_ma, 269);
	assert_int_equal(t->arms[0].velocity_mdeg_s, 13740);
	assert_int_equal(t->arms[0].torque_on, 1);
	assert_int_equal(t->arms[0].reply_ok, 1);
	assert_int_equal(t->zones[0].temp_mc, 27500);
	assert_int_equal(t->zones[0].target_mc, 40000);
	assert_int_equal(t->zones[0].duty_permille, (uint16_t)lround(R.c.zone[0].duty * 1000));
	assert_int_equal(t->zones[0].heater_on, R.out.heater_on[0]);
	assert_int_equal(t->zones[0].sample_age_ms, 0);
	assert_true(t->phase_urad >= 0 && t->phase_urad <= 6283186);
	ctrl_status(&R.c, &st);
	assert_int_equal(st.abi_version, AALR_ABI_VERSION);
	assert_int_equal(st.state, AALR_STATE_ROWING);
	assert_int_equal(st.cycles, R.c.cycles);
	assert_int_equal(st.started_mono_ns, RIG_T0);
	assert_int_equal(st.n_arms, 1);
	assert_int_equal(st.n_zones, 1);
	assert_int_equal(st.arms[0].servo_id, 1);
	assert_true(st.amplitude_deg == 110 && st.freq_hz == 1);
	assert_int_equal(st.wake_p99_ns, 21000); /* the 20 us bin's upper edge */
	assert_int_equal(st.wake_max_ns, 20000);
	assert_int_equal(st.step_max_ns, 5000);
	assert_int_equal(st.setpoints_applied, 3);
	assert_int_equal(st.last_setpoint_seq, R.sp_seq);
	assert_int_equal(st.zones[0].now.target_mc, 40000);
	assert_in_range(st.lease_age_ms, 0, 100); /* the rig renews every 100 ms */
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	assert_string_equal(st.fault_reason, "");
}

static void event_seq_numbers_are_contiguous_and_overflow_is_counted(void **state)
{
	struct aalr_abi_setpoint sp;

	(void)state;
	rig_feedback();
	for (int k = 0; k < (int)CTRL_MAX_EVENTS + 5; k++) {
		sp = rig_sp(AALR_SP_MEDIUM);
		sp.medium = AALR_MEDIUM_WATER;
		assert_int_equal(ctrl_setpoint(&R.c, &sp), 0);
	}
	ctrl_step(&R.c, &R.out);
	assert_int_equal(R.out.n_events, CTRL_MAX_EVENTS);
	assert_int_equal(R.out.events_dropped, 5);
	for (uint32_t k = 0; k < R.out.n_events; k++)
		assert_int_equal(R.out.events[k].seq, k + 1);
	rig_carry_out();
	sp = rig_sp(AALR_SP_STOP);
	assert_int_equal(rig_push(&sp), 0);
	assert_int_equal(R.out.events[0].seq, CTRL_MAX_EVENTS + 5 + 1);
}

static void bad_configurations_are_refused_naming_the_field(void **state)
{
	struct ctrl_config cfg;
	char err[200];
	(void)state;

#define BAD(stmt, want)                                                                      \
	do {                                                                                 \
		ctrl_config_default(&cfg);                                                   \
		stmt;                                                                        \
		err[0] = '\0';                                                               \
		assert_int_equal(ctrl_config_check(&cfg, err, sizeof(err)), -EINVAL);        \
		if (strncmp(err, want, strlen(want)) != 0)                                   \
			fail_msg("%s: got '%s'", #stmt, err);                                \
	} while (0)

	ctrl_config_default(&cfg);
	assert_int_equal(ctrl_config_check(&cfg, err, sizeof(err)), 0);
	BAD(cfg.n_arms = 0, "n_arms");
	BAD(cfg.n_arms = 5, "n_arms");
	BAD(cfg.n_zones = 5, "n_zones");
	BAD(cfg.period_ns = 0, "period_ns");
	BAD(cfg.arm[0].direction = 0, "arm[0].direction");
	BAD(cfg.arm[0].min_deg = NAN, "arm[0].min_deg");
	BAD(cfg.arm[0].max_deg = INFINITY, "arm[0].min_deg/max_deg");
	BAD(cfg.arm[0].zero_offset_deg = NAN, "arm[0].zero_offset_deg");
	BAD(cfg.arm[0].servo_id = 253, "arm[0].servo_id");
	BAD((cfg.n_arms = 2, cfg.arm[1] = cfg.arm[0]), "arm[1].servo_id");
	BAD(cfg.arm[0].zone = 1, "arm[0].zone");
	BAD((cfg.arm[0].min_deg = 10, cfg.arm[0].max_deg = 20), "arm[0].min_deg/max_deg: no overlap");
	BAD(cfg.env.pos_max_deg = NAN, "envelope");
	BAD(cfg.zone[0].pid.kp = NAN, "zone[0].pid");
	BAD(cfg.zone[0].safe.max_c = INFINITY, "zone[0].safe");
	BAD(cfg.zone[0].pid_rate_hz = NAN, "zone[0].pid_rate_hz");
	BAD(cfg.zone[0].pid_rate_hz = 1000, "zone[0].pid_rate_hz");
	BAD(cfg.zone[0].target_max_c = 55, "zone[0].target_max_c");
	BAD(cfg.zone[0].target_max_c = NAN, "zone[0].target_max_c");
	BAD(cfg.zone[0].n_sensors = 3, "zone[0].n_sensors");
	BAD(cfg.homing_dps = INFINITY, "homing_dps");
	BAD(cfg.homing_dps = 1000, "homing_dps");
	BAD(cfg.hold_decel_dps2 = NAN, "hold_decel_dps2");
	BAD(cfg.servo_timeout_ns = 0, "servo_timeout_ns");
	BAD(cfg.lease_timeout_ns = -1, "lease_timeout_ns");
	BAD(cfg.lease_grace_ns = -1, "lease_grace_ns");
	BAD(cfg.ambient_c = NAN, "ambient_c");
	BAD(cfg.safe_action[CTRL_CLASS_SERVO] = CTRL_SAFE_STOP_THEN_HOLD, "safe_action[servo]");
	BAD(cfg.safe_action[CTRL_CLASS_LEASE] = (enum ctrl_safe_action)7, "safe_action[2]");
	struct ctrl c;

	ctrl_config_default(&cfg);
	cfg.n_arms = 0;
	assert_int_equal(ctrl_init(&c, &cfg, 0, err, sizeof(err)), -EINVAL);
#undef BAD
}

static void the_formatter_is_bounded_and_writes_numbers(void **state)
{
	char buf[8];
	struct ctrl__fmt f;

	(void)state;
	ctrl__fmt_init(&f, buf, sizeof(buf));
	ctrl__fmt_s(&f, "ID ");
	ctrl__fmt_u(&f, 1234567);
	assert_string_equal(buf, "ID 1234");
	char big[64];

	ctrl__fmt_init(&f, big, sizeof(big));
	ctrl__fmt_d1(&f, -12.34);
	ctrl__fmt_s(&f, " ");
	ctrl__fmt_d1(&f, NAN);
	ctrl__fmt_s(&f, " ");
	ctrl__fmt_d1(&f, -INFINITY);
	ctrl__fmt_s(&f, " ");
	ctrl__fmt_x2(&f, 0xa5);
	ctrl__fmt_s(&f, " ");
	ctrl__fmt_u(&f, 0);
	ctrl__fmt_s(&f, " ");
	ctrl__fmt_hw_bits(&f, 0);
	ctrl__fmt_s(&f, "/");
	ctrl__fmt_hw_bits(&f, 0x42);
	assert_string_equal(big, "-12.3 nan -inf 0xa5 0 none/unknown bits");
}

/* The per-cycle calls, over rowing, heating, setpoints refused and taken,
 * faults and a reset, allocate nothing. */
static void the_per_cycle_calls_allocate_nothing(void **state)
{
	struct aalr_abi_status st;
	struct aalr_abi_setpoint sp;

	(void)state;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	row_from(2048, &p110);
	heat_to(40);
	sp = rig_row_sp(NAN, 1);
	assert_int_equal(rig_push(&sp), -EINVAL);
	sp = rig_row_sp(80, 1.2);
	assert_int_equal(rig_push(&sp), 0);
	rig_cycles(1000);
	ctrl_status(&R.c, &st);
	R.servo[0].alert = true;
	R.servo[0].hw_bits = 0x20;
	rig_cycles(5);
	R.servo[0].silent = true;
	rig_cycles(20);
	R.temp_c[0] = 70;
	rig_cycles(60);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), -EBUSY);
	R.servo[0].silent = false;
	R.servo[0].alert = false;
	R.servo[0].hw_bits = 0;
	R.servo[0].hw_read_asked = true;
	R.temp_c[0] = 25;
	rig_cycles(2);
	sp = rig_sp(AALR_SP_FAULT_RESET);
	assert_int_equal(rig_push(&sp), 0);
	ctrl_status(&R.c, &st);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(ctrl_fault(&R.c), AALR_FAULT_NONE);
}

#define T(f) cmocka_unit_test_setup(f, setup)

int main(void)
{
	const struct CMUnitTest tests[] = {
		T(torque_on_holds_the_present_position_without_a_jump),
		T(torque_on_outside_the_limits_is_not_sent),
		T(torque_on_for_four_arms_goes_out_in_one_cycle_each_at_its_present),
		T(torque_on_without_a_good_reply_or_read_back_stays_off),
		T(a_110_deg_1_hz_stroke_follows_the_generator_within_the_limits),
		T(a_stroke_beyond_the_arms_limits_is_refused),
		T(a_parameter_change_takes_effect_at_the_next_stroke_boundary),
		T(stop_ends_at_a_stroke_end_then_holds),
		T(hold_brakes_and_a_braking_overshoot_is_clamped_to_the_limits),
		T(home_moves_each_arm_to_the_centre_at_the_homing_speed),
		T(four_arms_row_together_each_as_it_is_mounted),
		T(non_finite_and_out_of_envelope_setpoints_are_refused_and_change_nothing),
		T(masks_beyond_the_configured_arms_and_zones_are_refused),
		T(a_silent_servo_latches_servo_comm_within_the_timeout_and_two_periods),
		T(a_slot_without_news_is_no_miss_but_the_timeout_still_runs),
		T(a_stall_of_the_loop_itself_is_not_charged_to_the_servo),
		T(a_stall_of_the_loop_itself_is_not_charged_to_the_heaters_lease),
		T(a_slot_without_news_is_not_a_reply_in_the_record),
		T(a_tripped_bus_watchdog_latches_servo_comm_at_the_next_slow_read),
		T(bus_watchdog_values_outside_1_to_127_latch_and_the_ends_do_not),
		T(a_bus_watchdog_value_without_its_valid_flag_trips_nothing),
		T(an_alert_asks_for_the_hardware_error_and_latches_its_decoded_bits),
		T(a_periodic_read_finds_hardware_error_bits_without_an_alert),
		T(a_frozen_sensor_latches_stale_and_a_sensor_fault_latches_sensor),
		T(heat_is_refused_before_the_first_sample),
		T(the_heater_checks_map_to_their_fault_codes),
		T(every_heater_check_has_its_fault_code_and_class),
		T(two_sensors_apart_latch_disagree),
		T(a_heater_write_failure_latches_heater_io),
		T(a_detached_sensor_reading_ambient_at_full_duty_latches_heating_failed),
		T(an_expired_lease_stops_at_the_stroke_end_then_holds),
		T(a_lease_never_renewed_expires_after_the_start_up_grace),
		T(reset_is_refused_while_the_servo_is_silent_and_accepted_after),
		T(a_lost_port_latches_port_lost_until_it_is_back),
		T(reset_after_max_temp_waits_for_the_hysteresis),
		T(consecutive_overruns_latch_overrun),
		T(the_strongest_action_of_several_faults_holds),
		T(telemetry_and_status_carry_the_cycle),
		T(event_seq_numbers_are_contiguous_and_overflow_is_counted),
		T(bad_configurations_are_refused_naming_the_field),
		T(the_formatter_is_bounded_and_writes_numbers),
		T(the_per_cycle_calls_allocate_nothing),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

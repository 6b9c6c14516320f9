/* SPDX-License-Identifier: MIT */
/*
 * supervisor/probe on synthetic status sequences: a fake RT side answers
 * the probe's HOMEs as aalr-rt does (setpoints_applied, HOMING, then HOLD
 * at the centre) over servos clamped in the stiffness fixture, whose
 * Present Current is what the emulator reports (|tau|/k_t + I0 with tau's
 * sign, in 2.69 mA units, then the controller's mA). Exact setpoints, exact
 * K_J, the timeout, faults and refusals mid-probe, missing replies, the
 * configuration's NaN and Inf, and the no-allocation proof.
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
#include "sup_probe.h"

#define MS 1000000LL
#define S 1000000000LL
#define DEG (M_PI / 180.0)
#define KT 1.408
#define SOLID 0.0537  /* models.md's K_J table, N m/rad */
#define LIQUID 0.0056

/* ---- the fake RT side ---- */

struct fake {
	struct aalr_abi_status st;
	int64_t now_ns;
	double k[AALR_ABI_MAX_ARMS];      /* the clamped joint's K_J */
	int dir[AALR_ABI_MAX_ARMS];
	double shaft_deg[AALR_ABI_MAX_ARMS];
	double goal_deg[AALR_ABI_MAX_ARMS];
	bool stuck[AALR_ABI_MAX_ARMS];    /* does not move */
	bool no_reply[AALR_ABI_MAX_ARMS];
	bool flip[AALR_ABI_MAX_ARMS];     /* under 0.5 mN m the current's sign flips every
					   * other cycle (aalr-sim's liquid joint at 1 deg) */
	bool stall;                       /* HOMING never ends */
	int pop_delay;                    /* ticks before RT pops a HOME; another setpoint
					   * (a late torque-on) is applied at once meanwhile */
	int pop_in;
	double queued_deg;
	bool reject;                      /* every setpoint refused */
	int homing_ticks;
	double home_to_deg;
	uint32_t n_sp;
	struct aalr_abi_setpoint sp[8];
};

/* What the controller reports for a shaft at @deg with the clamp at 180. */
static void reading(double k, double deg, int32_t *mdeg, int32_t *ma)
{
	long pos_raw = lround(deg * 4096 / 360);
	double tau = k * (pos_raw * 360.0 / 4096 - 180) * DEG;
	double amps = tau != 0 ? copysign(fabs(tau) / KT + 0.1, tau) : 0;

	*mdeg = (int32_t)lround(pos_raw * (360000.0 / 4096.0));
	*ma = (int32_t)lround(lround(amps / 0.00269) * 2.69);
}

static void fake_publish(struct fake *f)
{
	f->st.now_mono_ns = f->now_ns;
	for (uint32_t i = 0; i < f->st.n_arms; i++) {
		struct aalr_abi_arm_sample *a = &f->st.arms[i].now;

		reading(f->k[i], f->shaft_deg[i], &a->present_mdeg, &a->current_ma);
		if (f->flip[i] && f->st.cycles % 2 &&
		    fabs(f->k[i] * (f->shaft_deg[i] - 180) * DEG) < 0.0005)
			a->current_ma = -a->current_ma;
		a->goal_mdeg = (int32_t)lround(lround(f->goal_deg[i] * 4096 / 360) * (360000.0 / 4096.0));
		a->reply_ok = !f->no_reply[i];
	}
}

static void fake_init(struct fake *f, uint32_t n_arms, double k)
{
	memset(f, 0, sizeof(*f));
	f->now_ns = 10 * S;
	f->st.abi_version = AALR_ABI_VERSION;
	f->st.state = AALR_STATE_HOLD;
	f->st.n_arms = n_arms;
	f->st.cycles = 5000;
	f->st.period_ns = 2000000;
	f->st.setpoints_applied = 7;
	for (uint32_t i = 0; i < n_arms; i++) {
		f->k[i] = k;
		f->dir[i] = i % 2 ? -1 : 1;
		f->shaft_deg[i] = f->goal_deg[i] = 180;
		f->st.arms[i].now.torque_on = 1;
		f->st.arms[i].servo_id = i + 1;
	}
	fake_publish(f);
}

static void fake_push(struct fake *f, const struct aalr_abi_setpoint *sp)
{
	assert_true(f->n_sp < 8);
	f->sp[f->n_sp++] = *sp;
	if (f->reject) {
		f->st.setpoints_rejected++;
		return;
	}
	if (f->pop_delay) {
		f->st.setpoints_applied++;
		f->pop_in = f->pop_delay;
		f->queued_deg = sp->centre_deg;
		return;
	}
	f->st.setpoints_applied++;
	f->st.state = AALR_STATE_HOMING;
	f->homing_ticks = 100; /* 0.2 s */
	f->home_to_deg = sp->centre_deg;
}

/* One RT cycle. */
static void fake_tick(struct fake *f)
{
	f->now_ns += 2 * MS;
	f->st.cycles++;
	if (f->pop_in && --f->pop_in == 0) {
		f->st.setpoints_applied++;
		f->st.state = AALR_STATE_HOMING;
		f->homing_ticks = 100;
		f->home_to_deg = f->queued_deg;
	}
	if (f->st.state == AALR_STATE_HOMING && !f->stall && --f->homing_ticks == 0) {
		f->st.state = AALR_STATE_HOLD;
		for (uint32_t i = 0; i < f->st.n_arms; i++) {
			f->goal_deg[i] = 180 + f->dir[i] * f->home_to_deg;
			if (!f->stuck[i])
				f->shaft_deg[i] = f->goal_deg[i];
		}
	}
	fake_publish(f);
}

/* Step the probe against @f until it ends or @max_ticks pass; its last
 * return. @hook runs before each tick (a fault injected mid-probe). */
static int run(struct sup_probe *p, struct fake *f, long max_ticks,
	       void (*hook)(struct fake *f, long tick))
{
	int rc = SUP_PROBE_WAIT;

	for (long t = 0; t < max_ticks; t++) {
		struct aalr_abi_setpoint sp;

		memset(&sp, 0xA5, sizeof(sp));
		rc = sup_probe_step(p, &f->st, f->now_ns, &sp);
		if (rc == SUP_PROBE_PUSH)
			fake_push(f, &sp);
		else if (rc != SUP_PROBE_WAIT)
			return rc;
		if (hook)
			hook(f, t);
		fake_tick(f);
	}
	return rc;
}

static void begin(struct sup_probe *p, struct fake *f, const struct sup_probe_config *c)
{
	assert_int_equal(sup_probe_begin(p, c, &f->st, f->now_ns), 0);
}

/* The formula on what the controller reports at the two deflections. */
static double expected_k(const struct fake *f, uint32_t i, double d1_deg, double d2_deg)
{
	int32_t mdeg[2], ma[2];
	double d_mdeg, d_ma;

	reading(f->k[i], 180 + f->dir[i] * d1_deg, &mdeg[0], &ma[0]);
	reading(f->k[i], 180 + f->dir[i] * d2_deg, &mdeg[1], &ma[1]);
	d_mdeg = fabs((double)mdeg[1] - mdeg[0]);
	d_ma = fabs((double)ma[1]) - fabs((double)ma[0]);
	return KT * (d_ma / 1000) / (d_mdeg / 1000 * DEG);
}

/* ---- tests ---- */

static void the_default_config_passes_and_nan_inf_and_out_of_range_are_refused(void **state)
{
	struct bad {
		size_t off;
		double v;
		const char *field;
	} bad[] = {
		{offsetof(struct sup_probe_config, deflection_deg), NAN, "deflection_deg"},
		{offsetof(struct sup_probe_config, deflection_deg), INFINITY, "deflection_deg"},
		{offsetof(struct sup_probe_config, deflection_deg), -INFINITY, "deflection_deg"},
		{offsetof(struct sup_probe_config, deflection_deg), 0, "deflection_deg"},
		{offsetof(struct sup_probe_config, deflection_deg), 0.5, "deflection_deg"},
		{offsetof(struct sup_probe_config, deflection_deg), 15.01, "deflection_deg"},
		{offsetof(struct sup_probe_config, settle_s), NAN, "settle_s"},
		{offsetof(struct sup_probe_config, settle_s), INFINITY, "settle_s"},
		{offsetof(struct sup_probe_config, settle_s), -0.1, "settle_s"},
		{offsetof(struct sup_probe_config, measure_s), NAN, "measure_s"},
		{offsetof(struct sup_probe_config, measure_s), INFINITY, "measure_s"},
		{offsetof(struct sup_probe_config, measure_s), 0, "measure_s"},
		{offsetof(struct sup_probe_config, timeout_s), NAN, "timeout_s"},
		{offsetof(struct sup_probe_config, timeout_s), INFINITY, "timeout_s"},
		{offsetof(struct sup_probe_config, timeout_s), 2.0, "timeout_s"}, /* = 2 x (0.5 + 0.5) */
		{offsetof(struct sup_probe_config, timeout_s), 600.5, "timeout_s"},
		{offsetof(struct sup_probe_config, rigid_nm_rad), NAN, "rigid_nm_rad"},
		{offsetof(struct sup_probe_config, rigid_nm_rad), INFINITY, "rigid_nm_rad"},
		{offsetof(struct sup_probe_config, rigid_nm_rad), 0, "rigid_nm_rad"},
		{offsetof(struct sup_probe_config, kt_nm_a), NAN, "kt_nm_a"},
		{offsetof(struct sup_probe_config, kt_nm_a), -INFINITY, "kt_nm_a"},
		{offsetof(struct sup_probe_config, kt_nm_a), -1.408, "kt_nm_a"},
		{offsetof(struct sup_probe_config, held_deg), NAN, "held_deg"},
		{offsetof(struct sup_probe_config, held_deg), INFINITY, "held_deg"},
		{offsetof(struct sup_probe_config, held_deg), 81, "held_deg"}, /* 81 + 10 > 90 */
		{offsetof(struct sup_probe_config, preload_deg), NAN, "preload_deg"},
		{offsetof(struct sup_probe_config, preload_deg), INFINITY, "preload_deg"},
		{offsetof(struct sup_probe_config, preload_deg), 0.05, "preload_deg"},
		{offsetof(struct sup_probe_config, preload_deg), 5.01, "preload_deg"}, /* > 10 / 2 */
	};
	struct sup_probe_config c;
	struct sup_probe p;
	struct fake f;
	char err[160];

	(void)state;
	sup_probe_config_default(&c);
	assert_true(c.deflection_deg == 10 && c.settle_s == 0.5 && c.measure_s == 0.5 &&
		    c.timeout_s == 30 && c.rigid_nm_rad == 0.03 && c.kt_nm_a == 1.408 &&
		    c.held_deg == 0 && c.preload_deg == 1);
	assert_int_equal(sup_probe_config_check(&c, err, sizeof(err)), 0);
	c.deflection_deg = -15; /* the other side */
	c.held_deg = 75;
	assert_int_equal(sup_probe_config_check(&c, err, sizeof(err)), 0);
	fake_init(&f, 4, SOLID);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		sup_probe_config_default(&c);
		memcpy((char *)&c + bad[i].off, &bad[i].v, sizeof(double));
		err[0] = '\0';
		assert_int_equal(sup_probe_config_check(&c, err, sizeof(err)), -EINVAL);
		if (strncmp(err, "probe: ", 7) != 0 || !strstr(err, bad[i].field))
			fail_msg("case %zu: '%s'", i, err);
		memset(&p, 0x5A, sizeof(p));
		assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), -EINVAL);
	}
	assert_int_equal(sup_probe_config_check(NULL, err, sizeof(err)), -EINVAL);
}

static void begin_refuses_arms_that_do_not_hold(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct fake f;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.st.state = AALR_STATE_HOMING;
	assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), -EAGAIN);
	fake_init(&f, 4, SOLID);
	f.st.arms[2].now.torque_on = 0;
	assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), -EAGAIN);
	fake_init(&f, 4, SOLID);
	f.st.fault = AALR_FAULT_LEASE;
	assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), -EAGAIN);
	fake_init(&f, 4, SOLID);
	f.st.n_arms = 0;
	assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), -EAGAIN);
	fake_init(&f, 4, SOLID);
	assert_int_equal(sup_probe_begin(&p, &c, NULL, f.now_ns), -EINVAL);
	assert_int_equal(sup_probe_begin(&p, NULL, &f.st, f.now_ns), -EINVAL);
	assert_int_equal(sup_probe_begin(&p, &c, &f.st, f.now_ns), 0);
}

/* HOME to held + p, held + d, then held: fully filled, nothing else set. */
static void the_probe_pushes_home_to_one_and_two_deflections_then_back(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct fake f;
	const double want[3] = {3, -5, 5}; /* held 5, deflection -10, preload 2 */

	(void)state;
	sup_probe_config_default(&c);
	c.held_deg = 5;
	c.deflection_deg = -10;
	c.preload_deg = 2;
	fake_init(&f, 2, SOLID);
	for (uint32_t i = 0; i < 2; i++)
		f.shaft_deg[i] = f.goal_deg[i] = 180 + f.dir[i] * 5;
	fake_publish(&f);
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(f.n_sp, 3);
	for (int k = 0; k < 3; k++) {
		struct aalr_abi_setpoint sp;

		memset(&sp, 0, sizeof(sp));
		sp.kind = AALR_SP_HOME;
		sp.centre_deg = want[k];
		assert_memory_equal(&f.sp[k], &sp, sizeof(sp));
	}
	for (uint32_t i = 0; i < 2; i++) /* back at the held angle */
		assert_float_equal(f.shaft_deg[i], 180 + f.dir[i] * 5, 1e-9);
	/* DONE stays DONE and pushes nothing */
	assert_int_equal(run(&p, &f, 10, NULL), SUP_PROBE_DONE);
	assert_int_equal(f.n_sp, 3);
	assert_string_equal(sup_probe_failure(&p), "");
}

/* Solid joints on arms of both mounting directions: K_J from the readings
 * exactly, near the model's 0.0537, every arm rigid. */
static void solid_joints_read_rigid_with_k_j_exact(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = false;
	char why[160], want[160];

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	begin(&p, &f, &c);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, sizeof(why)), -EAGAIN);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, sizeof(why)), 0);
	assert_true(rigid);
	assert_int_equal(res.n_arms, 4);
	for (uint32_t i = 0; i < 4; i++) {
		assert_true(res.k_nm_rad[i] == expected_k(&f, i, 1, 10));
		assert_float_equal(res.k_nm_rad[i], SOLID, 0.0241); /* one current unit */
	}
	snprintf(want, sizeof(want), "every arm rigid: K_J %.3g %.3g %.3g %.3g N*m/rad >= 0.03",
		 res.k_nm_rad[0], res.k_nm_rad[1], res.k_nm_rad[2], res.k_nm_rad[3]);
	assert_string_equal(why, want);
}

/* One liquid arm among solid ones: not rigid, named (from 1). */
static void a_liquid_arm_is_not_rigid_and_named(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = true;
	char why[160], want[160];

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.k[1] = LIQUID;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, sizeof(why)), 0);
	assert_false(rigid);
	assert_true(res.k_nm_rad[1] == expected_k(&f, 1, 1, 10));
	assert_true(res.k_nm_rad[1] < 0.03);
	snprintf(want, sizeof(want), "arm 2: K_J %.3g N*m/rad < 0.03: not rigid", res.k_nm_rad[1]);
	assert_string_equal(why, want);
	/* a smaller buffer gets a terminated prefix */
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, 8), 0);
	assert_string_equal(why, "arm 2: ");
}

/* K_J by hand: the arm reads 100 mA at 190.000 deg (the preload), then
 * 110 mA at 200.000 deg: 1.408 N m/A x 0.010 A / 0.1745 rad. */
static void k_j_is_the_current_change_over_the_angle_change(void **state)
{
	static const int32_t mdeg[4] = {180000, 190000, 200000, 180000};
	static const int32_t ma[4] = {0, 100, 110, 0};
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = false;
	int rc = SUP_PROBE_WAIT;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 1, 0);
	begin(&p, &f, &c);
	for (long t = 0; t < 100000 && rc != SUP_PROBE_DONE; t++) {
		struct aalr_abi_setpoint sp;

		rc = sup_probe_step(&p, &f.st, f.now_ns, &sp);
		assert_true(rc >= 0);
		if (rc == SUP_PROBE_PUSH)
			fake_push(&f, &sp);
		fake_tick(&f);
		f.st.arms[0].now.present_mdeg = mdeg[f.n_sp];
		f.st.arms[0].now.current_ma = ma[f.n_sp];
	}
	assert_int_equal(rc, SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, NULL, 0), 0);
	assert_true(res.k_nm_rad[0] == 1.408 * (10.0 / 1000) / (10000.0 / 1000 * (M_PI / 180)));
	assert_float_equal(res.k_nm_rad[0], 0.080672, 1e-6);
	assert_true(rigid);
}

/*
 * A liquid joint at the preload carries so little torque that the servo's
 * current changes sign from one cycle to the next (the no-load 0.1 A with
 * it). Averaged with their signs the preload read about 0 mA and K_J came
 * out 0.19 N m/rad against aalr-sim (liquid called rigid); magnitudes give
 * the spring.
 */
static void a_current_flipping_sign_at_the_preload_still_reads_the_spring(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = true;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, LIQUID);
	for (int i = 0; i < 4; i++)
		f.flip[i] = true;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, NULL, 0), 0);
	assert_false(rigid);
	for (uint32_t i = 0; i < 4; i++) {
		assert_true(res.k_nm_rad[i] == expected_k(&f, i, 1, 10));
		assert_true(res.k_nm_rad[i] < 0.03);
	}
}

/*
 * Another setpoint counted applied just after the probe's push (a late
 * torque-on), the HOME popped 0.1 s later: the probe waits for its own
 * step in the arms' goals, not for the counter alone. Taken by the
 * counter, it measured the preload at the held angle and the deflection
 * at the preload.
 */
static void a_setpoint_applied_before_the_probes_home_is_not_taken_for_it(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = false;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.pop_delay = 50;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(f.n_sp, 3);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, NULL, 0), 0);
	assert_true(rigid);
	for (uint32_t i = 0; i < 4; i++)
		assert_true(res.k_nm_rad[i] == expected_k(&f, i, 1, 10));
	for (uint32_t i = 0; i < 4; i++) /* DONE once back at the held angle */
		assert_float_equal(f.shaft_deg[i], 180, 1e-9);
}

/* No reply at a deflection (the current unknown, as a NaN would be): K_J
 * NaN, not rigid, said so. */
static void an_arm_without_replies_reads_nan_and_not_rigid(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = true;
	char why[160];

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.no_reply[2] = true;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, sizeof(why)), 0);
	assert_false(rigid);
	assert_true(isnan(res.k_nm_rad[2]));
	assert_false(isnan(res.k_nm_rad[1]));
	assert_string_equal(why, "arm 3: no current reading at a deflection: not rigid");
}

/* A servo that does not follow (held at a limit, or by something solid
 * beside the joint) would read infinitely stiff: NaN, not rigid. */
static void an_arm_that_does_not_follow_the_step_is_not_rigid(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = true;
	char why[160];

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.stuck[3] = true;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), SUP_PROBE_DONE);
	assert_int_equal(sup_probe_result(&p, &res, &rigid, why, sizeof(why)), 0);
	assert_false(rigid);
	assert_true(isnan(res.k_nm_rad[3]));
	assert_string_equal(why, "arm 4: did not follow the 9 deg step: not rigid");
}

static void fault_at(struct fake *f, long tick)
{
	if (tick == 400) { /* measuring at the first deflection */
		f->st.fault = AALR_FAULT_SERVO_COMM;
		f->st.state = AALR_STATE_FAULT;
	}
}

static void torque_off_at(struct fake *f, long tick)
{
	if (tick == 50) /* homing to the first deflection */
		f->st.arms[1].now.torque_on = 0;
}

static void moved_at(struct fake *f, long tick)
{
	if (tick == 500) /* someone else's setpoint while measured */
		f->st.state = AALR_STATE_ROWING;
}

static void a_fault_torque_off_or_a_move_mid_probe_ends_it_with_eio(void **state)
{
	static const struct {
		void (*hook)(struct fake *f, long tick);
		const char *why;
		uint32_t pushes;
	} cases[] = {
		{fault_at, "RT latched a fault", 1},
		{torque_off_at, "an arm's torque went off", 1},
		{moved_at, "the arms left the hold while measured", 1},
	};
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = true;

	(void)state;
	for (size_t k = 0; k < 3; k++) {
		sup_probe_config_default(&c);
		c.settle_s = 0.2;
		c.measure_s = 1;
		fake_init(&f, 4, SOLID);
		begin(&p, &f, &c);
		assert_int_equal(run(&p, &f, 100000, cases[k].hook), -EIO);
		assert_string_equal(sup_probe_failure(&p), cases[k].why);
		assert_int_equal(f.n_sp, cases[k].pushes);
		/* over: the same error, nothing pushed, no result */
		f.st.fault = 0;
		f.st.state = AALR_STATE_HOLD;
		f.st.arms[1].now.torque_on = 1;
		assert_int_equal(run(&p, &f, 10, NULL), -EIO);
		assert_int_equal(f.n_sp, cases[k].pushes);
		assert_int_equal(sup_probe_result(&p, &res, &rigid, NULL, 0), -EAGAIN);
	}
}

static void a_refused_home_ends_it_with_eio(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct fake f;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	f.reject = true;
	begin(&p, &f, &c);
	assert_int_equal(run(&p, &f, 100000, NULL), -EIO);
	assert_string_equal(sup_probe_failure(&p), "RT refused the probe's HOME");
	assert_int_equal(f.n_sp, 1);
}

/* Homing that never ends: -ETIMEDOUT at timeout_s from begin, not a
 * nanosecond before, saying where it waited. */
static void no_hold_within_the_timeout_is_etimedout(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct aalr_abi_setpoint sp;
	struct fake f;
	int64_t t0;

	(void)state;
	sup_probe_config_default(&c);
	c.timeout_s = 5;
	fake_init(&f, 4, SOLID);
	t0 = f.now_ns;
	begin(&p, &f, &c);
	/* 1.3 s: measured at the preload, homing to the deflection */
	assert_int_equal(run(&p, &f, 650, NULL), SUP_PROBE_WAIT);
	assert_int_equal(f.st.state, AALR_STATE_HOMING);
	f.stall = true;
	assert_int_equal(run(&p, &f, 5000, NULL), -ETIMEDOUT);
	assert_int_equal(f.n_sp, 2);
	assert_string_equal(sup_probe_failure(&p), "timed out waiting for the hold at the deflection");
	/* the boundary, exactly */
	fake_init(&f, 4, SOLID);
	f.stall = true;
	begin(&p, &f, &c);
	assert_int_equal(sup_probe_step(&p, &f.st, t0, &sp), SUP_PROBE_PUSH);
	fake_push(&f, &sp);
	fake_tick(&f);
	assert_int_equal(sup_probe_step(&p, &f.st, t0 + 5 * S - 1, &sp), SUP_PROBE_WAIT);
	assert_int_equal(sup_probe_step(&p, &f.st, t0 + 5 * S, &sp), -ETIMEDOUT);
	assert_string_equal(sup_probe_failure(&p), "timed out waiting for the hold at the preload");
}

/* A status read again (the same cycle) is one sample, not two: 0.2 s of
 * homing, 0.5 s of settling, then the cycles 350..499 of the window. */
static void a_status_seen_twice_counts_once(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct fake f;
	struct aalr_abi_setpoint sp;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 1, SOLID);
	begin(&p, &f, &c);
	for (long t = 0; t < 500; t++) {
		if (sup_probe_step(&p, &f.st, f.now_ns, &sp) == SUP_PROBE_PUSH)
			fake_push(&f, &sp);
		assert_int_equal(sup_probe_step(&p, &f.st, f.now_ns, &sp), SUP_PROBE_WAIT);
		fake_tick(&f);
	}
	assert_int_equal(f.n_sp, 1);
	assert_int_equal(p.n[0][0], 150);
}

/* [any]: a whole probe and its result allocate nothing. */
static void a_probe_never_allocates(void **state)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct modes_probe res;
	struct fake f;
	bool rigid = false;
	char why[160];
	int rc;

	(void)state;
	sup_probe_config_default(&c);
	fake_init(&f, 4, SOLID);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	rc = sup_probe_begin(&p, &c, &f.st, f.now_ns);
	if (rc == 0)
		rc = run(&p, &f, 100000, NULL);
	if (rc == SUP_PROBE_DONE)
		rc = sup_probe_result(&p, &res, &rigid, why, sizeof(why));
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(rc, 0);
	assert_true(rigid);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_default_config_passes_and_nan_inf_and_out_of_range_are_refused),
		cmocka_unit_test(begin_refuses_arms_that_do_not_hold),
		cmocka_unit_test(the_probe_pushes_home_to_one_and_two_deflections_then_back),
		cmocka_unit_test(solid_joints_read_rigid_with_k_j_exact),
		cmocka_unit_test(a_liquid_arm_is_not_rigid_and_named),
		cmocka_unit_test(k_j_is_the_current_change_over_the_angle_change),
		cmocka_unit_test(a_current_flipping_sign_at_the_preload_still_reads_the_spring),
		cmocka_unit_test(a_setpoint_applied_before_the_probes_home_is_not_taken_for_it),
		cmocka_unit_test(an_arm_without_replies_reads_nan_and_not_rigid),
		cmocka_unit_test(an_arm_that_does_not_follow_the_step_is_not_rigid),
		cmocka_unit_test(a_fault_torque_off_or_a_move_mid_probe_ends_it_with_eio),
		cmocka_unit_test(a_refused_home_ends_it_with_eio),
		cmocka_unit_test(no_hold_within_the_timeout_is_etimedout),
		cmocka_unit_test(a_status_seen_twice_counts_once),
		cmocka_unit_test(a_probe_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * The stiffness probe against the system: aalr-sim (the arms in its
 * stiffness fixture) and aalr-rt as real processes on one per-test copy of
 * config/sim.ini, the probe stepped from this test's loop as the
 * supervisor's loop will: the status read through shm/client, each
 * setpoint it asks for pushed, the lease renewed. Solid joints (sim.initial_c
 * 20, the clamp closed by [sim] clamp) read rigid; liquid ones (initial_c 35:
 * the plant starts them molten, and in 20 degC air without a seed they stay
 * liquid) read not rigid, the clamp closed through the FIFO. The plant's
 * truth says which phase the joints are in and what the fixture pushed.
 *
 * Every wait is bounded by wall time only against a hang; no timing is
 * judged.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_client.h"
#include "aalr_shm.h"
#include "aalr_sim_proc.h"
#include "aalr_status.h"
#include "aalr_stack.h"
#include "rt_proc.h"
#include "sim_truth.h"
#include "sup_probe.h"

#define N_ARMS 4
#define WAIT_MS 30000

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct aalr_client cl;
	bool attached;
	struct timespec last_renew;
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	char shm[64];
};

static struct fx F;

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

/*
 * test_rt_sim's room for a loaded 2-core machine: the overrun fault, the
 * lease and the servo timeout are not what this test is about. Nor is the
 * servos' Bus Watchdog: aalr-rt's wake-up was seen 100 ms late here at
 * SCHED_FIFO 80 (another test's real-time load), the emulated servos'
 * 100 ms watchdog tripped, and from then on they refused every goal while
 * aalr-rt went on reporting HOLD at the goal it sent (the probe called the
 * arms "did not follow", not rigid: safe, but not this test's question).
 * So the watchdog gets its longest setting, 2.54 s.
 */
static int setup(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-probe-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	return aalr_sim_proc_set(&F.sim, "shm", "name", F.shm) == 0 &&
			       aalr_sim_proc_set(&F.sim, "rt", "overrun_fault_count", "1000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "lease", "timeout_ms", "2000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "bus", "servo_timeout_ms", "1000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "bus", "watchdog_ms", "2540") == 0
		       ? 0
		       : -1;
}

static int teardown(void **state)
{
	char path[96];

	(void)state;
	if (F.attached)
		aalr_client_close(&F.cl);
	F.attached = false;
	if (F.rt.pid > 0)
		(void)rt_proc_signal_stop(&F.rt, SIGTERM);
	rt_proc_cleanup(&F.rt);
	aalr_shm_close(F.truth_shm);
	F.truth_shm = NULL;
	aalr_sim_proc_cleanup(&F.sim);
	snprintf(path, sizeof(path), "/dev/shm%s", F.shm);
	(void)unlink(path);
	return 0;
}

static void attach_truth(void)
{
	char err[256] = "";

	if (aalr_stack_truth_attach(F.sim.truth_shm, &F.truth_shm, &F.truth, err, sizeof(err)) != 0)
		fail_msg("truth: %s", err);
}

static void truth(struct sim_truth *t)
{
	assert_int_equal(aalr_stack_truth(&F.truth, t, WAIT_MS), 0);
}

/* aalr-sim at SCHED_FIFO below aalr-rt (test_rt_sim's reasons), then
 * aalr-rt, retried only for the refusals a starved sim causes. */
static void start(void)
{
	char *argv[] = {AALR_RT, "--config", F.sim.config, NULL};
	char *sim_extra[] = {"--priority", "70", NULL};
	struct aalr_client_where w = {.name = F.shm};
	char err[512];

	assert_int_equal(aalr_sim_proc_start(&F.sim, AALR_SIM, sim_extra), 0);
	attach_truth();
	if (aalr_stack_start_rt(&F.rt, argv, 5, err, sizeof(err)) != 0)
		fail_msg("aalr-rt did not start: %s", err);
	assert_int_equal(aalr_client_attach(&F.cl, &w, AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS,
					    err, sizeof(err)),
			 0);
	F.attached = true;
}

/* The supervisor's chores: the lease, and the events kept from piling up. */
static void chores(void)
{
	struct aalr_abi_event ev;

	if (rt_proc__ms_since(&F.last_renew) >= 50) {
		assert_int_equal(aalr_client_renew_lease(&F.cl), 0);
		clock_gettime(CLOCK_MONOTONIC, &F.last_renew);
	}
	while (aalr_client_pop_event(&F.cl, &ev) == 0)
		if (ev.kind == AALR_EV_REJECTED)
			print_message("RT rejected setpoint %llu: %s: %s\n",
				      (unsigned long long)ev.ref_seq, ev.field, ev.reason);
}

static int64_t now_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* test_rt_sim's one failure it does not own: drivers/dxl's split read
 * can leave a servo out under load and latch SERVO_COMM. Skipped, said. */
static void skip_if_left_out(const struct aalr_abi_status *st)
{
	if (st->fault == AALR_FAULT_SERVO_COMM && strstr(st->fault_reason, "(last: left out)")) {
		print_message("SKIPPED (drivers/dxl: a servo left out of the split read): %s\n",
			      st->fault_reason);
		skip();
	}
}

static bool all_holding(const struct aalr_abi_status *st)
{
	if (st->state != AALR_STATE_HOLD)
		return false;
	for (int i = 0; i < N_ARMS; i++)
		if (!st->arms[i].now.torque_on || !st->arms[i].now.reply_ok)
			return false;
	return true;
}

/* Torque on the arms still off until every arm holds, a bounded number
 * of times (a torque-on whose reply came late stays off). */
static void torque_on_and_hold(void)
{
	struct aalr_abi_status st;
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		struct aalr_abi_setpoint sp = {.kind = AALR_SP_TORQUE, .on = 1};
		struct timespec t1;

		chores();
		assert_int_equal(aalr_client_status(&F.cl, &st), 0);
		skip_if_left_out(&st);
		if (st.fault)
			fail_msg("fault %s: %s", aalr_abi_fault_name(st.fault), st.fault_reason);
		if (all_holding(&st))
			return;
		for (int i = 0; i < N_ARMS; i++)
			if (!st.arms[i].now.torque_on)
				sp.arm_mask |= 1u << i;
		if (sp.arm_mask && st.cycles > 50)
			assert_true(aalr_client_push(&F.cl, &sp) > 0);
		if (rt_proc__ms_since(&t0) >= WAIT_MS)
			fail_msg("the arms do not hold: state %s", aalr_abi_state_name(st.state));
		/* a second for RT to answer before asking again */
		clock_gettime(CLOCK_MONOTONIC, &t1);
		while (rt_proc__ms_since(&t1) < 1000) {
			chores();
			usleep(5000);
		}
	}
}

/* The probe driven to its end as the supervisor's loop drives it; the
 * truth sampled while it measures at 2 x deflection. */
static void probe(struct modes_probe *res, bool *rigid, char *why, size_t whylen,
		  struct sim_truth *during)
{
	struct sup_probe_config c;
	struct sup_probe p;
	struct aalr_abi_status st;
	struct timespec t0;
	int rc, pushes = 0;

	sup_probe_config_default(&c);
	c.timeout_s = 60; /* a loaded machine's homing takes what it takes */
	assert_int_equal(aalr_client_status(&F.cl, &st), 0);
	assert_int_equal(sup_probe_begin(&p, &c, &st, now_ns()), 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	memset(during, 0, sizeof(*during));
	for (;;) {
		struct aalr_abi_setpoint sp;

		chores();
		assert_int_equal(aalr_client_status(&F.cl, &st), 0);
		rc = sup_probe_step(&p, &st, now_ns(), &sp);
		if (rc == SUP_PROBE_PUSH) {
			assert_true(aalr_client_push(&F.cl, &sp) > 0);
			pushes++;
		} else if (rc == SUP_PROBE_DONE) {
			break;
		} else if (rc < 0) {
			skip_if_left_out(&st);
			fail_msg("probe: %s (%d); RT %s, fault %s: %s", sup_probe_failure(&p), rc,
				 aalr_abi_state_name(st.state), aalr_abi_fault_name(st.fault),
				 st.fault_reason);
		}
		if (p.level == 1 && p.n[1][0] > 10 && !during->steps)
			truth(during);
		assert_true(rt_proc__ms_since(&t0) < 90000);
		usleep(2000);
	}
	assert_int_equal(pushes, 3);
	assert_int_equal(sup_probe_result(&p, res, rigid, why, whylen), 0);
	{
		struct sim_truth t;

		truth(&t);
		print_message("plant: %llu steps (%.1f s), %llu late, %llu skipped; during: %.1f s; "
			      "servo %.3f %.3f deg, RT goal %d present %d mdeg; RT degraded %u, "
			      "overruns %llu, wake max %u us\n",
			      (unsigned long long)t.steps, t.t_s, (unsigned long long)t.late_steps,
			      (unsigned long long)t.skipped_steps, during->t_s, t.arm[0].servo_deg,
			      during->arm[0].servo_deg, st.arms[0].now.goal_mdeg,
			      st.arms[0].now.present_mdeg, st.degraded,
			      (unsigned long long)st.overruns, st.wake_max_ns / 1000);
	}
	for (int i = 0; i < N_ARMS; i++) /* what it measured, for a failure's log */
		print_message("arm %d: %u samples %.0f mdeg |%.1f| mA, %u samples %.0f mdeg |%.1f| mA\n",
			      i + 1, p.n[0][i], p.sum_mdeg[0][i] / p.n[0][i],
			      p.sum_ma[0][i] / p.n[0][i], p.n[1][i], p.sum_mdeg[1][i] / p.n[1][i],
			      p.sum_ma[1][i] / p.n[1][i]);
	print_message("K_J %.4f %.4f %.4f %.4f N m/rad: %s\n", res->k_nm_rad[0], res->k_nm_rad[1],
		      res->k_nm_rad[2], res->k_nm_rad[3], why);
}

static void solid_joints_in_the_fixture_read_rigid(void **state)
{
	struct modes_probe res;
	struct sim_truth t;
	bool rigid = false;
	char why[160];

	(void)state;
	set("sim", "initial_c", "20");
	set("sim", "clamp", "true");
	start();
	torque_on_and_hold();
	probe(&res, &rigid, why, sizeof(why), &t);
	assert_true(rigid);
	assert_int_equal(res.n_arms, N_ARMS);
	for (int i = 0; i < N_ARMS; i++) {
		assert_int_equal(t.arm[i].clamped, 1);
		assert_true(t.arm[i].joint_liquid == 0);
		assert_true(t.arm[i].clamp_nm != 0); /* the joint bent: the fixture pushed back */
		/* one Present Current unit over the 9 deg is 0.024 N m/rad */
		assert_float_equal(res.k_nm_rad[i], t.arm[i].joint_k_nm_rad, 0.025);
	}
}

static void liquid_joints_in_the_fixture_read_not_rigid(void **state)
{
	struct modes_probe res;
	struct sim_truth t;
	bool rigid = true;
	char why[160];

	(void)state;
	set("sim", "initial_c", "35");
	start();
	assert_int_equal(aalr_sim_proc_command(&F.sim, "clamp on"), 0);
	torque_on_and_hold();
	probe(&res, &rigid, why, sizeof(why), &t);
	assert_false(rigid);
	assert_non_null(strstr(why, ": not rigid"));
	assert_int_equal(strncmp(why, "arm ", 4), 0);
	for (int i = 0; i < N_ARMS; i++) {
		assert_int_equal(t.arm[i].clamped, 1);
		assert_true(t.arm[i].joint_liquid == 1); /* supercooled, still liquid */
		assert_true(res.k_nm_rad[i] < 0.03);
		assert_float_equal(res.k_nm_rad[i], t.arm[i].joint_k_nm_rad, 0.025);
	}
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(solid_joints_in_the_fixture_read_rigid, setup,
						teardown),
		cmocka_unit_test_setup_teardown(liquid_joints_in_the_fixture_read_not_rigid, setup,
						teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

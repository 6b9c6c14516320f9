/* SPDX-License-Identifier: MIT */
/*
 * The system: aalr-rt driving aalr-sim, two real processes talking as they
 * will on the Pi 5 (Protocol 2.0 on the sim's pty at sim.ini's 4 Mbit/s with
 * wire pacing and the 1 ms latency timer on, heater value files, w1_slave
 * files), setpoints, lease, events and telemetry through shm/client as the
 * supervisor does, the plant's ground truth read-only from the sim's own
 * segment, faults injected through the sim's command FIFO (each one waited
 * for on its "ok:" line).
 *
 * Both processes read one per-test copy of config/sim.ini (fresh state_dir,
 * link, shm name), with the test's own keys set in it. Every bound is in the
 * controller's terms (cycles, its records' t_mono_ns) or the plant's (its
 * steps); wall-clock waits only bound a test that would otherwise hang.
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
#include "dxl.h"
#include "aalr_stack.h"
#include "rt_proc.h"
#include "sim_truth.h"
#include "tmodel.h"
#include "xw540.h"

#define N_ARMS 4
#define N_ZONES 4
#define ALL_ARMS 0xFu
#define ALL_ZONES 0xFu
#define PERIOD_NS 2000000LL /* the copy's rt.period_us (setup(): aalr.ini's 500 Hz) */
#define ZERO_MDEG 180000    /* sim.ini's zero_offset_deg */
#define MAX_EVENTS 4096
#define MAX_RECORDS 40000
#define WAIT_MS 20000

static const int direction[N_ARMS] = {1, -1, 1, -1}; /* sim.ini's arms */

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct aalr_client cl;
	bool attached;
	bool renew;
	struct timespec last_renew;
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	char shm[64];
	uint32_t n_ev;
	struct aalr_abi_event ev[MAX_EVENTS];
	uint32_t n_tel;
	bool tel_gap;
	uint64_t tel_last_seq;
};

static struct fx F;
static struct aalr_abi_telemetry tel[MAX_RECORDS];

/* ---- fixture ---- */

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

/*
 * The copy of sim.ini every test starts from. What a loaded 2-core CI
 * machine needs when a test is not about the loop's timing: aalr-sim is an
 * ordinary process, and when it is starved its replies come late by whole
 * scheduler slices, so the overrun fault, the lease and the servo timeout
 * get room (test_aalr_rt does the same), and so does the Bus Watchdog (a
 * stall past it now latches SERVO_COMM, as it must). The fault tests set
 * their own. The loop runs at the robot's 500 Hz (sim.ini ships 250 Hz for
 * this machine: see its comments), which these tests' timings are written for.
 */
static int setup(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-rt-sim-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	return aalr_sim_proc_set(&F.sim, "shm", "name", F.shm) == 0 &&
			       aalr_sim_proc_set(&F.sim, "rt", "period_us", "2000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "rt", "overrun_fault_count", "1000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "lease", "timeout_ms", "2000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "bus", "servo_timeout_ms", "1000") == 0 &&
			       aalr_sim_proc_set(&F.sim, "bus", "watchdog_ms", "1000") == 0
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
	rt_proc_cleanup(&F.rt);
	aalr_shm_close(F.truth_shm);
	F.truth_shm = NULL;
	aalr_sim_proc_cleanup(&F.sim);
	/* a controller killed after a failed assertion leaves its segment */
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

/* The plant's latest truth; a writer preempted mid-write makes a read give
 * up with -EAGAIN: again, bounded. */
static void truth(struct sim_truth *t)
{
	assert_int_equal(aalr_stack_truth(&F.truth, t, WAIT_MS), 0);
}

/* aalr-sim, then aalr-rt on the same file, attached with every role. The
 * sim stands in for servos and sensors that answer in their own time
 * whatever the Pi's load: at normal priority on a loaded 2-core machine it
 * missed 86 % of its replies, so it runs SCHED_FIFO below aalr-rt's 80. */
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
	assert_int_equal(aalr_client_attach(&F.cl, &w,
					    AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS |
						    AALR_CLIENT_TELEMETRY,
					    err, sizeof(err)),
			 0);
	F.attached = true;
	F.renew = true;
}

/* ---- the supervisor's side ---- */

static void drain(void)
{
	struct aalr_abi_event ev;
	struct aalr_abi_telemetry t;

	if (!F.attached)
		return;
	if (F.renew && rt_proc__ms_since(&F.last_renew) >= 50) {
		assert_int_equal(aalr_client_renew_lease(&F.cl), 0);
		clock_gettime(CLOCK_MONOTONIC, &F.last_renew);
	}
	while (aalr_client_pop_event(&F.cl, &ev) == 0)
		if (F.n_ev < MAX_EVENTS)
			F.ev[F.n_ev++] = ev;
	while (aalr_client_pop_telemetry(&F.cl, &t) == 0) {
		if (F.tel_last_seq && t.seq != F.tel_last_seq + 1)
			F.tel_gap = true;
		F.tel_last_seq = t.seq;
		if (F.n_tel < MAX_RECORDS)
			tel[F.n_tel++] = t;
	}
}

static void status(struct aalr_abi_status *st)
{
	assert_int_equal(aalr_client_status(&F.cl, st), 0);
}

#define assert_state(st, want)                                                              \
	do {                                                                                \
		if ((st).state != (uint32_t)(want))                                         \
			fail_msg("state %s, want %s; fault %s: %s (cycles %llu, overruns %llu)", \
				 aalr_abi_state_name((st).state), aalr_abi_state_name(want), \
				 aalr_abi_fault_name((st).fault), (st).fault_reason,        \
				 (unsigned long long)(st).cycles,                           \
				 (unsigned long long)(st).overruns);                        \
	} while (0)

/* Drain and renew until @done or @ms pass (false). */
static bool pump_until(long ms, bool (*done)(const void *arg), const void *arg)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		drain();
		if (done && done(arg))
			return true;
		if (rt_proc__ms_since(&t0) >= ms)
			return false;
		usleep(2000);
	}
}

static void pump(long ms)
{
	(void)pump_until(ms, NULL, NULL);
}

struct ev_want {
	uint32_t kind;
	uint64_t ref_seq;
	uint32_t code;
};

static const struct aalr_abi_event *find(const struct ev_want *w)
{
	for (uint32_t k = 0; k < F.n_ev; k++)
		if (F.ev[k].kind == w->kind && (!w->ref_seq || F.ev[k].ref_seq == w->ref_seq) &&
		    (!w->code || F.ev[k].code == w->code))
			return &F.ev[k];
	return NULL;
}

static bool have_event(const void *arg)
{
	return find(arg) != NULL;
}

/* Push @sp and wait for its answer (ACCEPTED, REJECTED or RESET_REFUSED). */
static const struct aalr_abi_event *push(struct aalr_abi_setpoint *sp)
{
	int64_t seq = aalr_client_push(&F.cl, sp);
	static const uint32_t answers[] = {AALR_EV_ACCEPTED, AALR_EV_REJECTED,
					   AALR_EV_RESET_REFUSED};
	struct timespec t0;

	assert_true(seq > 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		drain();
		for (size_t i = 0; i < 3; i++) {
			struct ev_want w = {.kind = answers[i], .ref_seq = (uint64_t)seq};
			const struct aalr_abi_event *ev = find(&w);

			if (ev)
				return ev;
		}
		assert_true(rt_proc__ms_since(&t0) < WAIT_MS);
		usleep(2000);
	}
}

static void accepted(struct aalr_abi_setpoint *sp)
{
	const struct aalr_abi_event *ev = push(sp);

	if (ev->kind != AALR_EV_ACCEPTED) {
		struct aalr_abi_status st;

		status(&st);
		fail_msg("setpoint kind %u refused: %s: %s (fault %s: %s; overruns %llu)", sp->kind,
			 ev->field, ev->reason, aalr_abi_fault_name(st.fault), st.fault_reason,
			 (unsigned long long)st.overruns);
	}
}

static bool replies_in(const void *arg)
{
	struct aalr_abi_status st;

	(void)arg;
	if (aalr_client_status(&F.cl, &st) != 0 || st.cycles < 50)
		return false;
	for (int i = 0; i < N_ARMS; i++)
		if (!st.arms[i].now.reply_ok || st.arms[i].now.present_mdeg == 0)
			return false;
	return true;
}

static bool all_torque(const void *arg)
{
	struct aalr_abi_status st;

	(void)arg;
	if (aalr_client_status(&F.cl, &st) != 0)
		return false;
	for (int i = 0; i < N_ARMS; i++)
		if (!st.arms[i].now.torque_on)
			return false;
	return true;
}

/* Torque on every arm, as the supervisor does it: a torque-on whose reply
 * the bus did not get in time stays off (ctrl_torque_done: an INFO event),
 * and on a loaded machine the sim's reply can be that late, so the arms
 * still off are asked again, a bounded number of times. */
static void torque_on(void)
{
	for (int attempt = 0;; attempt++) {
		struct aalr_abi_setpoint sp = {.kind = AALR_SP_TORQUE, .on = 1};
		struct aalr_abi_status st;

		status(&st);
		for (int i = 0; i < N_ARMS; i++)
			if (!st.arms[i].now.torque_on)
				sp.arm_mask |= 1u << i;
		if (!sp.arm_mask)
			return;
		if (attempt == 10)
			fail_msg("torque still off on arms 0x%x after 10 attempts", sp.arm_mask);
		accepted(&sp);
		if (pump_until(3000, all_torque, NULL))
			return;
	}
}

static void row(double amplitude_deg, double freq_hz)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_ROW, .amplitude_deg = amplitude_deg,
				       .freq_hz = freq_hz};

	accepted(&sp);
}

static bool samples_in(const void *arg)
{
	struct aalr_abi_status st;

	(void)arg;
	if (aalr_client_status(&F.cl, &st) != 0)
		return false;
	for (int z = 0; z < N_ZONES; z++)
		if (st.zones[z].now.temp_mc == INT32_MAX)
			return false;
	return true;
}

/* (a target is refused until its zone has a first sample) */
static void heat(double target_c)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HEAT, .zone_mask = ALL_ZONES, .on = 1,
				       .target_c = {target_c, target_c, target_c, target_c}};

	assert_true(pump_until(WAIT_MS, samples_in, NULL));
	accepted(&sp);
}

static bool strokes_at_least(const void *arg)
{
	struct aalr_abi_status st;

	return aalr_client_status(&F.cl, &st) == 0 && st.strokes >= *(const uint32_t *)arg;
}

/* Row until the status counts @n strokes; if not, say why. */
static void wait_strokes(uint32_t n)
{
	struct aalr_abi_status st;
	struct sim_truth t;

	if (pump_until(60000, strokes_at_least, &n))
		return;
	status(&st);
	truth(&t);
	fail_msg("%u of %u strokes; state %s, fault %s: %s (overruns %llu; servo hw_error "
		 "%x %x %x %x)",
		 st.strokes, n, aalr_abi_state_name(st.state), aalr_abi_fault_name(st.fault),
		 st.fault_reason, (unsigned long long)st.overruns, t.arm[0].hw_error,
		 t.arm[1].hw_error, t.arm[2].hw_error, t.arm[3].hw_error);
}

static bool state_is(const void *arg)
{
	struct aalr_abi_status st;

	return aalr_client_status(&F.cl, &st) == 0 && st.state == *(const uint32_t *)arg;
}

static bool heaters_on(const void *arg)
{
	struct sim_truth t;

	(void)arg;
	truth(&t);
	for (int z = 0; z < N_ZONES; z++)
		if (!t.zone[z].heater_on)
			return false;
	return true;
}

static bool heaters_off(const void *arg)
{
	struct sim_truth t;

	(void)arg;
	truth(&t);
	for (int z = 0; z < N_ZONES; z++)
		if (t.zone[z].heater_on)
			return false;
	return true;
}

static double rel_deg(int arm, int32_t servo_mdeg)
{
	return direction[arm] * (servo_mdeg - ZERO_MDEG) / 1000.0;
}

static void sim_command(const char *cmd)
{
	int r = aalr_sim_proc_command(&F.sim, cmd);

	if (r != 0)
		fail_msg("aalr-sim: '%s' answered %d: %s", cmd, r, F.sim.line);
}

static void stop_rt(void)
{
	int ws = rt_proc_signal_stop(&F.rt, SIGTERM);

	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 0);
}

static bool arm0_replied(const void *arg)
{
	struct aalr_abi_status *st = (struct aalr_abi_status *)(uintptr_t)arg;

	return aalr_client_status(&F.cl, st) == 0 && st->arms[0].now.reply_ok;
}

static bool info_torque_failed(const void *arg)
{
	(void)arg;
	for (uint32_t k = 0; k < F.n_ev; k++)
		if (F.ev[k].kind == AALR_EV_INFO && F.ev[k].index == 0 &&
		    strncmp(F.ev[k].reason, "torque on failed", 16) == 0)
			return true;
	return false;
}

/* ---- the servo model's prediction ---- */

/*
 * What present position the telemetry should show, from the goals it says
 * were sent: the emulator's own servo (models/xw540 with the emulator's
 * defaults: profiles off, as aalr-rt leaves them; P gain 800; 12 V),
 * stepped at the plant's 1 ms with each record's goal applied from its
 * deadline. In split mode record k's present is the reply to the request
 * sent at the end of cycle k-1, so it is compared with the model one period
 * before record k's deadline. The load is left out: in air on the rail
 * (sim.ini) the water's force is nil and the joints' is small.
 */
struct fit {
	double rms_deg, max_deg;
	uint32_t n;
};

static struct fit model_fit(int arm, uint32_t from, uint32_t to, int64_t lag_ns)
{
	struct xw540 s;
	struct fit r = {0, 0, 0};
	uint32_t k = from + 1, g = from;
	double sum = 0;

	xw540_init(&s, NULL, tel[from].arms[arm].present_mdeg / 1000.0);
	assert_int_equal(xw540_torque(&s, true), 0);
	/* from the servo's speed then, not from rest */
	s.vel_dps = tel[from].arms[arm].velocity_mdeg_s / 1000.0;
	xw540_set_goal(&s, tel[from].arms[arm].goal_mdeg / 1000.0);
	for (int64_t t_ns = tel[from].t_mono_ns - lag_ns; k < to; t_ns += 1000000) {
		while (g + 1 < to && tel[g + 1].t_mono_ns <= t_ns) {
			g++;
			xw540_set_goal(&s, tel[g].arms[arm].goal_mdeg / 1000.0);
		}
		/* record k's present against the model at its deadline - the lag */
		while (k < to && tel[k].t_mono_ns - lag_ns <= t_ns) {
			double e = s.pos_deg - tel[k].arms[arm].present_mdeg / 1000.0;

			/* a missed reply leaves the last present standing */
			if (tel[k].arms[arm].reply_ok) {
				sum += e * e;
				r.max_deg = fmax(r.max_deg, fabs(e));
				r.n++;
			}
			k++;
		}
		xw540_step(&s, 0, 1e-3);
	}
	r.rms_deg = r.n ? sqrt(sum / r.n) : 0;
	return r;
}

/*
 * A Bus Watchdog trip (no packet reached a servo for watchdog_ms: a loop
 * stalled that long) stops the servo, which refuses every later goal until
 * the host clears the watchdog; Sync Write has no reply. aalr-rt once rowed
 * on with the arm frozen, state rowing, no fault; it now reads the
 * watchdog at the slow rate and latches SERVO_COMM (the state check before
 * this one then fails, naming it). So an arm frozen while its goals moved
 * (its present unchanged over 100 good replies with torque on while the
 * goals sent moved more than 10 deg) and no fault is a failure.
 */
static void assert_no_arm_froze(int arm, uint32_t from, uint32_t to)
{
	uint32_t run = 0, start = from;

	for (uint32_t k = from + 1; k < to; k++) {
		const struct aalr_abi_arm_sample *a = &tel[k].arms[arm];

		if (!a->reply_ok)
			continue; /* a missed reply says nothing either way */
		if (!(a->torque_on && abs(a->present_mdeg - tel[start].arms[arm].present_mdeg) <= 100)) {
			run = 0;
			start = k;
			continue;
		}
		if (++run >= 100 && abs(a->goal_mdeg - tel[start].arms[arm].goal_mdeg) > 10000)
			fail_msg("arm %d frozen at %.2f deg from record %llu while its goals moved, "
				 "fault %s",
				 arm, tel[start].arms[arm].present_mdeg / 1000.0,
				 (unsigned long long)tel[start].seq, aalr_abi_fault_name(tel[k].fault));
	}
}

/* ---- tests ---- */

/*
 * Torque on: the arms stay where they are (the truth's shaft and the
 * status's present, before and after, within 1 deg), and a 110 deg / 1 Hz
 * stroke is tracked as the emulator's servo model predicts from the goals
 * that were sent.
 */
static void torque_on_does_not_jump_and_a_110_deg_stroke_follows_the_servo_model(void **state)
{
	struct aalr_abi_status before, after;
	struct sim_truth t0, t1;
	uint32_t strokes = 12, first = 0; /* power and recovery each count */

	(void)state;
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	status(&before);
	truth(&t0);
	assert_state(before, AALR_STATE_IDLE);
	torque_on();
	pump(300);
	status(&after);
	truth(&t1);
	assert_state(after, AALR_STATE_HOLD);
	for (int i = 0; i < N_ARMS; i++) {
		assert_true(fabs(t1.arm[i].servo_deg - t0.arm[i].servo_deg) <= 1.0);
		assert_true(abs(after.arms[i].now.present_mdeg - before.arms[i].now.present_mdeg) <=
			    1000);
		for (uint32_t k = 0; k < F.n_tel; k++)
			if (tel[k].arms[i].torque_on &&
			    abs(tel[k].arms[i].goal_mdeg - before.arms[i].now.present_mdeg) > 1000)
				fail_msg("arm %d: goal %d mdeg with torque on, was at %d", i,
					 tel[k].arms[i].goal_mdeg, before.arms[i].now.present_mdeg);
	}
	F.n_tel = 0;
	row(110, 1);
	truth(&t0);
	wait_strokes(strokes);
	status(&after);
	truth(&t1);
	assert_state(after, AALR_STATE_ROWING);
	assert_false(F.tel_gap);
	/* From the third stroke on: the approach move and the first strokes'
	 * start are behind. */
	while (first < F.n_tel && tel[first].strokes < 3)
		first++;
	/* nine half strokes: 4.5 s of the loop's schedule (a loaded machine's
	 * skipped releases make fewer records of it) */
	assert_true(first < F.n_tel);
	assert_true(tel[F.n_tel - 1].t_mono_ns - tel[first].t_mono_ns >= 4000000000LL);
	for (int i = 0; i < N_ARMS; i++) {
		struct fit f = model_fit(i, first, F.n_tel, PERIOD_NS);

		assert_no_arm_froze(i, first, F.n_tel);

		print_message("arm %d: present - model over %u of %u records (the rest: no reply that "
			      "cycle): rms %.3f deg, max %.3f deg\n",
			      i, f.n, F.n_tel - first - 1, f.rms_deg, f.max_deg);
		/* Measured: beside other tests, rms 0.04 .. 0.11 deg, max 0.5 ..
		 * 1.6 deg; with a compile on both cores as well, rms 0.30, max
		 * 3.1. The model cannot know when within its cycle the sim
		 * sampled a reply, nor that a starved sim runs its 1 ms steps in
		 * catch-up bursts (plant time then lags the controller's clock by
		 * several ms); 8 deg is 36 ms at the stroke's 220 deg/s. An rms
		 * of 1 deg would be a servo that lags its model all the time, not
		 * late samples. */
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
		/* (a sanitizer build slows every process several times over: its
		 * run is for memory errors, and prints the figures only) */
		if (!(f.rms_deg <= 1.0 && f.max_deg <= 8.0) &&
		    (t1.skipped_steps != t0.skipped_steps || t1.late_steps - t0.late_steps >= 10)) {
			/* The plant did not keep real time (it gave periods up, or
			 * ran ten or more of its 1 ms steps a period late: then its
			 * servo lags the controller's clock by that much, 2.2 deg
			 * per 10 ms at the stroke's speed), so the model, stepped on
			 * the controller's clock, cannot judge it: a miss is then
			 * said, not failed (the sim's own truth shows why). */
			print_message("arm %d: off the model, but the plant skipped %llu steps and "
				      "ran %llu late: not judged\n",
				      i, (unsigned long long)(t1.skipped_steps - t0.skipped_steps),
				      (unsigned long long)(t1.late_steps - t0.late_steps));
			continue;
		}
		assert_true(f.n >= 500); /* of some 2250 cycles */
		if (!(f.rms_deg <= 1.0 && f.max_deg <= 8.0))
			fail_msg("arm %d: rms %.3f deg, max %.3f deg off the model (state %s, "
				 "fault %s: %s; servo hw_error %x; plant steps late %llu)",
				 i, f.rms_deg, f.max_deg, aalr_abi_state_name(after.state),
				 aalr_abi_fault_name(after.fault), after.fault_reason,
				 t1.arm[i].hw_error,
				 (unsigned long long)(t1.late_steps - t0.late_steps));
#endif
	}
	stop_rt();
}


static uint32_t first_at(int64_t t_ns)
{
	uint32_t k = 0;

	while (k < F.n_tel && tel[k].t_mono_ns < t_ns)
		k++;
	return k;
}

/*
 * A second ROW while rowing (110 deg at 1 Hz, then 60 deg at 1.5 Hz): the
 * old stroke runs to its end, the STROKE event marks that boundary, and
 * from there the goals follow the new stroke. Each half stroke of the old
 * one lasts 0.5 s at 220 deg/s (accel_reg 0: constant speed), so a goal
 * within one period's travel (0.44 deg) of +-55 is a stroke end.
 */
static void a_new_stroke_takes_effect_at_the_next_stroke_boundary(void **state)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = 1.5};
	struct aalr_abi_event acc, b = {0};
	struct aalr_abi_status st;
	uint32_t strokes = 5, ka, kb, kn;
	bool found = false;

	(void)state;
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	torque_on();
	row(110, 1);
	wait_strokes(strokes);
	acc = *push(&sp);
	assert_int_equal(acc.kind, AALR_EV_ACCEPTED);
	status(&st);
	strokes = st.strokes + 4;
	wait_strokes(strokes);
	status(&st);
	assert_state(st, AALR_STATE_ROWING);
	assert_true(st.amplitude_deg == 60 && st.freq_hz == 1.5);
	assert_false(F.tel_gap);
	for (uint32_t k = 0; k < F.n_ev && !found; k++)
		if (F.ev[k].kind == AALR_EV_STROKE && F.ev[k].t_mono_ns >= acc.t_mono_ns) {
			b = F.ev[k];
			found = true;
		}
	assert_true(found);
	assert_string_equal(b.reason, "the new stroke is in force from this stroke boundary");
	/* at most the rest of one old half stroke after it was taken */
	assert_true(b.t_mono_ns - acc.t_mono_ns <= 500000000LL + 2 * PERIOD_NS);
	ka = first_at(acc.t_mono_ns);
	kb = first_at(b.t_mono_ns);
	kn = first_at(b.t_mono_ns + 333333333LL + 2 * PERIOD_NS); /* the new stroke's first half */
	assert_true(ka > 0 && kb > ka && kn < F.n_tel);
	for (int i = 0; i < N_ARMS; i++) {
		double dir = 0, hi = 0;

		/* the old stroke up to the boundary: no reversal, its end reached */
		for (uint32_t k = ka; k + 1 < kb; k++) {
			double d = rel_deg(i, tel[k + 1].arms[i].goal_mdeg) - rel_deg(i, tel[k].arms[i].goal_mdeg);

			if (d != 0 && dir == 0)
				dir = d;
			if (d * dir < 0)
				fail_msg("arm %d: the goal turned at record %u before the boundary", i, k);
			assert_true(fabs(rel_deg(i, tel[k].arms[i].goal_mdeg)) <= 55.1);
		}
		if (!(fabs(fabs(rel_deg(i, tel[kb - 1].arms[i].goal_mdeg)) - 55) <= 0.6))
			fail_msg("arm %d: goal %.3f deg just before the boundary, not a stroke end", i,
				 rel_deg(i, tel[kb - 1].arms[i].goal_mdeg));
		/* after the new stroke's first half: within +-30, and reaching it */
		for (uint32_t k = kn; k < F.n_tel; k++) {
			double r = fabs(rel_deg(i, tel[k].arms[i].goal_mdeg));

			assert_true(r <= 30.1);
			hi = fmax(hi, r);
		}
		assert_true(hi >= 29.5);
	}
	stop_rt();
}

/* STOP while rowing: ROWING -> STOPPING -> HOLD, and the arms held at the
 * end of the stroke they were in (tick resolution 0.088 deg). */
static void stop_ends_rowing_at_a_stroke_end_and_holds_there(void **state)
{
	struct aalr_abi_setpoint stop = {.kind = AALR_SP_STOP};
	uint32_t strokes = 3, hold = AALR_STATE_HOLD, n0, states[8], n_states = 0, k0;
	struct aalr_abi_status st, later;
	const struct aalr_abi_event *ev;

	(void)state;
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	torque_on();
	row(110, 1);
	wait_strokes(strokes);
	status(&st);
	assert_state(st, AALR_STATE_ROWING);
	n0 = F.n_ev;
	ev = push(&stop);
	assert_int_equal(ev->kind, AALR_EV_ACCEPTED);
	k0 = first_at(ev->t_mono_ns);
	if (!pump_until(WAIT_MS, state_is, &hold)) {
		status(&st);
		assert_state(st, AALR_STATE_HOLD);
	}
	pump(500);
	for (uint32_t k = n0; k < F.n_ev; k++)
		if (F.ev[k].kind == AALR_EV_STATE && n_states < 8)
			states[n_states++] = F.ev[k].value;
	assert_int_equal(n_states, 2);
	assert_int_equal(states[0], AALR_STATE_STOPPING);
	assert_int_equal(states[1], AALR_STATE_HOLD);
	status(&st);
	assert_state(st, AALR_STATE_HOLD);
	for (int i = 0; i < N_ARMS; i++) {
		double r = rel_deg(i, st.arms[i].now.goal_mdeg);

		if (!(fabs(fabs(r) - 55) <= 0.1))
			fail_msg("arm %d held at %.3f deg, not at a stroke end", i, r);
		for (uint32_t k = k0; k < F.n_tel; k++)
			assert_true(fabs(rel_deg(i, tel[k].arms[i].goal_mdeg)) <= 55.1);
	}
	pump(300);
	status(&later);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(later.arms[i].now.goal_mdeg, st.arms[i].now.goal_mdeg);
	stop_rt();
}

/* The heater off in the controller's records within one PID period of
 * @t_fault_ns (sim.ini: pid_rate_hz 10), and in the plant. */
#define PID_PERIOD_NS 100000000LL
static bool records_until(const void *arg)
{
	return F.n_tel > 0 && tel[F.n_tel - 1].t_mono_ns >= *(const int64_t *)arg;
}

static void assert_heaters_off_after(int64_t t_fault_ns)
{
	int64_t until = t_fault_ns + 2 * PID_PERIOD_NS;
	uint32_t k;

	assert_true(pump_until(WAIT_MS, heaters_off, NULL));
	assert_true(pump_until(WAIT_MS, records_until, &until));
	k = first_at(t_fault_ns + PID_PERIOD_NS);
	assert_true(k < F.n_tel);
	for (; k < F.n_tel; k++)
		for (int z = 0; z < N_ZONES; z++)
			if (tel[k].zones[z].heater_on)
				fail_msg("zone %d on at record %llu, %lld ns after the fault", z,
					 (unsigned long long)tel[k].seq,
					 (long long)(tel[k].t_mono_ns - t_fault_ns));
}

/* A running, heating, torqued robot for a fault test: heating-failed off
 * (fail_ms at its maximum) unless @keep_fail, so that only the injected
 * fault can trip. */
static void heating_robot(bool keep_fail)
{
	if (!keep_fail)
		for (int z = 1; z <= N_ZONES; z++) {
			char sec[16];

			snprintf(sec, sizeof(sec), "zone.%d", z);
			set(sec, "fail_ms", "600000");
		}
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	torque_on();
	heat(40);
	assert_true(pump_until(WAIT_MS, heaters_on, NULL));
}

static const struct aalr_abi_event *fault_event(uint32_t code)
{
	struct ev_want w = {.kind = AALR_EV_FAULT, .code = code};

	if (!pump_until(WAIT_MS, have_event, &w)) {
		struct aalr_abi_status st;

		status(&st);
		fail_msg("no %s fault; state %s, fault %s: %s", aalr_abi_fault_name(code),
			 aalr_abi_state_name(st.state), aalr_abi_fault_name(st.fault),
			 st.fault_reason);
	}
	return find(&w);
}

/*
 * A torque-on to a servo that does not answer just then (ID 1 silent, then
 * back): aalr-rt says it failed and stays off (an INFO event, no fault
 * yet), and the servo is off indeed: the emulator's Present Current, its
 * no-load 0.1 A with torque on and 0 off, tells which.
 */
static void a_torque_on_a_silent_servo_fails_and_leaves_it_off(void **state)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_TORQUE, .arm_mask = 1, .on = 1};
	struct aalr_abi_status st;

	(void)state;
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	sim_command("servo-silent 1 on");
	accepted(&sp);
	assert_true(pump_until(WAIT_MS, info_torque_failed, NULL));
	sim_command("servo-silent 1 off");
	pump(500);
	assert_true(pump_until(WAIT_MS, arm0_replied, &st)); /* its present current fresh */
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	assert_int_equal(st.arms[0].now.torque_on, 0);
	if (st.arms[0].now.current_ma != 0)
		fail_msg("arm 0 reported off draws %d mA: its torque is on", st.arms[0].now.current_ma);
	stop_rt();
}

/*
 * servo-silent on ID 3: SERVO_COMM naming ID 3, heaters off, torque off
 * (the servo class's safe action). The bound is the controller's own: the
 * loop's running time from the cycle of ID 3's last good reply to the
 * fault's (each record's wake after the one before, at most a period: a
 * stall of the loop is not the servo's silence) is above servo_timeout
 * (1000 ms in this copy) and at most 2 periods more.
 */
static void a_silent_servo_faults_servo_comm_within_its_timeout(void **state)
{
	struct aalr_abi_event f;
	struct aalr_abi_status st;
	int64_t last_good = 0, charged = 0;
	uint64_t overruns = 0;
	uint32_t kg = 0;

	(void)state;
	heating_robot(false);
	sim_command("servo-silent 3 on");
	f = *fault_event(AALR_FAULT_SERVO_COMM);
	pump(300);
	assert_int_equal(f.index, 2);
	if (strncmp(f.reason, "ID 3: no good reply for ", 24) != 0)
		fail_msg("reason '%s'", f.reason);
	for (uint32_t k = 0; k < F.n_tel && tel[k].t_mono_ns < f.t_mono_ns; k++)
		if (tel[k].arms[2].reply_ok) {
			last_good = tel[k].t_mono_ns;
			overruns = tel[k].overruns;
			kg = k;
		}
	assert_true(last_good > 0);
	for (uint32_t k = kg + 1; k <= first_at(f.t_mono_ns) && k < F.n_tel; k++) {
		int64_t d = tel[k].t_mono_ns + tel[k].wake_latency_ns -
			    (tel[k - 1].t_mono_ns + tel[k - 1].wake_latency_ns);

		charged += d < 0 ? 0 : d > PERIOD_NS ? PERIOD_NS : d;
	}
	overruns = tel[first_at(f.t_mono_ns)].overruns - overruns;
	if (!(charged > 1000000000LL && charged <= 1000000000LL + 2 * PERIOD_NS))
		fail_msg("the fault after %lld ns of the loop's running time since the last good "
			 "reply (%lld ns of its schedule, %llu overruns between)",
			 (long long)charged, (long long)(f.t_mono_ns - last_good),
			 (unsigned long long)overruns);
	status(&st);
	assert_state(st, AALR_STATE_FAULT);
	assert_int_equal(st.fault, AALR_FAULT_SERVO_COMM);
	assert_string_equal(aalr_abi_fault_name(st.fault), "servo-comm");
	assert_heaters_off_after(f.t_mono_ns);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 0);
	stop_rt();
}

/*
 * hw-error 2 0x20 (Overload): SERVO_HW_ERROR with the bit's name, heaters
 * off, torque off and never on again by itself; a reset refused while the
 * bit stays set.
 */
static void a_hardware_error_faults_keeps_torque_off_and_refuses_a_reset(void **state)
{
	struct aalr_abi_setpoint reset = {.kind = AALR_SP_FAULT_RESET};
	struct aalr_abi_event f;
	struct aalr_abi_status st;
	const struct aalr_abi_event *ev;
	char want[96];

	(void)state;
	heating_robot(false);
	sim_command("hw-error 2 0x20");
	f = *fault_event(AALR_FAULT_SERVO_HW_ERROR);
	snprintf(want, sizeof(want), "ID 2: hardware error bits 0x20 (%s)",
		 dxl_hw_error_bit_name(5));
	assert_string_equal(f.reason, want);
	assert_int_equal(f.index, 1);
	pump(2000); /* 1000 cycles */
	status(&st);
	assert_state(st, AALR_STATE_FAULT);
	assert_string_equal(aalr_abi_fault_name(st.fault), "servo-hw-error");
	assert_heaters_off_after(f.t_mono_ns);
	for (uint32_t k = first_at(f.t_mono_ns + PERIOD_NS); k < F.n_tel; k++)
		for (int i = 0; i < N_ARMS; i++)
			if (tel[k].arms[i].torque_on)
				fail_msg("arm %d torque on at record %llu after the fault", i,
					 (unsigned long long)tel[k].seq);
	assert_int_equal(st.arms[1].now.hw_error, 0x20);
	ev = push(&reset);
	assert_int_equal(ev->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(ev->code, AALR_FAULT_SERVO_HW_ERROR);
	assert_true(ev->reason[0] != '\0');
	pump(200);
	status(&st);
	assert_int_equal(st.fault, AALR_FAULT_SERVO_HW_ERROR);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 0);
	stop_rt();
}

/*
 * The loop stalls past the servos' Bus Watchdog: aalr-rt stopped (SIGSTOP)
 * for 300 ms with the watchdog at sim.ini's 100 ms, then continued. The
 * servos stop and refuse goals; the first slow read after the stall sees
 * a watchdog reading -1 and SERVO_COMM latches naming that servo, the
 * heaters go off and torque off is requested (the servo class's action).
 * The stall stays below tsafe's 1 s heater lease and this copy's 1 s servo
 * timeout, so no other fault can come first.
 */
static void a_stall_past_the_bus_watchdog_faults_servo_comm(void **state)
{
	struct aalr_abi_event f;
	struct aalr_abi_status st;
	char want[96];
	int ret;

	(void)state;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
	/* a sanitizer's slowed loop stalls past 100 ms by itself: 500 ms and
	 * a stall of 800 ms, still below the heater lease and servo timeout */
	set("bus", "watchdog_ms", "500");
	const useconds_t stall_us = 800 * 1000;
#else
	set("bus", "watchdog_ms", "100");
	const useconds_t stall_us = 300 * 1000;
#endif
	heating_robot(false);
	pump(200);
	status(&st);
	assert_state(st, AALR_STATE_HOLD);
	ret = kill(F.rt.pid, SIGSTOP);
	usleep(stall_us);
	if (ret == 0)
		ret = kill(F.rt.pid, SIGCONT);
	assert_int_equal(ret, 0);
	f = *fault_event(AALR_FAULT_SERVO_COMM);
	assert_true(f.index >= 0 && f.index < N_ARMS);
	snprintf(want, sizeof(want), "ID %d: Bus Watchdog tripped (reads -1): the servo takes no goal",
		 f.index + 1);
	assert_string_equal(f.reason, want);
	assert_heaters_off_after(f.t_mono_ns);
	pump(200);
	status(&st);
	assert_state(st, AALR_STATE_FAULT);
	assert_int_equal(st.fault, AALR_FAULT_SERVO_COMM);
	assert_string_equal(st.fault_reason, want);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 0);
	stop_rt();
}

/* sensor-frozen on zone 1 (the sensor stops answering: a read of its file
 * hangs): SENSOR_STALE once the sample is stale_ms old (500 in this copy,
 * with the 200 ms sensor period the loader asks for beside it, and below
 * tsens's 2 s read timeout, which would latch SENSOR instead), heaters
 * off, the servos held (the thermal class's safe action). */
static void a_frozen_sensor_faults_sensor_stale(void **state)
{
	struct aalr_abi_event f;
	struct aalr_abi_status st;

	(void)state;
	set("zone.1", "sensor_period_ms", "200");
	set("zone.1", "stale_ms", "500");
	heating_robot(false);
	sim_command("sensor-frozen 1 on");
	f = *fault_event(AALR_FAULT_SENSOR_STALE);
	pump(300);
	assert_int_equal(f.index, 0);
	assert_string_equal(aalr_abi_fault_name(f.code), "sensor-stale");
	if (strncmp(f.reason, "zone 1: sensor stale, sample ", 29) != 0)
		fail_msg("reason '%s'", f.reason);
	assert_heaters_off_after(f.t_mono_ns);
	status(&st);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 1);
	stop_rt();
}

/* sensor-detached on zone 1 at full duty (target 40 from 20 degC): the
 * sensor reads ambient while the heater is on, and the heating observer's
 * check (sim.ini's default fail_ms, 2 s) trips HEATING_FAILED. */
static void a_detached_sensor_at_full_duty_faults_heating_failed(void **state)
{
	struct aalr_abi_event f;

	(void)state;
	heating_robot(true);
	sim_command("sensor-detached 1 on");
	f = *fault_event(AALR_FAULT_HEATING_FAILED);
	pump(300);
	print_message("reason: %s\n", f.reason);
	assert_int_equal(f.index, 0);
	assert_string_equal(aalr_abi_fault_name(f.code), "heating-failed");
	assert_heaters_off_after(f.t_mono_ns);
	stop_rt();
}

/* SIGKILL of aalr-rt while heating: its writer's lock on the value files
 * dies with it, and the plant counts each heater off within a bounded
 * number of its 1 ms steps (it polls the files every step). */
static void after_sigkill_of_the_controller_the_plant_heaters_are_off(void **state)
{
	struct sim_truth t0, t;
	int ws;

	(void)state;
	heating_robot(false);
	aalr_client_close(&F.cl);
	F.attached = false;
	truth(&t0);
	ws = rt_proc_signal_stop(&F.rt, SIGKILL);
	assert_true(WIFSIGNALED(ws));
	assert_true(pump_until(WAIT_MS, heaters_off, NULL));
	truth(&t);
	for (int z = 0; z < N_ZONES; z++) {
		assert_int_equal(t.zone[z].heater_on, 0);
		assert_int_equal(t.zone[z].writer_alive, 0);
	}
	print_message("heaters off %llu plant steps after the last truth read before the kill\n",
		      (unsigned long long)(t.steps - t0.steps));
}


static bool molten(const void *arg)
{
	struct sim_truth t;

	(void)arg;
	truth(&t);
	for (int z = 0; z < N_ZONES; z++)
		if (!(t.zone[z].gallium_c > 29.8 && t.zone[z].liquid > 0.9))
			return false;
	return true;
}

/*
 * HEAT 35 degC on every zone from joints at 29 degC (sim.initial_c: near
 * the melting point, so the test is about the melt and the hold, not the
 * warm-up from ambient; that alone keeps it to minutes). The bound is the
 * thermal model's own: the same tmodel the plant steps, at full duty from
 * 29 degC in sim.ini's air at 20 degC, melts in t_melt; the PID is
 * saturated all that time (the sensor is below 30 degC, kp 0.25 x 5 K > 1),
 * so the plant melts within t_melt plus the time to the first sample and
 * the first window; 1.25 t_melt + 10 s of plant steps is granted. Then the
 * joints are held above 29.8 degC for 30 s of plant time and the PID has
 * come off full duty by the end of it.
 */
static void heater_targets_melt_the_joints_and_hold_them_above_29_8_degc(void **state)
{
	struct tmodel_config c;
	struct tmodel m;
	struct sim_truth t0, t;
	uint64_t bound_steps, melt_steps;
	double t_melt_s = 0, min_ga = 1e9;
	uint32_t k0, below_full = 0;

	(void)state;
	tmodel_config_default(&c);
	c.ambient_c = 20;
	c.h_w_m2k = TMODEL_H_AIR;
	c.start_c = 29;
	tmodel_init(&m, &c);
	while (!(m.t_ga > 29.8 && m.phi > 0.9) && t_melt_s < 3600) {
		tmodel_step(&m, 1.0, 1e-3);
		t_melt_s += 1e-3;
	}
	bound_steps = (uint64_t)((1.25 * t_melt_s + 10) * 1000);
	set("sim", "initial_c", "29");
	start();
	truth(&t0);
	heat(35);
	assert_true(pump_until((long)bound_steps * 3, molten, NULL)); /* wall: only a hang's bound */
	truth(&t);
	melt_steps = t.steps - t0.steps;
	print_message("melted after %.1f s of plant time (model at full duty: %.1f s, bound %.1f s)\n",
		      melt_steps / 1000.0, t_melt_s, bound_steps / 1000.0);
	assert_true(melt_steps <= bound_steps);
	t0 = t;
	F.n_tel = k0 = 0; /* the store (80 s) filled during the melt */
	/* held for 30 s of plant time, and until the PID has come off full
	 * duty (the lagged sensor reaches the target some 20 s after the melt
	 * in the model), 150 s at most */
	do {
		pump(100);
		truth(&t);
		for (int z = 0; z < N_ZONES; z++) {
			min_ga = fmin(min_ga, t.zone[z].gallium_c);
			assert_true(t.zone[z].gallium_c > 29.8 && t.zone[z].liquid > 0.9);
		}
		for (uint32_t k = k0; k < F.n_tel; k++)
			for (int z = 0; z < N_ZONES; z++)
				if (tel[k].zones[z].duty_permille < 1000)
					below_full++;
		F.n_tel = k0 = 0;
	} while ((t.steps - t0.steps < 30000 || !below_full) && t.steps - t0.steps < 150000);
	print_message("held for %.1f s of plant time, gallium >= %.2f degC\n",
		      (t.steps - t0.steps) / 1000.0, min_ga);
	assert_true(below_full > 0);
	stop_rt();
}

/* Only what makes the run its own (the segment's name; the state_dir is
 * the copy's already): every timeout and fault count as config/sim.ini
 * ships them. */
static int setup_as_shipped(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-rt-sim-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	return aalr_sim_proc_set(&F.sim, "shm", "name", F.shm);
}

/*
 * The simulated robot rows 20 strokes at 1 Hz on sim.ini exactly as shipped
 * (its servo timeout, overrun fault count and lease; no room given) with no
 * fault: what a developer running aalr-sim and aalr-rt on this machine
 * sees. A false SERVO_COMM here is the loop missing its reply slots.
 */
/* The records around the first fault: what the loop saw before it latched
 * (a failure on a loaded machine names its cause). */
static void say_records_before_fault(void)
{
	const struct aalr_abi_event *f = NULL;
	uint32_t k0;

	drain();
	for (uint32_t k = 0; k < F.n_ev && !f; k++)
		if (F.ev[k].kind == AALR_EV_FAULT)
			f = &F.ev[k];
	if (!f)
		return;
	k0 = first_at(f->t_mono_ns);
	for (uint32_t k = k0 > 40 ? k0 - 40 : 0; k < F.n_tel && k <= k0 + 2; k++) {
		const struct aalr_abi_telemetry *r = &tel[k];

		print_message("rec %llu t %+.3f ms wake %u us step %u us ovr %llu ok %d%d%d%d\n",
			      (unsigned long long)r->seq, (r->t_mono_ns - f->t_mono_ns) / 1e6,
			      r->wake_latency_ns / 1000, r->step_ns / 1000,
			      (unsigned long long)r->overruns, r->arms[0].reply_ok,
			      r->arms[1].reply_ok, r->arms[2].reply_ok, r->arms[3].reply_ok);
	}
}

/* The most consecutive records in which some arm had no reply. */
static uint32_t longest_silence(void)
{
	uint32_t run = 0, most = 0;

	drain();
	for (uint32_t k = 0; k < F.n_tel; k++) {
		bool all = true;

		for (int i = 0; i < N_ARMS; i++)
			all = all && tel[k].arms[i].reply_ok;
		run = all ? 0 : run + 1;
		most = run > most ? run : most;
	}
	return most;
}

/* The most consecutive records that each counted an overrun. */
static uint32_t overruns_in_a_row(void)
{
	uint32_t run = 0, most = 0;

	for (uint32_t k = 1; k < F.n_tel; k++) {
		run = tel[k].overruns > tel[k - 1].overruns ? run + 1 : 0;
		most = run > most ? run : most;
	}
	return most;
}

static void twenty_strokes_on_sim_ini_as_shipped_row_without_a_fault(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	start();
	assert_true(pump_until(WAIT_MS, replies_in, NULL));
	torque_on();
	row(110, 1);
	wait_strokes(40); /* the count's power and recovery halves: 20 strokes, 20 s */
	status(&st);
	assert_state(st, AALR_STATE_ROWING);
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	for (uint32_t k = 0; k < F.n_ev; k++)
		if (F.ev[k].kind == AALR_EV_FAULT)
			fail_msg("fault %s: %s", aalr_abi_fault_name(F.ev[k].code), F.ev[k].reason);
	print_message("20 strokes (40 halves): %llu cycles, %llu overruns (at most %u in a row), "
		      "wake max %.1f ms, the longest run without a reply %u cycles\n",
		      (unsigned long long)st.cycles, (unsigned long long)st.overruns,
		      overruns_in_a_row(), st.wake_max_ns / 1e6, longest_silence());
	stop_rt();
}

static int teardown_shipped(void **state)
{
	if (F.attached)
		say_records_before_fault();
	return teardown(state);
}

/* `test_rt_sim heat`: the melt alone (minutes of plant time), its own ctest;
 * `test_rt_sim shipped`: sim.ini as shipped, its own ctest. */
int main(int argc, char **argv)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			torque_on_does_not_jump_and_a_110_deg_stroke_follows_the_servo_model, setup,
			teardown),
		cmocka_unit_test_setup_teardown(a_new_stroke_takes_effect_at_the_next_stroke_boundary,
						setup, teardown),
		cmocka_unit_test_setup_teardown(stop_ends_rowing_at_a_stroke_end_and_holds_there,
						setup, teardown),
		cmocka_unit_test_setup_teardown(a_torque_on_a_silent_servo_fails_and_leaves_it_off,
						setup, teardown),
		cmocka_unit_test_setup_teardown(a_silent_servo_faults_servo_comm_within_its_timeout,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_hardware_error_faults_keeps_torque_off_and_refuses_a_reset, setup, teardown),
		cmocka_unit_test_setup_teardown(a_stall_past_the_bus_watchdog_faults_servo_comm, setup,
						teardown),
		cmocka_unit_test_setup_teardown(a_frozen_sensor_faults_sensor_stale, setup, teardown),
		cmocka_unit_test_setup_teardown(a_detached_sensor_at_full_duty_faults_heating_failed,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			after_sigkill_of_the_controller_the_plant_heaters_are_off, setup, teardown),
	};

	const struct CMUnitTest heat_tests[] = {
		cmocka_unit_test_setup_teardown(
			heater_targets_melt_the_joints_and_hold_them_above_29_8_degc, setup, teardown),
	};

	const struct CMUnitTest shipped_tests[] = {
		cmocka_unit_test_setup_teardown(
			twenty_strokes_on_sim_ini_as_shipped_row_without_a_fault, setup_as_shipped,
			teardown_shipped),
	};

	if (argc > 1 && strcmp(argv[1], "shipped") == 0)
		return cmocka_run_group_tests(shipped_tests, NULL, NULL);
	if (argc > 1 && strcmp(argv[1], "heat") == 0)
		return cmocka_run_group_tests(heat_tests, NULL, NULL);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

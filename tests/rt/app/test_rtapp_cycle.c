/* SPDX-License-Identifier: MIT */
/*
 * aalr-rt's cycle (rtapp_cycle_at) on this thread over a pty bus against
 * aalr-dxl-sim, with the heaters and sensors as files: its no-allocation
 * proof in split and blocking bus modes, through torque on, a stroke, a
 * heater target and rejected setpoints; and what it publishes.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "rt_proc.h"
#include "rtapp.h"

struct fx {
	char dir[48];
	char link[64];
	char shm[48];
	char ini_text[4096];
	struct sim_proc sim;
	struct aalr_conf conf;
	struct rtapp_config cfg;
	struct rtapp app;
	bool opened;
	struct aalr_client cl;
	bool attached;
};

static struct fx F;
static int serial;

static int64_t now_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	if (!f)
		return -1;
	fputs(text, f);
	return fclose(f);
}

/* The robot of @n_arms arms (IDs 1 .. n_arms, directions alternating) on
 * one bus in @mode, its Bus Watchdog armed at @watchdog_ms, one zone. */
static int setup_robot(const char *mode, char *const sim_extra[], uint8_t n_place,
		       uint32_t n_arms, uint32_t watchdog_ms)
{
	static const char *const ids[] = {"1", "1,2", "1,2,3", "1,2,3,4"};
	char cmd[160], path[160], err[320], arms[512] = "";
	size_t used = 0;

	memset(&F, 0, sizeof(F));
	snprintf(F.dir, sizeof(F.dir), "/tmp/aalr-rtapp-test-%d-%d", (int)getpid(), serial);
	snprintf(F.shm, sizeof(F.shm), "/aalr-rtapp-test-%d-%d", (int)getpid(), serial++);
	snprintf(F.link, sizeof(F.link), "%s/dxl", F.dir);
	snprintf(cmd, sizeof(cmd), "mkdir -p %s/sys/bus/w1/devices/28-000000000001", F.dir);
	if (system(cmd) != 0)
		return -1;
	snprintf(path, sizeof(path), "%s/sys/bus/w1/devices/28-000000000001/w1_slave", F.dir);
	if (write_file(path, "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n"
			     "72 01 4b 46 7f ff 0e 10 57 t=25000\n") != 0)
		return -1;
	for (uint32_t i = 1; i <= n_arms; i++)
		used += (size_t)snprintf(arms + used, sizeof(arms) - used,
					 "[arm.%u]\nservo_id = %u\ndirection = %d\nmin_deg = -65\n"
					 "max_deg = 65\n%s",
					 i, i, i % 2 ? 1 : -1, i == 1 ? "zone = 1\n" : "");
	snprintf(F.ini_text, sizeof(F.ini_text),
		 "[rt]\nallow_degraded = true\ncpu = -1\n"
		 "[bus]\nport = %s\nservo_timeout_ms = 1000\nmargin_us = 20000\nmode = %s\n"
		 "watchdog_ms = %u\n"
		 "%s"
		 "[zone.1]\nbackend = file\nvalue_file = %s/heater.1\nsensor = ds18b20\n"
		 "sensor_path = %s\nsensor_period_ms = 100\nfail_ms = 600000\n"
		 "[lease]\ntimeout_ms = 60000\n"
		 "[shm]\nname = %s\n",
		 F.link, mode, watchdog_ms, arms, F.dir, path, F.shm);
	if (aalr_conf_load_string(&F.conf, "test.ini", F.ini_text, err, sizeof(err)) != 0) {
		fprintf(stderr, "config: %s\n", err);
		return -1;
	}
	if (rtapp_config_from_conf(&F.cfg, &F.conf, true, err, sizeof(err)) != 0) {
		fprintf(stderr, "config: %s\n", err);
		return -1;
	}
	memcpy(F.sim.link, F.link, sizeof(F.sim.link));
	if (sim_proc_start(&F.sim, ids[n_arms - 1], sim_extra) != 0 ||
	    rt_proc_place_servos(F.link, n_place) != 0)
		return -1;
	if (rtapp_open(&F.app, &F.cfg, err, sizeof(err)) != 0 ||
	    rtapp_publish(&F.app, err, sizeof(err)) != 0) {
		fprintf(stderr, "open: %s\n", err);
		return -1;
	}
	F.opened = true;
	struct aalr_client_where w = {.name = F.shm};

	if (aalr_client_attach(&F.cl, &w,
			       AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY,
			       err, sizeof(err)) != 0) {
		fprintf(stderr, "attach: %s\n", err);
		return -1;
	}
	F.attached = true;
	return 0;
}

static int setup_mode_sim(const char *mode, char *const sim_extra[], uint8_t n_place)
{
	return setup_robot(mode, sim_extra, n_place, 2, 1000);
}

static int setup_mode(const char *mode)
{
	return setup_mode_sim(mode, NULL, 2);
}

/* The watchdog at 100 ms (sim.ini's), so a test's stall of 300 ms trips it. */
static int setup_split_watchdog_100ms(void **state)
{
	(void)state;
	return setup_robot("split", NULL, 2, 2, 100);
}

/* The four arms of the robot on one bus. */
static int setup_split_four(void **state)
{
	(void)state;
	return setup_robot("split", NULL, 4, 4, 1000);
}

/* Servo 2 with the overload bit of Hardware Error Status raised (it
 * refuses torque, so only servo 1 is placed). */
static int setup_split_overload(void **state)
{
	static char *extra[] = {"--hw-error", "2:0x20", NULL};

	(void)state;
	return setup_mode_sim("split", extra, 1);
}

static int setup_split(void **state)
{
	(void)state;
	return setup_mode("split");
}

static int setup_blocking(void **state)
{
	(void)state;
	return setup_mode("blocking");
}

static int teardown(void **state)
{
	char cmd[96];

	(void)state;
	if (F.attached)
		aalr_client_close(&F.cl);
	if (F.opened)
		rtapp_close(&F.app);
	sim_proc_cleanup(&F.sim);
	snprintf(cmd, sizeof(cmd), "rm -rf %s", F.dir);
	(void)system(cmd);
	return 0;
}

/* @n cycles at the real clock, one period apart (the test's sleep between
 * them is outside what is counted: the same thread, but no allocation). */
static void cycles(uint32_t n)
{
	for (uint32_t k = 0; k < n; k++) {
		int64_t t = now_ns();

		rtapp_cycle_at(&F.app, t, t, false);
		usleep(2000);
	}
}

static bool torque_on_all(void)
{
	return F.app.ctrl.arm[0].torque_on && F.app.ctrl.arm[1].torque_on;
}

static void the_cycle_allocates_nothing(void)
{
	struct aalr_abi_setpoint torque = {.kind = AALR_SP_TORQUE, .arm_mask = 3, .on = 1};
	struct aalr_abi_setpoint row = {.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = 1};
	struct aalr_abi_setpoint heat = {.kind = AALR_SP_HEAT, .zone_mask = 1, .on = 1,
					 .target_c = {40}};
	struct aalr_abi_setpoint bad = {.kind = AALR_SP_ROW, .amplitude_deg = NAN, .freq_hz = 1};
	struct aalr_abi_telemetry t;
	struct aalr_abi_event ev;
	uint64_t n_tel = 0, last = 0;
	int32_t gmin = INT32_MAX, gmax = INT32_MIN;
	uint32_t rejected = 0, k;

	cycles(300); /* replies in, a sensor sample, every lazy path taken once */
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	assert_true(aalr_client_push(&F.cl, &torque) > 0);
	aalr_nomalloc_begin();
	for (k = 0; k < 1000 && !torque_on_all(); k++)
		cycles(1);
	cycles(20);
	unsigned calls = aalr_nomalloc_end();

	assert_true(torque_on_all());
	assert_int_equal(calls, 0);
	/* The fixture leaves each servo within a degree or so of 180 (a
	 * residual speed below the velocity register's 1.4 deg/s step coasts
	 * on after its torque went off), and a ROW from a hold wants the arms
	 * within CTRL_TOGETHER_DEG: home them together first. */
	struct aalr_abi_setpoint home = {.kind = AALR_SP_HOME, .centre_deg = 0};

	assert_true(aalr_client_push(&F.cl, &home) > 0);
	aalr_nomalloc_begin();
	cycles(2);
	for (k = 0; k < 1000 && ctrl_state(&F.app.ctrl) != AALR_STATE_HOLD; k++)
		cycles(1);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(ctrl_state(&F.app.ctrl), AALR_STATE_HOLD);
	int64_t row_seq = aalr_client_push(&F.cl, &row);

	assert_true(row_seq > 0);
	assert_true(aalr_client_push(&F.cl, &heat) > 0);
	int64_t bad_seq = aalr_client_push(&F.cl, &bad);

	assert_true(bad_seq > 0);
	aalr_nomalloc_begin();
	cycles(1200); /* the approach to the stroke's start, then a stroke or more */
	assert_int_equal(aalr_nomalloc_end(), 0);

	/* what it published: a record per cycle, in sequence, the stroke's
	 * goals within the arm's limits, the bad one rejected */
	while (aalr_client_pop_telemetry(&F.cl, &t) == 0) {
		assert_true(n_tel == 0 || t.seq == last + 1);
		last = t.seq;
		n_tel++;
		if (t.arms[0].torque_on && t.state == AALR_STATE_ROWING) {
			gmin = t.arms[0].goal_mdeg < gmin ? t.arms[0].goal_mdeg : gmin;
			gmax = t.arms[0].goal_mdeg > gmax ? t.arms[0].goal_mdeg : gmax;
		}
	}
	assert_int_equal(n_tel, F.app.cycles);
	while (aalr_client_pop_event(&F.cl, &ev) == 0) {
		if (ev.kind == AALR_EV_REJECTED && ev.ref_seq == (uint64_t)row_seq)
			fail_msg("ROW refused: %s: %s (fault %s: %s; holds %.2f %.2f deg, at %d %d)",
				 ev.field, ev.reason, aalr_abi_fault_name(ctrl_fault(&F.app.ctrl)),
				 ctrl_fault_reason(&F.app.ctrl), F.app.ctrl.arm[0].hold_rel_deg,
				 F.app.ctrl.arm[1].hold_rel_deg, F.app.ctrl.arm[0].position_raw,
				 F.app.ctrl.arm[1].position_raw);
		if (ev.kind == AALR_EV_REJECTED && ev.ref_seq == (uint64_t)bad_seq) {
			rejected++;
			assert_string_equal(ev.field, "amplitude_deg");
		}
	}
	assert_true(gmax - gmin >= 40000);
	assert_true(gmin >= 115000 && gmax <= 245000);
	assert_int_equal(rejected, 1);
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_NONE);
}

static void the_split_cycle_allocates_nothing(void **state)
{
	(void)state;
	the_cycle_allocates_nothing();
}

static void the_blocking_cycle_allocates_nothing(void **state)
{
	(void)state;
	the_cycle_allocates_nothing();
}

/* Split mode has one request a period on the line: the periodic Hardware
 * Error Status read takes the slot instead of the status read, and the
 * same arm's Bus Watchdog the next one (alone: the addresses between are
 * undefined), so a servo hears at most one instruction a cycle (a blocking
 * read inside the step would be a second one, and a wait of a latency
 * timer). */
static void the_split_cycle_reads_hardware_error_status_in_its_slot(void **state)
{
	const uint32_t n = 400, every = F.app.ctrl.cfg.hw_error_read_every;
	uint64_t tx0[2], d[2];
	uint32_t hw_slots = 0, wd_slots = 0;

	(void)state;
	cycles(300);
	assert_true(every > 0 && n % every == 0);
	for (int i = 0; i < 2; i++)
		tx0[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->tx;
	for (uint32_t k = 0; k < n; k++) {
		bool hw_was = F.app.read_pending && F.app.read_slot == RTAPP_SLOT_HW;
		bool was_asked[2] = {F.app.asked[RTAPP_SLOT_HW][0], F.app.asked[RTAPP_SLOT_HW][1]};

		cycles(1);
		hw_slots += F.app.read_pending && F.app.read_slot == RTAPP_SLOT_HW;
		if (!(F.app.read_pending && F.app.read_slot == RTAPP_SLOT_WATCHDOG))
			continue;
		wd_slots++;
		/* the cycle after the arm's Hardware Error Status slot, for it */
		assert_true(hw_was);
		for (int i = 0; i < 2; i++)
			assert_int_equal(F.app.asked[RTAPP_SLOT_WATCHDOG][i], was_asked[i]);
	}
	/* one arm in turn every @every cycles, each in a slot of its own, and
	 * its Bus Watchdog in the next one */
	assert_int_equal(hw_slots, n / every);
	assert_int_equal(wd_slots, n / every);
	assert_int_equal(F.app.ctrl.arm[0].bus_watchdog, 50); /* watchdog_ms 1000 */
	assert_int_equal(F.app.ctrl.arm[1].bus_watchdog, 50);
	for (int i = 0; i < 2; i++) {
		d[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->tx - tx0[i];
		/* at most one instruction a cycle (fewer when a late servo
		 * was left out of a request, on a loaded machine) */
		if (!(d[i] <= n))
			fail_msg("ID %d heard %llu instructions in %u cycles", i + 1,
				 (unsigned long long)d[i], n);
	}
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_NONE);
}

/* The loop stalls past the servos' Bus Watchdog (100 ms here; the test
 * sleeps 300 ms between two cycles with torque on): each servo stops and
 * refuses goals, which a Sync Write never says; the watchdog's slot sees
 * the trip and SERVO_COMM latches, naming the servo whose slot came first,
 * instead of the loop rowing on with frozen arms; a reset re-arms them.
 * (A loaded machine that stalls this thread for 100 ms before the test's
 * own stall gives the same latch, earlier.) */
static void a_stall_past_the_bus_watchdog_latches_servo_comm_until_a_reset_rearms_it(void **state)
{
	struct aalr_abi_setpoint torque = {.kind = AALR_SP_TORQUE, .arm_mask = 3, .on = 1};
	const char *why;
	uint32_t k;
	unsigned calls = 0;

	(void)state;
	cycles(300);
	/* as a supervisor does: asked again while an arm stays off (a loaded
	 * machine's late replies fail a switch now and then) */
	for (k = 0; k < 10 && !torque_on_all() && ctrl_fault(&F.app.ctrl) == AALR_FAULT_NONE; k++) {
		assert_true(aalr_client_push(&F.cl, &torque) > 0);
		for (uint32_t j = 0; j < 200 && !torque_on_all(); j++)
			cycles(1);
	}
	assert_true(torque_on_all() || ctrl_fault(&F.app.ctrl) != AALR_FAULT_NONE);
	usleep(300 * 1000);
	/* every arm's slow read comes within n_arms * hw_error_read_every + 2 */
	for (k = 0; k < 400 && ctrl_fault(&F.app.ctrl) == AALR_FAULT_NONE; k++)
		cycles(1);
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_SERVO_COMM);
	why = ctrl_fault_reason(&F.app.ctrl);
	if (strcmp(why, "ID 1: Bus Watchdog tripped (reads -1): the servo takes no goal") != 0 &&
	    strcmp(why, "ID 2: Bus Watchdog tripped (reads -1): the servo takes no goal") != 0)
		fail_msg("reason '%s'", why);
	cycles(10);
	assert_false(F.app.ctrl.arm[0].torque_on || F.app.ctrl.arm[1].torque_on);
	assert_false(F.app.out.heater_on[0]);
	/* The reset re-arms both watchdogs (clear, then 5 units) and the next
	 * slot reads them back armed. (Torque on again is left out: with a
	 * 100 ms watchdog, a loaded machine's stall of this thread would trip
	 * it again.) */
	struct aalr_abi_setpoint reset = {.kind = AALR_SP_FAULT_RESET};

	/* (refused while a reply is missed that cycle: asked again); the
	 * re-arm's cycles allocate nothing either */
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	for (k = 0; k < 20 && ctrl_fault(&F.app.ctrl) != AALR_FAULT_NONE; k++) {
		assert_true(aalr_client_push(&F.cl, &reset) > 0);
		aalr_nomalloc_begin();
		cycles(5);
		calls += aalr_nomalloc_end();
	}
	assert_int_equal(calls, 0);
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_NONE);
	/* read back in the next slot, or (that reply missed) at the periodic
	 * reads after it */
	for (k = 0; k < 400 && !(F.app.ctrl.arm[0].bus_watchdog == 5 &&
				 F.app.ctrl.arm[1].bus_watchdog == 5); k++)
		cycles(1);
	assert_int_equal(F.app.ctrl.arm[0].bus_watchdog, 5);
	assert_int_equal(F.app.ctrl.arm[1].bus_watchdog, 5);
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_NONE);
}

/*
 * Torque on for the robot's four arms in one setpoint, split mode: no
 * cycle waits on the line for it. Counted as the bus counts the servos'
 * packets: in every cycle each servo sends at most one status (its slot's
 * reply, collected without a wait; a read or an acknowledged write inside
 * the step would be a second) and hears at most three instructions (the
 * goals' Sync Write, the Torque Enable Sync Write, the next slot's Sync
 * Read). Each arm's first goal with torque on is the present position of
 * the reply it was switched in, and the servo holds it (no jump).
 */
static void torque_on_for_four_arms_waits_on_no_transaction_in_the_step(void **state)
{
	struct aalr_abi_setpoint torque = {.kind = AALR_SP_TORQUE, .arm_mask = 0xF, .on = 1};
	uint64_t tx[4], rx[4];
	int32_t switched_at[4];
	bool switched[4] = {false};
	uint32_t k, max_step_ns = 0, attempts = 0;

	(void)state;
	cycles(300);
	for (int i = 0; i < 4; i++) {
		tx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->tx;
		rx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->rx;
	}
	for (k = 0; k < 1500; k++) {
		bool all = true;

		/* a switch that failed on a loaded machine's lost replies (an
		 * INFO, torque left off) is asked again, as a supervisor does */
		if (k % 300 == 0) {
			torque.arm_mask = 0;
			for (int i = 0; i < 4; i++)
				if (!F.app.ctrl.arm[i].torque_on)
					torque.arm_mask |= 1u << i;
			assert_true(aalr_client_push(&F.cl, &torque) > 0);
			attempts++;
		}

		cycles(1);
		max_step_ns = F.app.last_step_ns > max_step_ns ? F.app.last_step_ns : max_step_ns;
		for (int i = 0; i < 4; i++) {
			const struct dxl_servo_state *s = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1));

			if (!(s->rx - rx[i] <= 1 && s->tx - tx[i] <= 3))
				fail_msg("cycle %u: ID %d sent %llu status(es), heard %llu instructions",
					 k, i + 1, (unsigned long long)(s->rx - rx[i]),
					 (unsigned long long)(s->tx - tx[i]));
			tx[i] = s->tx;
			rx[i] = s->rx;
			if (F.app.out.arm[i].torque == CTRL_TORQUE_ON) {
				assert_true(F.app.out.arm[i].send_goal);
				assert_int_equal(F.app.out.arm[i].goal_raw, F.app.ctrl.arm[i].position_raw);
				switched_at[i] = F.app.out.arm[i].goal_raw;
				switched[i] = true;
			}
			all = all && F.app.ctrl.arm[i].torque_on;
		}
		if (all)
			break;
	}
	assert_true(k < 1500);
	cycles(100);
	print_message("torque on, 4 arms, split: %u cycles to all on (%u setpoint(s)), the longest "
		      "step %u us\n",
		      k + 1, attempts, max_step_ns / 1000);
	for (int i = 0; i < 4; i++) {
		assert_true(switched[i] && F.app.ctrl.arm[i].torque_on);
		assert_int_equal(F.app.ctrl.arm[i].goal_raw, switched_at[i]);
		/* the servo holds where it was switched on */
		assert_in_range(F.app.ctrl.arm[i].position_raw, switched_at[i] - 1, switched_at[i] + 1);
	}
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_NONE);
}

/*
 * Torque off for the four arms in one setpoint, split mode: one Sync Write
 * of Torque Enable 0, no acknowledgement waited for (a write per arm waited
 * for four, up to the reply deadline each: 9-15 ms steps after a fault on
 * a loaded machine, overruns of their own). In its cycle each servo sends
 * at most its slot's reply and hears at most the slot's Sync Read and the
 * Torque Enable Sync Write; then every servo's Torque Enable reads 0.
 */
static void torque_off_for_four_arms_is_one_sync_write_and_every_servo_takes_it(void **state)
{
	struct aalr_abi_setpoint torque = {.kind = AALR_SP_TORQUE, .arm_mask = 0xF, .on = 1};
	struct aalr_abi_setpoint off = {.kind = AALR_SP_TORQUE, .arm_mask = 0xF, .on = 0};
	uint64_t tx[4], rx[4];
	uint8_t v[4];
	int res[4];
	uint32_t k;

	(void)state;
	cycles(300);
	for (k = 0; k < 1500; k++) {
		bool all = true;

		if (k % 300 == 0) { /* asked again after a loaded machine's lost reply */
			torque.arm_mask = 0;
			for (int i = 0; i < 4; i++)
				if (!F.app.ctrl.arm[i].torque_on)
					torque.arm_mask |= 1u << i;
			assert_true(aalr_client_push(&F.cl, &torque) > 0);
		}
		cycles(1);
		for (int i = 0; i < 4; i++)
			all = all && F.app.ctrl.arm[i].torque_on;
		if (all)
			break;
	}
	assert_true(k < 1500);
	cycles(10);
	for (int i = 0; i < 4; i++) {
		tx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->tx;
		rx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->rx;
	}
	assert_true(aalr_client_push(&F.cl, &off) > 0);
	for (k = 0; k < 100 && F.app.out.arm[0].torque != CTRL_TORQUE_OFF; k++) {
		for (int i = 0; i < 4; i++) {
			tx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->tx;
			rx[i] = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1))->rx;
		}
		cycles(1);
	}
	assert_true(k < 100);
	for (int i = 0; i < 4; i++) {
		const struct dxl_servo_state *s = dxl_bus_servo(F.app.bus, (uint8_t)(i + 1));

		assert_int_equal(F.app.out.arm[i].torque, CTRL_TORQUE_OFF);
		assert_false(F.app.ctrl.arm[i].torque_on);
		if (!(s->rx - rx[i] <= 1 && s->tx - tx[i] <= 3))
			fail_msg("the torque-off cycle: ID %d sent %llu status(es), heard %llu "
				 "instructions",
				 i + 1, (unsigned long long)(s->rx - rx[i]),
				 (unsigned long long)(s->tx - tx[i]));
	}
	/* The servos' own word, outside the loop: its pending slot is taken
	 * first (this thread owns the bus; the loop runs no more). */
	if (dxl_bus_sync_read_pending(F.app.bus))
		(void)dxl_bus_sync_read_finish(F.app.bus, 0, F.app.rx, F.app.results);
	F.app.read_pending = false;
	/* a reply a loaded machine delays is asked again, a bounded number of times */
	bool read[4] = {false};
	uint32_t n_read = 0;

	for (k = 0; k < 50 && n_read < 4; k++) {
		(void)dxl_bus_sync_read(F.app.bus, DXL_ADDR_TORQUE_ENABLE, 1, F.cfg.servo_id, 4, v, res);
		for (int i = 0; i < 4; i++)
			if (res[i] == 0 && !read[i]) {
				assert_int_equal(v[i], 0);
				read[i] = true;
				n_read++;
			}
	}
	assert_int_equal(n_read, 4);
}

/* ... and a raised bit is seen through it: the Alert of servo 2's status
 * asks for the read, the slot carries it, the fault names the bit. */
static void a_hardware_error_is_read_in_the_split_slot_and_latched(void **state)
{
	char want[96];

	(void)state;
	cycles(300);
	assert_int_equal(ctrl_fault(&F.app.ctrl), AALR_FAULT_SERVO_HW_ERROR);
	snprintf(want, sizeof(want), "ID 2: hardware error bits 0x20 (%s",
		 dxl_hw_error_bit_name(5));
	if (strncmp(ctrl_fault_reason(&F.app.ctrl), want, strlen(want)) != 0)
		fail_msg("reason '%s', want '%s...'", ctrl_fault_reason(&F.app.ctrl), want);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(the_split_cycle_allocates_nothing, setup_split,
						teardown),
		cmocka_unit_test_setup_teardown(the_blocking_cycle_allocates_nothing, setup_blocking,
						teardown),
		cmocka_unit_test_setup_teardown(the_split_cycle_reads_hardware_error_status_in_its_slot,
						setup_split, teardown),
		cmocka_unit_test_setup_teardown(
			a_stall_past_the_bus_watchdog_latches_servo_comm_until_a_reset_rearms_it,
			setup_split_watchdog_100ms, teardown),
		cmocka_unit_test_setup_teardown(torque_on_for_four_arms_waits_on_no_transaction_in_the_step,
						setup_split_four, teardown),
		cmocka_unit_test_setup_teardown(
			torque_off_for_four_arms_is_one_sync_write_and_every_servo_takes_it,
			setup_split_four, teardown),
		cmocka_unit_test_setup_teardown(a_hardware_error_is_read_in_the_split_slot_and_latched,
						setup_split_overload, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

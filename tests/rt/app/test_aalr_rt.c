/* SPDX-License-Identifier: MIT */
/*
 * aalr-rt as a process: against aalr-dxl-sim (two XW540s on a pty), heater
 * value files and w1_slave files this test writes, a generated config and
 * the segment through shm/client, as the supervisor will drive it.
 * Correctness only (codes, bytes, counts), never timing: [rt]
 * allow_degraded = true, generous servo timeouts, every wait bounded.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "aalr_client.h"
#include "rt_proc.h"

#define N_ARMS 2
#define N_ZONES 2
/* The arms' limits as servo angles (zero 180, -65 .. 65 deg), in mdeg. */
#define LIMIT_LO_MDEG 115000
#define LIMIT_HI_MDEG 245000
#define MAX_EVENTS 4096

struct fx {
	char dir[48];
	char ini[96];
	char shm[48];
	char link[64];
	char heater[N_ZONES][96];
	struct sim_proc sim;
	struct rt_proc rt;
	struct aalr_client cl;
	bool attached;
	bool renew;
	struct timespec last_renew;
	uint32_t n_ev;
	struct aalr_abi_event ev[MAX_EVENTS];
	/* telemetry drained so far */
	uint64_t tel_n, tel_last_seq;
	bool tel_gap;
	int32_t goal_min[N_ARMS], goal_max[N_ARMS], pres_min[N_ARMS], pres_max[N_ARMS];
};

static struct fx F;
static int serial;

/* ---- files ---- */

static void write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	assert_non_null(f);
	fputs(text, f);
	assert_int_equal(fclose(f), 0);
}

static void read_file(const char *path, char *buf, size_t cap)
{
	FILE *f = fopen(path, "r");
	size_t n;

	buf[0] = '\0';
	if (!f)
		return;
	n = fread(buf, 1, cap - 1, f);
	buf[n] = '\0';
	fclose(f);
}

static void sensor_path(char *out, size_t cap, int zone)
{
	snprintf(out, cap, "%s/sys/bus/w1/devices/28-00000000000%d/w1_slave", F.dir, zone);
}

static void set_temp(int zone, int32_t temp_mC)
{
	char path[160], text[160], tmp[170];

	sensor_path(path, sizeof(path), zone);
	snprintf(text, sizeof(text),
		 "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n72 01 4b 46 7f ff 0e 10 57 t=%d\n",
		 (int)temp_mC);
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	write_file(tmp, text);
	assert_int_equal(rename(tmp, path), 0); /* the reader never sees half a file */
}

/* What a loaded 2-core CI machine needs in [rt] when a test is not about
 * overruns: the emulator is an ordinary process, and when it is starved the
 * replies come late for more than three periods in a row. */
#define LOAD_TOLERANT "overrun_fault_count = 1000\n"

/* The test's robot: two arms (IDs 1 and 2, the second mounted the other
 * way), two file-backed zones; @period_us, and @extra appended (more keys
 * of the last section, [shm], or whole sections). */
static void write_config(const char *path, uint32_t period_us, const char *zone_extra,
			 const char *rt_extra)
{
	char text[4096], s1[160], s2[160];

	sensor_path(s1, sizeof(s1), 1);
	sensor_path(s2, sizeof(s2), 2);
	snprintf(text, sizeof(text),
		 "[rt]\nperiod_us = %u\npriority = 80\ncpu = -1\nallow_degraded = true\n%s\n"
		 "[lease]\ntimeout_ms = 2000\n\n"
		 "[bus]\nport = %s\nbaud = 1000000\nservo_timeout_ms = 1000\nmargin_us = 20000\nwatchdog_ms = 1000\n\n"
		 "[arm.1]\nservo_id = 1\nmin_deg = -65\nmax_deg = 65\nzone = 1\n\n"
		 "[arm.2]\nservo_id = 2\ndirection = -1\nmin_deg = -65\nmax_deg = 65\nzone = 2\n\n"
		 "[zone.1]\nbackend = file\nvalue_file = %s\nsensor = ds18b20\nsensor_path = %s\n"
		 "sensor_period_ms = 100\nstale_ms = 5000\n%s\n"
		 "[zone.2]\nbackend = file\nvalue_file = %s\nsensor = ds18b20\nsensor_path = %s\n"
		 "sensor_period_ms = 100\nstale_ms = 5000\n%s\n"
		 "[shm]\nname = %s\n",
		 period_us, rt_extra ? rt_extra : LOAD_TOLERANT, F.link, F.heater[0], s1,
		 zone_extra ? zone_extra : "", F.heater[1], s2, zone_extra ? zone_extra : "", F.shm);
	write_file(path, text);
}

/* ---- fixture ---- */

static int setup(void **state)
{
	char path[160];

	(void)state;
	memset(&F, 0, sizeof(F));
	snprintf(F.dir, sizeof(F.dir), "/tmp/aalr-rt-test-%d-%d", (int)getpid(), serial++);
	snprintf(F.shm, sizeof(F.shm), "/aalr-rt-test-%d-%d", (int)getpid(), serial);
	snprintf(F.link, sizeof(F.link), "%s/dxl", F.dir);
	snprintf(F.ini, sizeof(F.ini), "%s/rt.ini", F.dir);
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.dir);
	if (mkdir(F.dir, 0700) != 0)
		return -1;
	for (int z = 1; z <= N_ZONES; z++) {
		snprintf(path, sizeof(path), "%s/sys/bus/w1/devices/28-00000000000%d", F.dir, z);
		char cmd[256];

		snprintf(cmd, sizeof(cmd), "mkdir -p %s", path);
		if (system(cmd) != 0)
			return -1;
		snprintf(F.heater[z - 1], sizeof(F.heater[0]), "%s/heater.%d", F.dir, z);
		set_temp(z, 25000);
	}
	for (int i = 0; i < N_ARMS; i++) {
		F.goal_min[i] = F.pres_min[i] = INT32_MAX;
		F.goal_max[i] = F.pres_max[i] = INT32_MIN;
	}
	memcpy(F.sim.link, F.link, sizeof(F.sim.link));
	if (sim_proc_start(&F.sim, "1,2", NULL) != 0)
		return -1;
	return rt_proc_place_servos(F.link, N_ARMS);
}

static int teardown(void **state)
{
	char cmd[128];

	(void)state;
	if (F.attached)
		aalr_client_close(&F.cl);
	F.attached = false;
	rt_proc_cleanup(&F.rt);
	sim_proc_cleanup(&F.sim);
	/* a controller killed after a failed assertion leaves its segment */
	snprintf(cmd, sizeof(cmd), "/dev/shm%s", F.shm);
	(void)unlink(cmd);
	snprintf(cmd, sizeof(cmd), "rm -rf %s", F.dir);
	(void)system(cmd);
	return 0;
}

static char *const *rt_argv(const char *ini)
{
	static char *argv[4];

	argv[0] = AALR_RT;
	argv[1] = "--config";
	argv[2] = (char *)ini;
	argv[3] = NULL;
	return argv;
}

static void start(unsigned roles)
{
	struct aalr_client_where w = {.name = F.shm};
	char err[256];

	if (rt_proc_start(&F.rt, rt_argv(F.ini)) != 0) {
		read_file(F.rt.err_path, err, sizeof(err));
		fail_msg("aalr-rt did not start: %s", err);
	}
	assert_int_equal(aalr_client_attach(&F.cl, &w, roles, err, sizeof(err)), 0);
	F.attached = true;
	F.renew = (roles & AALR_CLIENT_SETPOINTS) != 0;
}

/* ---- the supervisor's side ---- */

static void drain(void)
{
	struct aalr_abi_event ev;
	struct aalr_abi_telemetry t;

	if (F.renew) {
		struct timespec now;

		clock_gettime(CLOCK_MONOTONIC, &now);
		if (rt_proc__ms_since(&F.last_renew) >= 50) {
			assert_int_equal(aalr_client_renew_lease(&F.cl), 0);
			F.last_renew = now;
		}
	}
	if (F.cl.roles & AALR_CLIENT_EVENTS)
		while (aalr_client_pop_event(&F.cl, &ev) == 0)
			if (F.n_ev < MAX_EVENTS)
				F.ev[F.n_ev++] = ev;
	if (F.cl.roles & AALR_CLIENT_TELEMETRY)
		while (aalr_client_pop_telemetry(&F.cl, &t) == 0) {
			if (F.tel_n && t.seq != F.tel_last_seq + 1)
				F.tel_gap = true;
			F.tel_last_seq = t.seq;
			F.tel_n++;
			for (int i = 0; i < N_ARMS; i++) {
				const struct aalr_abi_arm_sample *a = &t.arms[i];

				if (!a->torque_on)
					continue;
				if (a->goal_mdeg < F.goal_min[i])
					F.goal_min[i] = a->goal_mdeg;
				if (a->goal_mdeg > F.goal_max[i])
					F.goal_max[i] = a->goal_mdeg;
				if (a->present_mdeg < F.pres_min[i])
					F.pres_min[i] = a->present_mdeg;
				if (a->present_mdeg > F.pres_max[i])
					F.pres_max[i] = a->present_mdeg;
			}
		}
}

static void status(struct aalr_abi_status *st)
{
	assert_int_equal(aalr_client_status(&F.cl, st), 0);
}

/* The state is @want; if not, say which fault and why, and the loop's counts. */
#define assert_state(st, want)                                                              \
	do {                                                                                \
		if ((st).state != (uint32_t)(want))                                         \
			fail_msg("state %s, want %s; fault %s: %s (cycles %llu, overruns %llu)", \
				 aalr_abi_state_name((st).state), aalr_abi_state_name(want), \
				 aalr_abi_fault_name((st).fault), (st).fault_reason,        \
				 (unsigned long long)(st).cycles,                           \
				 (unsigned long long)(st).overruns);                        \
	} while (0)

/* Drain and renew until @done (true) or @ms pass (false). */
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

static const struct aalr_abi_event *find_event(uint32_t kind, uint64_t ref_seq)
{
	for (uint32_t k = 0; k < F.n_ev; k++)
		if (F.ev[k].kind == kind && (ref_seq == 0 || F.ev[k].ref_seq == ref_seq))
			return &F.ev[k];
	return NULL;
}

struct ev_want {
	uint32_t kind;
	uint64_t ref_seq;
	uint32_t code;
};

static bool have_event(const void *arg)
{
	const struct ev_want *w = arg;

	for (uint32_t k = 0; k < F.n_ev; k++)
		if (F.ev[k].kind == w->kind && (!w->ref_seq || F.ev[k].ref_seq == w->ref_seq) &&
		    (!w->code || F.ev[k].code == w->code))
			return true;
	return false;
}

/* Push @sp and wait for its answer (ACCEPTED or REJECTED); that event. */
static const struct aalr_abi_event *push(struct aalr_abi_setpoint *sp)
{
	int64_t seq = aalr_client_push(&F.cl, sp);
	struct ev_want acc = {.kind = AALR_EV_ACCEPTED, .ref_seq = (uint64_t)seq};
	struct ev_want rej = {.kind = AALR_EV_REJECTED, .ref_seq = (uint64_t)seq};
	struct ev_want refused = {.kind = AALR_EV_RESET_REFUSED, .ref_seq = (uint64_t)seq};
	struct timespec t0;

	assert_true(seq > 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		drain();
		if (have_event(&acc))
			return find_event(AALR_EV_ACCEPTED, acc.ref_seq);
		if (have_event(&rej))
			return find_event(AALR_EV_REJECTED, rej.ref_seq);
		if (have_event(&refused))
			return find_event(AALR_EV_RESET_REFUSED, refused.ref_seq);
		assert_true(rt_proc__ms_since(&t0) < 10000);
		usleep(2000);
	}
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

/* As a supervisor does it: a switch whose replies a loaded machine lost
 * leaves the arm off (an INFO event), so it is asked again, a bounded
 * number of times. */
static void torque_on(void)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_TORQUE, .arm_mask = 3, .on = 1};

	for (int attempt = 0; attempt < 5; attempt++) {
		assert_int_equal(push(&sp)->kind, AALR_EV_ACCEPTED);
		if (pump_until(4000, all_torque, NULL))
			return;
	}
	fail_msg("torque still off after 5 attempts");
}

static bool segment_exists(void)
{
	char path[96];

	snprintf(path, sizeof(path), "/dev/shm%s", F.shm);
	return access(path, F_OK) == 0;
}

static bool heater_is(int zone, const char *want)
{
	char buf[16];

	read_file(F.heater[zone], buf, sizeof(buf));
	return !strcmp(buf, want);
}

static bool heaters_on(const void *arg)
{
	(void)arg;
	return heater_is(0, "1\n") && heater_is(1, "1\n");
}

static bool fault_is(const void *arg)
{
	struct aalr_abi_status st;

	return aalr_client_status(&F.cl, &st) == 0 && st.fault == *(const uint32_t *)arg;
}

static void heat(double target_c)
{
	struct aalr_abi_setpoint sp = {.kind = AALR_SP_HEAT, .zone_mask = 3, .on = 1,
				       .target_c = {target_c, target_c}};

	assert_int_equal(push(&sp)->kind, AALR_EV_ACCEPTED);
}

/* ---- tests ---- */

static void the_example_configs_pass_check(void **state)
{
	static const char *const files[] = {"aalr.ini", "sim.ini", "bench-rig.ini"};
	char path[256], out[160], err[160];

	(void)state;
	snprintf(out, sizeof(out), "%s/check.out", F.dir);
	snprintf(err, sizeof(err), "%s/check.err", F.dir);
	for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
		char *argv[] = {AALR_RT, "--check", path, NULL};
		char text[64];
		int st;

		snprintf(path, sizeof(path), "%s/%s", AALR_CONFIG_DIR, files[i]);
		st = rt_proc_run(argv, out, err, 20000);
		assert_true(WIFEXITED(st));
		assert_int_equal(WEXITSTATUS(st), 0);
		read_file(out, text, sizeof(text));
		assert_non_null(strstr(text, "effective configuration"));
	}
}

/* Each bad line refused with exit 2 and the loader's FILE:LINE line, for
 * --check and for a run, which then starts nothing (no segment). */
static void bad_config_lines_are_refused_naming_file_and_line(void **state)
{
	static const struct {
		const char *where;  /* "[rt]" section's extra line */
		const char *want;   /* after "FILE:" */
	} bad[] = {
		{"bogus = 1\n", "6: rt.bogus: "},
		{"period_us = 100\n", "6: rt.period_us: "},
		{"priority = 80\n", "6: rt.priority: "},
		{"overrun_fault_count = nan\n", "6: rt.overrun_fault_count: "},
	};
	char err[160], msg[512], want[256];

	(void)state;
	snprintf(err, sizeof(err), "%s/bad.err", F.dir);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		char *check[] = {AALR_RT, "--check", F.ini, NULL};
		char *run[] = {AALR_RT, "--config", F.ini, NULL};
		int st;

		write_config(F.ini, 2000, NULL, bad[i].where);
		snprintf(want, sizeof(want), "aalr-rt: %s:%s", F.ini, bad[i].want);
		st = rt_proc_run(check, NULL, err, 20000);
		assert_true(WIFEXITED(st));
		assert_int_equal(WEXITSTATUS(st), 2);
		read_file(err, msg, sizeof(msg));
		if (strncmp(msg, want, strlen(want)) != 0)
			fail_msg("case %zu: '%s', want '%s...'", i, msg, want);
		assert_non_null(strchr(msg, '\n'));
		assert_int_equal(strchr(msg, '\n')[1], '\0'); /* one line */
		st = rt_proc_run(run, NULL, err, 20000);
		assert_true(WIFEXITED(st));
		assert_int_equal(WEXITSTATUS(st), 2);
		read_file(err, msg, sizeof(msg));
		assert_int_equal(strncmp(msg, want, strlen(want)), 0);
		assert_false(segment_exists());
	}
}

static void a_started_controller_shows_idle_no_fault_and_its_arms(void **state)
{
	char *argv[] = {AALR_RT, "status", "--json", "--config", F.ini, NULL};
	char out[160], err[160], text[4096];
	struct aalr_abi_status st;
	int ws;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(0);
	status(&st);
	assert_int_equal(st.abi_version, AALR_ABI_VERSION);
	assert_int_equal(st.n_arms, N_ARMS);
	assert_int_equal(st.n_zones, N_ZONES);
	assert_int_equal(st.arms[0].servo_id, 1);
	assert_int_equal(st.arms[1].servo_id, 2);
	snprintf(out, sizeof(out), "%s/status.out", F.dir);
	snprintf(err, sizeof(err), "%s/status.err", F.dir);
	ws = rt_proc_run(argv, out, err, 20000);
	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 0);
	read_file(out, text, sizeof(text));
	if (!strstr(text, "{\"mode\":\"idle\",\"fault\":{\"code\":\"none\",\"code_num\":0,"
			  "\"reason\":\"\"}"))
		fail_msg("status --json: %s", text);
	assert_non_null(strstr(text, "\"arms\":[{\"servo_id\":1,\"goal_deg\":"));
	assert_non_null(strstr(text, "},{\"servo_id\":2,\"goal_deg\":"));
	assert_non_null(strstr(text, "\"heaters\":[{\"zone\":1,\"temp_c\":"));
	assert_non_null(strstr(text, "{\"zone\":2,\"temp_c\":"));
	assert_non_null(strstr(text, "\"loop\":{\"cycles\":"));
	assert_non_null(strstr(text, "\"wake_p99_us\":"));
	assert_non_null(strstr(text, "\"lease\":{\"age_ms\":"));
	assert_non_null(strstr(text, "\"telemetry\":{\"drops\":"));
	assert_non_null(strstr(text, "\"current_a\":"));
	assert_non_null(strstr(text, "\"hw_error\":0"));
	assert_non_null(strstr(text, "\"target_c\":"));
	assert_non_null(strstr(text, "\"duty\":"));
	assert_int_equal(strchr(text, '\n')[1], '\0'); /* one object, one line */
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

/* Real-time refused (no CAP_SYS_NICE, an rtprio limit of 0: util-linux's
 * prlimit and setpriv) and not allowed degraded: one line naming what was
 * refused and how to grant it, exit 1, no segment, the port free. */
static void without_real_time_it_refuses_with_one_line_and_leaves_nothing(void **state)
{
	char *argv[] = {"/usr/bin/prlimit", "--rtprio=0", "/usr/bin/setpriv",
			"--bounding-set=-sys_nice", AALR_RT, "--config", F.ini, NULL};
	char *again[] = {AALR_RT, "--check", F.ini, NULL};
	char err[160], msg[512], text[4096];
	FILE *f;
	size_t n;
	int ws;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	f = fopen(F.ini, "r");
	assert_non_null(f);
	n = fread(text, 1, sizeof(text) - 1, f);
	fclose(f);
	text[n] = '\0';
	char *deg = strstr(text, "allow_degraded = true\n"), edited[4200];

	assert_non_null(deg);
	snprintf(edited, sizeof(edited), "%.*sallow_degraded = false\n%s", (int)(deg - text), text,
		 deg + strlen("allow_degraded = true\n"));
	write_file(F.ini, edited);
	snprintf(err, sizeof(err), "%s/refused.err", F.dir);
	ws = rt_proc_run(again, NULL, err, 20000); /* the file itself is fine */
	assert_int_equal(WEXITSTATUS(ws), 0);
	ws = rt_proc_run(argv, NULL, err, 20000);
	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 1);
	read_file(err, msg, sizeof(msg));
	if (strncmp(msg, "aalr-rt: SCHED_FIFO priority 80 refused (", 41) != 0 ||
	    !strstr(msg, "allow degraded mode\n"))
		fail_msg("stderr: '%s'", msg);
	assert_int_equal(strchr(msg, '\n')[1], '\0'); /* one line */
	assert_false(segment_exists());
	/* nothing held: a controller allowed degraded starts on the same port */
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

static void status_says_not_running_when_there_is_no_segment(void **state)
{
	char *argv[] = {AALR_RT, "status", "--config", F.ini, NULL};
	char err[160], msg[256], want[160];
	int ws;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	snprintf(err, sizeof(err), "%s/status.err", F.dir);
	ws = rt_proc_run(argv, NULL, err, 20000);
	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 1);
	read_file(err, msg, sizeof(msg));
	snprintf(want, sizeof(want), "aalr-rt: aalr-rt is not running (no segment %s)\n", F.shm);
	assert_string_equal(msg, want);
}

static void torque_on_holds_where_the_arms_are_and_a_stroke_moves_them(void **state)
{
	struct aalr_abi_status before, st;
	struct aalr_abi_setpoint row = {.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = 1};
	const struct aalr_abi_event *ev;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY);
	assert_true(pump_until(10000, replies_in, NULL));
	status(&before);
	assert_state(before, AALR_STATE_IDLE);
	torque_on();
	pump(100);
	status(&st);
	assert_state(st, AALR_STATE_HOLD);
	for (int i = 0; i < N_ARMS; i++) {
		/* no jump: held within 1 deg of where it was, goal = present */
		assert_true(abs(st.arms[i].now.present_mdeg - before.arms[i].now.present_mdeg) <= 1000);
		assert_true(abs(st.arms[i].now.goal_mdeg - st.arms[i].now.present_mdeg) <= 1000);
		assert_true(F.goal_min[i] >= before.arms[i].now.present_mdeg - 1000);
		assert_true(F.goal_max[i] <= before.arms[i].now.present_mdeg + 1000);
	}
	ev = push(&row);
	if (ev->kind != AALR_EV_ACCEPTED)
		fail_msg("ROW refused: %s: %s (present %d, %d mdeg)", ev->field, ev->reason,
			 st.arms[0].now.present_mdeg, st.arms[1].now.present_mdeg);
	pump(2500);
	status(&st);
	assert_state(st, AALR_STATE_ROWING);
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	for (int i = 0; i < N_ARMS; i++) {
		/* a 60 deg stroke: goals sent across most of it, and the servo
		 * followed (its replies say so) */
		assert_true(F.goal_max[i] - F.goal_min[i] >= 40000);
		assert_true(F.pres_max[i] - F.pres_min[i] >= 30000);
		assert_true(F.goal_min[i] >= LIMIT_LO_MDEG && F.goal_max[i] <= LIMIT_HI_MDEG);
	}
	assert_false(F.tel_gap);
	/* SIGTERM: the stroke to its end, torque off, the segment removed */
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
	assert_false(segment_exists());
}

static void bad_setpoints_are_rejected_naming_the_field_and_nothing_leaves_the_limits(
	void **state)
{
	static const struct {
		struct aalr_abi_setpoint sp;
		const char *field;
		int check_reason;
	} bad[] = {
		{{.kind = AALR_SP_ROW, .amplitude_deg = 500, .freq_hz = 1}, "amplitude_deg", 0},
		{{.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = NAN}, "freq_hz", 1},
		{{.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = 1, .centre_deg = INFINITY},
		 "centre_deg", 1},
		{{.kind = AALR_SP_ROW, .amplitude_deg = 60, .freq_hz = 9}, "freq_hz", 0},
		{{.kind = AALR_SP_HEAT, .zone_mask = 1, .on = 1, .target_c = {NAN}}, "target_c[0]", 1},
		{{.kind = AALR_SP_HEAT, .zone_mask = 1, .on = 1, .target_c = {INFINITY}},
		 "target_c[0]", 1},
	};
	struct aalr_abi_status st;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY);
	assert_true(pump_until(10000, replies_in, NULL));
	torque_on();
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		struct aalr_abi_setpoint sp = bad[i].sp;
		const struct aalr_abi_event *ev = push(&sp);

		assert_int_equal(ev->kind, AALR_EV_REJECTED);
		if (strcmp(ev->field, bad[i].field) != 0)
			fail_msg("case %zu: field '%s', want '%s' (%s)", i, ev->field, bad[i].field,
				 ev->reason);
		assert_true(ev->reason[0] != '\0');
		if (bad[i].check_reason)
			assert_string_equal(ev->reason, "not a finite number");
	}
	pump(200);
	status(&st);
	assert_state(st, AALR_STATE_HOLD); /* nothing changed */
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	assert_int_equal(st.setpoints_rejected, sizeof(bad) / sizeof(bad[0]));
	for (int i = 0; i < N_ARMS; i++)
		assert_true(F.goal_min[i] >= LIMIT_LO_MDEG && F.goal_max[i] <= LIMIT_HI_MDEG &&
			    F.goal_max[i] - F.goal_min[i] <= 1000);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

/* The lease unrenewed: LEASE, heaters off; a reset is refused until it is
 * renewed again. Heating-failed is switched off (fail_ms at its maximum)
 * so that the sensor's flat 25 degC under full duty cannot fault first. */
static void a_lease_not_renewed_faults_and_turns_the_heaters_off(void **state)
{
	uint32_t lease = AALR_FAULT_LEASE;
	struct aalr_abi_setpoint reset = {.kind = AALR_SP_FAULT_RESET};
	struct ev_want fault_ev = {.kind = AALR_EV_FAULT, .code = AALR_FAULT_LEASE};
	struct aalr_abi_status st;
	const struct aalr_abi_event *ev;

	(void)state;
	write_config(F.ini, 2000, "fail_ms = 600000\n", NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS);
	pump(300); /* a first sensor sample */
	heat(40);
	assert_true(pump_until(10000, heaters_on, NULL));
	F.renew = false;
	assert_true(pump_until(10000, fault_is, &lease));
	assert_true(pump_until(10000, have_event, &fault_ev));
	pump(100);
	assert_true(heater_is(0, "0\n"));
	assert_true(heater_is(1, "0\n"));
	status(&st);
	assert_int_equal(st.state, AALR_STATE_FAULT);
	assert_true(st.fault_reason[0] != '\0');
	assert_true(st.lease_expired);
	assert_int_equal(st.zones[0].now.heater_on, 0);
	/* the cause persists: refused, naming it */
	ev = push(&reset);
	assert_int_equal(ev->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(ev->code, AALR_FAULT_LEASE);
	status(&st);
	assert_int_equal(st.fault, AALR_FAULT_LEASE);
	/* renewed again: the reset clears it, and the heaters stay off until
	 * asked again */
	F.renew = true;
	pump(300);
	ev = push(&reset);
	assert_int_equal(ev->kind, AALR_EV_ACCEPTED);
	pump(100);
	status(&st);
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	assert_true(heater_is(0, "0\n"));
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

static bool reset_accepted(const void *arg)
{
	struct aalr_abi_setpoint reset = {.kind = AALR_SP_FAULT_RESET};

	(void)arg;
	return push(&reset)->kind == AALR_EV_ACCEPTED;
}

/* The emulator stopped (SIGSTOP: it hears nothing, says nothing): the
 * SERVO_COMM fault with its reason, heaters off, the arms' torque dropped;
 * a reset is refused while it stays silent and taken once it answers. */
static void a_silent_bus_faults_servo_comm_and_drives_the_outputs_safe(void **state)
{
	uint32_t comm = AALR_FAULT_SERVO_COMM;
	struct aalr_abi_setpoint reset = {.kind = AALR_SP_FAULT_RESET};
	struct ev_want fault_ev = {.kind = AALR_EV_FAULT, .code = AALR_FAULT_SERVO_COMM};
	struct aalr_abi_status st;
	const struct aalr_abi_event *ev;

	(void)state;
	write_config(F.ini, 2000, "fail_ms = 600000\n", NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS);
	assert_true(pump_until(10000, replies_in, NULL));
	torque_on();
	heat(40);
	assert_true(pump_until(10000, heaters_on, NULL));
	assert_int_equal(kill(F.sim.pid, SIGSTOP), 0);
	assert_true(pump_until(10000, fault_is, &comm));
	assert_true(pump_until(10000, have_event, &fault_ev));
	pump(100);
	status(&st);
	assert_int_equal(st.state, AALR_STATE_FAULT);
	/* whichever arm's timeout ran out first names itself */
	assert_true(!strncmp(st.fault_reason, "ID 1: no good reply for ", 24) ||
		    !strncmp(st.fault_reason, "ID 2: no good reply for ", 24));
	assert_true(heater_is(0, "0\n") && heater_is(1, "0\n"));
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 0);
	ev = push(&reset);
	assert_int_equal(ev->kind, AALR_EV_RESET_REFUSED);
	assert_int_equal(ev->code, AALR_FAULT_SERVO_COMM);
	assert_int_equal(kill(F.sim.pid, SIGCONT), 0);
	/* The outage tripped the servos' watchdogs (torque was on): the reset
	 * re-arms them. Once in a dozen loaded runs the read-back found one
	 * at 0 (the arming write lost, see the report) and the fault latched
	 * again, fail-safe; a supervisor resets again, and so does this. */
	for (int attempt = 0; attempt < 3; attempt++) {
		assert_true(pump_until(10000, reset_accepted, NULL));
		pump(100);
		status(&st);
		if (st.fault == AALR_FAULT_NONE)
			break;
		print_message("reset %d: %s again: %s\n", attempt, aalr_abi_fault_name(st.fault),
			      st.fault_reason);
	}
	if (st.fault != AALR_FAULT_NONE)
		fail_msg("fault %s after the reset: %s", aalr_abi_fault_name(st.fault), st.fault_reason);
	for (int i = 0; i < N_ARMS; i++)
		assert_int_equal(st.arms[i].now.torque_on, 0); /* never on by itself */
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

static void sigterm_ends_with_exit_0_heaters_off_and_the_segment_gone(void **state)
{
	(void)state;
	write_config(F.ini, 2000, "fail_ms = 600000\n", NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS);
	pump(300);
	heat(40);
	assert_true(pump_until(10000, heaters_on, NULL));
	aalr_client_close(&F.cl);
	F.attached = false;
	assert_true(segment_exists());
	int ws = rt_proc_signal_stop(&F.rt, SIGTERM);

	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 0);
	assert_false(segment_exists());
	assert_true(heater_is(0, "0\n"));
	assert_true(heater_is(1, "0\n"));
}

static void a_second_controller_is_refused_and_the_first_runs_on(void **state)
{
	char *argv[] = {AALR_RT, "--config", F.ini, NULL};
	char err[160], msg[512], want[160];
	struct aalr_abi_status a, b;
	int ws;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(0);
	snprintf(err, sizeof(err), "%s/second.err", F.dir);
	ws = rt_proc_run(argv, NULL, err, 20000);
	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 1);
	read_file(err, msg, sizeof(msg));
	snprintf(want, sizeof(want), "aalr-rt: another aalr-rt holds %s (", F.shm);
	if (strncmp(msg, want, strlen(want)) != 0)
		fail_msg("'%s', want '%s...'", msg, want);
	assert_int_equal(strchr(msg, '\n')[1], '\0');
	status(&a);
	usleep(100000);
	status(&b);
	assert_true(b.cycles > a.cycles);
	if (b.fault != AALR_FAULT_NONE)
		fail_msg("fault %s: %s", aalr_abi_fault_name(b.fault), b.fault_reason);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

static void after_sigkill_a_restart_replaces_the_stale_segment(void **state)
{
	struct aalr_abi_status st;
	int ws;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(0);
	aalr_client_close(&F.cl);
	F.attached = false;
	ws = rt_proc_signal_stop(&F.rt, SIGKILL);
	assert_true(WIFSIGNALED(ws));
	assert_true(segment_exists()); /* left behind, stale */
	start(0);
	status(&st);
	assert_int_equal(st.fault, AALR_FAULT_NONE);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
	assert_false(segment_exists());
}

/* [shm] transport = sealed: the main thread hands the sealed segment to
 * each attacher over the socket; status reads it the same way. */
static void a_sealed_segment_is_handed_to_attachers_over_its_socket(void **state)
{
	char shm_extra[256], sock[96], out[160], err[160], text[4096];
	char *argv[] = {AALR_RT, "status", "--json", "--config", F.ini, NULL};
	struct aalr_client_where w = {.name = F.shm, .transport = AALR_SHM_SEALED,
				      .socket_path = sock};
	struct aalr_abi_status st;
	char why[256];
	int ws;

	(void)state;
	snprintf(sock, sizeof(sock), "%s/shm.sock", F.dir);
	snprintf(shm_extra, sizeof(shm_extra), "transport = sealed\nsocket = %s\n", sock);
	write_config(F.ini, 2000, NULL, NULL);
	{
		FILE *f = fopen(F.ini, "a");

		assert_non_null(f);
		fputs(shm_extra, f);
		assert_int_equal(fclose(f), 0);
	}
	if (rt_proc_start(&F.rt, rt_argv(F.ini)) != 0) {
		read_file(F.rt.err_path, why, sizeof(why));
		fail_msg("aalr-rt did not start: %s", why);
	}
	assert_false(segment_exists()); /* no name in /dev/shm */
	assert_int_equal(aalr_client_attach(&F.cl, &w, AALR_CLIENT_SETPOINTS, why, sizeof(why)), 0);
	F.attached = true;
	status(&st);
	assert_int_equal(st.n_arms, N_ARMS);
	snprintf(out, sizeof(out), "%s/status.out", F.dir);
	snprintf(err, sizeof(err), "%s/status.err", F.dir);
	ws = rt_proc_run(argv, out, err, 20000);
	assert_true(WIFEXITED(ws));
	assert_int_equal(WEXITSTATUS(ws), 0);
	read_file(out, text, sizeof(text));
	assert_non_null(strstr(text, "{\"mode\":\"idle\""));
	aalr_client_close(&F.cl);
	F.attached = false;
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
	assert_int_equal(access(sock, F_OK), -1); /* the socket removed */
}

static void a_reader_gets_every_telemetry_record_in_sequence(void **state)
{
	struct aalr_abi_status st;

	(void)state;
	write_config(F.ini, 2000, NULL, NULL);
	start(AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY);
	pump(3000);
	status(&st);
	assert_false(F.tel_gap);
	assert_true(F.tel_n >= 100);
	assert_int_equal(F.tel_last_seq, F.tel_n); /* from seq 1, none missed */
	assert_int_equal(st.telemetry_drops, 0);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

static bool ring_overfull(const void *arg)
{
	struct aalr_abi_status st;

	(void)arg;
	return aalr_client_status(&F.cl, &st) == 0 &&
	       st.cycles >= AALR_ABI_TELEMETRY_CAPACITY + 200;
}

/* Nobody drains: the ring keeps the first 32768 records, every later one
 * is a counted drop (in the same status block as the cycle count), and
 * the loop runs on. At 4 kHz (250 us) the ring fills in ~8 s. */
static void without_a_reader_telemetry_drops_are_counted_exactly(void **state)
{
	struct aalr_client logger;
	struct aalr_client_where w = {.name = F.shm};
	struct aalr_abi_status st, later;
	struct aalr_abi_telemetry t;
	char err[256];

	(void)state;
	write_config(F.ini, 250, NULL, "overrun_fault_count = 1000\n");
	start(0);
	assert_true(pump_until(90000, ring_overfull, NULL));
	status(&st);
	assert_int_equal(st.telemetry_drops, st.cycles - AALR_ABI_TELEMETRY_CAPACITY);
	usleep(50000);
	status(&later);
	assert_true(later.cycles > st.cycles); /* RT unaffected */
	assert_int_equal(later.telemetry_drops, later.cycles - AALR_ABI_TELEMETRY_CAPACITY);
	assert_int_equal(aalr_client_attach(&logger, &w, AALR_CLIENT_TELEMETRY, err, sizeof(err)), 0);
	for (uint64_t k = 1; k <= AALR_ABI_TELEMETRY_CAPACITY; k++) {
		assert_int_equal(aalr_client_pop_telemetry(&logger, &t), 0);
		if (t.seq != k)
			fail_msg("record %llu has seq %llu", (unsigned long long)k,
				 (unsigned long long)t.seq);
	}
	aalr_client_close(&logger);
	assert_int_equal(WEXITSTATUS(rt_proc_signal_stop(&F.rt, SIGTERM)), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(the_example_configs_pass_check, setup, teardown),
		cmocka_unit_test_setup_teardown(bad_config_lines_are_refused_naming_file_and_line,
						setup, teardown),
		cmocka_unit_test_setup_teardown(a_started_controller_shows_idle_no_fault_and_its_arms,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			without_real_time_it_refuses_with_one_line_and_leaves_nothing, setup, teardown),
		cmocka_unit_test_setup_teardown(status_says_not_running_when_there_is_no_segment,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			torque_on_holds_where_the_arms_are_and_a_stroke_moves_them, setup, teardown),
		cmocka_unit_test_setup_teardown(
			bad_setpoints_are_rejected_naming_the_field_and_nothing_leaves_the_limits,
			setup, teardown),
		cmocka_unit_test_setup_teardown(a_lease_not_renewed_faults_and_turns_the_heaters_off,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_silent_bus_faults_servo_comm_and_drives_the_outputs_safe, setup, teardown),
		cmocka_unit_test_setup_teardown(
			sigterm_ends_with_exit_0_heaters_off_and_the_segment_gone, setup, teardown),
		cmocka_unit_test_setup_teardown(a_second_controller_is_refused_and_the_first_runs_on,
						setup, teardown),
		cmocka_unit_test_setup_teardown(after_sigkill_a_restart_replaces_the_stale_segment,
						setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_sealed_segment_is_handed_to_attachers_over_its_socket, setup, teardown),
		cmocka_unit_test_setup_teardown(a_reader_gets_every_telemetry_record_in_sequence,
						setup, teardown),
		cmocka_unit_test_setup_teardown(without_a_reader_telemetry_drops_are_counted_exactly,
						setup, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

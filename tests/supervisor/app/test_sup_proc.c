/* SPDX-License-Identifier: MIT */
/*
 * aalr-supervisor as a process against aalr-rt driving aalr-sim (three
 * real processes on one per-test copy of config/sim.ini, as
 * tests/rt/app/test_rt_sim.c runs the two): the refusal without aalr-rt,
 * the lease it keeps, kill -9 and a restart, the script's refusals and
 * SIGTERM, and the run log it writes (runs_dir in the test's folder). The test reads RT's status read-only and the plant's truth from
 * the sim's segment; every wait is for a line or a state, bounded, in RT's
 * terms where it judges time.
 */
#include <dirent.h>
#include <inttypes.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <sys/mount.h>
#include <jansson.h>

#include "aalr_client.h"
#include "aalr_shm.h"
#include "aalr_sim_proc.h"
#include "aalr_status.h"
#include "aalr_sup_proc.h"
#include "aalr_stack.h"
#include "rt_proc.h"
#include "sim_truth.h"
#include "sup_socket.h"

#define WAIT_MS 30000
#define LEASE_MS 2000 /* the test's lease.timeout_ms */

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct aalr_sup_proc sup;
	struct aalr_client cl; /* read-only */
	bool attached;
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	char shm[64];
	char script[160];
	char runs[160];
	char sock[160];    /* the control socket */
	struct sup_sock_client *cli[2];
	char small[160];   /* a small tmpfs, mounted: unmounted at teardown */
	bool mounted;
};

static struct fx F;

/* ---- fixture ---- */

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

/* As test_rt_sim: room for a loaded 2-core machine (overruns, the lease,
 * the servo timeout); the joints start just under the melting point. */
static int setup(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	F.sup.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-sup-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	snprintf(F.sup.err_path, sizeof(F.sup.err_path), "%s/sup.err", F.sim.dir);
	snprintf(F.script, sizeof(F.script), "%s/e2e.lua", F.sim.dir);
	snprintf(F.runs, sizeof(F.runs), "%s/runs", F.sim.dir);
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	/* a stall past the Bus Watchdog latches SERVO_COMM (heaters off), as it
	 * must; a loaded machine stalls the sim past sim.ini's 100 ms */
	set("bus", "watchdog_ms", "1000");
	set("sim", "initial_c", "28");
	/* these scenarios are about the machine without the stiffness fixture
	 * (test_sup_e2e closes it and probes) */
	set("supervisor", "probe_on", "false");
	set("supervisor", "truth_shm", F.sim.truth_shm);
	set("supervisor", "runs_dir", F.runs);
	snprintf(F.sock, sizeof(F.sock), "%s/sup.sock", F.sim.dir);
	set("supervisor", "socket", F.sock);
	return 0;
}

static int teardown(void **state)
{
	char path[96];

	(void)state;
	for (int i = 0; i < 2; i++)
		sup_sock_client_close(F.cli[i]);
	aalr_sup_proc_cleanup(&F.sup);
	if (F.mounted)
		(void)umount2(F.small, MNT_DETACH);
	F.mounted = false;
	if (F.attached)
		aalr_client_close(&F.cl);
	F.attached = false;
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

/* aalr-sim, then aalr-rt (again on a start-up refusal of a starved sim, as
 * test_rt_sim does), then a read-only client. */
static void start_plant_and_rt(void)
{
	char *argv[] = {AALR_RT, "--config", F.sim.config, NULL};
	char *sim_extra[] = {"--priority", "70", NULL};
	struct aalr_client_where w = {.name = F.shm};
	char err[512];

	assert_int_equal(aalr_sim_proc_start(&F.sim, AALR_SIM, sim_extra), 0);
	attach_truth();
	if (aalr_stack_start_rt(&F.rt, argv, 5, err, sizeof(err)) != 0)
		fail_msg("aalr-rt did not start: %s", err);
	assert_int_equal(aalr_client_attach(&F.cl, &w, 0, err, sizeof(err)), 0);
	F.attached = true;
}

static void status(struct aalr_abi_status *st)
{
	struct timespec t0;
	int ret;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while ((ret = aalr_client_status(&F.cl, st)) == -EAGAIN && aalr_ms_since(&t0) < WAIT_MS)
		usleep(1000);
	assert_int_equal(ret, 0);
}

static void start_sup(const char *run)
{
	char *argv[] = {AALR_SUPERVISOR, "--config", F.sim.config, "--run", (char *)run,
			"--exit-after-run", NULL};
	char err[512];

	if (!run)
		argv[3] = NULL;
	assert_int_equal(aalr_sup_proc_start(&F.sup, argv), 0);
	if (aalr_sup_proc_await(&F.sup, "aalr-supervisor: ready: shm ", WAIT_MS) != 0) {
		aalr_stack_read_text(F.sup.err_path, err, sizeof(err));
		fail_msg("aalr-supervisor not ready: %s\n%s", err, F.sup.log);
	}
}

/* What RT says, for a failure's message. */
static void rt_says(char *buf, size_t len)
{
	struct aalr_abi_status st;

	buf[0] = '\0';
	if (F.attached && aalr_client_status(&F.cl, &st) == 0)
		snprintf(buf, len,
			 "RT: state %u fault %u (%s) torque %u%u%u%u applied %llu rejected %llu "
			 "last seq %llu lease age %u ms",
			 st.state, st.fault, st.fault_reason, st.arms[0].now.torque_on,
			 st.arms[1].now.torque_on, st.arms[2].now.torque_on, st.arms[3].now.torque_on,
			 (unsigned long long)st.setpoints_applied,
			 (unsigned long long)st.setpoints_rejected,
			 (unsigned long long)st.last_setpoint_seq, st.lease_age_ms);
}

static void await_line(const char *want)
{
	char rt[512];

	if (aalr_sup_proc_await(&F.sup, want, WAIT_MS) != 0) {
		rt_says(rt, sizeof(rt));
		fail_msg("no line '%s' from aalr-supervisor:\n%s%s", want, F.sup.log, rt);
	}
}

static void write_script(const char *text)
{
	FILE *f = fopen(F.script, "w");

	assert_non_null(f);
	assert_true(fputs(text, f) >= 0);
	assert_int_equal(fclose(f), 0);
}

/* ---- the run log ---- */

#define MAX_FOLDERS 8
#define SEQ_SPAN (1u << 21) /* 70 min at 500 Hz: more than any test runs */

static json_t *meta(const char *folder);
static json_int_t meta_int(json_t *m, const char *obj, const char *key);

/* The run folders under F.runs, oldest first by meta.json's start (names
 * made in one second sort by name, not by age); "latest" is the symlink. */
static int folders(char names[MAX_FOLDERS][128])
{
	DIR *d = opendir(F.runs);
	struct dirent *e;
	json_int_t start[MAX_FOLDERS];
	int n = 0;

	if (!d)
		return 0;
	while ((e = readdir(d)) && n < MAX_FOLDERS)
		if (e->d_name[0] != '.' && strcmp(e->d_name, "latest") != 0)
			snprintf(names[n++], 128, "%.127s", e->d_name);
	closedir(d);
	for (int i = 0; i < n; i++) {
		json_t *m = meta(names[i]);

		start[i] = meta_int(m, "start", "mono_ns");
		json_decref(m);
	}
	for (int i = 1; i < n; i++) /* insertion sort: a handful */
		for (int j = i; j > 0 && start[j] < start[j - 1]; j--) {
			char t[128];
			json_int_t ts = start[j];

			memcpy(t, names[j], sizeof(t));
			memcpy(names[j], names[j - 1], sizeof(t));
			memcpy(names[j - 1], t, sizeof(t));
			start[j] = start[j - 1];
			start[j - 1] = ts;
		}
	return n;
}

static char *slurp(const char *folder, const char *file)
{
	char path[400];
	FILE *f;
	char *buf;
	long n;

	snprintf(path, sizeof(path), "%s/%s/%s", F.runs, folder, file);
	f = fopen(path, "rb");
	if (!f)
		fail_msg("%s: %s", path, strerror(errno));
	assert_int_equal(fseek(f, 0, SEEK_END), 0);
	n = ftell(f);
	rewind(f);
	buf = malloc((size_t)n + 1);
	assert_non_null(buf);
	assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
	buf[n] = '\0';
	fclose(f);
	return buf;
}

/* telemetry.csv's rows: each seq counted in @seen (SEQ_SPAN), the row
 * count back, its first and last seq; the header checked. */
static uint64_t tel_rows(const char *folder, uint8_t *seen, uint64_t *first, uint64_t *last)
{
	char *csv = slurp(folder, "telemetry.csv"), *p = csv, *save = NULL, *line;
	uint64_t rows = 0;

	*first = *last = 0;
	assert_true(strncmp(csv, "seq,t_mono_s,", strlen("seq,t_mono_s,")) == 0);
	line = strtok_r(p, "\n", &save); /* the header */
	while ((line = strtok_r(NULL, "\n", &save))) {
		char *end;
		uint64_t s = strtoull(line, &end, 10);

		if (!(s > 0 && s < SEQ_SPAN && *end == ','))
			fail_msg("%s: a bad row: %.80s", folder, line);
		if (seen[s] < 255)
			seen[s]++;
		if (!*first)
			*first = s;
		*last = s;
		rows++;
	}
	free(csv);
	return rows;
}

static json_t *meta(const char *folder)
{
	char *text = slurp(folder, "meta.json");
	json_error_t je;
	json_t *m = json_loads(text, 0, &je);

	if (!m)
		fail_msg("%s/meta.json: %s at line %d", folder, je.text, je.line);
	free(text);
	return m;
}

static json_int_t meta_int(json_t *m, const char *obj, const char *key)
{
	json_t *v = json_object_get(obj ? json_object_get(m, obj) : m, key);

	if (!json_is_integer(v))
		fail_msg("meta.json: %s.%s is not an integer", obj ? obj : "", key);
	return json_integer_value(v);
}

static const char *meta_str(json_t *m, const char *key)
{
	json_t *v = json_object_get(m, key);

	return json_is_string(v) ? json_string_value(v) : "(not a string)";
}

/* RT's own clock, @cycles past now (RT judges time, not the test). */
static void rt_cycles(uint64_t cycles)
{
	struct aalr_abi_status st;
	struct timespec t0;
	uint64_t from;

	status(&st);
	from = st.cycles;
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(20000);
		status(&st);
	} while (st.cycles - from < cycles && aalr_ms_since(&t0) < 2 * WAIT_MS);
	assert_true(st.cycles - from >= cycles);
}

static void sup_stop(void)
{
	int rc;

	kill(F.sup.pid, SIGTERM);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	aalr_sup_proc_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	aalr_sup_proc_cleanup(&F.sup);
}

/* ---- tests ---- */

static void it_refuses_in_one_line_when_aalr_rt_is_not_running(void **state)
{
	char *argv[] = {AALR_SUPERVISOR, "--config", F.sim.config, NULL};
	char out_path[160], err[512], want[160], out[256];
	int st;

	(void)state;
	snprintf(out_path, sizeof(out_path), "%s/sup.out", F.sim.dir);
	st = rt_proc_run(argv, out_path, F.sup.err_path, WAIT_MS);
	assert_true(st != -1 && WIFEXITED(st));
	assert_int_equal(WEXITSTATUS(st), 1);
	aalr_stack_read_text(F.sup.err_path, err, sizeof(err));
	snprintf(want, sizeof(want), "aalr-supervisor: aalr-rt is not running (no segment %s)\n",
		 F.shm);
	assert_string_equal(err, want);
	aalr_stack_read_text(out_path, out, sizeof(out));
	assert_string_equal(out, "");
}

/* RT judges the lease on its own clock: watch it for three lease timeouts
 * of its time past the supervisor's readiness. */
static void it_keeps_the_lease_and_stops_cleanly_on_sigterm(void **state)
{
	struct aalr_abi_status st;
	int64_t t0;
	int rc;

	(void)state;
	start_plant_and_rt();
	start_sup(NULL);
	status(&st);
	t0 = st.now_mono_ns;
	do {
		usleep(20000);
		status(&st);
		assert_int_not_equal(st.fault, AALR_FAULT_LEASE);
		assert_int_equal(st.lease_expired, 0);
	} while (st.now_mono_ns - t0 < 3LL * LEASE_MS * 1000000);
	kill(F.sup.pid, SIGTERM);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	aalr_sup_proc_read_rest(&F.sup);
	assert_non_null(strstr(F.sup.log, "supervisor: signal Terminated: stopping"));
	/* RT's ring holds 65 s: nothing of this run is lost */
	assert_non_null(strstr(F.sup.log, " lost in 0 gap(s), 0 stale; "));
}

/* Heaters on (a script heats every 0.2 s, over the machine's heater off
 * on its way to AERIAL), then kill -9: RT latches LEASE and the heaters go
 * off. The script does not wait for a state: on a loaded machine a servo
 * reply lost in TORQUE on leaves that arm off (aalr-rt does not retry) and
 * the machine in TO_AERIAL.HOMING until its timeout. */
static void a_killed_supervisor_leaves_rt_in_lease_fault_and_a_restart_enters_fault(void **state)
{
	struct aalr_abi_status st;
	struct sim_truth t;
	struct timespec t0;
	uint32_t heating;
	int rc;

	(void)state;
	write_script("while true do\n"
		     "  heat('all', 40)\n"
		     "  mark('heating')\n"
		     "  wait(0.2)\n"
		     "end\n");
	start_plant_and_rt();
	start_sup(F.script);
	await_line("script: mark heating");
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(10000);
		truth(&t);
		heating = 0;
		for (uint32_t z = 0; z < t.n_zones; z++)
			heating += t.zone[z].heater_on;
	} while (heating == 0 && aalr_ms_since(&t0) < WAIT_MS);
	if (heating == 0) {
		char rt[512];

		rt_says(rt, sizeof(rt));
		fail_msg("no zone heats:\n%s%s", F.sup.log, rt);
	}
	kill(F.sup.pid, SIGKILL);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	assert_true(rc != -1 && WIFSIGNALED(rc));
	aalr_sup_proc_cleanup(&F.sup);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(20000);
		status(&st);
	} while (st.fault != AALR_FAULT_LEASE && aalr_ms_since(&t0) < WAIT_MS);
	assert_int_equal(st.fault, AALR_FAULT_LEASE);
	/* the outputs safe: no zone heats (sim truth, a step after RT's fault) */
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(10000);
		truth(&t);
		heating = 0;
		for (uint32_t z = 0; z < t.n_zones; z++)
			heating += t.zone[z].heater_on;
	} while (heating != 0 && aalr_ms_since(&t0) < WAIT_MS);
	assert_int_equal(heating, 0);
	/* a new supervisor reads the latched fault, enters FAULT, and runs no script */
	start_sup(NULL);
	assert_non_null(strstr(F.sup.log, "mode: START -> FAULT: RT reads fault lease latched"));
	kill(F.sup.pid, SIGTERM);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	aalr_sup_proc_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	assert_null(strstr(F.sup.log, "script: "));
}

/*
 * The end to end as far as the mode machine goes on this sim: from START it
 * takes the way to AERIAL, and with the probe off (this fixture's config)
 * joints it never saw melted cannot be proved frozen, so it never reaches
 * AERIAL, and mode("aquatic") is refused in TO_AERIAL: the script fails at
 * its line, in the script-abort safe state, and the run ends aborted (exit 1).
 */
/* The script's run got its own folder between two session ones, with its
 * end in meta.json and its lines in events.log. */
static void script_folder_says(const char *status, const char *reason)
{
	char names[MAX_FOLDERS][128], *events;
	int n = folders(names), k = -1;
	json_t *m, *r;

	for (int i = 0; i < n; i++)
		if (strstr(names[i], "-e2e.lua"))
			k = i;
	if (!(n == 3 && k == 1))
		fail_msg("want session, e2e.lua, session: %d folder(s), the script's at %d", n, k);
	m = meta(names[1]);
	assert_string_equal(meta_str(m, "status"), status);
	assert_string_equal(meta_str(m, "kind"), "script");
	r = json_object_get(m, "reason");
	if (!(json_is_string(r) && strstr(json_string_value(r), reason)))
		fail_msg("reason: want '%s'", reason);
	json_decref(m);
	events = slurp(names[1], "events.log");
	if (!strstr(events, " sup script: aborted: "))
		fail_msg("no abort in events.log:\n%s", events);
	free(events);
}

static void a_script_asking_aquatic_on_the_way_to_aerial_is_refused_at_its_line(void **state)
{
	int rc;

	(void)state;
	write_script("log('e2e')\n"
		     "mode('aquatic')\n"
		     "sweep{amplitude = {60, 80}, freq = {0.5, 0.8}, settle = 1, measure = 2}\n"
		     "mode('aerial')\n");
	start_plant_and_rt();
	start_sup(F.script);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	aalr_sup_proc_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 1);
	assert_non_null(strstr(F.sup.log, "script: log e2e\n"));
	assert_non_null(strstr(F.sup.log, "mode: refused: req-aquatic in TO_AERIAL."));
	assert_non_null(strstr(F.sup.log, "script: aborted: 0 trial(s), 2 request(s): e2e.lua:2: "
					  "mode: the transition to aquatic failed: Device or "
					  "resource busy\n"));
	assert_non_null(strstr(F.sup.log, "script: safe state: stop at a stroke end, every zone "
					  "off\n"));
	assert_null(strstr(F.sup.log, "trial: "));
	script_folder_says("aborted", "e2e.lua:2: mode: the transition to aquatic failed: Device or "
				      "resource busy");
}

static void sigterm_aborts_a_running_script_and_exits_0(void **state)
{
	int rc;

	(void)state;
	write_script("mark('waiting')\nwait(600)\n");
	start_plant_and_rt();
	start_sup(F.script);
	await_line("script: mark waiting");
	kill(F.sup.pid, SIGTERM);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	aalr_sup_proc_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	/* a signal is a stop, not the script's failure: exit 0 */
	assert_int_equal(WEXITSTATUS(rc), 0);
	assert_non_null(strstr(F.sup.log, "script: aborted: the supervisor was stopped\n"));
	assert_non_null(strstr(F.sup.log, "script: aborted: 0 trial(s), 1 request(s): the supervisor "
					  "was stopped\n"));
	assert_non_null(strstr(F.sup.log, "script: safe state: stop at a stroke end, every zone "
					  "off\n"));
	script_folder_says("aborted", "the supervisor was stopped");
}

static void the_session_folder_holds_every_cycle_the_transitions_and_a_parsable_meta_json(
	void **state)
{
	char names[MAX_FOLDERS][128], want[96];
	uint8_t *seen = calloc(SEQ_SPAN, 1);
	struct aalr_abi_status st;
	uint64_t rows, first, last;
	char *events;
	json_t *m;

	(void)state;
	assert_non_null(seen);
	start_plant_and_rt();
	start_sup(NULL);
	status(&st);
	rt_cycles(1000);
	sup_stop();
	assert_int_equal(folders(names), 1);
	snprintf(want, sizeof(want), "-%s", "session");
	assert_non_null(strstr(names[0], want));
	assert_int_equal(strlen(names[0]), strlen("20261216T230000Z-session"));
	rows = tel_rows(names[0], seen, &first, &last);
	/* one row per RT cycle, consecutive: every seq between once */
	assert_true(rows > 1000);
	assert_int_equal(last - first + 1, rows);
	for (uint64_t s = first; s <= last; s++)
		if (seen[s] != 1)
			fail_msg("seq %" PRIu64 " in %u rows", s, seen[s]);
	events = slurp(names[0], "events.log");
	if (!strstr(events, " sup mode: START -> "))
		fail_msg("no transition in events.log:\n%s", events);
	free(events);
	m = meta(names[0]);
	assert_true(strcmp(meta_str(m, "backend"), "io_uring") == 0 ||
		    strcmp(meta_str(m, "backend"), "pwrite") == 0);
	assert_string_equal(meta_str(m, "status"), "closed");
	assert_int_equal(meta_int(m, "telemetry", "records_lost"), 0);
	assert_int_equal(meta_int(m, "telemetry", "gaps"), 0);
	assert_int_equal(meta_int(m, "telemetry", "records_written"), (json_int_t)rows);
	assert_int_equal(meta_int(m, "telemetry", "seq_first"), (json_int_t)first);
	assert_int_equal(meta_int(m, "telemetry", "seq_last"), (json_int_t)last);
	assert_int_equal(meta_int(m, "rt", "instance"), st.started_mono_ns);
	assert_int_equal(meta_int(m, "rt", "period_ns"), st.period_ns);
	json_decref(m);
	assert_non_null(strstr(F.sup.log, " lost in 0 gap(s), 0 stale; "));
	assert_non_null(strstr(F.sup.log, "; log on: "));
	free(seen);
}

/* kill -9 mid-run and a restart: the dead one's folder and the new one
 * together hold every seq exactly once (the new logger resumes after the
 * last whole row the dead one wrote, in the same RT run). */
static void a_kill_9_and_a_restart_log_every_seq_exactly_once_over_both_folders(void **state)
{
	char names[MAX_FOLDERS][128];
	uint8_t *seen = calloc(SEQ_SPAN, 1);
	uint64_t first[2], last[2], rows = 0, lo, hi;
	int rc, n;
	json_t *m;

	(void)state;
	assert_non_null(seen);
	start_plant_and_rt();
	start_sup(NULL);
	rt_cycles(500);
	kill(F.sup.pid, SIGKILL);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	assert_true(rc != -1 && WIFSIGNALED(rc));
	aalr_sup_proc_cleanup(&F.sup);
	start_sup(NULL);
	rt_cycles(500);
	sup_stop();
	n = folders(names);
	assert_int_equal(n, 2);
	for (int i = 0; i < 2; i++)
		rows += tel_rows(names[i], seen, &first[i], &last[i]);
	lo = first[0];
	hi = last[1];
	assert_true(lo > 0 && hi > lo);
	assert_int_equal(hi - lo + 1, rows);
	for (uint64_t s = lo; s <= hi; s++)
		if (seen[s] != 1)
			fail_msg("seq %" PRIu64 " in %u rows (%s %" PRIu64 "..%" PRIu64 ", %s %" PRIu64
				 "..%" PRIu64 ")", s, seen[s], names[0], first[0], last[0], names[1],
				 first[1], last[1]);
	/* the dead one's marked so by the next; the next says where it resumed */
	m = meta(names[0]);
	assert_string_equal(meta_str(m, "status"), "aborted");
	json_decref(m);
	m = meta(names[1]);
	assert_int_equal(meta_int(m, "telemetry", "resumed_after_seq"), (json_int_t)last[0]);
	assert_int_equal(meta_int(m, "telemetry", "records_lost"), 0);
	assert_int_equal(meta_int(m, "telemetry", "gaps"), 0);
	json_decref(m);
	free(seen);
}

/* A full disk under the run folder: the logger stops, says so once, and
 * counts; the supervisor keeps the lease and stops cleanly. */
static void a_full_run_folder_stops_the_log_once_and_the_supervisor_keeps_the_lease(
	void **state)
{
	struct aalr_abi_status st;
	const char *line;

	(void)state;
	snprintf(F.small, sizeof(F.small), "%s/small", F.sim.dir);
	assert_int_equal(mkdir(F.small, 0755), 0);
	if (mount("tmpfs", F.small, "tmpfs", MS_NOSUID | MS_NODEV, "size=64k") != 0)
		skip(); /* not root: no private tmpfs here */
	F.mounted = true;
	set("supervisor", "runs_dir", F.small);
	start_plant_and_rt();
	start_sup(NULL);
	await_line("log: stopped: telemetry.csv: write: No space left on device; ");
	/* RT's lease, on its own clock, well past the stop */
	rt_cycles(1000);
	status(&st);
	assert_int_equal(st.lease_expired, 0);
	assert_int_not_equal(st.fault, AALR_FAULT_LEASE);
	sup_stop();
	/* said once; the last line counts what was not written */
	line = strstr(F.sup.log, "log: stopped: ");
	assert_non_null(line);
	assert_null(strstr(line + 1, "log: stopped: "));
	line = strstr(F.sup.log, "; log on: ");
	assert_non_null(line);
	{
		unsigned long long written = 0, lost = 0;

		assert_int_equal(sscanf(line, "; log on: %llu row(s) written, %llu lost", &written,
					&lost), 2);
		assert_true(written > 0);
		assert_true(lost > 0);
	}
	assert_non_null(strstr(F.sup.log, " lost in 0 gap(s), 0 stale; "));
}

/* ---- the control socket ---- */

static struct sup_sock_client *connect_sock(int i)
{
	char err[256] = "";

	if (sup_sock_client_open(&F.cli[i], F.sock, WAIT_MS, err, sizeof(err)) != 0)
		fail_msg("connect %s: %s", F.sock, err);
	return F.cli[i];
}

/* A call that must be refused with @code and a message starting @prefix. */
static void refused_with(struct sup_sock_client *c, const char *method, const char *params,
			 int code, const char *prefix)
{
	struct sup_rpc_error e = {0};
	json_t *p = params ? json_loads(params, 0, NULL) : NULL, *r = NULL;
	int rc = sup_sock_client_call(c, method, p, WAIT_MS, &r, &e);

	json_decref(p);
	json_decref(r);
	assert_int_equal(rc, -EREMOTEIO);
	assert_int_equal(e.code, code);
	if (strncmp(e.message, prefix, strlen(prefix)) != 0)
		fail_msg("%s %s: '%s', want '%s...'", method, params ? params : "", e.message,
			 prefix);
}

static json_t *call(struct sup_sock_client *c, const char *method, const char *params)
{
	struct sup_rpc_error e = {0};
	json_t *p = params ? json_loads(params, 0, NULL) : NULL, *r = NULL;
	int rc = sup_sock_client_call(c, method, p, WAIT_MS, &r, &e);

	json_decref(p);
	if (rc != 0)
		fail_msg("%s: %d %s", method, rc, e.message);
	return r;
}

static void the_control_socket_answers_status_and_refuses_bad_params_pushing_nothing(
	void **state)
{
	struct sup_sock_client *c;
	struct aalr_abi_status st;
	json_t *r, *msg = NULL;
	static const char nan_row[] = "{\"jsonrpc\":\"2.0\",\"id\":7,\"method\":\"row\","
				      "\"params\":{\"amplitude\":NaN,\"freq\":0.5}}\n";

	(void)state;
	start_plant_and_rt();
	start_sup(NULL);
	c = connect_sock(0);
	r = call(c, "status", NULL);
	assert_true(json_is_string(json_object_get(r, "mode")));
	assert_true(json_is_false(json_object_get(r, "script")));
	assert_true(json_is_object(json_object_get(r, "log")));
	json_decref(r);
	refused_with(c, "row", "{\"amplitude\": 500, \"freq\": 0.5}", SUP_RPC_INVALID_PARAMS,
		     "invalid params: amplitude: ");
	refused_with(c, "row", "{\"amplitude\": 60, \"freq\": \"fast\"}", SUP_RPC_INVALID_PARAMS,
		     "invalid params: freq: ");
	refused_with(c, "row", "{\"amplitude\": 60}", SUP_RPC_INVALID_PARAMS,
		     "invalid params: freq: ");
	refused_with(c, "row", "{\"amplitude\": 60, \"freq\": 0.5, \"speed\": 1}",
		     SUP_RPC_INVALID_PARAMS, "invalid params: speed: ");
	refused_with(c, "heat", "{\"zone\": 9, \"target_c\": 40}", SUP_RPC_INVALID_PARAMS,
		     "invalid params: zone: ");
	refused_with(c, "heat", "{\"zone\": \"all\", \"target_c\": 400}",
		     SUP_RPC_INVALID_PARAMS, "invalid params: target_c: ");
	refused_with(c, "mode", "{\"mode\": \"space\"}", SUP_RPC_INVALID_PARAMS,
		     "invalid params: mode: ");
	refused_with(c, "run", "{}", SUP_RPC_INVALID_PARAMS, "invalid params: path: ");
	refused_with(c, "abort", NULL, 1, "refused: abort: no script runs: ");
	refused_with(c, "fly", NULL, SUP_RPC_METHOD_NOT_FOUND, "method not found: ");
	/* NaN is not JSON: a parse error */
	assert_int_equal(sup_sock_client_send(c, nan_row, strlen(nan_row), WAIT_MS), 0);
	assert_int_equal(sup_sock_client_read(c, WAIT_MS, &msg), 0);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(msg, "error"), "code")),
			 SUP_RPC_PARSE_ERROR);
	json_decref(msg);
	/* nothing rows: no ROW reached RT */
	status(&st);
	assert_true(st.amplitude_deg == 0);
	assert_int_not_equal(st.state, AALR_STATE_ROWING);
	assert_null(strstr(F.sup.log, "script: "));
	r = call(c, "runs", NULL);
	assert_int_equal(json_array_size(json_object_get(r, "runs")), 1);
	json_decref(r);
	sup_stop();
}

/* A subscriber's notifications until one of @topic whose text has @want. */
static void await_notification(struct sup_sock_client *c, const char *want)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (aalr_ms_since(&t0) < WAIT_MS) {
		json_t *msg = NULL, *text;
		bool hit;

		if (sup_sock_client_read(c, 1000, &msg) != 0)
			continue;
		text = json_object_get(json_object_get(msg, "params"), "text");
		hit = json_is_string(json_object_get(msg, "method")) &&
		      strcmp(json_string_value(json_object_get(msg, "method")), "events") == 0 &&
		      json_is_string(text) && strstr(json_string_value(text), want);
		json_decref(msg);
		if (hit)
			return;
	}
	fail_msg("no events notification with '%s'", want);
}

static void a_script_runs_and_aborts_over_the_socket_and_a_subscriber_sees_it(void **state)
{
	struct sup_sock_client *c, *sub;
	json_t *r;

	(void)state;
	start_plant_and_rt();
	start_sup(NULL);
	sub = connect_sock(1);
	r = call(sub, "subscribe", "{\"topic\": \"events\"}");
	json_decref(r);
	c = connect_sock(0);
	r = call(c, "run", "{\"text\": \"mark('rpc')\\nwait(600)\\n\", \"name\": \"rpc.lua\"}");
	assert_true(json_is_true(json_object_get(r, "started")));
	json_decref(r);
	await_line("script: mark rpc");
	await_notification(sub, "script: mark rpc");
	refused_with(c, "run", "{\"text\": \"wait(1)\"}", 1, "refused: run: a script runs already");
	r = call(c, "abort", NULL);
	assert_true(json_is_true(json_object_get(r, "aborted")));
	json_decref(r);
	await_line("script: aborted: 0 trial(s), 1 request(s): aborted over the control socket");
	await_notification(sub, "script: safe state: stop at a stroke end");
	r = call(c, "status", NULL);
	assert_true(json_is_false(json_object_get(r, "script")));
	json_decref(r);
	sup_stop();
}

/* status carries what an operator watches, as RT's status block has it:
 * the loop's period, every zone's reading and target (a heat shows up
 * there once RT applied it), every arm, the stroke, and the machine's
 * melting targets. */
static void status_carries_rt_zones_arms_loop_stroke_and_the_melt_targets(void **state)
{
	struct sup_sock_client *c;
	struct aalr_abi_status st;
	struct timespec t0;
	json_t *r, *z = NULL;
	double target = 0;
	bool cooling;

	(void)state;
	start_plant_and_rt();
	start_sup(NULL);
	c = connect_sock(0);
	/* the way to AERIAL turns the heaters off on its way into COOLING:
	 * heat once it is there, so nothing undoes the target under test */
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(20000);
		r = call(c, "status", NULL);
		cooling = strcmp(json_string_value(json_object_get(r, "mode")), "to_aerial_cool") == 0;
		json_decref(r);
	} while (!cooling && aalr_ms_since(&t0) < WAIT_MS);
	assert_true(cooling);
	json_decref(call(c, "heat", "{\"zone\": 3, \"target_c\": 35}"));
	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		usleep(20000);
		r = call(c, "status", NULL);
		z = json_array_get(json_object_get(r, "zones"), 2);
		target = json_number_value(json_object_get(z, "target_c"));
		if (target != 35.0)
			json_decref(r);
	} while (target != 35.0 && aalr_ms_since(&t0) < WAIT_MS);
	assert_true(target == 35.0);
	status(&st);
	assert_int_equal(json_array_size(json_object_get(r, "zones")), st.n_zones);
	assert_int_equal(json_array_size(json_object_get(r, "arms")), st.n_arms);
	assert_int_equal(json_integer_value(json_object_get(z, "zone")), 3);
	assert_true(fabs(json_number_value(json_object_get(z, "temp_c")) -
			 st.zones[2].now.temp_mc / 1000.0) < 2.0);
	assert_int_equal(json_integer_value(json_object_get(json_object_get(r, "loop"),
							   "period_ns")),
			 st.period_ns);
	assert_string_equal(json_string_value(json_object_get(json_object_get(r, "loop"),
							      "fault_name")),
			    aalr_abi_fault_name(st.fault));
	assert_true(json_number_value(json_object_get(json_object_get(r, "stroke"),
						      "amplitude_deg")) == 0);
	assert_true(json_is_boolean(
		json_object_get(json_array_get(json_object_get(r, "arms"), 0), "torque_on")));
	assert_true(json_number_value(json_object_get(r, "melt_c")) == 29.76);
	assert_true(json_number_value(json_object_get(r, "melted_margin_k")) == 2.0);
	assert_true(json_number_value(json_object_get(r, "aquatic_target_c")) == 40.0);
	assert_int_equal(json_integer_value(json_object_get(r, "trials")), 0);
	json_decref(r);
	sup_stop();
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(it_refuses_in_one_line_when_aalr_rt_is_not_running,
						setup, teardown),
		cmocka_unit_test_setup_teardown(it_keeps_the_lease_and_stops_cleanly_on_sigterm, setup,
						teardown),
		cmocka_unit_test_setup_teardown(
			a_killed_supervisor_leaves_rt_in_lease_fault_and_a_restart_enters_fault, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_script_asking_aquatic_on_the_way_to_aerial_is_refused_at_its_line, setup,
			teardown),
		cmocka_unit_test_setup_teardown(sigterm_aborts_a_running_script_and_exits_0, setup,
						teardown),
		cmocka_unit_test_setup_teardown(
			the_session_folder_holds_every_cycle_the_transitions_and_a_parsable_meta_json,
			setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_kill_9_and_a_restart_log_every_seq_exactly_once_over_both_folders, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_full_run_folder_stops_the_log_once_and_the_supervisor_keeps_the_lease, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			the_control_socket_answers_status_and_refuses_bad_params_pushing_nothing,
			setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_script_runs_and_aborts_over_the_socket_and_a_subscriber_sees_it, setup,
			teardown),
		cmocka_unit_test_setup_teardown(
			status_carries_rt_zones_arms_loop_stroke_and_the_melt_targets, setup,
			teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

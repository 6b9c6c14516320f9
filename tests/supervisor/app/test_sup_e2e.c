/* SPDX-License-Identifier: MIT */
/*
 * The end to end, against the three real processes (aalr-sim,
 * aalr-rt, aalr-supervisor on one per-test copy of config/sim.ini, as
 * test_sup_proc runs them): a script takes the robot from AERIAL through
 * TO_AQUATIC (melting in air), a 2 x 2 sweep in the water, and back
 * through TO_AERIAL (stop, home, heater off, frozen in 5 degC water, the
 * stiffness probe reads rigid) to AERIAL, and there its own
 * probe_stiffness(); then trials.csv, telemetry.csv,
 * events.log and meta.json of its run folder are read back.
 *
 * This test is the orchestrator, the lab assistant the supervisor cannot
 * be: it works aalr-sim's FIFO on the supervisor's transition lines.
 *   start          [sim] clamp = true: the arms in the stiffness fixture,
 *                  so the START way to AERIAL's probe reads the solid
 *                  joints (initial_c 25: solid, and below modes'
 *                  freeze_below_c 26, so the probe is the evidence at
 *                  once; 29 would first cool ~106 s in air to get there)
 *   -> TO_AQUATIC  clamp off: the arms free for rowing; melting in air
 *   -> AQUATIC     medium water 20, and the supervisor's socket medium
 *                  "water" (RT's heater safety must know: in water the
 *                  joints cool while heated, a fall it trips on in air).
 *                  Not 5 degC yet: there
 *                  the heater at full power holds the cover at 10.3 degC,
 *                  and modes halts rowing at nucleation + margin (14.8
 *                  degC) ~30 s after, before a sweep of four trials ends
 *                  (the machine is right to; it is not this test's case)
 *   -> TO_AERIAL.COOLING  medium water 5, clamp on: the joints freeze
 *                  (fully melted gallium in 20 degC water would not), in
 *                  the fixture the probe needs
 *
 * Every wait is for a line, bounded (PHASE_MS; ctest's TIMEOUT above it
 * all); the phases' wall times are printed, not judged.
 */
#include <dirent.h>
#include <inttypes.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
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
#define PHASE_MS 400000 /* a melt or a freeze on a loaded machine, against a hang */

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct aalr_sup_proc sup;
	struct aalr_client cl; /* read-only: RT's words in a failure's message */
	bool attached;
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	char shm[64];
	char script[160];
	char runs[160];
	char sock[160];
	struct sup_sock_client *cli;
};

static struct fx F;

/* ---- fixture ---- */

static void set(const char *section, const char *key, const char *value)
{
	if (aalr_sim_proc_set(&F.sim, section, key, value) != 0)
		fail_msg("could not set %s.%s in %s", section, key, F.sim.config);
}

/* test_sup_proc's room for a loaded 2-core machine (overruns, the lease,
 * the servo timeout, the Bus Watchdog), and this test's plant. */
static int setup(void **state)
{
	(void)state;
	memset(&F, 0, sizeof(F));
	F.sim.out = -1;
	F.sup.out = -1;
	if (aalr_sim_proc_config(&F.sim, AALR_CONFIG_DIR "/sim.ini") != 0)
		return -1;
	snprintf(F.shm, sizeof(F.shm), "/aalr-e2e-%d-%.6s", (int)getpid(),
		 F.sim.dir + strlen("/tmp/aalr-sim-t-"));
	snprintf(F.rt.err_path, sizeof(F.rt.err_path), "%s/rt.err", F.sim.dir);
	snprintf(F.sup.err_path, sizeof(F.sup.err_path), "%s/sup.err", F.sim.dir);
	snprintf(F.script, sizeof(F.script), "%s/e2e.lua", F.sim.dir);
	snprintf(F.runs, sizeof(F.runs), "%s/runs", F.sim.dir);
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	set("bus", "watchdog_ms", "1000");
	set("sim", "initial_c", "25");
	set("sim", "medium", "air");
	set("sim", "ambient_c", "20");
	set("sim", "clamp", "true");
	set("supervisor", "probe_on", "true");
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
	sup_sock_client_close(F.cli);
	F.cli = NULL;
	aalr_sup_proc_cleanup(&F.sup);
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

static void rt_says(char *buf, size_t len)
{
	struct aalr_abi_status st;

	buf[0] = '\0';
	if (F.attached && aalr_client_status(&F.cl, &st) == 0)
		snprintf(buf, len, "RT: state %u fault %u (%s) zone temps %d %d %d %d mC",
			 st.state, st.fault, st.fault_reason, st.zones[0].now.temp_mc,
			 st.zones[1].now.temp_mc, st.zones[2].now.temp_mc, st.zones[3].now.temp_mc);
}

/* Every line the supervisor printed, one message each (cmocka's failure
 * message is too short for them). */
static void print_log(void)
{
	char *save = NULL, *copy = strdup(F.sup.log);

	for (char *l = copy ? strtok_r(copy, "\n", &save) : NULL; l; l = strtok_r(NULL, "\n", &save))
		print_message("sup: %s\n", l);
	free(copy);
}

/* The next line with @want, within @ms; its wall time since @t0 in s. */
static double await_line(const char *want, long ms, const struct timespec *t0)
{
	char rt[512];

	if (aalr_sup_proc_await(&F.sup, want, ms) != 0) {
		rt_says(rt, sizeof(rt));
		print_log();
		fail_msg("no line '%s' from aalr-supervisor; %s", want, rt);
	}
	return aalr_ms_since(t0) / 1000.0;
}

static void sim_command(const char *cmd)
{
	if (aalr_sim_proc_command(&F.sim, cmd) != 0)
		fail_msg("aalr-sim did not take '%s': %s", cmd, F.sim.line);
}

/* The supervisor told the medium over its control socket (RT's heater
 * safety judges the heat loss by it); a bad name refused first, as -32602. */
static void sup_medium(const char *medium, double ambient_c)
{
	struct sup_rpc_error e;
	json_t *params, *res = NULL;
	char err[256];
	int rc;

	if (!F.cli && sup_sock_client_open(&F.cli, F.sock, WAIT_MS, err, sizeof(err)) != 0)
		fail_msg("control socket %s: %s", F.sock, err);
	params = json_pack("{s:s}", "medium", "sea");
	rc = sup_sock_client_call(F.cli, "medium", params, WAIT_MS, &res, &e);
	json_decref(params);
	json_decref(res);
	res = NULL;
	assert_int_equal(rc, -EREMOTEIO);
	assert_int_equal(e.code, SUP_RPC_INVALID_PARAMS);
	params = json_pack("{s:s, s:f}", "medium", medium, "ambient_c", 80.0);
	rc = sup_sock_client_call(F.cli, "medium", params, WAIT_MS, &res, &e);
	json_decref(params);
	json_decref(res);
	res = NULL;
	assert_int_equal(rc, -EREMOTEIO);
	assert_int_equal(e.code, SUP_RPC_INVALID_PARAMS);
	params = json_pack("{s:s, s:f}", "medium", medium, "ambient_c", ambient_c);
	rc = sup_sock_client_call(F.cli, "medium", params, WAIT_MS, &res, &e);
	json_decref(params);
	if (rc != 0)
		fail_msg("medium %s: %d %s", medium, rc, rc == -EREMOTEIO ? e.message : "");
	assert_string_equal(json_string_value(json_object_get(res, "medium")), medium);
	assert_true(json_number_value(json_object_get(res, "ambient_c")) == ambient_c);
	json_decref(res);
}

static json_t *sup_status(void)
{
	struct sup_rpc_error e;
	json_t *res = NULL;
	char err[256];
	int rc;

	if (!F.cli && sup_sock_client_open(&F.cli, F.sock, WAIT_MS, err, sizeof(err)) != 0)
		fail_msg("control socket %s: %s", F.sock, err);
	rc = sup_sock_client_call(F.cli, "status", NULL, WAIT_MS, &res, &e);
	if (rc != 0)
		fail_msg("status: %d %s", rc, rc == -EREMOTEIO ? e.message : "");
	return res;
}

/* The thermal model's forecast of the melt, once the machine is melting:
 * a number of seconds (the model has a reading of every zone by then). */
static double melt_forecast_s(void)
{
	struct timespec t0;
	json_t *r, *v;
	double s = NAN;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	do {
		r = sup_status();
		v = json_object_get(r, "melt_left_s");
		if (json_is_number(v))
			s = json_number_value(v);
		json_decref(r);
	} while (!isfinite(s) && aalr_ms_since(&t0) < WAIT_MS && usleep(50000) == 0);
	if (!(s > 0))
		fail_msg("status: melt_left_s %g while melting", s);
	return s;
}

/* Right after the sweep's first trial: trial 1 of 4 done (2 or 3 on a slow
 * machine: the next ones take 4 s each), its time left, the next label. */
static void sweep_status_says_k_of_4(void)
{
	json_t *r = sup_status(), *sw = json_object_get(r, "sweep");
	long long done = json_integer_value(json_object_get(sw, "done"));
	double left = json_number_value(json_object_get(sw, "left_s"));

	if (!json_is_object(sw))
		fail_msg("status: no sweep while it runs");
	assert_int_equal(json_integer_value(json_object_get(sw, "total")), 4);
	assert_true(done >= 1 && done <= 3);
	assert_true(left > 0 && left <= 12);
	if (done == 1)
		assert_string_equal(json_string_value(json_object_get(sw, "label")), "a60 f0.8 x0 o0 r1");
	print_message("e2e: status sweep %lld/4, %.1f s left\n", done, left);
	json_decref(r);
}

static void write_script(const char *text)
{
	FILE *f = fopen(F.script, "w");

	assert_non_null(f);
	assert_true(fputs(text, f) >= 0);
	assert_int_equal(fclose(f), 0);
}

/* ---- the run folder ---- */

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

/* The script's folder's name (the one ending in -e2e.lua). */
static void script_folder(char *name, size_t len)
{
	DIR *d = opendir(F.runs);
	struct dirent *e;
	int n = 0;

	assert_non_null(d);
	while ((e = readdir(d)))
		if (strstr(e->d_name, "-e2e.lua")) {
			snprintf(name, len, "%s", e->d_name);
			n++;
		}
	closedir(d);
	assert_int_equal(n, 1);
}

/* Column @col (0-based) of a CSV line, as a number: NaN when empty or not one. */
static double csv_num(const char *line, int col)
{
	const char *p = line;
	char *end;
	double v;

	for (int i = 0; i < col; i++) {
		p = strchr(p, ',');
		if (!p)
			return NAN;
		p++;
	}
	if (*p == ',' || *p == '\0')
		return NAN;
	v = strtod(p, &end);
	return (*end == ',' || *end == '\0') ? v : NAN;
}

static int csv_col(const char *header, const char *name)
{
	const char *p = header;

	for (int i = 0; p; i++) {
		size_t n = strcspn(p, ",\n");

		if (n == strlen(name) && strncmp(p, name, n) == 0)
			return i;
		p = strchr(p, ',');
		if (p)
			p++;
	}
	fail_msg("no column %s", name);
	return -1;
}

/* trials.csv: exactly @want rows, each with finite true and predicted speeds. */
static void trials_have_speeds(const char *folder, int want)
{
	char *csv = slurp(folder, "trials.csv"), *save = NULL, *line;
	int truth_col, pred_col, rows = 0;

	line = strtok_r(csv, "\n", &save);
	assert_non_null(line);
	truth_col = csv_col(line, "speed_truth_mm_s");
	pred_col = csv_col(line, "speed_pred_mm_s");
	while ((line = strtok_r(NULL, "\n", &save))) {
		double t = csv_num(line, truth_col), p = csv_num(line, pred_col);

		if (!(isfinite(t) && isfinite(p)))
			fail_msg("trials.csv row %d without both speeds: %s", rows + 1, line);
		print_message("trial %d: truth %.1f mm/s, predicted %.1f mm/s\n", rows + 1, t, p);
		rows++;
	}
	free(csv);
	assert_int_equal(rows, want);
}

/* telemetry.csv: the header, then rows whose seqs follow one another. */
static uint64_t telemetry_is_consecutive(const char *folder)
{
	char *csv = slurp(folder, "telemetry.csv"), *save = NULL, *line;
	uint64_t rows = 0, prev = 0;

	assert_true(strncmp(csv, "seq,t_mono_s,", strlen("seq,t_mono_s,")) == 0);
	line = strtok_r(csv, "\n", &save);
	while ((line = strtok_r(NULL, "\n", &save))) {
		char *end;
		uint64_t s = strtoull(line, &end, 10);

		if (!(*end == ',' && s > 0 && (rows == 0 || s == prev + 1)))
			fail_msg("telemetry.csv row %" PRIu64 ": seq %" PRIu64 " after %" PRIu64,
				 rows + 1, s, prev);
		prev = s;
		rows++;
	}
	free(csv);
	assert_true(rows > 0);
	return rows;
}

static void events_say(const char *events, const char *want)
{
	if (!strstr(events, want))
		fail_msg("events.log has no '%s'", want);
}

/* meta.json's rt: aalr-rt's RT thread as the kernel has it. sim.ini asks
 * for SCHED_FIFO 80 on CPU 1; a run that did not get it says degraded. */
static void rt_report_is_the_kernels(const json_t *rt)
{
	const char *policy = json_string_value(json_object_get(rt, "policy"));
	const char *pre = json_string_value(json_object_get(rt, "preemption"));

	assert_non_null(policy);
	assert_non_null(pre);
	assert_non_null(json_string_value(json_object_get(rt, "kernel")));
	assert_non_null(json_string_value(json_object_get(rt, "affinity")));
	assert_true(json_integer_value(json_object_get(rt, "tid")) > 0);
	print_message("e2e: rt %s %d on CPU(s) %s, %s, degraded %d\n", policy,
		      (int)json_integer_value(json_object_get(rt, "priority")),
		      json_string_value(json_object_get(rt, "affinity")), pre,
		      json_is_true(json_object_get(rt, "degraded")));
	if (json_is_true(json_object_get(rt, "degraded")))
		return;
	assert_string_equal(policy, "SCHED_FIFO");
	assert_int_equal(json_integer_value(json_object_get(rt, "priority")), 80);
	assert_string_equal(json_string_value(json_object_get(rt, "affinity")), "1");
	assert_int_equal(json_integer_value(json_object_get(rt, "cpu")), 1);
}

/* ---- the test ---- */

static void a_script_melts_sweeps_in_the_water_freezes_and_the_probe_proves_it_aerial(
	void **state)
{
	char folder[256], *events;
	double t_aerial, t_melting, t_aquatic, t_cooling, t_probe, t_done, forecast;
	struct timespec t0;
	struct sim_truth t;
	uint64_t rows;
	json_t *m;
	json_error_t je;
	int rc;

	(void)state;
	write_script("mode('aerial')\n"
		     "mode('aquatic')\n"
		     "sweep{amplitude = {60, 80}, freq = {0.5, 0.8}, settle = 1, measure = 2, "
		     "rest = 1}\n"
		     "mode('aerial')\n"
		     "local k, rigid = probe_stiffness()\n"
		     "log(string.format('probe k %.3f rigid %s', k, tostring(rigid)))\n"
		     "log('e2e done')\n");
	start_plant_and_rt();
	{
		char *argv[] = {AALR_SUPERVISOR, "--config", F.sim.config, "--run", F.script,
				"--exit-after-run", NULL};
		char err[512];

		assert_int_equal(aalr_sup_proc_start(&F.sup, argv), 0);
		if (aalr_sup_proc_await(&F.sup, "aalr-supervisor: ready: shm ", WAIT_MS) != 0) {
			aalr_stack_read_text(F.sup.err_path, err, sizeof(err));
			fail_msg("aalr-supervisor not ready: %s\n%s", err, F.sup.log);
		}
	}
	clock_gettime(CLOCK_MONOTONIC, &t0);
	t_aerial = await_line("mode: TO_AERIAL.PROBING -> AERIAL", PHASE_MS, &t0);
	t_melting = await_line("-> TO_AQUATIC", PHASE_MS, &t0);
	sim_command("clamp off");
	forecast = melt_forecast_s();
	t_aquatic = await_line("TO_AQUATIC -> AQUATIC", PHASE_MS, &t0);
	sup_medium("water", 20.0);
	sim_command("medium water 20");
	(void)await_line(" sweep=1/4 ", PHASE_MS, &t0);
	sweep_status_says_k_of_4();
	t_cooling = await_line("-> TO_AERIAL.COOLING", PHASE_MS, &t0);
	sim_command("medium water 5");
	sim_command("clamp on");
	t_probe = await_line("-> TO_AERIAL.PROBING", PHASE_MS, &t0);
	(void)await_line("mode: TO_AERIAL.PROBING -> AERIAL", PHASE_MS, &t0);
	t_done = await_line("script: done: 4 trial(s)", PHASE_MS, &t0);
	print_message("e2e: AERIAL (probed) at %.0f s, TO_AQUATIC at %.0f s, AQUATIC at %.0f s "
		      "(melt %.0f s; the model forecast %.0f s to melted, then the dwell), sweep "
		      "until COOLING at %.0f s, frozen in 5 degC water at %.0f s (%.0f s), done at "
		      "%.0f s\n",
		      t_aerial, t_melting, t_aquatic, t_aquatic - t_melting, forecast, t_cooling, t_probe,
		      t_probe - t_cooling, t_done);
	rc = aalr_sup_proc_reap(&F.sup, WAIT_MS);
	aalr_sup_proc_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	assert_non_null(strstr(F.sup.log, "script: log e2e done\n"));
	/* the script's own probe, in AERIAL, of the same clamped solid joints */
	if (!strstr(F.sup.log, "script: log probe k 0.0") || !strstr(F.sup.log, " rigid true\n"))
		fail_msg("no rigid probe_stiffness() in the script's log");
	assert_non_null(strstr(F.sup.log, "probe: K_J (N m/rad): arm 1 "));
	assert_null(strstr(F.sup.log, "-> FAULT"));
	/* the plant agrees: every joint solid, in the cold water */
	truth(&t);
	assert_int_equal(t.medium, 1);
	assert_float_equal(t.ambient_c, 5.0, 0);
	for (uint32_t z = 0; z < t.n_zones; z++)
		assert_true(t.zone[z].liquid < 0.01);

	script_folder(folder, sizeof(folder));
	trials_have_speeds(folder, 4);
	rows = telemetry_is_consecutive(folder);
	print_message("e2e: %s: %" PRIu64 " telemetry rows, consecutive\n", folder, rows);
	events = slurp(folder, "events.log");
	events_say(events, "TO_AQUATIC -> AQUATIC");
	events_say(events, "AQUATIC -> TO_AERIAL.STOPPING");
	events_say(events, "TO_AERIAL.HOMING -> TO_AERIAL.COOLING");
	events_say(events, "TO_AERIAL.COOLING -> TO_AERIAL.PROBING");
	events_say(events, "probe: K_J (N m/rad): arm 1 ");
	events_say(events, "TO_AERIAL.PROBING -> AERIAL");
	free(events);
	{
		char *text = slurp(folder, "meta.json");

		m = json_loads(text, 0, &je);
		free(text);
	}
	if (!m)
		fail_msg("meta.json: %s at line %d", je.text, je.line);
	assert_string_equal(json_string_value(json_object_get(m, "kind")), "script");
	assert_string_equal(json_string_value(json_object_get(m, "status")), "ok");
	rt_report_is_the_kernels(json_object_get(m, "rt"));
	json_decref(m);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			a_script_melts_sweeps_in_the_water_freezes_and_the_probe_proves_it_aerial,
			setup, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

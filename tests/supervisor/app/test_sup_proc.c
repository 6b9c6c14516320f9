/* SPDX-License-Identifier: MIT */
/*
 * aalr-supervisor as a process against aalr-rt driving aalr-sim (three
 * real processes on one per-test copy of config/sim.ini, as
 * tests/rt/app/test_rt_sim.c runs the two): the refusal without aalr-rt,
 * the lease it keeps, kill -9 and a restart, the script's refusals and
 * SIGTERM. The test reads RT's status read-only and the plant's truth from
 * the sim's segment; every wait is for a line or a state, bounded, in RT's
 * terms where it judges time.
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
#include "rt_proc.h"
#include "sim_truth.h"

#define WAIT_MS 30000
#define LEASE_MS 2000 /* the test's lease.timeout_ms */

struct sup_proc {
	pid_t pid;
	int out;                /* its stdout, read end */
	char err_path[160];
	char log[65536];        /* every line read so far */
};

struct fx {
	struct aalr_sim_proc sim;
	struct rt_proc rt;
	struct sup_proc sup;
	struct aalr_client cl; /* read-only */
	bool attached;
	struct aalr_shm *truth_shm;
	struct aalr_status truth;
	char shm[64];
	char script[160];
};

static struct fx F;

/* ---- aalr-supervisor as a child ---- */

static int sup_start(struct sup_proc *s, char *const argv[])
{
	int out[2];
	pid_t parent = getpid();

	s->log[0] = '\0';
	if (pipe(out) != 0)
		return -1;
	s->pid = fork();
	if (s->pid == 0) {
		int e = open(s->err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent)
			_exit(125);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0)
			_exit(126);
		close(out[1]);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	s->out = out[0];
	return s->pid > 0 ? 0 : -1;
}

/* Lines until one contains @want (0) or EOF / the bound (-1); all kept in log. */
static int sup_await(struct sup_proc *s, const char *want, long ms)
{
	struct timespec t0;
	char line[1024];

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		long left = ms - aalr_ms_since(&t0);
		size_t n = strlen(s->log);

		if (left <= 0 || aalr_read_line(s->out, line, sizeof(line), left) != 0)
			return -1;
		snprintf(s->log + n, sizeof(s->log) - n, "%s\n", line);
		if (strstr(line, want))
			return 0;
	}
}

/* Its exit status within the bound, SIGKILL after it (-1). */
static int sup_reap(struct sup_proc *s, long ms)
{
	int status;

	if (s->pid <= 0)
		return -1;
	status = aalr_reap_within(s->pid, ms);
	if (status == -1) {
		kill(s->pid, SIGKILL);
		(void)aalr_reap_within(s->pid, 5000);
	}
	s->pid = 0;
	return status;
}

static void sup_cleanup(struct sup_proc *s)
{
	if (s->pid > 0) {
		kill(s->pid, SIGKILL);
		(void)aalr_reap_within(s->pid, 5000);
		s->pid = 0;
	}
	if (s->out >= 0)
		close(s->out);
	s->out = -1;
}

/* The rest of its stdout after it ended (EOF), into log. */
static void sup_read_rest(struct sup_proc *s)
{
	(void)sup_await(s, "\x01never", 5000);
}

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
	set("shm", "name", F.shm);
	set("rt", "overrun_fault_count", "1000");
	set("lease", "timeout_ms", "2000");
	set("bus", "servo_timeout_ms", "1000");
	set("sim", "initial_c", "28");
	set("supervisor", "truth_shm", F.sim.truth_shm);
	return 0;
}

static int teardown(void **state)
{
	char path[96];

	(void)state;
	sup_cleanup(&F.sup);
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

static void read_text(const char *path, char *buf, size_t cap)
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

static void attach_truth(void)
{
	const struct aalr_shm_region_spec spec = {
		.id = SIM_TRUTH_REGION_ID, .kind = AALR_SHM_KIND_STATUS,
		.size = aalr_status_footprint(sizeof(struct sim_truth)),
	};
	const struct aalr_shm_config cfg = {.name = F.sim.truth_shm, .regions = &spec,
					    .n_regions = 1};
	char err[256] = "";
	size_t size;
	void *mem;

	if (aalr_shm_attach(&F.truth_shm, &cfg, AALR_SHM_READ_ONLY, err, sizeof(err)) != 0)
		fail_msg("truth: %s", err);
	mem = aalr_shm_region(F.truth_shm, SIM_TRUTH_REGION_ID, &size);
	assert_non_null(mem);
	assert_int_equal(aalr_status_attach(&F.truth, mem, size, sizeof(struct sim_truth)), 0);
}

static void truth(struct sim_truth *t)
{
	struct timespec t0;
	int ret;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while ((ret = aalr_status_read(&F.truth, t, 0, NULL)) == -EAGAIN &&
	       aalr_ms_since(&t0) < WAIT_MS)
		usleep(1000);
	assert_int_equal(ret, 0);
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
	for (int attempt = 0;; attempt++) {
		if (rt_proc_start(&F.rt, argv) == 0)
			break;
		read_text(F.rt.err_path, err, sizeof(err));
		if (attempt == 4 ||
		    !(strstr(err, " did not answer") || strstr(err, ": Connection timed out")))
			fail_msg("aalr-rt did not start: %s", err);
		print_message("aalr-rt refused to start, again: %s", err);
	}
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
	assert_int_equal(sup_start(&F.sup, argv), 0);
	if (sup_await(&F.sup, "aalr-supervisor: ready: shm ", WAIT_MS) != 0) {
		read_text(F.sup.err_path, err, sizeof(err));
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

	if (sup_await(&F.sup, want, WAIT_MS) != 0) {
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
	read_text(F.sup.err_path, err, sizeof(err));
	snprintf(want, sizeof(want), "aalr-supervisor: aalr-rt is not running (no segment %s)\n",
		 F.shm);
	assert_string_equal(err, want);
	read_text(out_path, out, sizeof(out));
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
	rc = sup_reap(&F.sup, WAIT_MS);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	sup_read_rest(&F.sup);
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
	if (heating == 0)
		fail_msg("no zone heats:\n%s", F.sup.log);
	kill(F.sup.pid, SIGKILL);
	rc = sup_reap(&F.sup, WAIT_MS);
	assert_true(rc != -1 && WIFSIGNALED(rc));
	sup_cleanup(&F.sup);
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
	rc = sup_reap(&F.sup, WAIT_MS);
	sup_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	assert_int_equal(WEXITSTATUS(rc), 0);
	assert_null(strstr(F.sup.log, "script: "));
}

/*
 * The end to end as far as the mode machine goes on this sim: from START it
 * takes the way to AERIAL, and with the probe off (no supervisor/probe yet)
 * joints it never saw melted cannot be proved frozen, so it never reaches
 * AERIAL, and mode("aquatic") is refused in TO_AERIAL: the script fails at
 * its line, in the script-abort safe state, and the run ends aborted (exit 1).
 */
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
	rc = sup_reap(&F.sup, WAIT_MS);
	sup_read_rest(&F.sup);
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
	rc = sup_reap(&F.sup, WAIT_MS);
	sup_read_rest(&F.sup);
	assert_true(rc != -1 && WIFEXITED(rc));
	/* a signal is a stop, not the script's failure: exit 0 */
	assert_int_equal(WEXITSTATUS(rc), 0);
	assert_non_null(strstr(F.sup.log, "script: aborted: the supervisor was stopped\n"));
	assert_non_null(strstr(F.sup.log, "script: aborted: 0 trial(s), 1 request(s): the supervisor "
					  "was stopped\n"));
	assert_non_null(strstr(F.sup.log, "script: safe state: stop at a stroke end, every zone "
					  "off\n"));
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
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

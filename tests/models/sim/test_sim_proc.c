/* SPDX-License-Identifier: MIT */
/*
 * aalr-sim as a process, through the robot's interfaces only: drivers/dxl's
 * bus on its pty link, drivers/tsens's reader on its w1_slave files,
 * drivers/heater on its value files, its command FIFO, and its ground truth
 * read from shared memory.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_shm.h"
#include "aalr_sim_proc.h"
#include "aalr_status.h"
#include "dxl.h"
#include "dxl_proto.h"
#include "heater.h"
#include "sim_truth.h"
#include "tsens.h"

#define XW540_T140_MODEL 1180
/* Bounds for what the plant does in its own time on a loaded machine. */
#define WAIT_MS 20000
#define BUS_MARGIN_US 500000

struct rig {
	struct aalr_sim_proc sim;
	struct dxl_bus *bus;
	struct aalr_shm *shm;
	struct aalr_status truth;
	struct heater *heater;
};

static struct rig rig;

static int fresh(void **state)
{
	(void)state;
	memset(&rig, 0, sizeof(rig));
	rig.sim.out = -1;
	return 0;
}

static int cleanup(void **state)
{
	(void)state;
	heater_close(rig.heater);
	dxl_bus_close(rig.bus);
	aalr_shm_close(rig.shm);
	aalr_sim_proc_cleanup(&rig.sim);
	memset(&rig, 0, sizeof(rig));
	rig.sim.out = -1;
	return 0;
}

static long ms_since(const struct timespec *t0)
{
	return aalr_sim_proc__ms_since(t0);
}

static void start(char *const extra[])
{
	assert_int_equal(aalr_sim_proc_config(&rig.sim, AALR_CONFIG_DIR "/sim.ini"), 0);
	assert_int_equal(aalr_sim_proc_start(&rig.sim, AALR_SIM, extra), 0);
}

static void open_bus(void)
{
	char link[96], err[256];
	struct dxl_link_config cfg = {.baud = 4000000}; /* sim.ini's bus.baud */

	snprintf(link, sizeof(link), "%s/dxl", rig.sim.dir);
	cfg.path = link;
	assert_int_equal(dxl_bus_open(&rig.bus, &cfg, NULL, err, sizeof(err)), 0);
	/* The simulator is a normal process on a loaded machine: a reply may
	 * be late by whole scheduler slices, so answers are checked, not their
	 * timing (that is the benchmark's). The servos' factory return delay. */
	dxl_bus_set_timing(rig.bus, 500, BUS_MARGIN_US);
}

static void attach_truth(void)
{
	const struct aalr_shm_region_spec spec = {
		.id = SIM_TRUTH_REGION_ID, .kind = AALR_SHM_KIND_STATUS,
		.size = aalr_status_footprint(sizeof(struct sim_truth)),
	};
	const struct aalr_shm_config cfg = {.name = rig.sim.truth_shm, .regions = &spec,
					    .n_regions = 1};
	char err[256] = "";
	size_t size;
	void *mem;

	if (aalr_shm_attach(&rig.shm, &cfg, AALR_SHM_READ_ONLY, err, sizeof(err)) != 0)
		fail_msg("truth: %s", err);
	mem = aalr_shm_region(rig.shm, SIM_TRUTH_REGION_ID, &size);
	assert_non_null(mem);
	assert_int_equal(aalr_status_attach(&rig.truth, mem, size, sizeof(struct sim_truth)), 0);
}

/* The latest truth. A writer preempted in the middle of its write (a
 * loaded machine) makes a read give up with -EAGAIN: try again, bounded. */
static void truth(struct sim_truth *t)
{
	struct timespec t0;
	int ret;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	while ((ret = aalr_status_read(&rig.truth, t, 0, NULL)) == -EAGAIN && ms_since(&t0) < WAIT_MS)
		usleep(1000);
	assert_int_equal(ret, 0);
	assert_int_equal(t->version, SIM_TRUTH_VERSION);
}

static void the_simulator_serves_four_servos_and_its_sensor_files(void **state)
{
	struct tsens_config tc = {.kind = TSENS_DS18B20, .w1_id = "28-000000000001",
				  .min_mC = -55000, .max_mC = 125000};
	char root[96];
	struct sim_truth t;
	struct timespec ts;
	int32_t mC = 0;

	(void)state;
	start(NULL);
	assert_non_null(strstr(rig.sim.line, "4 servo(s) on /dev/pts/"));
	assert_non_null(strstr(rig.sim.line, ", 4 zone(s) in /tmp/aalr-sim-t-"));
	open_bus();
	for (uint8_t id = 1; id <= 4; id++) {
		uint16_t model = 0;

		assert_int_equal(dxl_bus_ping(rig.bus, id, &model, NULL), 0);
		assert_int_equal(model, XW540_T140_MODEL);
	}
	snprintf(root, sizeof(root), "%s/sys", rig.sim.dir);
	tc.root = root;
	assert_int_equal(tsens_read(&tc, &mC), TSENS_OK);
	assert_int_equal(mC, 20000); /* sim.initial_c, the cover's sensor */
	attach_truth();
	clock_gettime(CLOCK_MONOTONIC, &ts);
	do { /* the bus counts after the replies left, the truth follows a step later */
		truth(&t);
	} while (t.bus_replies < 4 && ms_since(&ts) < WAIT_MS && usleep(2000) == 0);
	assert_int_equal(t.n_arms, 4);
	assert_int_equal(t.n_zones, 4);
	assert_int_equal(t.pid, rig.sim.pid);
	assert_true(t.steps > 0);
	assert_int_equal(t.arm[1].servo_id, 2);
	assert_int_equal(t.arm[1].direction, -1);
	assert_true(t.arm[0].servo_deg > 179.9 && t.arm[0].servo_deg < 180.1);
	assert_true(t.bus_replies >= 4);
}

/* A heater the controller's driver switches on heats that joint only; when
 * its writer is SIGKILLed, its "1" stays in the file and the heat stops. */
static void a_heater_heats_its_joint_until_its_writer_dies(void **state)
{
	struct heater_config hc = {.backend = HEATER_FILE};
	struct sim_truth t0, t;
	struct timespec ts;
	char path[96], err[160];
	int status = 0;
	pid_t pid;

	(void)state;
	start(NULL);
	attach_truth();
	snprintf(path, sizeof(path), "%s/heater.1", rig.sim.dir);
	hc.path = path;
	truth(&t0);
	assert_int_equal(t0.zone[0].heater_on, 0);
	assert_int_equal(heater_open(&rig.heater, &hc, err, sizeof(err)), 0);
	assert_int_equal(heater_set(rig.heater, true), 0);
	clock_gettime(CLOCK_MONOTONIC, &ts);
	do {
		usleep(10000);
		truth(&t);
	} while (!(t.zone[0].heater_c > t0.zone[0].heater_c + 0.5) && ms_since(&ts) < WAIT_MS);
	assert_true(t.zone[0].heater_c > t0.zone[0].heater_c + 0.5);
	assert_int_equal(t.zone[0].heater_on, 1);
	assert_int_equal(t.zone[0].writer_alive, 1);
	assert_int_equal(t.zone[1].heater_on, 0);
	assert_true(t.zone[1].heater_c < 20.001);
	heater_close(rig.heater);
	rig.heater = NULL;

	/* the same from a writer that is killed */
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		struct heater *h;

		prctl(PR_SET_PDEATHSIG, SIGKILL);
		alarm(60);
		if (heater_open(&h, &hc, err, sizeof(err)) != 0 || heater_set(h, true) != 0)
			_exit(1);
		for (;;)
			pause();
	}
	clock_gettime(CLOCK_MONOTONIC, &ts);
	do {
		usleep(5000);
		truth(&t);
	} while (!t.zone[0].heater_on && ms_since(&ts) < WAIT_MS);
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	assert_int_equal(t.zone[0].heater_on, 1);
	clock_gettime(CLOCK_MONOTONIC, &ts);
	do {
		usleep(5000);
		truth(&t);
	} while (t.zone[0].heater_on && ms_since(&ts) < WAIT_MS);
	assert_int_equal(t.zone[0].heater_on, 0);
	assert_int_equal(t.zone[0].writer_alive, 0);
}

/* servo-silent through the FIFO: acknowledged, then ID 2 times out while
 * 1, 3 and 4 answer; off again, it answers. A bad command changes nothing. */
static void a_silenced_servo_times_out_while_the_others_answer(void **state)
{
	(void)state;
	start(NULL);
	open_bus();
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "servo-silent 2 on"), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 2, NULL, NULL), -ETIMEDOUT);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, NULL, NULL), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 3, NULL, NULL), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 4, NULL, NULL), 0);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "servo-silent 3 maybe"), 1);
	assert_non_null(strstr(rig.sim.line, "want on or off"));
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "servo-silent 9 on"), 1);
	assert_int_equal(dxl_bus_ping(rig.bus, 3, NULL, NULL), 0);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "servo-silent 2 off"), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 2, NULL, NULL), 0);
}

/* With aalr-dxl-sim's split switch the replies come in pieces: a silent
 * servo's pieces all stay off the line, the others' all arrive. */
static void a_silenced_servo_stays_silent_when_replies_come_in_pieces(void **state)
{
	char *extra[] = {"--split", "3", NULL};
	uint8_t v = 0;

	(void)state;
	start(extra);
	open_bus();
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "servo-silent 2 on"), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 2, NULL, NULL), -ETIMEDOUT);
	assert_int_equal(dxl_bus_read(rig.bus, 1, DXL_ADDR_ID, 1, &v), 0);
	assert_int_equal(v, 1);
	assert_int_equal(dxl_bus_ping(rig.bus, 3, NULL, NULL), 0);
	assert_int_equal(dxl_bus_servo(rig.bus, 3)->crc_errors, 0);
}

/* hw-error through the FIFO, and --hw-error at start: the servo's status
 * packets carry the Alert bit and Hardware Error Status reads the bits. */
static void a_hardware_error_shows_in_the_servos_status(void **state)
{
	char *extra[] = {"--hw-error", "4:0x04", NULL};
	uint8_t v = 0;

	(void)state;
	start(extra);
	open_bus();
	assert_int_equal(dxl_bus_ping(rig.bus, 3, NULL, NULL), 0);
	assert_false(dxl_bus_servo(rig.bus, 3)->alert);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "hw-error 3 0x20"), 0);
	assert_int_equal(dxl_bus_read(rig.bus, 3, DXL_ADDR_HARDWARE_ERROR_STATUS, 1, &v), 0);
	assert_int_equal(v, 0x20);
	assert_true(dxl_bus_servo(rig.bus, 3)->alert);
	assert_int_equal(dxl_bus_read(rig.bus, 4, DXL_ADDR_HARDWARE_ERROR_STATUS, 1, &v), 0);
	assert_int_equal(v, 0x04);
	assert_int_equal(dxl_bus_read(rig.bus, 1, DXL_ADDR_HARDWARE_ERROR_STATUS, 1, &v), 0);
	assert_int_equal(v, 0);
}

/* The truth once it counts @changes medium commands (the plant publishes
 * it after its next step), bounded. */
static void truth_after_medium(struct sim_truth *t, uint32_t changes)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	do
		truth(t);
	while (t->medium_changes != changes && ms_since(&t0) < WAIT_MS && usleep(1000) == 0);
	assert_int_equal(t->medium_changes, changes);
}

/* The lab assistant's command: the robot into 5 degC water and out again,
 * acknowledged on stdout and shown in the truth; a bad line is refused
 * with its reason and changes nothing. */
static void the_medium_command_moves_the_robot_and_the_truth_says_where(void **state)
{
	struct sim_truth t;

	(void)state;
	start(NULL);
	attach_truth();
	truth(&t);
	assert_int_equal(t.medium, 0); /* sim.ini: air */
	assert_int_equal(t.medium_changes, 0);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "medium water 5"), 0);
	truth_after_medium(&t, 1);
	assert_int_equal(t.medium, 1);
	assert_float_equal(t.ambient_c, 5.0, 0);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "medium water 5.5"), 1);
	assert_non_null(strstr(rig.sim.line, "ambient: want a whole number of degC in -20..50"));
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "medium sea 5"), 1);
	assert_non_null(strstr(rig.sim.line, "want: medium air|water|rowing AMBIENT_C"));
	truth(&t);
	assert_int_equal(t.medium_changes, 1);
	assert_float_equal(t.ambient_c, 5.0, 0);
	assert_int_equal(aalr_sim_proc_command(&rig.sim, "medium air 20"), 0);
	truth_after_medium(&t, 2);
	assert_int_equal(t.medium, 0);
	assert_float_equal(t.ambient_c, 20.0, 0);
}

/* Run aalr-sim on @config to its end (bounded); its exit code, its stderr
 * in @err. */
static int run_sim(const char *config, char *const extra[], char *err, size_t len)
{
	char *argv[16] = {AALR_SIM, "--config", (char *)config, "--truth-shm", "/aalr-sim-t-second"};
	int k = 5, pipefd[2], status;
	ssize_t n;
	pid_t pid;

	for (int i = 0; extra && extra[i]; i++)
		argv[k++] = extra[i];
	argv[k] = NULL;
	assert_int_equal(pipe(pipefd), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		prctl(PR_SET_PDEATHSIG, SIGKILL);
		dup2(pipefd[1], STDERR_FILENO);
		close(pipefd[0]);
		aalr_emu_execv(AALR_SIM, argv);
		_exit(127);
	}
	close(pipefd[1]);
	status = aalr_reap_within(pid, WAIT_MS);
	if (status == -1) {
		kill(pid, SIGKILL);
		waitpid(pid, NULL, 0);
	}
	n = read(pipefd[0], err, len - 1);
	err[n > 0 ? n : 0] = '\0';
	close(pipefd[0]);
	return status == -1 || !WIFEXITED(status) ? -1 : WEXITSTATUS(status);
}

/* A second simulator on the same state dir, or the same link, is refused
 * (exit 1, one line naming the holder) while the first lives. */
static void a_second_simulator_on_its_state_dir_or_link_is_refused(void **state)
{
	char err[512], want[256], other[96], link[96];
	char *same_link[] = {"--state-dir", other, NULL};

	(void)state;
	start(NULL);
	assert_int_equal(run_sim(rig.sim.config, NULL, err, sizeof(err)), 1);
	snprintf(want, sizeof(want), "aalr-sim: another aalr-sim (pid %d) serves %s\n",
		 (int)rig.sim.pid, rig.sim.dir);
	assert_string_equal(err, want);
	snprintf(other, sizeof(other), "%s/other", rig.sim.dir);
	snprintf(link, sizeof(link), "%s/dxl", rig.sim.dir);
	assert_int_equal(run_sim(rig.sim.config, same_link, err, sizeof(err)), 1);
	snprintf(want, sizeof(want), "aalr-sim: another aalr-sim (pid %d) serves %s\n",
		 (int)rig.sim.pid, link);
	assert_string_equal(err, want);
	/* the first still serves */
	open_bus();
	assert_int_equal(dxl_bus_ping(rig.bus, 1, NULL, NULL), 0);
}

/* Configurations aalr-sim cannot serve are usage errors (exit 2, one line
 * naming the file and the key), found before anything is created. */
static void configurations_it_cannot_serve_are_refused_before_it_starts(void **state)
{
	char err[512], path[128], text[512];
	struct stat st;

	(void)state;
	assert_int_equal(aalr_sim_proc_config(&rig.sim, AALR_CONFIG_DIR "/sim.ini"), 0);
	/* the robot's own file: heaters on GPIO lines */
	assert_int_equal(run_sim(AALR_CONFIG_DIR "/aalr.ini", NULL, err, sizeof(err)), 2);
	assert_non_null(strstr(err, "aalr-sim: " AALR_CONFIG_DIR "/aalr.ini: zone.1.backend: gpio: "
				    "aalr-sim reads value files only"));
	assert_non_null(strchr(err, '\n'));
	assert_string_equal(strchr(err, '\n'), "\n"); /* one line */
	/* a bus.port the simulator's link is not */
	snprintf(path, sizeof(path), "%s/port.ini", rig.sim.dir);
	snprintf(text, sizeof(text), "sed 's|^port = .*|port = /dev/ttyUSB0|' %s > %s", rig.sim.config,
		 path);
	assert_int_equal(system(text), 0);
	assert_int_equal(run_sim(path, NULL, err, sizeof(err)), 2);
	assert_non_null(strstr(err, "port.ini: bus.port: /dev/ttyUSB0 is not sim.link "));
	/* a bad line: the loader's FILE:LINE */
	snprintf(path, sizeof(path), "%s/medium.ini", rig.sim.dir);
	snprintf(text, sizeof(text), "sed 's|^medium = air|medium = lava|' %s > %s", rig.sim.config,
		 path);
	assert_int_equal(system(text), 0);
	assert_int_equal(run_sim(path, NULL, err, sizeof(err)), 2);
	assert_non_null(strstr(err, "medium.ini:"));
	assert_non_null(strstr(err, ": sim.medium: "));
	/* nothing was made */
	snprintf(path, sizeof(path), "%s/dxl", rig.sim.dir);
	assert_int_equal(lstat(path, &st), -1);
	snprintf(path, sizeof(path), "%s/cmd", rig.sim.dir);
	assert_int_equal(lstat(path, &st), -1);
}

/* SIGTERM: exit 0 within the bound, the link, the FIFO, the sensor files
 * and the truth segment gone, and a summary line. */
static void sigterm_stops_it_and_removes_what_it_made(void **state)
{
	char path[128];
	struct stat st;

	(void)state;
	start(NULL);
	assert_int_equal(aalr_sim_proc_stop(&rig.sim), 0);
	snprintf(path, sizeof(path), "%s/dxl", rig.sim.dir);
	assert_int_equal(lstat(path, &st), -1);
	snprintf(path, sizeof(path), "%s/cmd", rig.sim.dir);
	assert_int_equal(lstat(path, &st), -1);
	snprintf(path, sizeof(path), "%s/sys/bus/w1/devices/28-000000000001/w1_slave", rig.sim.dir);
	assert_int_equal(lstat(path, &st), -1);
	assert_int_equal(shm_open(rig.sim.truth_shm, O_RDONLY, 0), -1);
	assert_int_equal(errno, ENOENT);
	assert_int_equal(aalr_sim_proc_read_line(&rig.sim, WAIT_MS), 0);
	assert_non_null(strstr(rig.sim.line, "aalr-sim: stopped after "));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(the_simulator_serves_four_servos_and_its_sensor_files,
						fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_heater_heats_its_joint_until_its_writer_dies, fresh,
						cleanup),
		cmocka_unit_test_setup_teardown(a_silenced_servo_times_out_while_the_others_answer,
						fresh, cleanup),
		cmocka_unit_test_setup_teardown(
			a_silenced_servo_stays_silent_when_replies_come_in_pieces, fresh, cleanup),
		cmocka_unit_test_setup_teardown(
			the_medium_command_moves_the_robot_and_the_truth_says_where, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_hardware_error_shows_in_the_servos_status, fresh,
						cleanup),
		cmocka_unit_test_setup_teardown(a_second_simulator_on_its_state_dir_or_link_is_refused,
						fresh, cleanup),
		cmocka_unit_test_setup_teardown(
			configurations_it_cannot_serve_are_refused_before_it_starts, fresh, cleanup),
		cmocka_unit_test_setup_teardown(sigterm_stops_it_and_removes_what_it_made, fresh,
						cleanup),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

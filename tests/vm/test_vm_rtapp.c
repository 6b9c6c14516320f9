/* SPDX-License-Identifier: MIT */
/*
 * In the VM: aalr-rt's own device paths, which the host can only run over
 * a pty and heater files. The bus is found by USB id (qemu's usb-serial
 * FT232, 0403:6001, serial AALRVM1; aalr-dxl-sim on the host serves
 * servos 1 and 2 at 1 Mbaud behind it) and each zone's heater is a
 * libgpiod line on the gpio-sim chip labelled pinctrl-rp1, read back in
 * sysfs. The cycle (rtapp_cycle_at) runs on this thread, as
 * tests/rt/app/test_rtapp_cycle.c runs it on the host; then aalr-rt as a
 * process, stopped by SIGTERM. Under TCG: function only, never timing.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_reap.h"
#include "rtapp.h"
#include "vm_test.h"

#define VID 0x0403
#define PID 0x6001
#define SERIAL "AALRVM1"
/* gpio-sim lines 0..7; test_vm_heater uses 3 and 4: these are apart. */
#define LINE_Z1 5
#define LINE_Z2 6
/* Under TCG the USB path is slow: the widest margin and servo timeout the
 * configuration takes, a long period (function only, as test_vm_dxl). */
#define MARGIN_US 100000
#define PERIOD_MS 20
#define SHM_NAME "/aalr-vm-rtapp"
#define SHM_OTHER "/aalr-vm-rtapp-2"
#define CYCLES_MAX 500 /* 10 s of periods: any wait below is bounded by it */
/* aalr-rt's start (bring-up over TCG's USB) and its SIGTERM bounds (8 s in
 * rt/app/main.c), with room; past them it is killed. */
#define PROC_READY_MS 60000
#define PROC_STOP_MS 20000

struct fx {
	char dir[64];
	char w1[2][160];
	char ini_path[96];
	char ini_text[4096];
	struct aalr_conf conf;
	struct rtapp_config cfg;
	struct rtapp app;
	bool opened;
	struct aalr_client cl;
	bool attached;
	pid_t proc;              /* aalr-rt while it runs, for teardown */
};

static struct fx F;
/* a second controller's, for the refusals */
static struct aalr_conf conf2;
static struct rtapp_config cfg2;
static struct rtapp app2;

static int sim_value(unsigned line)
{
	char p[256], c = '?';
	int fd, v = -1;

	snprintf(p, sizeof(p), "%s/sim_gpio%u/value", vm_env("AALR_VM_GPIO_SYSFS", "/nonexistent"),
		 line);
	fd = open(p, O_RDONLY);
	if (fd >= 0) {
		if (read(fd, &c, 1) == 1)
			v = c == '1' ? 1 : c == '0' ? 0 : -1;
		close(fd);
	}
	return v;
}

static int write_file(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	if (!f)
		return -1;
	fputs(text, f);
	return fclose(f);
}

static int64_t now_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int32_t le32(const uint8_t *p)
{
	return (int32_t)((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
			 (uint32_t)p[3] << 24);
}

/* Start @argv with stderr to @err_path; its pid once it printed its
 * "aalr-rt: running" line, or -1 with nothing left running. */
static pid_t proc_start(char *const argv[], const char *err_path)
{
	char line[512];
	size_t n = 0;
	int out[2];
	pid_t pid;
	double t0 = vm_now_s();

	if (pipe(out) != 0)
		return -1;
	pid = fork();
	if (pid == 0) {
		int e = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		close(out[0]);
		prctl(PR_SET_PDEATHSIG, SIGKILL);
		if (e < 0 || dup2(out[1], 1) < 0 || dup2(e, 2) < 0)
			_exit(126);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	if (pid < 0) {
		close(out[0]);
		return -1;
	}
	for (;;) {
		long left = PROC_READY_MS - (long)((vm_now_s() - t0) * 1000);
		struct pollfd p = {.fd = out[0], .events = POLLIN};

		if (left <= 0 || (poll(&p, 1, (int)left) < 0 && errno != EINTR))
			break;
		if (!(p.revents & (POLLIN | POLLHUP)))
			continue;
		if (read(out[0], line + n, 1) != 1)
			break; /* EOF: it exited */
		if (line[n] != '\n' && n < sizeof(line) - 2) {
			n++;
			continue;
		}
		line[n] = '\0';
		n = 0;
		if (strncmp(line, "aalr-rt: running", 16) == 0) {
			close(out[0]);
			return pid;
		}
	}
	close(out[0]);
	kill(pid, SIGKILL);
	(void)aalr_reap_within(pid, 5000);
	return -1;
}

static void proc_kill(pid_t pid)
{
	if (pid > 0) {
		kill(pid, SIGKILL);
		(void)aalr_reap_within(pid, 5000);
	}
}

static struct dxl_bus *open_bus(void)
{
	struct dxl_link_config c = {.vid = VID, .pid = PID, .serial = SERIAL, .baud = 1000000,
				    .set_latency_timer = true};
	struct dxl_bus *b = NULL;
	char err[256];

	if (dxl_bus_open(&b, &c, NULL, err, sizeof(err)) != 0) {
		fprintf(stderr, "# %s\n", err);
		return NULL;
	}
	dxl_bus_set_timing(b, 500, 300000);
	return b;
}

/* The emulator's servos power up at 0 deg (and test_vm_dxl moved servo
 * 2), outside the arms' limits: drive both to 180 deg (the stroke's 0),
 * wait until they are there and still, torque off, as an operator would
 * leave the robot. 0 or -1 (within 60 s). */
static int place_servos(void)
{
	uint8_t goal[4] = {0x00, 0x08, 0, 0}; /* 2048 */
	struct dxl_bus *b = open_bus();
	double t0 = vm_now_s();
	int ret = 0;

	if (!b)
		return -1;
	for (uint8_t id = 1; id <= 2 && !ret; id++)
		while (dxl_bus_torque(b, id, true) != 0 ||
		       dxl_bus_write(b, id, DXL_ADDR_GOAL_POSITION, goal, 4) != 0)
			if (vm_now_s() - t0 > 60) {
				ret = -1;
				break;
			}
	for (uint8_t id = 1; id <= 2 && !ret; id++) {
		for (;;) {
			uint8_t p[8]; /* Present Velocity (128) and Position (132) */

			if (dxl_bus_read(b, id, DXL_ADDR_PRESENT_VELOCITY, 8, p) >= 0 &&
			    abs(le32(p + 4) - 2048) <= 1 && le32(p) == 0)
				break;
			if (vm_now_s() - t0 > 60) {
				ret = -1;
				break;
			}
			vm_sleep_ms(20);
		}
		while (!ret && dxl_bus_torque(b, id, false) != 0)
			if (vm_now_s() - t0 > 60)
				ret = -1;
	}
	dxl_bus_close(b);
	return ret;
}

/* Torque Enable of servo @id as the servo has it, through a bus of our
 * own (after rtapp_close: the port is free again); -1 unread. */
static int servo_torque(uint8_t id)
{
	struct dxl_bus *b = open_bus();
	uint8_t v = 0xff;
	int ret = -1;

	if (!b)
		return -1;
	for (int tries = 0; tries < 3 && ret < 0; tries++)
		ret = dxl_bus_read(b, id, DXL_ADDR_TORQUE_ENABLE, DXL_SIZE_TORQUE_ENABLE, &v);
	dxl_bus_close(b);
	return ret < 0 ? -1 : v;
}

/* config/aalr.ini's robot cut to the VM: two arms on the FT232 at 1 Mbaud,
 * two zones on gpio-sim lines, DS18B20 files at 25 C under F.dir. */
static int make_ini(char *out, size_t cap, const char *shm)
{
	int n = snprintf(out, cap,
		"[rt]\nperiod_us = %d\npriority = 80\ncpu = -1\ndma_latency_us = -1\n"
		"allow_degraded = true\noverrun_fault_count = 1000\n"
		"[lease]\ntimeout_ms = 60000\n"
		"[bus]\nusb = 0403:6001\nusb_serial = " SERIAL "\nbaud = 1000000\n"
		"latency_timer_ms = 1\nmargin_us = %d\nservo_timeout_ms = 1000\nmode = split\n"
		"return_delay_us = 0\nwatchdog_ms = 2540\n"
		"[arm.1]\nservo_id = 1\ndirection = 1\nzero_offset_deg = 180\nmin_deg = -65\n"
		"max_deg = 65\nzone = 1\n"
		"[arm.2]\nservo_id = 2\ndirection = -1\nzero_offset_deg = 180\nmin_deg = -65\n"
		"max_deg = 65\nzone = 2\n"
		"[zone.1]\nbackend = gpio\nchip = pinctrl-rp1\nline = %d\nsensor = ds18b20\n"
		"sensor_path = %s\nsensor_period_ms = 100\nfail_ms = 600000\ntarget_max_c = 50\n"
		"[zone.2]\nbackend = gpio\nchip = pinctrl-rp1\nline = %d\nsensor = ds18b20\n"
		"sensor_path = %s\nsensor_period_ms = 100\nfail_ms = 600000\ntarget_max_c = 50\n"
		"[shm]\nname = %s\n",
		PERIOD_MS * 1000, MARGIN_US, LINE_Z1, F.w1[0], LINE_Z2, F.w1[1], shm);

	return n > 0 && (size_t)n < cap ? 0 : -1;
}

static int load(struct aalr_conf *c, struct rtapp_config *rc, const char *text)
{
	char err[320];

	if (aalr_conf_load_string(c, "vm.ini", text, err, sizeof(err)) != 0 ||
	    rtapp_config_from_conf(rc, c, true, err, sizeof(err)) != 0) {
		fprintf(stderr, "# config: %s\n", err);
		return -1;
	}
	return 0;
}

/* The files, the servos placed, the configuration; nothing opened. */
static int setup_files(void **state)
{
	char cmd[256];

	(void)state;
	memset(&F, 0, sizeof(F));
	snprintf(F.dir, sizeof(F.dir), "/tmp/aalr-vm-rtapp-%d", (int)getpid());
	for (int z = 0; z < 2; z++) {
		char dev[128];

		snprintf(dev, sizeof(dev), "%s/sys/bus/w1/devices/28-0000000000a%d", F.dir, z + 1);
		snprintf(cmd, sizeof(cmd), "mkdir -p %s", dev);
		if (system(cmd) != 0)
			return -1;
		snprintf(F.w1[z], sizeof(F.w1[z]), "%s/w1_slave", dev);
		if (write_file(F.w1[z], "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n"
					"72 01 4b 46 7f ff 0e 10 57 t=25000\n") != 0)
			return -1;
	}
	snprintf(F.ini_path, sizeof(F.ini_path), "%s/vm.ini", F.dir);
	if (make_ini(F.ini_text, sizeof(F.ini_text), SHM_NAME) != 0 ||
	    write_file(F.ini_path, F.ini_text) != 0 || load(&F.conf, &F.cfg, F.ini_text) != 0)
		return -1;
	if (place_servos() != 0) {
		fprintf(stderr, "# the servos could not be placed at 180 deg\n");
		return -1;
	}
	return 0;
}

/* ... and the controller opened, published, a client attached. */
static int setup_open(void **state)
{
	struct aalr_client_where w = {.name = SHM_NAME};
	char err[320];

	if (setup_files(state) != 0)
		return -1;
	if (rtapp_open(&F.app, &F.cfg, err, sizeof(err)) != 0) {
		fprintf(stderr, "# open: %s\n", err);
		return -1;
	}
	F.opened = true;
	if (rtapp_publish(&F.app, err, sizeof(err)) != 0) {
		fprintf(stderr, "# publish: %s\n", err);
		return -1;
	}
	if (aalr_client_attach(&F.cl, &w, AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS, err,
			       sizeof(err)) != 0) {
		fprintf(stderr, "# attach: %s\n", err);
		return -1;
	}
	F.attached = true;
	return 0;
}

static int teardown(void **state)
{
	char cmd[128];

	(void)state;
	proc_kill(F.proc);
	F.proc = 0;
	if (F.attached)
		aalr_client_close(&F.cl);
	if (F.opened)
		rtapp_close(&F.app);
	F.attached = F.opened = false;
	snprintf(cmd, sizeof(cmd), "rm -rf %s", F.dir);
	(void)system(cmd);
	return 0;
}

/* One cycle at the real clock, then a period's sleep (the split bus's
 * replies come meanwhile). */
static void cycle(void)
{
	int64_t t = now_ns();

	rtapp_cycle_at(&F.app, t, t, false);
	vm_sleep_ms(PERIOD_MS);
}

static bool all_replied(void)
{
	return F.app.in.arm[0].result == 0 && F.app.in.arm[1].result == 0;
}

/* Cycles until @done or CYCLES_MAX; whether it came. */
static bool cycles_until(bool (*done)(void))
{
	for (int k = 0; k < CYCLES_MAX; k++) {
		cycle();
		if (done())
			return true;
	}
	return false;
}

static bool torque_on_all(void)
{
	return F.app.ctrl.arm[0].torque_on && F.app.ctrl.arm[1].torque_on;
}

static bool torque_off_all(void)
{
	return !F.app.ctrl.arm[0].torque_on && !F.app.ctrl.arm[1].torque_on;
}

static bool z1_line_high(void)
{
	return sim_value(LINE_Z1) == 1;
}

static bool z1_line_low(void)
{
	return sim_value(LINE_Z1) == 0;
}

static void assert_no_fault(void)
{
	if (ctrl_fault(&F.app.ctrl) != AALR_FAULT_NONE)
		fail_msg("fault %s: %s", aalr_abi_fault_name(ctrl_fault(&F.app.ctrl)),
			 ctrl_fault_reason(&F.app.ctrl));
}

static void every_servo_answers_and_torque_comes_on_by_a_setpoint(void **state)
{
	struct aalr_abi_setpoint on = {.kind = AALR_SP_TORQUE, .arm_mask = 3, .on = 1};
	struct aalr_abi_setpoint off = {.kind = AALR_SP_TORQUE, .arm_mask = 3, .on = 0};

	(void)state;
	assert_true(cycles_until(all_replied));
	assert_false(F.app.ctrl.arm[0].torque_on || F.app.ctrl.arm[1].torque_on);
	assert_true(aalr_client_push(&F.cl, &on) > 0);
	assert_true(cycles_until(torque_on_all));
	assert_no_fault();
	assert_true(aalr_client_push(&F.cl, &off) > 0);
	assert_true(cycles_until(torque_off_all));
	assert_no_fault();
	rtapp_close(&F.app);
	F.opened = false;
	/* the servos themselves have torque off, and the port is free again */
	assert_int_equal(servo_torque(1), 0);
	assert_int_equal(servo_torque(2), 0);
}

static void a_heat_setpoint_drives_the_zones_gpio_line_and_off_takes_it_low(void **state)
{
	struct aalr_abi_setpoint heat = {.kind = AALR_SP_HEAT, .zone_mask = 1, .on = 1,
					 .target_c = {40}};
	struct aalr_abi_setpoint cold = {.kind = AALR_SP_HEAT, .zone_mask = 1, .on = 0};

	(void)state;
	assert_true(cycles_until(all_replied));
	assert_int_equal(sim_value(LINE_Z1), 0);
	assert_int_equal(sim_value(LINE_Z2), 0);
	/* 40 C asked, 25 C read: full duty, the line high */
	assert_true(aalr_client_push(&F.cl, &heat) > 0);
	assert_true(cycles_until(z1_line_high));
	assert_int_equal(sim_value(LINE_Z2), 0); /* only that zone's line */
	assert_int_equal(F.app.out.heater_on[0], true);
	assert_no_fault();
	assert_true(aalr_client_push(&F.cl, &cold) > 0);
	assert_true(cycles_until(z1_line_low));
	assert_no_fault();
	/* on again, then closed while on: released to the pull-down */
	assert_true(aalr_client_push(&F.cl, &heat) > 0);
	assert_true(cycles_until(z1_line_high));
	rtapp_close(&F.app);
	F.opened = false;
	assert_int_equal(sim_value(LINE_Z1), 0);
	assert_int_equal(sim_value(LINE_Z2), 0);
}

/*
 * A second controller: on the same configuration the segment refuses it;
 * under another segment name, the adapter's lock. Either way it is
 * refused before it touches the line, so the first one's pending split
 * reply is still there for its next cycle (a second open of the port
 * would flush it: a missed cycle).
 */
static void a_second_controller_is_refused_and_the_first_keeps_its_replies(void **state)
{
	char err[320], want[160], text[4096];
	int ret;

	(void)state;
	assert_true(cycles_until(all_replied));
	ret = rtapp_open(&app2, &F.cfg, err, sizeof(err));
	printf("# same config: %d %s\n", ret, err);
	assert_int_equal(ret, -EEXIST);
	snprintf(want, sizeof(want), "another aalr-rt holds %s (", SHM_NAME);
	assert_int_equal(strncmp(err, want, strlen(want)), 0);

	assert_int_equal(make_ini(text, sizeof(text), SHM_OTHER), 0);
	assert_int_equal(load(&conf2, &cfg2, text), 0);
	/* a status Sync Read pending now (not the Hardware Error Status slot);
	 * its replies come during the sleep */
	for (int k = 0; k < 10 && (k == 0 || F.app.read_is_hw); k++)
		cycle();
	assert_true(F.app.read_pending && !F.app.read_is_hw);
	vm_sleep_ms(200);
	ret = rtapp_open(&app2, &cfg2, err, sizeof(err));
	printf("# other segment: %d %s\n", ret, err);
	assert_int_equal(ret, -EBUSY);
	assert_string_equal(err, "bus.port /dev/ttyUSB0: held by another aalr-rt "
				 "(its lock on /dev/ttyUSB0)");
	/* nothing of the second one left behind */
	assert_int_equal(shm_unlink(SHM_OTHER), -1);
	assert_int_equal(errno, ENOENT);
	int64_t t = now_ns();

	rtapp_cycle_at(&F.app, t, t, false);
	if (!all_replied())
		fail_msg("the first controller lost its replies to the second's open: ID 1 %d, "
			 "ID 2 %d", F.app.in.arm[0].result, F.app.in.arm[1].result);
	assert_no_fault();
}

/* aalr-rt as the robot runs it: started, a heater on through the segment,
 * SIGTERM: exit 0, the line low, the segment gone. */
static void aalr_rt_runs_on_the_devices_and_stops_on_sigterm(void **state)
{
	const char *bin = vm_env("AALR_VM_AALR_RT", "/aalr/bin/aalr-rt");
	struct aalr_abi_setpoint heat = {.kind = AALR_SP_HEAT, .zone_mask = 2, .on = 1,
					 .target_c = {0, 40}};
	struct aalr_client_where w = {.name = SHM_NAME};
	char err[320], err_path[128];
	double t0;
	int status;
	pid_t pid;

	(void)state;
	if (access(bin, X_OK) != 0)
		skip();
	snprintf(err_path, sizeof(err_path), "%s/aalr-rt.err", F.dir);
	char *argv[] = {(char *)bin, "--config", F.ini_path, NULL};

	pid = proc_start(argv, err_path);
	if (pid < 0) {
		char cmd[160];

		snprintf(cmd, sizeof(cmd), "cat %s >&2", err_path);
		(void)system(cmd);
		fail_msg("aalr-rt did not start");
	}
	F.proc = pid;
	if (aalr_client_attach(&F.cl, &w, AALR_CLIENT_SETPOINTS, err, sizeof(err)) != 0)
		fail_msg("attach: %s", err);
	F.attached = true;
	if (aalr_client_push(&F.cl, &heat) <= 0)
		fail_msg("the HEAT setpoint was not pushed");
	for (t0 = vm_now_s(); sim_value(LINE_Z2) != 1 && vm_now_s() - t0 < 30;)
		vm_sleep_ms(20);
	if (sim_value(LINE_Z2) != 1)
		fail_msg("zone 2's line never went high");
	assert_int_equal(sim_value(LINE_Z1), 0);
	aalr_client_close(&F.cl);
	F.attached = false;
	kill(pid, SIGTERM);
	status = aalr_reap_within(pid, PROC_STOP_MS);
	if (status == -1)
		fail_msg("aalr-rt did not stop within %d ms of SIGTERM", PROC_STOP_MS);
	F.proc = 0;
	if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
		char cmd[160];

		snprintf(cmd, sizeof(cmd), "cat %s >&2", err_path);
		(void)system(cmd);
		fail_msg("aalr-rt ended with status 0x%x", status);
	}
	assert_int_equal(sim_value(LINE_Z2), 0);
	assert_int_equal(sim_value(LINE_Z1), 0);
	assert_int_equal(shm_unlink(SHM_NAME), -1);
	assert_int_equal(errno, ENOENT);
	assert_int_equal(servo_torque(1), 0);
	assert_int_equal(servo_torque(2), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(every_servo_answers_and_torque_comes_on_by_a_setpoint,
						setup_open, teardown),
		cmocka_unit_test_setup_teardown(
			a_heat_setpoint_drives_the_zones_gpio_line_and_off_takes_it_low, setup_open,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_second_controller_is_refused_and_the_first_keeps_its_replies, setup_open,
			teardown),
		cmocka_unit_test_setup_teardown(aalr_rt_runs_on_the_devices_and_stops_on_sigterm,
						setup_files, teardown),
	};

	setvbuf(stdout, NULL, _IOLBF, 0);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

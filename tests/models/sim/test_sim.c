/* SPDX-License-Identifier: MIT */
/* The plant of aalr-sim without a process: heat, water, the servo the water
 * loads, the robot's files (read back by the drivers' own readers), the
 * fault commands, the wire's time. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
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
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "dxl_proto.h"
#include "heater.h"
#include "sim.h"
#include "tmodel.h"
#include "tsens.h"

static struct sim_plant *plant_new(const struct sim_config *c)
{
	struct sim_plant *p = NULL;
	char err[160] = "";

	assert_int_equal(sim_plant_new(&p, c, err, sizeof(err)), 0);
	return p;
}

static void config(struct sim_config *c, enum sim_medium medium, unsigned zones)
{
	sim_config_default(c);
	c->medium = medium;
	c->n_zones = zones;
	c->initial_c = 20;
	c->ambient_c = 20;
}

/* Heat zone 1 for @s seconds; the truth afterwards. */
static void heat_for(enum sim_medium medium, double s, struct sim_truth *t)
{
	struct sim_config c;
	struct sim_plant *p;
	const bool on[1] = {true}, alive[1] = {true};

	config(&c, medium, 1);
	p = plant_new(&c);
	for (long k = 0; k < lround(s / SIM_STEP_S); k++)
		sim_plant_step(p, on, alive);
	sim_plant_truth(p, t);
	sim_plant_free(p);
}

static void a_heated_zone_rises_and_in_water_it_rises_slower(void **state)
{
	struct sim_truth air, water, cold;
	struct sim_config c;
	struct sim_plant *p;

	(void)state;
	heat_for(SIM_MEDIUM_AIR, 30, &air);
	heat_for(SIM_MEDIUM_WATER, 30, &water);
	assert_int_equal(air.zone[0].heater_on, 1);
	assert_float_equal(air.zone[0].on_s, 30.0, 1e-6);
	assert_true(air.zone[0].heater_c > 30);   /* the heater layer: tens of degrees */
	assert_true(air.zone[0].cover_c > 21);
	assert_true(water.zone[0].cover_c > 20.05);
	assert_true(water.zone[0].cover_c < air.zone[0].cover_c - 0.5);
	assert_true(water.zone[0].heater_c < air.zone[0].heater_c);
	/* unheated: nothing moves */
	config(&c, SIM_MEDIUM_AIR, 1);
	p = plant_new(&c);
	for (int k = 0; k < 5000; k++)
		sim_plant_step(p, NULL, NULL);
	sim_plant_truth(p, &cold);
	assert_float_equal(cold.zone[0].cover_c, 20.0, 1e-9);
	assert_int_equal(cold.zone[0].heater_on, 0);
	sim_plant_free(p);
}

static void a_joint_started_above_the_melting_point_is_liquid(void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t;

	(void)state;
	config(&c, SIM_MEDIUM_AIR, 2);
	c.initial_c = 29.9;
	p = plant_new(&c);
	sim_plant_step(p, NULL, NULL);
	sim_plant_truth(p, &t);
	assert_float_equal(t.zone[1].liquid, 1.0, 1e-9);
	assert_float_equal(t.zone[1].sensor_c, 29.9, 1e-3);
	sim_plant_free(p);
}

/* Bytes through the emulator the plant serves; the replies' bytes. */
static size_t bus(struct sim_plant *p, const uint8_t *tx, int n, uint8_t *rx, size_t cap,
		  size_t *silenced)
{
	struct dxl_emu *e = sim_plant_emu(p);
	size_t len = 0;

	assert_true(n > 0);
	*silenced = 0;
	dxl_emu_receive(e, tx, (size_t)n);
	for (size_t i = 0; i < dxl_emu_replies(e); i++) {
		const struct dxl_emu_reply *r = dxl_emu_reply(e, i);

		if (sim_plant_reply_silenced(p, r->data, r->len)) {
			(*silenced)++;
			continue;
		}
		assert_true(len + r->len <= cap);
		memcpy(rx + len, r->data, r->len);
		len += r->len;
	}
	dxl_emu_clear_replies(e);
	return len;
}

static void write_reg(struct sim_plant *p, uint8_t id, uint16_t addr, int32_t v, uint8_t size)
{
	uint8_t tx[64], rx[64], d[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16),
					 (uint8_t)(v >> 24)};
	size_t sil;

	bus(p, tx, dxl_build_write(tx, sizeof(tx), id, addr, d, size), rx, sizeof(rx), &sil);
}

/* One servo state: the shaft the bus moves is the one the water loads, and
 * the load is what the water pushes back with (against the motion), in
 * water and not in air. */
static void the_water_loads_the_emulated_servo_and_pushes_the_body(void **state)
{
	enum sim_medium media[2] = {SIM_MEDIUM_WATER, SIM_MEDIUM_AIR};
	double load[2] = {0, 0}, fx[2] = {0, 0};

	(void)state;
	for (int m = 0; m < 2; m++) {
		struct sim_config c;
		struct sim_plant *p;
		struct sim_truth t;

		config(&c, media[m], 0);
		p = plant_new(&c);
		sim_plant_truth(p, &t);
		assert_float_equal(t.arm[0].servo_deg, 180.0, 1e-9); /* placed at its zero */
		write_reg(p, 1, DXL_ADDR_TORQUE_ENABLE, 1, 1);
		write_reg(p, 1, DXL_ADDR_GOAL_POSITION, 2048 + 455, 4); /* +40 deg */
		for (int k = 0; k < 150; k++) {
			sim_plant_step(p, NULL, NULL);
			sim_plant_truth(p, &t);
			if (fabs(t.arm[0].load_nm) > fabs(load[m])) {
				load[m] = t.arm[0].load_nm;
				fx[m] = t.body_fx_n;
			}
		}
		assert_true(t.arm[0].servo_deg > 190); /* it moved */
		assert_true(t.arm[0].stroke_deg > 10);
		assert_float_equal(t.arm[1].servo_deg, 180.0, 0.5); /* torque off: stays */
		sim_plant_free(p);
	}
	assert_true(load[0] < -0.05);             /* water against +motion, N m */
	assert_true(fabs(load[1]) < fabs(load[0]) / 50);
	assert_true(fabs(fx[0]) > 0.05);          /* the arm pushes the body */
}

/* The fixture's law: -K_J(liquid) x deflection, exactly tmodel's K_J; a
 * NaN, an Inf or a value out of range is refused and leaves *out alone. */
static void the_clamp_torque_is_k_j_times_the_deflection_and_refuses_nan(void **state)
{
	static const double liquid[] = {0, 0.5, 1};
	static const double bad[][2] = {
		{NAN, 10}, {INFINITY, 10}, {-INFINITY, 10}, {-0.01, 10}, {1.01, 10},
		{0, NAN}, {0, INFINITY}, {0, -INFINITY}, {0, 90.01}, {0, -90.01},
	};
	double nm;

	(void)state;
	for (size_t i = 0; i < 3; i++) {
		struct tmodel_stiffness k;

		tmodel_joint_stiffness(liquid[i], &k);
		assert_int_equal(sim_clamp_torque(liquid[i], 12, &nm), 0);
		assert_true(nm == -k.k_rowing_nm_rad * 12 * (M_PI / 180));
		assert_int_equal(sim_clamp_torque(liquid[i], -90, &nm), 0);
		assert_true(nm == -k.k_rowing_nm_rad * -90 * (M_PI / 180));
	}
	/* models.md's table: solid 0.0537, liquid 0.0056 N m/rad */
	assert_int_equal(sim_clamp_torque(0, 12, &nm), 0);
	assert_float_equal(nm, -0.0537 * 12 * M_PI / 180, 0.0001 * 12 * M_PI / 180);
	assert_int_equal(sim_clamp_torque(1, 12, &nm), 0);
	assert_float_equal(nm, -0.0056 * 12 * M_PI / 180, 0.0001 * 12 * M_PI / 180);
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		nm = 42;
		assert_int_equal(sim_clamp_torque(bad[i][0], bad[i][1], &nm), -EINVAL);
		assert_true(nm == 42);
	}
}

/* Clamped arm 1 driven @pulses off its clamped angle: the truth and the
 * Present Current register after 2 s. */
static int32_t clamped_current(double initial_c, bool by_command, int pulses, struct sim_truth *t)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_cmd cmd;
	const char *why = NULL;
	int32_t raw = 0;

	config(&c, SIM_MEDIUM_AIR, 1);
	c.initial_c = initial_c;
	c.arm[0].zone = 1;
	c.clamp = !by_command;
	p = plant_new(&c);
	if (by_command) {
		assert_int_equal(sim_cmd_parse("clamp on", &cmd, &why), 0);
		assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	}
	write_reg(p, 1, DXL_ADDR_TORQUE_ENABLE, 1, 1);
	write_reg(p, 1, DXL_ADDR_GOAL_POSITION, 2048 + pulses, 4);
	for (int k = 0; k < 2000; k++)
		sim_plant_step(p, NULL, NULL);
	sim_plant_truth(p, t);
	assert_int_equal(dxl_emu_peek(sim_plant_emu(p), 1, DXL_ADDR_PRESENT_CURRENT, 2, &raw), 0);
	sim_plant_free(p);
	return (int16_t)raw;
}

/*
 * The probe's physics: clamped, the servo holding a deflection carries the
 * joint's spring and nothing else, so Present Current is (K_J d / k_t + I0)
 * in 2.69 mA units, K_J the arm's zone's phase. Before the clamp, the
 * load did not depend on the phase at all (the swim model's liquid K_J
 * seen through the cable, 1/9 of it per joint): solid and liquid read
 * the same current.
 */
static void a_clamped_servo_carries_the_joints_spring_by_its_phase(void **state)
{
	const double kt = 1.408, i0 = 0.1, lsb = 0.00269;
	struct tmodel_stiffness solid, liquid;
	struct sim_truth t;
	int32_t raw[2][2];

	(void)state;
	tmodel_joint_stiffness(0, &solid);
	tmodel_joint_stiffness(1, &liquid);
	for (int ph = 0; ph < 2; ph++)
		for (int d = 0; d < 2; d++) {
			/* +137 / +273 pulses: 12.04 / 23.99 deg */
			int pulses = d ? 273 : 137;
			double deg = pulses * 360.0 / 4096;

			raw[ph][d] = clamped_current(ph ? 35 : 20, d == 1, pulses, &t);
			assert_int_equal(t.arm[0].clamped, 1);
			assert_int_equal(t.arm[0].zone, 1);
			assert_float_equal(t.arm[0].joint_liquid, ph ? 1.0 : 0.0, 0);
			assert_float_equal(t.arm[0].joint_k_nm_rad,
					   (ph ? liquid : solid).k_rowing_nm_rad, 0);
			assert_float_equal(t.arm[0].clamp_deg, 180.0, 1e-9);
			/* the servo holds its goal within a pulse under this load */
			assert_float_equal(t.arm[0].servo_deg, 180.0 + deg, 360.0 / 4096);
			/* (the load of the last step, from the shaft before it: at rest) */
			assert_float_equal(t.arm[0].clamp_nm,
					   -t.arm[0].joint_k_nm_rad * (t.arm[0].servo_deg - 180.0) *
						   (M_PI / 180),
					   1e-9);
			assert_true(t.arm[0].load_nm == t.arm[0].clamp_nm);
			assert_int_equal(raw[ph][d],
					 lround((fabs(t.arm[0].clamp_nm) / kt + i0) / lsb));
		}
	/* solid 40 and 43 (107.6, 115.7 mA), liquid 37 and 38 */
	assert_int_equal(raw[0][0], 40);
	assert_int_equal(raw[0][1], 43);
	assert_int_equal(raw[1][0], 37);
	assert_int_equal(raw[1][1], 38);
}

/* Unclamped (the robot's free arm) the servo does not feel the phase;
 * clamp off lets the water act again. */
static void clamp_off_frees_the_arm(void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t;
	struct sim_cmd cmd;
	const char *why = NULL;

	(void)state;
	config(&c, SIM_MEDIUM_WATER, 1);
	c.arm[0].zone = 1;
	c.clamp = true;
	p = plant_new(&c);
	write_reg(p, 1, DXL_ADDR_TORQUE_ENABLE, 1, 1);
	write_reg(p, 1, DXL_ADDR_GOAL_POSITION, 2048 + 455, 4);
	for (int k = 0; k < 150; k++)
		sim_plant_step(p, NULL, NULL);
	sim_plant_truth(p, &t);
	assert_int_equal(t.arm[0].clamped, 1);
	assert_true(t.arm[0].clamp_nm < 0);
	assert_true(t.body_fx_n == 0); /* the fixture holds the links: no thrust */
	assert_int_equal(sim_cmd_parse("clamp off", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	write_reg(p, 1, DXL_ADDR_GOAL_POSITION, 2048 - 455, 4);
	for (int k = 0; k < 150; k++)
		sim_plant_step(p, NULL, NULL);
	sim_plant_truth(p, &t);
	assert_int_equal(t.arm[0].clamped, 0);
	assert_true(t.arm[0].clamp_nm == 0);
	assert_true(t.arm[0].load_nm > 0.05); /* the water against -motion */
	sim_plant_free(p);
}

static void bad_configurations_are_refused(void **state)
{
	struct sim_config c;
	struct sim_plant *p = NULL;
	const char *why = NULL;
	char err[160];

	(void)state;
	sim_config_default(&c);
	assert_int_equal(sim_config_check(&c, &why), 0);
	c.initial_c = NAN;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	assert_non_null(strstr(why, "initial"));
	sim_config_default(&c);
	c.ambient_c = INFINITY;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	assert_non_null(strstr(why, "ambient"));
	sim_config_default(&c);
	c.arm[0].zero_offset_deg = NAN;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	sim_config_default(&c);
	c.arm[0].zero_offset_deg = 360;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	sim_config_default(&c);
	c.arm[3].servo_id = 1;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	assert_non_null(strstr(why, "one servo ID"));
	sim_config_default(&c);
	c.baud = 1000001;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	sim_config_default(&c);
	c.n_arms = 0;
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	sim_config_default(&c);
	c.n_zones = 1;
	c.arm[2].zone = 2; /* a zone the plant does not have */
	assert_int_equal(sim_config_check(&c, &why), -EINVAL);
	assert_non_null(strstr(why, "zone 0..zones"));
	c.arm[2].zone = 1;
	assert_int_equal(sim_config_check(&c, &why), 0);
	sim_config_default(&c);
	c.n_zones = 5;
	assert_int_equal(sim_plant_new(&p, &c, err, sizeof(err)), -EINVAL);
	assert_null(p);
	assert_non_null(strstr(err, "zones"));
}

/* The writer's side as the controller has it: drivers/heater in a child
 * that switches on and waits to be killed. */
static pid_t writer_on(const char *path)
{
	struct heater_config cfg = {.backend = HEATER_FILE, .path = path};
	int ready[2];
	pid_t pid;
	char c = 0;
	struct pollfd pfd;

	assert_int_equal(pipe(ready), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		struct heater *h;
		char err[128];

		close(ready[0]);
		prctl(PR_SET_PDEATHSIG, SIGKILL);
		alarm(60);
		if (heater_open(&h, &cfg, err, sizeof(err)) != 0 || heater_set(h, true) != 0)
			_exit(1);
		if (write(ready[1], "R", 1) != 1)
			_exit(1);
		for (;;)
			pause();
	}
	close(ready[1]);
	pfd = (struct pollfd){.fd = ready[0], .events = POLLIN};
	if (poll(&pfd, 1, 30000) == 1 && read(ready[0], &c, 1) != 1)
		c = 0;
	close(ready[0]);
	if (c != 'R') {
		kill(pid, SIGKILL);
		waitpid(pid, NULL, 0);
		fail_msg("the heater child did not switch on");
	}
	return pid;
}

static void put(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	assert_non_null(f);
	fputs(text, f);
	assert_int_equal(fclose(f), 0);
}

static void a_dead_writers_heater_file_counts_as_off(void **state)
{
	char dir[] = "/tmp/sim-heat-XXXXXX", path[64];
	struct sim_heater_in h;
	bool on = true, alive = true;
	int status = 0;
	pid_t pid;

	(void)state;
	assert_non_null(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/heater.1", dir);
	sim_heater_in_init(&h);
	/* absent: off */
	assert_int_equal(sim_heater_poll(&h, path, &on, &alive), -ENOENT);
	assert_false(on);
	assert_false(alive);
	/* a live writer's "1": on */
	pid = writer_on(path);
	int live = sim_heater_poll(&h, path, &on, &alive);
	bool live_on = on, live_alive = alive;

	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	assert_int_equal(live, 0);
	assert_true(live_on);
	assert_true(live_alive);
	/* SIGKILLed: the "1" stays in the file, and counts as off */
	assert_true(WIFSIGNALED(status));
	assert_int_equal(sim_heater_poll(&h, path, &on, &alive), 0);
	assert_false(on);
	assert_false(alive);
	/* "1" written by anyone without the lock (echo 1 >): off too */
	put(path, "1\n");
	assert_int_equal(sim_heater_poll(&h, path, &on, &alive), 0);
	assert_false(on);
	assert_int_equal(h.bad_values, 0);
	/* neither 0 nor 1: off, and counted */
	put(path, "on\n");
	assert_int_equal(sim_heater_poll(&h, path, &on, &alive), 0);
	assert_false(on);
	assert_int_equal(h.bad_values, 1);
	sim_heater_in_close(&h);
	unlink(path);
	rmdir(dir);
}

/* A file replaced under the reader (removed and created again by a new
 * writer) is found again within the reopen check. */
static void a_replaced_heater_file_is_read_again(void **state)
{
	char dir[] = "/tmp/sim-heat-XXXXXX", path[64];
	struct sim_heater_in h;
	bool on = false, alive = false, seen = false;
	int status;
	pid_t pid;

	(void)state;
	assert_non_null(mkdtemp(dir));
	snprintf(path, sizeof(path), "%s/heater.1", dir);
	sim_heater_in_init(&h);
	put(path, "0\n");
	assert_int_equal(sim_heater_poll(&h, path, &on, &alive), 0);
	unlink(path);
	pid = writer_on(path);
	for (int i = 0; i < 200 && !seen; i++)
		seen = sim_heater_poll(&h, path, &on, &alive) == 0 && on;
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	assert_true(seen);
	sim_heater_in_close(&h);
	unlink(path);
	rmdir(dir);
}

/* What tsens reads back from the file the plant wrote: the model's
 * temperature to the DS18B20's 1/16 degC (and w1_therm's truncation). */
static void the_w1_slave_file_reads_back_through_tsens(void **state)
{
	static const double temps[] = {20.0, 23.125, 29.8, 29.76, -10.3, 0.03, 55.55, -0.04, 124.9};
	char root[] = "/tmp/sim-w1-XXXXXX", dir[96];
	struct sim_zone_config zc = {0};
	struct tsens_config tc = {.kind = TSENS_DS18B20, .w1_id = "28-000000000001",
				  .min_mC = -55000, .max_mC = 125000};
	int32_t mC = 0;
	char text[160];

	(void)state;
	assert_non_null(mkdtemp(root));
	tc.root = root;
	snprintf(dir, sizeof(dir), "%s/bus", root);
	mkdir(dir, 0755);
	snprintf(dir, sizeof(dir), "%s/bus/w1", root);
	mkdir(dir, 0755);
	snprintf(dir, sizeof(dir), "%s/bus/w1/devices", root);
	mkdir(dir, 0755);
	snprintf(dir, sizeof(dir), "%s/bus/w1/devices/28-000000000001", root);
	mkdir(dir, 0755);
	snprintf(zc.sensor_path, sizeof(zc.sensor_path), "%s/w1_slave", dir);
	for (size_t i = 0; i < sizeof(temps) / sizeof(temps[0]); i++) {
		assert_int_equal(sim_w1_write(&zc, temps[i], false), 0);
		assert_int_equal(tsens_read(&tc, &mC), TSENS_OK);
		assert_int_equal(mC, sim_w1_mC(temps[i]));
		assert_true(fabs(mC / 1000.0 - temps[i]) <= 1.0 / 32 + 0.001);
	}
	/* the example of models.md, byte for byte */
	assert_int_equal(sim_w1_format(text, sizeof(text), 23.125, false), 75);
	assert_string_equal(text, "72 01 4b 46 7f ff 0e 10 57 : crc=57 YES\n"
				  "72 01 4b 46 7f ff 0e 10 57 t=23125\n");
	/* a bad CRC is what tsens refuses as one */
	assert_int_equal(sim_w1_write(&zc, 25.0, true), 0);
	assert_int_equal(tsens_read(&tc, &mC), TSENS_CRC_BAD);
	/* outside the part's range, NaN, Inf: nothing written */
	assert_int_equal(sim_w1_format(text, sizeof(text), 125.1, false), -ERANGE);
	assert_int_equal(sim_w1_format(text, sizeof(text), NAN, false), -ERANGE);
	assert_int_equal(sim_w1_format(text, sizeof(text), -INFINITY, false), -ERANGE);
	assert_int_equal(sim_w1_write(&zc, NAN, false), -ERANGE);
	assert_int_equal(sim_w1_format(text, 20, 20.0, false), -ENOSPC);
	/* the temperature file's format */
	zc.temperature_file = true;
	snprintf(zc.sensor_path, sizeof(zc.sensor_path), "%s/temperature", dir);
	tc.w1_temperature_file = true;
	assert_int_equal(sim_w1_write(&zc, 31.3, false), 0);
	assert_int_equal(tsens_read(&tc, &mC), TSENS_OK);
	assert_int_equal(mC, 31312);
	unlink(zc.sensor_path);
	snprintf(zc.sensor_path, sizeof(zc.sensor_path), "%s/w1_slave", dir);
	unlink(zc.sensor_path);
	rmdir(dir);
	snprintf(dir, sizeof(dir), "%s/bus/w1/devices", root);
	rmdir(dir);
	snprintf(dir, sizeof(dir), "%s/bus/w1", root);
	rmdir(dir);
	snprintf(dir, sizeof(dir), "%s/bus", root);
	rmdir(dir);
	rmdir(root);
}

static void fault_commands_are_parsed_strictly(void **state)
{
	static const struct {
		const char *line;
		enum sim_cmd_kind kind;
		uint32_t target;
		bool on;
		uint8_t bits;
	} good[] = {
		{"servo-silent 2 on", SIM_CMD_SERVO_SILENT, 2, true, 0},
		{"servo-silent 2 off\n", SIM_CMD_SERVO_SILENT, 2, false, 0},
		{"servo-silent 252 on", SIM_CMD_SERVO_SILENT, 252, true, 0},
		{"hw-error 1 0x20", SIM_CMD_HW_ERROR, 1, true, 0x20},
		{"hw-error 3 4", SIM_CMD_HW_ERROR, 3, true, 4},
		{"sensor-frozen 1 on", SIM_CMD_SENSOR_FROZEN, 1, true, 0},
		{"sensor-detached 4 off", SIM_CMD_SENSOR_DETACHED, 4, false, 0},
		{"sensor-crc 2 on", SIM_CMD_SENSOR_CRC, 2, true, 0},
		{"heater-disconnected 3\ton", SIM_CMD_HEATER_DISCONNECTED, 3, true, 0},
		{"clamp on", SIM_CMD_CLAMP, 0, true, 0},
		{"clamp off\n", SIM_CMD_CLAMP, 0, false, 0},
	};
	static const char *const bad[] = {
		"", "\n", " servo-silent 2 on", "servo-silent  2 on", "servo-silent 2 on ",
		"servo-silent 253 on", "servo-silent 2 maybe", "servo-silent 2 ON", "servo-silent 2",
		"servo-silent 2 on x", "servo-silent -1 on", "servo-silent 0x on", "servo-silent 1e1 on",
		"servo-silent 2 on\nhw-error 1 1", "servo-silent 2 on\r", "servo-silent nan on",
		"servo-silent inf on", "servo-silent 00002 on", "sensor-frozen 0 on", "sensor-frozen 5 on",
		"hw-error 1 0", "hw-error 1 0x100", "hw-error 1 nan", "hw-error 1 on", "hw-error 1",
		"fly 1 on", "servo-silent", "SERVO-SILENT 2 on",
		"clamp", "clamp ON", "clamp 1 on", "clamp on x", "clamp  on", "clamp nan", "clamp inf",
		"sensor-crc 1 on xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx",
	};
	const struct sim_cmd sentinel = {.kind = SIM_CMD_SENSOR_CRC, .target = 77, .bits = 9};

	(void)state;
	for (size_t i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
		struct sim_cmd c = sentinel;
		const char *why = NULL;

		assert_int_equal(sim_cmd_parse(good[i].line, &c, &why), 0);
		assert_int_equal(c.kind, good[i].kind);
		assert_int_equal(c.target, good[i].target);
		assert_int_equal(c.on, good[i].on);
		assert_int_equal(c.bits, good[i].bits);
	}
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		struct sim_cmd c = sentinel;
		const char *why = NULL;

		if (sim_cmd_parse(bad[i], &c, &why) != -EINVAL)
			fail_msg("accepted: '%s'", bad[i]);
		assert_non_null(why);
		assert_memory_equal(&c, &sentinel, sizeof(c)); /* untouched */
	}
}

static void commands_act_on_the_plant_or_change_nothing(void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t;
	struct sim_cmd cmd;
	const char *why = NULL;
	const bool on[2] = {true, true}, alive[2] = {true, true};
	uint8_t tx[32], rx[256];
	size_t sil;

	(void)state;
	config(&c, SIM_MEDIUM_AIR, 2);
	c.ambient_c = 15;
	p = plant_new(&c);
	/* servo-silent: ID 2 hears but its bytes never leave; 1 answers */
	assert_int_equal(sim_cmd_parse("servo-silent 2 on", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	assert_int_equal(bus(p, tx, dxl_build_ping(tx, sizeof(tx), 2), rx, sizeof(rx), &sil), 0);
	assert_int_equal(sil, 1);
	assert_int_equal(bus(p, tx, dxl_build_ping(tx, sizeof(tx), 1), rx, sizeof(rx), &sil), 14);
	assert_int_equal(sil, 0);
	assert_int_equal(sim_cmd_parse("servo-silent 2 off", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	assert_int_equal(bus(p, tx, dxl_build_ping(tx, sizeof(tx), 2), rx, sizeof(rx), &sil), 14);
	/* no such servo or zone: refused, nothing changed */
	sim_plant_truth(p, &t);
	assert_int_equal(sim_cmd_parse("servo-silent 9 on", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), -ENOENT);
	assert_int_equal(sim_cmd_parse("sensor-frozen 3 on", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), -ENOENT);
	assert_non_null(strstr(why, "zone"));
	assert_int_equal(sim_plant_zone_faults(p, 0) | sim_plant_zone_faults(p, 1), 0);
	/* hw-error: the servo's status says so */
	assert_int_equal(sim_cmd_parse("hw-error 3 0x20", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	sim_plant_truth(p, &t);
	assert_int_equal(t.arm[2].hw_error, 0x20);
	/* detached reads the ambient; disconnected does not heat */
	assert_int_equal(sim_cmd_parse("sensor-detached 1 on", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	assert_int_equal(sim_cmd_parse("heater-disconnected 2 on", &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
	for (int k = 0; k < 2000; k++)
		sim_plant_step(p, on, alive);
	sim_plant_truth(p, &t);
	assert_float_equal(t.zone[0].sensor_c, 15.0, 1e-12);
	assert_int_equal(t.zone[0].faults, SIM_FAULT_SENSOR_DETACHED);
	assert_int_equal(t.zone[0].heater_on, 1);
	assert_true(t.zone[0].heater_c > 20.5);
	assert_int_equal(t.zone[1].heater_on, 0);
	assert_float_equal(t.zone[1].heater_c, 20.0, 0.01); /* cooling toward 15 at most */
	assert_int_equal(t.zone[1].faults, SIM_FAULT_HEATER_DISCONNECTED);
	sim_plant_free(p);
}

static void medium_commands_are_parsed_strictly(void **state)
{
	static const struct {
		const char *line;
		enum sim_medium medium;
		int32_t ambient_c;
	} good[] = {
		{"medium water 5", SIM_MEDIUM_WATER, 5},
		{"medium air 20\n", SIM_MEDIUM_AIR, 20},
		{"medium rowing -10", SIM_MEDIUM_ROWING, -10},
		{"medium air 0", SIM_MEDIUM_AIR, 0},
		{"medium water 50", SIM_MEDIUM_WATER, 50},
		{"medium air -20", SIM_MEDIUM_AIR, -20},
		{"medium\twater\t15", SIM_MEDIUM_WATER, 15},
	};
	static const char *const bad[] = {
		"medium", "medium water", "medium water 5 x", "medium sea 5", "medium WATER 5",
		"MEDIUM water 5", "medium water 5.0", "medium water 5.5", "medium water 51",
		"medium water -21", "medium water nan", "medium water inf", "medium water -inf",
		"medium water +5", "medium water 05", "medium water -0", "medium water 0x10",
		"medium water 1e1", "medium water -", "medium water 5 ", "medium  water 5",
		"medium water 1000", "medium water 5C", "medium 5 water", "medium air on",
		"medium water 5\r", "medium water 5\nmedium air 20",
	};
	const struct sim_cmd sentinel = {.kind = SIM_CMD_SENSOR_CRC, .target = 77, .bits = 9,
					 .medium = SIM_MEDIUM_ROWING, .ambient_c = 33};

	(void)state;
	for (size_t i = 0; i < sizeof(good) / sizeof(good[0]); i++) {
		struct sim_cmd c = sentinel;
		const char *why = NULL;

		assert_int_equal(sim_cmd_parse(good[i].line, &c, &why), 0);
		assert_int_equal(c.kind, SIM_CMD_MEDIUM);
		assert_int_equal(c.medium, good[i].medium);
		assert_int_equal(c.ambient_c, good[i].ambient_c);
	}
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		struct sim_cmd c = sentinel;
		const char *why = NULL;

		if (sim_cmd_parse(bad[i], &c, &why) != -EINVAL)
			fail_msg("accepted: '%s'", bad[i]);
		assert_non_null(why);
		assert_memory_equal(&c, &sentinel, sizeof(c));
	}
}

static void medium(struct sim_plant *p, const char *line)
{
	struct sim_cmd cmd;
	const char *why = NULL;

	assert_int_equal(sim_cmd_parse(line, &cmd, &why), 0);
	assert_int_equal(sim_plant_command(p, &cmd, &why), 0);
}

/* Seconds of unheated steps until zone 1 is solid (liquid < 0.01), at most @max_s; -1 never. */
static double seconds_to_solid(struct sim_plant *p, double max_s)
{
	struct sim_truth t;

	for (long k = 1; k <= lround(max_s / SIM_STEP_S); k++) {
		sim_plant_step(p, NULL, NULL);
		if (k % 100 == 0) {
			sim_plant_truth(p, &t);
			if (t.zone[0].liquid < 0.01)
				return k * SIM_STEP_S;
		}
	}
	return -1;
}

/* models.md 3: melted gallium in 20 degC water does not refreeze without
 * a seed, in 5 degC water it is solid about 85 s after the heater goes
 * off. The command moves a melted joint from air into the water: its heat
 * and phase come along, only the surroundings change. */
static void the_medium_command_puts_a_melted_joint_in_water_where_only_cold_water_freezes_it(
	void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t;
	double solid_s;

	(void)state;
	config(&c, SIM_MEDIUM_AIR, 1);
	c.initial_c = 40;
	p = plant_new(&c);
	sim_plant_truth(p, &t);
	assert_int_equal(t.medium, SIM_MEDIUM_AIR);
	assert_int_equal(t.medium_changes, 0);
	assert_float_equal(t.ambient_c, 20.0, 0);
	medium(p, "medium water 20");
	sim_plant_truth(p, &t);
	assert_int_equal(t.medium, SIM_MEDIUM_WATER);
	assert_int_equal(t.medium_changes, 1);
	assert_float_equal(t.zone[0].liquid, 1.0, 0);   /* the phase came along */
	assert_float_equal(t.zone[0].gallium_c, 40.0, 1e-9);
	assert_true(seconds_to_solid(p, 300) < 0);      /* supercooled, not frozen */
	sim_plant_truth(p, &t);
	assert_float_equal(t.zone[0].gallium_c, 20.0, 0.5);
	assert_float_equal(t.zone[0].liquid, 1.0, 0);
	sim_plant_free(p);

	p = plant_new(&c);
	medium(p, "medium water 5");
	solid_s = seconds_to_solid(p, 300);
	print_message("40 degC liquid joint into 5 degC water: solid after %.1f s\n", solid_s);
	assert_true(solid_s > 40 && solid_s < 150);
	sim_plant_truth(p, &t);
	assert_float_equal(t.ambient_c, 5.0, 0);
	/* out of the water: air again, the same joint */
	medium(p, "medium air 20");
	sim_plant_truth(p, &t);
	assert_int_equal(t.medium, SIM_MEDIUM_AIR);
	assert_int_equal(t.medium_changes, 2);
	assert_true(t.zone[0].liquid < 0.01);
	sim_plant_free(p);
}

/* The arms' fluid follows: a plant started in air and put in water loads
 * the servo as one started in water does. A command sim_cmd_parse would
 * refuse changes nothing. */
static void the_medium_command_gives_the_arms_water_and_a_bad_one_changes_nothing(void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t, before;
	struct sim_cmd bad = {.kind = SIM_CMD_MEDIUM, .medium = SIM_MEDIUM_WATER, .ambient_c = 51};
	const char *why = NULL;
	double load = 0;

	(void)state;
	config(&c, SIM_MEDIUM_AIR, 1);
	p = plant_new(&c);
	sim_plant_truth(p, &before);
	assert_int_equal(sim_plant_command(p, &bad, &why), -EINVAL);
	assert_non_null(why);
	bad.ambient_c = 5;
	bad.medium = (enum sim_medium)3;
	assert_int_equal(sim_plant_command(p, &bad, &why), -EINVAL);
	sim_plant_truth(p, &t);
	assert_memory_equal(&t, &before, sizeof(t));
	medium(p, "medium water 20");
	write_reg(p, 1, DXL_ADDR_TORQUE_ENABLE, 1, 1);
	write_reg(p, 1, DXL_ADDR_GOAL_POSITION, 2048 + 455, 4); /* +40 deg */
	for (int k = 0; k < 150; k++) {
		sim_plant_step(p, NULL, NULL);
		sim_plant_truth(p, &t);
		if (fabs(t.arm[0].load_nm) > fabs(load))
			load = t.arm[0].load_nm;
	}
	assert_true(load < -0.05); /* as the_water_loads_the_emulated_servo_and_pushes_the_body's water */
	sim_plant_free(p);
}

static void the_wire_takes_ten_bits_a_byte_and_the_latency_timer(void **state)
{
	struct sim_wire w;

	(void)state;
	sim_wire_init(&w, 1000000, true, 1);
	assert_int_equal(w.byte_ns, 10000);
	assert_int_equal(w.latency_ns, 1000000);
	/* a 14-byte ping at t = 1 ms, then two 14-byte replies (return delay 0) */
	assert_int_equal(sim_wire_receive(&w, 1000000, 14), 1140000);
	assert_int_equal(sim_wire_reply(&w, 1140000, 0, 14), 1280000);
	assert_int_equal(sim_wire_reply(&w, 1140000, 0, 14), 1420000);
	/* a Return Delay Time longer than the line's use waits for itself */
	assert_int_equal(sim_wire_reply(&w, 1140000, 500000, 10), 1740000);
	/* host bytes read while the line is busy go after */
	assert_int_equal(sim_wire_receive(&w, 1700000, 1), 1750000);
	sim_wire_init(&w, 4500000, true, 0);
	assert_int_equal(w.byte_ns, 2222);
	sim_wire_init(&w, 1000000, false, 0);
	assert_int_equal(sim_wire_receive(&w, 5, 100), 5);
	assert_int_equal(sim_wire_reply(&w, 5, 0, 100), 5);
}

/* @n bytes whose last one finished crossing the line at @last_ns, 10 us
 * apart (1 Mbaud): through the adapter; each byte's delivery into @out. */
static void usb(struct sim_wire *w, int64_t last_ns, size_t n, int64_t *out)
{
	int64_t arrive[128];

	assert_true(n <= 128);
	for (size_t k = 0; k < n; k++)
		arrive[k] = last_ns - (int64_t)(n - 1 - k) * 10000;
	sim_wire_usb(w, arrive, out, n);
}

/* The FTDI latency timer as AN232B-04 states it: restarted by every USB
 * packet, a packet when it runs out (status bytes only on an idle line) or
 * when 62 data bytes are held. The clock is the test's: times are exact. */
static void the_adapter_sends_at_its_latency_timer_or_a_full_packet(void **state)
{
	struct sim_wire w;
	int64_t d[128];

	(void)state;
	sim_wire_init(&w, 1000000, true, 1);
	/* A 15-byte reply ending at 1.15 ms: the idle timer ran out at 1 ms,
	 * so the reply waits for 2 ms (0.85 ms), not for 1.15 + 1 ms. */
	usb(&w, 1150000, 15, d);
	for (int k = 0; k < 15; k++)
		assert_int_equal(d[k], 2000000);
	/* Ending at 2.4 ms: the packet at 2 ms restarted the timer; 0.6 ms. */
	usb(&w, 2400000, 15, d);
	assert_int_equal(d[0], 3000000);
	assert_int_equal(d[14], 3000000);
	/* 84 bytes from 3.01 ms: the 62nd (at 3.62 ms) fills a packet, which
	 * goes at once and restarts the timer; the other 22 wait for it, a
	 * full 1 ms. */
	usb(&w, 3840000, 84, d);
	assert_int_equal(d[0], 3620000);
	assert_int_equal(d[61], 3620000);
	assert_int_equal(d[62], 4620000);
	assert_int_equal(d[83], 4620000);
	/* A reply across the timeout at 5.62 ms: what came before it goes
	 * with it; a byte arriving as it runs out, and the rest, at the next. */
	usb(&w, 5670000, 10, d);
	assert_int_equal(d[0], 5620000); /* arrived at 5.58 ms */
	assert_int_equal(d[3], 5620000); /* at 5.61 ms */
	assert_int_equal(d[4], 6620000); /* at 5.62 ms */
	assert_int_equal(d[9], 6620000);
	/* Idle for 3.5 ms: the timeouts kept their phase. */
	usb(&w, 10200000, 1, d);
	assert_int_equal(d[0], 10620000);
	/* No adapter: as they arrive. */
	sim_wire_init(&w, 1000000, true, 0);
	usb(&w, 1150000, 3, d);
	assert_int_equal(d[0], 1130000);
	assert_int_equal(d[2], 1150000);
}

/* The plant step (and the truth, and the commands) is the 1 ms loop of a
 * real-time simulator: nothing allocated. */
static void stepping_never_allocates(void **state)
{
	struct sim_config c;
	struct sim_plant *p;
	struct sim_truth t;
	struct sim_cmd cmd, clamp, water;
	const char *why;
	const bool on[4] = {true, false, true, false}, alive[4] = {true, true, true, true};
	uint8_t tx[32], rx[256];
	size_t sil;

	(void)state;
	config(&c, SIM_MEDIUM_ROWING, 4);
	p = plant_new(&c);
	assert_int_equal(sim_cmd_parse("servo-silent 4 on", &cmd, &why), 0);
	assert_int_equal(sim_cmd_parse("clamp on", &clamp, &why), 0);
	assert_int_equal(sim_cmd_parse("medium water 5", &water, &why), 0);
	write_reg(p, 1, DXL_ADDR_TORQUE_ENABLE, 1, 1);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int k = 0; k < 2000; k++) {
		sim_plant_step(p, on, alive);
		sim_plant_truth(p, &t);
	}
	sim_plant_command(p, &cmd, &why);
	sim_plant_command(p, &clamp, &why);
	assert_int_equal(sim_plant_command(p, &water, &why), 0);
	for (int k = 0; k < 200; k++)
		sim_plant_step(p, on, alive);
	bus(p, tx, dxl_build_ping(tx, sizeof(tx), 4), rx, sizeof(rx), &sil);
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(sil, 1);
	sim_plant_free(p);
}

/*
 * sensor-frozen: the file becomes a FIFO nobody writes, so a reader hangs
 * in open() as on a hung 1-Wire bus, and tsens's reader sees no fresh
 * sample (its read outlives read_timeout_ms: TSENS_SENSOR_TIMEOUT, the age
 * growing). Before, the file was only no longer rewritten: every read
 * still gave a good sample, and aalr-rt never saw the sensor stop.
 * Released and written again, it is a regular file that reads back.
 */
static void a_frozen_sensor_file_hangs_its_reader_until_released(void **state)
{
	char root[] = "/tmp/sim-w1f-XXXXXX", dir[96], cmd[128];
	struct sim_zone_config zc = {0};
	struct tsens_config tc = {.kind = TSENS_DS18B20, .w1_id = "28-000000000001",
				  .min_mC = -55000, .max_mC = 125000, .read_timeout_ms = 200};
	struct tsens_reader *r = NULL;
	enum tsens_status st = TSENS_OK;
	int64_t age_ns = 0;
	int32_t mC = 0;
	struct stat sb;

	(void)state;
	assert_non_null(mkdtemp(root));
	tc.root = root;
	snprintf(dir, sizeof(dir), "%s/bus/w1/devices/28-000000000001", root);
	snprintf(cmd, sizeof(cmd), "mkdir -p %s", dir);
	assert_int_equal(system(cmd), 0);
	snprintf(zc.sensor_path, sizeof(zc.sensor_path), "%s/w1_slave", dir);
	assert_int_equal(sim_w1_write(&zc, 25.0, false), 0);
	assert_int_equal(sim_w1_hang(&zc), 0);
	assert_int_equal(stat(zc.sensor_path, &sb), 0);
	assert_true(S_ISFIFO(sb.st_mode));
	assert_int_equal(tsens_reader_start(&r, &tc, 100, NULL, 0), 0);
	for (int i = 0; i < 1000 && st != TSENS_SENSOR_TIMEOUT; i++) { /* 10 s at most */
		usleep(10000);
		st = tsens_latest(r, &mC, &age_ns);
	}
	assert_int_equal(st, TSENS_SENSOR_TIMEOUT);
	assert_int_equal(mC, TSENS_NO_TEMP_MC); /* no sample ever came */
	assert_true(age_ns == INT64_MAX);
	sim_w1_release(&zc); /* the blocked reader goes: its thread can end */
	tsens_reader_stop(r);
	assert_int_equal(sim_w1_write(&zc, 26.0, false), 0);
	assert_int_equal(stat(zc.sensor_path, &sb), 0);
	assert_true(S_ISREG(sb.st_mode));
	assert_int_equal(tsens_read(&tc, &mC), TSENS_OK);
	assert_int_equal(mC, 26000);
	snprintf(cmd, sizeof(cmd), "rm -rf %s", root);
	assert_int_equal(system(cmd), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(a_heated_zone_rises_and_in_water_it_rises_slower),
		cmocka_unit_test(a_joint_started_above_the_melting_point_is_liquid),
		cmocka_unit_test(the_water_loads_the_emulated_servo_and_pushes_the_body),
		cmocka_unit_test(the_clamp_torque_is_k_j_times_the_deflection_and_refuses_nan),
		cmocka_unit_test(a_clamped_servo_carries_the_joints_spring_by_its_phase),
		cmocka_unit_test(clamp_off_frees_the_arm),
		cmocka_unit_test(bad_configurations_are_refused),
		cmocka_unit_test(a_dead_writers_heater_file_counts_as_off),
		cmocka_unit_test(a_replaced_heater_file_is_read_again),
		cmocka_unit_test(the_w1_slave_file_reads_back_through_tsens),
		cmocka_unit_test(a_frozen_sensor_file_hangs_its_reader_until_released),
		cmocka_unit_test(fault_commands_are_parsed_strictly),
		cmocka_unit_test(commands_act_on_the_plant_or_change_nothing),
		cmocka_unit_test(medium_commands_are_parsed_strictly),
		cmocka_unit_test(the_medium_command_puts_a_melted_joint_in_water_where_only_cold_water_freezes_it),
		cmocka_unit_test(the_medium_command_gives_the_arms_water_and_a_bad_one_changes_nothing),
		cmocka_unit_test(the_wire_takes_ten_bits_a_byte_and_the_latency_timer),
		cmocka_unit_test(the_adapter_sends_at_its_latency_timer_or_a_full_packet),
		cmocka_unit_test(stepping_never_allocates),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

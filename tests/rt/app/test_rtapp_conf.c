/* SPDX-License-Identifier: MIT */
/* The configuration file mapped to every module's config (app_conf.c). */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "rtapp.h"

#define MS 1000000LL

static struct aalr_conf conf;
static struct rtapp_config cfg;

static void load(const char *file)
{
	char path[256], err[320];

	snprintf(path, sizeof(path), "%s/%s", AALR_CONFIG_DIR, file);
	assert_int_equal(aalr_conf_load(&conf, path, err, sizeof(err)), 0);
	assert_int_equal(rtapp_config_from_conf(&cfg, &conf, false, err, sizeof(err)), 0);
	assert_string_equal(err, "");
}

static void sim_ini_maps_to_four_arms_four_zones_on_the_pty(void **state)
{
	(void)state;
	load("sim.ini");
	assert_int_equal(cfg.n_arms, 4);
	assert_int_equal(cfg.ctrl.n_arms, 4);
	assert_int_equal(cfg.n_zones, 4);
	assert_int_equal(cfg.ctrl.period_ns, 4 * MS);
	assert_int_equal(cfg.rt.period_ns, 4 * MS);
	assert_int_equal(cfg.rt.priority, 80);
	assert_int_equal(cfg.rt.cpu_mask, 1u << 1);
	assert_true(cfg.rt.allow_degraded);
	assert_true(cfg.process.allow_degraded);
	assert_false(cfg.rt.dma_latency_hold);
	/* arm 2 is mounted the other way: -65 .. 65 deg of stroke is still
	 * 115 .. 245 deg of servo; its register limits round outward */
	assert_int_equal(cfg.ctrl.arm[1].direction, -1);
	assert_true(cfg.ctrl.arm[1].min_deg == 115 && cfg.ctrl.arm[1].max_deg == 245);
	assert_int_equal(cfg.lo_raw[1], 1308); /* floor(115 * 4096 / 360 = 1308.4) */
	assert_int_equal(cfg.hi_raw[1], 2788); /* ceil(2787.6) */
	for (uint32_t i = 0; i < 4; i++) {
		assert_int_equal(cfg.servo_id[i], i + 1);
		assert_int_equal(cfg.ctrl.arm[i].zone, (int)i);
	}
	assert_int_equal(cfg.watchdog_units, 50); /* 1 s */
	assert_int_equal(cfg.return_delay_us, 0);
	assert_int_equal(cfg.margin_us, 2000);
	assert_false(cfg.blocking);
	assert_string_equal(cfg.link.path, "/tmp/aalr-sim/dxl");
	assert_int_equal(cfg.link.baud, 4000000);
	assert_int_equal(cfg.ctrl.servo_timeout_ns, 800 * MS);
	assert_int_equal(cfg.ctrl.lease_timeout_ns, 1000 * MS);
	assert_int_equal(cfg.ctrl.lease_grace_ns, 5000 * MS);
	assert_int_equal(cfg.ctrl.overrun_fault_count, 10);
	assert_int_equal(cfg.heater[0].backend, HEATER_FILE);
	assert_string_equal(cfg.heater[0].path, "/tmp/aalr-sim/heater.1");
	assert_int_equal(cfg.sensor[3][0].kind, TSENS_DS18B20);
	assert_string_equal(cfg.sensor[3][0].root, "/tmp/aalr-sim/sys");
	assert_string_equal(cfg.sensor[3][0].w1_id, "28-000000000004");
	assert_int_equal(cfg.n_sensors[0], 1);
	assert_true(cfg.ctrl.zone[0].pid.out_max == 1 && cfg.ctrl.zone[0].pid.target_max_c == 50);
	assert_true(cfg.ctrl.zone[0].safe.max_c - cfg.ctrl.zone[0].safe.target_margin_c == 50);
	assert_string_equal(cfg.where.name, "/aalr");
	assert_int_equal(cfg.where.transport, AALR_SHM_POSIX);
	assert_true(cfg.ctrl.env.amplitude_max_deg == 120 && cfg.ctrl.env.freq_max_hz == 2);
}

static void aalr_ini_maps_the_heaters_to_gpio_lines(void **state)
{
	(void)state;
	load("aalr.ini");
	assert_int_equal(cfg.heater[0].backend, HEATER_GPIOD);
	assert_string_equal(cfg.heater[0].chip, "pinctrl-rp1");
	assert_false(cfg.rt.allow_degraded);
}

static void zones_are_compacted_and_arms_follow_them(void **state)
{
	static const char text[] =
		"[bus]\nport = /dev/null\n"
		"[arm.1]\nservo_id = 3\nmin_deg = -65\nmax_deg = 65\nzone = 3\n"
		"[arm.2]\nservo_id = 4\nmin_deg = -65\nmax_deg = 65\n"
		"[zone.3]\nbackend = file\nvalue_file = /tmp/h3\nsensor = ds18b20\n"
		"sensor_path = /sys/bus/w1/devices/28-000000000003/w1_slave\n";
	char err[320];

	(void)state;
	assert_int_equal(aalr_conf_load_string(&conf, "t.ini", text, err, sizeof(err)), 0);
	assert_int_equal(rtapp_config_from_conf(&cfg, &conf, true, err, sizeof(err)), 0);
	assert_int_equal(cfg.n_zones, 1);
	assert_int_equal(cfg.ctrl.arm[0].zone, 0);
	assert_int_equal(cfg.ctrl.arm[1].zone, -1);
	assert_int_equal(cfg.servo_id[0], 3);
	assert_string_equal(cfg.heater[0].path, "/tmp/h3");
	assert_true(cfg.rt.allow_degraded); /* from the flag */
	assert_int_equal(cfg.rt.cpu_mask, 1u << 1); /* the file's default CPU */
}

/* Four servos at 4 Mbit/s fit a 2 ms period; at 1 Mbit/s the wire and the
 * latency timer alone are more than it, and aalr-rt says so. */
static void the_bus_budget_warns_when_a_cycle_does_not_fit_the_period(void **state)
{
	struct rtapp_bus_budget b;
	char why[320];

	(void)state;
	load("sim.ini");
	rtapp_bus_budget(&cfg, &b);
	assert_int_equal(b.bytes, 136);
	assert_int_equal(b.wire_ns, 340000);
	assert_int_equal(b.latency_ns, 1 * MS);
	assert_int_equal(b.total_ns, 1340000);
	assert_false(rtapp_bus_budget_warning(&cfg, why, sizeof(why)));
	assert_string_equal(why, "");
	cfg.rt.period_ns = 2 * MS; /* aalr.ini's 500 Hz */
	assert_false(rtapp_bus_budget_warning(&cfg, why, sizeof(why)));
	cfg.link.baud = 1000000;
	assert_true(rtapp_bus_budget_warning(&cfg, why, sizeof(why)));
	assert_string_equal(why, "bus: 4 servo(s) need 136 bytes a cycle, 1360 us at 1000000 bit/s "
				 "+ 0 us return delay + 1000 us latency timer = 2360 us > "
				 "rt.period_us 2000: replies will be missed (raise bus.baud or "
				 "rt.period_us)");
	cfg.rt.period_ns = 2360000; /* exactly full still fits */
	assert_false(rtapp_bus_budget_warning(&cfg, why, sizeof(why)));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_bus_budget_warns_when_a_cycle_does_not_fit_the_period),
		cmocka_unit_test(sim_ini_maps_to_four_arms_four_zones_on_the_pty),
		cmocka_unit_test(aalr_ini_maps_the_heaters_to_gpio_lines),
		cmocka_unit_test(zones_are_compacted_and_arms_follow_them),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

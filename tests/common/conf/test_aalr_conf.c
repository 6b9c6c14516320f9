/* SPDX-License-Identifier: MIT */
/* aalr_conf: the example files load, every bad line is refused with its
 * FILE:LINE: section.key and changes nothing, print loads back equal. */
#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_conf.h"
#include "conf_internal.h"
#include "envelope.h"
#include "tsafe.h"

#ifndef AALR_CONFIG_DIR
#error "AALR_CONFIG_DIR: the config/ folder of the source tree"
#endif

static char err[512];

/* Lines 1..12; what a case appends starts at line 13. */
static const char base[] =
	"[bus]\n"
	"port = /dev/ttyUSB0\n"
	"[arm.1]\n"
	"servo_id = 1\n"
	"min_deg = -65\n"
	"max_deg = 65\n"
	"zone = 1\n"
	"[zone.1]\n"
	"backend = file\n"
	"value_file = /tmp/h1\n"
	"sensor = ds18b20\n"
	"sensor_path = /sys/bus/w1/devices/28-000000000001/w1_slave\n";

#define ZONE2(extra) \
	"[zone.2]\nbackend = file\nvalue_file = /tmp/h2\nsensor = ds18b20\n" \
	"sensor_path = /sys/bus/w1/devices/28-000000000002/w1_slave\n" extra

static char *with_base(const char *tail)
{
	size_t n = strlen(base) + strlen(tail) + 1;
	char *s = malloc(n);

	assert_non_null(s);
	snprintf(s, n, "%s%s", base, tail);
	return s;
}

/* Load @text into a struct filled with a pattern; on failure the pattern
 * must still be there, byte for byte. */
static int load_over_pattern(const char *text, struct aalr_conf *out)
{
	static struct aalr_conf c, before;
	int ret;

	memset(&c, 0xA5, sizeof(c));
	memcpy(&before, &c, sizeof(c));
	ret = aalr_conf_load_string(&c, "t.ini", text, err, sizeof(err));
	if (ret != 0)
		assert_memory_equal(&c, &before, sizeof(c));
	if (out)
		memcpy(out, &c, sizeof(c));
	return ret;
}

static void the_three_example_files_load(void **state)
{
	struct aalr_conf c;

	(void)state;
	assert_int_equal(aalr_conf_load(&c, AALR_CONFIG_DIR "/aalr.ini", err, sizeof(err)), 0);
	assert_string_equal(err, "");
	assert_int_equal(c.n_arms, 4);
	assert_int_equal(c.n_zones, 4);
	assert_int_equal(c.bus.usb_vid, 0x0403);
	assert_int_equal(c.bus.usb_pid, 0x6014);
	assert_string_equal(c.bus.port, "");
	assert_int_equal(c.bus.baud, 4000000);
	assert_int_equal(c.rt.period_us, 2000);
	assert_int_equal(c.rt.dma_latency_us, 0);
	for (unsigned i = 0; i < 4; i++) {
		assert_true(c.arms[i].present);
		assert_int_equal(c.arms[i].servo_id, i + 1);
		assert_int_equal(c.arms[i].zone, i + 1);
		assert_int_equal(c.zones[i].backend, AALR_CONF_HEATER_GPIO);
		assert_string_equal(c.zones[i].chip, "pinctrl-rp1");
		assert_string_equal(c.zones[i].sensor_path.root, "/sys");
	}
	assert_int_equal(c.arms[1].direction, -1);
	assert_int_equal(c.shm.transport, AALR_CONF_SHM_SEALED);
	assert_string_equal(c.shm.group, "aalr");

	assert_int_equal(aalr_conf_load(&c, AALR_CONFIG_DIR "/sim.ini", err, sizeof(err)), 0);
	assert_int_equal(c.n_arms, 4);
	assert_int_equal(c.n_zones, 4);
	assert_string_equal(c.bus.port, "/tmp/aalr-sim/dxl");
	assert_string_equal(c.bus.port, c.sim.link);
	assert_int_equal(c.zones[2].backend, AALR_CONF_HEATER_FILE);
	assert_string_equal(c.zones[2].value_file, "/tmp/aalr-sim/heater.3");
	assert_string_equal(c.zones[2].sensor_path.root, "/tmp/aalr-sim/sys");
	assert_string_equal(c.zones[2].sensor_path.w1_id, "28-000000000003");
	assert_false(c.zones[2].sensor_path.w1_temperature_file);
	assert_true(c.sim.wire_pacing);
	assert_false(c.sim.clamp);

	assert_int_equal(aalr_conf_load(&c, AALR_CONFIG_DIR "/bench-rig.ini", err, sizeof(err)), 0);
	assert_int_equal(c.n_arms, 1);
	assert_int_equal(c.n_zones, 1);
	assert_false(c.arms[1].present);
}

static void a_minimal_file_takes_every_default(void **state)
{
	struct aalr_conf c, d;

	(void)state;
	assert_int_equal(load_over_pattern(base, &c), 0);
	aalr_conf_default(&d);
	assert_memory_equal(&c.rt, &d.rt, sizeof(d.rt));
	assert_memory_equal(&c.lease, &d.lease, sizeof(d.lease));
	assert_memory_equal(&c.envelope, &d.envelope, sizeof(d.envelope));
	assert_memory_equal(&c.shm, &d.shm, sizeof(d.shm));
	assert_memory_equal(&c.sim, &d.sim, sizeof(d.sim));
	assert_int_equal(c.rt.period_us, 2000);
	assert_int_equal(c.rt.priority, 80);
	assert_int_equal(c.rt.cpu, 1);
	assert_int_equal(c.rt.dma_latency_us, -1);
	assert_false(c.rt.allow_degraded);
	assert_int_equal(c.bus.mode, AALR_CONF_BUS_SPLIT);
	assert_int_equal(c.bus.watchdog_ms, 100);
	assert_int_equal(c.arms[0].direction, 1);
	assert_true(c.arms[0].zero_offset_deg == 180);
	assert_true(c.zones[0].kp == 0.25);
	assert_int_equal(c.n_arms, 1);
	assert_int_equal(c.n_zones, 1);
	assert_string_equal(c.shm.name, "/aalr");
}

/* The config file's defaults are the control laws' own, so a key left out
 * means what rt/ctl would have chosen. */
static void the_defaults_are_tsafes_and_the_envelopes(void **state)
{
	struct tsafe_config t;
	struct envelope e;
	struct aalr_conf c;
	const struct aalr_conf_zone *z = &c.zones[0];
	const int64_t ms = 1000000;

	(void)state;
	aalr_conf_default(&c);
	tsafe_config_default(&t);
	envelope_default(&e);
	assert_true(z->min_c == t.min_c && z->max_c == t.max_c);
	assert_true(z->max_c - z->target_max_c == t.target_margin_c);
	assert_true(z->reset_hyst_c == t.reset_hyst_c);
	assert_true(z->stale_ms * ms == t.stale_ns);
	assert_true(z->fail_margin_c == t.fail_margin_c && z->fail_ms * ms == t.fail_ns);
	assert_true(z->melt_band_c == t.melt_band_c);
	assert_true(z->runaway_hyst_c == t.runaway_hyst_c && z->runaway_ms * ms == t.runaway_ns);
	assert_true(z->unreachable_ms * ms == t.unreachable_ns);
	assert_true(z->disagree_c == t.disagree_c && z->disagree_ms * ms == t.disagree_ns);
	assert_true(z->lease_ms * ms == t.lease_ns);
	assert_true(z->medium_grace_ms * ms == t.medium_grace_ns);
	assert_true(z->ambient_margin_c == t.ambient_margin_c);
	assert_true(c.envelope.max_amplitude_deg == e.amplitude_max_deg);
	assert_true(c.envelope.max_freq_hz == e.freq_max_hz);
	assert_int_equal(c.envelope.max_accel_reg, e.accel_reg_max);
	assert_true(c.envelope.max_offset_deg == e.offset_max_deg);
	/* the default arm limits are the envelope's positions */
	assert_int_equal(load_over_pattern(base, &c), 0);
	assert_true(c.arms[0].min_deg == e.pos_min_deg && c.arms[0].max_deg == e.pos_max_deg);
}

struct bad {
	const char *tail;   /* appended to base (line 13 on), or the whole text */
	bool whole;
	const char *want;   /* the exact reason */
};

static const struct bad bad_lines[] = {
	{"[foo]\nx = 1\n", false, "t.ini:13: foo: unknown section"},
	{"[arm.7]\nservo_id = 7\n", false, "t.ini:13: arm.7: no such section (arm.1 .. arm.4)"},
	{"[zone.0]\nline = 1\n", false, "t.ini:13: zone.0: no such section (zone.1 .. zone.4)"},
	{"[arm.01]\nservo_id = 7\n", false, "t.ini:13: arm.01: no such section (arm.1 .. arm.4)"},
	{"[arm]\nservo_id = 7\n", false, "t.ini:13: arm: no such section (arm.1 .. arm.4)"},
	{"[rt]\nperiod_ms = 2\n", false, "t.ini:14: rt.period_ms: unknown key"},
	{"[rt]\npriority = 80\npriority = 81\n", false,
	 "t.ini:15: rt.priority: duplicate key (first at line 14)"},
	{"[bus]\nbaud = 57600\n", false, "t.ini:13: bus: duplicate section (first at line 1)"},
	{"[rt]\npriority = 99\n", false, "t.ini:14: rt.priority: 99: want an integer in [1, 98]"},
	{"[rt]\npriority = 0\n", false, "t.ini:14: rt.priority: 0: want an integer in [1, 98]"},
	{"[rt]\nperiod_us = 2000us\n", false,
	 "t.ini:14: rt.period_us: 2000us: want an integer in [250, 20000]"},
	{"[rt]\nperiod_us = 2000.5\n", false,
	 "t.ini:14: rt.period_us: 2000.5: want an integer in [250, 20000]"},
	{"[rt]\nperiod_us = nan\n", false,
	 "t.ini:14: rt.period_us: nan: want an integer in [250, 20000]"},
	{"[rt]\ncpu = 64\n", false, "t.ini:14: rt.cpu: 64: want an integer in [-1, 63]"},
	{"[rt]\nallow_degraded = yes\n", false, "t.ini:14: rt.allow_degraded: yes: want true or false"},
	{"[rt]\npriority =\n", false, "t.ini:14: rt.priority: empty value"},
	{"[rt]\npriority\n", false, "t.ini:14: rt: not a 'key = value' line"},
	{"[rt]\n= 80\n", false, "t.ini:14: rt: a value without a key"},
	{"[rt] x\npriority = 80\n", false, "t.ini:13: rt: text after the section header"},
	{"[rt\npriority = 80\n", false, "t.ini:13: [rt: section header without ']'"},
	{"[envelope]\nmax_freq_hz = nan\n", false,
	 "t.ini:14: envelope.max_freq_hz: nan: want a number in [0.1, 5]"},
	{"[envelope]\nmax_freq_hz = NaN\n", false,
	 "t.ini:14: envelope.max_freq_hz: NaN: want a number in [0.1, 5]"},
	{"[envelope]\nmax_amplitude_deg = inf\n", false,
	 "t.ini:14: envelope.max_amplitude_deg: inf: want a number in [2, 180]"},
	{"[envelope]\nmax_amplitude_deg = 120deg\n", false,
	 "t.ini:14: envelope.max_amplitude_deg: 120deg: want a number in [2, 180]"},
	{"[envelope]\nmax_amplitude_deg = 140\n", false,
	 "t.ini:5: arm.1.min_deg: -65 does not hold envelope.max_amplitude_deg 140 centred (-70)"},
	{"[shm]\ntransport = memfd\n", false, "t.ini:14: shm.transport: memfd: want posix or sealed"},
	{"[shm]\nname = aalr\n", false,
	 "t.ini:14: shm.name: aalr: want '/' and 1 .. 62 characters without '/'"},
	{"[shm]\nsocket = /run/x.sock\n", false,
	 "t.ini:14: shm.socket: applies only with transport = sealed"},
	{"[shm]\ngroup = Aalr\n", false,
	 "t.ini:14: shm.group: Aalr: want a group name ([a-z_][a-z0-9_-]*)"},
	{"[sim]\nmedium = sea\n", false, "t.ini:14: sim.medium: sea: want air, water, or rowing"},
	{"[sim]\nstate_dir = tmp/sim\n", false, "t.ini:14: sim.state_dir: tmp/sim: want an absolute path"},
	{"[sim]\nlink = /tmp/a b\n", false,
	 "t.ini:14: sim.link: /tmp/a b: a blank or control character in it (comments after a value "
	 "start with ' ;')"},
	{"[sim]\ninitial_c = -inf\n", false,
	 "t.ini:14: sim.initial_c: -inf: want a number in [-20, 60]"},
	{"[arm.2]\nservo_id = 2\nmin_deg = -65\n", false, "t.ini: arm.2.max_deg: missing (required)"},
	{"[arm.2]\nservo_id = 253\n", false, "t.ini:14: arm.2.servo_id: 253: want an integer in [0, 252]"},
	{"[arm.2]\ndirection = 0\n", false, "t.ini:14: arm.2.direction: 0: want 1 or -1"},
	{"[arm.2]\nservo_id = 2\nmin_deg = NaN\n", false,
	 "t.ini:15: arm.2.min_deg: NaN: want a number in [-180, 180]"},
	{"[arm.2]\nservo_id = 2\nmin_deg = 65\nmax_deg = 65\n", false,
	 "t.ini:15: arm.2.min_deg: 65 is not below arm.2.max_deg 65"},
	{"[arm.2]\nservo_id = 2\nmin_deg = 70\nmax_deg = 65\n", false,
	 "t.ini:15: arm.2.min_deg: 70 is not below arm.2.max_deg 65"},
	{"[arm.2]\nservo_id = 2\nmin_deg = -65\nmax_deg = 65\nzone = 3\n", false,
	 "t.ini:17: arm.2.zone: 3: no [zone.3] section"},
	{"[arm.2]\nservo_id = 1\nmin_deg = -65\nmax_deg = 65\n", false,
	 "t.ini:14: arm.2.servo_id: 1: arm.1 has it too"},
	{"[arm.2]\nservo_id = 2\nzero_offset_deg = 10\nmin_deg = -65\nmax_deg = 65\n", false,
	 "t.ini:15: arm.2.zero_offset_deg: 10 puts min_deg .. max_deg at servo positions -55 .. 75 "
	 "deg, outside 0 .. 360"},
	{"[arm.2]\n[rt]\npriority = 80\n", false, "t.ini:13: arm.2: empty section"},
	{"[arm.2]\n; nothing here\n\n", false, "t.ini:13: arm.2: empty section"},
	{"[rt]\npriority = 80\n  81\n", false,
	 "t.ini:15: rt.priority: indented line (read as a continuation of it): continuations are not "
	 "allowed"},
	{"[rt]\n  priority = 80\n", false, "t.ini:14: rt: indented line: not allowed"},
	{"[sim]\nstate_dir = /aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	 "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	 "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\n", false,
	 "t.ini:14: sim.state_dir: line longer than 196 characters"},
	{"[sim]\nstate_dir = /aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	 "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\n", false,
	 "t.ini:14: sim.state_dir: too long (at most 127 characters)"},
	{"[bus]\n", false, "t.ini:13: bus: duplicate section (first at line 1)"},
	{ZONE2("target_max_c = 70\n"), false,
	 "t.ini:18: zone.2.target_max_c: 70 is outside (min_c -20, max_c 60]"},
	{ZONE2("min_c = 40\nmax_c = 30\n"), false,
	 "t.ini:18: zone.2.min_c: 40 is not below zone.2.max_c 30"},
	{ZONE2("min_c = -inf\n"), false, "t.ini:18: zone.2.min_c: -inf: want a number in [-55, 50]"},
	{ZONE2("max_c = inf\n"), false, "t.ini:18: zone.2.max_c: inf: want a number in [0, 125]"},
	{ZONE2("kp = nan\n"), false, "t.ini:18: zone.2.kp: nan: want a number in [0, 10]"},
	{ZONE2("stale_ms = 1000\n"), false,
	 "t.ini:18: zone.2.stale_ms: 1000 is below 2 sensor periods (sensor_period_ms 1000)"},
	{ZONE2("lease_ms = 100\n"), false,
	 "t.ini:18: zone.2.lease_ms: 100 is below 2 PID periods (pid_rate_hz 10)"},
	{ZONE2("min_on_ms = 1000\n"), false, "t.ini:18: zone.2.min_on_ms: 1000 is not below window_ms 1000"},
	{ZONE2("reset_hyst_c = 20\nmin_c = 10\nmax_c = 50\n"), false,
	 "t.ini:20: zone.2.reset_hyst_c: 20 leaves no reset band inside [min_c 10, max_c 50]"},
	{ZONE2("chip = gpiochip0\n"), false, "t.ini:18: zone.2.chip: applies only with backend = gpio"},
	{ZONE2("ntc_beta = 3950\n"), false, "t.ini:18: zone.2.ntc_beta: applies only with sensor = ntc"},
	{"[zone.2]\nbackend = file\nsensor = ds18b20\n"
	 "sensor_path = /sys/bus/w1/devices/28-000000000002/w1_slave\n", false,
	 "t.ini: zone.2.value_file: missing (required with backend = file)"},
	{"[zone.2]\nbackend = gpio\nsensor = ds18b20\n"
	 "sensor_path = /sys/bus/w1/devices/28-000000000002/w1_slave\n", false,
	 "t.ini: zone.2.line: missing (required with backend = gpio)"},
	{"[zone.2]\nbackend = relay\n", false, "t.ini:14: zone.2.backend: relay: want gpio or file"},
	{"[zone.2]\nbackend = file\nvalue_file = /tmp/h1\nsensor = ds18b20\n"
	 "sensor_path = /sys/bus/w1/devices/28-000000000002/w1_slave\n", false,
	 "t.ini:15: zone.2.value_file: zone.1's heater too"},
	{"[zone.2]\nbackend = file\nvalue_file = /tmp/h2\nsensor = ds18b20\n"
	 "sensor_path = /sys/bus/w1/devices/28-000000000001/w1_slave\n", false,
	 "t.ini:17: zone.2.sensor_path: zone.1's sensor too"},
	{"[zone.2]\nbackend = file\nvalue_file = /tmp/h2\nsensor = ds18b20\n"
	 "sensor_path = /sys/bus/w1/devices/10-000000000002/w1_slave\n", false,
	 "t.ini:17: zone.2.sensor_path: /sys/bus/w1/devices/10-000000000002/w1_slave: want "
	 "ROOT/bus/w1/devices/28-XXXXXXXXXXXX/w1_slave (or .../temperature) for sensor = ds18b20"},
	{"[zone.2]\nbackend = file\nvalue_file = /tmp/h2\nsensor = ntc\n"
	 "sensor_path = /sys/bus/w1/devices/28-000000000002/w1_slave\n", false,
	 "t.ini:17: zone.2.sensor_path: /sys/bus/w1/devices/28-000000000002/w1_slave: want "
	 "ROOT/bus/iio/devices/iio:deviceN/in_voltageM_raw for sensor = ntc"},
	{ZONE2("sensor_path2 = /sys/bus/w1/devices/28-000000000002/w1_slave\n"), false,
	 "t.ini:18: zone.2.sensor_path2: the same sensor as zone.2.sensor_path"},
	{"x = 1\n", true, "t.ini:1: x: outside any section"},
	{"[bus]\nport = /dev/ttyUSB0\nusb = 0403:6014\n", true,
	 "t.ini:3: bus.usb: conflicts with bus.port (give one of them)"},
	{"[bus]\nusb = 403:6014\n", true,
	 "t.ini:2: bus.usb: 403:6014: want VID:PID in hex (0403:6014 for a U2D2)"},
	{"[bus]\nusb = 0000:0000\n", true,
	 "t.ini:2: bus.usb: 0000:0000: want VID:PID in hex (0403:6014 for a U2D2)"},
	{"[bus]\nport = /dev/ttyUSB0\nusb_serial = FT1\n", true,
	 "t.ini:3: bus.usb_serial: applies only with usb"},
	{"[bus]\nport = /dev/ttyUSB0\nbaud = 100000\n", true,
	 "t.ini:3: bus.baud: 100000: not an XW540 rate (9600, 57600, 115200, 1000000, 2000000, "
	 "3000000, 4000000, 4500000)"},
	{"[bus]\nport = /dev/ttyUSB0\nwatchdog_ms = 30\n", true,
	 "t.ini:3: bus.watchdog_ms: 30: want a multiple of 20"},
	{"[bus]\nport = /dev/ttyUSB0\nwatchdog_ms = 0\n", true,
	 "t.ini:3: bus.watchdog_ms: 0: want an integer in [20, 2540]"},
	{"[bus]\nport = /dev/ttyUSB0\nreturn_delay_us = 3\n", true,
	 "t.ini:3: bus.return_delay_us: 3: want a multiple of 2"},
	{"[bus]\nport = /dev/ttyUSB0\nmode = fast\n", true,
	 "t.ini:3: bus.mode: fast: want split or blocking"},
	{"[bus]\nbaud = 57600\n", true, "t.ini: bus.port: missing (required: port, or usb)"},
	{"[bus]\nport = /dev/ttyUSB0\n", true,
	 "t.ini: arm.1: missing (at least one [arm.N] section is required)"},
	{"[rt]\nperiod_us = 20000\n[bus]\nport = /dev/ttyUSB0\n[arm.1]\nservo_id = 1\n"
	 "min_deg = -65\nmax_deg = 65\n", true,
	 "t.ini:2: bus.servo_timeout_ms: 20 is below 2 RT periods (rt.period_us 20000)"},
	{"", true, "t.ini: bus.port: missing (required: port, or usb)"},
};

static void bad_lines_are_refused_naming_file_line_and_key_and_change_nothing(void **state)
{
	(void)state;
	for (size_t i = 0; i < sizeof(bad_lines) / sizeof(bad_lines[0]); i++) {
		const struct bad *b = &bad_lines[i];
		char *text = b->whole ? strdup(b->tail) : with_base(b->tail);

		assert_non_null(text);
		err[0] = '\0';
		if (load_over_pattern(text, NULL) != -EINVAL || strcmp(err, b->want) != 0)
			fail_msg("case %zu (%s): got '%s', want '%s'", i, b->tail, err, b->want);
		free(text);
	}
}

static void a_line_at_the_limit_crlf_a_bom_and_comments_are_taken(void **state)
{
	char line[AALR_CONF_LINE_MAX + 2], text[1024];
	struct aalr_conf c;

	(void)state;
	memset(line, 'x', sizeof(line));
	line[0] = ';';
	line[AALR_CONF_LINE_MAX] = '\0';
	snprintf(text, sizeof(text), "\xEF\xBB\xBF%s\n%s", line, base);
	assert_int_equal(load_over_pattern(text, &c), 0);
	line[AALR_CONF_LINE_MAX] = 'x';
	line[AALR_CONF_LINE_MAX + 1] = '\0';
	snprintf(text, sizeof(text), "%s\n%s", line, base);
	assert_int_equal(load_over_pattern(text, NULL), -EINVAL);
	assert_string_equal(err, "t.ini:1: (no section): line longer than 196 characters");

	assert_int_equal(load_over_pattern("[bus]\r\nport = /dev/ttyUSB0 ; the U2D2\r\n"
					   "# a comment\r\n[arm.1] ; first arm\r\nservo_id = 0x10\r\n"
					   "min_deg = -65\r\n  ; indented comment\r\nmax_deg = 65",
					   &c), 0);
	assert_string_equal(c.bus.port, "/dev/ttyUSB0");
	assert_int_equal(c.arms[0].servo_id, 16);
	assert_int_equal(c.n_zones, 0);
	assert_int_equal(c.arms[0].zone, 0);
}

static void sensor_paths_are_split_into_root_and_device(void **state)
{
	struct aalr_conf c;
	char *text = with_base("[zone.2]\nbackend = gpio\nline = 5\nsensor = ntc\n"
			       "sensor_path = /tmp/t/sys/bus/iio/devices/iio:device1/in_voltage3_raw\n"
			       "sensor_path2 = /tmp/t/sys/bus/iio/devices/iio:device12/in_voltage0_raw\n"
			       "[zone.3]\nbackend = gpio\nline = 6\nsensor = ds18b20\n"
			       "sensor_path = /sys/bus/w1/devices/28-00000abcdef1/temperature\n");

	(void)state;
	assert_int_equal(load_over_pattern(text, &c), 0);
	assert_string_equal(c.zones[1].sensor_path.root, "/tmp/t/sys");
	assert_int_equal(c.zones[1].sensor_path.iio_device, 1);
	assert_int_equal(c.zones[1].sensor_path.iio_channel, 3);
	assert_int_equal(c.zones[1].sensor_path2.iio_device, 12);
	assert_int_equal(c.zones[1].sensor_path2.iio_channel, 0);
	assert_string_equal(c.zones[2].sensor_path.w1_id, "28-00000abcdef1");
	assert_true(c.zones[2].sensor_path.w1_temperature_file);
	assert_int_equal(c.n_zones, 3);
	free(text);
	/* the channel must be 0 .. 7, the device 0 .. 63, nothing after _raw */
	text = with_base("[zone.2]\nbackend = gpio\nline = 5\nsensor = ntc\n"
			 "sensor_path = /sys/bus/iio/devices/iio:device1/in_voltage8_raw\n");
	assert_int_equal(load_over_pattern(text, NULL), -EINVAL);
	free(text);
	text = with_base("[zone.2]\nbackend = gpio\nline = 5\nsensor = ntc\n"
			 "sensor_path = /sys/bus/iio/devices/iio:device1/in_voltage1_raw2\n");
	assert_int_equal(load_over_pattern(text, NULL), -EINVAL);
	free(text);
}

/* Print to a string, then load that string. */
static void round_trip(const struct aalr_conf *c, char **printed)
{
	struct aalr_conf back;
	size_t n = 0;
	FILE *f = open_memstream(printed, &n);

	assert_non_null(f);
	assert_int_equal(aalr_conf_print(c, f), 0);
	fclose(f);
	memset(&back, 0x5A, sizeof(back));
	if (aalr_conf_load_string(&back, "printed", *printed, err, sizeof(err)) != 0)
		fail_msg("printed configuration refused: %s\n%s", err, *printed);
	assert_memory_equal(&back, c, sizeof(back));
}

static void print_then_load_gives_the_same_struct(void **state)
{
	static const char *const files[] = {"aalr.ini", "sim.ini", "bench-rig.ini"};
	struct aalr_conf c, again;
	char path[512], *printed, *twice;
	size_t n = 0;

	(void)state;
	for (size_t i = 0; i < 3; i++) {
		snprintf(path, sizeof(path), "%s/%s", AALR_CONFIG_DIR, files[i]);
		assert_int_equal(aalr_conf_load(&c, path, err, sizeof(err)), 0);
		round_trip(&c, &printed);
		/* and the printed text is a fixed point */
		assert_int_equal(aalr_conf_load_string(&again, "p", printed, err, sizeof(err)), 0);
		FILE *f = open_memstream(&twice, &n);
		assert_int_equal(aalr_conf_print(&again, f), 0);
		fclose(f);
		assert_string_equal(printed, twice);
		free(printed);
		free(twice);
	}
	/* the keys that apply only sometimes, and doubles that %g alone loses */
	assert_int_equal(load_over_pattern(
		"[bus]\nusb = 0403:6014\nusb_serial = FT4TFSV0\n"
		"[arm.3]\nservo_id = 7\nmin_deg = -60.123456789012345\nmax_deg = 61.1\nzone = 2\n"
		"[zone.2]\nbackend = gpio\nchip = gpiochip4\nline = 9\nsensor = ntc\n"
		"sensor_path = /sys/bus/iio/devices/iio:device0/in_voltage1_raw\n"
		"sensor_path2 = /sys/bus/iio/devices/iio:device0/in_voltage2_raw\n"
		"ntc_beta = 3435\nki = 0.1\nkd = 0.30000000000000004\n"
		"[shm]\ntransport = sealed\nsocket = /run/x/shm.sock\ngroup = aalr\n"
		"[sim]\nmedium = rowing\nbody = planar\nwire_pacing = false\nclamp = true\n", &c), 0);
	assert_int_equal(c.arms[2].servo_id, 7);
	assert_true(c.sim.clamp);
	assert_true(c.zones[1].kd == 0.30000000000000004);
	round_trip(&c, &printed);
	assert_non_null(strstr(printed, "usb = 0403:6014\nusb_serial = FT4TFSV0\n"));
	assert_non_null(strstr(printed, "kd = 0.30000000000000004\n"));
	assert_non_null(strstr(printed, "ki = 0.1\n"));
	assert_null(strstr(printed, "value_file"));
	assert_null(strstr(printed, "\nport ="));
	free(printed);
}

static char dir[] = "/tmp/test_aalr_conf.XXXXXX";

static void write_file(const char *path, const char *text, size_t n)
{
	FILE *f = fopen(path, "w");

	assert_non_null(f);
	assert_int_equal(fwrite(text, 1, n, f), n);
	assert_int_equal(fclose(f), 0);
}

static void files_that_cannot_be_read_or_are_not_text_are_refused(void **state)
{
	char path[600], want[700];
	struct aalr_conf c, before;
	char *big;

	(void)state;
	assert_non_null(mkdtemp(dir));
	memset(&c, 0xA5, sizeof(c));
	memcpy(&before, &c, sizeof(c));
	snprintf(path, sizeof(path), "%s/none.ini", dir);
	assert_int_equal(aalr_conf_load(&c, path, err, sizeof(err)), -ENOENT);
	snprintf(want, sizeof(want), "%s: No such file or directory", path);
	assert_string_equal(err, want);

	snprintf(path, sizeof(path), "%s/nul.ini", dir);
	write_file(path, "[rt]\npriority = 80\n[bus]\0port = /x\n", 35);
	assert_int_equal(aalr_conf_load(&c, path, err, sizeof(err)), -EINVAL);
	snprintf(want, sizeof(want), "%s:3: a NUL byte: not a text file", path);
	assert_string_equal(err, want);

	big = malloc(AALR_CONF_FILE_MAX + 1);
	assert_non_null(big);
	memset(big, '\n', AALR_CONF_FILE_MAX + 1);
	snprintf(path, sizeof(path), "%s/big.ini", dir);
	write_file(path, big, AALR_CONF_FILE_MAX + 1);
	assert_int_equal(aalr_conf_load(&c, path, err, sizeof(err)), -EFBIG);
	assert_memory_equal(&c, &before, sizeof(c));
	unlink(path);

	/* exactly at the limit: read whole, and refused for what it says */
	memcpy(big, base, strlen(base));
	write_file(path, big, AALR_CONF_FILE_MAX);
	assert_int_equal(aalr_conf_load(&c, path, err, sizeof(err)), 0);
	assert_int_equal(c.n_arms, 1);
	free(big);
	unlink(path);
	snprintf(path, sizeof(path), "%s/nul.ini", dir);
	unlink(path);
	rmdir(dir);
}

/* inih's options are process-wide: a load leaves them as it found them. */
static void a_load_puts_back_inihs_options(void **state)
{
	bool multiline = ini_allow_multiline, stop = ini_stop_on_first_error;
	struct aalr_conf c;

	(void)state;
	ini_allow_multiline = true;
	ini_stop_on_first_error = false;
	assert_int_equal(load_over_pattern(base, &c), 0);
	assert_true(ini_allow_multiline);
	assert_false(ini_stop_on_first_error);
	/* and a continuation is still refused with multiline on before the load */
	assert_int_equal(load_over_pattern("[rt]\npriority = 80\n  81\n", NULL), -EINVAL);
	assert_true(ini_allow_multiline);
	ini_allow_multiline = multiline;
	ini_stop_on_first_error = stop;
}

/* ---- the reference (docs/config.md) ---- */

static char *reference(const struct conf_doc *docs, size_t n, int *ret, size_t *len)
{
	char *text = NULL;
	FILE *f = open_memstream(&text, len);

	assert_non_null(f);
	*ret = conf__reference(f, docs, n, err, sizeof(err));
	assert_int_equal(fclose(f), 0);
	return text;
}

static void the_reference_has_one_row_per_key_with_the_loaders_default_and_range(void **state)
{
	size_t len, rows = 0;
	int ret;
	char *text = reference(conf__docs, conf__n_docs, &ret, &len);

	(void)state;
	assert_int_equal(ret, 0);
	for (const char *p = text; (p = strstr(p, "\n| `")); p++)
		rows++;
	assert_int_equal(rows, conf__n_keys);
	assert_non_null(strstr(text, "\n## [rt]\n"));
	assert_non_null(strstr(text, "\n## [zone.N]\n"));
	assert_non_null(strstr(text, "\n| `period_us` | us | `2000` | 250 .. 20000 | "));
	assert_non_null(strstr(text, "\n| `servo_id` |  | required | 0 .. 252 | "));
	assert_non_null(strstr(text, "\n| `direction` |  | `1` | `1` or `-1` | "));
	assert_non_null(strstr(text, "\n| `return_delay_us` | us | `0` | 0 .. 508, a multiple "
				     "of 2 | "));
	assert_non_null(strstr(text, "\n| `chip` |  | `pinctrl-rp1` | only with `backend = "
				     "gpio`; at most 63 characters, no blanks | "));
	assert_non_null(strstr(text, "\n| `mode` |  | `split` | `split` or `blocking` | "));
	assert_non_null(strstr(text, "\n| `nucleation_c` | degC | `9.76` | -40 .. 40 | "));
	assert_non_null(strstr(text, "\n| `probe_rigid_nm_rad` | N m/rad | `0.03` | 1e-06 .. "
				     "100 | "));
	assert_non_null(strstr(text, "\n| `usb_serial` |  | none | only with `usb`; at most 63 "
				     "characters, no blanks | "));
	free(text);
}

static void a_key_without_its_line_or_a_line_without_its_key_writes_no_reference(void **state)
{
	struct conf_doc *docs = calloc(conf__n_docs + 1, sizeof(*docs));
	size_t len;
	int ret;
	char *text;

	(void)state;
	assert_non_null(docs);
	/* the table's first key, rt.period_us, without its line */
	memcpy(docs, conf__docs + 1, (conf__n_docs - 1) * sizeof(*docs));
	text = reference(docs, conf__n_docs - 1, &ret, &len);
	assert_int_equal(ret, -EINVAL);
	assert_string_equal(err, "rt.period_us: a key without a line in common/conf/conf_ref.c's "
				 "conf__docs (its unit and meaning)");
	assert_int_equal(len, 0);
	free(text);
	/* every line, and one for a key there is not */
	memcpy(docs, conf__docs, conf__n_docs * sizeof(*docs));
	docs[conf__n_docs] = (struct conf_doc){CONF_SEC_BUS, "parity", "", "none"};
	text = reference(docs, conf__n_docs + 1, &ret, &len);
	assert_int_equal(ret, -EINVAL);
	assert_string_equal(err, "bus.parity: a line in common/conf/conf_ref.c's conf__docs for a "
				 "key the table does not have");
	assert_int_equal(len, 0);
	free(text);
	/* a line without its meaning */
	docs[conf__n_docs] = (struct conf_doc){CONF_SEC_BUS, "baud", "bit/s", ""};
	text = reference(docs, conf__n_docs + 1, &ret, &len);
	assert_int_equal(ret, -EINVAL);
	assert_int_equal(len, 0);
	free(text);
	free(docs);
}

static void a_reference_that_cannot_be_written_is_eio(void **state)
{
	FILE *f = fopen("/dev/full", "w");

	(void)state;
	if (!f)
		skip();
	assert_int_equal(aalr_conf_print_reference(f, err, sizeof(err)), -EIO);
	fclose(f);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_three_example_files_load),
		cmocka_unit_test(a_minimal_file_takes_every_default),
		cmocka_unit_test(the_defaults_are_tsafes_and_the_envelopes),
		cmocka_unit_test(bad_lines_are_refused_naming_file_line_and_key_and_change_nothing),
		cmocka_unit_test(a_line_at_the_limit_crlf_a_bom_and_comments_are_taken),
		cmocka_unit_test(sensor_paths_are_split_into_root_and_device),
		cmocka_unit_test(print_then_load_gives_the_same_struct),
		cmocka_unit_test(files_that_cannot_be_read_or_are_not_text_are_refused),
		cmocka_unit_test(a_load_puts_back_inihs_options),
		cmocka_unit_test(the_reference_has_one_row_per_key_with_the_loaders_default_and_range),
		cmocka_unit_test(a_key_without_its_line_or_a_line_without_its_key_writes_no_reference),
		cmocka_unit_test(a_reference_that_cannot_be_written_is_eio),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * The configuration reference (docs/config.md): the key table's types,
 * ranges and defaults, with a unit and one line of meaning per key from
 * the table below. Every key of conf__keys needs its line here and every
 * line its key, or no reference is written: a key added without one fails
 * the conf_reference test instead of drifting out of the documentation.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "conf_internal.h"

/* Per section: what it is, and who reads it. */
static const char *const sec_text[CONF_SEC_COUNT] = {
	[CONF_SEC_RT] = "The real-time thread of aalr-rt (rt/task).",
	[CONF_SEC_LEASE] = "The supervisor's lease: aalr-rt brings the robot to its safe state "
			   "when it is not renewed in time.",
	[CONF_SEC_BUS] = "The DYNAMIXEL bus through the U2D2 (drivers/dxl). Exactly one of "
			 "`port` and `usb` is required.",
	[CONF_SEC_ARM] = "One section per arm, N = 1 .. 4. Angles are the stroke angle; the "
			 "servo goes to zero_offset_deg + direction x angle.",
	[CONF_SEC_ENVELOPE] = "The limits every rowing setpoint must keep (rt/ctl/envelope); its "
			      "minima stay the built-in ones.",
	[CONF_SEC_ZONE] = "One section per heater zone, N = 1 .. 4: the heater line, its "
			  "sensor(s), the PID (rt/ctl/tpid) and the safety (rt/ctl/tsafe).",
	[CONF_SEC_SHM] = "The shared memory that aalr-supervisor and the HMI attach.",
	[CONF_SEC_SIM] = "Read by aalr-sim only (aalr-rt and aalr-supervisor accept the section "
			 "and ignore it).",
	[CONF_SEC_SUPERVISOR] = "Read by aalr-supervisor only (aalr-rt and aalr-sim accept the "
				"section and ignore it): the control socket, the run folders, the "
				"loop, and the mode machine's numbers (supervisor/modes).",
};

const struct conf_doc conf__docs[] = {
	{CONF_SEC_RT, "period_us", "us", "the loop's period (2000: 500 Hz)"},
	{CONF_SEC_RT, "priority", "", "the RT thread's SCHED_FIFO priority (99 is the kernel's)"},
	{CONF_SEC_RT, "cpu", "", "the CPU the RT thread is pinned to (the isolated core); -1 "
				 "not pinned"},
	{CONF_SEC_RT, "dma_latency_us", "us", "hold /dev/cpu_dma_latency at this while running "
					      "(keeps the cores out of deep idle); -1 no hold"},
	{CONF_SEC_RT, "allow_degraded", "", "run without SCHED_FIFO or the memory lock when they "
					    "are refused (as --allow-degraded)"},
	{CONF_SEC_RT, "overrun_fault_count", "", "overruns in a row that latch the overrun fault"},

	{CONF_SEC_LEASE, "timeout_ms", "ms", "no renewal for this long latches the lease fault: "
					     "the arms stop at a stroke end and hold"},

	{CONF_SEC_BUS, "port", "", "the serial device (a pty for aalr-sim, /dev/aalr-dxl for "
				   "the U2D2 by its udev symlink)"},
	{CONF_SEC_BUS, "usb", "", "the adapter by USB id, wherever it is plugged (0403:6014 is "
				  "the U2D2)"},
	{CONF_SEC_BUS, "usb_serial", "", "the adapter's serial number, when several match `usb` "
					 "(aalr-dxl list shows it)"},
	{CONF_SEC_BUS, "baud", "bit/s", "the servos' Baud Rate (written once with aalr-dxl)"},
	{CONF_SEC_BUS, "latency_timer_ms", "ms", "the FTDI latency timer the bus runs with (the "
						 "udev rule sets 1)"},
	{CONF_SEC_BUS, "margin_us", "us", "added to every reply deadline (USB turnaround)"},
	{CONF_SEC_BUS, "servo_timeout_ms", "ms", "no good reply for this long is the servo-comm "
						 "fault; at least 2 RT periods"},
	{CONF_SEC_BUS, "mode", "", "split: the request at the end of cycle k, the reply at the "
				   "start of k + 1; blocking: both inside one step"},
	{CONF_SEC_BUS, "return_delay_us", "us", "the servos' Return Delay Time (the factory's is "
						"500)"},
	{CONF_SEC_BUS, "watchdog_ms", "ms", "the servos' Bus Watchdog: a servo that hears nothing "
					    "this long stops by itself; at least 2 RT periods"},

	{CONF_SEC_ARM, "servo_id", "", "the servo's DYNAMIXEL ID, unique on the bus"},
	{CONF_SEC_ARM, "direction", "", "1, or -1 for an arm mounted mirrored"},
	{CONF_SEC_ARM, "zero_offset_deg", "deg", "the servo position of stroke angle 0 (180: "
						 "position 2048, the horn centred)"},
	{CONF_SEC_ARM, "min_deg", "deg", "the lowest stroke angle; below max_deg, and the servo "
					 "position within 0 .. 360"},
	{CONF_SEC_ARM, "max_deg", "deg", "the highest stroke angle; the servo position within "
					 "0 .. 360"},
	{CONF_SEC_ARM, "zone", "", "the [zone.N] that heats its joints; 0 none"},

	{CONF_SEC_ENVELOPE, "max_amplitude_deg", "deg", "the largest stroke, peak to peak; every "
							"arm's limits hold +-half of it"},
	{CONF_SEC_ENVELOPE, "max_freq_hz", "Hz", "the highest stroke frequency"},
	{CONF_SEC_ENVELOPE, "max_accel_reg", "", "the highest Profile Acceleration register "
						 "(100 = 2146 deg/s^2, the paper's)"},
	{CONF_SEC_ENVELOPE, "max_offset_deg", "deg", "the largest power-stroke asymmetry"},
	{CONF_SEC_ENVELOPE, "homing_speed_deg_s", "deg/s", "the speed of a move to a held "
							   "position"},

	{CONF_SEC_ZONE, "backend", "", "gpio: a libgpiod line (the robot); file: a value file "
				       "that aalr-sim reads"},
	{CONF_SEC_ZONE, "chip", "", "the GPIO chip by label, name or path"},
	{CONF_SEC_ZONE, "line", "", "the heater's line offset on the chip (BCM number on the "
				    "Pi 5)"},
	{CONF_SEC_ZONE, "value_file", "", "the file the heater state is written to"},
	{CONF_SEC_ZONE, "sensor", "", "ds18b20: 1-Wire sysfs; ntc: an NTC divider on an IIO ADC"},
	{CONF_SEC_ZONE, "sensor_path", "", "ds18b20: .../w1/devices/28-XXXXXXXXXXXX/w1_slave (or "
					   "temperature); ntc: .../iio:deviceN/in_voltageM_raw"},
	{CONF_SEC_ZONE, "sensor_path2", "", "a second sensor of the same kind, for the "
					    "disagreement check"},
	{CONF_SEC_ZONE, "sensor_period_ms", "ms", "how often the sensor is read (a DS18B20's "
						  "12-bit conversion takes 750 ms)"},
	{CONF_SEC_ZONE, "ntc_r_fixed_ohm", "ohm", "the divider's fixed resistor"},
	{CONF_SEC_ZONE, "ntc_supply_v", "V", "the divider's supply"},
	{CONF_SEC_ZONE, "ntc_r0_ohm", "ohm", "the NTC's resistance at ntc_t0_c"},
	{CONF_SEC_ZONE, "ntc_t0_c", "degC", "the NTC's reference temperature"},
	{CONF_SEC_ZONE, "ntc_beta", "K", "the NTC's Beta"},
	{CONF_SEC_ZONE, "kp", "1/degC", "the PID's proportional gain (duty per degC)"},
	{CONF_SEC_ZONE, "ki", "1/(degC s)", "the PID's integral gain (duty per degC s)"},
	{CONF_SEC_ZONE, "kd", "s/degC", "the PID's derivative gain (duty per degC/s)"},
	{CONF_SEC_ZONE, "d_filter_s", "s", "the derivative's filter time constant"},
	{CONF_SEC_ZONE, "duty_max", "", "the PID's output limit (duty, 0 .. 1)"},
	{CONF_SEC_ZONE, "ramp_c_per_s", "degC/s", "the setpoint ramp; 0 steps"},
	{CONF_SEC_ZONE, "pid_rate_hz", "Hz", "the PID's rate; at most the RT rate"},
	{CONF_SEC_ZONE, "window_ms", "ms", "the time-proportioning window the duty is spread over"},
	{CONF_SEC_ZONE, "min_on_ms", "ms", "the shortest heater pulse; below window_ms"},
	{CONF_SEC_ZONE, "min_off_ms", "ms", "the shortest gap between pulses; below window_ms"},
	{CONF_SEC_ZONE, "target_max_c", "degC", "the highest target a setpoint may ask for; in "
						"(min_c, max_c]"},
	{CONF_SEC_ZONE, "min_c", "degC", "a reading below this turns the heater off (min-temp "
					 "fault)"},
	{CONF_SEC_ZONE, "max_c", "degC", "a reading above this turns the heater off (max-temp "
					 "fault)"},
	{CONF_SEC_ZONE, "reset_hyst_c", "K", "a fault resets only this far inside [min_c, max_c]"},
	{CONF_SEC_ZONE, "stale_ms", "ms", "a sample older than this turns the heater off; at "
					  "least 2 sensor periods"},
	{CONF_SEC_ZONE, "fail_margin_c", "K", "heating-failed: the reading this far below what a "
					      "working heater must have reached ..."},
	{CONF_SEC_ZONE, "fail_ms", "ms", "... for this long"},
	{CONF_SEC_ZONE, "melt_band_c", "K", "a plateau within the melting point +- this is the "
					    "melt"},
	{CONF_SEC_ZONE, "runaway_hyst_c", "K", "runaway: once at the target, below it by more "
					       "than this ..."},
	{CONF_SEC_ZONE, "runaway_ms", "ms", "... this long while not heating hard"},
	{CONF_SEC_ZONE, "unreachable_ms", "ms", "at full power and not rising this long: target "
						"unreachable (reported, not a fault)"},
	{CONF_SEC_ZONE, "disagree_c", "K", "two sensors of a zone further apart than this ..."},
	{CONF_SEC_ZONE, "disagree_ms", "ms", "... this long is the disagree fault"},
	{CONF_SEC_ZONE, "lease_ms", "ms", "no fresh PID output this long turns the heater off; "
				  "at least 2 PID periods"},
	{CONF_SEC_ZONE, "medium_grace_ms", "ms", "after a change of medium the heating bound "
						 "takes the lossier of the two this long"},
	{CONF_SEC_ZONE, "ambient_margin_c", "K", "the heating bound takes the ambient this much "
						 "colder"},

	{CONF_SEC_SHM, "name", "", "the segment's name"},
	{CONF_SEC_SHM, "group", "", "the group that may read it (mode 0660); none: owner only"},
	{CONF_SEC_SHM, "transport", "", "posix: a name in /dev/shm; sealed: a sealed memfd handed "
					"over a socket, that nobody can shrink under the controller"},
	{CONF_SEC_SHM, "socket", "", "the sealed transport's socket (systemd's "
				     "RuntimeDirectory=aalr makes /run/aalr)"},

	{CONF_SEC_SIM, "initial_c", "degC", "the joints' temperature at start"},
	{CONF_SEC_SIM, "ambient_c", "degC", "the air's or the water's temperature"},
	{CONF_SEC_SIM, "medium", "", "what the robot is in at start"},
	{CONF_SEC_SIM, "body", "", "rail: the paper's rail, one axis; held: the body does not "
				   "move; planar: free in the water plane"},
	{CONF_SEC_SIM, "wire_pacing", "", "send the servos' bytes at the baud's byte time"},
	{CONF_SEC_SIM, "latency_timer_ms", "ms", "charge replies like an FTDI adapter's latency "
						 "timer; 0 none"},
	{CONF_SEC_SIM, "clamp", "", "the arms start in the stiffness fixture"},
	{CONF_SEC_SIM, "state_dir", "", "where it writes the w1_slave files and the heater "
					"lines"},
	{CONF_SEC_SIM, "link", "", "the pty's symlink (the [bus] port of the sim's aalr-rt)"},

	{CONF_SEC_SUPERVISOR, "socket", "", "the control socket (JSON-RPC) the aalr CLI talks to"},
	{CONF_SEC_SUPERVISOR, "socket_group", "", "its group (mode 0660); none: owner only"},
	{CONF_SEC_SUPERVISOR, "runs_dir", "", "the run folders; relative to the working "
					      "directory, or absolute"},
	{CONF_SEC_SUPERVISOR, "name", "", "the session's run folder name"},
	{CONF_SEC_SUPERVISOR, "truth_shm", "", "aalr-sim's ground-truth segment (absent: no "
					       "truth speeds)"},
	{CONF_SEC_SUPERVISOR, "tick_hz", "Hz", "the loop's rate; at least 4 ticks per lease "
					       "timeout"},
	{CONF_SEC_SUPERVISOR, "abort_heat", "", "a script that fails: hold the targets, or off "
						"(every zone off)"},
	{CONF_SEC_SUPERVISOR, "melt_c", "degC", "the joints' melting point (gallium: 29.76)"},
	{CONF_SEC_SUPERVISOR, "aquatic_target_c", "degC", "the zones' target in AQUATIC"},
	{CONF_SEC_SUPERVISOR, "melted_margin_k", "K", "liquid: every zone above melt_c + this ..."},
	{CONF_SEC_SUPERVISOR, "melted_dwell_s", "s", "... this long"},
	{CONF_SEC_SUPERVISOR, "to_aquatic_timeout_s", "s", "the melt must be done within this"},
	{CONF_SEC_SUPERVISOR, "nucleation_c", "degC", "where supercooled gallium nucleates "
						      "(about 20 K below melt_c)"},
	{CONF_SEC_SUPERVISOR, "refreeze_margin_k", "K", "AQUATIC stops rowing at nucleation_c + "
							"this"},
	{CONF_SEC_SUPERVISOR, "recal_undercool_k", "K", "the recalescence jump: from this far "
							"below melt_c ..."},
	{CONF_SEC_SUPERVISOR, "recal_rise_k", "K", "... up by at least this"},
	{CONF_SEC_SUPERVISOR, "freeze_drop_k", "K", "frozen: below the jump's peak by this ..."},
	{CONF_SEC_SUPERVISOR, "freeze_below_c", "degC", "... and below this ..."},
	{CONF_SEC_SUPERVISOR, "frozen_dwell_s", "s", "... this long"},
	{CONF_SEC_SUPERVISOR, "stop_timeout_s", "s", "a stop must reach a stroke end within this"},
	{CONF_SEC_SUPERVISOR, "home_timeout_s", "s", "homing must be done within this"},
	{CONF_SEC_SUPERVISOR, "home_centre_deg", "deg", "the stroke angle the arms home to"},
	{CONF_SEC_SUPERVISOR, "freeze_timeout_s", "s", "the freeze must be done within this"},
	{CONF_SEC_SUPERVISOR, "probe_on", "", "the stiffness probe before AERIAL"},
	{CONF_SEC_SUPERVISOR, "probe_rigid_nm_rad", "N m/rad", "rigid: every arm's joint "
							       "stiffness at least this"},
	{CONF_SEC_SUPERVISOR, "probe_timeout_s", "s", "the probe must be done within this"},
	{CONF_SEC_SUPERVISOR, "reset_timeout_s", "s", "a fault reset must be taken within this"},
	{CONF_SEC_SUPERVISOR, "probe_deflection_deg", "deg", "how far the probe pushes each arm "
							     "(at 5 one current step is wider "
							     "than the solid/liquid gap)"},
	{CONF_SEC_SUPERVISOR, "probe_settle_s", "s", "the probe's wait before it measures"},
	{CONF_SEC_SUPERVISOR, "probe_measure_s", "s", "how long it measures"},
	{CONF_SEC_SUPERVISOR, "probe_kt_nm_a", "N m/A", "the servo's torque per ampere (the "
							"XW540's: 1.408)"},
};
const size_t conf__n_docs = sizeof(conf__docs) / sizeof(conf__docs[0]);

static const char intro[] =
	"# Configuration reference\n"
	"\n"
	"<!-- Generated by aalr-conf-reference from common/conf's key table (the types, ranges\n"
	"and defaults the loader enforces) and its lines of meaning in common/conf/conf_ref.c.\n"
	"Do not edit: `make config-reference` writes this file, and the ctest conf_reference\n"
	"fails when the two differ. -->\n"
	"\n"
	"aalr-rt, aalr-sim and aalr-supervisor read one INI file (the examples: config/aalr.ini\n"
	"for the robot, config/sim.ini for the simulated robot, config/bench-rig.ini for a bench).\n"
	"`aalr-rt --check FILE` validates a file and prints every value, defaults included.\n"
	"\n"
	"The file is read strictly, and nothing starts when it is refused: an unknown section or\n"
	"key, a section or key given twice, an empty section, a key outside any section, a value\n"
	"out of range or of the wrong type, a word not in the key's list, a key that does not\n"
	"apply (`chip` with `backend = file`), a missing required key, an indented line, a line\n"
	"longer than %d characters or a file larger than %d bytes. The reason names the place:\n"
	"`FILE:LINE: section.key: reason`, or `FILE: section.key: missing (required)`.\n"
	"\n"
	"- Comments: a line starting with `;` or `#`, or ` ;` after a value.\n"
	"- Numbers are whole: `5x`, ` 5`, `nan`, `inf` and an empty value are refused. Integers\n"
	"  are decimal or `0x` hex; booleans are `true` or `false`; paths are absolute, without\n"
	"  blanks.\n"
	"- Cross-checks, after every key is read: an arm's `zone` must be configured, no two arms\n"
	"  share a `servo_id`, `min_deg` is below `max_deg`, the envelope's largest centred stroke\n"
	"  fits every arm's limits and each limit's servo position is within 0 .. 360 deg,\n"
	"  `target_max_c` is in (`min_c`, `max_c`], the reset band is not empty, times are not\n"
	"  shorter than the period they judge, and no two zones share a heater line, value file\n"
	"  or sensor. The supervisor checks its mode machine's keys against each other\n"
	"  (supervisor/modes).\n"
	"\n"
	"In the tables, *unit* is the value's unit (blank: a count, a word or a name), *default*\n"
	"is the value when the key is absent, and *accepted* is what the loader takes; a key\n"
	"marked *only with* is refused elsewhere.\n";

static const struct conf_doc *doc_find(const struct conf_doc *docs, size_t n, enum conf_sec sec,
				       const char *name)
{
	for (size_t i = 0; i < n; i++)
		if (docs[i].sec == sec && strcmp(docs[i].name, name) == 0)
			return &docs[i];
	return NULL;
}

/* Every key has its line and every line its key, or the first one that
 * does not is named in @err. */
static int docs_check(const struct conf_doc *docs, size_t n, char *err, size_t errlen)
{
	char name[64];

	for (size_t i = 0; i < conf__n_keys; i++) {
		const struct conf_key *k = &conf__keys[i];

		if (!doc_find(docs, n, k->sec, k->name))
			return aalr_fail(err, errlen, -EINVAL,
					 "%s: a key without a line in common/conf/conf_ref.c's "
					 "conf__docs (its unit and meaning)",
					 conf__key_name(name, sizeof(name), k->sec, 0, k));
	}
	for (size_t i = 0; i < n; i++) {
		const struct conf_doc *d = &docs[i];

		if (!(d->sec >= 0 && d->sec < CONF_SEC_COUNT) || !d->unit || !d->text ||
		    !d->text[0])
			return aalr_fail(err, errlen, -EINVAL, "conf__docs[%zu]: incomplete line", i);
		if (!conf__find(d->sec, d->name))
			return aalr_fail(err, errlen, -EINVAL,
					 "%s.%s: a line in common/conf/conf_ref.c's conf__docs "
					 "for a key the table does not have",
					 conf__sec_name(d->sec), d->name);
	}
	return 0;
}

/* 15 digits, for people: nucleation_c's default, 29.76 - 20, reads 9.76,
 * not the 9.760000000000002 that aalr-rt --check prints to load back exact. */
static void put_double(FILE *f, double v)
{
	fprintf(f, "%.15g", v);
}

static void put_words(FILE *f, const char *const *words)
{
	size_t n = 0;

	while (words[n])
		n++;
	for (size_t i = 0; i < n; i++)
		fprintf(f, "%s`%s`", i == 0 ? "" : i + 1 == n ? " or " : ", ", words[i]);
}

static void put_default(FILE *f, const struct aalr_conf *d, const struct conf_key *k)
{
	const void *v = conf__cfield(d, k, 0);
	int e;

	if (k->flags & CONF_REQUIRED) {
		fputs("required", f);
		return;
	}
	switch (k->type) {
	case CONF_BOOL: fputs(*(const bool *)v ? "`true`" : "`false`", f); break;
	case CONF_ENUM:
		memcpy(&e, v, sizeof(e));
		fprintf(f, "`%s`", k->words[e]);
		break;
	case CONF_STR:
		if (((const char *)v)[0])
			fprintf(f, "`%s`", (const char *)v);
		else
			fputs("none", f);
		break;
	case CONF_USB: fputs("none", f); break;
	case CONF_DOUBLE:
		fputc('`', f);
		put_double(f, *(const double *)v);
		fputc('`', f);
		break;
	case CONF_I32: fprintf(f, "`%" PRId32 "`", *(const int32_t *)v); break;
	case CONF_U32: fprintf(f, "`%" PRIu32 "`", *(const uint32_t *)v); break;
	}
}

static void put_accepted(FILE *f, const struct conf_key *k)
{
	if (k->when != CONF_ALWAYS)
		fprintf(f, "only with `%s`; ", conf__when_text(k->when));
	switch (k->type) {
	case CONF_BOOL: fputs("`true` or `false`", f); return;
	case CONF_ENUM: put_words(f, k->words); return;
	case CONF_USB: fputs("`VVVV:PPPP` in hex, not `0000:0000`", f); return;
	case CONF_STR:
		if (k->flags & CONF_ABSPATH)
			fputs("an absolute path, ", f);
		if (k->flags & CONF_SHMNAME)
			fputs("`/` and 1 .. 62 characters without `/`, ", f);
		if (k->flags & CONF_GROUP)
			fputs("a group name (`[a-z_][a-z0-9_-]*`), ", f);
		fprintf(f, "at most %zu characters, no blanks", k->size - 1);
		return;
	case CONF_DOUBLE:
		put_double(f, k->lo);
		fputs(" .. ", f);
		put_double(f, k->hi);
		return;
	case CONF_I32:
	case CONF_U32:
		break;
	}
	if (k->flags & CONF_UNIT) {
		fputs("`1` or `-1`", f);
		return;
	}
	if (k->flags & CONF_BAUD) {
		fputs("9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000 or 4500000 "
		      "(the XW540's rates)", f);
		return;
	}
	fprintf(f, "%.0f .. %.0f", k->lo, k->hi);
	if (k->step)
		fprintf(f, ", a multiple of %" PRIu32, k->step);
}

static void put_section(FILE *f, const struct aalr_conf *d, enum conf_sec sec,
			const struct conf_doc *docs, size_t n)
{
	fprintf(f, "\n## [%s%s]\n\n%s\n\n", conf__sec_name(sec), conf__indexed(sec) ? ".N" : "",
		sec_text[sec]);
	fputs("| key | unit | default | accepted | meaning |\n", f);
	fputs("| --- | --- | --- | --- | --- |\n", f);
	for (size_t i = 0; i < conf__n_keys; i++) {
		const struct conf_key *k = &conf__keys[i];
		const struct conf_doc *doc;

		if (k->sec != sec)
			continue;
		doc = doc_find(docs, n, sec, k->name);
		fprintf(f, "| `%s` | %s | ", k->name, doc->unit);
		put_default(f, d, k);
		fputs(" | ", f);
		put_accepted(f, k);
		fprintf(f, " | %s |\n", doc->text);
	}
}

int conf__reference(FILE *f, const struct conf_doc *docs, size_t n, char *err, size_t errlen)
{
	struct aalr_conf *d;
	int ret = docs_check(docs, n, err, errlen);

	if (ret)
		return ret;
	d = malloc(sizeof(*d));
	if (!d)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	aalr_conf_default(d);
	fprintf(f, intro, AALR_CONF_LINE_MAX, AALR_CONF_FILE_MAX);
	for (int s = 0; s < CONF_SEC_COUNT; s++)
		put_section(f, d, (enum conf_sec)s, docs, n);
	free(d);
	if (fflush(f) != 0 || ferror(f))
		return aalr_fail(err, errlen, -EIO, "the reference: %s", strerror(EIO));
	return 0;
}

int aalr_conf_print_reference(FILE *f, char *err, size_t errlen)
{
	return conf__reference(f, conf__docs, conf__n_docs, err, errlen);
}

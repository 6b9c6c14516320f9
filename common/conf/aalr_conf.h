/* SPDX-License-Identifier: MIT */
/*
 * aalr_conf: the one INI file aalr-rt and aalr-sim read (config/aalr.ini,
 * config/sim.ini, config/bench-rig.ini), parsed strictly with Debian's inih.
 *
 * Plain values only: this module links no rt/ctl and no driver; the
 * programs turn a struct aalr_conf into their rt task, bus, heater, tsens,
 * tpid, tsafe and envelope configs. Every field below carries its unit in
 * its name, its default and its accepted range; the same ranges and the
 * cross-checks at the end of this comment are what the loader enforces.
 *
 * Strict: a load is refused, the first error reported in one line and the
 * struct left exactly as it was, for
 *   an unknown section or key, a section or key given twice, a section that
 *   cannot be (arm.7), an empty section, a key outside any section;
 *   a value out of range or of the wrong type (numbers whole: "5x", " 5",
 *   "nan", "inf" and "" are refused), a word not in the key's list, a key
 *   that does not apply (chip with backend = file), a missing required key;
 *   a line longer than AALR_CONF_LINE_MAX characters (inih would split it
 *   silently), an indented line (inih would read it as a continuation of the
 *   key before), a line that is not "key = value", a NUL byte;
 *   and the cross-checks: an arm naming a zone that is not configured, two
 *   arms with one servo ID, min_deg not below max_deg, the envelope's
 *   largest centred stroke outside an arm's limits, an arm's limits outside
 *   the servo's 0..360 deg, target_max_c outside (min_c, max_c], a reset
 *   band that is empty, times shorter than the period they judge, two zones
 *   on one heater line, value file or sensor.
 * The reason has the form
 *	FILE:LINE: section.key: reason          (a line of the file)
 *	FILE: section.key: missing (required)   (a key the file does not have)
 * Comments are lines starting with ';' or '#', or " ;" after a value.
 * Booleans are "true" or "false"; integers are decimal or 0x hex; paths are
 * absolute, without blanks.
 *
 * Not thread-safe: a load sets (and restores) inih's process-wide options.
 * Every function is [init].
 */
#ifndef AALR_CONF_H
#define AALR_CONF_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define AALR_CONF_MAX_ARMS 4u
#define AALR_CONF_MAX_ZONES 4u
/* The longest line accepted, in characters without the line end (inih's
 * line buffer holds 200 bytes with "\r\n" and the NUL). */
#define AALR_CONF_LINE_MAX 196
/* The largest file accepted, in bytes. */
#define AALR_CONF_FILE_MAX (64 * 1024)
/* String fields hold at most their size minus one characters. */
#define AALR_CONF_PATH_SIZE 128u
#define AALR_CONF_NAME_SIZE 64u

enum aalr_conf_bus_mode {
	AALR_CONF_BUS_SPLIT = 0,    /* "split": request at the end of cycle k, reply at k + 1 */
	AALR_CONF_BUS_BLOCKING = 1, /* "blocking": request and reply inside one step */
};

enum aalr_conf_heater_backend {
	AALR_CONF_HEATER_GPIO = 0,  /* "gpio": a libgpiod line */
	AALR_CONF_HEATER_FILE = 1,  /* "file": a value file (aalr-sim reads it) */
};

enum aalr_conf_sensor_kind {
	AALR_CONF_SENSOR_DS18B20 = 0, /* "ds18b20": 1-Wire sysfs */
	AALR_CONF_SENSOR_NTC = 1,     /* "ntc": an NTC divider on an IIO ADC */
};

enum aalr_conf_shm_transport {
	AALR_CONF_SHM_POSIX = 0,    /* "posix": a name in /dev/shm */
	AALR_CONF_SHM_SEALED = 1,   /* "sealed": a sealed memfd handed over a socket */
};

enum aalr_conf_medium {
	AALR_CONF_MEDIUM_AIR = 0,   /* "air" */
	AALR_CONF_MEDIUM_WATER = 1, /* "water": still water */
	AALR_CONF_MEDIUM_ROWING = 2,/* "rowing": water, the arms rowing */
};

enum aalr_conf_body {
	AALR_CONF_BODY_RAIL = 0,    /* "rail": the paper's rail, one axis */
	AALR_CONF_BODY_HELD = 1,    /* "held": the body does not move */
	AALR_CONF_BODY_PLANAR = 2,  /* "planar": free in the water plane */
};

/* [rt] */
struct aalr_conf_rt {
	uint32_t period_us;           /* period_us: 250 .. 20000; default 2000 (500 Hz) */
	int32_t priority;             /* priority: SCHED_FIFO 1 .. 98 (aalr_rt's range); default 80 */
	int32_t cpu;                  /* cpu: the RT thread's CPU, 0 .. 63, -1 none; default 1 */
	int32_t dma_latency_us;       /* dma_latency_us: /dev/cpu_dma_latency hold, -1 none or
				       * 0 (the only value aalr_rt holds); default -1 */
	bool allow_degraded;          /* allow_degraded: run without RT; default false */
	uint32_t overrun_fault_count; /* overrun_fault_count: overruns in a row that fault,
				       * 1 .. 1000; default 3 */
};

/* [lease] */
struct aalr_conf_lease {
	uint32_t timeout_ms;          /* timeout_ms: the supervisor's lease, 20 .. 60000, at
				       * least 2 RT periods; default 1000 */
};

/* [bus]: exactly one of port and usb. */
struct aalr_conf_bus {
	char port[AALR_CONF_PATH_SIZE]; /* port: the device path (a pty for aalr-sim); "" */
	uint16_t usb_vid, usb_pid;    /* usb: "VVVV:PPPP" in hex, not 0000:0000; 0:0 unset */
	char usb_serial[AALR_CONF_NAME_SIZE]; /* usb_serial: the adapter's (only with usb); "" any */
	uint32_t baud;                /* baud: 9600, 57600, 115200, 1000000, 2000000, 3000000,
				       * 4000000 or 4500000 (the XW540's table); default 1000000 */
	uint32_t latency_timer_ms;    /* latency_timer_ms: the FTDI latency timer the bus
				       * runs with, 1 .. 255; default 1 */
	uint32_t margin_us;           /* margin_us: added to every reply deadline,
				       * 0 .. 100000; default 2000 (dxl_bus's) */
	uint32_t servo_timeout_ms;    /* servo_timeout_ms: no good reply this long is the
				       * SERVO_COMM fault, 1 .. 1000, at least 2 periods;
				       * default 20 */
	enum aalr_conf_bus_mode mode; /* mode: split | blocking; default split */
	uint32_t return_delay_us;     /* return_delay_us: the servos' Return Delay Time,
				       * 0 .. 508 in steps of 2; default 0 */
	uint32_t watchdog_ms;         /* watchdog_ms: the Bus Watchdog, 20 .. 2540 in its
				       * 20 ms units, at least 2 periods; default 100 */
};

/* [arm.N], N 1 .. 4. Angles: the stroke angle (stroke.h's theta_rel); the
 * servo is at zero_offset_deg + direction x angle. */
struct aalr_conf_arm {
	bool present;                 /* the file has [arm.N] */
	uint32_t servo_id;            /* servo_id: 0 .. 252; required, unique */
	int32_t direction;            /* direction: 1 or -1; default 1 */
	double zero_offset_deg;       /* zero_offset_deg: servo position of angle 0,
				       * 0 .. 360; default 180 (2048, the factory centre) */
	double min_deg, max_deg;      /* min_deg, max_deg: -180 .. 180, min below max;
				       * required; the servo's position of both within 0 .. 360 */
	uint32_t zone;                /* zone: the [zone.N] heating its joints, 0 none;
				       * default 0 */
};

/* [envelope]: the limits every stroke setpoint must keep (envelope.h's
 * maxima; its minima, centre and mean speed limits stay envelope_default's). */
struct aalr_conf_envelope {
	double max_amplitude_deg;     /* max_amplitude_deg: 2 .. 180; default 120; every
				       * arm's [min_deg, max_deg] holds +-half of it */
	double max_freq_hz;           /* max_freq_hz: 0.1 .. 5; default 2 */
	uint32_t max_accel_reg;       /* max_accel_reg: Profile Acceleration register,
				       * 20 .. 32767; default 100 (the paper's alpha) */
	double max_offset_deg;        /* max_offset_deg: 1 .. 90; default 40 */
	double homing_speed_deg_s;    /* homing_speed_deg_s: 1 .. 432; default 30 */
};

/* A sensor path, and what it names (filled by the loader). */
struct aalr_conf_sensor_path {
	char path[AALR_CONF_PATH_SIZE]; /* ds18b20: ROOT/bus/w1/devices/28-XXXXXXXXXXXX/w1_slave
					 * (or .../temperature); ntc:
					 * ROOT/bus/iio/devices/iio:deviceN/in_voltageM_raw */
	char root[AALR_CONF_PATH_SIZE]; /* ROOT: tsens's sysfs root ("/sys" on the robot) */
	char w1_id[16];               /* ds18b20: "28-0123456789ab" */
	bool w1_temperature_file;     /* ds18b20: the "temperature" file, not w1_slave */
	int32_t iio_device, iio_channel; /* ntc: N (0 .. 63) and M (0 .. 7) */
};

/* [zone.N], N 1 .. 4: one heater zone, its sensor(s), its PID and its
 * safety (tpid.h, tsafe.h; tsafe's defaults). */
struct aalr_conf_zone {
	bool present;                 /* the file has [zone.N] */
	enum aalr_conf_heater_backend backend; /* backend: gpio | file; required */
	char chip[AALR_CONF_NAME_SIZE]; /* chip: gpio only, label, name or path;
					 * default "pinctrl-rp1" */
	uint32_t line;                /* line: gpio only, offset 0 .. 511; required with gpio */
	char value_file[AALR_CONF_PATH_SIZE]; /* value_file: file only; required with file */
	enum aalr_conf_sensor_kind sensor; /* sensor: ds18b20 | ntc; required */
	struct aalr_conf_sensor_path sensor_path;  /* sensor_path: required */
	struct aalr_conf_sensor_path sensor_path2; /* sensor_path2: a second sensor of the
						    * same kind (disagreement check); "" none */
	uint32_t sensor_period_ms;    /* sensor_period_ms: the reader's, 100 .. 10000;
				       * default 1000 */
	/* ntc only: the divider and the Beta model (tsens.h). */
	double ntc_r_fixed_ohm;       /* ntc_r_fixed_ohm: 100 .. 1e6; default 10000 */
	double ntc_supply_v;          /* ntc_supply_v: 1 .. 5.5; default 3.3 */
	double ntc_r0_ohm;            /* ntc_r0_ohm: 100 .. 1e6; default 10000 */
	double ntc_t0_c;              /* ntc_t0_c: 0 .. 50; default 25 */
	double ntc_beta;              /* ntc_beta: 1000 .. 10000; default 3950 */
	/* PID (tpid.h) */
	double kp;                    /* kp: duty per degC, 0 .. 10; default 0.25 */
	double ki;                    /* ki: duty per degC s, 0 .. 1; default 0.002 */
	double kd;                    /* kd: duty per degC/s, 0 .. 100; default 2 */
	double d_filter_s;            /* d_filter_s: derivative filter, 0 .. 60; default 2 */
	double duty_max;              /* duty_max: the PID's output limit, 0.05 .. 1; default 1 */
	double ramp_c_per_s;          /* ramp_c_per_s: setpoint ramp, 0 (steps) .. 10; default 0 */
	double pid_rate_hz;           /* pid_rate_hz: 0.5 .. 100, at most the RT rate;
				       * default 10 */
	uint32_t window_ms;           /* window_ms: time-proportioning window, 100 .. 10000;
				       * default 1000 */
	uint32_t min_on_ms, min_off_ms; /* min_on_ms, min_off_ms: shortest pulse and gap,
					 * 0 .. 1000, below window_ms; default 20 each */
	double target_max_c;          /* target_max_c: highest target, in (min_c, max_c];
				       * default 50 (tsafe's target margin is max_c - this) */
	/* safety (tsafe.h) */
	double min_c, max_c;          /* min_c: -55 .. 50, default -20; max_c: 0 .. 125,
				       * default 60 */
	double reset_hyst_c;          /* reset_hyst_c: 0 .. 20, leaving a band inside
				       * [min_c, max_c]; default 5 */
	uint32_t stale_ms;            /* stale_ms: 200 .. 60000, at least 2 sensor periods;
				       * default 3000 */
	double fail_margin_c;         /* fail_margin_c: 0.1 .. 10; default 0.5 */
	uint32_t fail_ms;             /* fail_ms: 100 .. 600000; default 2000 */
	double melt_band_c;           /* melt_band_c: 0 .. 5; default 1 */
	double runaway_hyst_c;        /* runaway_hyst_c: 0 .. 20; default 3 */
	uint32_t runaway_ms;          /* runaway_ms: 1000 .. 3600000; default 60000 */
	uint32_t unreachable_ms;      /* unreachable_ms: 1000 .. 3600000; default 20000 */
	double disagree_c;            /* disagree_c: 0.5 .. 20; default 5 */
	uint32_t disagree_ms;         /* disagree_ms: 0 .. 600000; default 3000 */
	uint32_t lease_ms;            /* lease_ms: the heater's PID lease, 10 .. 60000, at
				       * least 2 PID periods; default 1000 */
	uint32_t medium_grace_ms;     /* medium_grace_ms: 0 .. 600000; default 10000 */
	double ambient_margin_c;      /* ambient_margin_c: 0 .. 20; default 1 */
};

/* [shm] */
struct aalr_conf_shm {
	char name[AALR_CONF_NAME_SIZE]; /* name: "/" and 1 .. 62 characters without "/";
					 * default "/aalr" */
	char group[32];               /* group: a group name (mode 0660 for it); "" none */
	enum aalr_conf_shm_transport transport; /* transport: posix | sealed; default posix */
	char socket[108];             /* socket: sealed only, absolute; default
				       * "/run/aalr/shm.sock" */
};

/* [sim]: read by aalr-sim only (aalr-rt accepts the section and ignores it). */
struct aalr_conf_sim {
	double initial_c;             /* initial_c: the joints at start, -20 .. 60; default 20 */
	double ambient_c;             /* ambient_c: -20 .. 50; default 20 */
	enum aalr_conf_medium medium; /* medium: air | water | rowing; default air */
	enum aalr_conf_body body;     /* body: rail | held | planar; default rail */
	bool wire_pacing;             /* wire_pacing: bytes at the baud's byte time; default true */
	uint32_t latency_timer_ms;    /* latency_timer_ms: charged like an FTDI adapter,
				       * 0 .. 255, 0 none; default 1 */
	bool clamp;                   /* clamp: the arms start in the stiffness fixture
				       * (the sim's "clamp on"); default false */
	char state_dir[AALR_CONF_PATH_SIZE]; /* state_dir: where it writes the w1_slave files;
					      * default "/tmp/aalr-sim" */
	char link[AALR_CONF_PATH_SIZE]; /* link: the pty's symlink; default "/tmp/aalr-sim/dxl" */
};

/* [supervisor]: read by aalr-supervisor only (aalr-rt and aalr-sim accept the
 * section and ignore it). The mode machine's keys are struct modes_config's
 * fields (supervisor/modes/modes.h) with its defaults and ranges; the
 * cross-checks between them are modes_config_check()'s, run by the
 * supervisor. */
enum aalr_conf_abort_heat {
	AALR_CONF_ABORT_HEAT_HOLD = 0, /* "hold": the targets as they were */
	AALR_CONF_ABORT_HEAT_OFF = 1,  /* "off": every zone off */
};

struct aalr_conf_supervisor {
	char socket[108];             /* socket: the control socket, absolute; default
				       * "/run/aalr/supervisor.sock" */
	char socket_group[32];        /* socket_group: its group (mode 0660); "" none */
	char runs_dir[AALR_CONF_PATH_SIZE]; /* runs_dir: run folders, relative to the
					     * working directory or absolute; default "runs" */
	char name[AALR_CONF_NAME_SIZE]; /* name: the session's run folder name; default
					 * "session" */
	char truth_shm[AALR_CONF_NAME_SIZE]; /* truth_shm: aalr-sim's ground truth segment
					      * (absent: no truth speeds); default "/aalr-sim" */
	double tick_hz;               /* tick_hz: the loop's rate, 1 .. 1000, at least 4
				       * ticks per lease timeout; default 100 */
	enum aalr_conf_abort_heat abort_heat; /* abort_heat: hold | off; default off */
	/* the mode machine (struct modes_config) */
	double melt_c;                /* 20 .. 40; default 29.76 */
	double aquatic_target_c;      /* 20 .. 80; default 40 */
	double melted_margin_k;       /* 0.1 .. 20; default 2 */
	double melted_dwell_s;        /* 0 .. 3600; default 10 */
	double to_aquatic_timeout_s;  /* 1 .. 86400; default 600 */
	double nucleation_c;          /* -40 .. 40; default 9.76 */
	double refreeze_margin_k;     /* 0 .. 40; default 5 */
	double recal_undercool_k;     /* 0.5 .. 60; default 5 */
	double recal_rise_k;          /* 0.2 .. 40; default 3 */
	double freeze_drop_k;         /* 0 .. 40; default 2 */
	double freeze_below_c;        /* -40 .. 40; default 26 */
	double frozen_dwell_s;        /* 0 .. 3600; default 10 */
	double stop_timeout_s;        /* 0.1 .. 3600; default 15 */
	double home_timeout_s;        /* 0.1 .. 3600; default 60 */
	double home_centre_deg;       /* -180 .. 180; default 0 */
	double freeze_timeout_s;      /* 1 .. 86400; default 900 */
	bool probe_on;                /* the stiffness probe before AERIAL; default true */
	double probe_rigid_nm_rad;    /* 1e-6 .. 100; default 0.03 */
	double probe_timeout_s;       /* 0.1 .. 3600; default 60 */
	double reset_timeout_s;       /* 0.1 .. 600; default 5 */
	/* the stiffness probe (supervisor/probe) */
	double probe_deflection_deg;  /* 1 .. 15; default 10 (sup_probe: at 5 one current step exceeds the solid/liquid gap) */
	double probe_settle_s;        /* 0 .. 60; default 0.5 */
	double probe_measure_s;       /* 0.01 .. 60; default 0.5 */
	double probe_kt_nm_a;         /* the servo's torque per ampere, 0.01 .. 10;
				       * default 1.408 (the XW540's) */
};

struct aalr_conf {
	struct aalr_conf_rt rt;
	struct aalr_conf_lease lease;
	struct aalr_conf_bus bus;
	struct aalr_conf_arm arms[AALR_CONF_MAX_ARMS];    /* [arm.N] is arms[N - 1] */
	struct aalr_conf_envelope envelope;
	struct aalr_conf_zone zones[AALR_CONF_MAX_ZONES]; /* [zone.N] is zones[N - 1] */
	struct aalr_conf_shm shm;
	struct aalr_conf_sim sim;
	struct aalr_conf_supervisor supervisor;
	unsigned n_arms, n_zones;     /* how many are present */
};

/* Every field at its default, no arm and no zone present (so not loadable
 * as it is: a file needs a bus and an arm). Zero-fills the struct first, so
 * two defaults compare equal with memcmp. */
void aalr_conf_default(struct aalr_conf *c);

/*
 * Load the file at @path over the defaults: on success *@c is the file's
 * configuration (every key not in the file at its default) and 0 is
 * returned. On any error *@c is untouched and @err (@errlen bytes, may be
 * NULL) holds the one-line reason (see above). Codes: -EINVAL (the file is
 * refused), -EFBIG (larger than AALR_CONF_FILE_MAX), or the -errno of
 * open/read ("FILE: No such file or directory").
 */
int aalr_conf_load(struct aalr_conf *c, const char *path, char *err, size_t errlen);

/* The same for the text @text, named @name in the reasons (for tests). */
int aalr_conf_load_string(struct aalr_conf *c, const char *name, const char *text, char *err,
			  size_t errlen);

/*
 * Write the effective configuration to @f as an INI file that loads back to
 * an equal struct (memcmp): every section present, every key that applies,
 * defaults included, optional strings only when set. 0, or -EIO when a
 * write failed.
 */
int aalr_conf_print(const struct aalr_conf *c, FILE *f);

/*
 * Write the configuration reference to @f as Markdown (docs/config.md): the
 * syntax, then per section a table of every key with its unit, default,
 * accepted values (the loader's own ranges and words) and meaning. 0;
 * -EINVAL when a key of the loader's table has no line of meaning or a line
 * names no key (@err names it, nothing is written); -ENOMEM; -EIO when a
 * write failed.
 */
int aalr_conf_print_reference(FILE *f, char *err, size_t errlen);

#endif /* AALR_CONF_H */

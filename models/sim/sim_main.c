/* SPDX-License-Identifier: MIT */
/*
 * aalr-sim: the plant aalr-rt drives, as its own process, on the robot's
 * interfaces: Protocol 2.0 bytes on a pty (the emulated XW540s, loaded by the
 * water on the arms), heater value files it reads, DS18B20 w1_slave files it
 * writes, and its ground truth in its own shared memory.
 */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_conf.h"
#include "aalr_time.h"
#include "aalr_tty.h"
#include "sim_app.h"
#include "sim_conf.h"

volatile sig_atomic_t sim_app__signalled;

static const struct aalr_cli_doc doc = {
	.summary = "the simulated robot aalr-rt drives: emulated XW540 servos on a pty, the arms "
		   "in water, the body, the joints' heat, sensor files",
	.usage = "--config FILE [OPTIONS]",
	.options =
		"  --config FILE          the robot's INI file (required: config/sim.ini in the source\n"
		"                         tree); [arm.N], [zone.N], [bus] baud and [sim] are read\n"
		"  --link PATH            the pty's symlink (default: sim.link; bus.port must match)\n"
		"  --state-dir DIR        the lock and the command FIFO (default: sim.state_dir)\n"
		"  --truth-shm NAME       the ground truth's POSIX shm segment, \"/name\"\n"
		"                         (default /aalr-sim)\n"
		"  --ids LIST             servo IDs of arms 1.. in order, 1 to 4 of 0..252, e.g.\n"
		"                         1,2,3,4 (default: the arms' servo_id)\n"
		"  --zones N              serve the first N heater zones, 0..configured (default: all)\n"
		"  --baud N               the servos' rate and the wire's, bit/s: 9600 57600 115200\n"
		"                         1000000 2000000 3000000 4000000 4500000 (default: bus.baud)\n"
		"  --initial-c C          the joints at start, degC in [-20, 60] (default: sim.initial_c)\n"
		"  --ambient-c C          the air or water, degC in [-20, 50] (default: sim.ambient_c)\n"
		"  --medium M             air | water | rowing (default: sim.medium)\n"
		"  --body B               rail | held | planar (default: sim.body)\n"
		"  --no-wire-pacing       send at memory speed, not the baud's 10 bits a byte\n"
		"                         (default: sim.wire_pacing)\n"
		"  --latency-timer-ms N   an FTDI latency timer charged per reply burst, ms in\n"
		"                         [0, 255], 0 none (default: sim.latency_timer_ms)\n"
		"  --sensor-period-ms N   between sensor files, ms in [100, 10000] (default 750, a\n"
		"                         DS18B20's conversion)\n"
		"  --drop-every N         drop every Nth reply (replies; 0..1000000, 0 off; default 0)\n"
		"  --corrupt-every N      flip a CRC bit in every Nth reply (replies; 0..1000000;\n"
		"                         default 0)\n"
		"  --delay-us N           add N to every reply's Return Delay Time (us; 0..1000000;\n"
		"                         default 0)\n"
		"  --silent-after N       stop answering after N packets received (packets;\n"
		"                         0..1000000000; default 0)\n"
		"  --split N              send replies in pieces of N bytes (bytes; 0..1024; default 0)\n"
		"  --hw-error ID:BITS     raise Hardware Error Status BITS (1..0xff) on servo ID at\n"
		"                         start (aalr-dxl-sim's switches, as the hw-error command)\n"
		"  --priority N           SCHED_FIFO priority of the step and bus threads, 1..98, 0\n"
		"                         normal scheduling (default 0; below aalr-rt's 80)\n"
		"  --duration-s S         stop by itself after S s of real time, [0, 86400], 0 never\n"
		"                         (default 0)\n",
	.example = "  build/bin/aalr-sim --config config/sim.ini &\n"
		   "  echo 'servo-silent 2 on' > /tmp/aalr-sim/cmd\n",
	.notes = "Readiness: one line on stdout, printed once the pty, the link, the sensor files,\n"
		 "the FIFO and the truth segment exist and the plant steps:\n"
		 "  aalr-sim: N servo(s) on /dev/pts/K = LINK, Z zone(s) in STATE_DIR\n"
		 "State dir: aalr-sim.lock (our pid, locked: a second aalr-sim on it is refused, as\n"
		 "on LINK.lock for the link), cmd (the command FIFO). Sensor files are written\n"
		 "atomically at each [zone.N] sensor_path; heater value files are read at\n"
		 "value_file, and a \"1\" counts only while its writer (drivers/heater) holds the\n"
		 "file's lock, so a killed controller's heater is off.\n"
		 "Commands, one a line into STATE_DIR/cmd, each answered on stdout with\n"
		 "\"aalr-sim: ok: LINE\" or \"aalr-sim: refused: LINE: why\":\n"
		 "  servo-silent ID on|off        hw-error ID BITS (1..0xff)\n"
		 "  sensor-frozen ZONE on|off     sensor-detached ZONE on|off (reads the ambient)\n"
		 "  sensor-crc ZONE on|off        heater-disconnected ZONE on|off\n"
		 "  clamp on|off                  every arm into the stiffness fixture at its present\n"
		 "                                angle (the joints alone load the servos) or out\n"
		 "  medium air|water|rowing AMBIENT_C  the robot into that medium at AMBIENT_C\n"
		 "                                (whole degC, -20..50): the joints' cooling, the\n"
		 "                                arms' and body's fluid; heat and phase are kept\n"
		 "SIGTERM/SIGINT: the link, the FIFO, the sensor files and the truth segment are\n"
		 "removed (the lock files stay, unlocked), a summary line (steps, late steps,\n"
		 "step times) is printed, exit 0. A config file aalr-sim cannot serve is a usage\n"
		 "error like a bad flag.\n",
};

struct overrides {
	const char *config, *link, *state_dir, *truth_shm;
	uint8_t ids[SIM_MAX_ARMS];
	unsigned n_ids;                /* 0: the file's */
	int medium, body;              /* -1: the file's */
	bool zones_set, baud_set, initial_set, ambient_set, no_pacing, latency_set, sensor_set;
	uint64_t zones, baud, latency_ms, sensor_ms, priority;
	struct dxl_emu_faults faults;
	struct sim_cmd hw_error;       /* kind 0: none */
	double initial_c, ambient_c;
};

static int parse_ids(const char *text, struct overrides *o)
{
	char buf[64], *save = NULL, *tok, err[160];
	unsigned n = 0;

	if (strlen(text) >= sizeof(buf) || !text[0] || text[strlen(text) - 1] == ',' ||
	    strstr(text, ",,"))
		return aalr_cli_usage("--ids %s: want 1 to 4 servo IDs like 1,2,3,4", text);
	strcpy(buf, text);
	for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
		uint64_t v;

		if (n == SIM_MAX_ARMS)
			return aalr_cli_usage("--ids %s: want 1 to 4 servo IDs like 1,2,3,4", text);
		if (aalr_cli_parse_u64("--ids", tok, 0, 252, &v, err, sizeof(err)) != 0)
			return aalr_cli_usage("%s", err);
		for (unsigned j = 0; j < n; j++)
			if (o->ids[j] == v)
				return aalr_cli_usage("--ids %s: servo ID %u twice", text,
						      (unsigned)v);
		o->ids[n++] = (uint8_t)v;
	}
	o->n_ids = n;
	return 0;
}

/* @text one of the three @words (its index in *@out), or the usage error. */
static int word(const char *flag, const char *text, const char *const *words, int *out)
{
	for (int i = 0; i < 3; i++)
		if (strcmp(text, words[i]) == 0) {
			*out = i;
			return 0;
		}
	return aalr_cli_usage("%s %s: want %s, %s or %s", flag, text, words[0], words[1], words[2]);
}

/* An absolute path that leaves @room characters for what is appended. */
static int check_path(const char *flag, const char *text, size_t room)
{
	if (text[0] != '/' || strlen(text) + room >= SIM_PATH_SIZE)
		return aalr_cli_usage("%s %s: want an absolute path of at most %zu characters", flag,
				      text, SIM_PATH_SIZE - room - 1);
	return 0;
}

static int check_shm_name(const char *text)
{
	size_t n = strlen(text);

	if (n < 2 || n > 63 || text[0] != '/' || strchr(text + 1, '/'))
		return aalr_cli_usage("--truth-shm %s: want \"/name\", 1..62 characters without '/'",
				      text);
	return 0;
}

/* The overrides onto the file's configuration (all checked already but
 * --zones against the file's count); 0 or the usage exit code. */
static int apply(struct sim_config *c, const struct overrides *o)
{
	if (o->link)
		strcpy(c->link, o->link);
	if (o->state_dir)
		strcpy(c->state_dir, o->state_dir);
	if (o->truth_shm)
		strcpy(c->truth_shm, o->truth_shm);
	for (unsigned i = 0; i < o->n_ids; i++) {
		if (i >= c->n_arms) /* an arm the file does not have */
			c->arm[i] = (struct sim_arm_config){.direction = 1, .zero_offset_deg = 180};
		c->arm[i].servo_id = o->ids[i];
	}
	if (o->n_ids)
		c->n_arms = o->n_ids;
	if (o->zones_set && o->zones > c->n_zones)
		return aalr_cli_usage("--zones %llu: want an integer in [0, %u] (the file's zones)",
				      (unsigned long long)o->zones, c->n_zones);
	if (o->zones_set)
		c->n_zones = (unsigned)o->zones;
	if (o->baud_set)
		c->baud = (uint32_t)o->baud;
	if (o->medium >= 0)
		c->medium = (enum sim_medium)o->medium;
	if (o->body >= 0)
		c->body = (enum sim_body)o->body;
	if (o->initial_set)
		c->initial_c = o->initial_c;
	if (o->ambient_set)
		c->ambient_c = o->ambient_c;
	if (o->no_pacing)
		c->wire_pacing = false;
	if (o->latency_set)
		c->latency_timer_ms = (uint32_t)o->latency_ms;
	if (o->sensor_set)
		c->sensor_period_ms = (uint32_t)o->sensor_ms;
	c->emu_faults = o->faults;
	return 0;
}

static int baud(const char *text, uint64_t *out)
{
	char err[160];

	if (aalr_cli_parse_u64("--baud", text, 9600, 4500000, out, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	if (dxl_baud_code((uint32_t)*out) < 0)
		return aalr_cli_usage("--baud %s: want 9600, 57600, 115200, 1000000, 2000000, "
				      "3000000, 4000000 or 4500000", text);
	return 0;
}

static int number(const char *flag, const char *text, double lo, double hi, double *out)
{
	char err[160];

	if (aalr_cli_parse_double(flag, text, lo, hi, out, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	return 0;
}

static int integer(const char *flag, const char *text, uint64_t lo, uint64_t hi, uint64_t *out)
{
	char err[160];

	if (aalr_cli_parse_u64(flag, text, lo, hi, out, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	return 0;
}

/* A fault switch's count, in aalr-dxl-sim's range for it. */
static int count(const char *flag, const char *text, uint64_t hi, uint32_t *out)
{
	uint64_t v;
	int r = integer(flag, text, 0, hi, &v);

	if (r == 0)
		*out = (uint32_t)v;
	return r;
}

/* "ID:BITS", the hw-error command's operands. */
static int hw_error(const char *text, struct sim_cmd *out)
{
	char line[64];
	const char *why = NULL;
	const char *colon = strchr(text, ':');

	if (!colon || strlen(text) > 40)
		return aalr_cli_usage("--hw-error %s: want ID:BITS, e.g. 2:0x20", text);
	snprintf(line, sizeof(line), "hw-error %.*s %s", (int)(colon - text), text, colon + 1);
	if (sim_cmd_parse(line, out, &why) != 0)
		return aalr_cli_usage("--hw-error %s: %s", text, why);
	return 0;
}

enum {
	OPT_CONFIG = 256, OPT_LINK, OPT_STATE, OPT_SHM, OPT_IDS, OPT_ZONES, OPT_BAUD,
	OPT_INITIAL, OPT_AMBIENT, OPT_MEDIUM, OPT_BODY, OPT_NO_PACING, OPT_LATENCY,
	OPT_SENSOR, OPT_DURATION, OPT_PRIORITY, OPT_DROP, OPT_CORRUPT, OPT_DELAY, OPT_SILENT,
	OPT_SPLIT, OPT_HW_ERROR, OPT_VERSION,
};

static int options(int argc, char **argv, struct overrides *o, double *duration_s)
{
	static const struct option lo[] = {
		{"config", required_argument, NULL, OPT_CONFIG},
		{"link", required_argument, NULL, OPT_LINK},
		{"state-dir", required_argument, NULL, OPT_STATE},
		{"truth-shm", required_argument, NULL, OPT_SHM},
		{"ids", required_argument, NULL, OPT_IDS},
		{"zones", required_argument, NULL, OPT_ZONES},
		{"baud", required_argument, NULL, OPT_BAUD},
		{"initial-c", required_argument, NULL, OPT_INITIAL},
		{"ambient-c", required_argument, NULL, OPT_AMBIENT},
		{"medium", required_argument, NULL, OPT_MEDIUM},
		{"body", required_argument, NULL, OPT_BODY},
		{"no-wire-pacing", no_argument, NULL, OPT_NO_PACING},
		{"latency-timer-ms", required_argument, NULL, OPT_LATENCY},
		{"sensor-period-ms", required_argument, NULL, OPT_SENSOR},
		{"duration-s", required_argument, NULL, OPT_DURATION},
		{"priority", required_argument, NULL, OPT_PRIORITY},
		{"drop-every", required_argument, NULL, OPT_DROP},
		{"corrupt-every", required_argument, NULL, OPT_CORRUPT},
		{"delay-us", required_argument, NULL, OPT_DELAY},
		{"silent-after", required_argument, NULL, OPT_SILENT},
		{"split", required_argument, NULL, OPT_SPLIT},
		{"hw-error", required_argument, NULL, OPT_HW_ERROR},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, OPT_VERSION},
		{NULL, 0, NULL, 0},
	};
	static const char *const media[] = {"air", "water", "rowing"};
	static const char *const bodies[] = {"rail", "held", "planar"};
	int ch, r = 0;

	o->medium = o->body = -1;
	opterr = 0;
	while (r == 0 && (ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case OPT_CONFIG: o->config = optarg; break;
		case OPT_LINK:
			o->link = optarg;
			r = check_path("--link", optarg, 5); /* + ".lock" */
			break;
		case OPT_STATE:
			o->state_dir = optarg;
			r = check_path("--state-dir", optarg, 15); /* + "/aalr-sim.lock" */
			break;
		case OPT_SHM:
			o->truth_shm = optarg;
			r = check_shm_name(optarg);
			break;
		case OPT_IDS: r = parse_ids(optarg, o); break;
		case OPT_ZONES:
			o->zones_set = true;
			r = integer("--zones", optarg, 0, SIM_MAX_ZONES, &o->zones);
			break;
		case OPT_BAUD:
			o->baud_set = true;
			r = baud(optarg, &o->baud);
			break;
		case OPT_INITIAL:
			o->initial_set = true;
			r = number("--initial-c", optarg, -20, 60, &o->initial_c);
			break;
		case OPT_AMBIENT:
			o->ambient_set = true;
			r = number("--ambient-c", optarg, -20, 50, &o->ambient_c);
			break;
		case OPT_MEDIUM: r = word("--medium", optarg, media, &o->medium); break;
		case OPT_BODY: r = word("--body", optarg, bodies, &o->body); break;
		case OPT_NO_PACING: o->no_pacing = true; break;
		case OPT_LATENCY:
			o->latency_set = true;
			r = integer("--latency-timer-ms", optarg, 0, 255, &o->latency_ms);
			break;
		case OPT_SENSOR:
			o->sensor_set = true;
			r = integer("--sensor-period-ms", optarg, 100, 10000, &o->sensor_ms);
			break;
		case OPT_DROP:
			r = count("--drop-every", optarg, 1000000, &o->faults.drop_every);
			break;
		case OPT_CORRUPT:
			r = count("--corrupt-every", optarg, 1000000, &o->faults.corrupt_crc_every);
			break;
		case OPT_DELAY:
			r = count("--delay-us", optarg, 1000000, &o->faults.extra_delay_us);
			break;
		case OPT_SILENT:
			r = count("--silent-after", optarg, 1000000000, &o->faults.silent_after);
			break;
		case OPT_SPLIT:
			r = count("--split", optarg, DXL_MAX_FRAME, &o->faults.split_reply_bytes);
			break;
		case OPT_HW_ERROR: r = hw_error(optarg, &o->hw_error); break;
		case OPT_PRIORITY:
			r = integer("--priority", optarg, 0, 98, &o->priority);
			break;
		case OPT_DURATION:
			r = number("--duration-s", optarg, 0, 86400, duration_s);
			break;
		case 'h': return -aalr_cli_help(&doc) - 1;
		case OPT_VERSION: return -aalr_cli_version() - 1;
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (r != 0)
		return r;
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (!o->config)
		return aalr_cli_usage("--config: required (e.g. --config config/sim.ini)");
	return 0;
}

static bool has_arm(const struct sim_config *c, uint32_t id)
{
	for (unsigned i = 0; i < c->n_arms; i++)
		if (c->arm[i].servo_id == id)
			return true;
	return false;
}

/* Every usage and configuration error, before anything is created. */
static int configure(int argc, char **argv, struct sim_app *a)
{
	static struct aalr_conf conf; /* large */
	struct overrides o = {0};
	const char *why = NULL;
	char err[512];
	int r = options(argc, argv, &o, &a->duration_s);

	if (r != 0)
		return r;
	aalr_conf_default(&conf);
	if (aalr_conf_load(&conf, o.config, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	/* --link replaces sim.link, and with it the bus.port it must match. */
	if (o.link)
		strcpy(conf.bus.port, "");
	a->priority = (int)o.priority;
	a->hw_error = o.hw_error;
	if (sim_conf_fill(&a->cfg, &conf, o.config, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	if ((r = apply(&a->cfg, &o)) != 0)
		return r;
	if (sim_config_check(&a->cfg, &why) != 0)
		return aalr_cli_usage("%s: %s", o.config, why);
	if (o.hw_error.kind && !has_arm(&a->cfg, o.hw_error.target))
		return aalr_cli_usage("--hw-error %u:...: no servo %u among the arms",
				      o.hw_error.target, o.hw_error.target);
	return 0;
}

/* mkdir -p of @path's directory part (@path itself when @whole). */
static int make_dirs(const char *path, bool whole)
{
	char buf[PATH_MAX];
	char *slash;

	if (snprintf(buf, sizeof(buf), "%s", path) >= (int)sizeof(buf))
		return -ENAMETOOLONG;
	if (!whole) {
		slash = strrchr(buf, '/');
		if (!slash || slash == buf)
			return 0;
		*slash = '\0';
	}
	for (char *p = buf + 1;; p++) {
		if (*p == '/' || *p == '\0') {
			char c = *p;

			*p = '\0';
			if (mkdir(buf, 0755) != 0 && errno != EEXIST)
				return -errno;
			*p = c;
			if (!c)
				return 0;
		}
	}
}

/* Hold @path's lock for our lifetime, our pid in it; the fd, or the
 * failure's exit code (1) with the holder named. */
static int take_lock(const char *path, const char *what, int *fd_out)
{
	int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
	char pid[24] = "";

	if (fd < 0)
		return aalr_cli_fail("%s: %s", path, strerror(errno));
	if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
		ssize_t n = pread(fd, pid, sizeof(pid) - 1, 0);

		close(fd);
		pid[n > 0 ? n : 0] = '\0';
		pid[strcspn(pid, "\n")] = '\0';
		return aalr_cli_fail("another aalr-sim (pid %s) serves %s", pid[0] ? pid : "?", what);
	}
	snprintf(pid, sizeof(pid), "%d\n", (int)getpid());
	if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, strlen(pid), 0) < 0) {
		close(fd);
		return aalr_cli_fail("%s: %s", path, strerror(errno));
	}
	*fd_out = fd;
	return 0;
}

static int open_truth(struct sim_app *a)
{
	const struct aalr_shm_region_spec spec = {
		.id = SIM_TRUTH_REGION_ID, .kind = AALR_SHM_KIND_STATUS,
		.size = aalr_status_footprint(sizeof(struct sim_truth)),
	};
	const struct aalr_shm_config sc = {.name = a->cfg.truth_shm, .regions = &spec,
					   .n_regions = 1};
	char err[256];
	size_t size;
	void *mem;
	int ret = aalr_shm_create(&a->shm, &sc, err, sizeof(err));

	if (ret != 0)
		return aalr_cli_fail("%s", err);
	mem = aalr_shm_region(a->shm, SIM_TRUTH_REGION_ID, &size);
	if (!mem || aalr_status_init(mem, size, sizeof(struct sim_truth)) != 0 ||
	    aalr_status_attach(&a->truth, mem, size, sizeof(struct sim_truth)) != 0 ||
	    aalr_shm_publish(a->shm) != 0)
		return aalr_cli_fail("%s: the truth block cannot be formatted", a->cfg.truth_shm);
	return 0;
}

static int open_bus(struct sim_app *a)
{
	a->pty = aalr_tty_open_pty(a->slave, sizeof(a->slave));
	if (a->pty < 0)
		return aalr_cli_fail("pty: %s", strerror(-a->pty));
	/* Hold the slave open ourselves: with no slave open, the master reads
	 * EIO and polls as hung up. */
	a->keep_slave = open(a->slave, O_RDWR | O_NOCTTY | O_CLOEXEC);
	if (a->keep_slave < 0)
		return aalr_cli_fail("%s: %s", a->slave, strerror(errno));
	/* The link lock is ours: whatever is at the link is a dead simulator's. */
	unlink(a->cfg.link);
	if (symlink(a->slave, a->cfg.link) != 0)
		return aalr_cli_fail("symlink %s: %s", a->cfg.link, strerror(errno));
	a->link_made = true;
	sim_wire_init(&a->wire, a->cfg.baud, a->cfg.wire_pacing, a->cfg.latency_timer_ms);
	return 0;
}

static int open_fifo(struct sim_app *a)
{
	snprintf(a->fifo_path, sizeof(a->fifo_path), "%s/cmd", a->cfg.state_dir);
	unlink(a->fifo_path);
	if (mkfifo(a->fifo_path, 0600) != 0)
		return aalr_cli_fail("mkfifo %s: %s", a->fifo_path, strerror(errno));
	/* Read-write: the FIFO never reads end-of-file when a writer leaves. */
	a->fifo = open(a->fifo_path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
	if (a->fifo < 0)
		return aalr_cli_fail("%s: %s", a->fifo_path, strerror(errno));
	return 0;
}

static int setup(struct sim_app *a)
{
	const char *why = NULL;
	char err[256];
	int ret;

	if ((ret = make_dirs(a->cfg.state_dir, true)) != 0)
		return aalr_cli_fail("%s: %s", a->cfg.state_dir, strerror(-ret));
	snprintf(a->dir_lock_path, sizeof(a->dir_lock_path), "%s/aalr-sim.lock", a->cfg.state_dir);
	snprintf(a->link_lock_path, sizeof(a->link_lock_path), "%s.lock", a->cfg.link);
	if ((ret = take_lock(a->dir_lock_path, a->cfg.state_dir, &a->dir_lock)) != 0)
		return ret;
	if ((ret = make_dirs(a->cfg.link, false)) != 0)
		return aalr_cli_fail("%s: %s", a->cfg.link, strerror(-ret));
	if ((ret = take_lock(a->link_lock_path, a->cfg.link, &a->link_lock)) != 0)
		return ret;
	if (sim_plant_new(&a->plant, &a->cfg, err, sizeof(err)) != 0)
		return aalr_cli_fail("%s", err);
	if (a->hw_error.kind && sim_plant_command(a->plant, &a->hw_error, &why) != 0)
		return aalr_cli_fail("--hw-error: servo %u: %s", a->hw_error.target, why);
	if ((ret = open_bus(a)) != 0)
		return ret;
	for (unsigned z = 0; z < a->cfg.n_zones; z++) {
		sim_heater_in_init(&a->heat[z]);
		if ((ret = make_dirs(a->cfg.zone[z].sensor_path, false)) != 0)
			return aalr_cli_fail("%s: %s", a->cfg.zone[z].sensor_path, strerror(-ret));
	}
	if ((ret = sim_app__write_sensors(a)) != 0)
		return aalr_cli_fail("sensor files: %s", strerror(-ret));
	if ((ret = open_fifo(a)) != 0)
		return ret;
	return open_truth(a);
}

static void teardown(struct sim_app *a)
{
	if (a->fifo >= 0) {
		close(a->fifo);
		unlink(a->fifo_path);
	}
	if (a->link_made)
		unlink(a->cfg.link);
	for (unsigned z = 0; z < a->cfg.n_zones; z++) {
		sim_heater_in_close(&a->heat[z]);
		if (a->sensor_hung[z])
			sim_w1_release(&a->cfg.zone[z]); /* nobody left blocked on it */
		if (a->sensor_made[z])
			unlink(a->cfg.zone[z].sensor_path);
	}
	aalr_shm_close(a->shm);
	if (a->keep_slave >= 0)
		close(a->keep_slave);
	if (a->pty >= 0)
		close(a->pty);
	sim_plant_free(a->plant);
	/* The lock files stay: unlinking one while another simulator has it
	 * open, waiting, would let a third lock a new file of the same name. */
	if (a->link_lock >= 0)
		close(a->link_lock);
	if (a->dir_lock >= 0)
		close(a->dir_lock);
}

static void on_signal(int sig)
{
	(void)sig;
	sim_app__signalled = 1;
}

/* Both plant threads at @prio; 0 or the errno of the refusal. */
static int real_time(pthread_t step, pthread_t bus, int prio)
{
	struct sched_param sp = {.sched_priority = prio};
	int ret = pthread_setschedparam(step, SCHED_FIFO, &sp);

	return ret ? ret : pthread_setschedparam(bus, SCHED_FIFO, &sp);
}

static int run(struct sim_app *a)
{
	struct sigaction sa = {.sa_handler = on_signal};
	pthread_t step, bus;
	double p50, p99, max;
	struct sim_truth t;
	int ret;

	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGTERM, &sa, NULL);
	/* A reader of our stdout may go away (a test closes the pipe). */
	signal(SIGPIPE, SIG_IGN);
	if (pthread_create(&step, NULL, sim_app__step_thread, a) != 0)
		return aalr_cli_fail("the step thread cannot start");
	if (pthread_create(&bus, NULL, sim_app__bus_thread, a) != 0) {
		atomic_store(&a->stop, true);
		pthread_join(step, NULL);
		return aalr_cli_fail("the bus thread cannot start");
	}
	if (a->priority && (ret = real_time(step, bus, a->priority)) != 0) {
		atomic_store(&a->stop, true);
		pthread_join(bus, NULL);
		pthread_join(step, NULL);
		return aalr_cli_fail("--priority %d: SCHED_FIFO not granted: %s", a->priority,
				     strerror(ret));
	}
	/* Ready once the plant has stepped: the truth holds a state. */
	while (atomic_load_explicit(&a->steps_run, memory_order_acquire) == 0 && !sim_app__signalled)
		usleep(1000);
	printf("%s: %u servo(s) on %s = %s, %u zone(s) in %s\n", aalr_cli_name(), a->cfg.n_arms,
	       a->slave, a->cfg.link, a->cfg.n_zones, a->cfg.state_dir);
	sim_app__main_loop(a);
	atomic_store(&a->stop, true);
	pthread_join(bus, NULL);
	pthread_join(step, NULL);
	sim_plant_truth(a->plant, &t);
	sim_app__step_stats(a, &p50, &p99, &max);
	printf("%s: stopped after %llu steps (%.1f s): %llu late, %llu skipped; step p50 %.0f us, "
	       "p99 %.0f us, max %.1f us\n", aalr_cli_name(), (unsigned long long)t.steps, t.t_s,
	       (unsigned long long)t.late_steps, (unsigned long long)t.skipped_steps, p50, p99,
	       (double)t.step_ns_max / 1000.0);
	(void)max;
	return 0;
}

int main(int argc, char **argv)
{
	static struct sim_app app = {.pty = -1, .keep_slave = -1, .fifo = -1, .dir_lock = -1,
				     .link_lock = -1};
	int ret;

	aalr_cli_begin(argv[0]);
	ret = configure(argc, argv, &app);
	if (ret < 0)
		return -ret - 1; /* --help, --version */
	if (ret != 0)
		return ret;
	pthread_mutex_init(&app.lock, NULL);
	ret = setup(&app);
	if (ret == 0)
		ret = run(&app);
	teardown(&app);
	return ret;
}

/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxl: DYNAMIXEL bus tool. list, scan, ping, read, write, monitor,
 * reboot, setup. Exit status: 0 done, 1 the bus or a servo said no (or would:
 * torque during a shutdown, a goal outside the position limits), 2 usage
 * (checked before the port opens; every number strictly, aalr_cli.h). Each
 * command has its own --help.
 */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "dxl.h"

struct opts {
	uint32_t baud;
	bool baud_all;
	bool set_latency;
	bool si;
	bool dry_run;
	double hz;
	uint64_t count;           /* 0: until Ctrl-C */
	uint64_t rdt_us;
	int64_t min_pos, max_pos;
	bool rdt_set, min_set, max_set;
	long new_baud;            /* a Baud Rate code, or -1 */
	uint64_t margin_ms;       /* --margin-ms; 0: each command's default */
};

/* The reason of the last refused argument, for the one line of exit 2. */
static char why[256];

/* Strict numbers (aalr_cli): 0, or -1 with the reason in why[]. */
static int num_u64(const char *flag, const char *text, uint64_t lo, uint64_t hi, uint64_t *out)
{
	return aalr_cli_parse_u64(flag, text, lo, hi, out, why, sizeof(why)) == 0 ? 0 : -1;
}

static int num_i64(const char *flag, const char *text, int64_t lo, int64_t hi, int64_t *out)
{
	return aalr_cli_parse_i64(flag, text, lo, hi, out, why, sizeof(why)) == 0 ? 0 : -1;
}

static int num_double(const char *flag, const char *text, double lo, double hi, double *out)
{
	return aalr_cli_parse_double(flag, text, lo, hi, out, why, sizeof(why)) == 0 ? 0 : -1;
}

/* A rate the servo has a Baud Rate code for: its code, or -1 (why[]). */
static long baud_arg(const char *flag, const char *text)
{
	uint64_t v;

	if (num_u64(flag, text, 9600, 4500000, &v) != 0)
		return -1;
	if (dxl_baud_code((uint32_t)v) < 0) {
		snprintf(why, sizeof(why), "%s %s: want 9600 57600 115200 1000000 2000000 3000000 "
			 "4000000 4500000", flag, text);
		return -1;
	}
	return dxl_baud_code((uint32_t)v);
}

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
	(void)sig;
	stop = 1;
}

/* The options every command but list takes. */
#define BUS_OPTIONS \
	"  --baud N            the bus rate (baud; default 57600, the factory's): 9600 57600\n" \
	"                      115200 1000000 2000000 3000000 4000000 4500000\n" \
	"  --set-latency       set the FTDI latency timer to 1 ms when it is higher (default:\n" \
	"                      leave it, and warn)\n" \
	"  --margin-ms N       how long past its due time a reply may come (ms; 1..1000;\n" \
	"                      default: scan 5 on a pty, the latency timer + 2 on a USB adapter;\n" \
	"                      other commands 500 on a pty, the latency timer + 20); raise it\n" \
	"                      for a slow adapter or a loaded machine\n"

static const struct aalr_cli_doc doc = {
	.summary = "DYNAMIXEL Protocol 2.0 bus tool: find, read, set up and move XW540-T140 "
		   "servos",
	.usage = "[OPTIONS] COMMAND [ARGS] (aalr-dxl COMMAND --help for each)",
	.options =
	BUS_OPTIONS
	"\nCommands (aalr-dxl COMMAND --help for each; options may come anywhere):\n"
	"  list                           serial ports, with USB descriptions\n"
	"  scan PORT [--all]              the IDs and models that answer\n"
	"  ping PORT ID                   one servo's model and firmware\n"
	"  read PORT ID ITEM|ADDR [LEN]   a control-table item (raw and SI), or LEN bytes\n"
	"  write PORT ID ITEM VALUE [--si]  an item, raw or in its SI unit\n"
	"  monitor PORT ID [--hz N] [--count N]  position, velocity, current, temperature\n"
	"  reboot PORT ID                 clear a latched hardware error (torque off)\n"
	"  setup PORT ID [--rdt US] [--min-pos P] [--max-pos P] [--new-baud N] [--dry-run]\n"
	"                                 torque off, then only the settings given\n"
	"\nGeneral options:\n",
	.example =
	"  aalr-dxl-sim --ids 1,2 --link /tmp/dxl &     # or a U2D2's /dev/ttyUSB0\n"
	"  aalr-dxl --baud 1000000 scan /tmp/dxl\n"
	"  aalr-dxl --baud 1000000 write /tmp/dxl 1 torque_enable 1   # first: it sets goal := present\n"
	"  aalr-dxl --baud 1000000 write /tmp/dxl 1 goal_position 1.57 --si\n"
	"  aalr-dxl --baud 1000000 monitor /tmp/dxl 1 --hz 5 --count 10\n",
	.notes =
	"PORT is a serial port (aalr-dxl list) or a pty of aalr-dxl-sim. ID is 0..252. Put --\n"
	"before a negative VALUE. Torque on writes Goal Position := Present Position first (no\n"
	"jump), so a goal written before torque on is overwritten: turn torque on, then set the\n"
	"goal. Exit 1 also when a servo would refuse (torque during a shutdown, a goal outside\n"
	"the position limits), with what to do.\n",
};

struct command {
	const char *name;
	int min_args, max_args;   /* operands after the command's name */
	const char *want;         /* its operands, for a usage error */
	struct aalr_cli_doc doc;
};

static const struct command commands[] = {
	{"list", 0, 0, "no operands", {
		.summary = "list: the serial ports there are, with their USB descriptions",
		.usage = "list",
		.example = "  aalr-dxl list\n",
		.notes = "One line a port: name, VID:PID, serial number, description; a U2D2 is\n"
			 "marked. A pty of aalr-dxl-sim is not listed but works as PORT.\n"}},
	{"scan", 1, 1, "PORT", {
		.summary = "scan: ping every ID (0..252) on PORT and print the ones that answer",
		.usage = "scan PORT [--all] [OPTIONS]",
		.options = "  --all               try every rate, factory's first (default: --baud only)\n"
			   BUS_OPTIONS,
		.example = "  aalr-dxl scan /dev/ttyUSB0 --all\n"
			   "  aalr-dxl --baud 1000000 scan /tmp/dxl --margin-ms 20\n",
		.notes = "Each ID gets two pings before it is called absent, each with --margin-ms:\n"
			 "a rate costs about 253 x 2 x margin when nobody answers (2.5 s at 5 ms).\n"
			 "(The driver's own default margin is 2 ms, for a servo loop; a scan allows\n"
			 "more, as one lost reply would hide a servo.)\n"
			 "Output: one line a servo, \"baud B  ID N  model M  firmware F\". Exit 1 when\n"
			 "no servo answered.\n"}},
	{"ping", 2, 2, "PORT ID", {
		.summary = "ping: one servo's model number and firmware version",
		.usage = "ping PORT ID [OPTIONS]",
		.options = BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 ping /tmp/dxl 1\n",
		.notes = "Exit 1 when the servo does not answer, with what to check.\n"}},
	{"read", 3, 4, "PORT ID ITEM|ADDR [LEN]", {
		.summary = "read: a control-table item by its e-Manual name, or LEN bytes at ADDR",
		.usage = "read PORT ID ITEM|ADDR [LEN] [OPTIONS]",
		.options = "  LEN                 bytes to read (1..256; default the item's size, or 1)\n"
			   BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 read /tmp/dxl 1 present_position\n"
			   "  aalr-dxl --baud 1000000 read /tmp/dxl 1 116 4\n",
		.notes = "An item prints raw and in its SI unit (\"present_position (132) = 1024\n"
			 "= 1.5708 rad = 90.000 deg\"); an ADDR with LEN prints the bytes in hex.\n"}},
	{"write", 4, 4, "PORT ID ITEM VALUE", {
		.summary = "write: a control-table item, raw or in its SI unit",
		.usage = "write PORT ID ITEM VALUE [--si] [OPTIONS]",
		.options = "  --si                VALUE is in the item's SI unit (rad, rad/s, A, ...);\n"
			   "                      default raw, in the item's range\n" BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 write /tmp/dxl 1 torque_enable 1\n"
			   "  aalr-dxl --baud 1000000 write /tmp/dxl 1 goal_position 1.57 --si\n",
		.notes = "Torque on sets Goal Position := Present Position first (no jump): write\n"
			 "the goal after it. EEPROM items need torque off. Put -- before a\n"
			 "negative VALUE.\n"}},
	{"monitor", 2, 2, "PORT ID", {
		.summary = "monitor: a servo's position, velocity, current and temperature, a line "
			   "a sample",
		.usage = "monitor PORT ID [--hz N] [--count N] [OPTIONS]",
		.options = "  --hz N              samples a second (Hz; 0.01..1000; default 10)\n"
			   "  --count N           samples, then exit (1..1000000000; default: until\n"
			   "                      Ctrl-C)\n" BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 monitor /tmp/dxl 1 --hz 5 --count 10\n",
		.notes = "Columns: tick_ms (the servo's Realtime Tick), pos_deg, vel_rpm, cur_A,\n"
			 "temp (degC), moving (0/1), hw_error (Hardware Error Status, 0xff when\n"
			 "unread). Each line is flushed as it is sampled.\n"}},
	{"reboot", 2, 2, "PORT ID", {
		.summary = "reboot: restart a servo, clearing a latched hardware error (torque off)",
		.usage = "reboot PORT ID [OPTIONS]",
		.options = BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 reboot /tmp/dxl 1\n",
		.notes = "Pings first: an absent ID is said in one reply's time.\n"}},
	{"setup", 2, 2, "PORT ID", {
		.summary = "setup: torque off, then write only the EEPROM settings given",
		.usage = "setup PORT ID [--rdt US] [--min-pos P] [--max-pos P] [--new-baud N] "
			 "[--dry-run] [OPTIONS]",
		.options = "  --rdt US            Return Delay Time (us; even, 0..508; factory 500)\n"
			   "  --min-pos P         Min Position Limit (pulses; 0..4095; factory 0)\n"
			   "  --max-pos P         Max Position Limit (pulses; 0..4095; factory 4095)\n"
			   "  --new-baud N        the servo's Baud Rate, written last (baud; one of\n"
			   "                      --baud's rates; factory 57600)\n"
			   "  --dry-run           print what would be set, write nothing\n"
			   BUS_OPTIONS,
		.example = "  aalr-dxl --baud 1000000 setup /tmp/dxl 1 --rdt 0 --max-pos 3000 --dry-run\n",
		.notes = "A setting not given keeps the servo's value; at least one is needed.\n"}},
};

/* A person can act on these. */
static int explain_op(int ret, uint8_t id, const struct dxl_bus *b, const struct opts *o,
		      bool writing)
{
	const struct dxl_servo_state *s = dxl_bus_servo(b, id);

	switch (ret) {
	case 0:
		return 0;
	case -ETIMEDOUT:
		aalr_cli_fail("no reply from ID %u at %u baud: check the servo's 12 V supply, the "
			"wiring, its ID and baud (aalr-dxl scan PORT --all)", id, o->baud);
		break;
	case -EIO:
		aalr_cli_fail("ID %u: corrupted reply (CRC): check wiring, termination "
			"and that only one device uses the ID", id);
		break;
	case -EREMOTEIO:
		aalr_cli_fail("ID %u refused: %s%s", id,
			dxl_err_name(DXL_ERR_NUMBER(s ? s->last_error : 0)),
			DXL_ERR_NUMBER(s ? s->last_error : 0) != DXL_ERR_ACCESS ? ""
			: writing ? " (EEPROM items need torque off; read-only items cannot be written)"
				  : " (no control-table item there)");
		break;
	default:
		aalr_cli_fail("ID %u: %s", id, strerror(-ret));
	}
	return 1;
}

static int explain(int ret, uint8_t id, const struct dxl_bus *b, const struct opts *o)
{
	return explain_op(ret, id, b, o, true);
}

static void warn_alert(const struct dxl_bus *b, uint8_t id)
{
	const struct dxl_servo_state *s = dxl_bus_servo(b, id);

	char what[96];

	if (s && s->alert)
		aalr_cli_warn("ID %u has a hardware error latched (Alert%s%s): "
			"aalr-dxl reboot PORT %u clears it once the cause is gone", id,
			s->hw_error ? ": " : "",
			s->hw_error ? dxl_hw_error_describe(s->hw_error, what, sizeof(what)) : "", id);
}

/* The FTDI latency timer of the port opened last (-1: none, a pty). */
static int latency_ms = -1;

static struct dxl_bus *open_bus(const char *port, uint32_t baud, const struct opts *o)
{
	struct dxl_link_config cfg = {.path = port, .baud = baud,
				      .set_latency_timer = o->set_latency};
	struct dxl_link_info info;
	struct dxl_bus *b;
	char err[256];

	if (dxl_bus_open(&b, &cfg, &info, err, sizeof(err)) < 0) {
		aalr_cli_fail("%s", err);
		return NULL;
	}
	if (info.warning[0])
		aalr_cli_warn("%s", info.warning);
	latency_ms = info.latency_timer_ms;
	/* A person is waiting, not a loop: allow the USB latency and some. A
	 * pty's other end is a process (aalr-dxl-sim) that a busy machine may
	 * not run for a while: 50 ms lost replies under load. */
	dxl_bus_set_timing(b, 500, o->margin_ms ? (uint32_t)o->margin_ms * 1000
				   : latency_ms > 0 ? (uint32_t)(latency_ms + 20) * 1000 : 500000);
	return b;
}

static int cmd_list(void)
{
	struct dxl_port_desc p[32];
	int n = dxl_link_list(p, 32);

	if (n < 0) {
		aalr_cli_fail("cannot list ports: %s", strerror(-n));
		return 1;
	}
	for (int i = 0; i < n; i++)
		printf("%-24s %04x:%04x %-16s %s%s\n", p[i].name, p[i].vid, p[i].pid,
		       p[i].serial[0] ? p[i].serial : "-", p[i].description,
		       p[i].vid == DXL_U2D2_VID && p[i].pid == DXL_U2D2_PID ? "  (U2D2)" : "");
	if (n == 0)
		printf("no serial ports (a pty from aalr-dxl-sim works as PORT too)\n");
	return 0;
}

static int cmd_scan(const char *port, const struct opts *o)
{
	static const uint32_t rates[] = {57600, 1000000, 115200, 2000000, 3000000,
					 4000000, 4500000, 9600};
	size_t nr = o->baud_all ? sizeof(rates) / sizeof(rates[0]) : 1;
	int found = 0;

	for (size_t r = 0; r < nr && !stop; r++) {
		uint32_t baud = o->baud_all ? rates[r] : o->baud;
		struct dxl_bus *b = open_bus(port, baud, o);

		if (!b)
			return 1;
		/* 253 pings per rate: just the USB latency and a little. */
		dxl_bus_set_timing(b, 500, o->margin_ms ? (uint32_t)o->margin_ms * 1000
					   : latency_ms > 0 ? (uint32_t)(latency_ms + 2) * 1000 : 5000);
		for (int id = 0; id <= (int)DXL_MAX_ID && !stop; id++) {
			uint16_t model;
			uint8_t fw;

			if (id % 8 == 0)
				aalr_cli_progress("scan at %u baud: ID %d of 252", baud, id);

			/* Twice before calling an ID absent: one lost reply is not a
			 * missing servo. */
			if (dxl_bus_ping(b, (uint8_t)id, &model, &fw) == 0 ||
			    dxl_bus_ping(b, (uint8_t)id, &model, &fw) == 0) {
				aalr_cli_progress_end();
				printf("baud %7u  ID %3d  model %u%s  firmware %u\n", baud, id, model,
				       model == DXL_XW540_T140_MODEL ? " (XW540-T140)" : "", fw);
				found++;
			}
		}
		dxl_bus_close(b);
	}
	aalr_cli_progress_end();
	if (!found)
		aalr_cli_fail("no servo answered on %s (%s)", port,
			o->baud_all ? "every rate" : "try --all");
	return found ? 0 : 1;
}

/* "goal_position" or "116". */
static int parse_target(const char *s, const struct dxl_item **it, uint16_t *addr)
{
	uint64_t v;
	char err[160];

	*it = dxl_table_find(s);
	if (*it) {
		*addr = (*it)->addr;
		return 0;
	}
	/* Whole string: "" is no address 0. */
	if (aalr_cli_parse_u64("ADDR", s, 0, DXL_TABLE_END - 1, &v, err, sizeof(err)) != 0)
		return -1;
	*addr = (uint16_t)v;
	*it = dxl_table_at(*addr);
	return 0;
}

static void print_value(const struct dxl_item *it, int32_t raw)
{
	printf("%s (%u) = %d", it->key, it->addr, raw);
	if (it->si_per_lsb != 0)
		printf("  = %.6g %s", dxl_item_to_si(it, raw), it->si_unit);
	if (!strcmp(it->si_unit, "rad"))
		printf("  = %.3f deg", dxl_item_to_si(it, raw) * 180.0 / M_PI);
	printf("\n");
}

static int cmd_read(struct dxl_bus *b, uint8_t id, const char *what, const char *lenarg,
		    const struct opts *o)
{
	const struct dxl_item *it;
	uint16_t addr, len;
	uint8_t data[256];
	int ret;

	if (parse_target(what, &it, &addr) != 0) {
		return aalr_cli_usage("'%s' is no item or address (items: see the e-Manual names, "
				      "e.g. present_position)", what);
	}
	if (lenarg) {
		uint64_t v;

		if (num_u64("LEN", lenarg, 1, sizeof(data), &v) != 0)
			return aalr_cli_usage("%s", why);
		len = (uint16_t)v;
	} else {
		len = it ? it->size : 1;
	}
	if (!b)
		return 0; /* arguments checked, before the port opens */
	ret = dxl_bus_read(b, id, addr, len, data);
	if (ret < 0)
		return explain_op(ret, id, b, o, false);
	if (it && !lenarg) {
		print_value(it, dxl_item_decode(it, data));
	} else {
		printf("%u:", addr);
		for (uint16_t i = 0; i < len; i++)
			printf(" %02x", data[i]);
		printf("\n");
	}
	warn_alert(b, id);
	return 0;
}

/* The servo refuses torque during a shutdown (only a reboot clears one):
 * say so before trying. 0, or the exit status. */
static int check_not_shut_down(struct dxl_bus *b, uint8_t id, const struct opts *o)
{
	uint8_t hw, mask;
	char what[96];
	int ret = dxl_bus_read(b, id, DXL_ADDR_HARDWARE_ERROR_STATUS,
			       DXL_SIZE_HARDWARE_ERROR_STATUS, &hw);

	if (ret == 0)
		ret = dxl_bus_read(b, id, DXL_ADDR_SHUTDOWN, DXL_SIZE_SHUTDOWN, &mask);
	if (ret < 0)
		return explain_op(ret, id, b, o, false);
	if (!(hw & mask))
		return 0;
	aalr_cli_fail("ID %u is shut down (%s): torque stays off until a reboot "
		"(aalr-dxl reboot PORT %u) once the cause is gone", id,
		dxl_hw_error_describe(hw, what, sizeof(what)), id);
	return 1;
}

/* In position mode the servo refuses a goal outside its position limits
 * (Data Limit Error): check them here first, and name them. */
static int check_position_limits(struct dxl_bus *b, uint8_t id, int32_t goal,
				 const struct opts *o)
{
	uint8_t mode, lo[4], hi[4];
	int ret = dxl_bus_read(b, id, DXL_ADDR_OPERATING_MODE, DXL_SIZE_OPERATING_MODE, &mode);

	if (ret == 0 && mode == 3)
		ret = dxl_bus_read(b, id, DXL_ADDR_MIN_POSITION_LIMIT, 4, lo);
	if (ret == 0 && mode == 3)
		ret = dxl_bus_read(b, id, DXL_ADDR_MAX_POSITION_LIMIT, 4, hi);
	if (ret < 0)
		return explain_op(ret, id, b, o, false);
	if (mode != 3 || (goal >= (int32_t)dxl_get_u32(lo) && goal <= (int32_t)dxl_get_u32(hi)))
		return 0;
	aalr_cli_fail("goal_position %d is outside ID %u's position limits [%d, %d] "
		"(aalr-dxl setup --min-pos/--max-pos)", goal, id, (int32_t)dxl_get_u32(lo),
		(int32_t)dxl_get_u32(hi));
	return 1;
}

static int cmd_write(struct dxl_bus *b, uint8_t id, const char *what, const char *value,
		     const struct opts *o)
{
	const struct dxl_item *it = dxl_table_find(what);
	uint8_t data[4];
	int64_t lo, hi;
	int32_t raw;
	int ret;

	if (!it) {
		return aalr_cli_usage("'%s' is not a control-table item (see aalr-dxl write --help)",
				      what);
		return 2;
	}
	/* The raw range: the item's own, else its type's. */
	lo = it->has_range ? it->min : it->size == 1 ? 0 : it->size == 2 ? INT16_MIN : INT32_MIN;
	hi = it->has_range ? it->max : it->size == 1 ? 255 : it->size == 2 ? UINT16_MAX : INT32_MAX;
	if (o->si) {
		double v, si_lo = dxl_item_to_si(it, (int32_t)lo), si_hi = dxl_item_to_si(it, (int32_t)hi);

		if (it->si_per_lsb == 0)
			return aalr_cli_usage("--si: %s has no unit: give it raw", it->key);
		if (num_double(it->key, value, fmin(si_lo, si_hi), fmax(si_lo, si_hi), &v) != 0 ||
		    dxl_item_from_si(it, v, &raw) != 0)
			return aalr_cli_usage("%s %s: want a number in [%.6g, %.6g] %s (--si)", it->key,
					      value, fmin(si_lo, si_hi), fmax(si_lo, si_hi), it->si_unit);
	} else {
		int64_t v;

		if (num_i64(it->key, value, lo, hi, &v) != 0)
			return aalr_cli_usage("%s", why);
		raw = (int32_t)v;
	}
	if (it->access != DXL_ACCESS_RW) {
		return aalr_cli_usage("%s is read-only", it->key);
	}
	if (!b)
		return 0; /* arguments checked, before the port opens */
	ret = it->addr == DXL_ADDR_TORQUE_ENABLE && raw ? check_not_shut_down(b, id, o)
		: it->addr == DXL_ADDR_GOAL_POSITION   ? check_position_limits(b, id, raw, o)
							: 0;
	if (ret != 0)
		return ret;
	dxl_item_encode(it, raw, data);
	/* Torque on goes through the driver's no-jump path (goal := present). */
	ret = it->addr == DXL_ADDR_TORQUE_ENABLE ? dxl_bus_torque(b, id, raw != 0)
			     : dxl_bus_write(b, id, it->addr, data, it->size);
	if (ret < 0)
		return explain(ret, id, b, o);
	print_value(it, raw);
	return 0;
}

/* Realtime Tick .. Present Temperature in one read; item X is at d + AT(X). */
#define MONITOR_FROM DXL_ADDR_REALTIME_TICK
#define MONITOR_LEN (DXL_ADDR_PRESENT_TEMPERATURE + DXL_SIZE_PRESENT_TEMPERATURE - MONITOR_FROM)
#define AT(item) (DXL_ADDR_##item - MONITOR_FROM)

static int cmd_monitor(struct dxl_bus *b, uint8_t id, const struct opts *o)
{
	uint8_t d[MONITOR_LEN];
	uint64_t n = 0;

	printf("%8s %9s %9s %8s %6s %6s %s\n", "tick_ms", "pos_deg", "vel_rpm", "cur_A", "temp",
	       "moving", "hw_error");
	while (!stop && (o->count == 0 || n++ < o->count)) {
		int ret = dxl_bus_read(b, id, MONITOR_FROM, MONITOR_LEN, d);
		uint8_t hw;

		if (ret < 0)
			return explain(ret, id, b, o);
		if (dxl_bus_read(b, id, DXL_ADDR_HARDWARE_ERROR_STATUS,
				 DXL_SIZE_HARDWARE_ERROR_STATUS, &hw) < 0)
			hw = 0xFF;
		printf("%8u %9.2f %9.2f %8.3f %6u %6u 0x%02x\n", dxl_get_u16(d + AT(REALTIME_TICK)),
		       (int32_t)dxl_get_u32(d + AT(PRESENT_POSITION)) * 360.0 / 4096.0,
		       (int32_t)dxl_get_u32(d + AT(PRESENT_VELOCITY)) * 0.229,
		       (int16_t)dxl_get_u16(d + AT(PRESENT_CURRENT)) * 0.00269,
		       d[AT(PRESENT_TEMPERATURE)], d[AT(MOVING)], hw);
		fflush(stdout);
		usleep((useconds_t)(1e6 / o->hz));
	}
	return 0;
}

/* One limit given: it must agree with the other one the servo has. */
static int check_limits_pair(struct dxl_bus *b, uint8_t id, const struct opts *o)
{
	uint8_t v[4];
	int32_t other;
	int ret;

	if (o->min_set == o->max_set)
		return 0; /* both checked against each other, or neither given */
	ret = dxl_bus_read(b, id, o->min_set ? DXL_ADDR_MAX_POSITION_LIMIT
					     : DXL_ADDR_MIN_POSITION_LIMIT, 4, v);
	if (ret < 0)
		return explain_op(ret, id, b, o, false);
	other = (int32_t)dxl_get_u32(v);
	if (o->min_set && o->min_pos > other) {
		aalr_cli_fail("--min-pos %lld is above ID %u's max_position_limit %d",
			(long long)o->min_pos, id, other);
		return 1;
	}
	if (o->max_set && o->max_pos < other) {
		aalr_cli_fail("--max-pos %lld is below ID %u's min_position_limit %d",
			(long long)o->max_pos, id, other);
		return 1;
	}
	return 0;
}

static int cmd_setup(struct dxl_bus *b, uint8_t id, const struct opts *o)
{
	struct dxl_setting plan[5];
	size_t n = 0;
	uint8_t zero = 0;
	int ret;

	/* Only what was asked: a setting left out keeps the servo's value. */
	if (o->rdt_set)
		plan[n++] = (struct dxl_setting){DXL_ADDR_RETURN_DELAY_TIME,
						 DXL_SIZE_RETURN_DELAY_TIME, (int32_t)(o->rdt_us / 2)};
	if (o->min_set)
		plan[n++] = (struct dxl_setting){DXL_ADDR_MIN_POSITION_LIMIT,
						 DXL_SIZE_MIN_POSITION_LIMIT, (int32_t)o->min_pos};
	if (o->max_set)
		plan[n++] = (struct dxl_setting){DXL_ADDR_MAX_POSITION_LIMIT,
						 DXL_SIZE_MAX_POSITION_LIMIT, (int32_t)o->max_pos};
	ret = check_limits_pair(b, id, o);
	if (ret != 0)
		return ret;
	if (o->new_baud >= 0) /* last: it moves the bus */
		plan[n++] = (struct dxl_setting){DXL_ADDR_BAUD_RATE, DXL_SIZE_BAUD_RATE,
						 (int32_t)o->new_baud};
	printf("%s ID %u: torque off, then\n", o->dry_run ? "would set" : "setting", id);
	for (size_t i = 0; i < n; i++)
		print_value(dxl_table_at(plan[i].addr), plan[i].value);
	if (o->dry_run)
		return 0;
	ret = dxl_bus_write(b, id, DXL_ADDR_TORQUE_ENABLE, &zero, DXL_SIZE_TORQUE_ENABLE);
	for (size_t i = 0; ret == 0 && i < n; i++) {
		uint8_t v[4];

		dxl_put_u32(v, (uint32_t)plan[i].value);
		ret = dxl_bus_write(b, id, plan[i].addr, v, plan[i].size);
	}
	return explain(ret, id, b, o);
}

static int parse_id(const char *s, uint8_t *id)
{
	uint64_t v;

	if (num_u64("ID", s, 0, DXL_MAX_ID, &v) != 0)
		return -1;
	*id = (uint8_t)v;
	return 0;
}

static const struct command *find_command(const char *name)
{
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (!strcmp(name, commands[i].name))
			return &commands[i];
	return NULL;
}

/* The options, strictly; 0, or -1 with the reason in why[] (exit 2). */
static int parse_option(int ch, const char *arg, struct opts *o)
{
	uint64_t u;
	long code;

	switch (ch) {
	case 'b':
		if ((code = baud_arg("--baud", arg)) < 0)
			return -1;
		o->baud = dxl_baud_rate((uint8_t)code);
		return 0;
	case 'A': o->baud_all = true; return 0;
	case 'L': o->set_latency = true; return 0;
	case 's': o->si = true; return 0;
	case 'z': return num_double("--hz", arg, 0.01, 1000, &o->hz);
	case 'n': return num_u64("--count", arg, 1, 1000000000, &o->count);
	case 'r':
		if (num_u64("--rdt", arg, 0, 508, &u) != 0)
			return -1;
		if (u % 2) {
			snprintf(why, sizeof(why), "--rdt %s: the servo counts in 2 us: want an even "
				"number in [0, 508]", arg);
			return -1;
		}
		o->rdt_us = u;
		o->rdt_set = true;
		return 0;
	case 'm':
		o->min_set = true;
		return num_i64("--min-pos", arg, 0, 4095, &o->min_pos);
	case 'M':
		o->max_set = true;
		return num_i64("--max-pos", arg, 0, 4095, &o->max_pos);
	case 'B':
		o->new_baud = baud_arg("--new-baud", arg);
		return o->new_baud < 0 ? -1 : 0;
	case 'd': o->dry_run = true; return 0;
	case 'g': return num_u64("--margin-ms", arg, 1, 1000, &o->margin_ms);
	default: return -1;
	}
}

/* Everything a command needs checked before the port opens: usage errors
 * touch nothing. 0 or 2 (said why). */
static int check_args(const struct command *c, int argc, char **argv, const struct opts *o)
{
	uint8_t id = 0;

	if (argc < c->min_args)
		return aalr_cli_usage("%s: want %s (see %s %s --help)", c->name, c->want,
				      aalr_cli_name(), c->name);
	if (argc > c->max_args)
		return aalr_cli_bad_operand(argv[c->max_args]);
	if (o->margin_ms && !strcmp(c->name, "list"))
		return aalr_cli_usage("--margin-ms: list opens no bus");
	if (c->min_args >= 2 && parse_id(argv[1], &id) != 0)
		return aalr_cli_usage("%s", why);
	if (!strcmp(c->name, "setup")) {
		if (!o->rdt_set && !o->min_set && !o->max_set && o->new_baud < 0)
			return aalr_cli_usage("setup: nothing to set (--rdt, --min-pos, --max-pos or "
					      "--new-baud)");
		if (o->min_set && o->max_set && o->min_pos > o->max_pos)
			return aalr_cli_usage("--min-pos %lld is above --max-pos %lld",
					      (long long)o->min_pos, (long long)o->max_pos);
	}
	if (!strcmp(c->name, "read"))
		return cmd_read(NULL, id, argv[2], argc >= 4 ? argv[3] : NULL, o);
	if (!strcmp(c->name, "write"))
		return cmd_write(NULL, id, argv[2], argv[3], o);
	return 0;
}

/* Reboot, but find out first whether anyone answers: waiting out the
 * reboot's own retries for an absent ID took seconds. */
static int cmd_reboot(struct dxl_bus *b, uint8_t id, const struct opts *o)
{
	int ret = dxl_bus_ping(b, id, NULL, NULL);

	if (ret == 0)
		ret = dxl_bus_recover(b, id, NULL, 0);
	ret = explain(ret, id, b, o);
	if (ret == 0)
		printf("ID %u rebooted; torque is off\n", id);
	return ret;
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"baud", required_argument, NULL, 'b'}, {"all", no_argument, NULL, 'A'},
		{"set-latency", no_argument, NULL, 'L'}, {"si", no_argument, NULL, 's'},
		{"hz", required_argument, NULL, 'z'}, {"count", required_argument, NULL, 'n'},
		{"rdt", required_argument, NULL, 'r'}, {"min-pos", required_argument, NULL, 'm'},
		{"max-pos", required_argument, NULL, 'M'},
		{"new-baud", required_argument, NULL, 'B'},
		{"margin-ms", required_argument, NULL, 'g'},
		{"dry-run", no_argument, NULL, 'd'}, {"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	struct opts o = {.baud = 57600, .hz = 10, .new_baud = -1};
	const struct command *c;
	const char *bad_option = NULL;
	char bad_number[sizeof(why)] = "";
	struct dxl_bus *b;
	bool help = false;
	uint8_t id = 0;
	int ch, ret;

	aalr_cli_begin(argv[0]);
	opterr = 0;
	/* Options may come anywhere (GNU permutation); put "--" before a
	 * negative VALUE. --help wins over a bad option given with it, and
	 * after a command it is that command's help. */
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		if (ch == 'h') {
			help = true;
		} else if (ch == 'V') {
			return aalr_cli_version();
		} else if (ch == '?') {
			if (!bad_option && !bad_number[0])
				bad_option = argv[optind - 1];
		} else if (parse_option(ch, optarg, &o) != 0 && !bad_option && !bad_number[0]) {
			snprintf(bad_number, sizeof(bad_number), "%s", why);
		}
	}
	c = optind < argc ? find_command(argv[optind]) : NULL;
	if (help)
		return aalr_cli_help(c ? &c->doc : &doc);
	if (bad_option)
		return aalr_cli_bad_option(bad_option);
	if (bad_number[0])
		return aalr_cli_usage("%s", bad_number);
	if (optind >= argc)
		return aalr_cli_usage("want a COMMAND: list, scan, ping, read, write, monitor, reboot "
				      "or setup (see %s --help)", aalr_cli_name());
	if (!c)
		return aalr_cli_usage("unknown command %s (see %s --help)",
				      argv[optind][0] ? argv[optind] : "''", aalr_cli_name());
	argv += optind + 1;
	argc -= optind + 1;
	ret = check_args(c, argc, argv, &o);
	if (ret != 0)
		return ret;
	signal(SIGINT, on_signal);
	if (!strcmp(c->name, "list"))
		return cmd_list();
	if (!strcmp(c->name, "scan"))
		return cmd_scan(argv[0], &o);
	parse_id(argv[1], &id); /* checked above */
	b = open_bus(argv[0], o.baud, &o);
	if (!b)
		return 1;
	if (!strcmp(c->name, "ping")) {
		uint16_t model;
		uint8_t fw;

		ret = dxl_bus_ping(b, id, &model, &fw);
		if (ret == 0)
			printf("ID %u: model %u%s, firmware %u\n", id, model,
			       model == DXL_XW540_T140_MODEL ? " (XW540-T140)" : "", fw);
		ret = explain(ret, id, b, &o);
		warn_alert(b, id);
	} else if (!strcmp(c->name, "read")) {
		ret = cmd_read(b, id, argv[2], argc >= 4 ? argv[3] : NULL, &o);
	} else if (!strcmp(c->name, "write")) {
		ret = cmd_write(b, id, argv[2], argv[3], &o);
	} else if (!strcmp(c->name, "monitor")) {
		ret = cmd_monitor(b, id, &o);
	} else if (!strcmp(c->name, "reboot")) {
		ret = cmd_reboot(b, id, &o);
	} else {
		ret = cmd_setup(b, id, &o);
	}
	dxl_bus_close(b);
	return ret;
}

/* SPDX-License-Identifier: MIT */
/* The fault and medium commands of aalr-sim's FIFO, parsed strictly; see sim.h. */
#include <errno.h>
#include <string.h>

#include "dxl_proto.h"
#include "sim.h"

#define LINE_MAX_CHARS 64
#define MAX_WORDS 3

struct cmd_word {
	const char *name;
	enum sim_cmd_kind kind;
	uint32_t lo, hi; /* the target's range */
};

static const struct cmd_word commands[] = {
	{"servo-silent", SIM_CMD_SERVO_SILENT, 0, DXL_MAX_ID},
	{"hw-error", SIM_CMD_HW_ERROR, 0, DXL_MAX_ID},
	{"sensor-frozen", SIM_CMD_SENSOR_FROZEN, 1, SIM_MAX_ZONES},
	{"sensor-detached", SIM_CMD_SENSOR_DETACHED, 1, SIM_MAX_ZONES},
	{"sensor-crc", SIM_CMD_SENSOR_CRC, 1, SIM_MAX_ZONES},
	{"heater-disconnected", SIM_CMD_HEATER_DISCONNECTED, 1, SIM_MAX_ZONES},
	{"clamp", SIM_CMD_CLAMP, 0, 0}, /* no target: every arm */
	{"medium", SIM_CMD_MEDIUM, 0, 0},
};

static const char *const medium_names[] = {
	[SIM_MEDIUM_AIR] = "air", [SIM_MEDIUM_WATER] = "water", [SIM_MEDIUM_ROWING] = "rowing",
};

/* A whole decimal, or 0x hex, number in [lo, hi]: at most 4 digits. */
static bool number(const char *s, uint32_t lo, uint32_t hi, uint32_t *out)
{
	uint32_t v = 0, base = 10;
	size_t n = 0;

	if (s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
		base = 16;
		s += 2;
	}
	for (; s[n]; n++) {
		char c = s[n];
		uint32_t d = c >= '0' && c <= '9' ? (uint32_t)(c - '0')
			     : base == 16 && c >= 'a' && c <= 'f' ? (uint32_t)(c - 'a' + 10)
			     : base == 16 && c >= 'A' && c <= 'F' ? (uint32_t)(c - 'A' + 10) : 99;

		if (d >= base || n >= 4)
			return false;
		v = v * base + d;
	}
	if (n == 0 || !(v >= lo && v <= hi))
		return false;
	*out = v;
	return true;
}

/* A whole decimal degC with an optional '-', in the ambient's range: at
 * most 3 digits, no '+', no leading zero ("05" is refused, "0" is not). */
static bool ambient(const char *s, int32_t *out)
{
	int32_t v = 0, sign = 1;
	size_t n = 0;

	if (*s == '-') {
		sign = -1;
		s++;
	}
	for (; s[n]; n++) {
		if (!(s[n] >= '0' && s[n] <= '9') || n >= 3 || (n == 1 && s[0] == '0'))
			return false;
		v = v * 10 + (s[n] - '0');
	}
	v *= sign;
	if (n == 0 || (sign < 0 && v == 0) || !(v >= SIM_AMBIENT_MIN_C && v <= SIM_AMBIENT_MAX_C))
		return false;
	*out = v;
	return true;
}

static int parse_medium(char **w, int n, struct sim_cmd *out, const char **why)
{
	struct sim_cmd c = {.kind = SIM_CMD_MEDIUM};
	size_t m = 0;

	while (m < sizeof(medium_names) / sizeof(medium_names[0]) &&
	       !(n >= 2 && strcmp(w[1], medium_names[m]) == 0))
		m++;
	if (n != 3 || m == sizeof(medium_names) / sizeof(medium_names[0])) {
		*why = "want: medium air|water|rowing AMBIENT_C";
		return -EINVAL;
	}
	if (!ambient(w[2], &c.ambient_c)) {
		*why = "ambient: want a whole number of degC in -20..50";
		return -EINVAL;
	}
	c.medium = (enum sim_medium)m;
	*out = c;
	return 0;
}

/* Split @buf at single blanks or tabs into at most MAX_WORDS words; the
 * count, or -1 for an empty word (two blanks, a leading or trailing one)
 * or too many. */
static int split(char *buf, char **w)
{
	int n = 0;

	for (char *p = buf;;) {
		char *e = p + strcspn(p, " \t");

		if (e == p || n == MAX_WORDS)
			return -1;
		w[n++] = p;
		if (!*e)
			return n;
		*e = '\0';
		p = e + 1;
	}
}

static const struct cmd_word *lookup(const char *name)
{
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (strcmp(commands[i].name, name) == 0)
			return &commands[i];
	return NULL;
}

int sim_cmd_parse(const char *line, struct sim_cmd *out, const char **why)
{
	char buf[LINE_MAX_CHARS + 2], *w[MAX_WORDS];
	size_t len = strlen(line);
	const struct cmd_word *cw;
	struct sim_cmd c = {0};
	uint32_t v;
	int n;

	if (len && line[len - 1] == '\n')
		len--;
	if (len == 0 || len > LINE_MAX_CHARS || memchr(line, '\n', len) || memchr(line, '\r', len)) {
		*why = "want one command of at most 64 characters";
		return -EINVAL;
	}
	memcpy(buf, line, len);
	buf[len] = '\0';
	n = split(buf, w);
	if (n < 1) {
		*why = "want words separated by single blanks";
		return -EINVAL;
	}
	cw = lookup(w[0]);
	if (!cw) {
		*why = "unknown command (servo-silent, hw-error, sensor-frozen, sensor-detached, "
		       "sensor-crc, heater-disconnected, clamp, medium)";
		return -EINVAL;
	}
	if (cw->kind == SIM_CMD_MEDIUM)
		return parse_medium(w, n, out, why);
	if (cw->kind == SIM_CMD_CLAMP) {
		if (n != 2 || !(strcmp(w[1], "on") == 0 || strcmp(w[1], "off") == 0)) {
			*why = "want: clamp on|off";
			return -EINVAL;
		}
		c.kind = SIM_CMD_CLAMP;
		c.on = w[1][1] == 'n';
		*out = c;
		return 0;
	}
	if (n != 3) {
		*why = cw->kind == SIM_CMD_HW_ERROR ? "want: hw-error ID BITS"
						    : "want: COMMAND TARGET on|off";
		return -EINVAL;
	}
	if (!number(w[1], cw->lo, cw->hi, &c.target)) {
		*why = cw->lo ? "zone: want 1..4" : "servo ID: want 0..252";
		return -EINVAL;
	}
	c.kind = cw->kind;
	if (cw->kind == SIM_CMD_HW_ERROR) {
		if (!number(w[2], 1, 0xFF, &v)) {
			*why = "bits: want 1..0xff";
			return -EINVAL;
		}
		c.bits = (uint8_t)v;
		c.on = true;
	} else if (strcmp(w[2], "on") == 0 || strcmp(w[2], "off") == 0) {
		c.on = w[2][1] == 'n';
	} else {
		*why = "want on or off";
		return -EINVAL;
	}
	*out = c;
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* For common/conf's own files only: the key table and the parse state. */
#ifndef CONF_INTERNAL_H
#define CONF_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "aalr_conf.h"

enum conf_sec {
	CONF_SEC_RT, CONF_SEC_LEASE, CONF_SEC_BUS, CONF_SEC_ARM, CONF_SEC_ENVELOPE,
	CONF_SEC_ZONE, CONF_SEC_SHM, CONF_SEC_SIM, CONF_SEC_SUPERVISOR, CONF_SEC_COUNT,
};

enum conf_type { CONF_BOOL, CONF_I32, CONF_U32, CONF_DOUBLE, CONF_ENUM, CONF_STR, CONF_USB };

/* When a key applies: a key given where it does not apply is refused, and
 * print leaves it out. */
enum conf_when {
	CONF_ALWAYS, CONF_GPIO, CONF_FILE, CONF_NTC, CONF_USB_SET, CONF_SEALED,
};

enum conf_flag {
	CONF_REQUIRED = 1u << 0,  /* required where it applies */
	CONF_ABSPATH = 1u << 1,
	CONF_SHMNAME = 1u << 2,
	CONF_GROUP = 1u << 3,
	CONF_UNIT = 1u << 4,      /* 1 or -1 */
	CONF_BAUD = 1u << 5,
};

struct conf_key {
	enum conf_sec sec;
	const char *name;
	enum conf_type type;
	size_t off;               /* in the section's struct */
	size_t size;              /* of the field (a string's buffer) */
	double lo, hi;            /* CONF_DOUBLE, and the integers' range */
	uint32_t step;            /* integers: a multiple of this (0: any) */
	const char *const *words; /* CONF_ENUM, NULL-terminated; index = value */
	enum conf_when when;
	unsigned flags;
};

extern const struct conf_key conf__keys[];
extern const size_t conf__n_keys;

#define CONF_MAX_KEYS 128u

/* Instances: one per global section, AALR_CONF_MAX_ARMS arms, ... */
#define CONF_INSTANCES (CONF_SEC_COUNT - 2 + AALR_CONF_MAX_ARMS + AALR_CONF_MAX_ZONES)

struct conf_parse {
	const char *name;         /* the file's, for the reasons */
	const char *text;
	size_t len, pos;
	int line;                 /* of the line inih has now */
	int line_max;
	bool in_sec;
	enum conf_sec sec;
	unsigned idx;             /* arm or zone index, 0-based */
	unsigned sec_keys;        /* keys seen in the current section */
	int sec_line;             /* its header's line */
	char last_key[32];        /* the current section's last key */
	int sec_seen[CONF_INSTANCES];
	int key_seen[CONF_INSTANCES][CONF_MAX_KEYS];
	struct aalr_conf work;
	char *err;
	size_t errlen;
	int ret;                  /* the first error, 0 none */
};

const char *conf__sec_name(enum conf_sec sec);
bool conf__indexed(enum conf_sec sec);
unsigned conf__instance(enum conf_sec sec, unsigned idx);
void *conf__field(struct aalr_conf *c, const struct conf_key *k, unsigned idx);
const void *conf__cfield(const struct aalr_conf *c, const struct conf_key *k, unsigned idx);
const struct conf_key *conf__find(enum conf_sec sec, const char *name);
size_t conf__key_index(const struct conf_key *k);
bool conf__applies(const struct aalr_conf *c, const struct conf_key *k, unsigned idx);
const char *conf__when_text(enum conf_when w);

/* "arm.2.servo_id" (@k NULL: "arm.2") into @buf. */
const char *conf__key_name(char *buf, size_t len, enum conf_sec sec, unsigned idx,
			   const struct conf_key *k);

/* Record the first error: "NAME:LINE: " (line 0: "NAME: ") and the text;
 * returns -EINVAL. */
int conf__fail(struct conf_parse *p, int line, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* Parse @value for @k into the work struct; -EINVAL with the reason. */
int conf__set(struct conf_parse *p, const struct conf_key *k, const char *value);

/* Required keys, keys that do not apply, and every cross-check. */
int conf__check(struct conf_parse *p);

/* One key's line in the reference (conf_ref.c): its unit ("" none) and meaning. */
struct conf_doc {
	enum conf_sec sec;
	const char *name;
	const char *unit;
	const char *text;
};

extern const struct conf_doc conf__docs[];
extern const size_t conf__n_docs;

/* aalr_conf_print_reference() with the lines @docs (@n of them): -EINVAL
 * naming the first key without a line or line without a key, and nothing
 * written. */
int conf__reference(FILE *f, const struct conf_doc *docs, size_t n, char *err, size_t errlen);

#endif /* CONF_INTERNAL_H */

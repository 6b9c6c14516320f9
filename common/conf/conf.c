/* SPDX-License-Identifier: MIT */
/* Loading: inih reads key = value lines through our reader; see aalr_conf.h. */
#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <ini.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_err.h"
#include "conf_internal.h"

/*
 * inih's handler gets no line number (Debian builds it without
 * INI_HANDLER_LINENO), splits a line longer than its buffer silently into
 * two, reads an indented line as a continuation of the key before, ignores
 * text after a section's ']', truncates section names to 50 characters and
 * never reports an empty section. So every line passes through this reader
 * first: it counts lines (the handler's line is the one handed over last),
 * refuses those cases itself, and parses section headers into the state the
 * handler uses instead of inih's section name.
 */

static bool blank_line(const char *s, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (!isspace((unsigned char)s[i]))
			return s[i] == ';' || s[i] == '#';
	return true;
}

/* The key of a line "key = value" (or the section when there is none), for
 * the reasons of a line refused whole. */
static const char *line_subject(struct conf_parse *p, const char *s, size_t n, char *buf,
				size_t len)
{
	const char *eq = memchr(s, '=', n);
	size_t k = eq ? (size_t)(eq - s) : 0;
	char sec[32];

	while (k > 0 && isspace((unsigned char)s[k - 1]))
		k--;
	if (!p->in_sec && k > 0 && k < 32)
		snprintf(buf, len, "%.*s", (int)k, s);
	else if (!p->in_sec)
		snprintf(buf, len, "(no section)");
	else if (k > 0 && k < 32)
		snprintf(buf, len, "%s.%.*s", conf__key_name(sec, sizeof(sec), p->sec, p->idx, NULL),
			 (int)k, s);
	else
		conf__key_name(buf, len, p->sec, p->idx, NULL);
	return buf;
}

/* A section without a key is refused: a header left behind, or its keys lost
 * to a typo in it. */
static int close_section(struct conf_parse *p)
{
	char name[32];

	if (p->in_sec && p->sec_keys == 0)
		return conf__fail(p, p->sec_line, "%s: empty section",
				  conf__key_name(name, sizeof(name), p->sec, p->idx, NULL));
	return 0;
}

static int section_of(const char *name, enum conf_sec *sec, unsigned *idx)
{
	for (int s = 0; s < CONF_SEC_COUNT; s++) {
		const char *sn = conf__sec_name((enum conf_sec)s);
		size_t n = strlen(sn);

		if (!conf__indexed((enum conf_sec)s)) {
			if (strcmp(name, sn) == 0) {
				*sec = (enum conf_sec)s;
				*idx = 0;
				return 0;
			}
			continue;
		}
		if (strncmp(name, sn, n) != 0 || (name[n] != '.' && name[n] != '\0'))
			continue;
		*sec = (enum conf_sec)s;
		if (name[n] == '.' && name[n + 1] >= '1' && name[n + 1] <= '4' && !name[n + 2]) {
			*idx = (unsigned)(name[n + 1] - '1');
			return 0;
		}
		return -ERANGE;
	}
	return -ENOENT;
}

/* "[name]" with nothing after it but a comment. */
static int open_section(struct conf_parse *p, const char *s, size_t n)
{
	const char *close = memchr(s, ']', n);
	size_t after, len;
	char name[64];
	unsigned idx = 0, inst;
	enum conf_sec sec = CONF_SEC_RT;
	int ret;

	if (!close)
		return conf__fail(p, p->line, "%.*s: section header without ']'",
				  (int)(n > 48 ? 48 : n), s);
	len = (size_t)(close - s) - 1;
	snprintf(name, sizeof(name), "%.*s", (int)(len < 63 ? len : 63), s + 1);
	after = (size_t)(close - s) + 1;
	while (after < n && isspace((unsigned char)s[after]))
		after++;
	if (after < n && !(s[after] == ';' && isspace((unsigned char)s[after - 1])))
		return conf__fail(p, p->line, "%s: text after the section header", name);
	ret = section_of(name, &sec, &idx);
	if (ret == -ERANGE)
		return conf__fail(p, p->line, "%s: no such section (%s.1 .. %s.4)", name,
				  conf__sec_name(sec), conf__sec_name(sec));
	if (ret < 0)
		return conf__fail(p, p->line, "%s: unknown section", name);
	if (close_section(p))
		return p->ret;
	inst = conf__instance(sec, idx);
	if (p->sec_seen[inst])
		return conf__fail(p, p->line, "%s: duplicate section (first at line %d)", name,
				  p->sec_seen[inst]);
	p->sec_seen[inst] = p->line;
	p->in_sec = true;
	p->sec = sec;
	p->idx = idx;
	p->sec_keys = 0;
	p->sec_line = p->line;
	p->last_key[0] = '\0';
	if (sec == CONF_SEC_ARM)
		p->work.arms[idx].present = true;
	if (sec == CONF_SEC_ZONE)
		p->work.zones[idx].present = true;
	return 0;
}

static int check_line(struct conf_parse *p, const char *s, size_t n)
{
	char subject[96], name[32];

	if (n > (size_t)p->line_max)
		return conf__fail(p, p->line, "%s: line longer than %d characters",
				  line_subject(p, s, n, subject, sizeof(subject)), p->line_max);
	if (blank_line(s, n))
		return 0;
	if (isspace((unsigned char)s[0])) {
		if (p->in_sec && p->last_key[0])
			return conf__fail(p, p->line,
					  "%s.%s: indented line (read as a continuation of it): "
					  "continuations are not allowed",
					  conf__key_name(name, sizeof(name), p->sec, p->idx, NULL),
					  p->last_key);
		return conf__fail(p, p->line, "%s: indented line: not allowed",
				  p->in_sec ? conf__key_name(name, sizeof(name), p->sec, p->idx, NULL)
					    : "(no section)");
	}
	if (s[0] == '[')
		return open_section(p, s, n);
	return 0;
}

static char *reader(char *str, int num, void *stream)
{
	struct conf_parse *p = stream;
	const char *s, *eol;
	size_t n, len;

	if (p->ret)
		return NULL;
	if (p->pos >= p->len) {
		close_section(p);
		return NULL;
	}
	s = p->text + p->pos;
	eol = memchr(s, '\n', p->len - p->pos);
	n = eol ? (size_t)(eol - s) : p->len - p->pos;
	p->pos += n + (eol ? 1 : 0);
	p->line++;
	len = n;
	if (len > 0 && s[len - 1] == '\r')
		len--;
	if (p->line == 1 && len >= 3 && memcmp(s, "\xEF\xBB\xBF", 3) == 0) {
		s += 3;
		len -= 3;
	}
	if (num - 3 < p->line_max)
		p->line_max = num - 3;
	if (check_line(p, s, len))
		return NULL;
	memcpy(str, s, len);
	str[len] = '\n';
	str[len + 1] = '\0';
	return str;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
	struct conf_parse *p = user;
	const struct conf_key *k;
	char key[48];
	unsigned inst;
	int *seen;

	(void)section; /* inih's; ours is p->sec (see above) */
	if (p->ret)
		return 0;
	if (!p->in_sec)
		return !conf__fail(p, p->line, "%s: outside any section", name);
	if (!name[0])
		return !conf__fail(p, p->line, "%s: a value without a key",
				   conf__key_name(key, sizeof(key), p->sec, p->idx, NULL));
	k = conf__find(p->sec, name);
	if (!k) {
		char sec[32];

		return !conf__fail(p, p->line, "%s.%.40s: unknown key",
				   conf__key_name(sec, sizeof(sec), p->sec, p->idx, NULL), name);
	}
	inst = conf__instance(p->sec, p->idx);
	seen = &p->key_seen[inst][conf__key_index(k)];
	if (*seen)
		return !conf__fail(p, p->line, "%s: duplicate key (first at line %d)",
				   conf__key_name(key, sizeof(key), p->sec, p->idx, k), *seen);
	*seen = p->line;
	p->sec_keys++;
	snprintf(p->last_key, sizeof(p->last_key), "%s", k->name);
	return !conf__set(p, k, value);
}

/* inih's options are process-wide: set ours for the parse, then put back
 * whatever was there. */
struct ini_options {
	bool multiline, bom, inline_comments, no_value, stop_first;
	char *start_prefixes, *inline_prefixes;
};

static void ini_options_swap(struct ini_options *o)
{
	struct ini_options now = {
		ini_allow_multiline, ini_allow_bom, ini_allow_inline_comments, ini_allow_no_value,
		ini_stop_on_first_error, ini_start_comment_prefixes, ini_inline_comment_prefixes,
	};

	ini_allow_multiline = o->multiline;
	ini_allow_bom = o->bom;
	ini_allow_inline_comments = o->inline_comments;
	ini_allow_no_value = o->no_value;
	ini_stop_on_first_error = o->stop_first;
	ini_start_comment_prefixes = o->start_prefixes;
	ini_inline_comment_prefixes = o->inline_prefixes;
	*o = now;
}

static int parse(struct conf_parse *p)
{
	static char start_prefixes[] = ";#", inline_prefixes[] = ";";
	struct ini_options o = {false, false, true, false, true, start_prefixes, inline_prefixes};
	const char *nul = memchr(p->text, '\0', p->len);
	char sec[32];
	int ret;

	if (nul) {
		int line = 1;

		for (const char *q = p->text; q < nul; q++)
			line += *q == '\n';
		return conf__fail(p, line, "a NUL byte: not a text file");
	}
	ini_options_swap(&o);
	ret = ini_parse_stream(reader, p, handler, p);
	ini_options_swap(&o);
	if (p->ret)
		return p->ret;
	if (ret > 0)
		return conf__fail(p, ret, "%s: not a 'key = value' line",
				  p->in_sec ? conf__key_name(sec, sizeof(sec), p->sec, p->idx, NULL)
					    : "(no section)");
	if (ret < 0)
		return conf__fail(p, 0, "inih failed (%d)", ret);
	return conf__check(p);
}

static int load(struct aalr_conf *c, const char *name, const char *text, size_t len, char *err,
		size_t errlen)
{
	struct conf_parse *p = calloc(1, sizeof(*p));
	int ret;

	if (!p)
		return aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", name);
	p->name = name;
	p->text = text;
	p->len = len;
	p->line_max = AALR_CONF_LINE_MAX;
	p->err = err;
	p->errlen = errlen;
	aalr_conf_default(&p->work);
	ret = parse(p);
	if (ret == 0) {
		/* memcpy, not assignment: the padding comes along, so two loads of
		 * one text compare equal with memcmp. */
		memcpy(c, &p->work, sizeof(*c));
		if (err && errlen)
			err[0] = '\0';
	}
	free(p);
	return ret;
}

int aalr_conf_load_string(struct aalr_conf *c, const char *name, const char *text, char *err,
			  size_t errlen)
{
	if (!c || !name || !text)
		return aalr_fail(err, errlen, -EINVAL, "aalr_conf_load_string: NULL argument");
	return load(c, name, text, strlen(text), err, errlen);
}

int aalr_conf_load(struct aalr_conf *c, const char *path, char *err, size_t errlen)
{
	char *buf;
	ssize_t n;
	size_t len = 0;
	int fd, ret;

	if (!c || !path)
		return aalr_fail(err, errlen, -EINVAL, "aalr_conf_load: NULL argument");
	fd = open(path, O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	buf = malloc(AALR_CONF_FILE_MAX + 1);
	if (!buf) {
		close(fd);
		return aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
	}
	/* One byte more than the limit tells a file at the limit from a larger one. */
	while (len <= AALR_CONF_FILE_MAX &&
	       (n = read(fd, buf + len, AALR_CONF_FILE_MAX + 1 - len)) != 0) {
		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0) {
			ret = aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
			goto out;
		}
		len += (size_t)n;
	}
	if (len > AALR_CONF_FILE_MAX)
		ret = aalr_fail(err, errlen, -EFBIG, "%s: larger than %d bytes", path,
				AALR_CONF_FILE_MAX);
	else
		ret = load(c, path, buf, len, err, errlen);
out:
	free(buf);
	close(fd);
	return ret;
}

/* SPDX-License-Identifier: MIT */
/*
 * The run folder's CSV files, read by header name: the logger may add
 * columns, and a killed run leaves a torn last line, so neither a position
 * nor a well-formed end is assumed.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#include "aalr_err.h"
#include "plot_internal.h"

#define PLOT__CSV_MAX_COLS 1024u

int plot__csv_split(char *line, char **cells, size_t max)
{
	size_t n = 0;
	char *p = line;

	for (;;) {
		char *w = p;

		if (n == max)
			return -EINVAL;
		cells[n++] = p;
		if (*p == '"') {
			/* In place: the unquoted text is never longer than the quoted. */
			p++;
			for (;;) {
				if (*p == '\0')
					return -EINVAL;
				if (*p == '"' && p[1] == '"') {
					*w++ = '"';
					p += 2;
				} else if (*p == '"') {
					p++;
					break;
				} else {
					*w++ = *p++;
				}
			}
			if (*p != ',' && *p != '\0')
				return -EINVAL;
		} else {
			while (*p != ',' && *p != '\0')
				p++;
			w = p;
		}
		if (*p == '\0') {
			*w = '\0';
			return (int)n;
		}
		*w = '\0';
		p++;
	}
}

/* One line into c->line without its newline: 1 a whole line, 2 a last line
 * without newline, 0 end, -errno. */
static int read_line(struct plot__csv *c)
{
	ssize_t n;

	errno = 0;
	n = getline(&c->line, &c->cap, c->f);
	if (n < 0)
		return ferror(c->f) ? -(errno ? errno : EIO) : 0;
	if (n > 0 && c->line[n - 1] == '\n') {
		c->line[--n] = '\0';
		if (n > 0 && c->line[n - 1] == '\r')
			c->line[--n] = '\0';
		return 1;
	}
	return 2;
}

int plot__csv_open(struct plot__csv *c, const char *path, char *err, size_t errlen)
{
	int ret, n;

	*c = (struct plot__csv){0};
	c->f = fopen(path, "r");
	if (!c->f) {
		ret = -errno;
		if (ret != -ENOENT)
			aalr_fail(err, errlen, ret, "%s: %s", path, strerror(-ret));
		return ret;
	}
	c->names = calloc(PLOT__CSV_MAX_COLS, sizeof(*c->names));
	c->cells = calloc(PLOT__CSV_MAX_COLS, sizeof(*c->cells));
	if (!c->names || !c->cells) {
		ret = aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
		goto err_close;
	}
	ret = read_line(c);
	if (ret < 0) {
		ret = aalr_fail(err, errlen, ret, "%s: %s", path, strerror(-ret));
		goto err_close;
	}
	if (ret == 0 || c->line[0] == '\0') {
		ret = aalr_fail(err, errlen, -EINVAL, "%s: empty (no header line)", path);
		goto err_close;
	}
	c->header = strdup(c->line);
	if (!c->header) {
		ret = aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
		goto err_close;
	}
	n = plot__csv_split(c->header, c->names, PLOT__CSV_MAX_COLS);
	if (n < 0) {
		ret = aalr_fail(err, errlen, -EINVAL, "%s: a header that is not CSV", path);
		goto err_close;
	}
	c->ncols = (size_t)n;
	return 0;
err_close:
	plot__csv_close(c);
	return ret;
}

void plot__csv_close(struct plot__csv *c)
{
	if (c->f)
		fclose(c->f);
	free(c->line);
	free(c->names);
	free(c->cells);
	free(c->header);
	*c = (struct plot__csv){0};
}

int plot__csv_col(const struct plot__csv *c, const char *name)
{
	for (size_t i = 0; i < c->ncols; i++)
		if (strcmp(c->names[i], name) == 0)
			return (int)i;
	return -ENOENT;
}

/* A whole number, or NaN for an empty cell: true; false otherwise. */
static bool parse_cell(const char *s, double *out)
{
	char *end;

	if (*s == '\0') {
		*out = NAN;
		return true;
	}
	errno = 0;
	*out = strtod(s, &end);
	return end != s && *end == '\0' && errno != ERANGE;
}

int plot__csv_next(struct plot__csv *c, const int *cols, size_t n, double *out)
{
	for (;;) {
		int r = read_line(c), k;
		bool ok = true;

		if (r <= 0)
			return r;
		if (r == 2) {
			c->bad++; /* the writer died mid-row */
			continue;
		}
		if (c->line[0] == '\0')
			continue;
		k = plot__csv_split(c->line, c->cells, PLOT__CSV_MAX_COLS);
		if (k < 0 || (size_t)k != c->ncols) {
			c->bad++;
			continue;
		}
		for (size_t i = 0; i < n && ok; i++) {
			if (cols[i] < 0)
				out[i] = NAN;
			else
				ok = parse_cell(c->cells[cols[i]], &out[i]);
		}
		if (!ok) {
			c->bad++;
			continue;
		}
		c->rows++;
		return 1;
	}
}

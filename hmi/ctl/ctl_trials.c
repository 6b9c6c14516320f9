/* SPDX-License-Identifier: MIT */
/* trials.csv (supervisor/logger's format: a header, one row a trial, the
 * label quoted with "" for a quote, NaN as an empty cell) as JSON. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_err.h"
#include "ctl_internal.h"

#define MAX_COLS 64
#define MAX_LINE 4096

/* Split @line in place into at most MAX_COLS cells; the count, or -1 for
 * an unterminated quote. Quoted cells are unquoted in place. */
static int split(char *line, char *cells[MAX_COLS], bool quoted[MAX_COLS])
{
	int n = 0;
	char *p = line;

	for (;;) {
		char *w = p;

		if (n == MAX_COLS)
			return n;
		cells[n] = w;
		quoted[n] = *p == '"';
		if (*p == '"') {
			for (p++;; p++) {
				if (*p == '\0')
					return -1;
				if (*p == '"' && p[1] == '"') {
					*w++ = '"';
					p++;
				} else if (*p == '"') {
					p++;
					break;
				} else {
					*w++ = *p;
				}
			}
		} else {
			while (*p && *p != ',')
				p++;
			w = p;
		}
		n++;
		if (*p != ',') {
			*w = '\0';
			return n;
		}
		*w = '\0';
		p++;
	}
}

static json_t *cell(const char *s, bool quoted)
{
	char *end;
	double v;

	if (quoted)
		return json_string(s);
	if (!s[0])
		return json_null();
	v = strtod(s, &end);
	if (*end || !isfinite(v))
		return json_string(s);
	if (v == floor(v) && fabs(v) < 9e15 && !strpbrk(s, ".eE"))
		return json_integer((json_int_t)v);
	return json_real(v);
}

static void chomp(char *s)
{
	s[strcspn(s, "\r\n")] = '\0';
}

int ctl__trials_csv(const char *path, json_t **out, char *err, size_t errlen)
{
	char head[MAX_LINE], line[MAX_LINE], *names[MAX_COLS], *cells[MAX_COLS];
	bool hq[MAX_COLS], q[MAX_COLS];
	FILE *f = fopen(path, "r");
	json_t *arr;
	int nh, row = 1;

	if (!f)
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	if (!fgets(head, sizeof(head), f)) {
		fclose(f);
		return aalr_fail(err, errlen, -EINVAL, "%s: empty (no header)", path);
	}
	chomp(head);
	nh = split(head, names, hq);
	arr = json_array();
	while (arr && fgets(line, sizeof(line), f)) {
		json_t *o = json_object();
		int n;

		row++;
		chomp(line);
		if (!line[0]) {
			json_decref(o);
			continue;
		}
		n = split(line, cells, q);
		if (n != nh || !o) {
			json_decref(o);
			json_decref(arr);
			fclose(f);
			return aalr_fail(err, errlen, -EINVAL, "%s:%d: %d cells, the header has %d",
					 path, row, n, nh);
		}
		for (int i = 0; i < n; i++)
			json_object_set_new(o, names[i], cell(cells[i], q[i]));
		json_array_append_new(arr, o);
	}
	fclose(f);
	if (!arr)
		return aalr_fail(err, errlen, -ENOMEM, "%s: %s", path, strerror(ENOMEM));
	*out = arr;
	return 0;
}

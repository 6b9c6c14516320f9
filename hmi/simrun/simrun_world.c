/* SPDX-License-Identifier: MIT */
/* Where `aalr sim` finds its files, and the configuration copy it runs. */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "aalr_err.h"
#include "simrun_internal.h"

#ifndef AALR_SOURCE_DIR
#define AALR_SOURCE_DIR "."
#endif

static bool readable(char *out, size_t len, const char *a, const char *b, const char *c)
{
	int n = snprintf(out, len, "%s%s%s", a, b, c);

	return n > 0 && (size_t)n < len && access(out, R_OK) == 0;
}

int simrun__find(const char *rel, const char *bindir, char *out, size_t len)
{
	if (readable(out, len, "", "", rel) || readable(out, len, AALR_SOURCE_DIR, "/", rel) ||
	    readable(out, len, bindir, "/../share/aalr/", rel))
		return 0;
	out[0] = '\0';
	return -ENOENT;
}

int simrun__config_copy(struct aalr_conf *c, const char *path, char *err, size_t errlen)
{
	FILE *f = fopen(path, "w");
	int rc;

	if (!f)
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	fprintf(f, "; aalr sim's copy of its configuration: the file given, with the start\n"
		   "; temperature and the run folders aalr sim chose (every key written out)\n");
	rc = aalr_conf_print(c, f);
	if (fclose(f) != 0 && !rc)
		rc = -EIO;
	if (rc)
		return aalr_fail(err, errlen, rc, "%s: a write failed", path);
	return 0;
}

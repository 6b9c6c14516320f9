/* SPDX-License-Identifier: MIT */
/* Where `aalr sim` finds its files, and the configuration copy it runs. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <limits.h>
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

int simrun__file_copy(const char *from, const char *to, char *err, size_t errlen)
{
	char buf[65536];
	int in = open(from, O_RDONLY | O_CLOEXEC), out = -1, rc = 0;
	ssize_t n;

	if (in < 0)
		return aalr_fail(err, errlen, -errno, "%s: %s", from, strerror(errno));
	out = open(to, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (out < 0) {
		rc = aalr_fail(err, errlen, -errno, "%s: %s", to, strerror(errno));
		goto err_close_in;
	}
	while ((n = read(in, buf, sizeof(buf))) > 0)
		for (ssize_t at = 0; at < n;) {
			ssize_t w = write(out, buf + at, (size_t)(n - at));

			if (w < 0 && errno == EINTR)
				continue;
			if (w <= 0) {
				rc = aalr_fail(err, errlen, w < 0 ? -errno : -EIO, "%s: %s", to,
					       strerror(w < 0 ? errno : EIO));
				goto err_close_out;
			}
			at += w;
		}
	if (n < 0)
		rc = aalr_fail(err, errlen, -errno, "%s: %s", from, strerror(errno));
err_close_out:
	if (close(out) != 0 && !rc)
		rc = aalr_fail(err, errlen, -errno, "%s: %s", to, strerror(errno));
err_close_in:
	close(in);
	return rc;
}

/* A run folder of script @name: "<UTC>-NAME", the UTC part starting with a
 * digit (the supervisor's "20261217T043643Z-"). */
static bool run_of(const char *folder, const char *name)
{
	size_t f = strlen(folder), n = strlen(name);

	return folder[0] >= '0' && folder[0] <= '9' && f > n + 1 && folder[f - n - 1] == '-' &&
	       strcmp(folder + f - n, name) == 0;
}

int simrun__run_dir(const char *runs_dir, const char *name, char *out, size_t len)
{
	char link[PATH_MAX], best[256] = "";
	struct dirent *e;
	ssize_t n;
	DIR *d;

	snprintf(link, sizeof(link), "%s/latest", runs_dir);
	n = readlink(link, best, sizeof(best) - 1);
	best[n > 0 ? n : 0] = '\0';
	if (!run_of(best, name)) {
		/* the script ended before we looked: latest names the session
		 * folder that followed it, and its own is the newest of its name */
		best[0] = '\0';
		d = opendir(runs_dir);
		while (d && (e = readdir(d)))
			if (run_of(e->d_name, name) && strcmp(e->d_name, best) > 0 &&
			    strlen(e->d_name) < sizeof(best))
				snprintf(best, sizeof(best), "%s", e->d_name);
		if (d)
			closedir(d);
	}
	out[0] = '\0';
	if (!best[0])
		return -ENOENT;
	if (snprintf(out, len, "%s/%s", runs_dir, best) >= (int)len) {
		out[0] = '\0';
		return -ENAMETOOLONG;
	}
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * Resume after a killed logger: latest's meta.json names the RT run its
 * records came from; if it is this one, the last whole row of its
 * telemetry.csv is the last record on file, and the records up to it still
 * in the ring (written, never released) are not logged again. A torn row
 * after it (a write cut short by the kill) is cut off, so the file ends on
 * a row boundary and that record is logged again, here.
 */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "logger_internal.h"

/* The longest row, twice, holds the last newline-terminated row whole. */
#define TAIL_BYTES (2u * SUP_LOG__ROW_MAX + 2u)

static int same_rt_run(const char *dir, int64_t instance)
{
	char path[3 * PATH_MAX];
	json_t *meta, *rt;
	json_int_t prev = 0;
	int ret;

	snprintf(path, sizeof(path), "%s/meta.json", dir);
	meta = json_load_file(path, 0, NULL);
	if (!meta)
		return -ENOENT;
	rt = json_object_get(meta, "rt");
	ret = json_is_object(rt) && json_unpack(rt, "{s:I}", "instance", &prev) == 0 &&
			      prev == instance
		      ? 0
		      : -ESTALE;
	json_decref(meta);
	return ret;
}

/* The seq of the last whole row in @fd, and cut what follows it. */
static int last_row(int fd, uint64_t *seq)
{
	char tail[TAIL_BYTES + 1];
	struct stat st;
	off_t from;
	ssize_t n;
	char *end, *start;

	if (fstat(fd, &st) < 0)
		return -errno;
	from = st.st_size > (off_t)TAIL_BYTES ? st.st_size - (off_t)TAIL_BYTES : 0;
	n = pread(fd, tail, TAIL_BYTES, from);
	if (n < 0)
		return -errno;
	tail[n] = '\0';
	end = memrchr(tail, '\n', (size_t)n);
	if (!end)
		return -ENODATA;
	if (end + 1 < tail + n && ftruncate(fd, from + (end + 1 - tail)) < 0)
		return -errno;
	*end = '\0';
	start = strrchr(tail, '\n');
	start = start ? start + 1 : tail;
	if (*start < '0' || *start > '9') {
		*seq = 0; /* the header alone */
		return 0;
	}
	*seq = strtoull(start, NULL, 10);
	return 0;
}

/* latest's folder name, when it is one of ours. */
static int latest(const struct sup_log *l, char *target, size_t cap)
{
	char link[PATH_MAX + 16];
	ssize_t n;

	snprintf(link, sizeof(link), "%s/latest", l->runs_dir);
	n = readlink(link, target, cap - 1);
	if (n <= 0)
		return -ENOENT;
	target[n] = '\0';
	return strchr(target, '/') || target[0] == '.' ? -EINVAL : 0;
}

int sup_log__mark_dead(struct sup_log *l)
{
	char target[PATH_MAX], path[2 * PATH_MAX + 32], tmp[2 * PATH_MAX + 32];
	json_t *meta;
	const char *status;
	int ret = latest(l, target, sizeof(target));

	if (ret < 0)
		return ret;
	snprintf(path, sizeof(path), "%s/%s/meta.json", l->runs_dir, target);
	snprintf(tmp, sizeof(tmp), "%s/%s/.meta.json.tmp", l->runs_dir, target);
	meta = json_load_file(path, 0, NULL);
	if (!meta)
		return -ENOENT;
	status = json_string_value(json_object_get(meta, "status"));
	ret = -EALREADY;
	if (status && strcmp(status, "open") == 0) {
		json_object_set_new(meta, "status", json_string("aborted"));
		json_object_set_new(meta, "reason",
				    json_string("the logger died with the folder open (found by "
						"the next one)"));
		ret = json_dump_file(meta, tmp, JSON_INDENT(2) | JSON_ENSURE_ASCII) == 0 &&
				      rename(tmp, path) == 0
			      ? 0
			      : -EIO;
	}
	json_decref(meta);
	return ret;
}

int sup_log__resume_point(struct sup_log *l, uint64_t *last_seq, char *note, size_t notelen)
{
	char target[PATH_MAX], dir[2 * PATH_MAX + 16], path[3 * PATH_MAX];
	int fd, ret = latest(l, target, sizeof(target));

	if (ret < 0)
		return ret;
	snprintf(dir, sizeof(dir), "%s/%s", l->runs_dir, target);
	ret = same_rt_run(dir, l->cfg.rt.instance);
	if (ret < 0)
		return ret;
	snprintf(path, sizeof(path), "%s/telemetry.csv", dir);
	fd = open(path, O_RDWR | O_CLOEXEC);
	if (fd < 0)
		return -errno;
	ret = last_row(fd, last_seq);
	close(fd);
	if (ret == 0)
		snprintf(note, notelen, "logger: resumed after seq %" PRIu64 " of %s", *last_seq,
			 target);
	return ret;
}

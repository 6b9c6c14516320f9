/* SPDX-License-Identifier: MIT */
/*
 * The logger's folders and handle: open, the spans of a session and of a
 * script run, close. Each folder close first writes out what it holds and
 * what the ring holds, so a record belongs to the span it arrived in.
 */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aalr_err.h"
#include "logger_internal.h"

/* ---- folders ------------------------------------------------------------ */

static void mono_now(struct timespec *t)
{
	clock_gettime(CLOCK_MONOTONIC, t);
}

static int mkdir_p(const char *path, char *err, size_t errlen)
{
	char tmp[PATH_MAX];
	size_t n = strlen(path);

	if (n == 0 || n >= sizeof(tmp))
		return aalr_fail(err, errlen, -EINVAL, "runs directory: bad path");
	memcpy(tmp, path, n + 1);
	for (char *p = tmp + 1; *p; p++) {
		if (*p != '/')
			continue;
		*p = '\0';
		if (mkdir(tmp, 0755) < 0 && errno != EEXIST)
			return aalr_fail(err, errlen, -errno, "%s: %s", tmp, strerror(errno));
		*p = '/';
	}
	if (mkdir(tmp, 0755) < 0 && errno != EEXIST)
		return aalr_fail(err, errlen, -errno, "%s: %s", tmp, strerror(errno));
	return 0;
}

static void clean_name(char *out, size_t cap, const char *name)
{
	size_t i;

	for (i = 0; name[i] && i + 1 < cap && i < SUP_LOG_NAME_MAX; i++) {
		char c = name[i];
		bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
			  c == '-' || c == '_' || (c == '.' && i > 0);

		out[i] = ok ? c : '_';
	}
	out[i] = '\0';
}

/* mkdir <runs>/<UTC>-<name>[-k]: the first k free. */
static int make_folder(struct sup_log *l, const char *name, char *err, size_t errlen)
{
	char clean[SUP_LOG_NAME_MAX + 1], stamp[17];
	struct tm tm;

	clock_gettime(CLOCK_REALTIME, &l->start_utc);
	mono_now(&l->start_mono);
	gmtime_r(&l->start_utc.tv_sec, &tm);
	strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%SZ", &tm);
	clean_name(clean, sizeof(clean), name);
	for (int k = 1; k < 1000; k++) {
		if (k == 1)
			snprintf(l->folder, sizeof(l->folder), "%s-%s", stamp, clean);
		else
			snprintf(l->folder, sizeof(l->folder), "%s-%s-%d", stamp, clean, k);
		if ((size_t)snprintf(l->dir, sizeof(l->dir), "%s/%s", l->runs_dir, l->folder) >=
		    sizeof(l->dir))
			return aalr_fail(err, errlen, -ENAMETOOLONG, "%s: path too long", l->runs_dir);
		if (mkdir(l->dir, 0755) == 0)
			return 0;
		if (errno != EEXIST)
			return aalr_fail(err, errlen, -errno, "%s: %s", l->dir, strerror(errno));
	}
	return aalr_fail(err, errlen, -EEXIST, "%s: no free folder name for %s", l->runs_dir,
			 clean);
}

static void point_latest(struct sup_log *l)
{
	char tmp[PATH_MAX], latest[PATH_MAX];

	snprintf(tmp, sizeof(tmp), "%s/.latest.tmp", l->runs_dir);
	snprintf(latest, sizeof(latest), "%s/latest", l->runs_dir);
	(void)unlink(tmp);
	if (symlink(l->folder, tmp) == 0 && rename(tmp, latest) < 0)
		(void)unlink(tmp);
}

static void close_files(struct sup_log *l)
{
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		if (l->files[i].fd >= 0)
			close(l->files[i].fd);
		l->files[i].fd = -1;
	}
}

static int open_files(struct sup_log *l, char *err, size_t errlen)
{
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		char path[PATH_MAX + 32];

		snprintf(path, sizeof(path), "%s/%s", l->dir, sup_log__file_names[i]);
		l->files[i].fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
		if (l->files[i].fd < 0) {
			int e = errno;

			close_files(l);
			return aalr_fail(err, errlen, -e, "%s: %s", path, strerror(e));
		}
		l->files[i].off = l->files[i].unsynced = 0;
		l->files[i].busy = l->files[i].fill = -1;
		l->files[i].q_head = l->files[i].q_len = 0;
	}
	return 0;
}

/* The headers go first into their buffers, so they lead the files. */
static void write_headers(struct sup_log *l)
{
	struct sup_log__buf *b = sup_log__room(l, &l->files[SUP_LOG__TEL], SUP_LOG__ROW_MAX * 2);

	if (b)
		b->len += (uint32_t)sup_log__tel_header(b->mem, SUP_LOG_BUFFER_BYTES, l->cfg.n_arms,
							l->cfg.n_zones);
	b = sup_log__room(l, &l->files[SUP_LOG__TRI], 1024);
	if (b)
		b->len += (uint32_t)sup_log__trial_header(b->mem, SUP_LOG_BUFFER_BYTES, l->cfg.n_zones);
}

static int folder_open(struct sup_log *l, const char *name, char *err, size_t errlen)
{
	int ret;

	l->seq_first = l->seq_last = l->written = l->lost = l->stale = l->lines_lost = 0;
	l->gaps_base = l->seq.gaps;
	l->gap_records_base = l->seq.lost;
	l->state = SUP_LOG_LOGGING;
	l->reason[0] = '\0';
	ret = make_folder(l, name, err, errlen);
	if (ret < 0)
		return ret;
	ret = open_files(l, err, errlen);
	if (ret < 0)
		goto err_rmdir;
	write_headers(l);
	ret = sup_log__meta_write(l, false, "open", NULL);
	if (ret < 0) {
		aalr_fail(err, errlen, ret, "%s/meta.json: %s", l->dir, strerror(-ret));
		goto err_close;
	}
	point_latest(l);
	return 0;
err_close:
	close_files(l);
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		char path[PATH_MAX + 32];

		snprintf(path, sizeof(path), "%s/%s", l->dir, sup_log__file_names[i]);
		(void)unlink(path);
	}
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		if (l->files[i].fill >= 0)
			sup_log__buf_put(l, l->files[i].fill);
		l->files[i].fill = -1;
	}
err_rmdir:
	(void)rmdir(l->dir);
	return ret;
}

/* Write out everything buffered and what the ring holds, within a bound. */
static void drain_all(struct sup_log *l)
{
	struct timespec t0, t;

	mono_now(&t0);
	for (;;) {
		bool idle = true;

		sup_log_service(l);
		for (int i = 0; i < SUP_LOG__NFILES; i++)
			idle = idle && l->files[i].busy < 0 && !l->files[i].q_len &&
			       (l->files[i].fill < 0 || (!l->bufs[l->files[i].fill].len &&
							 !l->bufs[l->files[i].fill].nrec));
		if (idle && aalr_ring_count(l->ring) <= (int)l->held)
			return;
		mono_now(&t);
		if (t.tv_sec - t0.tv_sec > 10)
			return;
		l->ops->reap(l, 20);
	}
}

static void folder_close(struct sup_log *l, const char *status, const char *reason)
{
	if (l->files[SUP_LOG__TEL].fd < 0)
		return;
	drain_all(l);
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		if (l->files[i].fill >= 0)
			sup_log__drop_buffer(l, (enum sup_log__file)i, l->files[i].fill);
		l->files[i].fill = -1;
		if (l->state == SUP_LOG_LOGGING && fdatasync(l->files[i].fd) < 0 && errno != EINVAL)
			sup_log__stop(l, (enum sup_log__file)i, errno);
	}
	(void)sup_log__meta_write(l, true, status, reason);
	close_files(l);
}

/* ---- the handle --------------------------------------------------------- */

static char *dup_or_null(const char *s, bool *ok)
{
	char *d;

	if (!s)
		return NULL;
	d = strdup(s);
	if (!d)
		*ok = false;
	return d;
}

static void free_strings(struct sup_log *l)
{
	free(l->runs_dir);
	free(l->name);
	free(l->config_text);
	free(l->policy);
	free(l->kernel);
	free(l->preemption);
	free(l->affinity);
	free(l->script_name);
	free(l->script_text);
}

static int check_config(const struct sup_log_config *cfg, struct aalr_ring *ring, char *err,
			size_t errlen)
{
	if (!cfg || !ring)
		return aalr_fail(err, errlen, -EINVAL, "logger: no config or no telemetry ring");
	if (!(cfg->n_arms >= 1 && cfg->n_arms <= AALR_ABI_MAX_ARMS))
		return aalr_fail(err, errlen, -EINVAL, "logger: n_arms %u: want 1 .. %u",
				 cfg->n_arms, AALR_ABI_MAX_ARMS);
	if (!(cfg->n_zones <= AALR_ABI_MAX_ZONES))
		return aalr_fail(err, errlen, -EINVAL, "logger: n_zones %u: want 0 .. %u",
				 cfg->n_zones, AALR_ABI_MAX_ZONES);
	if (!(cfg->backend >= SUP_LOG_BACKEND_AUTO && cfg->backend <= SUP_LOG_BACKEND_PWRITE))
		return aalr_fail(err, errlen, -EINVAL, "logger: unknown backend %d", cfg->backend);
	if (cfg->name && !cfg->name[0])
		return aalr_fail(err, errlen, -EINVAL, "logger: empty name");
	return 0;
}

static int pick_backend(struct sup_log *l, char *err, size_t errlen)
{
	const char *env = getenv("AALR_LOG_BACKEND");
	char why[SUP_LOG_REASON_LEN];
	int ret;

	if (l->cfg.backend == SUP_LOG_BACKEND_PWRITE ||
	    (l->cfg.backend == SUP_LOG_BACKEND_AUTO && env && strcmp(env, "pwrite") == 0)) {
		snprintf(l->backend_note, sizeof(l->backend_note), "asked for");
		return sup_log__pwrite_init(l, err, errlen);
	}
	ret = sup_log__uring_init(l, why, sizeof(why));
	if (ret == 0)
		return 0;
	if (l->cfg.backend == SUP_LOG_BACKEND_URING)
		return aalr_fail(err, errlen, -EPROTONOSUPPORT, "logger: %s", why);
	snprintf(l->backend_note, sizeof(l->backend_note), "%s", why);
	return sup_log__pwrite_init(l, err, errlen);
}

static int handle_new(struct sup_log **out, const struct sup_log_config *cfg,
		      struct aalr_ring *ring, char *err, size_t errlen)
{
	struct sup_log *l = calloc(1, sizeof(*l));
	bool ok = true;

	if (!l)
		return aalr_fail(err, errlen, -ENOMEM, "logger: out of memory");
	l->cfg = *cfg;
	l->ring = ring;
	l->runs_dir = dup_or_null(cfg->runs_dir ? cfg->runs_dir : "runs", &ok);
	l->name = dup_or_null(cfg->name ? cfg->name : "session", &ok);
	l->config_text = dup_or_null(cfg->config_text, &ok);
	l->policy = dup_or_null(cfg->rt.policy, &ok);
	l->kernel = dup_or_null(cfg->rt.kernel, &ok);
	l->preemption = dup_or_null(cfg->rt.preemption, &ok);
	l->affinity = dup_or_null(cfg->rt.affinity, &ok);
	l->mem = aligned_alloc(4096, (size_t)SUP_LOG_BUFFERS * SUP_LOG_BUFFER_BYTES);
	l->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	for (int i = 0; i < SUP_LOG__NFILES; i++)
		l->files[i].fd = -1;
	if (!ok || !l->mem || l->efd < 0) {
		if (l->efd >= 0)
			close(l->efd);
		free(l->mem);
		free_strings(l);
		free(l);
		return aalr_fail(err, errlen, -ENOMEM, "logger: out of memory or fds");
	}
	for (unsigned i = 0; i < SUP_LOG_BUFFERS; i++) {
		l->bufs[i].mem = l->mem + (size_t)i * SUP_LOG_BUFFER_BYTES;
		l->free_bufs[l->n_free++] = (int)i;
	}
	*out = l;
	return 0;
}

static void handle_free(struct sup_log *l)
{
	if (l->ops)
		l->ops->destroy(l);
	close(l->efd);
	free(l->mem);
	free_strings(l);
	free(l);
}

int sup_log_open(struct sup_log **out, const struct sup_log_config *cfg,
		 struct aalr_ring *telemetry, char *err, size_t errlen)
{
	struct sup_log *l = NULL;
	uint64_t last = 0;
	char note[SUP_LOG_REASON_LEN + PATH_MAX];
	int ret = check_config(cfg, telemetry, err, errlen);

	if (ret < 0)
		return ret;
	ret = handle_new(&l, cfg, telemetry, err, errlen);
	if (ret < 0)
		return ret;
	ret = pick_backend(l, err, errlen);
	if (ret < 0)
		goto err_free;
	ret = mkdir_p(l->runs_dir, err, errlen);
	if (ret < 0)
		goto err_free;
	note[0] = '\0';
	(void)sup_log__mark_dead(l);
	aalr_seq_reset_any(&l->seq);
	if (cfg->rt.instance && sup_log__resume_point(l, &last, note, sizeof(note)) == 0 && last) {
		l->skip_through = l->resumed_after = last;
		aalr_seq_reset(&l->seq, last + 1);
	}
	ret = folder_open(l, l->name, err, errlen);
	if (ret < 0)
		goto err_free;
	if (l->resumed_after) {
		struct timespec t;

		mono_now(&t);
		sup_log_note(l, (int64_t)t.tv_sec * 1000000000 + t.tv_nsec, note);
	}
	*out = l;
	return 0;
err_free:
	handle_free(l);
	return ret;
}

void sup_log_close(struct sup_log *l)
{
	if (!l)
		return;
	folder_close(l, l->script_run ? "aborted" : "closed",
		     l->script_run ? "the logger closed during the run" : NULL);
	handle_free(l);
}

/* A new folder after a close; on failure the logger drains into nothing. */
static int reopen(struct sup_log *l, const char *name, char *err, size_t errlen)
{
	int ret = folder_open(l, name, err, errlen);

	if (ret < 0) {
		l->state = SUP_LOG_STOPPED;
		snprintf(l->reason, sizeof(l->reason), "no folder: %s", strerror(-ret));
	}
	return ret;
}

int sup_log_begin_run(struct sup_log *l, const char *name, const char *script_text,
		      char *err, size_t errlen)
{
	char *n, *t;

	if (!name || !name[0] || !script_text)
		return aalr_fail(err, errlen, -EINVAL, "begin_run: a name and a script text");
	if (l->script_run)
		return aalr_fail(err, errlen, -EBUSY, "begin_run: %s is still open", l->script_name);
	n = strdup(name);
	t = strdup(script_text);
	if (!n || !t) {
		free(n);
		free(t);
		return aalr_fail(err, errlen, -ENOMEM, "begin_run: out of memory");
	}
	folder_close(l, "closed", NULL);
	free(l->script_name);
	free(l->script_text);
	l->script_name = n;
	l->script_text = t;
	l->script_run = true;
	return reopen(l, name, err, errlen);
}

int sup_log_end_run(struct sup_log *l, const char *status, const char *reason, char *err,
		    size_t errlen)
{
	if (!status)
		return aalr_fail(err, errlen, -EINVAL, "end_run: no status");
	if (!l->script_run)
		return aalr_fail(err, errlen, -ENOENT, "end_run: no script run open");
	folder_close(l, status, reason);
	l->script_run = false;
	free(l->script_name);
	free(l->script_text);
	l->script_name = l->script_text = NULL;
	return reopen(l, l->name, err, errlen);
}

/* SPDX-License-Identifier: MIT */
/*
 * The logger's core: buffers, the drain, completions, folders.
 *
 * Release order: telemetry buffers are written one at a time, in the
 * order they were filled, so their completions come back in ring order and
 * each releases exactly the records it covers (aalr_ring_release() frees
 * the oldest). A file therefore only ever grows by whole buffers, and a
 * released record is always in the page cache.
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
#include "sup_script.h"

static const char *const file_names[SUP_LOG__NFILES] = {"telemetry.csv", "events.log",
							 "trials.csv"};

/* ---- buffers ------------------------------------------------------------ */

static int buf_get(struct sup_log *l)
{
	int b;

	if (!l->n_free)
		return -1;
	b = l->free_bufs[--l->n_free];
	l->bufs[b].len = l->bufs[b].done = l->bufs[b].nrec = 0;
	l->bufs[b].last_seq = 0;
	return b;
}

static void buf_put(struct sup_log *l, int b)
{
	l->free_bufs[l->n_free++] = b;
}

static void queue_push(struct sup_log__file_state *f, int b)
{
	f->queue[(f->q_head + f->q_len++) % SUP_LOG_BUFFERS] = b;
}

static int queue_pop(struct sup_log__file_state *f)
{
	int b = f->queue[f->q_head];

	f->q_head = (f->q_head + 1) % SUP_LOG_BUFFERS;
	f->q_len--;
	return b;
}

/* The fill buffer of @f with @need bytes free, a full one queued first;
 * NULL when no buffer is free. */
static struct sup_log__buf *room(struct sup_log *l, struct sup_log__file_state *f, size_t need)
{
	if (f->fill >= 0 && SUP_LOG_BUFFER_BYTES - l->bufs[f->fill].len < need) {
		queue_push(f, f->fill);
		f->fill = -1;
	}
	if (f->fill < 0)
		f->fill = buf_get(l);
	return f->fill < 0 ? NULL : &l->bufs[f->fill];
}

/* ---- writing ------------------------------------------------------------ */

static void release(struct sup_log *l, uint32_t n)
{
	if (!n)
		return;
	/* n <= held <= what the ring holds: only a corrupt ring refuses. */
	(void)aalr_ring_release(l->ring, n);
	l->held -= n;
}

static void drop_buffer(struct sup_log *l, enum sup_log__file which, int b)
{
	if (which == SUP_LOG__TEL) {
		l->lost += l->bufs[b].nrec;
		release(l, l->bufs[b].nrec);
	} else if (l->bufs[b].len) {
		l->lines_lost++;
	}
	buf_put(l, b);
}

/* Logging stops: what is buffered is lost, the file is cut back to its
 * last whole buffer (so to a row boundary). */
static void stop(struct sup_log *l, enum sup_log__file which, int err)
{
	if (l->state == SUP_LOG_STOPPED)
		return;
	l->state = SUP_LOG_STOPPED;
	snprintf(l->reason, sizeof(l->reason), "%s: write: %s", file_names[which], strerror(err));
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		struct sup_log__file_state *f = &l->files[i];

		while (f->q_len)
			drop_buffer(l, (enum sup_log__file)i, queue_pop(f));
		if (f->fill >= 0)
			drop_buffer(l, (enum sup_log__file)i, f->fill);
		f->fill = -1;
		if (f->fd >= 0)
			(void)ftruncate(f->fd, (off_t)f->off);
	}
}

static void submit_buf(struct sup_log *l, enum sup_log__file which, int b)
{
	struct sup_log__file_state *f = &l->files[which];
	struct sup_log__buf *bf = &l->bufs[b];
	int ret;

	f->busy = b;
	ret = l->ops->write(l, f->fd, b, bf->mem + bf->done, bf->len - bf->done,
			    f->off + bf->done);
	if (ret < 0) {
		f->busy = -1;
		drop_buffer(l, which, b);
		stop(l, which, -ret);
		return;
	}
	l->in_flight++;
}

/* Start the next write of @which when it has none in flight. */
static void kick(struct sup_log *l, enum sup_log__file which)
{
	struct sup_log__file_state *f = &l->files[which];

	if (f->busy >= 0 || f->fd < 0)
		return;
	if (!f->q_len && f->fill >= 0 && (l->bufs[f->fill].len || l->bufs[f->fill].nrec)) {
		queue_push(f, f->fill);
		f->fill = -1;
	}
	while (f->q_len && f->busy < 0) {
		int b = queue_pop(f);

		if (l->bufs[b].len) {
			submit_buf(l, which, b);
		} else {
			/* Only records skipped on resume: nothing to write. */
			release(l, l->bufs[b].nrec);
			buf_put(l, b);
		}
	}
}

static void buf_written(struct sup_log *l, enum sup_log__file which, int b)
{
	struct sup_log__file_state *f = &l->files[which];
	struct sup_log__buf *bf = &l->bufs[b];

	f->off += bf->len;
	f->unsynced += bf->len;
	if (which == SUP_LOG__TEL) {
		l->written += bf->nrec;
		release(l, bf->nrec);
	}
	buf_put(l, b);
	f->busy = -1;
	if (which == SUP_LOG__TEL && f->unsynced >= SUP_LOG_SYNC_BYTES &&
	    l->ops->fsync(l, f->fd, SUP_LOG__FSYNC_TAG + which) == 0) {
		f->unsynced = 0;
		f->busy = (int)(SUP_LOG__FSYNC_TAG + which);
		l->in_flight++;
	}
}

void sup_log__complete(struct sup_log *l, unsigned tag, int res)
{
	enum sup_log__file which = SUP_LOG__NFILES;

	for (int i = 0; i < SUP_LOG__NFILES; i++)
		if (l->files[i].busy == (int)tag)
			which = (enum sup_log__file)i;
	if (which == SUP_LOG__NFILES)
		return; /* not ours: nothing to undo */
	l->in_flight--;
	if (tag >= SUP_LOG__FSYNC_TAG) {
		l->files[which].busy = -1;
		if (res < 0 && res != -EINVAL) /* EINVAL: this file cannot sync */
			stop(l, which, -res);
	} else if (res == -EAGAIN || res == -EINTR) {
		submit_buf(l, which, (int)tag);
		return;
	} else if (res <= 0) {
		l->files[which].busy = -1;
		drop_buffer(l, which, (int)tag);
		stop(l, which, res ? -res : ENOSPC);
	} else {
		struct sup_log__buf *bf = &l->bufs[tag];

		bf->done += (uint32_t)res;
		if (bf->done < bf->len) {
			submit_buf(l, which, (int)tag); /* a short write: the rest */
			return;
		}
		buf_written(l, which, (int)tag);
	}
	kick(l, which);
}

/* ---- the drain ---------------------------------------------------------- */

/* One telemetry record into the fill buffer: false when no room. */
static bool take(struct sup_log *l, const struct aalr_abi_telemetry *t)
{
	struct sup_log__buf *b = room(l, &l->files[SUP_LOG__TEL], SUP_LOG__ROW_MAX);

	if (!b)
		return false;
	b->nrec++;
	l->held++;
	if (t->seq <= l->skip_through)
		return true; /* the previous logger wrote it */
	if (aalr_seq_observe(&l->seq, t->seq, NULL) < 0) {
		l->stale++;
		return true;
	}
	if (!l->seq_first)
		l->seq_first = t->seq;
	l->seq_last = t->seq;
	b->len += (uint32_t)sup_log__tel_row(b->mem + b->len, SUP_LOG__ROW_MAX, t,
					    l->cfg.n_arms, l->cfg.n_zones);
	b->last_seq = t->seq;
	return true;
}

static int drain_logging(struct sup_log *l)
{
	int total = 0;

	for (;;) {
		int n = aalr_ring_peek_n(l->ring, l->held, l->peek, SUP_LOG__PEEK,
					 sizeof(l->peek[0]));
		int i;

		if (n < 0)
			return total ? total : n;
		for (i = 0; i < n && take(l, &l->peek[i]); i++)
			;
		total += i;
		if (i < n || n < (int)SUP_LOG__PEEK)
			return total;
	}
}

/* Stopped: empty the ring, counting, once nothing is held any more. */
static int drain_stopped(struct sup_log *l)
{
	int total = 0, n;

	if (l->held)
		return 0;
	while ((n = aalr_ring_pop_n(l->ring, l->peek, SUP_LOG__PEEK, sizeof(l->peek[0]))) > 0) {
		for (int i = 0; i < n; i++) {
			if (l->peek[i].seq <= l->skip_through)
				continue;
			if (aalr_seq_observe(&l->seq, l->peek[i].seq, NULL) < 0)
				continue;
			if (!l->seq_first)
				l->seq_first = l->peek[i].seq;
			l->seq_last = l->peek[i].seq;
			l->lost++;
		}
		total += n;
	}
	return n < 0 && !total ? n : total;
}

int sup_log_service(struct sup_log *l)
{
	int n;

	l->ops->reap(l, 0);
	n = l->state == SUP_LOG_LOGGING ? drain_logging(l) : drain_stopped(l);
	for (int i = 0; i < SUP_LOG__NFILES; i++)
		kick(l, (enum sup_log__file)i);
	l->ops->flush(l);
	return n;
}

int sup_log_fd(const struct sup_log *l)
{
	return l->efd;
}

static int line(struct sup_log *l, enum sup_log__file which, const char *text, size_t len)
{
	struct sup_log__buf *b;

	if (l->state != SUP_LOG_LOGGING) {
		l->lines_lost++;
		return -EPIPE;
	}
	b = room(l, &l->files[which], len);
	if (!b || !len) {
		l->lines_lost++;
		return -ENOBUFS;
	}
	memcpy(b->mem + b->len, text, len);
	b->len += (uint32_t)len;
	return 0;
}

int sup_log_event(struct sup_log *l, const struct aalr_abi_event *ev)
{
	char text[512];

	return line(l, SUP_LOG__EVT, text, sup_log__event_line(text, sizeof(text), ev));
}

int sup_log_note(struct sup_log *l, int64_t t_mono_ns, const char *text)
{
	char out[1024];

	return line(l, SUP_LOG__EVT, out, sup_log__note_line(out, sizeof(out), t_mono_ns,
							     text ? text : ""));
}

int sup_log_trial(struct sup_log *l, const struct sup_script_trial *t)
{
	char text[1024];

	return line(l, SUP_LOG__TRI, text, sup_log__trial_row(text, sizeof(text), t,
							      l->cfg.n_zones));
}

void sup_log_status(const struct sup_log *l, struct sup_log_status *st)
{
	memset(st, 0, sizeof(*st));
	st->state = l->state;
	memcpy(st->reason, l->reason, sizeof(st->reason));
	st->backend = l->ops->name;
	st->dir = l->dir;
	st->seq_first = l->seq_first;
	st->seq_last = l->seq_last;
	st->records_written = l->written;
	st->records_lost = l->lost;
	st->gaps = l->seq.gaps - l->gaps_base;
	st->gap_records = l->seq.lost - l->gap_records_base;
	st->stale = l->stale;
	st->resumed_after_seq = l->resumed_after;
	st->lines_lost = l->lines_lost;
	st->in_flight = l->in_flight;
}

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

		snprintf(path, sizeof(path), "%s/%s", l->dir, file_names[i]);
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
	struct sup_log__buf *b = room(l, &l->files[SUP_LOG__TEL], SUP_LOG__ROW_MAX * 2);

	if (b)
		b->len += (uint32_t)sup_log__tel_header(b->mem, SUP_LOG_BUFFER_BYTES, l->cfg.n_arms,
							l->cfg.n_zones);
	b = room(l, &l->files[SUP_LOG__TRI], 1024);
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

		snprintf(path, sizeof(path), "%s/%s", l->dir, file_names[i]);
		(void)unlink(path);
	}
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		if (l->files[i].fill >= 0)
			buf_put(l, l->files[i].fill);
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
			drop_buffer(l, (enum sup_log__file)i, l->files[i].fill);
		l->files[i].fill = -1;
		if (l->state == SUP_LOG_LOGGING && fdatasync(l->files[i].fd) < 0 && errno != EINVAL)
			stop(l, (enum sup_log__file)i, errno);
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

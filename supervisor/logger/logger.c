/* SPDX-License-Identifier: MIT */
/*
 * The logger's core: buffers, the drain, completions (folders and the
 * handle: logger_run.c).
 *
 * Release order: telemetry buffers are written one at a time, in the
 * order they were filled, so their completions come back in ring order and
 * each releases exactly the records it covers (aalr_ring_release() frees
 * the oldest). A file therefore only ever grows by whole buffers, and a
 * released record is always in the page cache.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "logger_internal.h"
#include "sup_script.h"

const char *const sup_log__file_names[SUP_LOG__NFILES] = {"telemetry.csv", "events.log",
							 "trials.csv"};

/* ---- buffers ------------------------------------------------------------ */

static int buf_get(struct sup_log *l)
{
	int b;

	if (!l->n_free)
		return -1;
	b = l->free_bufs[--l->n_free];
	l->bufs[b].len = l->bufs[b].done = l->bufs[b].nrec = l->bufs[b].nrows = 0;
	l->bufs[b].last_seq = 0;
	return b;
}

void sup_log__buf_put(struct sup_log *l, int b)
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
struct sup_log__buf *sup_log__room(struct sup_log *l, struct sup_log__file_state *f, size_t need)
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

void sup_log__drop_buffer(struct sup_log *l, enum sup_log__file which, int b)
{
	if (which == SUP_LOG__TEL) {
		l->lost += l->bufs[b].nrows;
		release(l, l->bufs[b].nrec);
	} else if (l->bufs[b].len) {
		l->lines_lost++;
	}
	sup_log__buf_put(l, b);
}

/* Logging stops: what is buffered is lost, the file is cut back to its
 * last whole buffer (so to a row boundary). */
void sup_log__stop(struct sup_log *l, enum sup_log__file which, int err)
{
	if (l->state == SUP_LOG_STOPPED)
		return;
	l->state = SUP_LOG_STOPPED;
	snprintf(l->reason, sizeof(l->reason), "%s: write: %s", sup_log__file_names[which], strerror(err));
	for (int i = 0; i < SUP_LOG__NFILES; i++) {
		struct sup_log__file_state *f = &l->files[i];

		while (f->q_len)
			sup_log__drop_buffer(l, (enum sup_log__file)i, queue_pop(f));
		if (f->fill >= 0)
			sup_log__drop_buffer(l, (enum sup_log__file)i, f->fill);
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
		sup_log__drop_buffer(l, which, b);
		sup_log__stop(l, which, -ret);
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
			sup_log__buf_put(l, b);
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
		l->written += bf->nrows;
		release(l, bf->nrec);
	}
	sup_log__buf_put(l, b);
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
			sup_log__stop(l, which, -res);
	} else if (res == -EAGAIN || res == -EINTR) {
		submit_buf(l, which, (int)tag);
		return;
	} else if (res <= 0) {
		l->files[which].busy = -1;
		sup_log__drop_buffer(l, which, (int)tag);
		sup_log__stop(l, which, res ? -res : ENOSPC);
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
	struct sup_log__buf *b = sup_log__room(l, &l->files[SUP_LOG__TEL], SUP_LOG__ROW_MAX);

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
	b->nrows++;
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
	b = sup_log__room(l, &l->files[which], len);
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

/* SPDX-License-Identifier: MIT */
/* sup_logger's internals: shared by its .c files only. */
#ifndef SUP_LOGGER_INTERNAL_H
#define SUP_LOGGER_INTERNAL_H

#include <limits.h>
#include <stdint.h>
#include <time.h>

#include "aalr_seq.h"
#include "sup_logger.h"

enum sup_log__file { SUP_LOG__TEL = 0, SUP_LOG__EVT = 1, SUP_LOG__TRI = 2, SUP_LOG__NFILES = 3 };

/* The longest telemetry row: 4 arms and 4 zones of the widest values. */
#define SUP_LOG__ROW_MAX 1536u
/* Telemetry records peeked per ring call. */
#define SUP_LOG__PEEK 64u
/* An io_uring tag that is a file's fsync, not a buffer. */
#define SUP_LOG__FSYNC_TAG 0x100u

struct sup_log__buf {
	char *mem;
	uint32_t len;      /* bytes filled */
	uint32_t done;     /* bytes written (a short write resumes here) */
	uint32_t nrec;     /* telemetry records it covers (released when written) */
	uint32_t nrows;    /* of them, the ones with a row (not skipped or stale) */
	uint64_t last_seq; /* the seq of its last row, 0 none */
};

struct sup_log__file_state {
	int fd;
	uint64_t off;          /* where the next write goes */
	uint64_t unsynced;     /* bytes since the last sync */
	int fill;              /* buffer being filled, -1 none */
	int queue[SUP_LOG_BUFFERS]; /* full buffers in order, FIFO */
	uint32_t q_head, q_len;
	int busy;              /* buffer in flight, SUP_LOG__FSYNC_TAG, or -1 */
};

struct sup_log;

/* A backend: submit a write or an fsync tagged @tag, then reap them. */
struct sup_log__ops {
	const char *name;
	/* Queue a write of @len bytes at @buf to @fd at @off: 0 or -errno. */
	int (*write)(struct sup_log *l, int fd, int buf, const char *p, uint32_t len, uint64_t off);
	int (*fsync)(struct sup_log *l, int fd, unsigned tag);
	/* Submit what is queued. */
	void (*flush)(struct sup_log *l);
	/* Call sup_log__complete() for each completion; at most @wait_ms for
	 * the first (0: don't wait). */
	void (*reap)(struct sup_log *l, int wait_ms);
	void (*destroy)(struct sup_log *l);
};

struct sup_log {
	struct sup_log_config cfg;
	char *runs_dir, *name, *config_text;
	char *policy, *kernel, *preemption, *affinity;
	struct aalr_ring *ring;
	const struct sup_log__ops *ops;
	void *backend;              /* the backend's own state */
	char backend_note[SUP_LOG_REASON_LEN]; /* why pwrite, when AUTO fell back */
	int efd;                    /* the caller's fd */
	char *mem;                  /* SUP_LOG_BUFFERS x SUP_LOG_BUFFER_BYTES */
	struct sup_log__buf bufs[SUP_LOG_BUFFERS];
	int free_bufs[SUP_LOG_BUFFERS];
	uint32_t n_free;
	struct sup_log__file_state files[SUP_LOG__NFILES];
	uint32_t held;              /* records peeked, not released */
	uint32_t in_flight;

	/* the current folder */
	char dir[PATH_MAX];
	char folder[SUP_LOG_NAME_MAX + 32];
	bool script_run;
	char *script_name, *script_text;
	struct timespec start_utc, start_mono;
	struct aalr_seq seq;         /* continuous across folders: a gap at a switch counts */
	uint64_t gaps_base, gap_records_base; /* seq's counts when this folder opened */
	uint64_t seq_first, seq_last, written, lost, stale, lines_lost;
	uint64_t resumed_after, skip_through;
	enum sup_log_state state;
	char reason[SUP_LOG_REASON_LEN];
	struct aalr_abi_telemetry peek[SUP_LOG__PEEK];
	sup_log_observer_fn observer;
	void *observer_ctx;
};

extern const char *const sup_log__file_names[SUP_LOG__NFILES];

/* The fill buffer of @f with @need bytes free (a full one queued first);
 * NULL when no buffer is free. */
struct sup_log__buf *sup_log__room(struct sup_log *l, struct sup_log__file_state *f, size_t need);
void sup_log__buf_put(struct sup_log *l, int b);
/* A buffer that will not be written: its records counted lost, released. */
void sup_log__drop_buffer(struct sup_log *l, enum sup_log__file which, int b);
/* Logging stops for good with @err (an errno) as the reason. */
void sup_log__stop(struct sup_log *l, enum sup_log__file which, int err);

/* A write or fsync came back with @res (bytes, or -errno). */
void sup_log__complete(struct sup_log *l, unsigned tag, int res);

int sup_log__uring_init(struct sup_log *l, char *err, size_t errlen);
int sup_log__pwrite_init(struct sup_log *l, char *err, size_t errlen);

/* Formatting (logger_fmt.c): each returns the bytes written into @p (room
 * for @cap), or 0 when it does not fit. */
size_t sup_log__tel_header(char *p, size_t cap, uint32_t n_arms, uint32_t n_zones);
size_t sup_log__tel_row(char *p, size_t cap, const struct aalr_abi_telemetry *t,
			uint32_t n_arms, uint32_t n_zones);
size_t sup_log__trial_header(char *p, size_t cap, uint32_t n_zones);
size_t sup_log__trial_row(char *p, size_t cap, const struct sup_script_trial *t, uint32_t n_zones);
size_t sup_log__event_line(char *p, size_t cap, const struct aalr_abi_event *ev);
size_t sup_log__note_line(char *p, size_t cap, int64_t t_mono_ns, const char *text);

/* meta.json (logger_meta.c): write it atomically; @closed adds the end. */
int sup_log__meta_write(struct sup_log *l, bool closed, const char *status, const char *reason);
/* The previous folder's meta.json says the same RT run: its last seq
 * (logger_resume.c). 0 and *@last_seq, or -errno (no resume). */
/* latest's folder still says "open": its logger died; mark it aborted.
 * 0, or -errno (nothing to mark). */
int sup_log__mark_dead(struct sup_log *l);
int sup_log__resume_point(struct sup_log *l, uint64_t *last_seq, char *note, size_t notelen);

#endif /* SUP_LOGGER_INTERNAL_H */

/* SPDX-License-Identifier: MIT */
/*
 * sup_logger: the supervisor's run log. It drains RT's telemetry ring into
 * run folders, adds RT's events and the supervisor's own lines, the trials
 * of a script run and a meta.json, and never blocks the caller's loop.
 *
 * Folders: <runs_dir>/<UTC yyyymmddThhmmssZ>-<name>/ (a second folder of the
 * same name in the same second gets "-2", "-3", ...; nothing is ever
 * overwritten), holding
 *   telemetry.csv  header on line 1, one row per RT cycle, units in the
 *                  column names (t_mono_s, armN_present_deg, armN_current_A,
 *                  zoneN_temp_degC, ...: the ABI's mdeg/mA/mC/urad/ms are
 *                  written as deg/A/degC/rad/s with every digit kept, so
 *                  the conversion is exact; ns counters keep ns; arms and
 *                  zones count from 1; an absent sample is an empty cell)
 *   events.log     "<t_mono_s> rt seq=N <kind> ..." for RT events and
 *                  "<t_mono_s> sup <text>" for the supervisor's lines
 *   trials.csv     one row per struct sup_script_trial (NaN: empty cell)
 *   meta.json      written at open and rewritten at every close (a tmp
 *                  file renamed over it, so a reader sees one or the other)
 * and <runs_dir>/latest, a symlink to the folder being written.
 *
 * Spans: sup_log_open() opens a session folder (cfg->name); a script run
 * gets its own folder from sup_log_begin_run(), which ends the session's
 * span; sup_log_end_run() ends the script's and opens a new session folder.
 * Each telemetry record lands in exactly one folder.
 *
 * No loss across kill -9: a telemetry record leaves the ring (peek, then
 * release: aalr_ring.h) only once the write of its row has completed, i.e.
 * its bytes are in the page cache, which outlives the process. A killed
 * logger may leave rows written but not released; the next sup_log_open()
 * of the same RT run (cfg->rt.instance, non-zero and equal to the one in
 * latest's meta.json) reads the last complete row of latest's
 * telemetry.csv, cuts any torn row after it, and skips the ring's records
 * up to that seq: over the two folders every record appears exactly once.
 *
 * Writes: io_uring (one ring, SUP_LOG_BUFFERS registered buffers of
 * SUP_LOG_BUFFER_BYTES, batched submissions, one write in flight per file
 * so each file grows in order), or pwrite(2) when io_uring is refused or
 * asked for (cfg->backend, or AALR_LOG_BACKEND=pwrite in the environment).
 * When every buffer is in flight, records stay in the ring (which holds
 * ~65 s at 500 Hz) until one comes back. fsync policy: fdatasync of
 * telemetry.csv after every SUP_LOG_SYNC_BYTES written to it (io_uring:
 * an async fsync op; pwrite: sync_file_range() starts the writeback without
 * waiting), and fdatasync of every file at close.
 *
 * A failed write (ENOSPC, EROFS, EIO, ...): logging stops for good (state
 * SUP_LOG_STOPPED, reason and counts in sup_log_status(); the file is cut
 * back to its last whole row), and the ring keeps being drained, every
 * record counted in records_lost, so RT's drop counter does not climb
 * because of us and the robot is unaffected.
 *
 * The caller learns of it from sup_log_status() (state changes once, from
 * LOGGING to STOPPED, and stays there until the next folder opens).
 *
 * Threads: one handle, one thread. [init] calls may block on file-system
 * metadata (mkdir, open, meta.json) and wait for writes in flight; the
 * [loop] calls never wait for the disk: they only copy, format and submit
 * (with pwrite the submission is the copy into the page cache, which the
 * kernel's dirty-page throttling can stall; io_uring hands such a write to
 * its own workers instead).
 */
#ifndef SUP_LOGGER_H
#define SUP_LOGGER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"
#include "aalr_ring.h"

struct sup_script_trial;
struct sup_log;

#define SUP_LOG_BUFFERS 16u
#define SUP_LOG_BUFFER_BYTES (64u * 1024u)
#define SUP_LOG_SYNC_BYTES (4u * 1024u * 1024u)
#define SUP_LOG_REASON_LEN 160u
#define SUP_LOG_NAME_MAX 64u

enum sup_log_backend {
	SUP_LOG_BACKEND_AUTO = 0,   /* io_uring, pwrite when refused or asked by env */
	SUP_LOG_BACKEND_URING = 1,  /* io_uring or fail */
	SUP_LOG_BACKEND_PWRITE = 2,
};

enum sup_log_state {
	SUP_LOG_LOGGING = 0,
	SUP_LOG_STOPPED = 1,        /* a write failed: see reason */
};

/* RT as the caller sees it (aalr-rt --status --json, struct aalr_abi_status);
 * copied into meta.json. Strings may be NULL (written as null). */
struct sup_log_rt_report {
	const char *policy;         /* "SCHED_FIFO", "SCHED_OTHER", ...; NULL unknown */
	int32_t priority;           /* the policy's priority; -1 unknown */
	const char *affinity;       /* the CPUs the RT thread may run on, "1", "0-1"; NULL unknown */
	int32_t tid;                /* the RT thread; 0 unknown */
	int32_t cpu;                /* the one CPU it is pinned to; -1 unknown or several */
	const char *kernel;         /* uname -r */
	const char *preemption;     /* "PREEMPT_RT", "PREEMPT_DYNAMIC", ... */
	bool degraded;
	uint32_t period_ns;
	/* Which RT run the ring belongs to (status.started_mono_ns): resume
	 * is only within one; 0 never resumes. */
	int64_t instance;
};

struct sup_log_config {
	const char *runs_dir;       /* NULL: "runs" (created, with parents, if missing) */
	const char *name;           /* session folders; NULL: "session" */
	uint32_t n_arms;            /* 1 .. AALR_ABI_MAX_ARMS columns */
	uint32_t n_zones;           /* 0 .. AALR_ABI_MAX_ZONES columns */
	const char *config_text;    /* the INI as read; NULL: none */
	enum sup_log_backend backend;
	struct sup_log_rt_report rt;
};

struct sup_log_status {
	enum sup_log_state state;
	char reason[SUP_LOG_REASON_LEN]; /* why it stopped; "" while logging */
	const char *backend;        /* "io_uring" or "pwrite" (static) */
	const char *dir;            /* the current folder; valid until the next
	                               begin/end_run or close */
	uint64_t seq_first, seq_last; /* this folder's span; 0 none yet */
	uint64_t records_written;   /* rows of this folder in the page cache */
	uint64_t records_lost;      /* drained but not written (stopped), this folder */
	uint64_t gaps;              /* gap events in the seq, this folder */
	uint64_t gap_records;       /* records missing between them (RT's drops) */
	uint64_t stale;             /* records older than expected (not written) */
	uint64_t resumed_after_seq; /* records up to this seq were the previous
	                               logger's; 0 no resume */
	uint64_t lines_lost;        /* events.log and trials.csv lines not written */
	uint32_t in_flight;         /* writes submitted, not completed */
};

/*
 * Open the session folder and start draining @telemetry (a consumer handle,
 * e.g. &client.telemetry of an aalr_client attached with
 * AALR_CLIENT_TELEMETRY: the logger is its one consumer from now on, and it
 * must outlive the logger). One logger per runs directory: a folder that
 * latest points at and whose meta.json still says "open" is taken for a
 * dead logger's and marked "aborted".
 * Returns 0 and *@out (free with sup_log_close()), or, with @err:
 * -EINVAL (a bad cfg field), -EEXIST (no free folder name), -ENOSPC,
 * -EROFS, -EACCES, ... (the runs directory or a file could not be made),
 * -EPROTONOSUPPORT (io_uring asked for and refused). [init]
 */
int sup_log_open(struct sup_log **out, const struct sup_log_config *cfg,
		 struct aalr_ring *telemetry, char *err, size_t errlen);

/*
 * Drain what is in the ring into the current folder, wait for the writes in
 * flight, sync, write the final meta.json and free @l. NULL is a no-op.
 * [init]
 */
void sup_log_close(struct sup_log *l);

/*
 * The fd to put in an epoll set (EPOLLIN): readable when completions wait.
 * Call sup_log_service() then, and also at least every 100 ms, because the
 * telemetry ring has no fd. Valid until sup_log_close(). [any]
 */
int sup_log_fd(const struct sup_log *l);

/*
 * Reap completions, release the records they cover, move new telemetry
 * records into buffers and submit the full ones (or any pending when the
 * file has no write in flight). Returns the telemetry records taken from
 * the ring (written or counted lost), or -EBADMSG (the ring is corrupt:
 * counted by the ring). Never waits. [loop]
 */
int sup_log_service(struct sup_log *l);

/*
 * events.log: an RT event (its text fields read within their sizes, control
 * characters replaced) or one supervisor line (@text; "\n" and control
 * characters replaced), stamped @t_mono_ns. 0, -ENOBUFS (no buffer free:
 * the line is counted in lines_lost), -EPIPE (logging stopped: counted).
 * [loop]
 */
int sup_log_event(struct sup_log *l, const struct aalr_abi_event *ev);
int sup_log_note(struct sup_log *l, int64_t t_mono_ns, const char *text);

/* trials.csv: one row for @t. 0, -ENOBUFS, -EPIPE as sup_log_event(). [loop] */
int sup_log_trial(struct sup_log *l, const struct sup_script_trial *t);

/*
 * End the current folder's span (its telemetry so far, meta.json closed)
 * and open a script's folder named @name (letters, digits, '-', '_', '.'
 * kept, others '_', at most SUP_LOG_NAME_MAX) with @script_text's name,
 * text and hash in its meta.json. 0, or -EINVAL (@name empty or NULL,
 * @script_text NULL), -EBUSY (a script run is open), or sup_log_open()'s
 * codes: the old folder is closed then and the logger keeps draining into
 * nothing but counts (state SUP_LOG_STOPPED). [init]
 */
int sup_log_begin_run(struct sup_log *l, const char *name, const char *script_text,
		      char *err, size_t errlen);

/*
 * End the script's span: its meta.json gets "status": @status ("ok",
 * "aborted", "failed") and @reason (may be NULL), and a new session folder
 * opens. 0, -EINVAL (@status NULL), -ENOENT (no script run open), or
 * sup_log_open()'s codes as sup_log_begin_run(). [init]
 */
int sup_log_end_run(struct sup_log *l, const char *status, const char *reason,
		    char *err, size_t errlen);

/*
 * The observer: @fn(@ctx, rec) for every telemetry record the logger takes
 * from the ring, exactly once each and in ring order, whatever becomes of
 * it (written, skipped on resume, stale, or counted lost once stopped):
 * the logger is the ring's one consumer, so whoever else needs the
 * telemetry (the supervisor's trial accumulators) sees it here. Called
 * from sup_log_service(), sup_log_begin_run(), sup_log_end_run() and
 * sup_log_close(), before the record's row is written; it must not block
 * or call back into the logger. NULL @fn: none. [init]
 */
typedef void (*sup_log_observer_fn)(void *ctx, const struct aalr_abi_telemetry *rec);
void sup_log_set_observer(struct sup_log *l, sup_log_observer_fn fn, void *ctx);

/* A snapshot of the counters of the current folder. [any] */
void sup_log_status(const struct sup_log *l, struct sup_log_status *st);

/* 64-bit FNV-1a of @n bytes (the hashes in meta.json, "fnv1a64:%016x"). [any] */
uint64_t sup_log_hash64(const void *p, size_t n);

#endif /* SUP_LOGGER_H */

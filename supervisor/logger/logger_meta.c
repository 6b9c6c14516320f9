/* SPDX-License-Identifier: MIT */
/* meta.json: what a run folder holds, written through jansson, replaced
 * atomically (a tmp file renamed over it). */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <jansson.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "logger_internal.h"

static json_t *str_or_null(const char *s)
{
	return s ? json_string(s) : json_null();
}

static json_t *hashed_text(const char *name, const char *text)
{
	char hash[32];

	if (!text)
		return json_null();
	snprintf(hash, sizeof(hash), "fnv1a64:%016" PRIx64, sup_log_hash64(text, strlen(text)));
	return json_pack("{s:o, s:s, s:s}", "name", str_or_null(name), "text", text, "hash", hash);
}

static json_t *when(const struct timespec *utc, const struct timespec *mono)
{
	char stamp[40];
	struct tm tm;

	gmtime_r(&utc->tv_sec, &tm);
	strftime(stamp, sizeof(stamp), "%Y-%m-%dT%H:%M:%S", &tm);
	snprintf(stamp + strlen(stamp), sizeof(stamp) - strlen(stamp), ".%03ldZ",
		 utc->tv_nsec / 1000000);
	return json_pack("{s:s, s:I}", "utc", stamp, "mono_ns",
			 (json_int_t)mono->tv_sec * 1000000000 + mono->tv_nsec);
}

static json_t *rt_report(const struct sup_log *l)
{
	return json_pack("{s:o, s:i, s:o, s:i, s:i, s:o, s:o, s:b, s:I, s:I}", "policy",
			 str_or_null(l->policy), "priority", (int)l->cfg.rt.priority, "affinity",
			 str_or_null(l->affinity), "tid", (int)l->cfg.rt.tid,
			 "cpu", (int)l->cfg.rt.cpu, "kernel", str_or_null(l->kernel), "preemption",
			 str_or_null(l->preemption), "degraded", l->cfg.rt.degraded, "period_ns",
			 (json_int_t)l->cfg.rt.period_ns, "instance", (json_int_t)l->cfg.rt.instance);
}

static json_t *telemetry(const struct sup_log *l)
{
	struct aalr_ring_stats rs;

	aalr_ring_stats(l->ring, &rs);
	return json_pack("{s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:I, s:i, s:i, s:I}",
			 "seq_first", (json_int_t)l->seq_first, "seq_last", (json_int_t)l->seq_last,
			 "records_written", (json_int_t)l->written, "records_lost",
			 (json_int_t)l->lost, "gaps", (json_int_t)(l->seq.gaps - l->gaps_base),
			 "gap_records", (json_int_t)(l->seq.lost - l->gap_records_base), "stale", (json_int_t)l->stale,
			 "resumed_after_seq", (json_int_t)l->resumed_after, "lines_lost",
			 (json_int_t)l->lines_lost, "arms", (int)l->cfg.n_arms, "zones",
			 (int)l->cfg.n_zones, "ring_drops", (json_int_t)rs.drops);
}

static json_t *build(const struct sup_log *l, bool closed, const char *status,
		     const char *reason)
{
	struct timespec utc, mono;
	json_t *end = json_null();

	if (closed) {
		clock_gettime(CLOCK_REALTIME, &utc);
		clock_gettime(CLOCK_MONOTONIC, &mono);
		json_decref(end);
		end = when(&utc, &mono);
	}
	return json_pack(
		"{s:i, s:s, s:s, s:s, s:s, s:o, s:o, s:o, s:o, s:o, s:o, s:s, s:o, s:{s:s, s:s}, "
		"s:s, s:o, s:o}",
		"format", 1, "folder", l->folder, "kind", l->script_run ? "script" : "session",
		"name", l->script_run ? l->script_name : l->name, "version", aalr_cli_version_text(),
		"config", hashed_text(NULL, l->config_text), "script",
		l->script_run ? hashed_text(l->script_name, l->script_text) : json_null(), "rt",
		rt_report(l), "start", when(&l->start_utc, &l->start_mono), "end", end,
		"telemetry", telemetry(l), "backend", l->ops->name, "backend_note",
		l->backend_note[0] ? json_string(l->backend_note) : json_null(), "fsync",
		"telemetry.csv", "fdatasync every 4 MiB written (io_uring; pwrite: writeback started)",
		"close", "fdatasync of every file", "status", status, "reason", str_or_null(reason),
		"logging", json_pack("{s:s, s:s}", "state",
				     l->state == SUP_LOG_LOGGING ? "logging" : "stopped", "reason",
				     l->reason));
}

int sup_log__meta_write(struct sup_log *l, bool closed, const char *status, const char *reason)
{
	char tmp[PATH_MAX + 32], path[PATH_MAX + 32];
	json_t *meta = build(l, closed, status, reason);
	int fd, ret = 0;

	if (!meta)
		return -ENOMEM;
	snprintf(tmp, sizeof(tmp), "%s/.meta.json.tmp", l->dir);
	snprintf(path, sizeof(path), "%s/meta.json", l->dir);
	fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (fd < 0) {
		ret = -errno;
		goto out;
	}
	errno = 0;
	if (json_dumpfd(meta, fd, JSON_INDENT(2) | JSON_ENSURE_ASCII) < 0 ||
	    write(fd, "\n", 1) != 1)
		ret = errno ? -errno : -EIO;
	/* At close, the final record must be on disk before it replaces the
	 * first one. */
	if (!ret && closed && fdatasync(fd) < 0 && errno != EINVAL)
		ret = -errno;
	close(fd);
	if (!ret && rename(tmp, path) < 0)
		ret = -errno;
	if (ret)
		(void)unlink(tmp);
out:
	json_decref(meta);
	return ret;
}

/* SPDX-License-Identifier: MIT */
/*
 * The reader thread and what it publishes. One 64-bit atomic word holds
 * the sample (time in ms since the reader's start, 38 bits; temperature +
 * 2^19 in mC, 20 bits; the status, 5 bits; a valid bit), so the RT side
 * loads it in one instruction and can never see a torn sample. A second
 * word says since when the current read has been outstanding, so the RT
 * side sees a hung read without waiting for it to return.
 *
 * Ownership: the handle is shared by the caller and the thread, each
 * holding one reference; whoever drops the last frees it. So a thread that
 * tsens_reader_stop() gave up on (stuck in a read in the kernel) still owns
 * valid memory when that read finally returns.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "aalr_err.h"
#include "aalr_time.h"
#include "tsens.h"

#define TEMP_BIAS (1 << 19) /* +-524 degC in 20 bits */
#define TEMP_BITS 20
#define MS_BITS 38
#define STATUS_BITS 5

_Static_assert(TSENS_STATUS_COUNT <= (1 << STATUS_BITS), "status field too small");
_Static_assert(1 + STATUS_BITS + TEMP_BITS + MS_BITS == 64, "sample word layout");

struct tsens_reader {
	struct tsens_config cfg;
	char root[128], w1_id[32];
	uint32_t period_ms;
	int64_t epoch_ns;        /* sample times are relative to this */
	int64_t timeout_ns;
	_Atomic uint64_t sample;
	_Atomic int64_t busy_since_ns; /* mono time the current read began; 0: idle */
	_Atomic uint64_t refused[TSENS_STATUS_COUNT];
	_Atomic uint64_t good;
	_Atomic int refs;

	/* Between the thread and tsens_reader_stop() only (never the RT side). */
	pthread_mutex_t lock;
	pthread_cond_t cond;
	bool stop, exited, orphaned;

	/* The thread's own. */
	uint32_t consecutive;
	enum tsens_status latched;
};

static _Atomic unsigned orphans;

static uint64_t pack(const struct tsens_reader *r, int64_t t_ns, int32_t mC, enum tsens_status st)
{
	uint64_t ms = (uint64_t)((t_ns - r->epoch_ns) / 1000000) & ((1ull << MS_BITS) - 1);
	uint64_t temp = (uint64_t)(mC + TEMP_BIAS) & ((1u << TEMP_BITS) - 1);

	return ms << (64 - MS_BITS) | temp << (1 + STATUS_BITS) | (uint64_t)st << 1 | 1u;
}

static enum tsens_status word_status(uint64_t w)
{
	return (enum tsens_status)((w >> 1) & ((1u << STATUS_BITS) - 1));
}

static enum tsens_status fault_of(enum tsens_status st)
{
	switch (st) {
	case TSENS_CRC_BAD:
		return TSENS_SENSOR_CRC;
	case TSENS_MISSING:
	case TSENS_ALL_ZERO:
		return TSENS_SENSOR_IO;
	case TSENS_NTC_OPEN:
		return TSENS_SENSOR_NTC_OPEN;
	case TSENS_NTC_SHORT:
		return TSENS_SENSOR_NTC_SHORT;
	case TSENS_TIMEOUT:
		return TSENS_SENSOR_TIMEOUT;
	default:
		return TSENS_SENSOR_INVALID;
	}
}

/* Count the attempt, latch a fault when it is due, and publish. Only the
 * thread writes the sample word, so it rewrites its own last one. */
static void account(struct tsens_reader *r, enum tsens_status st, int32_t mC, int64_t t_ns)
{
	uint64_t w = atomic_load_explicit(&r->sample, memory_order_relaxed);

	if (st == TSENS_OK) {
		atomic_fetch_add_explicit(&r->good, 1, memory_order_relaxed);
		r->consecutive = 0;
		if (r->latched == TSENS_OK)
			w = pack(r, t_ns, mC, TSENS_OK);
	} else {
		atomic_fetch_add_explicit(&r->refused[st], 1, memory_order_relaxed);
		r->consecutive++;
		if (r->latched == TSENS_OK &&
		    (st == TSENS_TIMEOUT || r->consecutive >= r->cfg.fault_after))
			r->latched = fault_of(st);
		/* Keep the last good value and time; only the status changes. */
		w = (w & ~((uint64_t)((1u << STATUS_BITS) - 1) << 1)) |
		    (uint64_t)(r->latched != TSENS_OK ? r->latched : st) << 1;
	}
	/* Release pairs with the acquire load in tsens_latest(). */
	atomic_store_explicit(&r->sample, w, memory_order_release);
}

static void reader_put(struct tsens_reader *r)
{
	/* acq_rel: the last one out sees every write the other made. */
	if (atomic_fetch_sub_explicit(&r->refs, 1, memory_order_acq_rel) == 1) {
		pthread_cond_destroy(&r->cond);
		pthread_mutex_destroy(&r->lock);
		free(r);
	}
}

static struct timespec ts_of(int64_t ns)
{
	return (struct timespec){.tv_sec = ns / 1000000000, .tv_nsec = ns % 1000000000};
}

static void *reader_main(void *arg)
{
	struct tsens_reader *r = arg;
	int64_t next = aalr_mono_ns();
	bool stop = false, orphaned;

	while (!stop) {
		int32_t mC = 0;
		int64_t start = aalr_mono_ns(), end;
		enum tsens_status st;

		/* Release pairs with the acquire in tsens_latest(). */
		atomic_store_explicit(&r->busy_since_ns, start, memory_order_release);
		st = tsens_read(&r->cfg, &mC);
		end = aalr_mono_ns();
		pthread_mutex_lock(&r->lock);
		stop = r->stop;
		pthread_mutex_unlock(&r->lock);
		if (stop)
			break; /* stopped while reading: nobody wants the result */
		if (!(end - start <= r->timeout_ns))
			st = TSENS_TIMEOUT;
		account(r, st, mC, end);
		/* After the sample, so a reader that sees idle also sees what
		 * the read published (and never a gap between "outstanding
		 * too long" and the latched timeout). */
		atomic_store_explicit(&r->busy_since_ns, 0, memory_order_release);

		/* Fixed rate; a read that took longer than a period does not
		 * cause a burst of catch-up reads. */
		next += (int64_t)r->period_ms * 1000000;
		if (next < aalr_mono_ns())
			next = aalr_mono_ns();
		pthread_mutex_lock(&r->lock);
		while (!r->stop) {
			struct timespec ts = ts_of(next);

			if (pthread_cond_timedwait(&r->cond, &r->lock, &ts) == ETIMEDOUT)
				break;
		}
		stop = r->stop;
		pthread_mutex_unlock(&r->lock);
	}

	pthread_mutex_lock(&r->lock);
	r->exited = true;
	orphaned = r->orphaned;
	pthread_cond_broadcast(&r->cond);
	pthread_mutex_unlock(&r->lock);
	reader_put(r);
	/* After the put, so a zero count means the memory is gone too. */
	if (orphaned)
		atomic_fetch_sub_explicit(&orphans, 1, memory_order_acq_rel);
	return NULL;
}

int tsens_reader_start(struct tsens_reader **out, const struct tsens_config *cfg,
		       uint32_t period_ms, char *err, size_t errlen)
{
	struct tsens_reader *r;
	pthread_condattr_t ca;
	pthread_attr_t ta;
	pthread_t thread;
	int ret;

	if (!out || !cfg || !cfg->root)
		return aalr_fail(err, errlen, -EINVAL, "tsens: no output or configuration");
	if (cfg->kind != TSENS_DS18B20 && cfg->kind != TSENS_NTC_IIO)
		return aalr_fail(err, errlen, -EINVAL, "tsens: unknown sensor kind %d",
				 (int)cfg->kind);
	if (cfg->kind == TSENS_DS18B20 && !cfg->w1_id)
		return aalr_fail(err, errlen, -EINVAL, "tsens: DS18B20 without a w1 id");
	if (!(period_ms >= 1 && period_ms <= 3600000))
		return aalr_fail(err, errlen, -EINVAL, "tsens: period %u ms not in [1, 3600000]",
				 period_ms);
	/* The sample word holds 20 bits of temperature. */
	if (!(cfg->min_mC >= -TEMP_BIAS + 1 && cfg->min_mC < cfg->max_mC &&
	      cfg->max_mC <= TEMP_BIAS - 1))
		return aalr_fail(err, errlen, -EINVAL,
				 "tsens: range [%d, %d] mC not ordered within +-%d mC",
				 (int)cfg->min_mC, (int)cfg->max_mC, TEMP_BIAS - 1);
	if (!(cfg->fault_after <= 10000))
		return aalr_fail(err, errlen, -EINVAL, "tsens: fault_after %u not in [0, 10000]",
				 cfg->fault_after);
	if (!(cfg->read_timeout_ms <= 600000))
		return aalr_fail(err, errlen, -EINVAL,
				 "tsens: read_timeout_ms %u not in [0, 600000]", cfg->read_timeout_ms);
	if (strlen(cfg->root) >= sizeof(r->root) ||
	    (cfg->w1_id && strlen(cfg->w1_id) >= sizeof(r->w1_id)))
		return aalr_fail(err, errlen, -ENAMETOOLONG, "tsens: root or w1 id too long");

	r = calloc(1, sizeof(*r));
	if (!r)
		return aalr_fail(err, errlen, -ENOMEM, "tsens: out of memory");
	/* Own copies of the strings: the caller's may not outlive the thread. */
	r->cfg = *cfg;
	strcpy(r->root, cfg->root);
	r->cfg.root = r->root;
	if (cfg->w1_id) {
		strcpy(r->w1_id, cfg->w1_id);
		r->cfg.w1_id = r->w1_id;
	}
	if (r->cfg.fault_after == 0)
		r->cfg.fault_after = TSENS_FAULT_AFTER_DEFAULT;
	if (r->cfg.read_timeout_ms == 0)
		r->cfg.read_timeout_ms = TSENS_READ_TIMEOUT_MS_DEFAULT;
	r->timeout_ns = (int64_t)r->cfg.read_timeout_ms * 1000000;
	r->period_ms = period_ms;
	r->epoch_ns = aalr_mono_ns();
	atomic_init(&r->sample, (uint64_t)TSENS_NO_SAMPLE << 1);
	atomic_init(&r->refs, 2);

	ret = -pthread_condattr_init(&ca);
	if (ret < 0)
		goto err_free;
	pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
	ret = -pthread_cond_init(&r->cond, &ca);
	pthread_condattr_destroy(&ca);
	if (ret < 0)
		goto err_free;
	ret = -pthread_mutex_init(&r->lock, NULL);
	if (ret < 0)
		goto err_cond;
	/* Detached: stop waits for the thread's own word, not a join, so it
	 * can give up on a thread stuck in the kernel. */
	ret = -pthread_attr_init(&ta);
	if (ret < 0)
		goto err_mutex;
	pthread_attr_setdetachstate(&ta, PTHREAD_CREATE_DETACHED);
	ret = -pthread_create(&thread, &ta, reader_main, r);
	pthread_attr_destroy(&ta);
	if (ret < 0)
		goto err_mutex;
	*out = r;
	return 0;

err_mutex:
	pthread_mutex_destroy(&r->lock);
err_cond:
	pthread_cond_destroy(&r->cond);
err_free:
	free(r);
	return aalr_fail(err, errlen, ret, "tsens: cannot start the reader thread: %s",
			 strerror(-ret));
}

void tsens_reader_stop(struct tsens_reader *r)
{
	struct timespec ts;

	if (!r)
		return;
	/* Time enough for a read that is not hung to end. */
	ts = ts_of(aalr_mono_ns() + r->timeout_ns);
	pthread_mutex_lock(&r->lock);
	r->stop = true;
	pthread_cond_broadcast(&r->cond);
	while (!r->exited)
		if (pthread_cond_timedwait(&r->cond, &r->lock, &ts) == ETIMEDOUT)
			break;
	if (!r->exited) {
		r->orphaned = true;
		atomic_fetch_add_explicit(&orphans, 1, memory_order_acq_rel);
	}
	pthread_mutex_unlock(&r->lock);
	reader_put(r);
}

unsigned tsens_reader_orphans(void)
{
	return atomic_load_explicit(&orphans, memory_order_acquire);
}

enum tsens_status tsens_latest(const struct tsens_reader *r, int32_t *temp_mC, int64_t *age_ns)
{
	/* The clock first: a read seen outstanding below was outstanding at
	 * @now too, so "too long" is never claimed for a read that ended in
	 * time. */
	int64_t now = aalr_mono_ns();
	/* Acquire pairs with the release stores in reader_main(). */
	int64_t busy = atomic_load_explicit(&r->busy_since_ns, memory_order_acquire);
	uint64_t w = atomic_load_explicit(&r->sample, memory_order_acquire);
	enum tsens_status st = word_status(w);

	if (!tsens_status_is_fault(st) && busy != 0 && !(now - busy <= r->timeout_ns))
		st = TSENS_SENSOR_TIMEOUT;
	if (w & 1u) {
		int64_t t_ms = (int64_t)(w >> (64 - MS_BITS));

		*temp_mC = (int32_t)((w >> (1 + STATUS_BITS)) & ((1u << TEMP_BITS) - 1)) - TEMP_BIAS;
		*age_ns = now - (r->epoch_ns + t_ms * 1000000);
	} else {
		*temp_mC = TSENS_NO_TEMP_MC;
		*age_ns = INT64_MAX;
		if (!tsens_status_is_fault(st))
			st = TSENS_NO_SAMPLE;
	}
	return st;
}

void tsens_reader_counts(const struct tsens_reader *r, uint64_t *counts, uint64_t *good)
{
	for (int i = 0; i < TSENS_STATUS_COUNT; i++)
		counts[i] = atomic_load_explicit(&r->refused[i], memory_order_relaxed);
	*good = atomic_load_explicit(&r->good, memory_order_relaxed);
}

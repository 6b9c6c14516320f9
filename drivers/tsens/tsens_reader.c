/* SPDX-License-Identifier: MIT */
/*
 * The reader thread and what it publishes. One 64-bit atomic word holds
 * the last good sample (time in ms since boot, 40 bits; temperature + 2^19
 * in mC, 20 bits; a valid bit), so the RT side loads it in one instruction
 * and can never see a torn sample.
 */
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "tsens.h"
#include "aalr_time.h"

#define TEMP_BIAS (1 << 19) /* +-524 degC in 20 bits */

struct tsens_reader {
	struct tsens_config cfg;
	char root[128], w1_id[32];
	uint32_t period_ms;
	pthread_t thread;
	_Atomic int stop;
	_Atomic uint64_t sample;
	_Atomic int last_status;
	_Atomic uint64_t refused[TSENS_STATUS_COUNT];
	_Atomic uint64_t good;
};

static uint64_t pack(int64_t t_ns, int32_t mC)
{
	uint64_t ms = (uint64_t)(t_ns / 1000000) & ((1ull << 40) - 1);
	uint64_t temp = (uint64_t)(mC + TEMP_BIAS) & 0xFFFFF;

	return ms << 24 | temp << 4 | 1u;
}

static void publish(struct tsens_reader *r, enum tsens_status st, int32_t mC)
{
	if (st == TSENS_OK) {
		/* Release pairs with the acquire load in tsens_latest(). */
		atomic_store_explicit(&r->sample, pack(aalr_mono_ns(), mC), memory_order_release);
		atomic_fetch_add_explicit(&r->good, 1, memory_order_relaxed);
	} else {
		atomic_fetch_add_explicit(&r->refused[st], 1, memory_order_relaxed);
	}
	atomic_store_explicit(&r->last_status, st, memory_order_release);
}

static void *reader_main(void *arg)
{
	struct tsens_reader *r = arg;
	int64_t next = aalr_mono_ns();

	while (!atomic_load_explicit(&r->stop, memory_order_acquire)) {
		struct timespec ts;
		int32_t mC = 0;
		enum tsens_status st = tsens_read(&r->cfg, &mC);

		publish(r, st, mC);
		/* Fixed rate; a read that took longer than a period does not
		 * cause a burst of catch-up reads. */
		next += (int64_t)r->period_ms * 1000000;
		if (next < aalr_mono_ns())
			next = aalr_mono_ns();
		ts.tv_sec = next / 1000000000;
		ts.tv_nsec = next % 1000000000;
		while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
			;
	}
	return NULL;
}

int tsens_reader_start(struct tsens_reader **out, const struct tsens_config *cfg,
		       uint32_t period_ms)
{
	struct tsens_reader *r;
	int ret;

	if (!out || !cfg || !cfg->root || period_ms == 0 ||
	    (cfg->kind == TSENS_DS18B20 && !cfg->w1_id) ||
	    (cfg->kind != TSENS_DS18B20 && cfg->kind != TSENS_NTC_IIO))
		return -EINVAL;
	r = calloc(1, sizeof(*r));
	if (!r)
		return -ENOMEM;
	/* Own copies of the strings: the caller's may not outlive the thread. */
	r->cfg = *cfg;
	snprintf(r->root, sizeof(r->root), "%s", cfg->root);
	r->cfg.root = r->root;
	if (cfg->w1_id) {
		snprintf(r->w1_id, sizeof(r->w1_id), "%s", cfg->w1_id);
		r->cfg.w1_id = r->w1_id;
	}
	r->period_ms = period_ms;
	atomic_init(&r->last_status, TSENS_NO_SAMPLE);
	ret = -pthread_create(&r->thread, NULL, reader_main, r);
	if (ret < 0) {
		free(r);
		return ret;
	}
	*out = r;
	return 0;
}

void tsens_reader_stop(struct tsens_reader *r)
{
	if (!r)
		return;
	atomic_store_explicit(&r->stop, 1, memory_order_release);
	pthread_join(r->thread, NULL);
	free(r);
}

enum tsens_status tsens_latest(const struct tsens_reader *r, int32_t *temp_mC, int64_t *age_ns)
{
	uint64_t w = atomic_load_explicit(&r->sample, memory_order_acquire);
	enum tsens_status st = atomic_load_explicit(&r->last_status, memory_order_acquire);

	if (w & 1u) {
		int64_t t_ms = (int64_t)(w >> 24);

		*temp_mC = (int32_t)((w >> 4) & 0xFFFFF) - TEMP_BIAS;
		*age_ns = aalr_mono_ns() - t_ms * 1000000;
	}
	return st;
}

void tsens_reader_counts(const struct tsens_reader *r, uint64_t *counts, uint64_t *good)
{
	for (int i = 0; i < TSENS_STATUS_COUNT; i++)
		counts[i] = atomic_load_explicit(&r->refused[i], memory_order_relaxed);
	*good = atomic_load_explicit(&r->good, memory_order_relaxed);
}

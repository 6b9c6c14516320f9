/* SPDX-License-Identifier: MIT */
/* Seqlock status block: single-threaded contract, and concurrent writer and
 * readers that must never see a torn record (also run under TSan). */
#include <errno.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sched.h>
#include <time.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "aalr_status.h"

#define WORDS 32 /* 256-byte payload */

struct payload {
	uint64_t w[WORDS];
};

static void fill(struct payload *p, uint64_t gen)
{
	for (int i = 0; i < WORDS; i++)
		p->w[i] = gen * 0x100000001ull + (uint64_t)i;
}

/* 0 when @p is the complete payload of some generation, stored in *gen. */
static int consistent(const struct payload *p, uint64_t *gen)
{
	uint64_t g = p->w[0] / 0x100000001ull;
	struct payload want;

	fill(&want, g);
	*gen = g;
	return memcmp(&want, p, sizeof(want)) != 0;
}

static void *alloc_block(size_t *size)
{
	*size = aalr_status_footprint(sizeof(struct payload));
	assert_true(*size > 0);
	return aligned_alloc(64, (*size + 63) / 64 * 64);
}

static void footprint_and_init_reject_bad_sizes(void **state)
{
	size_t size;
	void *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_footprint(0), 0);
	assert_int_equal(aalr_status_footprint(12), 0);
	assert_int_equal(aalr_status_footprint(AALR_STATUS_MAX_PAYLOAD + 8), 0);
	assert_int_equal(aalr_status_init(mem, size - 8, sizeof(struct payload)), -ENOSPC);
	assert_int_equal(aalr_status_init((char *)mem + 8, size, sizeof(struct payload)),
			 -EINVAL);
	free(mem);
}

static void attach_refuses_other_blocks(void **state)
{
	struct aalr_status st;
	size_t size;
	uint64_t *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(struct payload)), 0);
	assert_int_equal(aalr_status_attach(&st, mem, size, 128), -EMSGSIZE);
	assert_int_equal(aalr_status_attach(&st, mem, size - 8, 0), -EMSGSIZE);
	mem[1] += 1; /* version */
	assert_int_equal(aalr_status_attach(&st, mem, size, 0), -EPROTONOSUPPORT);
	mem[1] -= 1;
	mem[0] ^= 0xff; /* magic */
	assert_int_equal(aalr_status_attach(&st, mem, size, 0), -EBADMSG);
	mem[0] ^= 0xff;
	assert_int_equal(aalr_status_attach(&st, mem, size, sizeof(struct payload)), 0);
	free(mem);
}

static void read_before_any_write_returns_enodata(void **state)
{
	struct aalr_status st;
	struct payload out;
	size_t size;
	void *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(out)), 0);
	assert_int_equal(aalr_status_attach(&st, mem, size, sizeof(out)), 0);
	assert_int_equal(aalr_status_read(&st, &out, 0, NULL), -ENODATA);
	free(mem);
}

static void read_returns_the_latest_write_and_its_generation(void **state)
{
	struct aalr_status w, r;
	struct payload in, out;
	uint64_t gen = 0, g;
	size_t size;
	void *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&w, mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&r, mem, size, sizeof(in)), 0);
	for (uint64_t i = 1; i <= 3; i++) {
		fill(&in, i * 10);
		aalr_status_write(&w, &in);
	}
	assert_int_equal(aalr_status_read(&r, &out, 1, &gen), 0);
	assert_int_equal(gen, 3);
	assert_int_equal(consistent(&out, &g), 0);
	assert_int_equal(g, 30);
	free(mem);
}

/* The RT thread publishes every cycle: write (and read) touch only the block. */
static void write_and_read_never_allocate(void **state)
{
	struct aalr_status w, r;
	struct payload in, out;
	uint64_t gen = 0;
	size_t size;
	void *mem = alloc_block(&size);
	int bad = 0;

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&w, mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&r, mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (uint64_t i = 1; i <= 10000; i++) {
		fill(&in, i);
		aalr_status_write(&w, &in);
		bad += aalr_status_read(&r, &out, 1, &gen) != 0 || gen != i;
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(bad, 0);
	free(mem);
}

/* A writer that died between its two sequence updates leaves it odd. */
static void writer_dead_mid_write_gives_eagain_not_garbage(void **state)
{
	struct aalr_status w;
	struct payload in, out;
	size_t size;
	uint64_t *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&w, mem, size, sizeof(in)), 0);
	fill(&in, 1);
	aalr_status_write(&w, &in);
	mem[64 / 8] += 1; /* the sequence word: odd */
	assert_int_equal(aalr_status_read(&w, &out, 50, NULL), -EAGAIN);
	/* The next write recovers: the sequence is even again. */
	fill(&in, 2);
	aalr_status_write(&w, &in);
	assert_int_equal(aalr_status_read(&w, &out, 1, NULL), 0);
	assert_int_equal(out.w[0], in.w[0]);
	free(mem);
}

static void changed_header_is_refused(void **state)
{
	struct aalr_status w;
	struct payload out;
	size_t size;
	uint32_t *mem = alloc_block(&size);

	(void)state;
	assert_int_equal(aalr_status_init(mem, size, sizeof(out)), 0);
	assert_int_equal(aalr_status_attach(&w, mem, size, sizeof(out)), 0);
	mem[3] = 4096; /* payload_size */
	assert_int_equal(aalr_status_read(&w, &out, 1, NULL), -EBADMSG);
	free(mem);
}

static uint64_t now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec;
}

#define WRITES 200000u
#define READERS 3
#define MIN_READS 1000u

struct race {
	void *mem;
	size_t size;
	_Atomic int done;
	_Atomic int started;
	_Atomic uint64_t reads[READERS];
	uint64_t torn[READERS];
	uint64_t backwards[READERS];
	uint64_t busy[READERS];
};

struct reader_arg {
	struct race *race;
	int id;
};

static void *reader(void *arg)
{
	struct reader_arg *a = arg;
	struct race *race = a->race;
	struct aalr_status st;
	struct payload out;
	uint64_t last = 0, gen, g;

	if (aalr_status_attach(&st, race->mem, race->size, sizeof(out)) != 0) {
		race->torn[a->id] = UINT64_MAX;
		atomic_fetch_add(&race->started, 1);
		return NULL;
	}
	atomic_fetch_add(&race->started, 1);
	while (!atomic_load_explicit(&race->done, memory_order_acquire)) {
		int ret = aalr_status_read(&st, &out, 0, &gen);

		if (ret == -EAGAIN || ret == -ENODATA) {
			race->busy[a->id]++;
			continue;
		}
		atomic_fetch_add_explicit(&race->reads[a->id], 1, memory_order_relaxed);
		if (ret != 0 || consistent(&out, &g) != 0 || g != gen)
			race->torn[a->id]++;
		if (gen < last)
			race->backwards[a->id]++;
		last = gen;
	}
	return NULL;
}

static void concurrent_readers_never_see_a_torn_record(void **state)
{
	struct race race = {0};
	struct reader_arg args[READERS];
	pthread_t th[READERS];
	struct aalr_status w;
	struct payload in;
	uint64_t reads = 0;

	(void)state;
	race.mem = alloc_block(&race.size);
	assert_int_equal(aalr_status_init(race.mem, race.size, sizeof(in)), 0);
	assert_int_equal(aalr_status_attach(&w, race.mem, race.size, sizeof(in)), 0);
	for (int i = 0; i < READERS; i++) {
		args[i] = (struct reader_arg){&race, i};
		assert_int_equal(pthread_create(&th[i], NULL, reader, &args[i]), 0);
	}
	/*
	 * The writer waits until every reader runs, then writes at least WRITES
	 * records and on until each reader has completed MIN_READS reads while
	 * writes were going on (on a loaded 2-core machine a reader may not be
	 * scheduled at all during a fixed burst). 30 s is the give-up bound.
	 */
	while (atomic_load(&race.started) < READERS)
		sched_yield();
	uint64_t t0 = now_s();
	for (uint64_t g = 1;; g++) {
		fill(&in, g);
		aalr_status_write(&w, &in);
		if (g >= WRITES && (g & 1023) == 0) {
			int all = 1;

			for (int i = 0; i < READERS; i++)
				all &= atomic_load_explicit(&race.reads[i], memory_order_relaxed) >= MIN_READS;
			if (all || now_s() - t0 > 30)
				break;
		}
	}
	atomic_store_explicit(&race.done, 1, memory_order_release);
	for (int i = 0; i < READERS; i++) {
		pthread_join(th[i], NULL);
		assert_int_equal(race.torn[i], 0);
		assert_int_equal(race.backwards[i], 0);
		assert_true(race.reads[i] >= MIN_READS);
		reads += race.reads[i];
	}
	assert_true(reads >= READERS * MIN_READS);
	free(race.mem);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(footprint_and_init_reject_bad_sizes),
		cmocka_unit_test(attach_refuses_other_blocks),
		cmocka_unit_test(read_before_any_write_returns_enodata),
		cmocka_unit_test(read_returns_the_latest_write_and_its_generation),
		cmocka_unit_test(writer_dead_mid_write_gives_eagain_not_garbage),
		cmocka_unit_test(changed_header_is_refused),
		cmocka_unit_test(concurrent_readers_never_see_a_torn_record),
		cmocka_unit_test(write_and_read_never_allocate),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

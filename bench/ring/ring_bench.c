/* SPDX-License-Identifier: MIT */
/*
 * aalr-ringbench: the aalr SPSC ring against Concurrency Kit's ck_ring, same
 * workload, same invocation, runs interleaved so that both see the same
 * machine.
 *
 * Throughput: a producer streams sequenced records to a consumer pinned to
 * another CPU; neither loses one (the producer waits for space); the best of
 * --runs runs, in records per second. Latency: ping-pong over two rings,
 * one-way = round trip / 2, percentiles over the samples of all runs.
 * ipc "thread": both sides are threads of this process; "shm": the producer
 * (or the echoing side) is a forked process that attaches the aalr segment
 * by name and maps it at its own address.
 *
 * Both rings are used through their single-record operations with the
 * record size a compile-time constant per case: ck_ring through its typed
 * interface (CK_RING_PROTOTYPE), aalr with sizeof(record) as its programs
 * call it; both fast paths inline.
 */
#include <ck_ring.h>
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cpu.h"
#include "aalr_ring.h"
#include "aalr_shm.h"

enum { REGION_CTL = 1, REGION_A = 2, REGION_B = 3 };

#define AALR_BENCH_MAX_WORDS (256 / 8)
enum impl { IMPL_AALR, IMPL_CK, IMPL_AALR_BATCH };
enum ipc { IPC_THREAD, IPC_SHM };

static const char *impl_name[] = {"aalr", "ck", "aalr-batch"};
static const char *ipc_name[] = {"thread", "shm"};

struct opts {
	unsigned runs;
	uint64_t records;
	uint64_t samples;
	int cpu_a, cpu_b;
	uint64_t poll_ns;    /* throughput: wait before polling again */
	bool json;
	bool quick;
	unsigned ipc_mask;   /* bit per enum ipc */
	unsigned mode_mask;  /* 1 throughput, 2 latency */
	uint32_t only_size;  /* 0: all */
	uint32_t only_cap;   /* 0: all */
};

/* In the segment: the start line and the case both sides run. */
struct ctl {
	_Atomic uint32_t ready;
	_Atomic uint32_t go;
	uint32_t impl, size, capacity, latency;
	uint64_t count;
	uint64_t poll_ns;
	_Atomic uint64_t errors;
};

/* One side's view of the case: the two ring regions in its own mapping. */
struct side {
	struct ctl *ctl;
	void *a, *b;
	size_t a_size, b_size;
	int cpu;
};

static void on_watchdog(int sig)
{
	static const char msg[] = "aalr-ringbench: a run took over 120 s: stuck, giving up\n";

	(void)sig;
	(void)!write(2, msg, sizeof(msg) - 1);
	_exit(1);
}

static uint64_t now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/*
 * What a side does when the ring is empty (consumer) or full (producer); the
 * same policy for both implementations in every case.
 *
 * Latency runs poll flat out (@poll_ns 0: one pause and try again): a
 * latency-minded side cannot wait. Throughput runs "slip" (FastForward's
 * temporal slipping, Giacomoni et al., PPoPP 2008): poll every @poll_ns
 * until a batch of records (consumer) or of free slots (producer) is there,
 * or 32 polls have passed. A side that takes each record the moment it
 * lands runs right behind the other one, and its accesses (and the
 * prefetchers behind them) take away the cache lines the other side is
 * about to write: each record then costs cache-line transfers both ways.
 * @level is the ring's fill level (consumer) or free space (producer).
 */
static void wait_for(uint64_t poll_ns, int (*level)(void *), void *ring, int batch)
{
	uint64_t t0, t;

	aalr_cpu_relax();
	if (poll_ns == 0)
		return;
	t0 = now_ns();
	do {
		t = now_ns();
		while (now_ns() - t < poll_ns)
			aalr_cpu_relax();
	} while (level(ring) < batch && now_ns() - t0 < 32 * poll_ns);
}

static int aalr_ready(void *ring)
{
	return aalr_ring_count(ring);
}

static int aalr_free(void *ring)
{
	return aalr_ring_space(ring);
}

static int ck_ready(void *ring)
{
	return (int)ck_ring_size(ring);
}

static int ck_free(void *ring)
{
	return (int)(ck_ring_capacity(ring) - 1 - ck_ring_size(ring));
}

/* Records (or free slots) a throughput side waits for: 64, at most cap/4. */
static int slip_batch(uint32_t capacity)
{
	return capacity / 4 < 64 ? (int)(capacity / 4) : 64;
}

static void pin(int cpu)
{
	cpu_set_t set;

	CPU_ZERO(&set);
	CPU_SET(cpu, &set);
	if (sched_setaffinity(0, sizeof(set), &set) != 0) {
		fprintf(stderr, "aalr-ringbench: cannot pin to CPU %d: %s\n", cpu,
			strerror(errno));
		exit(1);
	}
}

/* ---- aalr: single-record calls, record size a constant per case ---- */

static void aalr_attach_or_die(struct aalr_ring *r, void *mem, size_t size,
			       enum aalr_ring_role role)
{
	if (aalr_ring_attach(r, mem, size, role, 0, 0) != 0) {
		fprintf(stderr, "aalr-ringbench: ring attach failed\n");
		exit(1);
	}
}

/*
 * Lossless producer: wait for space (aalr_ring_space() counts no drop),
 * then push. @avail is the free space last seen.
 */
#define AALR_PUSH_WAIT(r, rec, avail, poll_ns, batch)                           \
	do {                                                                    \
		while ((avail) <= 0) {                                          \
			(avail) = aalr_ring_space(r);                           \
			if ((avail) <= 0)                                       \
				wait_for((poll_ns), aalr_free, (r), (batch));   \
		}                                                               \
		(void)aalr_ring_push((r), &(rec), sizeof(rec));                 \
		(avail)--;                                                      \
	} while (0)

#define AALR_POP_WAIT(r, out, poll_ns, batch)                                   \
	do {                                                                    \
		while (aalr_ring_pop((r), &(out), sizeof(out)) != 0)            \
			wait_for((poll_ns), aalr_ready, (r), (batch));          \
	} while (0)

#define AALR_CASE(N)                                                            \
	struct arec##N {                                                        \
		uint64_t w[(N) / 8];                                            \
	};                                                                      \
	static void aalr_produce_##N(struct side *s, uint64_t n, uint64_t poll) \
	{                                                                       \
		struct arec##N rec = {{0}};                                     \
		struct aalr_ring r;                                             \
		int avail = 0, batch = slip_batch(s->ctl->capacity);            \
		aalr_attach_or_die(&r, s->a, s->a_size, AALR_RING_PRODUCER);    \
		for (uint64_t i = 0; i < n; i++) {                              \
			rec.w[0] = i;                                           \
			AALR_PUSH_WAIT(&r, rec, avail, poll, batch);            \
		}                                                               \
	}                                                                       \
	static uint64_t aalr_consume_##N(struct side *s, uint64_t n, uint64_t poll) \
	{                                                                       \
		struct arec##N out;                                             \
		struct aalr_ring r;                                             \
		uint64_t errors = 0;                                            \
		int batch = slip_batch(s->ctl->capacity);                       \
		aalr_attach_or_die(&r, s->a, s->a_size, AALR_RING_CONSUMER);    \
		for (uint64_t i = 0; i < n; i++) {                              \
			AALR_POP_WAIT(&r, out, poll, batch);                    \
			errors += out.w[0] != i;                                \
		}                                                               \
		return errors;                                                  \
	}                                                                       \
	static uint64_t aalr_ping_##N(struct side *s, uint64_t n, uint64_t *rtt) \
	{                                                                       \
		struct arec##N rec = {{0}}, out;                                \
		struct aalr_ring fwd, back;                                     \
		uint64_t errors = 0;                                            \
		int avail = 0;                                                  \
		aalr_attach_or_die(&fwd, s->a, s->a_size, AALR_RING_PRODUCER);  \
		aalr_attach_or_die(&back, s->b, s->b_size, AALR_RING_CONSUMER); \
		for (uint64_t i = 0; i < n; i++) {                              \
			uint64_t t0 = now_ns();                                 \
			rec.w[0] = i;                                           \
			AALR_PUSH_WAIT(&fwd, rec, avail, 0, 1);                 \
			AALR_POP_WAIT(&back, out, 0, 1);                        \
			rtt[i] = now_ns() - t0;                                 \
			errors += out.w[0] != i;                                \
		}                                                               \
		return errors;                                                  \
	}                                                                       \
	static void aalr_echo_##N(struct side *s, uint64_t n)                   \
	{                                                                       \
		struct arec##N rec;                                             \
		struct aalr_ring fwd, back;                                     \
		int avail = 0;                                                  \
		aalr_attach_or_die(&fwd, s->a, s->a_size, AALR_RING_CONSUMER);  \
		aalr_attach_or_die(&back, s->b, s->b_size, AALR_RING_PRODUCER); \
		for (uint64_t i = 0; i < n; i++) {                              \
			AALR_POP_WAIT(&fwd, rec, 0, 1);                         \
			AALR_PUSH_WAIT(&back, rec, avail, 0, 1);                \
		}                                                               \
	}

AALR_CASE(16)
AALR_CASE(64)
AALR_CASE(256)

struct aalr_fns {
	uint32_t size;
	void (*produce)(struct side *s, uint64_t n, uint64_t poll_ns);
	uint64_t (*consume)(struct side *s, uint64_t n, uint64_t poll_ns);
	uint64_t (*ping)(struct side *s, uint64_t n, uint64_t *rtt);
	void (*echo)(struct side *s, uint64_t n);
};

static const struct aalr_fns aalr_table[] = {
	{16, aalr_produce_16, aalr_consume_16, aalr_ping_16, aalr_echo_16},
	{64, aalr_produce_64, aalr_consume_64, aalr_ping_64, aalr_echo_64},
	{256, aalr_produce_256, aalr_consume_256, aalr_ping_256, aalr_echo_256},
};

static const struct aalr_fns *aalr_for(uint32_t size)
{
	for (size_t i = 0; i < sizeof(aalr_table) / sizeof(aalr_table[0]); i++)
		if (aalr_table[i].size == size)
			return &aalr_table[i];
	return NULL;
}

/*
 * aalr-batch: the same stream through push_n/pop_n, up to BATCH records per
 * call and one index publication per call: how aalr's own logger drains
 * telemetry. Throughput only; ck_ring has no batch operations.
 */
#define BATCH 32

static void aalrb_produce(struct side *s, uint64_t n, uint64_t poll)
{
	static _Thread_local uint64_t buf[BATCH * AALR_BENCH_MAX_WORDS];
	uint32_t size = s->ctl->size, words = size / 8;
	int batch = slip_batch(s->ctl->capacity);
	struct aalr_ring r;

	aalr_attach_or_die(&r, s->a, s->a_size, AALR_RING_PRODUCER);
	for (uint64_t i = 0; i < n;) {
		uint32_t k = n - i < BATCH ? (uint32_t)(n - i) : BATCH;
		int space;

		while ((space = aalr_ring_space(&r)) <= 0)
			wait_for(poll, aalr_free, &r, batch);
		if (k > (uint32_t)space)
			k = (uint32_t)space;
		for (uint32_t j = 0; j < k; j++)
			buf[j * words] = i + j;
		(void)aalr_ring_push_n(&r, buf, k, size);
		i += k;
	}
}

static uint64_t aalrb_consume(struct side *s, uint64_t n, uint64_t poll)
{
	static _Thread_local uint64_t buf[BATCH * AALR_BENCH_MAX_WORDS];
	uint32_t size = s->ctl->size, words = size / 8;
	int batch = slip_batch(s->ctl->capacity);
	uint64_t errors = 0;
	struct aalr_ring r;

	aalr_attach_or_die(&r, s->a, s->a_size, AALR_RING_CONSUMER);
	for (uint64_t i = 0; i < n;) {
		int got = aalr_ring_pop_n(&r, buf, BATCH, size);

		if (got <= 0) {
			wait_for(poll, aalr_ready, &r, batch);
			continue;
		}
		for (int j = 0; j < got; j++)
			errors += buf[(uint32_t)j * words] != i + (uint64_t)j;
		i += (uint64_t)got;
	}
	return errors;
}

/* ---- ck_ring: typed interface, one instance per record size ---- */

/* struct ck_ring at the region start, its buffer after it. */
#define CK_BUF_OFFSET 256

#define CK_CASE(N)                                                              \
	struct rec##N {                                                         \
		uint64_t w[(N) / 8];                                            \
	};                                                                      \
	CK_RING_PROTOTYPE(r##N, rec##N)                                         \
	static void ck_produce_##N(void *mem, uint64_t n, uint64_t poll)        \
	{                                                                       \
		struct rec##N *buf = (void *)((char *)mem + CK_BUF_OFFSET);     \
		struct rec##N rec = {{0}};                                      \
		int batch = slip_batch(ck_ring_capacity(mem));                  \
		for (uint64_t i = 0; i < n; i++) {                              \
			rec.w[0] = i;                                           \
			while (!ck_ring_enqueue_spsc_r##N(mem, buf, &rec))      \
				wait_for(poll, ck_free, mem, batch);            \
		}                                                               \
	}                                                                       \
	static uint64_t ck_consume_##N(void *mem, uint64_t n, uint64_t poll)    \
	{                                                                       \
		struct rec##N *buf = (void *)((char *)mem + CK_BUF_OFFSET);     \
		struct rec##N out;                                              \
		uint64_t errors = 0;                                            \
		int batch = slip_batch(ck_ring_capacity(mem));                  \
		for (uint64_t i = 0; i < n; i++) {                              \
			while (!ck_ring_dequeue_spsc_r##N(mem, buf, &out))      \
				wait_for(poll, ck_ready, mem, batch);           \
			errors += out.w[0] != i;                                \
		}                                                               \
		return errors;                                                  \
	}                                                                       \
	static uint64_t ck_ping_##N(void *a, void *b, uint64_t n, uint64_t *rtt) \
	{                                                                       \
		struct rec##N *fb = (void *)((char *)a + CK_BUF_OFFSET);        \
		struct rec##N *bb = (void *)((char *)b + CK_BUF_OFFSET);        \
		struct rec##N rec = {{0}}, out;                                 \
		uint64_t errors = 0;                                            \
		for (uint64_t i = 0; i < n; i++) {                              \
			uint64_t t0 = now_ns();                                 \
			rec.w[0] = i;                                           \
			while (!ck_ring_enqueue_spsc_r##N(a, fb, &rec))         \
				aalr_cpu_relax();                               \
			while (!ck_ring_dequeue_spsc_r##N(b, bb, &out))         \
				aalr_cpu_relax();                               \
			rtt[i] = now_ns() - t0;                                 \
			errors += out.w[0] != i;                                \
		}                                                               \
		return errors;                                                  \
	}                                                                       \
	static void ck_echo_##N(void *a, void *b, uint64_t n)                   \
	{                                                                       \
		struct rec##N *fb = (void *)((char *)a + CK_BUF_OFFSET);        \
		struct rec##N *bb = (void *)((char *)b + CK_BUF_OFFSET);        \
		struct rec##N rec;                                              \
		for (uint64_t i = 0; i < n; i++) {                              \
			while (!ck_ring_dequeue_spsc_r##N(a, fb, &rec))         \
				aalr_cpu_relax();                               \
			while (!ck_ring_enqueue_spsc_r##N(b, bb, &rec))         \
				aalr_cpu_relax();                               \
		}                                                               \
	}

CK_CASE(16)
CK_CASE(64)
CK_CASE(256)

struct ck_fns {
	uint32_t size;
	void (*produce)(void *mem, uint64_t n, uint64_t poll_ns);
	uint64_t (*consume)(void *mem, uint64_t n, uint64_t poll_ns);
	uint64_t (*ping)(void *a, void *b, uint64_t n, uint64_t *rtt);
	void (*echo)(void *a, void *b, uint64_t n);
};

static const struct ck_fns ck_table[] = {
	{16, ck_produce_16, ck_consume_16, ck_ping_16, ck_echo_16},
	{64, ck_produce_64, ck_consume_64, ck_ping_64, ck_echo_64},
	{256, ck_produce_256, ck_consume_256, ck_ping_256, ck_echo_256},
};

static const struct ck_fns *ck_for(uint32_t size)
{
	for (size_t i = 0; i < sizeof(ck_table) / sizeof(ck_table[0]); i++)
		if (ck_table[i].size == size)
			return &ck_table[i];
	return NULL;
}

static size_t ck_footprint(uint32_t capacity, uint32_t size)
{
	return CK_BUF_OFFSET + (size_t)capacity * size;
}

/* ---- the two sides of a case ---- */

static void ring_format(void *mem, size_t size, enum impl impl, uint32_t capacity,
			uint32_t rec_size)
{
	if (impl == IMPL_CK) {
		ck_ring_init(mem, capacity);
		return;
	}
	struct aalr_ring_config cfg = {capacity, rec_size, 0};

	if (aalr_ring_init(mem, size, &cfg) != 0) {
		fprintf(stderr, "aalr-ringbench: ring init failed\n");
		exit(1);
	}
}

/* The producer (throughput) or echoing (latency) side. */
static void run_remote_side(struct side *s)
{
	struct ctl *c = s->ctl;

	pin(s->cpu);
	atomic_store_explicit(&c->ready, 1, memory_order_release);
	while (!atomic_load_explicit(&c->go, memory_order_acquire))
		aalr_cpu_relax();
	if (c->impl == IMPL_AALR_BATCH)
		aalrb_produce(s, c->count, c->poll_ns);
	else if (c->impl == IMPL_AALR && !c->latency)
		aalr_for(c->size)->produce(s, c->count, c->poll_ns);
	else if (c->impl == IMPL_AALR)
		aalr_for(c->size)->echo(s, c->count);
	else if (!c->latency)
		ck_for(c->size)->produce(s->a, c->count, c->poll_ns);
	else
		ck_for(c->size)->echo(s->a, s->b, c->count);
}

static void *remote_thread(void *arg)
{
	run_remote_side(arg);
	return NULL;
}

/* The consumer (throughput) or pinging (latency) side; returns errors. */
static uint64_t run_local_side(struct side *s, uint64_t *rtt)
{
	struct ctl *c = s->ctl;

	if (c->impl == IMPL_AALR_BATCH)
		return aalrb_consume(s, c->count, c->poll_ns);
	if (c->impl == IMPL_AALR && !c->latency)
		return aalr_for(c->size)->consume(s, c->count, c->poll_ns);
	if (c->impl == IMPL_AALR)
		return aalr_for(c->size)->ping(s, c->count, rtt);
	if (!c->latency)
		return ck_for(c->size)->consume(s->a, c->count, c->poll_ns);
	return ck_for(c->size)->ping(s->a, s->b, c->count, rtt);
}

struct bench {
	const struct opts *o;
	char name[64];
	struct aalr_shm_config cfg;
	struct aalr_shm_region_spec regions[3];
	struct aalr_shm *shm;
	struct side local;
};

static void bench_open(struct bench *b, uint32_t capacity, uint32_t size)
{
	char err[256];
	size_t ring = aalr_ring_footprint(capacity, size);

	if (ck_footprint(capacity, size) > ring)
		ring = ck_footprint(capacity, size);
	snprintf(b->name, sizeof(b->name), "/aalr-ringbench-%d", (int)getpid());
	b->regions[0] = (struct aalr_shm_region_spec){REGION_CTL, AALR_SHM_KIND_RAW,
						      sizeof(struct ctl)};
	b->regions[1] = (struct aalr_shm_region_spec){REGION_A, AALR_SHM_KIND_RING, ring};
	b->regions[2] = (struct aalr_shm_region_spec){REGION_B, AALR_SHM_KIND_RING, ring};
	b->cfg = (struct aalr_shm_config){.name = b->name, .regions = b->regions,
					  .n_regions = 3};
	if (aalr_shm_create(&b->shm, &b->cfg, err, sizeof(err)) != 0 || aalr_shm_publish(b->shm) != 0) {
		fprintf(stderr, "aalr-ringbench: %s\n", err);
		exit(1);
	}
}

static void side_from(struct side *s, struct aalr_shm *shm, int cpu)
{
	s->ctl = aalr_shm_region(shm, REGION_CTL, NULL);
	s->a = aalr_shm_region(shm, REGION_A, &s->a_size);
	s->b = aalr_shm_region(shm, REGION_B, &s->b_size);
	s->cpu = cpu;
}

/* Child of an shm run: attach the segment by name, play the remote side. */
static void child_side(struct bench *b)
{
	char err[256];
	struct aalr_shm *shm;
	struct side s;

	if (aalr_shm_attach(&shm, &b->cfg, AALR_SHM_READ_WRITE, err, sizeof(err)) != 0) {
		fprintf(stderr, "aalr-ringbench child: %s\n", err);
		_exit(1);
	}
	side_from(&s, shm, b->o->cpu_b);
	run_remote_side(&s);
	_exit(0);
}

/* One run of one impl; returns elapsed ns of the local side. */
static uint64_t run_once(struct bench *b, enum ipc ipc, enum impl impl, uint32_t size,
			 uint32_t capacity, bool latency, uint64_t count, uint64_t *rtt)
{
	struct ctl *c = b->local.ctl;
	struct side remote = b->local;
	pthread_t th;
	pid_t pid = 0;
	uint64_t t0, t1, errors;
	int status;

	alarm(120);
	ring_format(b->local.a, b->local.a_size, impl, capacity, size);
	ring_format(b->local.b, b->local.b_size, impl, capacity, size);
	*c = (struct ctl){.impl = impl, .size = size, .capacity = capacity,
			  .latency = latency, .count = count,
			  .poll_ns = latency ? 0 : b->o->poll_ns};
	remote.cpu = b->o->cpu_b;
	if (ipc == IPC_THREAD) {
		if (pthread_create(&th, NULL, remote_thread, &remote) != 0)
			exit(1);
	} else {
		pid = fork();
		if (pid == 0)
			child_side(b);
	}
	while (!atomic_load_explicit(&c->ready, memory_order_acquire))
		aalr_cpu_relax();
	t0 = now_ns();
	atomic_store_explicit(&c->go, 1, memory_order_release);
	errors = run_local_side(&b->local, rtt);
	t1 = now_ns();
	if (ipc == IPC_THREAD)
		pthread_join(th, NULL);
	else if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) ||
		 WEXITSTATUS(status) != 0)
		errors++;
	alarm(0);
	if (errors) {
		fprintf(stderr, "aalr-ringbench: %s %s run delivered %" PRIu64
			" wrong records\n", impl_name[impl], ipc_name[ipc], errors);
		exit(1);
	}
	return t1 - t0;
}

/* ---- statistics and output ---- */

static int cmp_u64(const void *a, const void *b)
{
	uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;

	return x < y ? -1 : x > y;
}

struct lat {
	double p50, p99, max; /* one-way, ns */
};

static struct lat lat_of(uint64_t *rtt, uint64_t n)
{
	qsort(rtt, n, sizeof(*rtt), cmp_u64);
	return (struct lat){
		.p50 = rtt[n / 2] / 2.0,
		.p99 = rtt[(n * 99) / 100] / 2.0,
		.max = rtt[n - 1] / 2.0,
	};
}

static void print_json_tput(enum impl impl, enum ipc ipc, uint32_t size, uint32_t cap,
			    double rate, const struct opts *o)
{
	printf("{\"impl\":\"%s\",\"mode\":\"throughput\",\"ipc\":\"%s\",\"size\":%u,"
	       "\"capacity\":%u,\"msgs_per_s\":%.0f,\"runs\":%u,\"records\":%" PRIu64
	       ",\"poll_ns\":%" PRIu64 "}\n",
	       impl_name[impl], ipc_name[ipc], size, cap, rate, o->runs, o->records, o->poll_ns);
}

static void print_json_lat(enum impl impl, enum ipc ipc, uint32_t size, uint32_t cap,
			   struct lat l, uint64_t n)
{
	printf("{\"impl\":\"%s\",\"mode\":\"latency\",\"ipc\":\"%s\",\"size\":%u,"
	       "\"capacity\":%u,\"p50_ns\":%.1f,\"p99_ns\":%.1f,\"max_ns\":%.1f,"
	       "\"samples\":%" PRIu64 "}\n",
	       impl_name[impl], ipc_name[ipc], size, cap, l.p50, l.p99, l.max, n);
}

static void throughput_case(struct bench *b, enum ipc ipc, uint32_t size, uint32_t cap)
{
	const struct opts *o = b->o;
	double best[3] = {0, 0, 0};

	for (unsigned run = 0; run < o->runs; run++) {
		for (int impl = 0; impl < 3; impl++) {
			uint64_t ns = run_once(b, ipc, impl, size, cap, false, o->records, NULL);
			double rate = o->records * 1e9 / (double)ns;

			if (rate > best[impl])
				best[impl] = rate;
		}
	}
	if (o->json) {
		print_json_tput(IMPL_AALR, ipc, size, cap, best[0], o);
		print_json_tput(IMPL_CK, ipc, size, cap, best[1], o);
		print_json_tput(IMPL_AALR_BATCH, ipc, size, cap, best[2], o);
	} else {
		printf("%-10s %-6s %5u %6u  %10.2f M/s %10.2f M/s %7.2f   batch %8.2f M/s %6.2f\n",
		       "throughput", ipc_name[ipc], size, cap, best[0] / 1e6, best[1] / 1e6,
		       best[0] / best[1], best[2] / 1e6, best[2] / best[1]);
	}
	fflush(stdout);
}

static void latency_case(struct bench *b, enum ipc ipc, uint32_t size, uint32_t cap)
{
	const struct opts *o = b->o;
	uint64_t per_run = o->samples / o->runs, n = per_run * o->runs;
	uint64_t *rtt[2] = {malloc(n * sizeof(uint64_t)), malloc(n * sizeof(uint64_t))};
	struct lat l[2];

	if (!rtt[0] || !rtt[1])
		exit(1);
	for (unsigned run = 0; run < o->runs; run++)
		for (int impl = 0; impl < 2; impl++)
			run_once(b, ipc, impl, size, cap, true, per_run, rtt[impl] + run * per_run);
	l[0] = lat_of(rtt[0], n);
	l[1] = lat_of(rtt[1], n);
	if (o->json) {
		print_json_lat(IMPL_AALR, ipc, size, cap, l[0], n);
		print_json_lat(IMPL_CK, ipc, size, cap, l[1], n);
	} else {
		printf("%-10s %-6s %5u %6u  p50 %6.0f ns p50 %6.0f ns %7.2f   p99 %6.0f/%-6.0f"
		       " %5.2f   max %7.0f/%-7.0f\n",
		       "latency", ipc_name[ipc], size, cap, l[0].p50, l[1].p50, l[0].p50 / l[1].p50,
		       l[0].p99, l[1].p99, l[0].p99 / l[1].p99, l[0].max, l[1].max);
	}
	fflush(stdout);
	free(rtt[0]);
	free(rtt[1]);
}

static void print_context(const struct opts *o)
{
	struct utsname u;
	char model[128] = "unknown", line[256];
	FILE *f = fopen("/proc/cpuinfo", "r");

	while (f && fgets(line, sizeof(line), f)) {
		if (strncmp(line, "model name", 10) == 0) {
			char *p = strchr(line, ':');

			p = p ? p + 2 : line;
			p[strcspn(p, "\n")] = '\0';
			p[sizeof(model) - 1 < strlen(p) ? sizeof(model) - 1 : strlen(p)] = '\0';
			memcpy(model, p, strlen(p) + 1);
			break;
		}
	}
	if (f)
		fclose(f);
	uname(&u);
	printf("aalr-ringbench: %s %s, %s; %ld CPUs online; producer/echo on CPU %d, "
	       "consumer/ping on CPU %d\n",
	       u.sysname, u.release, model, sysconf(_SC_NPROCESSORS_ONLN), o->cpu_b, o->cpu_a);
	printf("throughput: best of %u runs of %" PRIu64 " records; a side that finds the "
	       "ring empty/full %s;\nlatency: one-way = round trip / 2 over %" PRIu64
	       " samples, polling flat out; runs of aalr and ck interleaved\n\n",
	       o->runs, o->records,
	       o->poll_ns ? "polls every --poll-ns until 64 records/slots are there (slip)"
			  : "polls flat out (--poll-ns 0)",
	       o->samples);
	printf("%-10s %-6s %5s %6s  %14s %14s %7s   %-20s %s\n", "mode", "ipc", "size", "cap",
	       "aalr", "ck", "aalr/ck", "aalr-batch", "batch/ck");
}

static void usage(FILE *out)
{
	fprintf(out,
		"usage: aalr-ringbench [--json] [--runs N] [--records N] [--samples N]\n"
		"                      [--cpus A,B] [--quick] [--ipc I] [--mode M]\n"
		"                      [--size S] [--capacity C] [--poll-ns N]\n"
		"  --json        one JSON object per line and case, nothing else\n"
		"  --runs N      runs per case, aalr and ck interleaved (default 5)\n"
		"  --records N   records per throughput run (default 2000000)\n"
		"  --samples N   latency round trips per impl and case (default 100000)\n"
		"  --cpus A,B    consumer/ping on A, producer/echo on B (default 0,1)\n"
		"  --poll-ns N   throughput runs: a side that finds the ring empty/full\n"
		"                polls every N ns until 64 records/slots are there\n"
		"                (default 1000; 0: polls flat out, no slip)\n"
		"  --quick       small counts: a smoke test, not a measurement\n"
		"  --ipc thread|shm, --mode throughput|latency, --size 16|64|256,\n"
		"  --capacity 1024|65536   run only the matching cases\n");
}

static int parse(int argc, char **argv, struct opts *o)
{
	static const struct option lo[] = {
		{"json", no_argument, NULL, 'j'},     {"runs", required_argument, NULL, 'r'},
		{"records", required_argument, NULL, 'n'},
		{"samples", required_argument, NULL, 's'},
		{"cpus", required_argument, NULL, 'c'}, {"quick", no_argument, NULL, 'q'},
		{"ipc", required_argument, NULL, 'i'},
		{"poll-ns", required_argument, NULL, 'p'},
		{"mode", required_argument, NULL, 'm'},
		{"size", required_argument, NULL, 'z'},
		{"capacity", required_argument, NULL, 'k'},
		{"help", no_argument, NULL, 'h'},     {NULL, 0, NULL, 0},
	};
	int ch;

	*o = (struct opts){.runs = 5, .records = 2000000, .samples = 100000, .cpu_a = 0,
			   .cpu_b = 1, .ipc_mask = 3, .mode_mask = 3, .poll_ns = 1000};
	while ((ch = getopt_long(argc, argv, "", lo, NULL)) != -1) {
		switch (ch) {
		case 'j': o->json = true; break;
		case 'r': o->runs = (unsigned)strtoul(optarg, NULL, 10); break;
		case 'n': o->records = strtoull(optarg, NULL, 10); break;
		case 's': o->samples = strtoull(optarg, NULL, 10); break;
		case 'q': o->quick = true; break;
		case 'p': o->poll_ns = strtoull(optarg, NULL, 10); break;
		case 'i':
			o->ipc_mask = !strcmp(optarg, "thread") ? 1 : !strcmp(optarg, "shm") ? 2 : 0;
			if (!o->ipc_mask) {
				fprintf(stderr, "aalr-ringbench: --ipc wants thread or shm\n");
				return -1;
			}
			break;
		case 'm':
			o->mode_mask = !strcmp(optarg, "throughput") ? 1
				       : !strcmp(optarg, "latency")  ? 2
								     : 0;
			if (!o->mode_mask) {
				fprintf(stderr, "aalr-ringbench: --mode wants throughput or latency\n");
				return -1;
			}
			break;
		case 'z':
			o->only_size = (uint32_t)strtoul(optarg, NULL, 10);
			if (!ck_for(o->only_size)) {
				fprintf(stderr, "aalr-ringbench: --size wants 16, 64 or 256\n");
				return -1;
			}
			break;
		case 'k':
			o->only_cap = (uint32_t)strtoul(optarg, NULL, 10);
			if (o->only_cap != 1024 && o->only_cap != 65536) {
				fprintf(stderr, "aalr-ringbench: --capacity wants 1024 or 65536\n");
				return -1;
			}
			break;
		case 'c':
			if (sscanf(optarg, "%d,%d", &o->cpu_a, &o->cpu_b) != 2) {
				fprintf(stderr, "aalr-ringbench: --cpus wants A,B\n");
				return -1;
			}
			break;
		case 'h': usage(stdout); exit(0);
		default: usage(stderr); return -1;
		}
	}
	if (sysconf(_SC_NPROCESSORS_ONLN) < 2 && o->cpu_b == 1)
		o->cpu_b = 0; /* one CPU: both sides on it (the figures then mean little) */
	if (o->quick) {
		o->runs = 2;
		o->records = 100000;
		o->samples = 2000;
	}
	if (o->runs == 0 || o->records == 0 || o->samples < o->runs || optind != argc) {
		usage(stderr);
		return -1;
	}
	return 0;
}

int main(int argc, char **argv)
{
	static const uint32_t sizes[] = {16, 64, 256}, caps[] = {1024, 65536};
	struct opts o;
	struct bench b = {0};

	if (parse(argc, argv, &o) != 0)
		return 2;
	b.o = &o;
	signal(SIGALRM, on_watchdog);
	if (!o.json)
		print_context(&o);
	pin(o.cpu_a);
	for (int ipc = 0; ipc < 2; ipc++) {
		for (size_t si = 0; si < 3; si++) {
			for (size_t ci = 0; ci < 2; ci++) {
				if (!(o.ipc_mask & (1u << ipc)) ||
				    (o.only_size && o.only_size != sizes[si]) ||
				    (o.only_cap && o.only_cap != caps[ci]))
					continue;
				bench_open(&b, caps[ci], sizes[si]);
				side_from(&b.local, b.shm, o.cpu_a);
				if (o.mode_mask & 1)
					throughput_case(&b, ipc, sizes[si], caps[ci]);
				if (o.mode_mask & 2)
					latency_case(&b, ipc, sizes[si], caps[ci]);
				aalr_shm_close(b.shm);
			}
		}
	}
	return 0;
}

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
#include <stdarg.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_cpu.h"
#include "aalr_err.h"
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
	FILE *json;          /* JSON Lines, or NULL */
	bool table;          /* the table on stdout (not when the JSON goes there) */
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

/*
 * The segment's path under /dev/shm, fixed at start (the name carries our
 * pid), so that a signal handler can unlink it with one async-signal-safe
 * call whether or not a case has it open right now: an interrupted run must
 * not leave /dev/shm/aalr-ringbench-PID behind. Only the process that
 * creates segments (segment_owner) unlinks; a forked peer never does.
 */
static char segment_path[96];
static pid_t segment_owner;

static void segment_unlink(void)
{
	if (segment_path[0] && getpid() == segment_owner)
		(void)unlink(segment_path);
}

/* SIGTERM/SIGINT/SIGHUP: remove the segment, then die of the same signal
 * (SA_RESETHAND restored the default action, SA_NODEFER lets it land here). */
static void on_stop(int sig)
{
	segment_unlink();
	raise(sig);
}

static void on_watchdog(int sig)
{
	static const char msg[] = ": a run took over 120 s: stuck, giving up\n";
	const char *name = aalr_cli_name();

	(void)sig;
	segment_unlink();
	(void)!write(2, name, strlen(name));
	(void)!write(2, msg, sizeof(msg) - 1);
	_exit(1);
}

/* A runtime failure in either side: one line, exit 1; a forked peer leaves
 * with _exit, so that it neither flushes the parent's stdio buffers nor
 * runs its exit handlers. */
static void die(const char *fmt, ...) __attribute__((format(printf, 1, 2), noreturn));
static void die(const char *fmt, ...)
{
	char line[256];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(line, sizeof(line), fmt, ap);
	va_end(ap);
	fprintf(stderr, "%s: %s\n", aalr_cli_name(), line);
	if (getpid() != segment_owner)
		_exit(1);
	exit(1);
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
	if (sched_setaffinity(0, sizeof(set), &set) != 0)
		die("cannot pin to CPU %d: %s", cpu, strerror(errno));
}

/* ---- aalr: single-record calls, record size a constant per case ---- */

static void aalr_attach_or_die(struct aalr_ring *r, void *mem, size_t size,
			       enum aalr_ring_role role)
{
	int ret = aalr_ring_attach(r, mem, size, role, 0, 0);

	if (ret != 0)
		die("ring attach failed: %s", strerror(-ret));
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

	int ret = aalr_ring_init(mem, size, &cfg);

	if (ret != 0)
		die("ring init failed: %s", strerror(-ret));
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
	unsigned runs_done, runs_total; /* progress on a terminal */
};

static void bench_open(struct bench *b, uint32_t capacity, uint32_t size)
{
	char err[256];
	size_t ring = aalr_ring_footprint(capacity, size);

	if (ck_footprint(capacity, size) > ring)
		ring = ck_footprint(capacity, size);
	b->regions[0] = (struct aalr_shm_region_spec){REGION_CTL, AALR_SHM_KIND_RAW,
						      sizeof(struct ctl)};
	b->regions[1] = (struct aalr_shm_region_spec){REGION_A, AALR_SHM_KIND_RING, ring};
	b->regions[2] = (struct aalr_shm_region_spec){REGION_B, AALR_SHM_KIND_RING, ring};
	b->cfg = (struct aalr_shm_config){.name = b->name, .regions = b->regions,
					  .n_regions = 3};
	if (aalr_shm_create(&b->shm, &b->cfg, err, sizeof(err)) != 0)
		die("%s", err);
	if (aalr_shm_publish(b->shm) != 0)
		die("publish %s failed", b->name);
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

	/* Die with the parent, which may be killed; a terminal's ^C reaches
	 * us too, and then we just go (only the parent cleans up). */
	signal(SIGTERM, SIG_DFL);
	signal(SIGINT, SIG_DFL);
	signal(SIGHUP, SIG_DFL);
	if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != segment_owner)
		_exit(1);
	if (aalr_shm_attach(&shm, &b->cfg, AALR_SHM_READ_WRITE, err, sizeof(err)) != 0)
		die("peer: %s", err);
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
		int ret = pthread_create(&th, NULL, remote_thread, &remote);

		if (ret != 0)
			die("cannot start the peer thread: %s", strerror(ret));
	} else {
		pid = fork();
		if (pid < 0)
			die("cannot fork the peer: %s", strerror(errno));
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
	if (errors)
		die("%s %s run delivered %" PRIu64 " wrong records", impl_name[impl],
		    ipc_name[ipc], errors);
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

static void print_json_tput(FILE *f, enum impl impl, enum ipc ipc, uint32_t size, uint32_t cap,
			    double rate, const struct opts *o)
{
	fprintf(f, "{\"impl\":\"%s\",\"mode\":\"throughput\",\"ipc\":\"%s\",\"size\":%u,"
		"\"capacity\":%u,\"msgs_per_s\":%.0f,\"runs\":%u,\"records\":%" PRIu64
		",\"poll_ns\":%" PRIu64 "}\n",
		impl_name[impl], ipc_name[ipc], size, cap, rate, o->runs, o->records, o->poll_ns);
}

static void print_json_lat(FILE *f, enum impl impl, enum ipc ipc, uint32_t size, uint32_t cap,
			   struct lat l, uint64_t n, const struct opts *o)
{
	fprintf(f, "{\"impl\":\"%s\",\"mode\":\"latency\",\"ipc\":\"%s\",\"size\":%u,"
		"\"capacity\":%u,\"p50_ns\":%.1f,\"p99_ns\":%.1f,\"max_ns\":%.1f,"
		"\"samples\":%" PRIu64 ",\"runs\":%u}\n",
		impl_name[impl], ipc_name[ipc], size, cap, l.p50, l.p99, l.max, n, o->runs);
}

/* One format per row kind, shared by its header line and its rows. */
#define TPUT_HEAD "%-10s %-6s %5s %6s  %11s %11s %7s  %11s %8s\n"
#define TPUT_ROW "%-10s %-6s %5u %6u  %11.2f %11.2f %7.2f  %11.2f %8.2f\n"
#define LAT_HEAD "%-10s %-6s %5s %6s  %11s %11s %7s  %11s %11s %7s  %11s %11s\n"
#define LAT_ROW "%-10s %-6s %5u %6u  %11.0f %11.0f %7.2f  %11.0f %11.0f %7.2f  %11.0f %11.0f\n"

static void progress_run(struct bench *b, const char *mode, enum ipc ipc, uint32_t size,
			 uint32_t cap, enum impl impl)
{
	b->runs_done++;
	aalr_cli_progress("run %u/%u: %s %s, %u B, capacity %u, %s", b->runs_done,
			  b->runs_total, mode, ipc_name[ipc], size, cap, impl_name[impl]);
}

static void throughput_case(struct bench *b, enum ipc ipc, uint32_t size, uint32_t cap)
{
	const struct opts *o = b->o;
	double best[3] = {0, 0, 0};

	for (unsigned run = 0; run < o->runs; run++) {
		for (int impl = 0; impl < 3; impl++) {
			uint64_t ns;
			double rate;

			progress_run(b, "throughput", ipc, size, cap, impl);
			ns = run_once(b, ipc, impl, size, cap, false, o->records, NULL);
			rate = o->records * 1e9 / (double)(ns ? ns : 1);
			if (rate > best[impl])
				best[impl] = rate;
		}
	}
	aalr_cli_progress_end();
	if (o->json) {
		print_json_tput(o->json, IMPL_AALR, ipc, size, cap, best[0], o);
		print_json_tput(o->json, IMPL_CK, ipc, size, cap, best[1], o);
		print_json_tput(o->json, IMPL_AALR_BATCH, ipc, size, cap, best[2], o);
	}
	if (o->table)
		printf(TPUT_ROW, "throughput", ipc_name[ipc], size, cap, best[0] / 1e6,
		       best[1] / 1e6, best[0] / best[1], best[2] / 1e6, best[2] / best[1]);
}

static void latency_case(struct bench *b, enum ipc ipc, uint32_t size, uint32_t cap)
{
	const struct opts *o = b->o;
	uint64_t per_run = o->samples / o->runs, n = per_run * o->runs;
	uint64_t *rtt[2] = {malloc(n * sizeof(uint64_t)), malloc(n * sizeof(uint64_t))};
	struct lat l[2];

	if (!rtt[0] || !rtt[1])
		die("out of memory for %" PRIu64 " latency samples", n);
	for (unsigned run = 0; run < o->runs; run++) {
		for (int impl = 0; impl < 2; impl++) {
			progress_run(b, "latency", ipc, size, cap, impl);
			run_once(b, ipc, impl, size, cap, true, per_run, rtt[impl] + run * per_run);
		}
	}
	aalr_cli_progress_end();
	l[0] = lat_of(rtt[0], n);
	l[1] = lat_of(rtt[1], n);
	if (o->json) {
		print_json_lat(o->json, IMPL_AALR, ipc, size, cap, l[0], n, o);
		print_json_lat(o->json, IMPL_CK, ipc, size, cap, l[1], n, o);
	}
	if (o->table)
		printf(LAT_ROW, "latency", ipc_name[ipc], size, cap, l[0].p50, l[1].p50,
		       l[0].p50 / l[1].p50, l[0].p99, l[1].p99, l[0].p99 / l[1].p99, l[0].max,
		       l[1].max);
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
			snprintf(model, sizeof(model), "%.*s", (int)sizeof(model) - 1, p);
			break;
		}
	}
	if (f)
		fclose(f);
	uname(&u);
	printf("%s: %s %s, %s; %ld CPUs online; producer/echo on CPU %d, "
	       "consumer/ping on CPU %d\n",
	       aalr_cli_name(), u.sysname, u.release, model, sysconf(_SC_NPROCESSORS_ONLN),
	       o->cpu_b, o->cpu_a);
	printf("throughput: best of %u runs of %" PRIu64 " records; a side that finds the "
	       "ring empty/full %s;\nlatency: one-way = round trip / 2 over %" PRIu64
	       " samples in %u runs, polling flat out; runs of aalr and ck interleaved\n\n",
	       o->runs, o->records,
	       o->poll_ns ? "polls every --poll-ns until 64 records/slots are there (slip)"
			  : "polls flat out (--poll-ns 0)",
	       o->samples / o->runs * o->runs, o->runs);
	if (o->mode_mask & 1)
		printf(TPUT_HEAD, "throughput", "ipc", "size", "cap", "aalr M/s", "ck M/s",
		       "aalr/ck", "batch M/s", "batch/ck");
	if (o->mode_mask & 2)
		printf(LAT_HEAD, "latency", "ipc", "size", "cap", "aalr p50 ns", "ck p50 ns",
		       "aalr/ck", "aalr p99 ns", "ck p99 ns", "aalr/ck", "aalr max ns",
		       "ck max ns");
}

/* ---- the command line ---- */

static const struct aalr_cli_doc doc = {
	.summary = "the aalr SPSC ring against Concurrency Kit's ck_ring, throughput and "
		   "latency, runs interleaved",
	.usage = "[OPTIONS]",
	.options =
		"      --json [PATH]   JSON Lines (one object per implementation and case) to\n"
		"                      PATH; - or no PATH: to stdout instead of the table\n"
		"                      (default: the table only)\n"
		"      --runs N        runs per case, aalr and ck interleaved, in [1, 1000]\n"
		"                      (default 5; --quick 2)\n"
		"      --records N     records per throughput run, in [1, 100000000]\n"
		"                      (default 2000000; --quick 100000)\n"
		"      --samples N     latency round trips per implementation and case, over all\n"
		"                      runs (split evenly, the remainder dropped), in\n"
		"                      [1, 10000000] and at least --runs (default 100000;\n"
		"                      --quick 2000); 16 bytes of memory each\n"
		"      --cpus A,B      consumer/ping side on CPU A, producer/echo side on CPU B,\n"
		"                      CPUs this process may use (default: its first two, 0,1 on\n"
		"                      most machines; both sides on one if it has only one)\n"
		"      --poll-ns N     throughput runs: a side that finds the ring empty/full\n"
		"                      polls every N ns until 64 records/slots are there, at most\n"
		"                      32 times, in [0, 100000] ns (default 1000; 0: polls flat\n"
		"                      out, no slip)\n"
		"      --quick         small counts, a smoke test and not a measurement: runs 2,\n"
		"                      records 100000, samples 2000; an explicit --runs, --records\n"
		"                      or --samples wins, before or after it\n"
		"      --ipc WHICH     thread: only the in-process cases (two threads); shm: only\n"
		"                      those with a forked peer over shared memory (default both)\n"
		"      --mode WHICH    throughput or latency: only those cases (default both)\n"
		"      --size BYTES    16, 64 or 256: only that record size (default all three)\n"
		"      --capacity N    1024 or 65536: only that ring capacity, in records (default\n"
		"                      both)\n",
	.example = "  aalr-ringbench --quick\n"
		   "  aalr-ringbench --ipc shm --size 64 --json ring.jsonl\n"
		   "  aalr-ringbench --mode latency --cpus 2,3 --runs 3\n",
	.notes = "Output: a header (the machine, the CPUs, the counts), then one row per case\n"
		 "and mode. Throughput rows: the best run's records per second of aalr and ck\n"
		 "(M/s), aalr/ck, aalr through push_n/pop_n batches of 32 (batch) and\n"
		 "batch/ck; higher is better. Latency rows: one-way = round trip / 2 over all\n"
		 "samples, p50, p99 and max of aalr and ck in ns, and aalr/ck; lower is\n"
		 "better. --json writes JSON Lines, not one object: {\"impl\", \"mode\", \"ipc\",\n"
		 "\"size\", \"capacity\", then \"msgs_per_s\", \"runs\", \"records\", \"poll_ns\"\n"
		 "(throughput) or \"p50_ns\", \"p99_ns\", \"max_ns\", \"samples\", \"runs\"\n"
		 "(latency)}. Every record is checked on arrival; a wrong one fails the run\n"
		 "(exit 1), as does a run that takes over 120 s. Progress goes to stderr when\n"
		 "it is a terminal. SIGINT/SIGTERM/SIGHUP remove the shared-memory segment\n"
		 "(/dev/shm/aalr-ringbench-PID) before the program dies of the signal.\n",
};

/* Which of the counts the command line set: --quick fills only the others. */
struct given {
	bool runs, records, samples, cpus;
};

/* The first two CPUs this process may use (the same one twice if it has one). */
static void default_cpus(struct opts *o)
{
	cpu_set_t set;
	int found = 0, cpu[2] = {0, 0};

	CPU_ZERO(&set);
	if (sched_getaffinity(0, sizeof(set), &set) == 0)
		for (int c = 0; c < CPU_SETSIZE && found < 2; c++)
			if (CPU_ISSET(c, &set))
				cpu[found++] = c;
	o->cpu_a = cpu[0];
	o->cpu_b = found == 2 ? cpu[1] : cpu[0];
}

static int parse_cpus(const char *text, struct opts *o, char *err, size_t len)
{
	const char *comma = strchr(text, ',');
	char first[32];
	int64_t a, b;

	if (!comma || (size_t)(comma - text) >= sizeof(first))
		return aalr_fail(err, len, -EINVAL, "--cpus %s: want two CPUs A,B", text);
	memcpy(first, text, (size_t)(comma - text));
	first[comma - text] = '\0';
	if (aalr_cli_parse_i64("--cpus", first, 0, CPU_SETSIZE - 1, &a, err, len) ||
	    aalr_cli_parse_i64("--cpus", comma + 1, 0, CPU_SETSIZE - 1, &b, err, len))
		return -EINVAL;
	if (aalr_cli_check_cpu("--cpus", (long)a, err, len) ||
	    aalr_cli_check_cpu("--cpus", (long)b, err, len))
		return -EINVAL;
	o->cpu_a = (int)a;
	o->cpu_b = (int)b;
	return 0;
}

/* One of a few sizes: "--size 32: want 16, 64 or 256". */
static int parse_one_of(const char *flag, const char *text, const uint32_t *allowed, size_t n,
			const char *want, uint32_t *out)
{
	char err[128];
	uint64_t v;

	if (aalr_cli_parse_u64(flag, text, 0, UINT32_MAX, &v, err, sizeof(err)) == 0)
		for (size_t i = 0; i < n; i++)
			if (v == allowed[i]) {
				*out = (uint32_t)v;
				return 0;
			}
	return aalr_cli_usage("%s %s: want %s", flag, text, want);
}

static int parse_count(const char *flag, const char *text, uint64_t hi, uint64_t *out)
{
	char err[128];

	if (aalr_cli_parse_u64(flag, text, 1, hi, out, err, sizeof(err)) != 0)
		return aalr_cli_usage("%s", err);
	return 0;
}

/*
 * Fills @o from the command line, @json_path with --json's PATH ("-" for
 * stdout). -1: go on; otherwise the exit code (0 after --help/--version, 2
 * on a usage error, reported).
 */
static int parse(int argc, char **argv, struct opts *o, const char **json_path)
{
	static const uint32_t sizes[] = {16, 64, 256}, caps[] = {1024, 65536};
	static const struct option lo[] = {
		{"json", optional_argument, NULL, 'j'},
		{"runs", required_argument, NULL, 'r'},
		{"records", required_argument, NULL, 'n'},
		{"samples", required_argument, NULL, 's'},
		{"cpus", required_argument, NULL, 'c'},
		{"quick", no_argument, NULL, 'q'},
		{"ipc", required_argument, NULL, 'i'},
		{"poll-ns", required_argument, NULL, 'p'},
		{"mode", required_argument, NULL, 'm'},
		{"size", required_argument, NULL, 'z'},
		{"capacity", required_argument, NULL, 'k'},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	struct given given = {0};
	bool quick = false;
	uint64_t v;
	char err[256];
	int ch;

	*o = (struct opts){.runs = 5, .records = 2000000, .samples = 100000, .ipc_mask = 3,
			   .mode_mask = 3, .poll_ns = 1000};
	*json_path = NULL;
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'j':
			/* --json PATH as well as --json=PATH: a following word that
			 * is not an option is the path (this program has no
			 * operands). */
			*json_path = optarg ? optarg : "-";
			if (!optarg && optind < argc &&
			    (argv[optind][0] != '-' || strcmp(argv[optind], "-") == 0))
				*json_path = argv[optind++];
			break;
		case 'r':
			if (parse_count("--runs", optarg, 1000, &v))
				return 2;
			o->runs = (unsigned)v;
			given.runs = true;
			break;
		case 'n':
			if (parse_count("--records", optarg, 100000000, &o->records))
				return 2;
			given.records = true;
			break;
		case 's':
			if (parse_count("--samples", optarg, 10000000, &o->samples))
				return 2;
			given.samples = true;
			break;
		case 'q': quick = true; break;
		case 'p':
			if (aalr_cli_parse_u64("--poll-ns", optarg, 0, 100000, &o->poll_ns, err,
					       sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'i':
			o->ipc_mask = !strcmp(optarg, "thread") ? 1 : !strcmp(optarg, "shm") ? 2 : 0;
			if (!o->ipc_mask)
				return aalr_cli_usage("--ipc %s: want thread or shm", optarg);
			break;
		case 'm':
			o->mode_mask = !strcmp(optarg, "throughput") ? 1
				       : !strcmp(optarg, "latency")  ? 2
								     : 0;
			if (!o->mode_mask)
				return aalr_cli_usage("--mode %s: want throughput or latency",
						      optarg);
			break;
		case 'z':
			if (parse_one_of("--size", optarg, sizes, 3, "16, 64 or 256 (bytes)",
					 &o->only_size))
				return 2;
			break;
		case 'k':
			if (parse_one_of("--capacity", optarg, caps, 2, "1024 or 65536 (records)",
					 &o->only_cap))
				return 2;
			break;
		case 'c':
			if (parse_cpus(optarg, o, err, sizeof(err)))
				return aalr_cli_usage("%s", err);
			given.cpus = true;
			break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (!given.cpus)
		default_cpus(o);
	if (quick) {
		if (!given.runs)
			o->runs = 2;
		if (!given.records)
			o->records = 100000;
		if (!given.samples)
			o->samples = 2000;
	}
	if (o->samples < o->runs)
		return aalr_cli_usage("--samples %" PRIu64 " with --runs %u: want at least one "
				      "round trip per run", o->samples, o->runs);
	return -1;
}

static void handle_stop_signals(void)
{
	struct sigaction sa = {.sa_handler = on_stop, .sa_flags = SA_RESETHAND | SA_NODEFER};
	static const int sigs[] = {SIGTERM, SIGINT, SIGHUP};

	sigemptyset(&sa.sa_mask);
	for (size_t i = 0; i < sizeof(sigs) / sizeof(sigs[0]); i++)
		sigaction(sigs[i], &sa, NULL);
	signal(SIGALRM, on_watchdog);
}

static bool selected(const struct opts *o, int ipc, uint32_t size, uint32_t cap)
{
	return (o->ipc_mask & (1u << ipc)) && (!o->only_size || o->only_size == size) &&
	       (!o->only_cap || o->only_cap == cap);
}

int main(int argc, char **argv)
{
	static const uint32_t sizes[] = {16, 64, 256}, caps[] = {1024, 65536};
	unsigned per_case;
	const char *json_path;
	struct opts o;
	struct bench b = {0};
	char err[256];
	int rc, ret;

	aalr_cli_begin(argv[0]);
	rc = parse(argc, argv, &o, &json_path);
	if (rc >= 0)
		return rc;
	if (json_path && aalr_cli_open_out("--json", json_path, &o.json, err, sizeof(err)))
		return aalr_cli_usage("%s", err);
	o.table = o.json != stdout;
	b.o = &o;
	segment_owner = getpid();
	snprintf(b.name, sizeof(b.name), "/aalr-ringbench-%d", (int)segment_owner);
	snprintf(segment_path, sizeof(segment_path), "/dev/shm%s", b.name);
	atexit(segment_unlink);
	handle_stop_signals();
	if (o.table)
		print_context(&o);
	pin(o.cpu_a);
	per_case = ((o.mode_mask & 1) ? 3 : 0) + ((o.mode_mask & 2) ? 2 : 0);
	for (int ipc = 0; ipc < 2; ipc++)
		for (size_t si = 0; si < 3; si++)
			for (size_t ci = 0; ci < 2; ci++)
				b.runs_total += selected(&o, ipc, sizes[si], caps[ci]) ? per_case * o.runs : 0;
	for (int ipc = 0; ipc < 2; ipc++) {
		for (size_t si = 0; si < 3; si++) {
			for (size_t ci = 0; ci < 2; ci++) {
				if (!selected(&o, ipc, sizes[si], caps[ci]))
					continue;
				bench_open(&b, caps[ci], sizes[si]);
				side_from(&b.local, b.shm, o.cpu_a);
				if (o.mode_mask & 1)
					throughput_case(&b, ipc, sizes[si], caps[ci]);
				if (o.mode_mask & 2)
					latency_case(&b, ipc, sizes[si], caps[ci]);
				aalr_shm_close(b.shm);
				b.shm = NULL;
			}
		}
	}
	ret = aalr_cli_close_out(o.json);
	if (ret)
		return aalr_cli_fail("--json %s: write failed: %s", json_path, strerror(-ret));
	ret = o.json == stdout ? 0 : aalr_cli_close_out(stdout);
	if (ret)
		return aalr_cli_fail("stdout: write failed: %s", strerror(-ret));
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * aalr-logbench: how fast supervisor/logger drains a telemetry ring into a
 * run folder, io_uring against pwrite.
 *
 * A producer thread fills a real POSIX shared-memory ring (shm_open, the
 * ABI's telemetry record and capacity) as fast as the ring has room, never
 * dropping; the main thread runs the logger as the supervisor will, from
 * an epoll loop (its fd, and a 1 ms bound for the ring, which has no fd).
 * Timed from the first record pushed to the last one written (in the page
 * cache: the logger's release point), then the close (fdatasync) apart;
 * with the logger thread's own CPU time. --rate-hz paces the producer at
 * RT's rate instead, for the logger's CPU share (and, with aalr-jitter
 * beside it, its effect on RT's wake latency).
 * The goal is 10x the RT rate: 5000 records/s at 500 Hz.
 */
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_time.h"
#include "sup_logger.h"

#define GOAL_RECORDS_S 5000.0
#define TEL_SIZE ((uint32_t)sizeof(struct aalr_abi_telemetry))

struct producer {
	struct aalr_ring ring;
	uint64_t n;
	double rate_hz;   /* 0: as fast as the ring has room */
	int64_t t0_ns;
	int ret;
};

struct result {
	const char *backend;
	double drain_s, close_s, cpu_s; /* cpu_s: the logger thread's own */
	uint64_t records, bytes, lost;
};

static void fill(struct aalr_abi_telemetry *t, uint64_t seq)
{
	memset(t, 0, sizeof(*t));
	t->seq = seq;
	t->t_mono_ns = (int64_t)seq * 2000000;
	t->wake_latency_ns = 10000 + (uint32_t)(seq % 5000);
	t->step_ns = 3000 + (uint32_t)(seq % 900);
	t->state = AALR_STATE_ROWING;
	t->phase_urad = (int32_t)(seq * 12566 % 6283185);
	t->strokes = (uint32_t)(seq / 500);
	for (unsigned i = 0; i < AALR_ABI_MAX_ARMS; i++) {
		t->arms[i] = (struct aalr_abi_arm_sample){
			.goal_mdeg = (int32_t)(seq * 37 % 120000) - 60000,
			.present_mdeg = (int32_t)(seq * 41 % 120000) - 60000,
			.velocity_mdeg_s = (int32_t)(seq * 53 % 400000) - 200000,
			.current_ma = (int32_t)(seq % 1500), .torque_on = 1, .reply_ok = 1};
	}
	for (unsigned i = 0; i < AALR_ABI_MAX_ZONES; i++)
		t->zones[i] = (struct aalr_abi_zone_sample){
			.temp_mc = 30000 + (int32_t)(seq % 20000), .target_mc = 45000,
			.duty_permille = (uint16_t)(seq % 1001), .heater_on = (uint8_t)(seq & 1),
			.sample_age_ms = (uint32_t)(seq % 200)};
}

static void *produce(void *arg)
{
	struct producer *p = arg;
	struct aalr_abi_telemetry batch[64];
	uint64_t seq = 1;

	while (seq <= p->n) {
		int space = aalr_ring_space(&p->ring);
		uint32_t k = space < 64 ? (uint32_t)(space > 0 ? space : 0) : 64;

		if (p->rate_hz > 0) {
			/* RT's pace: record @seq is due at t0 + seq / rate. */
			int64_t due = p->t0_ns + (int64_t)((double)seq * 1e9 / p->rate_hz);
			struct timespec ts = {due / 1000000000, due % 1000000000};

			clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
			k = k ? 1 : 0;
		}

		if (space < 0) {
			p->ret = space;
			return NULL;
		}
		if (k > p->n - seq + 1)
			k = (uint32_t)(p->n - seq + 1);
		if (!k) {
			sched_yield();
			continue;
		}
		for (uint32_t i = 0; i < k; i++)
			fill(&batch[i], seq + i);
		if (aalr_ring_push_n(&p->ring, batch, k, TEL_SIZE) != (int)k) {
			p->ret = -EAGAIN;
			return NULL;
		}
		seq += k;
	}
	return NULL;
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path);
}

/* A fresh shm ring; unlinked at once (the mapping stays). */
static void *ring_shm(size_t *size)
{
	struct aalr_ring_config cfg = {AALR_ABI_TELEMETRY_CAPACITY, TEL_SIZE, 0};
	char name[64];
	void *mem;
	int fd;

	*size = aalr_ring_footprint(cfg.capacity, cfg.record_size);
	snprintf(name, sizeof(name), "/aalr-logbench-%d", (int)getpid());
	fd = shm_open(name, O_CREAT | O_EXCL | O_RDWR | O_CLOEXEC, 0600);
	if (fd < 0)
		return NULL;
	shm_unlink(name);
	if (ftruncate(fd, (off_t)*size) < 0) {
		close(fd);
		return NULL;
	}
	mem = mmap(NULL, *size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
	close(fd);
	if (mem == MAP_FAILED || aalr_ring_init(mem, *size, &cfg) < 0)
		return NULL;
	return mem;
}

static double thread_cpu_s(void)
{
	struct timespec t;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
	return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static int run_one(enum sup_log_backend be, const char *runs, uint64_t n, double rate_hz,
		   uint32_t arms, uint32_t zones, struct result *r)
{
	double cpu0;
	struct sup_log_config c = {.runs_dir = runs, .name = "logbench", .n_arms = arms,
				   .n_zones = zones, .backend = be, .rt = {.cpu = -1}};
	struct producer p = {.n = n, .rate_hz = rate_hz};
	struct aalr_ring cons;
	struct sup_log_status st;
	struct sup_log *l;
	struct epoll_event ev = {.events = EPOLLIN};
	struct stat fst;
	char err[256], path[PATH_MAX + 32];
	size_t size;
	void *mem = ring_shm(&size);
	pthread_t th;
	int64_t t0, t1;
	int ep, ret = 0;

	if (!mem)
		return aalr_cli_fail("shm ring: %s", strerror(errno));
	if (aalr_ring_attach(&p.ring, mem, size, AALR_RING_PRODUCER, TEL_SIZE, 0) < 0 ||
	    aalr_ring_attach(&cons, mem, size, AALR_RING_CONSUMER, TEL_SIZE, 0) < 0) {
		munmap(mem, size);
		return aalr_cli_fail("shm ring: attach refused");
	}
	if (sup_log_open(&l, &c, &cons, err, sizeof(err)) < 0) {
		munmap(mem, size);
		return aalr_cli_fail("%s", err);
	}
	ep = epoll_create1(EPOLL_CLOEXEC);
	if (ep < 0 || epoll_ctl(ep, EPOLL_CTL_ADD, sup_log_fd(l), &ev) < 0) {
		ret = aalr_cli_fail("epoll: %s", strerror(errno));
		goto out;
	}
	t0 = aalr_mono_ns();
	p.t0_ns = t0;
	cpu0 = thread_cpu_s();
	if (pthread_create(&th, NULL, produce, &p) != 0) {
		ret = aalr_cli_fail("pthread_create failed");
		goto out;
	}
	for (;;) {
		struct epoll_event got;

		if (sup_log_service(l) < 0) {
			ret = aalr_cli_fail("the ring is corrupt");
			break;
		}
		sup_log_status(l, &st);
		if (st.records_written + st.records_lost >= n || st.state != SUP_LOG_LOGGING)
			break;
		/* Flat out, 1 ms: the ring fills faster than any fd says. Paced, a
		 * 100 Hz tick, as a supervisor's loop would have. */
		(void)epoll_wait(ep, &got, 1, rate_hz > 0 ? 10 : 1);
	}
	t1 = aalr_mono_ns();
	r->cpu_s = thread_cpu_s() - cpu0;
	pthread_join(th, NULL);
	if (!ret && p.ret)
		ret = aalr_cli_fail("producer: %s", strerror(-p.ret));
	if (!ret && st.state != SUP_LOG_LOGGING)
		ret = aalr_cli_fail("logging stopped: %s", st.reason);
	r->backend = st.backend;
	r->records = st.records_written;
	r->lost = st.records_lost + st.gap_records;
	r->drain_s = (double)(t1 - t0) * 1e-9;
	snprintf(path, sizeof(path), "%s/telemetry.csv", st.dir);
	r->bytes = stat(path, &fst) == 0 ? (uint64_t)fst.st_size : 0;
out:
	t0 = aalr_mono_ns();
	sup_log_close(l);
	r->close_s = (double)(aalr_mono_ns() - t0) * 1e-9;
	if (ep >= 0)
		close(ep);
	munmap(mem, size);
	return ret;
}

static const struct aalr_cli_doc doc = {
	.summary = "how fast supervisor/logger drains RT's telemetry ring to disk, io_uring vs "
		   "pwrite",
	.usage = "[--records N] [--rate-hz F] [--backend B] [--arms N] [--zones N] [--dir PATH] "
		 "[--quick] [--json]",
	.options = "      --records N     telemetry records per backend (count, in [1000, "
		   "100000000];\n"
		   "                      default 200000, 20000 with --quick)\n"
		   "      --rate-hz F     push at RT's pace, records/s (in [1, 1000000]), to see the\n"
		   "                      logger's CPU share at that rate (default: as fast as the\n"
		   "                      ring has room, the drain rate)\n"
		   "      --backend B     io_uring, pwrite or both (default both)\n"
		   "      --arms N        arms in each row (in [1, 4]; default 4)\n"
		   "      --zones N       zones in each row (in [0, 4]; default 4)\n"
		   "      --dir PATH      runs directory, kept afterwards (default: a fresh "
		   "directory\n"
		   "                      under $TMPDIR or /tmp, removed afterwards)\n"
		   "      --quick         a smoke run (its figures mean little)\n"
		   "      --json          one JSON object on stdout instead of the text (default: "
		   "text)\n",
	.example = "  aalr-logbench\n"
		   "  aalr-logbench --backend pwrite --records 1000000 --dir /var/tmp/runs\n"
		   "  aalr-logbench --rate-hz 500 --records 10000 --backend io_uring\n",
	.notes = "A producer thread fills a POSIX shm ring (32768 records of 208 bytes) as fast "
		 "as it has room;\n"
		 "the logger drains it from an epoll loop. drain: first record pushed to last "
		 "record written\n"
		 "(in the page cache); close: the final fdatasync and meta.json. The goal is "
		 "5000 records/s\n"
		 "(10x RT's 500 Hz). Exit 1 when a record is lost or logging stops.\n",
};

static void print_text(const struct result *r)
{
	double rate = (double)r->records / r->drain_s;

	printf("  %-8s %9" PRIu64 " records in %.3f s: %.0f records/s, %.1f MB/s (%.1fx the "
	       "goal), logger CPU %.3f s (%.2f us/record, %.1f%%), close %.3f s\n",
	       r->backend, r->records, r->drain_s, rate, (double)r->bytes / r->drain_s / 1e6,
	       rate / GOAL_RECORDS_S, r->cpu_s, r->cpu_s * 1e6 / (double)r->records,
	       100.0 * r->cpu_s / r->drain_s, r->close_s);
}

static void print_json(const struct result *r, int n, uint64_t records, uint32_t arms,
		       uint32_t zones)
{
	printf("{\"records\":%" PRIu64 ",\"arms\":%u,\"zones\":%u,\"goal_records_s\":%.0f,"
	       "\"backends\":[",
	       records, arms, zones, GOAL_RECORDS_S);
	for (int i = 0; i < n; i++)
		printf("%s{\"backend\":\"%s\",\"records\":%" PRIu64 ",\"bytes\":%" PRIu64
		       ",\"drain_s\":%.6f,\"records_s\":%.0f,\"mb_s\":%.2f,\"cpu_s\":%.6f,"
		       "\"close_s\":%.6f,\"lost\":%" PRIu64 "}",
		       i ? "," : "", r[i].backend, r[i].records, r[i].bytes, r[i].drain_s,
		       (double)r[i].records / r[i].drain_s,
		       (double)r[i].bytes / r[i].drain_s / 1e6, r[i].cpu_s, r[i].close_s, r[i].lost);
	printf("]}\n");
}

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"records", required_argument, NULL, 'n'}, {"backend", required_argument, NULL, 'b'},
		{"rate-hz", required_argument, NULL, 'r'},
		{"arms", required_argument, NULL, 'a'},    {"zones", required_argument, NULL, 'z'},
		{"dir", required_argument, NULL, 'd'},     {"quick", no_argument, NULL, 'q'},
		{"json", no_argument, NULL, 'j'},          {"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},       {NULL, 0, NULL, 0},
	};
	enum sup_log_backend bes[2] = {SUP_LOG_BACKEND_URING, SUP_LOG_BACKEND_PWRITE};
	struct result res[2];
	uint64_t records = 0, v;
	uint32_t arms = 4, zones = 4;
	double rate_hz = 0;
	int nbe = 2, ch, ret = 0;
	bool json = false, quick = false;
	const char *dir = NULL;
	char err[256], tmp[PATH_MAX];

	aalr_cli_begin(argv[0]);
	while ((ch = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
		switch (ch) {
		case 'n':
			if (aalr_cli_parse_u64("--records", optarg, 1000, 100000000, &records, err,
					       sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'r':
			if (aalr_cli_parse_double("--rate-hz", optarg, 1, 1000000, &rate_hz, err,
						  sizeof(err)))
				return aalr_cli_usage("%s", err);
			break;
		case 'b':
			if (strcmp(optarg, "io_uring") == 0) {
				nbe = 1;
			} else if (strcmp(optarg, "pwrite") == 0) {
				nbe = 1;
				bes[0] = SUP_LOG_BACKEND_PWRITE;
			} else if (strcmp(optarg, "both") != 0) {
				return aalr_cli_usage("--backend %s: want io_uring, pwrite or both",
						      optarg);
			}
			break;
		case 'a':
			if (aalr_cli_parse_u64("--arms", optarg, 1, AALR_ABI_MAX_ARMS, &v, err,
					       sizeof(err)))
				return aalr_cli_usage("%s", err);
			arms = (uint32_t)v;
			break;
		case 'z':
			if (aalr_cli_parse_u64("--zones", optarg, 0, AALR_ABI_MAX_ZONES, &v, err,
					       sizeof(err)))
				return aalr_cli_usage("%s", err);
			zones = (uint32_t)v;
			break;
		case 'd': dir = optarg; break;
		case 'q': quick = true; break;
		case 'j': json = true; break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	if (!records)
		records = quick ? 20000 : 200000;
	if (!dir) {
		const char *t = getenv("TMPDIR");

		snprintf(tmp, sizeof(tmp), "%s/aalr-logbench-XXXXXX", t && t[0] ? t : "/tmp");
		if (!mkdtemp(tmp))
			return aalr_cli_fail("%s: %s", tmp, strerror(errno));
	}
	if (!json)
		printf("aalr-logbench: %" PRIu64 " records of %u arms, %u zones per backend, %s\n",
		       records, arms, zones, rate_hz > 0 ? "paced" : "as fast as the ring has room");
	for (int i = 0; i < nbe && !ret; i++) {
		ret = run_one(bes[i], dir ? dir : tmp, records, rate_hz, arms, zones, &res[i]);
		if (!ret && res[i].lost)
			ret = aalr_cli_fail("%s: %" PRIu64 " records lost", res[i].backend,
					    res[i].lost);
		if (!ret && !json)
			print_text(&res[i]);
	}
	if (!dir)
		nftw(tmp, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
	if (ret)
		return ret;
	if (json)
		print_json(res, nbe, records, arms, zones);
	ch = aalr_cli_close_out(stdout);
	if (ch != 0)
		return aalr_cli_fail("stdout: %s", strerror(-ch));
	return 0;
}

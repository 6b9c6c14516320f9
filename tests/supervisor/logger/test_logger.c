/* SPDX-License-Identifier: MIT */
/*
 * The run log: folders and their files, exact rows, meta.json read back
 * with jansson, both write backends, gap accounting, ENOSPC and read-only
 * file systems (a private mount namespace), and kill -9 of a logger
 * process draining a shared ring, with a restarted one losing nothing.
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <inttypes.h>
#include <jansson.h>
#include <math.h>
#include <poll.h>
#include <sched.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/mount.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_reap.h"
#include "sup_logger.h"
#include "sup_script.h"

#define CAPACITY 4096u
#define TEL_SIZE ((uint32_t)sizeof(struct aalr_abi_telemetry))

struct fx {
	char root[64];     /* a fresh temporary directory */
	char runs[128];    /* root/runs */
	void *mem;         /* the ring, shared with children */
	size_t size;
	struct aalr_ring prod, cons;
};

static const enum sup_log_backend backends[] = {SUP_LOG_BACKEND_URING, SUP_LOG_BACKEND_PWRITE};

/* ---- fixture ------------------------------------------------------------- */

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
	(void)st;
	(void)flag;
	(void)ftw;
	return remove(path);
}

static int setup(void **state)
{
	struct fx *f = calloc(1, sizeof(*f));
	struct aalr_ring_config cfg = {CAPACITY, TEL_SIZE, 0};

	assert_non_null(f);
	snprintf(f->root, sizeof(f->root), "/tmp/aalr-logtest-XXXXXX");
	assert_non_null(mkdtemp(f->root));
	snprintf(f->runs, sizeof(f->runs), "%s/runs", f->root);
	f->size = aalr_ring_footprint(CAPACITY, TEL_SIZE);
	/* POSIX shared memory, as RT's ring lives in: a forked logger drains
	 * the same ring the test fills. Unlinked at once; the mapping stays. */
	char name[64];
	int fd;

	snprintf(name, sizeof(name), "/aalr-logtest-%d", (int)getpid());
	fd = shm_open(name, O_CREAT | O_EXCL | O_RDWR | O_CLOEXEC, 0600);
	assert_true(fd >= 0);
	shm_unlink(name);
	assert_int_equal(ftruncate(fd, (off_t)f->size), 0);
	f->mem = mmap(NULL, f->size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
	close(fd);
	assert_true(f->mem != MAP_FAILED);
	assert_int_equal(aalr_ring_init(f->mem, f->size, &cfg), 0);
	assert_int_equal(aalr_ring_attach(&f->prod, f->mem, f->size, AALR_RING_PRODUCER,
					  TEL_SIZE, CAPACITY), 0);
	assert_int_equal(aalr_ring_attach(&f->cons, f->mem, f->size, AALR_RING_CONSUMER,
					  TEL_SIZE, CAPACITY), 0);
	*state = f;
	return 0;
}

static int teardown(void **state)
{
	struct fx *f = *state;

	nftw(f->root, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
	munmap(f->mem, f->size);
	free(f);
	return 0;
}

static struct sup_log_config config(const struct fx *f, enum sup_log_backend b)
{
	return (struct sup_log_config){
		.runs_dir = f->runs,
		.name = "bench",
		.n_arms = 1,
		.n_zones = 1,
		.config_text = "[rt]\nperiod_us = 2000\n",
		.backend = b,
		.rt = {.policy = "SCHED_FIFO 80", .cpu = 1, .kernel = "6.1.0-rt",
		       .preemption = "PREEMPT_RT", .degraded = false, .period_ns = 2000000,
		       .instance = 0},
	};
}

static struct aalr_abi_telemetry rec_of(uint64_t seq)
{
	struct aalr_abi_telemetry t;

	memset(&t, 0, sizeof(t));
	t.seq = seq;
	t.t_mono_ns = (int64_t)seq * 2000000;
	t.state = AALR_STATE_ROWING;
	t.arms[0].present_mdeg = (int32_t)seq;
	t.zones[0].temp_mc = 40000;
	return t;
}

static void push(struct fx *f, uint64_t seq)
{
	struct aalr_abi_telemetry t = rec_of(seq);

	assert_int_equal(aalr_ring_push(&f->prod, &t, TEL_SIZE), 0);
}

/* Service until the ring is empty and nothing is in flight (bounded). */
static void settle(struct sup_log *l, struct fx *f)
{
	struct sup_log_status st;

	for (int i = 0; i < 100000; i++) {
		assert_true(sup_log_service(l) >= 0);
		sup_log_status(l, &st);
		if (aalr_ring_count(&f->prod) == 0 && st.in_flight == 0)
			return;
		struct pollfd p = {.fd = sup_log_fd(l), .events = POLLIN};
		(void)poll(&p, 1, 5);
	}
	fail_msg("the logger did not settle");
}

static char *slurp(const char *dir, const char *file)
{
	char path[2048];
	FILE *fp;
	char *buf;
	long n;

	snprintf(path, sizeof(path), "%s/%s", dir, file);
	fp = fopen(path, "rb");
	if (!fp)
		return NULL;
	fseek(fp, 0, SEEK_END);
	n = ftell(fp);
	fseek(fp, 0, SEEK_SET);
	buf = calloc(1, (size_t)n + 1);
	assert_non_null(buf);
	assert_int_equal(fread(buf, 1, (size_t)n, fp), (size_t)n);
	fclose(fp);
	return buf;
}

static json_t *meta_of(const char *dir)
{
	char path[2048];
	json_error_t e;
	json_t *m;

	snprintf(path, sizeof(path), "%s/meta.json", dir);
	m = json_load_file(path, 0, &e);
	if (!m)
		fail_msg("%s: %s", path, e.text);
	return m;
}

static json_int_t meta_int(json_t *m, const char *obj, const char *key)
{
	json_t *v = json_object_get(json_object_get(m, obj), key);

	assert_true(json_is_integer(v));
	return json_integer_value(v);
}

/* Folders under @runs, sorted by name (so by time, then suffix). */
static int folders(const char *runs, char names[][256], int max)
{
	struct dirent **list;
	int n = scandir(runs, &list, NULL, alphasort), k = 0;

	assert_true(n >= 0);
	for (int i = 0; i < n; i++) {
		if (list[i]->d_name[0] != '.' && strcmp(list[i]->d_name, "latest") && k < max)
			snprintf(names[k++], 256, "%s", list[i]->d_name);
		free(list[i]);
	}
	free(list);
	return k;
}

static uint64_t rows_in(const char *dir, uint64_t *first, uint64_t *last);

/* ---- pure parts ---------------------------------------------------------- */

static void the_hash_matches_the_fnv1a_reference_vectors(void **state)
{
	(void)state;
	assert_int_equal(sup_log_hash64("", 0), 0xcbf29ce484222325ull);
	assert_int_equal(sup_log_hash64("a", 1), 0xaf63dc4c8601ec8cull);
	assert_int_equal(sup_log_hash64("foobar", 6), 0x85944171f73967e8ull);
}

static void a_bad_config_is_refused_and_creates_nothing(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l = NULL;
	char err[160];
	struct stat st;

	c.n_arms = 0;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "logger: n_arms 0: want 1 .. 4");
	c.n_arms = 5;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), -EINVAL);
	c.n_arms = 1;
	c.n_zones = 5;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), -EINVAL);
	c.n_zones = 1;
	c.name = "";
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), -EINVAL);
	c.name = "x";
	c.backend = (enum sup_log_backend)7;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), -EINVAL);
	c.backend = SUP_LOG_BACKEND_PWRITE;
	assert_int_equal(sup_log_open(&l, &c, NULL, err, sizeof(err)), -EINVAL);
	assert_null(l);
	assert_int_equal(stat(f->runs, &st), -1);
	assert_int_equal(errno, ENOENT);
}

/* ---- folders and rows ---------------------------------------------------- */

static const char tel_header[] =
	"seq,t_mono_s,wake_latency_ns,step_ns,state,fault,phase_rad,strokes,overruns,"
	"arm1_goal_deg,arm1_present_deg,arm1_velocity_deg_s,arm1_current_A,arm1_hw_error,"
	"arm1_alert,arm1_torque_on,arm1_reply_ok,zone1_temp_degC,zone1_target_degC,"
	"zone1_duty_permille,zone1_heater_on,zone1_fault,zone1_sample_age_s\n";

static void known_records(struct fx *f)
{
	struct aalr_abi_telemetry a, b;

	memset(&a, 0, sizeof(a));
	a.seq = 1;
	a.t_mono_ns = 1500000000;
	a.wake_latency_ns = 12000;
	a.step_ns = 3456;
	a.state = AALR_STATE_ROWING;
	a.phase_urad = 3141593;
	a.strokes = 7;
	a.arms[0] = (struct aalr_abi_arm_sample){.goal_mdeg = -45500, .present_mdeg = 12,
						 .velocity_mdeg_s = -1, .current_ma = 250,
						 .torque_on = 1, .reply_ok = 1};
	a.zones[0] = (struct aalr_abi_zone_sample){.temp_mc = 41250, .target_mc = 45000,
						   .duty_permille = 800, .heater_on = 1,
						   .sample_age_ms = 20};
	/* arm 2 and zone 2 lie beyond the configured counts: never written */
	a.arms[1].goal_mdeg = 99999;
	b = a;
	b.seq = 2;
	b.t_mono_ns = 1502000000;
	b.state = AALR_STATE_FAULT;
	b.fault = AALR_FAULT_LEASE;
	b.overruns = 3;
	b.arms[0].hw_error = 0x20;
	b.arms[0].alert = 1;
	b.arms[0].reply_ok = 0;
	b.zones[0] = (struct aalr_abi_zone_sample){.temp_mc = INT32_MAX, .target_mc = 0,
						   .fault = AALR_FAULT_SENSOR_STALE,
						   .sample_age_ms = UINT32_MAX};
	assert_int_equal(aalr_ring_push(&f->prod, &a, TEL_SIZE), 0);
	assert_int_equal(aalr_ring_push(&f->prod, &b, TEL_SIZE), 0);
}

static void rows_are_exact_for_known_records_on(struct fx *f, enum sup_log_backend be)
{
	struct sup_log_config c = config(f, be);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], dir[1024], *csv;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	known_records(f);
	settle(l, f);
	sup_log_status(l, &st);
	assert_string_equal(st.backend, be == SUP_LOG_BACKEND_URING ? "io_uring" : "pwrite");
	assert_int_equal(st.records_written, 2);
	assert_int_equal(st.seq_first, 1);
	assert_int_equal(st.seq_last, 2);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	csv = slurp(dir, "telemetry.csv");
	assert_non_null(csv);
	assert_string_equal(csv, "seq,t_mono_s,wake_latency_ns,step_ns,state,fault,phase_rad,"
				 "strokes,overruns,arm1_goal_deg,arm1_present_deg,"
				 "arm1_velocity_deg_s,arm1_current_A,arm1_hw_error,arm1_alert,"
				 "arm1_torque_on,arm1_reply_ok,zone1_temp_degC,zone1_target_degC,"
				 "zone1_duty_permille,zone1_heater_on,zone1_fault,"
				 "zone1_sample_age_s\n"
				 "1,1.500000000,12000,3456,rowing,none,3.141593,7,0,-45.500,0.012,"
				 "-0.001,0.250,0,0,1,1,41.250,45.000,800,1,none,0.020\n"
				 "2,1.502000000,12000,3456,fault,lease,3.141593,7,3,-45.500,0.012,"
				 "-0.001,0.250,32,1,1,0,,0.000,0,0,sensor-stale,\n");
	assert_memory_equal(csv, tel_header, sizeof(tel_header) - 1);
	free(csv);
}

static void rows_are_exact_for_known_records_on_both_backends(void **state)
{
	for (size_t i = 0; i < sizeof(backends) / sizeof(backends[0]); i++)
		rows_are_exact_for_known_records_on(*state, backends[i]);
}

static void a_session_folder_is_named_by_utc_time_and_holds_its_files(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	char err[160], names[4][256], latest[256], link[128] = {0}, path[2048];
	int n;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	sup_log_close(l);
	n = folders(f->runs, names, 4);
	assert_int_equal(n, 1);
	/* yyyymmddThhmmssZ-bench */
	assert_int_equal(strlen(names[0]), 16 + 1 + 5);
	for (int i = 0; i < 16; i++)
		assert_true(i == 8 ? names[0][i] == 'T'
				   : i == 15 ? names[0][i] == 'Z'
					     : names[0][i] >= '0' && names[0][i] <= '9');
	assert_string_equal(names[0] + 16, "-bench");
	snprintf(latest, sizeof(latest), "%s/latest", f->runs);
	assert_true(readlink(latest, link, sizeof(link) - 1) > 0);
	assert_string_equal(link, names[0]);
	const char *files[] = {"telemetry.csv", "events.log", "trials.csv", "meta.json"};
	for (size_t i = 0; i < 4; i++) {
		struct stat st;

		snprintf(path, sizeof(path), "%s/%s/%s", f->runs, names[0], files[i]);
		assert_int_equal(stat(path, &st), 0);
	}
}

static void a_name_taken_in_the_same_second_gets_a_suffix_and_nothing_is_overwritten(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	char err[160], dir[1024], path[2048], names[64][256];
	time_t now = time(NULL);

	/* Take the name for every second the open may fall in. */
	assert_int_equal(mkdir(f->runs, 0755), 0);
	for (int s = -1; s < 60; s++) {
		char stamp[32];
		struct tm tm;
		time_t t = now + s;

		gmtime_r(&t, &tm);
		strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%SZ", &tm);
		snprintf(dir, sizeof(dir), "%s/%s-bench", f->runs, stamp);
		assert_int_equal(mkdir(dir, 0755), 0);
		snprintf(path, sizeof(path), "%s/telemetry.csv", dir);
		FILE *fp = fopen(path, "w");
		assert_non_null(fp);
		fputs("mine\n", fp);
		fclose(fp);
	}
	struct sup_log_status st;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	sup_log_status(l, &st);
	snprintf(dir, sizeof(dir), "%s", strrchr(st.dir, '/') + 1);
	sup_log_close(l);
	assert_int_equal(strcmp(dir + strlen(dir) - 8, "-bench-2"), 0);
	assert_int_equal(folders(f->runs, names, 64), 62);
	for (int i = 0; i < 62; i++) {
		char *t;

		snprintf(path, sizeof(path), "%s/%.255s", f->runs, names[i]);
		t = slurp(path, "telemetry.csv");
		assert_non_null(t);
		if (strcmp(names[i], dir) != 0)
			assert_string_equal(t, "mine\n");
		free(t);
	}
}

static void meta_json_reads_back_with_the_run_facts(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_URING);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], dir[1024], hash[32];
	json_t *m;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	sup_log_status(l, &st);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	/* Written at open already: a reader of a running folder sees it. */
	m = meta_of(dir);
	assert_string_equal(json_string_value(json_object_get(m, "status")), "open");
	assert_true(json_is_null(json_object_get(m, "end")));
	json_decref(m);
	for (uint64_t s = 10; s < 15; s++)
		push(f, s);
	settle(l, f);
	sup_log_close(l);

	m = meta_of(dir);
	assert_string_equal(json_string_value(json_object_get(m, "status")), "closed");
	assert_string_equal(json_string_value(json_object_get(m, "kind")), "session");
	assert_string_equal(json_string_value(json_object_get(m, "name")), "bench");
	assert_string_equal(json_string_value(json_object_get(m, "backend")), "io_uring");
	assert_string_equal(json_string_value(json_object_get(m, "folder")), strrchr(dir, '/') + 1);
	assert_non_null(json_string_value(json_object_get(m, "version")));
	snprintf(hash, sizeof(hash), "fnv1a64:%016" PRIx64,
		 sup_log_hash64(c.config_text, strlen(c.config_text)));
	assert_string_equal(json_string_value(json_object_get(json_object_get(m, "config"), "hash")),
			    hash);
	assert_string_equal(json_string_value(json_object_get(json_object_get(m, "config"), "text")),
			    c.config_text);
	assert_true(json_is_null(json_object_get(m, "script")));
	json_t *rt = json_object_get(m, "rt");
	assert_string_equal(json_string_value(json_object_get(rt, "policy")), "SCHED_FIFO 80");
	assert_string_equal(json_string_value(json_object_get(rt, "kernel")), "6.1.0-rt");
	assert_string_equal(json_string_value(json_object_get(rt, "preemption")), "PREEMPT_RT");
	assert_int_equal(meta_int(m, "rt", "cpu"), 1);
	assert_int_equal(meta_int(m, "rt", "period_ns"), 2000000);
	assert_true(json_is_false(json_object_get(rt, "degraded")));
	assert_int_equal(meta_int(m, "telemetry", "seq_first"), 10);
	assert_int_equal(meta_int(m, "telemetry", "seq_last"), 14);
	assert_int_equal(meta_int(m, "telemetry", "records_written"), 5);
	assert_int_equal(meta_int(m, "telemetry", "records_lost"), 0);
	assert_int_equal(meta_int(m, "telemetry", "gaps"), 0);
	assert_int_equal(meta_int(m, "telemetry", "ring_drops"), 0);
	assert_true(meta_int(m, "end", "mono_ns") >= meta_int(m, "start", "mono_ns"));
	const char *utc = json_string_value(json_object_get(json_object_get(m, "start"), "utc"));
	assert_non_null(utc);
	assert_int_equal(strlen(utc), strlen("2026-12-16T22:02:02.123Z"));
	assert_non_null(json_string_value(json_object_get(json_object_get(m, "fsync"),
							  "telemetry.csv")));
	assert_string_equal(json_string_value(json_object_get(json_object_get(m, "logging"),
							      "state")), "logging");
	json_decref(m);
}

static void gaps_in_the_seq_are_counted_exactly_in_meta_json(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	const uint64_t seqs[] = {1, 2, 5, 6, 10, 11, 12, 100};
	char err[160], dir[1024];
	json_t *m;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	for (size_t i = 0; i < sizeof(seqs) / sizeof(seqs[0]); i++)
		push(f, seqs[i]);
	settle(l, f);
	sup_log_status(l, &st);
	assert_int_equal(st.gaps, 3);
	assert_int_equal(st.gap_records, 2 + 3 + 87);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	m = meta_of(dir);
	assert_int_equal(meta_int(m, "telemetry", "gaps"), 3);
	assert_int_equal(meta_int(m, "telemetry", "gap_records"), 92);
	assert_int_equal(meta_int(m, "telemetry", "records_written"), 8);
	assert_int_equal(meta_int(m, "telemetry", "seq_first"), 1);
	assert_int_equal(meta_int(m, "telemetry", "seq_last"), 100);
	json_decref(m);
}

static void a_record_older_than_expected_is_counted_stale_and_not_written(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], dir[1024], *csv;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	push(f, 5);
	push(f, 5);
	push(f, 3);
	push(f, 6);
	settle(l, f);
	sup_log_status(l, &st);
	assert_int_equal(st.stale, 2);
	assert_int_equal(st.records_written, 2); /* rows: 5 and 6 */
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	csv = slurp(dir, "telemetry.csv");
	assert_non_null(csv);
	/* the header, 5 and 6 */
	int lines = 0;
	for (char *p = csv; *p; p++)
		lines += *p == '\n';
	assert_int_equal(lines, 3);
	free(csv);
}

static void events_and_notes_land_in_events_log_on_one_line_each(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_URING);
	struct sup_log *l;
	struct sup_log_status st;
	struct aalr_abi_event ev;
	char err[160], dir[1024], *log;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	memset(&ev, 0, sizeof(ev));
	ev.seq = 4;
	ev.t_mono_ns = 2000000001;
	ev.kind = AALR_EV_FAULT;
	ev.code = AALR_FAULT_SERVO_COMM;
	ev.index = 0;
	snprintf(ev.reason, sizeof(ev.reason), "arm 1: no reply\nfor 20 ms");
	assert_int_equal(sup_log_event(l, &ev), 0);
	memset(&ev, 0, sizeof(ev));
	ev.seq = 5;
	ev.t_mono_ns = 3000000000;
	ev.kind = AALR_EV_REJECTED;
	ev.index = -1;
	ev.ref_seq = 17;
	snprintf(ev.field, sizeof(ev.field), "freq_hz");
	snprintf(ev.reason, sizeof(ev.reason), "not finite");
	assert_int_equal(sup_log_event(l, &ev), 0);
	memset(&ev, 0, sizeof(ev));
	ev.seq = 6;
	ev.t_mono_ns = 3500000000;
	ev.kind = AALR_EV_STATE;
	ev.index = -1;
	ev.value = AALR_STATE_HOLD;
	/* a peer's reason without its NUL: read within the field */
	memset(ev.reason, 'x', sizeof(ev.reason));
	assert_int_equal(sup_log_event(l, &ev), 0);
	assert_int_equal(sup_log_note(l, 4000000000, "mode AERIAL -> TO_AQUATIC: mode(\"aquatic\")"), 0);
	settle(l, f);
	sup_log_status(l, &st);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	log = slurp(dir, "events.log");
	assert_non_null(log);
	char want[1024];
	snprintf(want, sizeof(want),
		 "2.000000001 rt seq=4 fault fault=servo-comm index=0: arm 1: no reply?for 20 ms\n"
		 "3.000000000 rt seq=5 rejected ref_seq=17 field=freq_hz: not finite\n"
		 "3.500000000 rt seq=6 state state=hold: %.*s\n"
		 "4.000000000 sup mode AERIAL -> TO_AQUATIC: mode(\"aquatic\")\n",
		 (int)AALR_ABI_REASON_LEN, ev.reason);
	assert_string_equal(log, want);
	free(log);
}

static void trials_csv_has_one_row_per_trial_and_nan_is_an_empty_cell(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	struct sup_script_trial t;
	char err[160], dir[1024], *csv;

	c.n_zones = 2;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	memset(&t, 0, sizeof(t));
	t.index = 3;
	snprintf(t.label, sizeof(t.label), "theta=60, \"fast\"");
	t.p = (struct sup_script_row){60, 0.5, 0, 10};
	t.settle_s = 5;
	t.measure_s = 20;
	t.start_ns = 1000;
	t.end_ns = 2000;
	t.seq_first = 11;
	t.seq_last = 99;
	t.speed_truth_mm_s = 12.5;
	t.speed_pred_mm_s = NAN;
	t.n_zones = 2;
	t.temp_c[0] = 35.25;
	t.temp_c[1] = INFINITY;
	t.faults = 1;
	assert_int_equal(sup_log_trial(l, &t), 0);
	settle(l, f);
	sup_log_status(l, &st);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	csv = slurp(dir, "trials.csv");
	assert_non_null(csv);
	assert_string_equal(csv, "index,label,amplitude_deg,freq_hz,accel_dps2,offset_deg,settle_s,"
				 "measure_s,start_mono_ns,end_mono_ns,seq_first,seq_last,"
				 "speed_truth_mm_s,speed_pred_mm_s,n_zones,zone1_temp_degC,"
				 "zone2_temp_degC,faults\n"
				 "3,\"theta=60, \"\"fast\"\"\",60,0.5,0,10,5,20,1000,2000,11,99,"
				 "12.5,,2,35.25,,1\n");
	free(csv);
}

/* Records leave the ring only when their write has completed. */
static void records_stay_in_the_ring_until_their_write_completes(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160];
	int taken;

	c.n_arms = 4;
	c.n_zones = 4;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	for (uint64_t s = 1; s <= CAPACITY; s++)
		push(f, s);
	taken = sup_log_service(l);
	/* Buffered and submitted, but no completion reaped yet: all still held. */
	assert_true(taken > 0);
	assert_true(taken < (int)CAPACITY); /* the buffers run out first */
	assert_int_equal(aalr_ring_count(&f->prod), CAPACITY);
	settle(l, f);
	sup_log_status(l, &st);
	assert_int_equal(st.records_written, CAPACITY);
	assert_int_equal(aalr_ring_count(&f->prod), 0);
	sup_log_close(l);
}

/* More than SUP_LOG_SYNC_BYTES: the sync in the stream does not lose order. */
static void a_run_past_the_sync_point_keeps_every_row_in_order(void **state)
{
	struct fx *f = *state;

	for (size_t b = 0; b < sizeof(backends) / sizeof(backends[0]); b++) {
		struct sup_log_config c = config(f, backends[b]);
		struct sup_log *l;
		struct sup_log_status st;
		char err[160], dir[1024];
		uint64_t first, last, s = 0, base = b * 20000;

		c.n_arms = 4;
		c.n_zones = 4;
		assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
		while (s < 12000) {
			for (int i = 0; i < 1000; i++)
				push(f, base + ++s);
			settle(l, f);
		}
		sup_log_status(l, &st);
		assert_int_equal(st.records_written, 12000);
		assert_int_equal(st.gaps, 0);
		snprintf(dir, sizeof(dir), "%s", st.dir);
		sup_log_close(l);
		assert_int_equal(rows_in(dir, &first, &last), 12000);
		assert_int_equal(first, base + 1);
		assert_int_equal(last, base + 12000);
	}
}

static void the_env_selects_the_pwrite_fallback_and_meta_json_says_so(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_AUTO);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], dir[1024];
	json_t *m;

	assert_int_equal(setenv("AALR_LOG_BACKEND", "pwrite", 1), 0);
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	unsetenv("AALR_LOG_BACKEND");
	sup_log_status(l, &st);
	assert_string_equal(st.backend, "pwrite");
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	m = meta_of(dir);
	assert_string_equal(json_string_value(json_object_get(m, "backend")), "pwrite");
	json_decref(m);
	/* Without it, AUTO takes io_uring here. */
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	sup_log_status(l, &st);
	assert_string_equal(st.backend, "io_uring");
	sup_log_close(l);
}

static uint64_t rows_in(const char *dir, uint64_t *first, uint64_t *last)
{
	char *csv = slurp(dir, "telemetry.csv");
	uint64_t n = 0;
	char *p;

	assert_non_null(csv);
	p = strchr(csv, '\n');
	assert_non_null(p);
	*first = *last = 0;
	for (p = p + 1; *p; p = strchr(p, '\n') + 1) {
		uint64_t s = strtoull(p, NULL, 10);

		if (!n)
			*first = s;
		*last = s;
		n++;
	}
	free(csv);
	return n;
}

static void a_script_run_gets_its_own_folder_and_its_own_span(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_URING);
	struct sup_log *l;
	char err[160], names[4][256], dir[1024], hash[32];
	uint64_t first, last;
	const char *script = "sweep{amplitude={60,70}, freq={0.5}}\n";
	json_t *m;

	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	for (uint64_t s = 1; s <= 3; s++)
		push(f, s);
	assert_int_equal(sup_log_end_run(l, "ok", NULL, err, sizeof(err)), -ENOENT);
	assert_int_equal(sup_log_begin_run(l, "paper quick", script, err, sizeof(err)), 0);
	assert_int_equal(sup_log_begin_run(l, "again", script, err, sizeof(err)), -EBUSY);
	assert_int_equal(sup_log_begin_run(l, "", script, err, sizeof(err)), -EINVAL);
	for (uint64_t s = 4; s <= 5; s++)
		push(f, s);
	settle(l, f);
	assert_int_equal(sup_log_end_run(l, "aborted", "SCRIPT:3: boom", err, sizeof(err)), 0);
	push(f, 6);
	settle(l, f);
	sup_log_close(l);

	assert_int_equal(folders(f->runs, names, 4), 3);
	/* Sorted by time; the script's sorts after the first session's in one second
	 * only by name, so find each by its suffix. */
	int sess1 = -1, script_i = -1, sess2 = -1;
	for (int i = 0; i < 3; i++) {
		if (strstr(names[i], "-paper_quick"))
			script_i = i;
		else if (sess1 < 0)
			sess1 = i;
		else
			sess2 = i;
	}
	assert_true(sess1 >= 0 && script_i >= 0 && sess2 >= 0);
	/* The two sessions may share a second: then the second is "-bench-2". */
	if (strcmp(names[sess1], names[sess2]) > 0) {
		int t = sess1;
		sess1 = sess2;
		sess2 = t;
	}
	snprintf(dir, sizeof(dir), "%s/%.255s", f->runs, names[sess1]);
	assert_int_equal(rows_in(dir, &first, &last), 3);
	assert_int_equal(first, 1);
	assert_int_equal(last, 3);
	snprintf(dir, sizeof(dir), "%s/%.255s", f->runs, names[script_i]);
	assert_int_equal(rows_in(dir, &first, &last), 2);
	assert_int_equal(first, 4);
	assert_int_equal(last, 5);
	m = meta_of(dir);
	assert_string_equal(json_string_value(json_object_get(m, "kind")), "script");
	assert_string_equal(json_string_value(json_object_get(m, "status")), "aborted");
	assert_string_equal(json_string_value(json_object_get(m, "reason")), "SCRIPT:3: boom");
	json_t *sc = json_object_get(m, "script");
	assert_string_equal(json_string_value(json_object_get(sc, "name")), "paper quick");
	assert_string_equal(json_string_value(json_object_get(sc, "text")), script);
	snprintf(hash, sizeof(hash), "fnv1a64:%016" PRIx64, sup_log_hash64(script, strlen(script)));
	assert_string_equal(json_string_value(json_object_get(sc, "hash")), hash);
	json_decref(m);
	snprintf(dir, sizeof(dir), "%s/%.255s", f->runs, names[sess2]);
	assert_int_equal(rows_in(dir, &first, &last), 1);
	assert_int_equal(first, 6);
	m = meta_of(dir);
	assert_string_equal(json_string_value(json_object_get(m, "kind")), "session");
	json_decref(m);
}

/* What a logger killed mid-write leaves: rows 1..5 whole, row 6 torn,
 * meta.json still "open"; records 4..8 still in the ring (4 and 5 written
 * but never released). Returns the folder's name in @name. */
static void a_killed_logger_left(struct fx *f, int64_t instance, char *name, size_t cap)
{
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], path[2048];
	json_t *m;
	FILE *fp;

	c.rt.instance = instance;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	for (uint64_t s = 1; s <= 5; s++)
		push(f, s);
	settle(l, f);
	sup_log_status(l, &st);
	snprintf(name, cap, "%s", strrchr(st.dir, '/') + 1);
	snprintf(path, sizeof(path), "%s", st.dir);
	sup_log_close(l);
	strcat(path, "/telemetry.csv");
	fp = fopen(path, "a");
	assert_non_null(fp);
	fputs("6,0.012000000,0,0,row", fp);
	fclose(fp);
	snprintf(path, sizeof(path), "%s/%s", f->runs, name);
	m = meta_of(path);
	json_object_set_new(m, "status", json_string("open"));
	strcat(path, "/meta.json");
	assert_int_equal(json_dump_file(m, path, 0), 0);
	json_decref(m);
	for (uint64_t s = 4; s <= 8; s++)
		push(f, s);
}

static void a_restart_in_the_same_rt_run_cuts_the_torn_row_and_skips_what_was_written(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_URING);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], prev[256], dir[1024], pdir[1024], want[512], *text;
	uint64_t first, last;
	json_t *m;

	a_killed_logger_left(f, 7, prev, sizeof(prev));
	c.rt.instance = 7;
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	settle(l, f);
	sup_log_status(l, &st);
	assert_int_equal(st.resumed_after_seq, 5);
	assert_int_equal(st.records_written, 3);
	assert_int_equal(st.gaps, 0);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	assert_int_equal(rows_in(dir, &first, &last), 3);
	assert_int_equal(first, 6);
	assert_int_equal(last, 8);
	snprintf(pdir, sizeof(pdir), "%s/%s", f->runs, prev);
	/* The torn row is gone: the old file ends with row 5 and a newline. */
	assert_int_equal(rows_in(pdir, &first, &last), 5);
	text = slurp(pdir, "telemetry.csv");
	assert_int_equal(text[strlen(text) - 1], '\n');
	free(text);
	m = meta_of(pdir);
	assert_string_equal(json_string_value(json_object_get(m, "status")), "aborted");
	json_decref(m);
	m = meta_of(dir);
	assert_int_equal(meta_int(m, "telemetry", "resumed_after_seq"), 5);
	json_decref(m);
	text = slurp(dir, "events.log");
	snprintf(want, sizeof(want), " sup logger: resumed after seq 5 of %s\n", prev);
	assert_non_null(strstr(text, want));
	free(text);
}

static void a_restart_under_another_rt_run_logs_everything_in_the_ring(void **state)
{
	struct fx *f = *state;
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_PWRITE);
	struct sup_log *l;
	struct sup_log_status st;
	char err[160], prev[256], dir[1024];
	uint64_t first, last;

	a_killed_logger_left(f, 7, prev, sizeof(prev));
	c.rt.instance = 8; /* RT restarted: its seq numbers start again */
	assert_int_equal(sup_log_open(&l, &c, &f->cons, err, sizeof(err)), 0);
	settle(l, f);
	sup_log_status(l, &st);
	assert_int_equal(st.resumed_after_seq, 0);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	sup_log_close(l);
	assert_int_equal(rows_in(dir, &first, &last), 5);
	assert_int_equal(first, 4);
	assert_int_equal(last, 8);
}

/* ---- failing file systems (a private mount namespace, in a child) -------- */

#define CHILD_CHECK(cond)                                                                  \
	do {                                                                               \
		if (!(cond)) {                                                             \
			fprintf(stderr, "child: line %d: %s\n", __LINE__, #cond);          \
			_exit(1);                                                          \
		}                                                                          \
	} while (0)

/* In the child: a private mount namespace with a tmpfs at @dir. 0, or
 * exits 77 when that is not allowed here. */
static void private_tmpfs(const char *dir, unsigned long flags, const char *opts)
{
	if (unshare(CLONE_NEWNS) < 0 || mount(NULL, "/", NULL, MS_REC | MS_PRIVATE, NULL) < 0) {
		fprintf(stderr, "child: no mount namespace: %s\n", strerror(errno));
		_exit(77);
	}
	CHILD_CHECK(mkdir(dir, 0755) == 0 || errno == EEXIST);
	CHILD_CHECK(mount("tmpfs", dir, "tmpfs", flags, opts) == 0);
}

static void run_in_child(void (*body)(struct fx *, enum sup_log_backend), struct fx *f,
			 enum sup_log_backend be)
{
	pid_t pid = fork();
	int status;

	assert_true(pid >= 0);
	if (pid == 0) {
		body(f, be);
		_exit(0);
	}
	status = aalr_reap_bounded(pid, 60000);
	assert_true(status != -1);
	assert_true(WIFEXITED(status));
	if (WEXITSTATUS(status) == 77)
		skip();
	assert_int_equal(WEXITSTATUS(status), 0);
}

static void enospc_body(struct fx *f, enum sup_log_backend be)
{
	char mnt[128], err[160];
	struct sup_log_config c = config(f, be);
	struct sup_log *l;
	struct sup_log_status st;
	struct aalr_ring_stats rs;
	uint64_t taken = 0, s = 0;

	struct aalr_ring_config rc = {CAPACITY, TEL_SIZE, 0};

	/* A fresh ring: the child before this one moved the shared indices. */
	CHILD_CHECK(aalr_ring_init(f->mem, f->size, &rc) == 0);
	CHILD_CHECK(aalr_ring_attach(&f->prod, f->mem, f->size, AALR_RING_PRODUCER, TEL_SIZE,
				     CAPACITY) == 0);
	CHILD_CHECK(aalr_ring_attach(&f->cons, f->mem, f->size, AALR_RING_CONSUMER, TEL_SIZE,
				     CAPACITY) == 0);
	snprintf(mnt, sizeof(mnt), "%s/small-%d", f->root, (int)be);
	private_tmpfs(mnt, 0, "size=256k");
	c.runs_dir = mnt;
	c.n_arms = 4;
	c.n_zones = 4;
	CHILD_CHECK(sup_log_open(&l, &c, &f->cons, err, sizeof(err)) == 0);
	/* ~600 bytes a row: 256 KiB fill within 1000 records; push 5000 more. */
	for (int round = 0; round < 200; round++) {
		for (int i = 0; i < 50; i++) {
			struct aalr_abi_telemetry t = rec_of(++s);

			CHILD_CHECK(aalr_ring_push(&f->prod, &t, TEL_SIZE) == 0);
		}
		for (int k = 0; k < 1000 && aalr_ring_count(&f->prod) > 0; k++) {
			int n = sup_log_service(l);

			CHILD_CHECK(n >= 0);
			taken += (uint64_t)n;
			struct pollfd p = {.fd = sup_log_fd(l), .events = POLLIN};
			(void)poll(&p, 1, 2);
		}
		if (aalr_ring_count(&f->prod) != 0) {
			sup_log_status(l, &st);
			fprintf(stderr, "child: %s: state %d in_flight %u written %" PRIu64
				" lost %" PRIu64 " ring %d\n", st.backend, st.state, st.in_flight,
				st.records_written, st.records_lost, aalr_ring_count(&f->prod));
		}
		CHILD_CHECK(aalr_ring_count(&f->prod) == 0);
	}
	sup_log_status(l, &st);
	CHILD_CHECK(st.state == SUP_LOG_STOPPED);
	CHILD_CHECK(strcmp(st.reason, "telemetry.csv: write: No space left on device") == 0);
	/* Every record is accounted for, none by RT's drop counter. */
	CHILD_CHECK(taken == s);
	CHILD_CHECK(st.records_written + st.records_lost == s);
	CHILD_CHECK(st.records_lost > 0);
	CHILD_CHECK(st.seq_last == s);
	aalr_ring_stats(&f->prod, &rs);
	CHILD_CHECK(rs.drops == 0);
	CHILD_CHECK(sup_log_note(l, 1, "after") == -EPIPE);
	/* The file was cut back to whole rows: exactly the ones written. */
	char dir[1024];
	uint64_t first, last, rows = 0;
	snprintf(dir, sizeof(dir), "%s", st.dir);
	{
		char *csv = slurp(dir, "telemetry.csv");
		size_t n = strlen(csv);

		CHILD_CHECK(n > 0 && csv[n - 1] == '\n');
		free(csv);
	}
	rows = rows_in(dir, &first, &last);
	CHILD_CHECK(rows == st.records_written);
	CHILD_CHECK(first == 1 && last == rows);
	sup_log_close(l);
}

static void enospc_stops_logging_counts_every_loss_and_keeps_draining(void **state)
{
	for (size_t i = 0; i < sizeof(backends) / sizeof(backends[0]); i++)
		run_in_child(enospc_body, *state, backends[i]);
}

static void read_only_body(struct fx *f, enum sup_log_backend be)
{
	char mnt[128], runs[160], err[160];
	struct sup_log_config c = config(f, be);
	struct sup_log *l = NULL;

	snprintf(mnt, sizeof(mnt), "%s/ro", f->root);
	private_tmpfs(mnt, MS_RDONLY, NULL);
	snprintf(runs, sizeof(runs), "%s/runs", mnt);
	c.runs_dir = runs;
	CHILD_CHECK(sup_log_open(&l, &c, &f->cons, err, sizeof(err)) == -EROFS);
	CHILD_CHECK(l == NULL);
	CHILD_CHECK(strstr(err, "Read-only file system") != NULL);
	/* An existing runs directory on it: the folder itself is refused. */
	c.runs_dir = mnt;
	CHILD_CHECK(sup_log_open(&l, &c, &f->cons, err, sizeof(err)) == -EROFS);
	CHILD_CHECK(strstr(err, "-bench: Read-only file system") != NULL);
}

static void a_read_only_runs_directory_is_refused_with_erofs_and_a_reason(void **state)
{
	run_in_child(read_only_body, *state, SUP_LOG_BACKEND_URING);
}

/* As a container's seccomp profile does: io_uring_setup fails with EPERM. */
static void refuse_io_uring(void)
{
	struct sock_filter prog[] = {
		BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, nr)),
		BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_io_uring_setup, 0, 1),
		BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA)),
		BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
	};
	struct sock_fprog fp = {sizeof(prog) / sizeof(prog[0]), prog};

	if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) < 0 ||
	    prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &fp) < 0) {
		fprintf(stderr, "child: no seccomp here: %s\n", strerror(errno));
		_exit(77);
	}
}

static void refused_uring_body(struct fx *f, enum sup_log_backend be)
{
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_URING);
	struct sup_log_status st;
	struct sup_log *l = NULL;
	char err[160], dir[1024];
	uint64_t first, last;
	json_t *m;

	(void)be;
	refuse_io_uring();
	CHILD_CHECK(sup_log_open(&l, &c, &f->cons, err, sizeof(err)) == -EPROTONOSUPPORT);
	CHILD_CHECK(strcmp(err, "logger: io_uring_queue_init: Operation not permitted") == 0);
	CHILD_CHECK(l == NULL);
	c.backend = SUP_LOG_BACKEND_AUTO;
	CHILD_CHECK(sup_log_open(&l, &c, &f->cons, err, sizeof(err)) == 0);
	sup_log_status(l, &st);
	CHILD_CHECK(strcmp(st.backend, "pwrite") == 0);
	snprintf(dir, sizeof(dir), "%s", st.dir);
	for (uint64_t s = 1; s <= 100; s++) {
		struct aalr_abi_telemetry t = rec_of(s);

		CHILD_CHECK(aalr_ring_push(&f->prod, &t, TEL_SIZE) == 0);
	}
	for (int i = 0; i < 1000 && (aalr_ring_count(&f->prod) > 0 || st.in_flight); i++) {
		CHILD_CHECK(sup_log_service(l) >= 0);
		sup_log_status(l, &st);
	}
	sup_log_close(l);
	CHILD_CHECK(rows_in(dir, &first, &last) == 100);
	m = meta_of(dir);
	CHILD_CHECK(strcmp(json_string_value(json_object_get(m, "backend")), "pwrite") == 0);
	CHILD_CHECK(strcmp(json_string_value(json_object_get(m, "backend_note")),
			   "io_uring_queue_init: Operation not permitted") == 0);
	json_decref(m);
}

static void a_refused_io_uring_falls_back_to_pwrite_and_says_why(void **state)
{
	run_in_child(refused_uring_body, *state, SUP_LOG_BACKEND_AUTO);
}

/* ---- kill -9 and restart -------------------------------------------------- */

#define KILL_TOTAL 20000u
#define KILL_RUNS 4u

static volatile sig_atomic_t child_stop;

static void on_term(int sig)
{
	(void)sig;
	child_stop = 1;
}

/* A logger process: drains the shared ring until SIGTERM (or SIGKILL). */
static void logger_child(struct fx *f, int ready_fd)
{
	struct sup_log_config c = config(f, SUP_LOG_BACKEND_AUTO);
	struct sigaction sa = {.sa_handler = on_term};
	struct aalr_ring cons;
	struct sup_log *l;
	char err[160];

	sigaction(SIGTERM, &sa, NULL);
	c.rt.instance = 42; /* the same RT run for every restart */
	CHILD_CHECK(aalr_ring_attach(&cons, f->mem, f->size, AALR_RING_CONSUMER, TEL_SIZE,
				     CAPACITY) == 0);
	if (sup_log_open(&l, &c, &cons, err, sizeof(err)) < 0) {
		fprintf(stderr, "child: %s\n", err);
		_exit(1);
	}
	CHILD_CHECK(write(ready_fd, "ready\n", 6) == 6);
	while (!child_stop) {
		struct pollfd p = {.fd = sup_log_fd(l), .events = POLLIN};

		CHILD_CHECK(sup_log_service(l) >= 0);
		(void)poll(&p, 1, 2);
	}
	sup_log_close(l);
	_exit(0);
}

static pid_t start_logger(struct fx *f)
{
	int fds[2];
	char line[32];
	pid_t pid;

	assert_int_equal(pipe(fds), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		close(fds[0]);
		logger_child(f, fds[1]);
	}
	close(fds[1]);
	/* A positive signal: the logger has opened its folder. */
	if (aalr_read_line(fds[0], line, sizeof(line), 30000) != 0) {
		close(fds[0]);
		aalr_reap_bounded(pid, 0);
		fail_msg("the logger child never said ready");
	}
	close(fds[0]);
	assert_string_equal(line, "ready");
	return pid;
}

/* Push @from .. @to without a drop: wait for space (bounded). */
static bool push_lossless(struct fx *f, uint64_t from, uint64_t to, pid_t logger)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (uint64_t s = from; s <= to; s++) {
		while (aalr_ring_space(&f->prod) == 0) {
			struct timespec tick = {0, 1000000};

			if (aalr_ms_since(&t0) > 60000)
				return false;
			nanosleep(&tick, NULL);
		}
		push(f, s);
	}
	(void)logger;
	return true;
}

static void count_rows(const char *dir, uint8_t *seen, uint64_t n, uint64_t *bad)
{
	char *csv = slurp(dir, "telemetry.csv");
	char *p, *end;

	assert_non_null(csv);
	p = strchr(csv, '\n');
	assert_non_null(p);
	for (p = p + 1; *p; p = end + 1) {
		uint64_t s = strtoull(p, NULL, 10);
		int commas = 0;

		end = strchr(p, '\n');
		if (!end) { /* a torn last row */
			(*bad)++;
			break;
		}
		for (char *q = p; q < end; q++)
			commas += *q == ',';
		if (commas != 22 || s == 0 || s > n)
			(*bad)++;
		else if (seen[s - 1] < 255)
			seen[s - 1]++;
	}
	free(csv);
}

static void kill_9_mid_run_and_restarted_loggers_log_every_record_exactly_once(void **state)
{
	struct fx *f = *state;
	uint8_t *seen = calloc(KILL_TOTAL, 1);
	char names[KILL_RUNS + 2][256], dir[1024];
	uint64_t bad = 0, missing = 0, twice = 0, resumed = 0, aborted = 0, closed = 0;
	struct aalr_ring_stats rs;
	pid_t pid;
	int status, n;

	assert_non_null(seen);
	for (unsigned run = 0; run < KILL_RUNS; run++) {
		uint64_t from = run * KILL_TOTAL / KILL_RUNS + 1, to = (run + 1) * KILL_TOTAL / KILL_RUNS;
		bool ok;

		pid = start_logger(f);
		ok = push_lossless(f, from, to, pid);
		if (!ok)
			aalr_reap_bounded(pid, 0);
		assert_true(ok);
		if (run + 1 < KILL_RUNS) {
			/* Mid-run: records buffered, in flight, written but unreleased. */
			assert_int_equal(kill(pid, SIGKILL), 0);
			status = aalr_reap_bounded(pid, 30000);
			assert_true(status != -1 && WIFSIGNALED(status));
		} else {
			assert_int_equal(kill(pid, SIGTERM), 0);
			status = aalr_reap_bounded(pid, 60000);
			assert_true(status != -1 && WIFEXITED(status));
			assert_int_equal(WEXITSTATUS(status), 0);
		}
	}
	aalr_ring_stats(&f->prod, &rs);
	assert_int_equal(rs.drops, 0);
	assert_int_equal(aalr_ring_count(&f->prod), 0);
	n = folders(f->runs, names, KILL_RUNS + 2);
	assert_int_equal(n, KILL_RUNS);
	for (int i = 0; i < n; i++) {
		json_t *m;

		snprintf(dir, sizeof(dir), "%s/%.255s", f->runs, names[i]);
		count_rows(dir, seen, KILL_TOTAL, &bad);
		m = meta_of(dir);
		resumed += meta_int(m, "telemetry", "resumed_after_seq") > 0;
		/* A killed logger's folder is found open by the next and marked. */
		aborted += strcmp(json_string_value(json_object_get(m, "status")), "aborted") == 0;
		closed += strcmp(json_string_value(json_object_get(m, "status")), "closed") == 0;
		json_decref(m);
	}
	for (uint64_t s = 0; s < KILL_TOTAL; s++) {
		missing += seen[s] == 0;
		twice += seen[s] > 1;
	}
	print_message("kill -9 x%u: %" PRIu64 " of %u folders resumed after a seq\n",
		      KILL_RUNS - 1, resumed, KILL_RUNS);
	assert_int_equal(bad, 0);
	assert_int_equal(missing, 0);
	assert_int_equal(twice, 0);
	assert_int_equal(aborted, KILL_RUNS - 1);
	assert_int_equal(closed, 1);
	free(seen);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
#define T(name) cmocka_unit_test_setup_teardown(name, setup, teardown)
		T(the_hash_matches_the_fnv1a_reference_vectors),
		T(a_bad_config_is_refused_and_creates_nothing),
		T(rows_are_exact_for_known_records_on_both_backends),
		T(a_session_folder_is_named_by_utc_time_and_holds_its_files),
		T(a_name_taken_in_the_same_second_gets_a_suffix_and_nothing_is_overwritten),
		T(meta_json_reads_back_with_the_run_facts),
		T(gaps_in_the_seq_are_counted_exactly_in_meta_json),
		T(a_record_older_than_expected_is_counted_stale_and_not_written),
		T(events_and_notes_land_in_events_log_on_one_line_each),
		T(trials_csv_has_one_row_per_trial_and_nan_is_an_empty_cell),
		T(records_stay_in_the_ring_until_their_write_completes),
		T(a_run_past_the_sync_point_keeps_every_row_in_order),
		T(the_env_selects_the_pwrite_fallback_and_meta_json_says_so),
		T(a_script_run_gets_its_own_folder_and_its_own_span),
		T(a_restart_in_the_same_rt_run_cuts_the_torn_row_and_skips_what_was_written),
		T(a_restart_under_another_rt_run_logs_everything_in_the_ring),
		T(enospc_stops_logging_counts_every_loss_and_keeps_draining),
		T(a_read_only_runs_directory_is_refused_with_erofs_and_a_reason),
		T(a_refused_io_uring_falls_back_to_pwrite_and_says_why),
		T(kill_9_mid_run_and_restarted_loggers_log_every_record_exactly_once),
#undef T
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

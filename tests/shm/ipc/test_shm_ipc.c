/* SPDX-License-Identifier: MIT */
/*
 * Two processes over a real shared-memory segment: this binary forks and
 * execs itself as the peer ("--child ROLE NAME ..."), so the peer maps the
 * segment at its own address, as aalr-rt and the supervisor do.
 */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_emu.h"
#include "aalr_reap.h"

#include "aalr_ring.h"
#include "aalr_seq.h"
#include "aalr_shm.h"
#include "aalr_status.h"

#define RECORDS 10000000ull
#define CAPACITY 4096u

enum { REGION_RING = 1, REGION_STATUS = 2 };

/* A telemetry-like record: sequence, then payload derived from it. */
struct rec {
	uint64_t seq;
	uint64_t word[7];
};

struct progress {
	uint64_t produced;
	uint64_t drops;
};

static uint64_t word_of(uint64_t seq, int i)
{
	return (seq + 1) * 0x9E3779B97F4A7C15ull + (uint64_t)i;
}

static struct aalr_shm_region_spec layout[2];

static void make_layout(void)
{
	layout[0] = (struct aalr_shm_region_spec){
		REGION_RING, AALR_SHM_KIND_RING, aalr_ring_footprint(CAPACITY, sizeof(struct rec))};
	layout[1] = (struct aalr_shm_region_spec){
		REGION_STATUS, AALR_SHM_KIND_STATUS, aalr_status_footprint(sizeof(struct progress))};
}

static struct aalr_shm_config config(const char *name)
{
	return (struct aalr_shm_config){.name = name, .regions = layout, .n_regions = 2};
}

/* ---- the exec'd peer; exit status: 0 ok, 42 faulted on write, else step ---- */

#define EXIT_ON_SEGV 42

static void on_segv(int sig)
{
	(void)sig;
	_exit(EXIT_ON_SEGV);
}

/* Installed over cmocka's and the sanitizers' handlers, so every build
 * reports the fault the same way. */
#define EXIT_ON_SIGBUS 43

static void on_sigbus(int sig)
{
	(void)sig;
	_exit(EXIT_ON_SIGBUS);
}

static int child_producer(const char *name, uint64_t count)
{
	struct aalr_shm_config cfg = config(name);
	struct aalr_shm *shm;
	struct aalr_ring ring;
	struct aalr_status status;
	struct aalr_ring_stats st;
	struct progress prog;
	struct rec r;
	size_t size;
	void *mem;

	if (aalr_shm_attach(&shm, &cfg, AALR_SHM_READ_WRITE, NULL, 0) != 0)
		return 10;
	mem = aalr_shm_region(shm, REGION_RING, &size);
	if (aalr_ring_attach(&ring, mem, size, AALR_RING_PRODUCER, sizeof(r), CAPACITY) != 0)
		return 11;
	mem = aalr_shm_region(shm, REGION_STATUS, &size);
	if (aalr_status_attach(&status, mem, size, sizeof(prog)) != 0)
		return 12;
	for (uint64_t seq = 0; seq < count; seq++) {
		r.seq = seq;
		for (int i = 0; i < 7; i++)
			r.word[i] = word_of(seq, i);
		while (aalr_ring_space(&ring) == 0)
			;
		if (aalr_ring_push(&ring, &r, sizeof(r)) != 0)
			return 13;
	}
	aalr_ring_stats(&ring, &st);
	prog = (struct progress){count, st.drops};
	aalr_status_write(&status, &prog);
	aalr_shm_close(shm);
	return 0;
}

static int child_readonly(const char *name)
{
	struct aalr_shm_config cfg = config(name);
	struct aalr_shm *shm;
	struct aalr_ring ring;
	struct aalr_status status;
	struct progress prog;
	struct rec r = {0};
	size_t size;
	void *mem;
	volatile unsigned char *p;

	signal(SIGSEGV, on_segv);
	if (aalr_shm_attach(&shm, &cfg, AALR_SHM_READ_ONLY, NULL, 0) != 0)
		return 20;
	mem = aalr_shm_region(shm, REGION_RING, &size);
	if (aalr_ring_attach(&ring, mem, size, AALR_RING_OBSERVER, sizeof(r), CAPACITY) != 0)
		return 21;
	if (aalr_ring_push(&ring, &r, sizeof(r)) != -EPERM || aalr_ring_pop(&ring, &r, sizeof(r)) != -EPERM)
		return 22;
	if (aalr_ring_count(&ring) != 3)
		return 23;
	/* Readers of the status block never write: they work read-only. */
	mem = aalr_shm_region(shm, REGION_STATUS, &size);
	if (aalr_status_attach(&status, mem, size, sizeof(prog)) != 0)
		return 24;
	if (aalr_status_read(&status, &prog, 0, NULL) != 0 || prog.produced != 77)
		return 25;
	p = aalr_shm_region(shm, REGION_RING, NULL);
	p[0] = 0; /* the ring's magic: this must fault */
	return 26;
}

/* A hostile peer of a sealed segment: attach as the API does, then fetch
 * the fd itself and try to resize and unseal it. 0: every attempt failed
 * with EPERM. */
static int fetch_fd_raw(const char *sock)
{
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	union {
		struct cmsghdr h;
		char buf[CMSG_SPACE(sizeof(int))];
	} ctl;
	char c = 'w';
	struct iovec iov = {&c, 1};
	struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1,
			     .msg_control = ctl.buf, .msg_controllen = sizeof(ctl.buf)};
	struct cmsghdr *cm;
	int s = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0), fd = -1;

	snprintf(a.sun_path, sizeof(a.sun_path), "%s", sock);
	if (s < 0 || connect(s, (struct sockaddr *)&a, sizeof(a)) < 0 || write(s, &c, 1) != 1 ||
	    recvmsg(s, &msg, 0) != 1 || c != 'k')
		goto out;
	cm = CMSG_FIRSTHDR(&msg);
	if (cm && cm->cmsg_type == SCM_RIGHTS)
		memcpy(&fd, CMSG_DATA(cm), sizeof(fd));
out:
	if (s >= 0)
		close(s);
	return fd;
}

static int child_sealed_truncate(const char *name, const char *sock)
{
	struct aalr_shm_config cfg = config(name);
	struct aalr_shm *shm;
	struct stat st;
	int fd;

	cfg.transport = AALR_SHM_SEALED;
	cfg.socket_path = sock;
	if (aalr_shm_attach(&shm, &cfg, AALR_SHM_READ_WRITE, NULL, 0) != 0)
		return 30;
	fd = fetch_fd_raw(sock);
	if (fd < 0 || fstat(fd, &st) < 0)
		return 31;
	if (ftruncate(fd, 0) == 0 || errno != EPERM)
		return 32;
	if (ftruncate(fd, st.st_size / 2) == 0 || errno != EPERM)
		return 33;
	if (ftruncate(fd, st.st_size * 2) == 0 || errno != EPERM)
		return 34;
	if (fcntl(fd, F_ADD_SEALS, F_SEAL_WRITE) == 0 || errno != EPERM)
		return 35;
	aalr_shm_close(shm);
	return 0;
}

/* The same peer on a POSIX segment: the truncation succeeds. */
static int child_posix_truncate(const char *name)
{
	int fd = shm_open(name, O_RDWR, 0);

	if (fd < 0)
		return 40;
	if (ftruncate(fd, 0) != 0)
		return 41;
	close(fd);
	return 0;
}

static int child_main(int argc, char **argv)
{
	if (argc == 5 && strcmp(argv[2], "producer") == 0)
		return child_producer(argv[3], strtoull(argv[4], NULL, 10));
	if (argc == 4 && strcmp(argv[2], "readonly") == 0)
		return child_readonly(argv[3]);
	if (argc == 5 && strcmp(argv[2], "sealed-truncate") == 0)
		return child_sealed_truncate(argv[3], argv[4]);
	if (argc == 4 && strcmp(argv[2], "posix-truncate") == 0)
		return child_posix_truncate(argv[3]);
	return 99;
}

/* ---- the tests (parent side) ---- */

struct fx {
	char name[64];
	struct aalr_shm *shm;
	struct aalr_ring ring;
	struct aalr_status status;
};

static int setup(void **state)
{
	static int counter;
	struct fx *f = calloc(1, sizeof(*f));
	struct aalr_shm_config cfg;
	struct aalr_ring_config rc = {CAPACITY, sizeof(struct rec), 0};
	size_t size;
	void *mem;

	snprintf(f->name, sizeof(f->name), "/aalr-ipc-%d-%d", (int)getpid(), counter++);
	cfg = config(f->name);
	if (aalr_shm_create(&f->shm, &cfg, NULL, 0) != 0)
		return -1;
	mem = aalr_shm_region(f->shm, REGION_RING, &size);
	if (aalr_ring_init(mem, size, &rc) != 0 ||
	    aalr_ring_attach(&f->ring, mem, size, AALR_RING_CONSUMER, sizeof(struct rec),
			     CAPACITY) != 0)
		return -1;
	mem = aalr_shm_region(f->shm, REGION_STATUS, &size);
	if (aalr_status_init(mem, size, sizeof(struct progress)) != 0 ||
	    aalr_status_attach(&f->status, mem, size, sizeof(struct progress)) != 0)
		return -1;
	if (aalr_shm_publish(f->shm) != 0)
		return -1;
	*state = f;
	return 0;
}

static int teardown(void **state)
{
	struct fx *f = *state;

	aalr_shm_close(f->shm);
	free(f);
	return 0;
}

static pid_t spawn(char *const argv[])
{
	pid_t pid = fork();

	if (pid == 0) {
		aalr_emu_exec_self(argv);
		_exit(98);
	}
	assert_true(pid > 0);
	return pid;
}

static int wait_exit(pid_t pid)
{
	int status;

	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	return WEXITSTATUS(status);
}

static void ten_million_records_cross_processes_in_order(void **state)
{
	struct fx *f = *state;
	char count[32];
	char *argv[] = {"test_shm_ipc", "--child", "producer", f->name, count, NULL};
	struct rec batch[64];
	struct aalr_seq t;
	struct aalr_ring_stats st;
	struct progress prog;
	uint64_t bad_payload = 0, gen;
	int status = 0;
	pid_t pid;

	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	snprintf(count, sizeof(count), "%llu", RECORDS);
	aalr_seq_reset(&t, 0);
	pid = spawn(argv);
	for (int last_pass = 0;;) {
		int n = aalr_ring_pop_n(&f->ring, batch, 64, sizeof(batch[0]));

		assert_true(n >= 0);
		for (int i = 0; i < n; i++) {
			for (int w = 0; w < 7; w++)
				bad_payload += batch[i].word[w] != word_of(batch[i].seq, w);
			(void)aalr_seq_observe(&t, batch[i].seq, NULL);
		}
		if (n > 0)
			continue;
		/* Empty after the peer exited: everything it sent is in. */
		if (last_pass)
			break;
		if (waitpid(pid, &status, WNOHANG) == pid)
			last_pass = 1;
	}
	assert_true(WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
	assert_int_equal(t.received, RECORDS); /* none lost */
	assert_int_equal(t.lost, 0);
	assert_int_equal(t.stale, 0);          /* none duplicated or reordered */
	assert_int_equal(t.next, RECORDS);
	assert_int_equal(bad_payload, 0);
	assert_int_equal(aalr_ring_pop_n(&f->ring, batch, 64, sizeof(batch[0])), 0);
	aalr_ring_stats(&f->ring, &st);
	assert_int_equal(st.drops, 0);
	assert_int_equal(st.corrupt_cons + st.corrupt_prod, 0);
	/* The peer's last word, through the seqlock status block. */
	assert_int_equal(aalr_status_read(&f->status, &prog, 0, &gen), 0);
	assert_int_equal(gen, 1);
	assert_int_equal(prog.produced, RECORDS);
	assert_int_equal(prog.drops, 0);
}

static void read_only_attacher_cannot_write(void **state)
{
	struct fx *f = *state;
	char *argv[] = {"test_shm_ipc", "--child", "readonly", f->name, NULL};
	struct aalr_ring prod;
	struct rec r = {0};
	struct progress prog = {77, 0};
	size_t size;
	void *mem = aalr_shm_region(f->shm, REGION_RING, &size);

	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	assert_int_equal(aalr_ring_attach(&prod, mem, size, AALR_RING_PRODUCER, 0, 0), 0);
	for (int i = 0; i < 3; i++)
		assert_int_equal(aalr_ring_push(&prod, &r, sizeof(r)), 0);
	aalr_status_write(&f->status, &prog);
	assert_int_equal(wait_exit(spawn(argv)), EXIT_ON_SEGV);
	/* Nothing changed: the ring is intact and still holds three records. */
	assert_int_equal(aalr_ring_count(&f->ring), 3);
	assert_int_equal(aalr_ring_pop(&f->ring, &r, sizeof(r)), 0);
}

/* Read and write every page of the ring region, and push and pop through
 * it: a truncated segment would SIGBUS here. */
static void use_the_whole_mapping(struct aalr_shm *shm)
{
	struct aalr_ring prod, cons;
	struct rec r = {0}, out;
	size_t size;
	volatile unsigned char *p = aalr_shm_region(shm, REGION_RING, &size);
	unsigned sum = 0;

	for (size_t i = 0; i < size; i += 4096)
		sum += p[i];
	(void)sum;
	assert_int_equal(aalr_ring_attach(&prod, (void *)p, size, AALR_RING_PRODUCER, 0, 0), 0);
	assert_int_equal(aalr_ring_attach(&cons, (void *)p, size, AALR_RING_CONSUMER, 0, 0), 0);
	for (uint64_t i = 0; i < 2 * CAPACITY; i++) {
		r.seq = i;
		assert_int_equal(aalr_ring_push(&prod, &r, sizeof(r)), 0);
		assert_int_equal(aalr_ring_pop(&cons, &out, sizeof(out)), 0);
		assert_int_equal(out.seq, i);
	}
}

struct sealed_fx {
	char name[64];
	char sock[108];
	struct aalr_shm *shm;
	pid_t child;
};

static int setup_sealed(void **state)
{
	static int counter;
	struct sealed_fx *f = calloc(1, sizeof(*f));
	struct aalr_shm_config cfg;
	struct aalr_ring_config rc = {CAPACITY, sizeof(struct rec), 0};
	size_t size;
	void *mem;

	if (!f)
		return -1;
	snprintf(f->name, sizeof(f->name), "/aalr-ipcs-%d-%d", (int)getpid(), counter);
	snprintf(f->sock, sizeof(f->sock), "/tmp/aalr-ipc-%d-%d.sock", (int)getpid(), counter++);
	cfg = config(f->name);
	cfg.transport = AALR_SHM_SEALED;
	cfg.socket_path = f->sock;
	*state = f;
	if (aalr_shm_create(&f->shm, &cfg, NULL, 0) != 0)
		return -1;
	mem = aalr_shm_region(f->shm, REGION_RING, &size);
	if (aalr_ring_init(mem, size, &rc) != 0)
		return -1;
	mem = aalr_shm_region(f->shm, REGION_STATUS, &size);
	if (aalr_status_init(mem, size, sizeof(struct progress)) != 0)
		return -1;
	return aalr_shm_publish(f->shm) == 0 ? 0 : -1;
}

static int teardown_sealed(void **state)
{
	struct sealed_fx *f = *state;

	if (f->child > 0)
		(void)aalr_reap_bounded(f->child, 60000);
	aalr_shm_close(f->shm);
	free(f);
	return 0;
}

static void a_peer_cannot_truncate_a_sealed_segment_and_the_creator_lives(void **state)
{
	struct sealed_fx *f = *state;
	char *argv[] = {"test_shm_ipc", "--child", "sealed-truncate", f->name, f->sock, NULL};
	int status;

	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	f->child = spawn(argv);
	/* Two connections: the peer's attach, then its own fetch of the fd. */
	for (int i = 0; i < 2; i++) {
		struct pollfd p = {aalr_shm_serve_fd(f->shm), POLLIN, 0};

		assert_int_equal(poll(&p, 1, 30000), 1);
		assert_int_equal(aalr_shm_serve_one(f->shm), 0);
	}
	status = aalr_reap_bounded(f->child, 60000);
	f->child = 0;
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
	use_the_whole_mapping(f->shm);
}

/* The hazard the sealed segment removes: on a POSIX segment the same peer
 * truncates it, and the next access to the mapping is a SIGBUS (shown in a
 * forked copy of the creator, which dies of it in its place). */
static void a_peer_truncates_a_posix_segment_and_its_mapping_faults(void **state)
{
	struct fx *f = *state;
	char *argv[] = {"test_shm_ipc", "--child", "posix-truncate", f->name, NULL};
	/* Taken now: after the truncation even the header faults. */
	volatile unsigned char *p = aalr_shm_region(f->shm, REGION_RING, NULL);
	int status;
	pid_t pid;

	status = aalr_reap_bounded(spawn(argv), 60000);
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		signal(SIGBUS, on_sigbus);
		(void)p[0];
		_exit(0);
	}
	status = aalr_reap_bounded(pid, 60000);
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), EXIT_ON_SIGBUS);
}

int main(int argc, char **argv)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(ten_million_records_cross_processes_in_order,
						setup, teardown),
		cmocka_unit_test_setup_teardown(read_only_attacher_cannot_write, setup, teardown),
		cmocka_unit_test_setup_teardown(
			a_peer_cannot_truncate_a_sealed_segment_and_the_creator_lives,
			setup_sealed, teardown_sealed),
		cmocka_unit_test_setup_teardown(
			a_peer_truncates_a_posix_segment_and_its_mapping_faults, setup, teardown),
	};

	make_layout();
	if (argc > 1 && strcmp(argv[1], "--child") == 0)
		return child_main(argc, argv);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* The shared-memory segment: create, publish, attach, and every refusal. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_emu.h"
#include "aalr_reap.h"

#include "aalr_shm.h"
#include "shm_layout.h"

static const struct aalr_shm_region_spec layout[] = {
	{.id = 1, .kind = AALR_SHM_KIND_RING, .size = 4480},
	{.id = 2, .kind = AALR_SHM_KIND_STATUS, .size = 200},
	{.id = 7, .kind = AALR_SHM_KIND_RAW, .size = 10000},
};

struct fx {
	char name[64];
	struct aalr_shm_config cfg;
	struct aalr_shm *owner;
	char err[256];
	char sock[108];
	pid_t server;
};

static int setup(void **state)
{
	static int counter;
	struct fx *f = calloc(1, sizeof(*f));

	snprintf(f->name, sizeof(f->name), "/aalr-test-%d-%d", (int)getpid(), counter++);
	f->cfg = (struct aalr_shm_config){
		.name = f->name,
		.regions = layout,
		.n_regions = 3,
	};
	shm_unlink(f->name);
	*state = f;
	return 0;
}

static int teardown(void **state)
{
	struct fx *f = *state;

	aalr_shm_close(f->owner);
	shm_unlink(f->name);
	free(f);
	return 0;
}

static void create_published(struct fx *f)
{
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), 0);
	assert_int_equal(aalr_shm_publish(f->owner), 0);
}

/* The segment's header through a mapping of our own, to forge it. */
static struct shm_header *raw_header(struct fx *f, size_t *size)
{
	int fd = shm_open(f->name, O_RDWR, 0);
	struct stat st;
	void *p;

	assert_true(fd >= 0);
	assert_int_equal(fstat(fd, &st), 0);
	p = mmap(NULL, (size_t)st.st_size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
	close(fd);
	assert_true(p != MAP_FAILED);
	*size = (size_t)st.st_size;
	return p;
}

static int attach_rw(struct fx *f, struct aalr_shm **out)
{
	*out = NULL;
	return aalr_shm_attach(out, &f->cfg, AALR_SHM_READ_WRITE, f->err, sizeof(f->err));
}

static void chmod_segment(struct fx *f, mode_t mode)
{
	int fd = shm_open(f->name, O_RDWR, 0);

	assert_true(fd >= 0);
	assert_int_equal(fchmod(fd, mode), 0);
	close(fd);
}

static void create_then_attach_shares_the_regions(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *rw, *ro;
	struct aalr_shm_info info;
	size_t size1, size7, size_ro;
	struct timespec now;
	char boot[40] = {0};
	FILE *bf;
	unsigned char *a, *b;

	create_published(f);
	a = aalr_shm_region(f->owner, 7, &size7);
	assert_non_null(a);
	assert_int_equal(size7, 10000);
	assert_non_null(aalr_shm_region(f->owner, 1, &size1));
	assert_int_equal(size1, 4480);
	assert_null(aalr_shm_region(f->owner, 3, NULL));
	assert_int_equal((uintptr_t)a % AALR_SHM_REGION_ALIGN, 0);
	memset(a, 0x5A, size7);

	assert_int_equal(attach_rw(f, &rw), 0);
	assert_string_equal(f->err, "");
	b = aalr_shm_region(rw, 7, NULL);
	assert_int_equal(b[0], 0x5A);
	assert_int_equal(b[9999], 0x5A);
	b[5] = 1;
	assert_int_equal(a[5], 1);

	assert_int_equal(aalr_shm_attach(&ro, &f->cfg, AALR_SHM_READ_ONLY, f->err, sizeof(f->err)), 0);
	assert_int_equal(((unsigned char *)aalr_shm_region(ro, 7, &size_ro))[5], 1);
	aalr_shm_info(ro, &info);
	assert_string_equal(info.name, f->name);
	assert_int_equal(info.layout_version, AALR_SHM_LAYOUT_VERSION);
	assert_int_equal(info.creator_pid, getpid());
	assert_int_equal(info.creator_uid, geteuid());
	assert_int_equal(info.n_regions, 3);
	assert_true(info.read_only);
	assert_false(info.creator);
	assert_int_equal(info.total_size % 4096, 0);
	bf = fopen("/proc/sys/kernel/random/boot_id", "r");
	assert_non_null(bf);
	assert_non_null(fgets(boot, sizeof(boot), bf));
	fclose(bf);
	boot[36] = '\0';
	assert_string_equal(info.boot_id, boot);
	clock_gettime(CLOCK_REALTIME, &now);
	assert_true(info.created_realtime_ns <= (uint64_t)now.tv_sec * 1000000000u + (uint64_t)now.tv_nsec);
	assert_true(info.created_realtime_ns + 60ull * 1000000000u >
		    (uint64_t)now.tv_sec * 1000000000u);
	assert_true(aalr_shm_creator_alive(ro));
	aalr_shm_close(ro);
	aalr_shm_close(rw);
}

static void segment_is_created_with_mode_0600_despite_the_umask(void **state)
{
	struct fx *f = *state;
	struct stat st;
	mode_t old = umask(0);
	int fd;

	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), 0);
	umask(old);
	fd = shm_open(f->name, O_RDONLY, 0);
	assert_true(fd >= 0);
	assert_int_equal(fstat(fd, &st), 0);
	close(fd);
	assert_int_equal(st.st_mode & 0777, 0600);
	assert_int_equal(st.st_uid, geteuid());
}

static void group_segment_is_0660_and_needs_the_group_on_attach(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	struct stat st;
	int fd;

	f->cfg.use_group = true;
	f->cfg.group = getegid();
	create_published(f);
	fd = shm_open(f->name, O_RDONLY, 0);
	assert_int_equal(fstat(fd, &st), 0);
	close(fd);
	assert_int_equal(st.st_mode & 0777, 0660);
	assert_int_equal(st.st_gid, getegid());
	assert_int_equal(attach_rw(f, &s), 0);
	aalr_shm_close(s);

	f->cfg.use_group = false;
	assert_int_equal(attach_rw(f, &s), -EACCES);
	assert_non_null(strstr(f->err, "no group is configured"));
	f->cfg.use_group = true;
	f->cfg.group = getegid() + 1;
	assert_int_equal(attach_rw(f, &s), -EPERM);
	assert_non_null(strstr(f->err, "group"));
	assert_null(s);
}

static void attach_refuses_a_missing_segment(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;

	assert_int_equal(attach_rw(f, &s), -ENOENT);
	assert_non_null(strstr(f->err, "is aalr-rt running?"));
}

static void attach_refuses_until_published(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;

	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), 0);
	assert_int_equal(attach_rw(f, &s), -EAGAIN);
	assert_non_null(strstr(f->err, "still being set up"));
	assert_int_equal(aalr_shm_publish(f->owner), 0);
	assert_int_equal(attach_rw(f, &s), 0);
	assert_int_equal(aalr_shm_publish(s), -EPERM);
	aalr_shm_close(s);
}

static void attach_refuses_bad_magic(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	size_t size;
	struct shm_header *h;

	create_published(f);
	h = raw_header(f, &size);
	h->magic = 0x1234;
	assert_int_equal(attach_rw(f, &s), -EBADMSG);
	assert_non_null(strstr(f->err, "not an aalr segment"));
	munmap(h, size);
}

static void attach_refuses_another_layout_version(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	size_t size;
	struct shm_header *h;

	create_published(f);
	h = raw_header(f, &size);
	h->layout_version = AALR_SHM_LAYOUT_VERSION + 1;
	assert_int_equal(attach_rw(f, &s), -EPROTONOSUPPORT);
	assert_non_null(strstr(f->err, "layout version 2"));
	munmap(h, size);
}

static void attach_refuses_a_wrong_size(void **state)
{
	struct fx *f = *state;
	struct aalr_shm_region_spec other[3];
	struct aalr_shm *s;
	int fd;

	create_published(f);
	/* A region of another size: the layouts disagree. */
	memcpy(other, layout, sizeof(other));
	other[1].size = 208;
	f->cfg.regions = other;
	assert_int_equal(attach_rw(f, &s), -EMSGSIZE);
	assert_non_null(strstr(f->err, "region 1"));
	/* Same size, other kind. */
	other[1].size = 200;
	other[1].kind = AALR_SHM_KIND_RAW;
	assert_int_equal(attach_rw(f, &s), -EMSGSIZE);
	/* Fewer regions. */
	f->cfg.regions = layout;
	f->cfg.n_regions = 2;
	assert_int_equal(attach_rw(f, &s), -EMSGSIZE);
	f->cfg.n_regions = 3;
	/* The segment grown behind the header's back. */
	fd = shm_open(f->name, O_RDWR, 0);
	assert_int_equal(ftruncate(fd, 1 << 20), 0);
	close(fd);
	assert_int_equal(attach_rw(f, &s), -EMSGSIZE);
	/* Shrunk below its header. */
	fd = shm_open(f->name, O_RDWR, 0);
	assert_int_equal(ftruncate(fd, 64), 0);
	close(fd);
	assert_int_equal(attach_rw(f, &s), -EMSGSIZE);
}

static void attach_refuses_a_corrupt_region_table(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	size_t size;
	struct shm_header *h;

	create_published(f);
	h = raw_header(f, &size);
	h->regions[2].offset = size - 128; /* runs off the end */
	assert_int_equal(attach_rw(f, &s), -EBADMSG);
	h->regions[2].offset = h->regions[0].offset; /* overlaps */
	assert_int_equal(attach_rw(f, &s), -EBADMSG);
	munmap(h, size);
}

static void attach_refuses_mode_0666(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;

	create_published(f);
	chmod_segment(f, 0666);
	assert_int_equal(attach_rw(f, &s), -EACCES);
	assert_non_null(strstr(f->err, "mode 0666"));
	assert_int_equal(aalr_shm_attach(&s, &f->cfg, AALR_SHM_READ_ONLY, f->err, sizeof(f->err)), -EACCES);
	chmod_segment(f, 0604);
	assert_int_equal(attach_rw(f, &s), -EACCES);
}

static void attach_refuses_another_owner(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	int fd;

	create_published(f);
	/* Expecting another owner than the one it has. */
	f->cfg.owner_set = true;
	f->cfg.owner = geteuid() + 1000;
	assert_int_equal(attach_rw(f, &s), -EPERM);
	assert_non_null(strstr(f->err, "belongs to uid"));
	f->cfg.owner_set = false;
	if (geteuid() != 0) {
		skip();
		return;
	}
	/* Really owned by someone else (needs root to give it away). */
	fd = shm_open(f->name, O_RDWR, 0);
	assert_int_equal(fchown(fd, 65534, (gid_t)-1), 0);
	close(fd);
	assert_int_equal(attach_rw(f, &s), -EPERM);
}

/* A pid that is certainly not running: a child that has been reaped. */
static pid_t dead_pid(void)
{
	pid_t pid = fork();

	if (pid == 0)
		_exit(0);
	assert_true(pid > 0);
	assert_int_equal(waitpid(pid, NULL, 0), pid);
	return pid;
}

static void attach_refuses_a_segment_whose_creator_died(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	size_t size;
	struct shm_header *h;

	create_published(f);
	h = raw_header(f, &size);
	h->creator_pid = dead_pid();
	assert_int_equal(attach_rw(f, &s), -ESTALE);
	assert_non_null(strstr(f->err, "has exited"));
	/* Same pid, other start time: the pid was reused. */
	h->creator_pid = getpid();
	h->creator_start_ticks += 1;
	assert_int_equal(attach_rw(f, &s), -ESTALE);
	munmap(h, size);
}

static void attach_refuses_a_segment_from_another_boot(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;
	size_t size;
	struct shm_header *h;

	create_published(f);
	h = raw_header(f, &size);
	h->boot_id[0] = h->boot_id[0] == '0' ? '1' : '0';
	assert_int_equal(attach_rw(f, &s), -ESTALE);
	assert_non_null(strstr(f->err, "another boot"));
	munmap(h, size);
}

static void create_refuses_a_live_segment(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *second = NULL;

	create_published(f);
	assert_int_equal(aalr_shm_create(&second, &f->cfg, f->err, sizeof(f->err)), -EEXIST);
	assert_non_null(strstr(f->err, "is in use"));
	assert_null(second);
}

static void create_replaces_a_stale_segment_of_its_owner(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *first, *s;
	size_t size;
	struct shm_header *h;
	pid_t gone = dead_pid();

	assert_int_equal(aalr_shm_create(&first, &f->cfg, f->err, sizeof(f->err)), 0);
	h = raw_header(f, &size);
	h->creator_pid = gone;
	munmap(h, size);
	/* The stale segment's creator is gone; the owner may replace it. */
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), 0);
	{
		struct aalr_shm_info info;

		aalr_shm_info(f->owner, &info);
		assert_int_equal(info.replaced_pid, gone);
	}
	assert_int_equal(aalr_shm_publish(f->owner), 0);
	assert_int_equal(attach_rw(f, &s), 0);
	aalr_shm_close(s);
	/* Closing the replaced handle must not unlink its successor. */
	aalr_shm_close(first);
	assert_int_equal(attach_rw(f, &s), 0);
	aalr_shm_close(s);
}

static void create_leaves_a_stale_segment_of_another_user_alone(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *first;
	size_t size;
	struct shm_header *h;
	int fd;

	if (geteuid() != 0) {
		skip();
		return;
	}
	assert_int_equal(aalr_shm_create(&first, &f->cfg, f->err, sizeof(f->err)), 0);
	h = raw_header(f, &size);
	h->creator_pid = dead_pid();
	munmap(h, size);
	fd = shm_open(f->name, O_RDWR, 0);
	assert_int_equal(fchown(fd, 65534, (gid_t)-1), 0);
	close(fd);
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EPERM);
	assert_non_null(strstr(f->err, "not replacing it"));
	assert_null(f->owner);
	aalr_shm_close(first);
}

static void create_leaves_a_foreign_segment_alone(void **state)
{
	struct fx *f = *state;
	int fd = shm_open(f->name, O_RDWR | O_CREAT | O_EXCL, 0600);

	assert_true(fd >= 0);
	assert_int_equal(write(fd, "not ours, just junk", 19), 19);
	close(fd);
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EEXIST);
	assert_non_null(strstr(f->err, "not an aalr segment"));
}

static void create_rejects_bad_names_and_layouts(void **state)
{
	struct fx *f = *state;
	struct aalr_shm_region_spec dup[2] = {layout[0], layout[0]};

	f->cfg.name = "no-slash";
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EINVAL);
	f->cfg.name = "/a/b";
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EINVAL);
	f->cfg.name = f->name;
	f->cfg.n_regions = 0;
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EINVAL);
	f->cfg.regions = dup;
	f->cfg.n_regions = 2;
	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), -EINVAL);
	assert_non_null(strstr(f->err, "appears twice"));
	assert_null(f->owner);
}

static void creator_close_unlinks_and_attacher_close_does_not(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *s;

	create_published(f);
	assert_int_equal(attach_rw(f, &s), 0);
	aalr_shm_close(s);
	assert_int_equal(attach_rw(f, &s), 0);
	aalr_shm_close(s);
	aalr_shm_close(f->owner);
	f->owner = NULL;
	assert_int_equal(attach_rw(f, &s), -ENOENT);
	aalr_shm_close(NULL);
}

#define EXIT_ON_SEGV 42

/* Installed after the sanitizers' own handlers, so every build reports the
 * fault the same way: exit status 42. */
static void on_segv(int sig)
{
	(void)sig;
	_exit(EXIT_ON_SEGV);
}

static void read_only_mapping_faults_on_write(void **state)
{
	struct fx *f = *state;
	int status;
	pid_t pid;

	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	create_published(f);
	pid = fork();
	if (pid == 0) {
		struct aalr_shm *ro;
		volatile unsigned char *p;

		signal(SIGSEGV, on_segv);
		if (aalr_shm_attach(&ro, &f->cfg, AALR_SHM_READ_ONLY, NULL, 0) != 0)
			_exit(2);
		p = aalr_shm_region(ro, 7, NULL);
		if (p[0] != 0)
			_exit(3);
		p[0] = 1; /* must fault */
		_exit(4);
	}
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), EXIT_ON_SEGV);
	assert_int_equal(((unsigned char *)aalr_shm_region(f->owner, 7, NULL))[0], 0);
}

/* ---- SEALED: a memfd handed over a UNIX socket ---- */

static int setup_sealed(void **state)
{
	static int counter;
	struct fx *f;

	setup(state);
	f = *state;
	snprintf(f->sock, sizeof(f->sock), "/tmp/aalr-test-%d-%d.sock", (int)getpid(),
		 counter++);
	unlink(f->sock);
	f->cfg.transport = AALR_SHM_SEALED;
	f->cfg.socket_path = f->sock;
	return 0;
}

static int teardown_sealed(void **state)
{
	struct fx *f = *state;

	if (f->server > 0)
		(void)aalr_reap_bounded(f->server, 20000);
	unlink(f->sock);
	return teardown(state);
}

/*
 * A forked copy of the creator answers @n attachers and exits with the
 * last aalr_shm_serve_one() result negated (200: nobody came within 10 s),
 * so the test process itself can attach through the socket.
 */
static void serve_in_child(struct fx *f, int n)
{
	pid_t pid = fork();

	assert_true(pid >= 0);
	if (pid == 0) {
		int ret = 0;

		for (int i = 0; i < n; i++) {
			struct pollfd p = {aalr_shm_serve_fd(f->owner), POLLIN, 0};

			if (poll(&p, 1, 10000) != 1)
				_exit(200);
			ret = aalr_shm_serve_one(f->owner);
		}
		_exit(-ret);
	}
	f->server = pid;
}

/* The server's exit: what its last aalr_shm_serve_one() returned. */
static int server_result(struct fx *f)
{
	int status = aalr_reap_bounded(f->server, 20000);

	f->server = 0;
	assert_true(status != -1 && WIFEXITED(status));
	return -WEXITSTATUS(status);
}

static void sealed_segment_is_handed_over_the_socket_and_shares_the_regions(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *peer;
	struct aalr_shm_info info;
	struct stat st;
	unsigned char *mine, *theirs;

	create_published(f);
	/* It has no name anyone could open. */
	assert_int_equal(shm_open(f->name, O_RDWR, 0), -1);
	assert_int_equal(errno, ENOENT);
	assert_int_equal(lstat(f->sock, &st), 0);
	assert_true(S_ISSOCK(st.st_mode));
	assert_int_equal(st.st_mode & 0777, 0600);
	serve_in_child(f, 1);
	assert_int_equal(aalr_shm_attach(&peer, &f->cfg, AALR_SHM_READ_WRITE, f->err,
					 sizeof(f->err)), 0);
	assert_string_equal(f->err, "");
	assert_int_equal(server_result(f), 0);
	mine = aalr_shm_region(f->owner, 7, NULL);
	theirs = aalr_shm_region(peer, 7, NULL);
	theirs[9999] = 0x5a;
	assert_int_equal(mine[9999], 0x5a);
	aalr_shm_info(peer, &info);
	assert_int_equal(info.creator_pid, getpid());
	assert_false(info.creator);
	aalr_shm_close(peer);
}

static void sealed_read_only_attacher_faults_on_write(void **state)
{
	struct fx *f = *state;
	int status;
	pid_t pid;

	AALR_EMU_SKIP(AALR_EMU_WHY_PROC_STAT);
	create_published(f);
	serve_in_child(f, 1);
	pid = fork();
	if (pid == 0) {
		struct aalr_shm *ro;
		volatile unsigned char *p;

		signal(SIGSEGV, on_segv);
		if (aalr_shm_attach(&ro, &f->cfg, AALR_SHM_READ_ONLY, NULL, 0) != 0)
			_exit(2);
		p = aalr_shm_region(ro, 7, NULL);
		if (p[0] != 0)
			_exit(3);
		p[0] = 1; /* must fault */
		_exit(4);
	}
	status = aalr_reap_bounded(pid, 20000);
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), EXIT_ON_SEGV);
	assert_int_equal(server_result(f), 0);
	assert_int_equal(((unsigned char *)aalr_shm_region(f->owner, 7, NULL))[0], 0);
}

static void sealed_attach_runs_every_header_check(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *peer = NULL;
	struct shm_header *h;

	assert_int_equal(aalr_shm_create(&f->owner, &f->cfg, f->err, sizeof(f->err)), 0);
	serve_in_child(f, 1);
	assert_int_equal(aalr_shm_attach(&peer, &f->cfg, AALR_SHM_READ_WRITE, f->err,
					 sizeof(f->err)), -EAGAIN);
	assert_non_null(strstr(f->err, "still being set up"));
	assert_int_equal(server_result(f), 0);
	assert_int_equal(aalr_shm_publish(f->owner), 0);
	h = (struct shm_header *)((unsigned char *)aalr_shm_region(f->owner, 1, NULL) -
				  (sizeof(struct shm_header) + 127) / 128 * 128);
	h->magic ^= 1;
	serve_in_child(f, 1);
	assert_int_equal(aalr_shm_attach(&peer, &f->cfg, AALR_SHM_READ_WRITE, f->err,
					 sizeof(f->err)), -EBADMSG);
	assert_int_equal(server_result(f), 0);
	h->magic ^= 1;
	f->cfg.n_regions = 2;
	serve_in_child(f, 1);
	assert_int_equal(aalr_shm_attach(&peer, &f->cfg, AALR_SHM_READ_WRITE, f->err,
					 sizeof(f->err)), -EMSGSIZE);
	assert_int_equal(server_result(f), 0);
	assert_null(peer);
}

static void sealed_attach_refuses_when_nobody_serves(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *peer = NULL;

	assert_int_equal(aalr_shm_attach(&peer, &f->cfg, AALR_SHM_READ_WRITE, f->err,
					 sizeof(f->err)), -ENOENT);
	assert_non_null(strstr(f->err, "is aalr-rt running?"));
	assert_null(peer);
}

static void sealed_create_refuses_a_live_socket_and_a_non_socket(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *second = NULL;
	struct stat st;
	int fd;

	create_published(f);
	assert_int_equal(aalr_shm_create(&second, &f->cfg, f->err, sizeof(f->err)), -EEXIST);
	assert_non_null(strstr(f->err, "in use"));
	assert_null(second);
	aalr_shm_close(f->owner);
	f->owner = NULL;
	/* close removed the socket; a plain file there is not ours to remove. */
	assert_int_equal(lstat(f->sock, &st), -1);
	fd = open(f->sock, O_CREAT | O_EXCL | O_WRONLY, 0600);
	assert_true(fd >= 0);
	close(fd);
	assert_int_equal(aalr_shm_create(&second, &f->cfg, f->err, sizeof(f->err)), -EEXIST);
	assert_non_null(strstr(f->err, "not a socket"));
	assert_int_equal(lstat(f->sock, &st), 0);
	assert_true(S_ISREG(st.st_mode));
}

static void sealed_create_replaces_a_stale_socket(void **state)
{
	struct fx *f = *state;
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	int fd = socket(AF_UNIX, SOCK_STREAM, 0);

	/* A creator that died leaves its bound socket behind, nobody listening. */
	memcpy(a.sun_path, f->sock, strlen(f->sock));
	assert_true(fd >= 0);
	assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0);
	close(fd);
	create_published(f);
	assert_true(aalr_shm_serve_fd(f->owner) >= 0);
}

static void serving_needs_a_sealed_creator_and_never_blocks(void **state)
{
	struct fx *f = *state;
	struct aalr_shm *posix;
	struct aalr_shm_config cfg = f->cfg;

	cfg.transport = AALR_SHM_POSIX;
	assert_int_equal(aalr_shm_create(&posix, &cfg, NULL, 0), 0);
	assert_int_equal(aalr_shm_serve_fd(posix), -EPERM);
	assert_int_equal(aalr_shm_serve_one(posix), -EPERM);
	aalr_shm_close(posix);
	create_published(f);
	assert_int_equal(aalr_shm_serve_one(f->owner), -EAGAIN);
	cfg.transport = 7;
	assert_int_equal(aalr_shm_create(&posix, &cfg, NULL, 0), -EINVAL);
}

static void a_peer_that_says_nothing_is_dropped_within_the_bound(void **state)
{
	struct fx *f = *state;
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	int fd = socket(AF_UNIX, SOCK_STREAM, 0);
	char c;

	create_published(f);
	memcpy(a.sun_path, f->sock, strlen(f->sock));
	assert_true(fd >= 0);
	assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(aalr_shm_serve_one(f->owner), -EPROTO);
	/* Closed without an fd. */
	assert_int_equal(read(fd, &c, 1), 0);
	close(fd);
}

/* Root only: a child becomes uid/gid 65534 and tries to attach. */
static int attach_as_nobody(struct fx *f)
{
	pid_t pid = fork();
	int status;

	assert_true(pid >= 0);
	if (pid == 0) {
		struct aalr_shm *peer;
		struct aalr_shm_config cfg = f->cfg;

		cfg.owner_set = true;
		cfg.owner = 0;
		if (setgroups(0, NULL) < 0 || setresgid(65534, 65534, 65534) < 0 ||
		    setresuid(65534, 65534, 65534) < 0)
			_exit(100);
		_exit(-aalr_shm_attach(&peer, &cfg, AALR_SHM_READ_WRITE, NULL, 0));
	}
	status = aalr_reap_bounded(pid, 20000);
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_not_equal(WEXITSTATUS(status), 100);
	return -WEXITSTATUS(status);
}

static void a_peer_of_another_user_gets_no_fd(void **state)
{
	struct fx *f = *state;

	if (geteuid() != 0)
		skip();
	create_published(f);
	/* The socket's mode keeps it out... */
	assert_int_equal(attach_as_nobody(f), -EACCES);
	/* ...and where the mode lets it in, SO_PEERCRED does. */
	assert_int_equal(chmod(f->sock, 0666), 0);
	serve_in_child(f, 1);
	assert_int_equal(attach_as_nobody(f), -EPERM);
	assert_int_equal(server_result(f), -EACCES);
}

#define T(fn) cmocka_unit_test_setup_teardown(fn, setup, teardown)
#define S(fn) cmocka_unit_test_setup_teardown(fn, setup_sealed, teardown_sealed)

int main(void)
{
	const struct CMUnitTest tests[] = {
		T(create_then_attach_shares_the_regions),
		T(segment_is_created_with_mode_0600_despite_the_umask),
		T(group_segment_is_0660_and_needs_the_group_on_attach),
		T(attach_refuses_a_missing_segment),
		T(attach_refuses_until_published),
		T(attach_refuses_bad_magic),
		T(attach_refuses_another_layout_version),
		T(attach_refuses_a_wrong_size),
		T(attach_refuses_a_corrupt_region_table),
		T(attach_refuses_mode_0666),
		T(attach_refuses_another_owner),
		T(attach_refuses_a_segment_whose_creator_died),
		T(attach_refuses_a_segment_from_another_boot),
		T(create_refuses_a_live_segment),
		T(create_replaces_a_stale_segment_of_its_owner),
		T(create_leaves_a_stale_segment_of_another_user_alone),
		T(create_leaves_a_foreign_segment_alone),
		T(create_rejects_bad_names_and_layouts),
		T(creator_close_unlinks_and_attacher_close_does_not),
		T(read_only_mapping_faults_on_write),
		S(sealed_segment_is_handed_over_the_socket_and_shares_the_regions),
		S(sealed_read_only_attacher_faults_on_write),
		S(sealed_attach_runs_every_header_check),
		S(sealed_attach_refuses_when_nobody_serves),
		S(sealed_create_refuses_a_live_socket_and_a_non_socket),
		S(sealed_create_replaces_a_stale_socket),
		S(serving_needs_a_sealed_creator_and_never_blocks),
		S(a_peer_that_says_nothing_is_dropped_within_the_bound),
		S(a_peer_of_another_user_gets_no_fd),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

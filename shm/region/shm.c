/* SPDX-License-Identifier: MIT */
#include "aalr_err.h"
#include "aalr_shm.h"
#include "shm_layout.h"
#include "shm_sock.h"

#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

struct aalr_shm {
	char name[64];
	struct shm_header *hdr;
	size_t size;
	ino_t ino;
	bool read_only;
	bool creator;
	int32_t replaced_pid;
	/* SEALED creator only; -1 otherwise. */
	int listen_fd;
	int rw_fd, ro_fd;
	ino_t sock_ino;
	char sock_path[108];
	struct aalr_shm__peer_rule rule;
};

/* Seals an attacher insists on: with them nobody can shrink the file under
 * a mapping (SIGBUS) or change them back. */
#define SHM_SEALS (F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL)

/* Where the [init] calls' one-line reason goes (the caller's err/errlen),
 * and what create replaced, carried through the helpers below. */
struct shm_why {
	char *err;
	size_t len;
	int32_t replaced_pid;
};

static int fail(struct shm_why *w, int err, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static int fail(struct shm_why *w, int err, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	err = aalr_vfail(w->err, w->len, err, fmt, ap);
	va_end(ap);
	return err;
}

static struct shm_why why_start(char *err, size_t errlen)
{
	if (err && errlen)
		err[0] = '\0';
	return (struct shm_why){.err = err, .len = errlen};
}

static int read_small_file(const char *path, char *buf, size_t len)
{
	int fd = open(path, O_RDONLY | O_CLOEXEC);
	ssize_t n;

	if (fd < 0)
		return -errno;
	n = read(fd, buf, len - 1);
	close(fd);
	if (n < 0)
		return -errno;
	buf[n] = '\0';
	return (int)n;
}

static int read_boot_id(char out[40])
{
	int n = read_small_file("/proc/sys/kernel/random/boot_id", out, 40);

	if (n < 0)
		return n;
	out[strcspn(out, "\n")] = '\0';
	return 0;
}

/* Start time of @pid in clock ticks since boot (stat field 22). */
static int proc_start_ticks(pid_t pid, uint64_t *ticks)
{
	char path[64], buf[1024], *p;
	int field = 2, n;

	snprintf(path, sizeof(path), "/proc/%d/stat", (int)pid);
	n = read_small_file(path, buf, sizeof(buf));
	if (n < 0)
		return n;
	/* The command name (field 2) may hold spaces and ')': skip to the last. */
	p = strrchr(buf, ')');
	if (!p)
		return -EINVAL;
	while (*p && field < 22) {
		if (*p++ == ' ')
			field++;
	}
	if (field != 22 || sscanf(p, "%" SCNu64, ticks) != 1)
		return -EINVAL;
	return 0;
}

static bool same_boot(const struct shm_header *h)
{
	char boot[40];

	return read_boot_id(boot) == 0 && strncmp(boot, h->boot_id, sizeof(boot)) == 0;
}

static bool creator_alive(const struct shm_header *h)
{
	uint64_t ticks;

	if (!same_boot(h) || h->creator_pid <= 0)
		return false;
	if (proc_start_ticks(h->creator_pid, &ticks) < 0)
		return false;
	return ticks == h->creator_start_ticks;
}

static const char *shm_name(const struct aalr_shm_config *cfg)
{
	return cfg->name ? cfg->name : AALR_SHM_DEFAULT_NAME;
}

static int check_name(const char *name, struct shm_why *w)
{
	size_t len = strlen(name);

	if (name[0] != '/' || len < 2 || len >= sizeof(((struct aalr_shm *)0)->name) ||
	    strchr(name + 1, '/'))
		return fail(w, -EINVAL,
			    "shared memory name '%s' must be '/' and 1..62 characters without '/'",
			    name);
	return 0;
}

static int check_layout(const struct aalr_shm_config *cfg, struct shm_why *w)
{
	if (!cfg->regions || cfg->n_regions == 0 || cfg->n_regions > AALR_SHM_MAX_REGIONS)
		return fail(w, -EINVAL, "layout must have 1..%u regions, has %u",
			    AALR_SHM_MAX_REGIONS, cfg->n_regions);
	for (uint32_t i = 0; i < cfg->n_regions; i++) {
		if (cfg->regions[i].size == 0 || cfg->regions[i].size > (1ull << 40))
			return fail(w, -EINVAL, "region %u has size %" PRIu64,
				    cfg->regions[i].id, cfg->regions[i].size);
		for (uint32_t j = 0; j < i; j++)
			if (cfg->regions[j].id == cfg->regions[i].id)
				return fail(w, -EINVAL, "region id %u appears twice",
					    cfg->regions[i].id);
	}
	return check_name(shm_name(cfg), w);
}

static uint64_t align_up(uint64_t v, uint64_t a)
{
	return (v + a - 1) / a * a;
}

static size_t layout_total(const struct aalr_shm_config *cfg)
{
	uint64_t off = align_up(sizeof(struct shm_header), AALR_SHM_REGION_ALIGN);

	for (uint32_t i = 0; i < cfg->n_regions; i++)
		off = align_up(off + cfg->regions[i].size, AALR_SHM_REGION_ALIGN);
	return align_up(off, (uint64_t)sysconf(_SC_PAGESIZE));
}

static int fill_header(struct shm_header *h, const struct aalr_shm_config *cfg,
		       size_t total)
{
	uint64_t off = align_up(sizeof(*h), AALR_SHM_REGION_ALIGN);
	struct timespec now;
	int ret;

	h->magic = SHM_MAGIC;
	h->layout_version = AALR_SHM_LAYOUT_VERSION;
	h->header_size = sizeof(*h);
	h->total_size = total;
	h->creator_pid = getpid();
	h->creator_uid = geteuid();
	ret = proc_start_ticks(getpid(), &h->creator_start_ticks);
	if (ret < 0)
		return ret;
	ret = read_boot_id(h->boot_id);
	if (ret < 0)
		return ret;
	clock_gettime(CLOCK_REALTIME, &now);
	h->created_realtime_ns = (uint64_t)now.tv_sec * 1000000000u + (uint64_t)now.tv_nsec;
	h->n_regions = cfg->n_regions;
	for (uint32_t i = 0; i < cfg->n_regions; i++) {
		h->regions[i] = (struct shm_region_entry){
			.id = cfg->regions[i].id,
			.kind = cfg->regions[i].kind,
			.offset = off,
			.size = cfg->regions[i].size,
		};
		off = align_up(off + cfg->regions[i].size, AALR_SHM_REGION_ALIGN);
	}
	atomic_store_explicit(&h->state, STATE_INITIALISING, memory_order_relaxed);
	return 0;
}

/*
 * The name exists. Decide whether it is a stale segment of ours (return 0:
 * the caller unlinks it) or must be left alone (return the error).
 */
static int judge_existing(const char *name, struct shm_why *w)
{
	struct shm_header h;
	struct stat st;
	ssize_t n;
	int fd, ret;

	fd = shm_open(name, O_RDONLY, 0);
	if (fd < 0)
		return fail(w, -errno, "%s exists but cannot be opened: %s", name,
			    strerror(errno));
	if (fstat(fd, &st) < 0) {
		ret = fail(w, -errno, "fstat %s: %s", name, strerror(errno));
		goto out;
	}
	if (st.st_uid != geteuid()) {
		ret = fail(w, -EPERM,
			   "%s exists and belongs to uid %u, not to us (uid %u): not replacing it",
			   name, (unsigned)st.st_uid, (unsigned)geteuid());
		goto out;
	}
	if (st.st_size == 0) {
		/* Our creator died between shm_open and ftruncate. */
		w->replaced_pid = -1;
		ret = 0;
		goto out;
	}
	memset(&h, 0, sizeof(h));
	n = pread(fd, &h, sizeof(h), 0);
	if (n < (ssize_t)offsetof(struct shm_header, created_realtime_ns) ||
	    h.magic != SHM_MAGIC) {
		ret = fail(w, -EEXIST,
			   "%s exists and is not an aalr segment: remove /dev/shm%s if it is junk",
			   name, name);
		goto out;
	}
	if (creator_alive(&h)) {
		ret = fail(w, -EEXIST, "%s is in use: its creator pid %d is running", name,
			   (int)h.creator_pid);
		goto out;
	}
	w->replaced_pid = h.creator_pid;
	ret = 0;
out:
	close(fd);
	return ret;
}

static int open_exclusive(const char *name, mode_t mode, struct shm_why *w)
{
	for (int attempt = 0; attempt < 2; attempt++) {
		int fd = shm_open(name, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, mode);
		int ret;

		if (fd >= 0)
			return fd;
		if (errno != EEXIST)
			return fail(w, -errno, "shm_open %s: %s", name, strerror(errno));
		ret = judge_existing(name, w);
		if (ret < 0)
			return ret;
		if (shm_unlink(name) < 0 && errno != ENOENT)
			return fail(w, -errno, "shm_unlink stale %s: %s", name,
				    strerror(errno));
	}
	return fail(w, -EEXIST, "%s was created again by someone else while replacing it",
		    name);
}

static const char *sock_path(const struct aalr_shm_config *cfg)
{
	return cfg->socket_path ? cfg->socket_path : AALR_SHM_DEFAULT_SOCKET;
}

/* A read-only fd on the same memfd, for read-only attachers: with it they
 * can map it only for reading, and cannot resize it at all. */
static int reopen_read_only(int fd)
{
	char path[64];
	int ro;

	snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
	ro = open(path, O_RDONLY | O_CLOEXEC);
	return ro < 0 ? -errno : ro;
}

/* The SEALED half of aalr_shm_create(): a sized, sealed, formatted memfd
 * and the socket that hands it out. */
static int create_sealed(struct aalr_shm *s, const struct aalr_shm_config *cfg, mode_t mode,
			 size_t total, struct shm_why *w)
{
	const char *name = shm_name(cfg);
	void *base;
	int fd, ret;

	fd = memfd_create(name + 1, MFD_CLOEXEC | MFD_ALLOW_SEALING);
	if (fd < 0)
		return fail(w, -errno, "memfd_create %s: %s", name, strerror(errno));
	if (fchmod(fd, mode) < 0 || (cfg->use_group && fchown(fd, (uid_t)-1, cfg->group) < 0)) {
		ret = fail(w, -errno, "set mode %04o of %s: %s", mode, name, strerror(errno));
		goto err_close;
	}
	if (ftruncate(fd, (off_t)total) < 0 || fcntl(fd, F_ADD_SEALS, SHM_SEALS) < 0) {
		ret = fail(w, -errno, "size and seal %s at %zu bytes: %s", name, total,
			   strerror(errno));
		goto err_close;
	}
	base = mmap(NULL, total, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
	if (base == MAP_FAILED) {
		ret = fail(w, -errno, "mmap %s: %s", name, strerror(errno));
		goto err_close;
	}
	ret = fill_header(base, cfg, total);
	if (ret < 0) {
		fail(w, ret, "read own identity from /proc: %s", strerror(-ret));
		goto err_unmap;
	}
	ret = reopen_read_only(fd);
	if (ret < 0) {
		fail(w, ret, "reopen %s read-only: %s", name, strerror(-ret));
		goto err_unmap;
	}
	s->ro_fd = ret;
	s->rule = (struct aalr_shm__peer_rule){geteuid(), cfg->use_group, cfg->group};
	ret = aalr_shm__listen(sock_path(cfg), mode, &s->rule, &s->sock_ino, w->err, w->len);
	if (ret < 0)
		goto err_close_ro;
	s->listen_fd = ret;
	s->rw_fd = fd;
	snprintf(s->sock_path, sizeof(s->sock_path), "%s", sock_path(cfg));
	s->hdr = base;
	s->size = total;
	return 0;

err_close_ro:
	close(s->ro_fd);
	s->ro_fd = -1;
err_unmap:
	munmap(base, total);
err_close:
	close(fd);
	return ret;
}

int aalr_shm_create(struct aalr_shm **out, const struct aalr_shm_config *cfg, char *err,
		    size_t errlen)
{
	struct shm_why why = why_start(err, errlen), *w = &why;
	mode_t mode = cfg && cfg->use_group ? 0660 : 0600;
	struct aalr_shm *s;
	struct stat st;
	const char *name;
	size_t total;
	void *base;
	int fd, ret;

	if (!out || !cfg)
		return fail(w, -EINVAL, "aalr_shm_create: NULL argument");
	ret = check_layout(cfg, w);
	if (ret < 0)
		return ret;
	name = shm_name(cfg);
	total = layout_total(cfg);

	if (cfg->transport != AALR_SHM_POSIX && cfg->transport != AALR_SHM_SEALED)
		return fail(w, -EINVAL, "unknown transport %d", (int)cfg->transport);

	s = calloc(1, sizeof(*s));
	if (!s)
		return fail(w, -ENOMEM, "out of memory");
	s->listen_fd = s->rw_fd = s->ro_fd = -1;
	snprintf(s->name, sizeof(s->name), "%s", name);
	s->creator = true;
	if (cfg->transport == AALR_SHM_SEALED) {
		ret = create_sealed(s, cfg, mode, total, w);
		if (ret < 0)
			goto err_free;
		*out = s;
		return 0;
	}
	fd = open_exclusive(name, mode, w);
	if (fd < 0) {
		ret = fd;
		goto err_free;
	}
	/* shm_open applies the umask: set the mode we mean. */
	if (fchmod(fd, mode) < 0) {
		ret = fail(w, -errno, "fchmod %s %04o: %s", name, mode, strerror(errno));
		goto err_unlink;
	}
	if (cfg->use_group && fchown(fd, (uid_t)-1, cfg->group) < 0) {
		ret = fail(w, -errno, "give %s to group %u: %s", name,
			   (unsigned)cfg->group, strerror(errno));
		goto err_unlink;
	}
	if (ftruncate(fd, (off_t)total) < 0 || fstat(fd, &st) < 0) {
		ret = fail(w, -errno, "size %s to %zu bytes: %s", name, total,
			   strerror(errno));
		goto err_unlink;
	}
	base = mmap(NULL, total, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
	if (base == MAP_FAILED) {
		ret = fail(w, -errno, "mmap %s: %s", name, strerror(errno));
		goto err_unlink;
	}
	ret = fill_header(base, cfg, total);
	if (ret < 0) {
		fail(w, ret, "read own identity from /proc: %s", strerror(-ret));
		goto err_unmap;
	}
	close(fd);
	snprintf(s->name, sizeof(s->name), "%s", name);
	s->hdr = base;
	s->size = total;
	s->ino = st.st_ino;
	s->creator = true;
	s->replaced_pid = w->replaced_pid;
	*out = s;
	return 0;

err_unmap:
	munmap(base, total);
err_unlink:
	shm_unlink(name);
	close(fd);
err_free:
	free(s);
	return ret;
}

int aalr_shm_publish(struct aalr_shm *s)
{
	if (!s || !s->creator)
		return -EPERM;
	/*
	 * Release pairs with the acquire load of state in validate_header():
	 * an attacher that sees READY sees the formatted regions.
	 */
	atomic_store_explicit(&s->hdr->state, STATE_READY, memory_order_release);
	return 0;
}

static int check_owner_mode(const char *name, const struct stat *st,
			    const struct aalr_shm_config *cfg, struct shm_why *w)
{
	uid_t owner = cfg->owner_set ? cfg->owner : geteuid();
	unsigned perms = st->st_mode & 0777;

	if (st->st_uid != owner)
		return fail(w, -EPERM, "%s belongs to uid %u, expected uid %u", name,
			    (unsigned)st->st_uid, (unsigned)owner);
	if (perms & 0007)
		return fail(w, -EACCES,
			    "%s has mode %04o: others may access it; expected 0600 (0660 with a group)",
			    name, perms);
	if ((perms & 0070) && !cfg->use_group)
		return fail(w, -EACCES,
			    "%s has mode %04o: group access but no group is configured", name,
			    perms);
	if ((perms & 0070) && st->st_gid != cfg->group)
		return fail(w, -EPERM, "%s belongs to group %u, expected group %u", name,
			    (unsigned)st->st_gid, (unsigned)cfg->group);
	return 0;
}

static int check_regions(const char *name, const struct shm_header *h,
			 const struct aalr_shm_config *cfg, struct shm_why *w)
{
	uint64_t end = h->header_size;

	if (h->n_regions == 0 || h->n_regions > AALR_SHM_MAX_REGIONS)
		return fail(w, -EBADMSG, "%s: region table has %u entries", name,
			    h->n_regions);
	for (uint32_t i = 0; i < h->n_regions; i++) {
		const struct shm_region_entry *e = &h->regions[i];

		if (e->offset % AALR_SHM_REGION_ALIGN || e->offset < end || e->size == 0 ||
		    e->size > h->total_size || e->offset > h->total_size - e->size)
			return fail(w, -EBADMSG,
				    "%s: region %u (offset %" PRIu64 ", size %" PRIu64
				    ") overlaps or lies outside the segment",
				    name, e->id, e->offset, e->size);
		end = e->offset + e->size;
	}
	if (h->n_regions != cfg->n_regions)
		return fail(w, -EMSGSIZE, "%s has %u regions, expected %u", name,
			    h->n_regions, cfg->n_regions);
	for (uint32_t i = 0; i < cfg->n_regions; i++) {
		const struct aalr_shm_region_spec *want = &cfg->regions[i];
		const struct shm_region_entry *e = &h->regions[i];

		if (e->id != want->id || e->kind != want->kind || e->size != want->size)
			return fail(w, -EMSGSIZE,
				    "%s: region %u is id %u kind %u size %" PRIu64
				    ", expected id %u kind %u size %" PRIu64,
				    name, i, e->id, e->kind, e->size, want->id, want->kind,
				    want->size);
	}
	return 0;
}

static int validate_header(const char *name, const struct shm_header *h, size_t size,
			   const struct aalr_shm_config *cfg, struct shm_why *w)
{
	if (h->magic != SHM_MAGIC)
		return fail(w, -EBADMSG, "%s is not an aalr segment (bad magic)", name);
	if (h->layout_version != AALR_SHM_LAYOUT_VERSION)
		return fail(w, -EPROTONOSUPPORT,
			    "%s has layout version %u, this program speaks %u", name,
			    h->layout_version, AALR_SHM_LAYOUT_VERSION);
	if (h->header_size != sizeof(*h) || h->total_size != size)
		return fail(w, -EMSGSIZE,
			    "%s is %zu bytes with a %u-byte header; its header says %" PRIu64
			    " and this program expects a %zu-byte header",
			    name, size, h->header_size, h->total_size, sizeof(*h));
	if (!same_boot(h))
		return fail(w, -ESTALE,
			    "%s is stale: created in another boot (%.36s) by pid %d", name,
			    h->boot_id, (int)h->creator_pid);
	if (!creator_alive(h))
		return fail(w, -ESTALE,
			    "%s is stale: its creator pid %d has exited; restart aalr-rt", name,
			    (int)h->creator_pid);
	/* Acquire pairs with the release store in aalr_shm_publish(). */
	if (atomic_load_explicit(&h->state, memory_order_acquire) != STATE_READY)
		return fail(w, -EAGAIN, "%s is still being set up by pid %d", name,
			    (int)h->creator_pid);
	if (layout_total(cfg) != size)
		return fail(w, -EMSGSIZE, "%s is %zu bytes, this layout needs %zu", name,
			    size, layout_total(cfg));
	return check_regions(name, h, cfg, w);
}

/* The segment's fd: by name (POSIX) or from its creator's socket (SEALED),
 * whose server must be the expected owner. */
static int open_for_attach(const struct aalr_shm_config *cfg, bool ro, struct shm_why *w)
{
	const char *name = shm_name(cfg);
	uid_t owner = cfg->owner_set ? cfg->owner : geteuid(), server;
	int fd;

	if (cfg->transport == AALR_SHM_SEALED) {
		fd = aalr_shm__fetch_fd(sock_path(cfg), !ro, &server, w->err, w->len);
		if (fd < 0)
			return fd;
		if (server != owner) {
			close(fd);
			return fail(w, -EPERM, "%s is served by uid %u, expected uid %u",
				    sock_path(cfg), (unsigned)server, (unsigned)owner);
		}
		return fd;
	}
	if (cfg->transport != AALR_SHM_POSIX)
		return fail(w, -EINVAL, "unknown transport %d", (int)cfg->transport);
	fd = shm_open(name, (ro ? O_RDONLY : O_RDWR) | O_CLOEXEC, 0);
	if (fd < 0) {
		if (errno == ENOENT)
			return fail(w, -ENOENT,
				    "no shared memory segment %s (is aalr-rt running?)", name);
		return fail(w, -errno, "shm_open %s: %s", name, strerror(errno));
	}
	return fd;
}

int aalr_shm_attach(struct aalr_shm **out, const struct aalr_shm_config *cfg,
		    enum aalr_shm_access access, char *err, size_t errlen)
{
	struct shm_why why = why_start(err, errlen), *w = &why;
	bool ro = access == AALR_SHM_READ_ONLY;
	struct aalr_shm *s;
	const char *name;
	struct stat st;
	void *base;
	int fd, ret;

	if (!out || !cfg || (access != AALR_SHM_READ_ONLY && access != AALR_SHM_READ_WRITE))
		return fail(w, -EINVAL, "aalr_shm_attach: bad argument");
	ret = check_layout(cfg, w);
	if (ret < 0)
		return ret;
	name = shm_name(cfg);

	fd = open_for_attach(cfg, ro, w);
	if (fd < 0)
		return fd;
	if (fstat(fd, &st) < 0) {
		ret = fail(w, -errno, "fstat %s: %s", name, strerror(errno));
		goto err_close;
	}
	ret = check_owner_mode(name, &st, cfg, w);
	if (ret < 0)
		goto err_close;
	if (cfg->transport == AALR_SHM_SEALED &&
	    (fcntl(fd, F_GET_SEALS) & SHM_SEALS) != SHM_SEALS) {
		ret = fail(w, -EACCES,
			   "%s from %s is not sealed against resizing: it could be taken away",
			   name, sock_path(cfg));
		goto err_close;
	}
	if ((size_t)st.st_size < sizeof(struct shm_header)) {
		ret = fail(w, -EMSGSIZE, "%s is %jd bytes, smaller than its header", name,
			   (intmax_t)st.st_size);
		goto err_close;
	}
	base = mmap(NULL, (size_t)st.st_size, ro ? PROT_READ : PROT_READ | PROT_WRITE,
		    MAP_SHARED, fd, 0);
	if (base == MAP_FAILED) {
		ret = fail(w, -errno, "mmap %s: %s", name, strerror(errno));
		goto err_close;
	}
	ret = validate_header(name, base, (size_t)st.st_size, cfg, w);
	if (ret < 0)
		goto err_unmap;
	s = calloc(1, sizeof(*s));
	if (!s) {
		ret = fail(w, -ENOMEM, "out of memory");
		goto err_unmap;
	}
	close(fd);
	snprintf(s->name, sizeof(s->name), "%s", name);
	s->hdr = base;
	s->size = (size_t)st.st_size;
	s->ino = st.st_ino;
	s->read_only = ro;
	s->listen_fd = s->rw_fd = s->ro_fd = -1;
	*out = s;
	return 0;

err_unmap:
	munmap(base, (size_t)st.st_size);
err_close:
	close(fd);
	return ret;
}

void *aalr_shm_region(const struct aalr_shm *s, uint32_t id, size_t *size)
{
	for (uint32_t i = 0; i < s->hdr->n_regions; i++) {
		const struct shm_region_entry *e = &s->hdr->regions[i];

		if (e->id == id) {
			if (size)
				*size = e->size;
			return (unsigned char *)s->hdr + e->offset;
		}
	}
	return NULL;
}

void aalr_shm_info(const struct aalr_shm *s, struct aalr_shm_info *info)
{
	const struct shm_header *h = s->hdr;

	memset(info, 0, sizeof(*info));
	snprintf(info->name, sizeof(info->name), "%s", s->name);
	info->layout_version = h->layout_version;
	info->total_size = h->total_size;
	info->n_regions = h->n_regions;
	info->creator_pid = h->creator_pid;
	info->creator_uid = h->creator_uid;
	info->created_realtime_ns = h->created_realtime_ns;
	memcpy(info->boot_id, h->boot_id, sizeof(info->boot_id) - 1);
	info->read_only = s->read_only;
	info->creator = s->creator;
	info->replaced_pid = s->replaced_pid;
}

bool aalr_shm_creator_alive(const struct aalr_shm *s)
{
	return creator_alive(s->hdr);
}

int aalr_shm_serve_fd(const struct aalr_shm *s)
{
	return s && s->creator && s->listen_fd >= 0 ? s->listen_fd : -EPERM;
}

int aalr_shm_serve_one(struct aalr_shm *s)
{
	if (!s || !s->creator || s->listen_fd < 0)
		return -EPERM;
	return aalr_shm__serve_one(s->listen_fd, s->rw_fd, s->ro_fd, &s->rule);
}

void aalr_shm_close(struct aalr_shm *s)
{
	struct stat st;
	int fd;

	if (!s)
		return;
	if (s->listen_fd >= 0) {
		aalr_shm__unlisten(s->listen_fd, s->sock_path, s->sock_ino);
		close(s->rw_fd);
		close(s->ro_fd);
	} else if (s->creator) {
		/* Unlink only our own segment, never a successor's. */
		fd = shm_open(s->name, O_RDONLY | O_CLOEXEC, 0);
		if (fd >= 0) {
			if (fstat(fd, &st) == 0 && st.st_ino == s->ino)
				shm_unlink(s->name);
			close(fd);
		}
	}
	munmap(s->hdr, s->size);
	free(s);
}

/* SPDX-License-Identifier: MIT */
/*
 * The pwrite(2) backend, for where io_uring is refused (containers): each
 * write is done at submission (a copy into the page cache), its completion
 * queued and signalled on the caller's eventfd, so the logger's logic is
 * the same as with io_uring.
 */
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include "aalr_err.h"
#include "logger_internal.h"

#define PWRITE_DONE_MAX (2u * SUP_LOG_BUFFERS + 8u)

struct pwrite_state {
	struct {
		unsigned tag;
		int res;
	} done[PWRITE_DONE_MAX];
	unsigned n;
};

static int pw_push(struct sup_log *l, unsigned tag, int res)
{
	struct pwrite_state *s = l->backend;

	if (s->n == PWRITE_DONE_MAX)
		return -EBUSY;
	s->done[s->n].tag = tag;
	s->done[s->n].res = res;
	s->n++;
	(void)eventfd_write(l->efd, 1);
	return 0;
}

static int pw_write(struct sup_log *l, int fd, int buf, const char *p, uint32_t len, uint64_t off)
{
	struct pwrite_state *s = l->backend;
	ssize_t r;

	if (s->n == PWRITE_DONE_MAX)
		return -EBUSY;
	do
		r = pwrite(fd, p, len, (off_t)off);
	while (r < 0 && errno == EINTR);
	return pw_push(l, (unsigned)buf, r < 0 ? -errno : (int)r);
}

static int pw_fsync(struct sup_log *l, int fd, unsigned tag)
{
	/* Start the writeback of what is dirty and don't wait for it: a
	 * blocking fdatasync here would stall the caller's loop. */
	int r = sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);

	return pw_push(l, tag, r < 0 ? -errno : 0);
}

static void pw_flush(struct sup_log *l)
{
	(void)l;
}

static void pw_reap(struct sup_log *l, int wait_ms)
{
	struct pwrite_state *s = l->backend;
	struct pwrite_state now = *s;
	eventfd_t drained;

	(void)wait_ms; /* everything completed at submission */
	(void)eventfd_read(l->efd, &drained);
	/* A completion may submit the next write, which queues its own
	 * completion in @s: work from a copy. */
	s->n = 0;
	for (unsigned i = 0; i < now.n; i++)
		sup_log__complete(l, now.done[i].tag, now.done[i].res);
}

static void pw_destroy(struct sup_log *l)
{
	free(l->backend);
	l->backend = NULL;
}

static const struct sup_log__ops pwrite_ops = {
	.name = "pwrite",
	.write = pw_write,
	.fsync = pw_fsync,
	.flush = pw_flush,
	.reap = pw_reap,
	.destroy = pw_destroy,
};

int sup_log__pwrite_init(struct sup_log *l, char *err, size_t errlen)
{
	struct pwrite_state *s = calloc(1, sizeof(*s));

	if (!s)
		return aalr_fail(err, errlen, -ENOMEM, "pwrite backend: out of memory");
	l->backend = s;
	l->ops = &pwrite_ops;
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* The io_uring backend: writes from the registered buffers, completions
 * signalled on the caller's eventfd. */
#include <errno.h>
#include <liburing.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/uio.h>

#include "aalr_err.h"
#include "logger_internal.h"

/* Twice the writes that can be in flight (one per file plus its fsync). */
#define URING_DEPTH 64u

struct uring_state {
	struct io_uring ring;
	bool fixed;      /* the buffers are registered */
	unsigned queued; /* SQEs not yet submitted */
};

static struct io_uring_sqe *sqe_of(struct sup_log *l)
{
	struct uring_state *u = l->backend;
	struct io_uring_sqe *sqe = io_uring_get_sqe(&u->ring);

	if (!sqe) {
		/* The SQ is full: hand it to the kernel, which frees it. */
		io_uring_submit(&u->ring);
		u->queued = 0;
		sqe = io_uring_get_sqe(&u->ring);
	}
	return sqe;
}

static int uring_write(struct sup_log *l, int fd, int buf, const char *p, uint32_t len,
		       uint64_t off)
{
	struct uring_state *u = l->backend;
	struct io_uring_sqe *sqe = sqe_of(l);

	if (!sqe)
		return -EBUSY;
	if (u->fixed)
		io_uring_prep_write_fixed(sqe, fd, p, len, off, buf);
	else
		io_uring_prep_write(sqe, fd, p, len, off);
	io_uring_sqe_set_data64(sqe, (uint64_t)buf);
	u->queued++;
	return 0;
}

static int uring_fsync(struct sup_log *l, int fd, unsigned tag)
{
	struct uring_state *u = l->backend;
	struct io_uring_sqe *sqe = sqe_of(l);

	if (!sqe)
		return -EBUSY;
	io_uring_prep_fsync(sqe, fd, IORING_FSYNC_DATASYNC);
	io_uring_sqe_set_data64(sqe, tag);
	u->queued++;
	return 0;
}

static void uring_flush(struct sup_log *l)
{
	struct uring_state *u = l->backend;

	if (u->queued) {
		io_uring_submit(&u->ring);
		u->queued = 0;
	}
}

static void uring_reap(struct sup_log *l, int wait_ms)
{
	struct uring_state *u = l->backend;
	struct io_uring_cqe *cqe;
	eventfd_t drained;

	/* The eventfd is only a wake-up: the CQ ring is the truth. */
	(void)eventfd_read(l->efd, &drained);
	if (wait_ms > 0) {
		struct __kernel_timespec ts = {wait_ms / 1000, (wait_ms % 1000) * 1000000LL};

		(void)io_uring_wait_cqe_timeout(&u->ring, &cqe, &ts);
	}
	while (io_uring_peek_cqe(&u->ring, &cqe) == 0) {
		unsigned tag = (unsigned)io_uring_cqe_get_data64(cqe);
		int res = cqe->res;

		io_uring_cqe_seen(&u->ring, cqe);
		sup_log__complete(l, tag, res);
	}
}

static void uring_destroy(struct sup_log *l)
{
	struct uring_state *u = l->backend;

	io_uring_queue_exit(&u->ring);
	free(u);
	l->backend = NULL;
}

static const struct sup_log__ops uring_ops = {
	.name = "io_uring",
	.write = uring_write,
	.fsync = uring_fsync,
	.flush = uring_flush,
	.reap = uring_reap,
	.destroy = uring_destroy,
};

int sup_log__uring_init(struct sup_log *l, char *err, size_t errlen)
{
	struct uring_state *u = calloc(1, sizeof(*u));
	struct iovec iov[SUP_LOG_BUFFERS];
	int ret;

	if (!u)
		return aalr_fail(err, errlen, -ENOMEM, "io_uring: out of memory");
	ret = io_uring_queue_init(URING_DEPTH, &u->ring, 0);
	if (ret < 0) {
		free(u);
		return aalr_fail(err, errlen, ret, "io_uring_queue_init: %s", strerror(-ret));
	}
	ret = io_uring_register_eventfd(&u->ring, l->efd);
	if (ret < 0) {
		io_uring_queue_exit(&u->ring);
		free(u);
		return aalr_fail(err, errlen, ret, "io_uring_register_eventfd: %s", strerror(-ret));
	}
	for (unsigned i = 0; i < SUP_LOG_BUFFERS; i++)
		iov[i] = (struct iovec){l->bufs[i].mem, SUP_LOG_BUFFER_BYTES};
	/* Registered buffers spare the kernel a page pin per write; a low
	 * RLIMIT_MEMLOCK refuses them, and plain writes work as well. */
	u->fixed = io_uring_register_buffers(&u->ring, iov, SUP_LOG_BUFFERS) == 0;
	l->backend = u;
	l->ops = &uring_ops;
	return 0;
}

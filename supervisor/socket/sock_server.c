/* SPDX-License-Identifier: MIT */
/* The connections' I/O: non-blocking line reads under the cap, queued
 * writes under theirs, one service pass over our own epoll. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "sock_internal.h"

#define IN_BUF_START 4096

void sup_sock__set_events(struct sup_sock *s, struct sock_client *c, uint32_t events)
{
	struct epoll_event ev = {.events = events, .data.u64 = (uint64_t)(c - s->clients)};

	epoll_ctl(s->epoll_fd, EPOLL_CTL_MOD, c->fd, &ev);
}

static uint32_t wanted_events(const struct sock_client *c)
{
	return (c->eof ? 0 : EPOLLIN) | (c->out.len > c->out.head ? EPOLLOUT : 0);
}

void sup_sock__drop(struct sup_sock *s, struct sock_client *c)
{
	if (c->state != SOCK_LIVE)
		return;
	epoll_ctl(s->epoll_fd, EPOLL_CTL_DEL, c->fd, NULL);
	close(c->fd);
	c->fd = -1;
	c->state = SOCK_DEAD;
	s->st.clients--;
}

/* Reclaim the dead slots; not while a pass may still hold their buffers. */
static void reap(struct sup_sock *s)
{
	for (unsigned i = 0; i < s->cfg.max_clients; i++) {
		struct sock_client *c = &s->clients[i];

		if (c->state != SOCK_DEAD)
			continue;
		free(c->in.data);
		free(c->out.data);
		memset(&c->in, 0, sizeof(c->in));
		memset(&c->out, 0, sizeof(c->out));
		if (s->cfg.n_topics)
			memset(c->subs, 0, s->cfg.n_topics * sizeof(*c->subs));
		c->eof = false;
		c->state = SOCK_FREE;
	}
}

/* Write what the kernel takes; the rest waits for EPOLLOUT. A client whose
 * write side failed, or which closed its own and has had everything, goes. */
static int flush(struct sup_sock *s, struct sock_client *c)
{
	struct sock_buf *b = &c->out;

	while (b->len > b->head) {
		ssize_t n = send(c->fd, b->data + b->head, b->len - b->head,
				 MSG_NOSIGNAL | MSG_DONTWAIT);

		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0 && errno == EAGAIN)
			break;
		if (n <= 0) {
			sup_sock__drop(s, c);
			return -EPIPE;
		}
		b->head += (size_t)n;
		s->st.bytes_out += (uint64_t)n;
	}
	if (b->head == b->len)
		b->head = b->len = 0;
	if (c->eof && b->len == 0) {
		sup_sock__drop(s, c);
		return -EPIPE;
	}
	if (c->want_out != (b->len > 0)) {
		c->want_out = b->len > 0;
		sup_sock__set_events(s, c, wanted_events(c));
	}
	return 0;
}

static int reserve_out(struct sup_sock *s, struct sock_client *c, size_t need)
{
	struct sock_buf *b = &c->out;
	size_t cap = b->cap ? b->cap : 4096;
	char *p;

	if (b->head && b->len + need > b->cap) {
		memmove(b->data, b->data + b->head, b->len - b->head);
		b->len -= b->head;
		b->head = 0;
	}
	if (b->len + need <= b->cap)
		return 0;
	while (cap < b->len + need)
		cap *= 2;
	if (cap > s->cfg.max_queue_bytes)
		cap = s->cfg.max_queue_bytes;
	p = realloc(b->data, cap);
	if (!p)
		return -ENOMEM;
	b->data = p;
	b->cap = cap;
	if (cap > s->st.out_queue_max_bytes)
		s->st.out_queue_max_bytes = cap;
	return 0;
}

int sup_sock__queue(struct sup_sock *s, struct sock_client *c, const char *buf, size_t len)
{
	size_t pending;

	if (c->state != SOCK_LIVE)
		return -EPIPE;
	pending = c->out.len - c->out.head;
	if (pending && pending + len > s->cfg.max_queue_bytes && flush(s, c))
		return -EPIPE;
	pending = c->out.len - c->out.head;
	if (pending + len > s->cfg.max_queue_bytes || reserve_out(s, c, len)) {
		s->st.dropped_slow++;
		sup_sock__drop(s, c);
		return -EPIPE;
	}
	memcpy(c->out.data + c->out.len, buf, len);
	c->out.len += len;
	return flush(s, c);
}

static int grow_in(struct sup_sock *s, struct sock_client *c)
{
	size_t want = s->cfg.max_request_bytes + 1;
	size_t cap = c->in.cap ? c->in.cap * 2 : IN_BUF_START;
	char *p;

	if (cap > want)
		cap = want;
	p = realloc(c->in.data, cap);
	if (!p)
		return -ENOMEM;
	c->in.data = p;
	c->in.cap = cap;
	if (cap > s->st.in_buf_max_bytes)
		s->st.in_buf_max_bytes = cap;
	return 0;
}

/* Dispatch every complete line; in.head is how far '\n' was looked for. */
static void take_lines(struct sup_sock *s, struct sock_client *c)
{
	struct sock_buf *b = &c->in;
	size_t start = 0;

	while (c->state == SOCK_LIVE) {
		char *nl = memchr(b->data + b->head, '\n', b->len - b->head);
		size_t end;

		if (!nl) {
			b->head = b->len;
			break;
		}
		end = (size_t)(nl - b->data);
		b->head = end + 1;
		if (end > start && b->data[end - 1] == '\r')
			end--;
		if (end > start)
			sup_sock__dispatch(s, c, b->data + start, end - start);
		start = b->head;
	}
	if (c->state != SOCK_LIVE || start == 0)
		return;
	memmove(b->data, b->data + start, b->len - start);
	b->len -= start;
	b->head -= start;
}

static void too_long(struct sup_sock *s, struct sock_client *c)
{
	s->st.dropped_long++;
	sup_sock__error(s, c, NULL, SUP_RPC_REQUEST_TOO_LONG,
			"request too long: more than %zu bytes without a newline",
			s->cfg.max_request_bytes);
	if (c->state != SOCK_LIVE)
		return;
	/* What it sent is not read: stop reading and close once the error line
	 * is out (flush() drops a client at eof with an empty queue). */
	c->eof = true;
	shutdown(c->fd, SHUT_RD);
	flush(s, c);
	if (c->state == SOCK_LIVE)
		sup_sock__set_events(s, c, wanted_events(c));
}

static void read_ready(struct sup_sock *s, struct sock_client *c)
{
	ssize_t n;

	if (c->in.len == c->in.cap && grow_in(s, c)) {
		sup_sock__drop(s, c);
		return;
	}
	n = recv(c->fd, c->in.data + c->in.len, c->in.cap - c->in.len, MSG_DONTWAIT);
	if (n < 0 && (errno == EAGAIN || errno == EINTR))
		return;
	if (n < 0) {
		sup_sock__drop(s, c);
		return;
	}
	if (n == 0) {
		/* A half-close still gets the answers to what it sent. */
		c->eof = true;
		if (flush(s, c) == 0)
			sup_sock__set_events(s, c, wanted_events(c));
		return;
	}
	s->st.bytes_in += (uint64_t)n;
	c->in.len += (size_t)n;
	take_lines(s, c);
	if (c->state == SOCK_LIVE && c->in.len > s->cfg.max_request_bytes)
		too_long(s, c);
}

int sup_sock_service(struct sup_sock *s, int timeout_ms)
{
	struct epoll_event ev[32];
	int n = epoll_wait(s->epoll_fd, ev, 32, timeout_ms);

	if (n < 0)
		return -errno;
	s->in_service = true;
	for (int i = 0; i < n; i++) {
		struct sock_client *c;

		if (ev[i].data.u64 == SOCK_LISTEN_KEY) {
			sup_sock__accept_ready(s);
			continue;
		}
		c = &s->clients[ev[i].data.u64];
		if (c->state == SOCK_LIVE && (ev[i].events & (EPOLLOUT | EPOLLHUP | EPOLLERR)) &&
		    c->out.len > c->out.head)
			flush(s, c);
		if (c->state == SOCK_LIVE && !c->eof && (ev[i].events & (EPOLLIN | EPOLLHUP | EPOLLERR)))
			read_ready(s, c);
	}
	s->in_service = false;
	reap(s);
	return n;
}

void sup_sock__reap_outside(struct sup_sock *s)
{
	if (!s->in_service)
		reap(s);
}

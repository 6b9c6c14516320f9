/* SPDX-License-Identifier: MIT */
/* The transport: the socket file, accept and the peer check, non-blocking
 * line reads and queued writes, one epoll of our own. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "aalr_err.h"
#include "sock_internal.h"

#define LISTEN_KEY UINT64_MAX
#define ACCEPTS_PER_PASS 256
#define IN_BUF_START 4096

static bool valid_limits(const struct sup_sock_config *c)
{
	return c->max_request_bytes >= 64 && c->max_request_bytes <= (16u << 20) &&
	       c->max_queue_bytes >= 4096 && c->max_queue_bytes <= (256u << 20) &&
	       c->max_clients >= 1 && c->max_clients <= 4096 && (c->mode & ~0777u) == 0;
}

static bool reserved_name(const char *n)
{
	return strcmp(n, "subscribe") == 0 || strcmp(n, "unsubscribe") == 0;
}

static int check_tables(const struct sup_sock_config *c, char *err, size_t errlen)
{
	for (size_t i = 0; i < c->n_methods; i++) {
		const char *n = c->methods[i].name;

		if (!n || !*n || !c->methods[i].fn)
			return aalr_fail(err, errlen, -EINVAL, "method %zu: no name or handler", i);
		if (reserved_name(n))
			return aalr_fail(err, errlen, -EINVAL, "method '%s' is built in", n);
		for (size_t j = 0; j < i; j++)
			if (strcmp(n, c->methods[j].name) == 0)
				return aalr_fail(err, errlen, -EINVAL, "method '%s' twice", n);
	}
	for (size_t i = 0; i < c->n_topics; i++) {
		const char *n = c->topics[i].name;
		double r = c->topics[i].max_rate_hz;

		if (!n || !*n)
			return aalr_fail(err, errlen, -EINVAL, "topic %zu: no name", i);
		if (!(r >= 0 && r <= 1e6))
			return aalr_fail(err, errlen, -EINVAL,
					 "topic '%s': max_rate_hz %g not in [0, 1e6]", n, r);
		for (size_t j = 0; j < i; j++)
			if (strcmp(n, c->topics[j].name) == 0)
				return aalr_fail(err, errlen, -EINVAL, "topic '%s' twice", n);
	}
	return 0;
}

static void apply_defaults(struct sup_sock_config *c)
{
	if (!c->mode)
		c->mode = 0660;
	if (!c->max_request_bytes)
		c->max_request_bytes = 65536;
	if (!c->max_queue_bytes)
		c->max_queue_bytes = 1u << 20;
	if (!c->max_clients)
		c->max_clients = 64;
}

static int resolve_group(const struct sup_sock_config *c, gid_t *gid, char *err, size_t errlen)
{
	struct group gr, *res = NULL;
	char buf[4096];
	int rc;

	if (!c->group) {
		*gid = c->gid;
		return 0;
	}
	rc = getgrnam_r(c->group, &gr, buf, sizeof(buf), &res);
	if (rc)
		return aalr_fail(err, errlen, -rc, "group '%s': %s", c->group, strerror(rc));
	if (!res)
		return aalr_fail(err, errlen, -ENOENT, "group '%s': no such group", c->group);
	*gid = gr.gr_gid;
	return 0;
}

static void fill_addr(struct sockaddr_un *a, const char *path)
{
	memset(a, 0, sizeof(*a));
	a->sun_family = AF_UNIX;
	memcpy(a->sun_path, path, strlen(path));
}

/* A dead server leaves its socket file behind; connect tells a live one
 * from it (ECONNREFUSED: nobody listens). A full backlog (EAGAIN) is live. */
static int clear_stale(const char *path, char *err, size_t errlen)
{
	struct sockaddr_un a;
	struct stat st;
	int fd, rc;

	if (lstat(path, &st) < 0) {
		if (errno == ENOENT)
			return 0;
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	}
	if (!S_ISSOCK(st.st_mode))
		return aalr_fail(err, errlen, -EEXIST, "%s: exists and is not a socket", path);
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return aalr_fail(err, errlen, -errno, "socket: %s", strerror(errno));
	fill_addr(&a, path);
	rc = connect(fd, (struct sockaddr *)&a, sizeof(a)) == 0 ? 0 : -errno;
	close(fd);
	if (rc == 0 || rc == -EAGAIN)
		return aalr_fail(err, errlen, -EADDRINUSE, "%s: a server is listening there", path);
	if (rc != -ECONNREFUSED)
		return aalr_fail(err, errlen, rc, "%s: probing it: %s", path, strerror(-rc));
	if (unlink(path) < 0 && errno != ENOENT)
		return aalr_fail(err, errlen, -errno, "%s: removing the stale socket: %s", path,
				 strerror(errno));
	return 0;
}

static int unlink_fail(const char *p, int rc, char *err, size_t errlen)
{
	unlink(p);
	return aalr_fail(err, errlen, rc, "%s: %s", p, strerror(-rc));
}

/* chown and chmod before listen(): until then a connect is refused, so no
 * one gets in through the umask's wider mode. */
static int bind_listen(struct sup_sock *s, char *err, size_t errlen)
{
	const char *p = s->path;
	struct sockaddr_un a;
	struct stat st;
	int fd = s->listen_fd;

	fill_addr(&a, p);
	if (bind(fd, (struct sockaddr *)&a, sizeof(a)) < 0)
		return aalr_fail(err, errlen, -errno, "bind %s: %s", p, strerror(errno));
	if (s->gid != (gid_t)-1 && chown(p, (uid_t)-1, s->gid) < 0)
		goto fail;
	if (chmod(p, s->cfg.mode) < 0 || stat(p, &st) < 0)
		goto fail;
	s->dev = st.st_dev;
	s->ino = st.st_ino;
	if (listen(fd, SOMAXCONN) < 0)
		goto fail;
	return 0;
fail:
	return unlink_fail(p, -errno, err, errlen);
}

static int alloc_clients(struct sup_sock *s)
{
	s->clients = calloc(s->cfg.max_clients, sizeof(*s->clients));
	if (!s->clients)
		return -ENOMEM;
	for (unsigned i = 0; i < s->cfg.max_clients; i++) {
		s->clients[i].fd = -1;
		if (s->cfg.n_topics) {
			s->clients[i].subs = calloc(s->cfg.n_topics, sizeof(struct sock_sub));
			if (!s->clients[i].subs)
				return -ENOMEM;
		}
	}
	return 0;
}

static void free_clients(struct sup_sock *s)
{
	if (!s->clients)
		return;
	for (unsigned i = 0; i < s->cfg.max_clients; i++) {
		struct sock_client *c = &s->clients[i];

		if (c->fd >= 0)
			close(c->fd);
		free(c->in.data);
		free(c->out.data);
		free(c->subs);
	}
	free(s->clients);
}

static int open_fds(struct sup_sock *s, char *err, size_t errlen)
{
	struct epoll_event ev = {.events = EPOLLIN, .data.u64 = LISTEN_KEY};
	int rc;

	rc = clear_stale(s->path, err, errlen);
	if (rc)
		return rc;
	s->listen_fd = socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
	if (s->listen_fd < 0)
		return aalr_fail(err, errlen, -errno, "socket: %s", strerror(errno));
	s->spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
	if (s->spare_fd < 0)
		return aalr_fail(err, errlen, -errno, "/dev/null: %s", strerror(errno));
	s->epoll_fd = epoll_create1(EPOLL_CLOEXEC);
	if (s->epoll_fd < 0)
		return aalr_fail(err, errlen, -errno, "epoll_create1: %s", strerror(errno));
	if (epoll_ctl(s->epoll_fd, EPOLL_CTL_ADD, s->listen_fd, &ev) < 0)
		return aalr_fail(err, errlen, -errno, "epoll_ctl: %s", strerror(errno));
	return bind_listen(s, err, errlen);
}

int sup_sock_open(struct sup_sock **out, const struct sup_sock_config *cfg, char *err,
		  size_t errlen)
{
	struct sup_sock *s;
	int rc;

	if (!out || !cfg || !cfg->path || !*cfg->path)
		return aalr_fail(err, errlen, -EINVAL, "no socket path");
	if (strlen(cfg->path) >= sizeof(((struct sockaddr_un *)0)->sun_path))
		return aalr_fail(err, errlen, -EINVAL, "%s: longer than a socket path may be",
				 cfg->path);
	s = calloc(1, sizeof(*s));
	if (!s)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	s->cfg = *cfg;
	s->listen_fd = s->epoll_fd = s->spare_fd = -1;
	apply_defaults(&s->cfg);
	if (!valid_limits(&s->cfg)) {
		rc = aalr_fail(err, errlen, -EINVAL,
			       "limits: request %zu not in [64, 16 MiB], queue %zu not in [4 KiB, "
			       "256 MiB], clients %u not in [1, 4096] or mode %o not in 0777",
			       s->cfg.max_request_bytes, s->cfg.max_queue_bytes,
			       s->cfg.max_clients, (unsigned)s->cfg.mode);
		goto err_free;
	}
	rc = check_tables(&s->cfg, err, errlen);
	if (!rc)
		rc = resolve_group(&s->cfg, &s->gid, err, errlen);
	if (rc)
		goto err_free;
	s->path = strdup(cfg->path);
	if (!s->path || alloc_clients(s)) {
		rc = aalr_fail(err, errlen, -ENOMEM, "out of memory");
		goto err_free;
	}
	s->own_uid = geteuid();
	s->next_client_id = 1;
	rc = open_fds(s, err, errlen);
	if (rc)
		goto err_free;
	*out = s;
	return 0;
err_free:
	s->ino = 0;
	sup_sock_close(s);
	return rc;
}

void sup_sock_close(struct sup_sock *s)
{
	struct stat st;

	if (!s)
		return;
	/* Only our own file: a successor may have replaced it already. */
	if (s->ino && stat(s->path, &st) == 0 && st.st_dev == s->dev && st.st_ino == s->ino)
		unlink(s->path);
	free_clients(s);
	if (s->listen_fd >= 0)
		close(s->listen_fd);
	if (s->epoll_fd >= 0)
		close(s->epoll_fd);
	if (s->spare_fd >= 0)
		close(s->spare_fd);
	free(s->path);
	free(s);
}

int sup_sock_fd(const struct sup_sock *s)
{
	return s->epoll_fd;
}

void sup_sock_stats(const struct sup_sock *s, struct sup_sock_stats *st)
{
	*st = s->st;
}

static void set_events(struct sup_sock *s, struct sock_client *c, uint32_t events)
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
		set_events(s, c, wanted_events(c));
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

static bool in_groups(const struct sup_sock *s, int fd, gid_t pgid)
{
	gid_t small[256], *g = small;
	socklen_t len = sizeof(small);
	bool found = pgid == s->gid;
	int rc;

	if (found)
		return true;
	rc = getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, g, &len);
	if (rc < 0 && errno == ERANGE) {
		g = malloc(len);
		if (!g)
			return false;
		rc = getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, g, &len);
	}
	for (size_t i = 0; rc == 0 && i < len / sizeof(gid_t); i++)
		found = found || g[i] == s->gid;
	if (g != small)
		free(g);
	return found;
}

static bool peer_allowed(const struct sup_sock *s, int fd, const struct ucred *cr)
{
	if (cr->uid == 0 || cr->uid == s->own_uid)
		return true;
	return s->gid != (gid_t)-1 && in_groups(s, fd, cr->gid);
}

/* One line to a connection we do not keep: its send buffer is empty, so the
 * short line goes in one non-blocking send. */
static void refuse(int fd, int code, const char *msg)
{
	char *line = sup_sock__error_line(NULL, code, msg);

	if (line) {
		ssize_t n = send(fd, line, strlen(line), MSG_NOSIGNAL | MSG_DONTWAIT);

		(void)n;
		free(line);
	}
	close(fd);
}

static struct sock_client *free_slot(struct sup_sock *s)
{
	for (unsigned i = 0; i < s->cfg.max_clients; i++)
		if (s->clients[i].state == SOCK_FREE)
			return &s->clients[i];
	return NULL;
}

static void admit(struct sup_sock *s, int fd)
{
	struct ucred cr = {0, (uid_t)-1, (gid_t)-1};
	socklen_t len = sizeof(cr);
	struct sock_client *c;
	struct epoll_event ev = {.events = EPOLLIN};
	char msg[160];

	if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cr, &len) < 0 || !peer_allowed(s, fd, &cr)) {
		s->st.refused_cred++;
		snprintf(msg, sizeof(msg), "permission denied: uid %u is not root, the server's "
			 "uid or in group %d", (unsigned)cr.uid, (int)s->gid);
		refuse(fd, SUP_RPC_PERMISSION_DENIED, msg);
		return;
	}
	c = free_slot(s);
	if (!c) {
		s->st.refused_limit++;
		snprintf(msg, sizeof(msg), "too many connections (limit %u)", s->cfg.max_clients);
		refuse(fd, SUP_RPC_TOO_MANY_CONNECTIONS, msg);
		return;
	}
	ev.data.u64 = (uint64_t)(c - s->clients);
	if (epoll_ctl(s->epoll_fd, EPOLL_CTL_ADD, fd, &ev) < 0) {
		close(fd);
		return;
	}
	c->fd = fd;
	c->state = SOCK_LIVE;
	c->want_out = false;
	c->peer = (struct sup_sock_peer){s->next_client_id++, cr.pid, cr.uid, cr.gid};
	s->st.clients++;
	s->st.accepted++;
}

/* Out of descriptors, a connection accept() cannot take stays in the
 * backlog and keeps the listening fd readable: the loop would spin. The
 * spare descriptor makes room to take it and refuse it. */
static void refuse_without_fds(struct sup_sock *s)
{
	int fd;

	if (s->spare_fd < 0)
		return;
	close(s->spare_fd);
	fd = accept4(s->listen_fd, NULL, NULL, SOCK_CLOEXEC);
	if (fd >= 0) {
		s->st.refused_limit++;
		refuse(fd, SUP_RPC_TOO_MANY_CONNECTIONS,
		       "too many connections (out of file descriptors)");
	}
	s->spare_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
}

static void accept_ready(struct sup_sock *s)
{
	for (int i = 0; i < ACCEPTS_PER_PASS; i++) {
		int fd = accept4(s->listen_fd, NULL, NULL, SOCK_NONBLOCK | SOCK_CLOEXEC);

		if (fd >= 0) {
			admit(s, fd);
		} else if (errno == EMFILE || errno == ENFILE) {
			refuse_without_fds(s);
		} else if (errno != EINTR && errno != ECONNABORTED) {
			return;
		}
	}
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
		set_events(s, c, wanted_events(c));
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
			set_events(s, c, wanted_events(c));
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

		if (ev[i].data.u64 == LISTEN_KEY) {
			accept_ready(s);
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

/* SPDX-License-Identifier: MIT */
/* The server's life: its config checked, the socket file (a stale one
 * replaced, a live one refused, mode and group before listen), close. */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "aalr_err.h"
#include "sock_internal.h"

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
	struct epoll_event ev = {.events = EPOLLIN, .data.u64 = SOCK_LISTEN_KEY};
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

/* SPDX-License-Identifier: MIT */
/* Accept: who may connect (SO_PEERCRED, SO_PEERGROUPS), the connection
 * limit, and the one error line a refused peer gets. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include "sock_internal.h"

#define ACCEPTS_PER_PASS 256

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

void sup_sock__accept_ready(struct sup_sock *s)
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

/* SPDX-License-Identifier: MIT */
#include "shm_sock.h"

#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "aalr_err.h"

static int make_addr(const char *path, struct sockaddr_un *a)
{
	memset(a, 0, sizeof(*a));
	a->sun_family = AF_UNIX;
	if (!path[0] || strlen(path) >= sizeof(a->sun_path))
		return -ENAMETOOLONG;
	memcpy(a->sun_path, path, strlen(path));
	return 0;
}

static void set_timeouts(int fd)
{
	struct timeval tv = {0, AALR_SHM__SOCK_TIMEOUT_MS * 1000};

	setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
	setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
}

/* The path exists: a dead socket of ours is removed, anything else stays. */
static int clear_stale(const char *path, const struct sockaddr_un *a, char *err, size_t len)
{
	struct stat st;
	int fd, ret;

	if (lstat(path, &st) < 0)
		return errno == ENOENT ? 0 : aalr_fail(err, len, -errno, "%s: %s", path, strerror(errno));
	if (!S_ISSOCK(st.st_mode))
		return aalr_fail(err, len, -EEXIST, "%s exists and is not a socket: not replacing it",
			   path);
	if (st.st_uid != geteuid())
		return aalr_fail(err, len, -EPERM, "%s belongs to uid %u, not to us: not replacing it",
			   path, (unsigned)st.st_uid);
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return aalr_fail(err, len, -errno, "socket: %s", strerror(errno));
	ret = connect(fd, (const struct sockaddr *)a, sizeof(*a));
	close(fd);
	if (ret == 0)
		return aalr_fail(err, len, -EEXIST, "%s is in use: another creator serves it", path);
	if (unlink(path) < 0 && errno != ENOENT)
		return aalr_fail(err, len, -errno, "unlink stale %s: %s", path, strerror(errno));
	return 0;
}

int aalr_shm__listen(const char *path, mode_t mode, const struct aalr_shm__peer_rule *rule,
		     ino_t *ino, char *err, size_t errlen)
{
	struct sockaddr_un a;
	struct stat st;
	int fd, ret;

	if (make_addr(path, &a) < 0)
		return aalr_fail(err, errlen, -ENAMETOOLONG, "socket path '%s' must be 1..%zu bytes",
			   path, sizeof(a.sun_path) - 1);
	ret = clear_stale(path, &a, err, errlen);
	if (ret < 0)
		return ret;
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
	if (fd < 0)
		return aalr_fail(err, errlen, -errno, "socket: %s", strerror(errno));
	if (bind(fd, (const struct sockaddr *)&a, sizeof(a)) < 0) {
		ret = aalr_fail(err, errlen, -errno, "bind %s: %s", path, strerror(errno));
		goto err_close;
	}
	/* bind applied the umask; until this chmod the peer check alone
	 * guards the socket, which is what it is for. */
	if (chmod(path, mode) < 0 ||
	    (rule->use_group && chown(path, (uid_t)-1, rule->group) < 0) ||
	    lstat(path, &st) < 0) {
		ret = aalr_fail(err, errlen, -errno, "set mode %04o of %s: %s", mode, path,
			  strerror(errno));
		goto err_unlink;
	}
	if (listen(fd, 16) < 0) {
		ret = aalr_fail(err, errlen, -errno, "listen %s: %s", path, strerror(errno));
		goto err_unlink;
	}
	*ino = st.st_ino;
	return fd;

err_unlink:
	unlink(path);
err_close:
	close(fd);
	return ret;
}

void aalr_shm__unlisten(int fd, const char *path, ino_t ino)
{
	struct stat st;

	if (fd < 0)
		return;
	if (lstat(path, &st) == 0 && st.st_ino == ino && S_ISSOCK(st.st_mode))
		unlink(path);
	close(fd);
}

static bool in_groups(int fd, gid_t group)
{
	gid_t groups[256];
	socklen_t len = sizeof(groups);

	if (getsockopt(fd, SOL_SOCKET, SO_PEERGROUPS, groups, &len) < 0)
		return false;
	for (size_t i = 0; i < len / sizeof(groups[0]); i++)
		if (groups[i] == group)
			return true;
	return false;
}

/* The attach rules seen from the creator: the owner, or a group member. */
static bool peer_allowed(int fd, const struct aalr_shm__peer_rule *rule)
{
	struct ucred cred;
	socklen_t len = sizeof(cred);

	if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) < 0 || len != sizeof(cred))
		return false;
	if (cred.uid == rule->owner)
		return true;
	return rule->use_group && (cred.gid == rule->group || in_groups(fd, rule->group));
}

static int send_answer(int fd, char answer, int pass_fd)
{
	union {
		struct cmsghdr h;
		char buf[CMSG_SPACE(sizeof(int))];
	} ctl;
	struct iovec iov = {&answer, 1};
	struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1};

	if (pass_fd >= 0) {
		struct cmsghdr *c;

		memset(&ctl, 0, sizeof(ctl));
		msg.msg_control = ctl.buf;
		msg.msg_controllen = sizeof(ctl.buf);
		c = CMSG_FIRSTHDR(&msg);
		c->cmsg_level = SOL_SOCKET;
		c->cmsg_type = SCM_RIGHTS;
		c->cmsg_len = CMSG_LEN(sizeof(int));
		memcpy(CMSG_DATA(c), &pass_fd, sizeof(int));
	}
	return sendmsg(fd, &msg, MSG_NOSIGNAL) == 1 ? 0 : -errno;
}

int aalr_shm__serve_one(int lfd, int rw_fd, int ro_fd, const struct aalr_shm__peer_rule *rule)
{
	char want;
	int fd, ret;

	fd = accept4(lfd, NULL, NULL, SOCK_CLOEXEC);
	if (fd < 0)
		return errno == EWOULDBLOCK ? -EAGAIN : -errno;
	set_timeouts(fd);
	/* Read the request before any answer, refusals included: the peer's
	 * send must not race our close (it would see EPIPE, not 'x'). */
	ret = (int)recv(fd, &want, 1, 0);
	if (ret != 1) {
		ret = ret < 0 && errno != EAGAIN ? -errno : -EPROTO;
		goto out;
	}
	if (!peer_allowed(fd, rule)) {
		(void)send_answer(fd, 'x', -1);
		ret = -EACCES;
		goto out;
	}
	if (want != 'w' && want != 'r') {
		(void)send_answer(fd, 'x', -1);
		ret = -EPROTO;
		goto out;
	}
	ret = send_answer(fd, 'k', want == 'w' ? rw_fd : ro_fd);
out:
	close(fd);
	return ret;
}

/* The fd in @msg's SCM_RIGHTS, closing any extra ones; -1 when none. */
static int take_fd(struct msghdr *msg)
{
	int got = -1;

	for (struct cmsghdr *c = CMSG_FIRSTHDR(msg); c; c = CMSG_NXTHDR(msg, c)) {
		if (c->cmsg_level != SOL_SOCKET || c->cmsg_type != SCM_RIGHTS)
			continue;
		for (size_t i = 0; i < (c->cmsg_len - CMSG_LEN(0)) / sizeof(int); i++) {
			int fd;

			memcpy(&fd, CMSG_DATA(c) + i * sizeof(int), sizeof(int));
			if (got < 0)
				got = fd;
			else
				close(fd);
		}
	}
	return got;
}

static int recv_answer(int fd, const char *path, char *err, size_t len)
{
	union {
		struct cmsghdr h;
		char buf[CMSG_SPACE(4 * sizeof(int))];
	} ctl;
	char answer = 0;
	struct iovec iov = {&answer, 1};
	struct msghdr msg = {.msg_iov = &iov, .msg_iovlen = 1,
			     .msg_control = ctl.buf, .msg_controllen = sizeof(ctl.buf)};
	ssize_t n = recvmsg(fd, &msg, MSG_CMSG_CLOEXEC);
	int got;

	if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK))
		return aalr_fail(err, len, -ETIMEDOUT, "%s: no answer within %d ms", path,
			   AALR_SHM__SOCK_TIMEOUT_MS);
	if (n < 0)
		return aalr_fail(err, len, -errno, "recvmsg %s: %s", path, strerror(errno));
	got = take_fd(&msg);
	if (n == 1 && answer == 'k' && got >= 0 && !(msg.msg_flags & MSG_CTRUNC))
		return got;
	if (got >= 0)
		close(got);
	if (n == 1 && answer == 'x')
		return aalr_fail(err, len, -EPERM, "%s: the creator refused us (uid/group)", path);
	return aalr_fail(err, len, -EPROTO, "%s: unexpected answer from the creator", path);
}

int aalr_shm__fetch_fd(const char *path, bool rw, uid_t *server_uid, char *err,
		       size_t errlen)
{
	struct sockaddr_un a;
	struct ucred cred;
	socklen_t clen = sizeof(cred);
	char want = rw ? 'w' : 'r';
	int fd, ret;

	if (make_addr(path, &a) < 0)
		return aalr_fail(err, errlen, -ENAMETOOLONG, "socket path '%s' is too long", path);
	fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (fd < 0)
		return aalr_fail(err, errlen, -errno, "socket: %s", strerror(errno));
	set_timeouts(fd);
	if (connect(fd, (const struct sockaddr *)&a, sizeof(a)) < 0) {
		if (errno == ENOENT || errno == ECONNREFUSED)
			ret = aalr_fail(err, errlen, -ENOENT,
				  "nobody serves %s (is aalr-rt running?)", path);
		else
			ret = aalr_fail(err, errlen, -errno, "connect %s: %s", path, strerror(errno));
		goto out;
	}
	if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &clen) < 0) {
		ret = aalr_fail(err, errlen, -errno, "SO_PEERCRED %s: %s", path, strerror(errno));
		goto out;
	}
	*server_uid = cred.uid;
	if (send(fd, &want, 1, MSG_NOSIGNAL) != 1) {
		ret = aalr_fail(err, errlen, errno == EAGAIN ? -ETIMEDOUT : -errno, "send %s: %s",
			  path, strerror(errno));
		goto out;
	}
	ret = recv_answer(fd, path, err, errlen);
out:
	close(fd);
	return ret;
}

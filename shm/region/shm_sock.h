/* SPDX-License-Identifier: MIT */
/*
 * The UNIX-socket hand-over of a sealed segment's fd. For shm/region's own
 * use only: other modules go through aalr_shm.h.
 *
 * Protocol, one exchange per connection: the attacher sends one byte, 'w'
 * (read-write) or 'r' (read-only); the creator checks the peer's
 * credentials (SO_PEERCRED) and answers one byte: 'k' with the fd in
 * SCM_RIGHTS, or 'x' (refused) without one, then closes.
 */
#ifndef AALR_SHM_SOCK_H
#define AALR_SHM_SOCK_H

#include <stdbool.h>
#include <stddef.h>
#include <sys/types.h>

/* How long either side waits for the other's byte: a peer that connects
 * and says nothing holds the serving thread at most this long. */
#define AALR_SHM__SOCK_TIMEOUT_MS 500

/* Who may be handed the fd: the owner's uid, or members of @group. */
struct aalr_shm__peer_rule {
	uid_t owner;
	bool use_group;
	gid_t group;
};

/* Bind and listen at @path (non-blocking) with @mode and, if set, @group;
 * a stale socket (nobody accepts on it) of ours is replaced. Returns the
 * fd, or -EEXIST (a live server, or not a socket), -EPERM (someone else's),
 * -ENAMETOOLONG or -errno; the reason in @err. *@ino gets the socket's
 * inode for aalr_shm__unlisten(). */
int aalr_shm__listen(const char *path, mode_t mode, const struct aalr_shm__peer_rule *rule,
		     ino_t *ino, char *err, size_t errlen);

/* Close @fd and unlink @path if it is still the socket we bound. */
void aalr_shm__unlisten(int fd, const char *path, ino_t ino);

/* Accept one pending connection on @lfd and answer it: @rw_fd or @ro_fd as
 * asked, if the peer passes @rule. Returns 0 (fd sent), -EAGAIN (nobody
 * waiting), -EACCES (peer refused), -EPROTO (bad request) or -errno. */
int aalr_shm__serve_one(int lfd, int rw_fd, int ro_fd, const struct aalr_shm__peer_rule *rule);

/* Connect to @path, ask for @rw or read-only access, receive the fd.
 * *@server_uid gets the server's uid (SO_PEERCRED). Returns the fd, or
 * -ENOENT (no server), -EPERM (refused), -ETIMEDOUT, -EPROTO or -errno. */
int aalr_shm__fetch_fd(const char *path, bool rw, uid_t *server_uid, char *err,
		       size_t errlen);

#endif /* AALR_SHM_SOCK_H */

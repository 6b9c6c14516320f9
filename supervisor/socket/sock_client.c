/* SPDX-License-Identifier: MIT */
/* The small blocking client: every wait has a deadline. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"
#include "aalr_time.h"
#include "sup_socket.h"

#define CLIENT_LINE_MAX (16u << 20)

struct sup_sock_client {
	int fd;
	char *buf;
	size_t len, cap;
	long long next_id;
};

int sup_sock_client_open(struct sup_sock_client **out, const char *path, int timeout_ms,
			 char *err, size_t errlen)
{
	struct timeval tv = {timeout_ms / 1000, (timeout_ms % 1000) * 1000};
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	struct sup_sock_client *c;
	int rc;

	if (!path || strlen(path) >= sizeof(a.sun_path) || timeout_ms <= 0)
		return aalr_fail(err, errlen, -EINVAL, "bad path or timeout");
	memcpy(a.sun_path, path, strlen(path));
	c = calloc(1, sizeof(*c));
	if (!c)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	c->next_id = 1;
	c->fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
	if (c->fd < 0) {
		rc = -errno;
		goto err_free;
	}
	/* A blocking connect waits for room in a full backlog; SO_SNDTIMEO
	 * bounds that wait (and it then fails with EAGAIN). */
	if (setsockopt(c->fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv)) < 0 ||
	    connect(c->fd, (struct sockaddr *)&a, sizeof(a)) < 0) {
		rc = errno == EAGAIN ? -ETIMEDOUT : -errno;
		goto err_close;
	}
	if (fcntl(c->fd, F_SETFL, O_NONBLOCK) < 0) {
		rc = -errno;
		goto err_close;
	}
	*out = c;
	return 0;
err_close:
	close(c->fd);
err_free:
	free(c);
	return aalr_fail(err, errlen, rc, "%s: %s", path, strerror(-rc));
}

void sup_sock_client_close(struct sup_sock_client *c)
{
	if (!c)
		return;
	close(c->fd);
	free(c->buf);
	free(c);
}

int sup_sock_client_fd(const struct sup_sock_client *c)
{
	return c->fd;
}

static int wait_fd(int fd, short events, int64_t deadline_ns)
{
	for (;;) {
		int64_t left = deadline_ns - aalr_mono_ns();
		struct pollfd p = {.fd = fd, .events = events};
		int n;

		if (left <= 0)
			return -ETIMEDOUT;
		n = poll(&p, 1, (int)((left + 999999) / 1000000));
		if (n < 0 && errno != EINTR)
			return -errno;
		if (n > 0)
			return 0;
	}
}

int sup_sock_client_send(struct sup_sock_client *c, const void *buf, size_t len, int timeout_ms)
{
	int64_t deadline = aalr_mono_ns() + (int64_t)timeout_ms * 1000000;
	const char *p = buf;

	while (len) {
		ssize_t n = send(c->fd, p, len, MSG_NOSIGNAL);
		int rc;

		if (n > 0) {
			p += n;
			len -= (size_t)n;
			continue;
		}
		if (n < 0 && errno != EAGAIN && errno != EINTR)
			return -errno;
		rc = wait_fd(c->fd, POLLOUT, deadline);
		if (rc)
			return rc;
	}
	return 0;
}

/* A complete line in the buffer, parsed and removed: 1; 0 when none yet. */
static int take_line(struct sup_sock_client *c, json_t **msg)
{
	char *nl = c->len ? memchr(c->buf, '\n', c->len) : NULL;
	size_t n;

	if (!nl)
		return 0;
	n = (size_t)(nl - c->buf);
	*msg = json_loadb(c->buf, n, JSON_REJECT_DUPLICATES, NULL);
	memmove(c->buf, nl + 1, c->len - n - 1);
	c->len -= n + 1;
	return *msg ? 1 : -EPROTO;
}

static int room(struct sup_sock_client *c)
{
	size_t cap = c->cap ? c->cap * 2 : 4096;
	char *p;

	if (c->len < c->cap)
		return 0;
	if (c->cap >= CLIENT_LINE_MAX)
		return -EMSGSIZE;
	p = realloc(c->buf, cap);
	if (!p)
		return -ENOMEM;
	c->buf = p;
	c->cap = cap;
	return 0;
}

int sup_sock_client_read(struct sup_sock_client *c, int timeout_ms, json_t **msg)
{
	int64_t deadline = aalr_mono_ns() + (int64_t)timeout_ms * 1000000;

	for (;;) {
		int rc = take_line(c, msg);
		ssize_t n;

		if (rc)
			return rc < 0 ? rc : 0;
		rc = room(c);
		if (rc)
			return rc;
		n = recv(c->fd, c->buf + c->len, c->cap - c->len, 0);
		if (n > 0) {
			c->len += (size_t)n;
			continue;
		}
		if (n == 0)
			return -ECONNRESET;
		if (errno != EAGAIN && errno != EINTR)
			return -errno;
		rc = wait_fd(c->fd, POLLIN, deadline);
		if (rc)
			return rc;
	}
}

static int send_request(struct sup_sock_client *c, const char *method, const json_t *params,
			long long id, int timeout_ms)
{
	json_t *m = json_pack("{s:s, s:I, s:s, s:O*}", "jsonrpc", "2.0", "id", (json_int_t)id,
			      "method", method, "params", params);
	char *text = m ? json_dumps(m, JSON_COMPACT) : NULL;
	size_t n;
	int rc;

	json_decref(m);
	if (!text)
		return -ENOMEM;
	n = strlen(text);
	text[n] = '\n';
	rc = sup_sock_client_send(c, text, n + 1, timeout_ms);
	free(text);
	return rc;
}

static int take_answer(json_t *msg, json_t **result, struct sup_rpc_error *rpc_err)
{
	json_t *e = json_object_get(msg, "error");

	if (!e) {
		*result = json_incref(json_object_get(msg, "result"));
		return *result ? 0 : -EPROTO;
	}
	if (rpc_err) {
		const char *s = json_string_value(json_object_get(e, "message"));

		rpc_err->code = (int)json_integer_value(json_object_get(e, "code"));
		snprintf(rpc_err->message, sizeof(rpc_err->message), "%s", s ? s : "");
	}
	return -EREMOTEIO;
}

int sup_sock_client_call(struct sup_sock_client *c, const char *method, const json_t *params,
			 int timeout_ms, json_t **result, struct sup_rpc_error *rpc_err)
{
	int64_t deadline = aalr_mono_ns() + (int64_t)timeout_ms * 1000000;
	long long id = c->next_id++;
	int rc = send_request(c, method, params, id, timeout_ms);

	/* A server that refused us closed at once: its one error line may be
	 * waiting behind the failed send. */
	if (rc == -EPIPE || rc == -ECONNRESET)
		rc = 0;
	while (rc == 0) {
		int64_t left_ms = (deadline - aalr_mono_ns()) / 1000000;
		json_t *msg = NULL, *mid;

		rc = left_ms > 0 ? sup_sock_client_read(c, (int)left_ms, &msg) : -ETIMEDOUT;
		if (rc)
			break;
		mid = json_object_get(msg, "id");
		/* Ours, or an error about the connection itself (id null). */
		if ((json_is_integer(mid) && json_integer_value(mid) == id) ||
		    (json_is_null(mid) && json_object_get(msg, "error"))) {
			rc = take_answer(msg, result, rpc_err);
			json_decref(msg);
			return rc;
		}
		json_decref(msg);
	}
	return rc;
}

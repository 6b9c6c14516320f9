/* SPDX-License-Identifier: MIT */
/*
 * The supervisor's control socket: a UNIX stream socket carrying JSON-RPC 2.0,
 * one message per line ('\n'), and a small blocking client for the tests and
 * the HMI.
 *
 * Transport and protocol only. The methods (status, mode, row, stop, heat,
 * run, abort, reset, estop, trials, runs) are the caller's handlers in a
 * table; `subscribe` and `unsubscribe` are built in, because the per-client
 * topic set and rate cap live here, and sup_sock_notify() fans a topic out.
 *
 * Threads: a server is used from one thread (the supervisor's event loop);
 * handlers run in that thread, inside sup_sock_service(). A client object is
 * likewise one thread's. Nothing here blocks in the server: accepts, reads
 * and writes are non-blocking and a client that cannot keep up is dropped.
 *
 * Protocol rules of this server (JSON-RPC 2.0 where it leaves a choice):
 *  - A request (with "id": string, integer or null) gets exactly one
 *    response; a notification (no "id" member) gets none, not even an error.
 *    Requests on one connection are answered in order. A line may end in
 *    "\r\n"; empty lines are skipped. A fractional id is refused (-32600,
 *    id null): the spec discourages it and it would not compare exactly.
 *  - Batches (a JSON array) are refused with one -32600 response, id null:
 *    every method here is a single command to a robot, and a batch would
 *    need an order of execution and partial failure the spec does not give.
 *  - error.message starts with a fixed prefix per code: "parse error: ",
 *    "invalid request: ", "method not found: ", "invalid params: ",
 *    "internal error: ", and for the server's own refusals (sent with id
 *    null, then the connection is closed) "too many connections",
 *    "permission denied", "request too long".
 *  - Non-finite numbers cannot arrive: NaN, Infinity and overflowing reals
 *    such as 1e999 are not JSON, jansson refuses them and the line is a
 *    -32700 parse error. Duplicate object keys are refused the same way.
 *  - A handler that refuses must change nothing: validate every param
 *    (sup_rpc_param_*) before acting.
 *
 * Who may connect: root, the server's own uid, or a peer whose primary or
 * supplementary groups include the configured group. The groups are the
 * kernel's record of the peer at connect() (SO_PEERGROUPS), not
 * /proc/PID/status (the pid may have exited and been reused by the time we
 * read it) nor getgrouplist() (an NSS lookup that may block on a directory
 * service inside the event loop, and describes the account, not the
 * process). Others get one error line and are closed.
 */
#ifndef SUP_SOCKET_H
#define SUP_SOCKET_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include <jansson.h>

/* JSON-RPC 2.0 error codes; -32000.. are this server's own. */
enum {
	SUP_RPC_PARSE_ERROR = -32700,
	SUP_RPC_INVALID_REQUEST = -32600,
	SUP_RPC_METHOD_NOT_FOUND = -32601,
	SUP_RPC_INVALID_PARAMS = -32602,
	SUP_RPC_INTERNAL_ERROR = -32603,
	SUP_RPC_TOO_MANY_CONNECTIONS = -32000,
	SUP_RPC_PERMISSION_DENIED = -32001,
	SUP_RPC_REQUEST_TOO_LONG = -32002,
};

/* A handler's refusal: a code from the enum above (or an application code
 * outside -32768..-32000) and the message sent in error.message. */
struct sup_rpc_error {
	int code;
	char message[256];
};

/* Fill @err with @code and the formatted message, which is sent as it is
 * (write its prefix: "invalid params: speed: ..."). Returns -EINVAL, so a
 * handler can `return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS, ...)`. [any] */
int sup_rpc_fail(struct sup_rpc_error *err, int code, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

/* The connected peer, from SO_PEERCRED at accept; valid during the call. */
struct sup_sock_peer {
	uint64_t client_id;	/* unique per accepted connection, from 1 */
	pid_t pid;
	uid_t uid;
	gid_t gid;
};

/*
 * A method. @fn runs in sup_sock_service()'s thread. On success it returns 0
 * and sets *result to a new reference (NULL means a null result); on
 * refusal it returns a negative errno and fills @err (if it leaves
 * err->code 0 the client gets -32603 "internal error: " and the errno's
 * text). *result is ignored (and released) on refusal. @params is the
 * request's "params" (object or array), or NULL when absent; borrowed.
 */
struct sup_rpc_method {
	const char *name;
	int (*fn)(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err);
};

/* A topic clients may subscribe to. @max_rate_hz > 0: the client chooses a
 * rate in (0, max_rate_hz] (default max_rate_hz) and gets at most that many
 * notifications a second; 0: the topic has no rate (events), every
 * notification is delivered and "rate_hz" is refused. */
struct sup_sock_topic {
	const char *name;
	double max_rate_hz;
};

struct sup_sock_config {
	const char *path;		/* socket file; must fit sun_path (107 bytes) */
	const char *group;		/* group name, or NULL to use @gid */
	gid_t gid;			/* with group == NULL; (gid_t)-1: no group (root and own
					 * uid only). Note 0 is root's group, not "none". */
	mode_t mode;			/* permission bits of the file; 0: 0660 */
	size_t max_request_bytes;	/* longest line, '\n' excluded; 0: 65536 */
	size_t max_queue_bytes;		/* per-client output queue cap, beyond the kernel's
					 * socket buffer; must hold the longest response; 0: 1 MiB */
	unsigned max_clients;		/* connections at once; 0: 64 */
	const struct sup_rpc_method *methods;	/* borrowed until sup_sock_close() */
	size_t n_methods;
	const struct sup_sock_topic *topics;	/* borrowed until sup_sock_close() */
	size_t n_topics;
	void *ctx;			/* handed to every handler */
};

struct sup_sock_stats {
	unsigned clients;		/* connected now */
	uint64_t accepted;		/* connections admitted */
	uint64_t refused_limit;		/* closed at accept: too many connections */
	uint64_t refused_cred;		/* closed at accept: peer not allowed */
	uint64_t dropped_slow;		/* closed: output queue over its cap */
	uint64_t dropped_long;		/* closed: a request longer than the cap */
	uint64_t requests;		/* lines dispatched (requests and notifications) */
	uint64_t errors;		/* error responses sent */
	uint64_t notifications;		/* notification lines queued to clients */
	uint64_t throttled;		/* notifications skipped by a client's rate */
	uint64_t bytes_in;
	uint64_t bytes_out;
	size_t in_buf_max_bytes;	/* largest input buffer any client ever had */
	size_t out_queue_max_bytes;	/* largest output queue any client ever had */
};

struct sup_sock;

/*
 * Create, bind and listen. The file gets @mode and @group (chown and chmod
 * happen before listen(), so nobody connects through a wider mode). An
 * existing socket file is replaced when nothing answers on it (a dead
 * server's), refused when a server is listening there. Free with
 * sup_sock_close(). [init]
 * -EINVAL bad config (empty or too long path, a limit out of range, a
 *         method or topic without name, duplicate names, a method named
 *         subscribe or unsubscribe), -ENOENT unknown group name,
 *         -EADDRINUSE a live server at @path, -EEXIST @path is not a
 *         socket, -ENOMEM, or the errno of socket/bind/chown/chmod/listen.
 */
int sup_sock_open(struct sup_sock **out, const struct sup_sock_config *cfg,
		  char *err, size_t errlen);

/* Close every connection, remove the socket file (if it is still ours) and
 * free. NULL is a no-op. [init] */
void sup_sock_close(struct sup_sock *s);

/* One epoll fd that is readable when sup_sock_service() has work; add it to
 * the caller's epoll with EPOLLIN. Owned by @s. [any] */
int sup_sock_fd(const struct sup_sock *s);

/* Accept, read, dispatch complete lines, write queued output: one pass over
 * what is ready, waiting at most @timeout_ms for something (0: not at all,
 * -1: forever). At most 32 ready fds, 256 accepts and one read per client a
 * pass, so one busy client cannot hold the loop. The number of ready fds
 * handled (0: none), or -errno from epoll_wait (-EINTR included). Out of
 * descriptors, a waiting connection is still taken and refused, so the fd
 * does not stay readable. [any, not reentrant: not from a handler] */
int sup_sock_service(struct sup_sock *s, int timeout_ms);

/*
 * Send the notification {"jsonrpc":"2.0","method":@topic,"params":@params}
 * to every subscriber of @topic whose rate allows one at @now_ns
 * (CLOCK_MONOTONIC; the caller's clock, so a test needs none). @params is
 * borrowed. A subscriber whose queue would pass its cap is dropped.
 * The number of clients it was queued to, -ENOENT unknown topic, -EINVAL
 * @params not an object or array, -ENOMEM. [any, also from a handler]
 */
int sup_sock_notify(struct sup_sock *s, const char *topic, const json_t *params,
		    int64_t now_ns);

/* A snapshot of the counters. [any] */
void sup_sock_stats(const struct sup_sock *s, struct sup_sock_stats *st);

/*
 * Param helpers for handlers. @params is the object a handler received
 * (NULL or an array: "expected an object"). Each returns 1 when @name was
 * present and valid (*out set), 0 when absent and !@required (*out left
 * alone), or -EINVAL with @err filled: SUP_RPC_INVALID_PARAMS and a message
 * "invalid params: NAME: ..." naming the param. [any]
 */
/* A number (integer or real) in [@lo, @hi]. */
int sup_rpc_param_double(const json_t *params, const char *name, bool required,
			 double lo, double hi, double *out, struct sup_rpc_error *err);
/* An integer in [@lo, @hi] (a real such as 2.0 is refused). */
int sup_rpc_param_int(const json_t *params, const char *name, bool required,
		      long long lo, long long hi, long long *out, struct sup_rpc_error *err);
/* A string of at most @max_len bytes without NUL; *out borrowed from @params. */
int sup_rpc_param_string(const json_t *params, const char *name, bool required,
			 size_t max_len, const char **out, struct sup_rpc_error *err);
/* true or false. */
int sup_rpc_param_bool(const json_t *params, const char *name, bool required,
		       bool *out, struct sup_rpc_error *err);
/* 0 when every member of @params is in @names (NULL-terminated), NULL params
 * included; -EINVAL naming the first unknown one ("invalid params: NAME:
 * unknown param"), or "expected an object" for an array. */
int sup_rpc_params_only(const json_t *params, const char *const *names,
			struct sup_rpc_error *err);

/*
 * The client: connect, send request lines, read lines, each wait bounded.
 * Messages longer than 16 MiB are refused (-EMSGSIZE).
 */
struct sup_sock_client;

/* Connect to @path within @timeout_ms (> 0). Free with
 * sup_sock_client_close(). [init] -EINVAL, -ETIMEDOUT (the server's
 * backlog stayed full), -ENOMEM, or connect's errno (-ENOENT, -ECONNREFUSED,
 * -EACCES: the file's mode or group keeps us out). A connection the server
 * refuses (limit, peer check) opens fine: its error line is read next. */
int sup_sock_client_open(struct sup_sock_client **out, const char *path, int timeout_ms,
			 char *err, size_t errlen);

/* NULL is a no-op. [any] */
void sup_sock_client_close(struct sup_sock_client *c);

/* The connected socket, for poll(). [any] */
int sup_sock_client_fd(const struct sup_sock_client *c);

/* Write @len bytes as they are (a '\n' is the caller's), within
 * @timeout_ms. 0, -ETIMEDOUT, -EPIPE, or write's errno. [any] */
int sup_sock_client_send(struct sup_sock_client *c, const void *buf, size_t len,
			 int timeout_ms);

/* The next line, parsed, within @timeout_ms: 0 and *msg (a new reference),
 * -ETIMEDOUT, -ECONNRESET when the server closed (EOF, or a reset), -EPROTO
 * a line that is not JSON (the line is consumed), -EMSGSIZE, -ENOMEM. [any] */
int sup_sock_client_read(struct sup_sock_client *c, int timeout_ms, json_t **msg);

/*
 * Call @method with @params (borrowed; NULL: none) under a fresh id and wait
 * within @timeout_ms for the response with that id; notifications read on
 * the way are discarded (read them with sup_sock_client_read()). 0 and
 * *result (a new reference, json null included); -EREMOTEIO when the server
 * answered with an error, or refused the connection with its id-null line
 * (@rpc_err filled when non-NULL); -EPROTO a response with neither result
 * nor error; or the errors of send and read. [any]
 */
int sup_sock_client_call(struct sup_sock_client *c, const char *method, const json_t *params,
			 int timeout_ms, json_t **result, struct sup_rpc_error *rpc_err);

#endif /* SUP_SOCKET_H */

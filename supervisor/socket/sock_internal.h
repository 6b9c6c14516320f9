/* SPDX-License-Identifier: MIT */
/* For the socket module's own files only: the server's and a client's state. */
#ifndef SOCK_INTERNAL_H
#define SOCK_INTERNAL_H

#include "sup_socket.h"

/* The listening socket's epoll key; a client's is its slot index. */
#define SOCK_LISTEN_KEY UINT64_MAX

enum sock_state { SOCK_FREE, SOCK_LIVE, SOCK_DEAD };

/* A byte buffer: bytes [head, len) are pending. */
struct sock_buf {
	char *data;
	size_t head, len, cap;
};

struct sock_sub {
	int64_t period_ns;	/* 0: every notification */
	int64_t last_ns;
	bool on;
	bool sent_once;
};

struct sock_client {
	enum sock_state state;
	int fd;
	bool want_out;		/* EPOLLOUT armed */
	bool eof;		/* no more reading: close once the queue is out */
	struct sup_sock_peer peer;
	struct sock_buf in, out;
	struct sock_sub *subs;	/* one per topic of the config */
};

struct sup_sock {
	struct sup_sock_config cfg;
	char *path;
	dev_t dev;
	ino_t ino;
	int listen_fd;
	int spare_fd;		/* /dev/null, given up to refuse a connect at EMFILE */
	int epoll_fd;
	uid_t own_uid;
	gid_t gid;		/* (gid_t)-1: none */
	uint64_t next_client_id;
	struct sock_client *clients;	/* cfg.max_clients slots */
	struct sup_sock_stats st;
	bool in_service;
};

/* Queue @len bytes to @c's output and try to write them; a queue that would
 * pass its cap drops @c (counted). 0, or -EPIPE when @c is (now) dead. */
int sup_sock__queue(struct sup_sock *s, struct sock_client *c, const char *buf, size_t len);
/* Queue one JSON value as a line. */
int sup_sock__queue_json(struct sup_sock *s, struct sock_client *c, const json_t *msg);
/* Close @c's fd now; its memory is reclaimed when the service pass ends. */
void sup_sock__drop(struct sup_sock *s, struct sock_client *c);
/* Queue an error response with id @id (NULL: null). */
int sup_sock__error(struct sup_sock *s, struct sock_client *c, const json_t *id, int code,
		    const char *fmt, ...) __attribute__((format(printf, 5, 6)));
/* An error response line, '\n'-terminated, malloc'd; NULL on ENOMEM. */
char *sup_sock__error_line(const json_t *id, int code, const char *msg);
/* Reclaim dead clients unless a service pass is running. */
void sup_sock__reap_outside(struct sup_sock *s);
/* Accept what is waiting: admitted, or refused with one line and closed. */
void sup_sock__accept_ready(struct sup_sock *s);
/* Set the epoll events of @c. */
void sup_sock__set_events(struct sup_sock *s, struct sock_client *c, uint32_t events);
/* Parse and answer one line (no '\n'). */
void sup_sock__dispatch(struct sup_sock *s, struct sock_client *c, const char *line, size_t len);

#endif /* SOCK_INTERNAL_H */

/* SPDX-License-Identifier: MIT */
/* hmi/top's own: the supervisor's side of the view. Not for other modules. */
#ifndef AALR_TOP_INTERNAL_H
#define AALR_TOP_INTERNAL_H

#include <stdint.h>

#include <jansson.h>

#include "aalr_top.h"
#include "sup_socket.h"

/* Two connections: sup_sock_client_call() discards the notifications it
 * reads on its way to a response, so the events topic has its own. */
struct top_sup {
	char path[108];
	struct sup_sock_client *calls, *events;
	int64_t retry_ns;     /* the next connect attempt, CLOCK_MONOTONIC */
	bool need_trials;     /* a trial line came: ask for the list again */
	struct aalr_top_sup view;
};

/* Every socket wait of a refresh is bounded by this, so a stuck supervisor
 * slows the view to a few refreshes a second, never freezes it. */
#define TOP_SUP_CALL_MS 300
/* How often a missing supervisor is looked for again. */
#define TOP_SUP_RETRY_NS 2000000000LL

/* [init] */
void top_sup__init(struct top_sup *s, const char *path);
/* Connect when due, drain the events, ask status (and trials when a trial
 * finished); the outcome is in s->view. [init: it connects] */
void top_sup__refresh(struct top_sup *s, int64_t now_ns);
/* [init] */
void top_sup__close(struct top_sup *s);

/* The events ring's text for one notification's params ({"source":"sup",
 * "text"} or {"source":"rt","kind",...}); 0, or -ENOENT for one not worth a
 * line (a stroke boundary: the stroke count is on screen), -EINVAL for
 * params of another shape. [any] */
int top_sup__event_text(const json_t *params, char *buf, size_t len);
/* The progress parts of a status result (@status, an object) into @v:
 * "sweep" ({"done", "total", "left_s", "label"} or null), each
 * "zones"[i]."left_s", "melt_left_s" and "melted_dwell_s" (a number or
 * null). Each part is checked on its own (counts whole, 0 <= done <= total,
 * 1 <= total <= TOP_SUP_MAX_TRIALS, seconds in 0 .. TOP_SUP_MAX_S); a part
 * that is null, absent or out of shape is set to none and the rest is
 * kept. 0, or -EINVAL when some part was refused. [any] */
int top_sup__progress(const json_t *status, struct aalr_top_sup *v);
#define TOP_SUP_MAX_TRIALS 1000000u
#define TOP_SUP_MAX_S 1e7 /* 116 days: beyond it a number is no estimate */
/* The last trial of a trials result (an array), summarised; 0, -ENOENT (none),
 * -EINVAL (not an array of objects). [any] */
int top_sup__trial_text(const json_t *trials, char *buf, size_t len, uint32_t *n);

#endif

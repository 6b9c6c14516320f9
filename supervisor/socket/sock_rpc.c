/* SPDX-License-Identifier: MIT */
/* JSON-RPC 2.0 over the lines: validation, dispatch, the built-in
 * subscribe/unsubscribe and the notification fan-out. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sock_internal.h"

char *sup_sock__error_line(const json_t *id, int code, const char *msg)
{
	json_t *m = json_pack("{s:s, s:O?, s:{s:i, s:s}}", "jsonrpc", "2.0", "id", id, "error",
			      "code", code, "message", msg);
	char *text, *line;
	size_t n;

	if (!m)
		return NULL;
	text = json_dumps(m, JSON_COMPACT);
	json_decref(m);
	if (!text)
		return NULL;
	n = strlen(text);
	line = realloc(text, n + 2);
	if (!line) {
		free(text);
		return NULL;
	}
	line[n] = '\n';
	line[n + 1] = '\0';
	return line;
}

int sup_sock__error(struct sup_sock *s, struct sock_client *c, const json_t *id, int code,
		    const char *fmt, ...)
{
	char msg[512];
	char *line;
	va_list ap;
	int rc;

	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	s->st.errors++;
	line = sup_sock__error_line(id, code, msg);
	if (!line)
		return -ENOMEM;
	rc = sup_sock__queue(s, c, line, strlen(line));
	free(line);
	return rc;
}

int sup_sock__queue_json(struct sup_sock *s, struct sock_client *c, const json_t *msg)
{
	char *text = json_dumps(msg, JSON_COMPACT);
	size_t n;
	int rc;

	if (!text)
		return -ENOMEM;
	/* json_dumps escapes control characters in strings and JSON_COMPACT
	 * adds no whitespace, so the text holds no '\n' of its own. */
	n = strlen(text);
	text[n] = '\n';
	rc = sup_sock__queue(s, c, text, n + 1);
	free(text);
	return rc;
}

static int respond(struct sup_sock *s, struct sock_client *c, const json_t *id, json_t *result)
{
	json_t *m = json_pack("{s:s, s:O?, s:o}", "jsonrpc", "2.0", "id", id, "result",
			      result ? result : json_null());
	int rc;

	if (!m)
		return sup_sock__error(s, c, id, SUP_RPC_INTERNAL_ERROR,
				       "internal error: out of memory");
	rc = sup_sock__queue_json(s, c, m);
	json_decref(m);
	return rc;
}

static int topic_index(const struct sup_sock *s, const char *name)
{
	for (size_t i = 0; i < s->cfg.n_topics; i++)
		if (strcmp(s->cfg.topics[i].name, name) == 0)
			return (int)i;
	return -1;
}

static int parse_topic(const struct sup_sock *s, const json_t *params, int *idx,
		       struct sup_rpc_error *err)
{
	const char *name;
	int rc = sup_rpc_param_string(params, "topic", true, 64, &name, err);

	if (rc < 0)
		return rc;
	*idx = topic_index(s, name);
	if (*idx < 0)
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: topic: no topic '%s'", name);
	return 0;
}

/* {"topic": NAME, "rate_hz": R}: R in [0.001, the topic's max], default the
 * max; a topic without a rate refuses R. Subscribing again sets the rate. */
static int subscribe(struct sup_sock *s, struct sock_client *c, const json_t *params,
		     json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"topic", "rate_hz", NULL};
	const struct sup_sock_topic *t;
	double rate = 0;
	int idx, rc;

	rc = sup_rpc_params_only(params, names, err);
	if (!rc)
		rc = parse_topic(s, params, &idx, err);
	if (rc)
		return rc;
	t = &s->cfg.topics[idx];
	if (t->max_rate_hz > 0) {
		rate = t->max_rate_hz;
		rc = sup_rpc_param_double(params, "rate_hz", false, 0.001, t->max_rate_hz, &rate,
					  err);
	} else if (json_object_get(params, "rate_hz")) {
		rc = sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				  "invalid params: rate_hz: topic '%s' has no rate", t->name);
	}
	if (rc < 0)
		return rc;
	c->subs[idx] = (struct sock_sub){
		.period_ns = rate > 0 ? (int64_t)(1e9 / rate + 0.5) : 0, .on = true};
	*result = rate > 0 ? json_pack("{s:s, s:f}", "topic", t->name, "rate_hz", rate)
			   : json_pack("{s:s, s:n}", "topic", t->name, "rate_hz");
	return 0;
}

static int unsubscribe(struct sup_sock *s, struct sock_client *c, const json_t *params,
		       json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"topic", NULL};
	int idx, rc;

	rc = sup_rpc_params_only(params, names, err);
	if (!rc)
		rc = parse_topic(s, params, &idx, err);
	if (rc)
		return rc;
	c->subs[idx].on = false;
	*result = json_pack("{s:s}", "topic", s->cfg.topics[idx].name);
	return 0;
}

static const struct sup_rpc_method *find_method(const struct sup_sock *s, const char *name)
{
	for (size_t i = 0; i < s->cfg.n_methods; i++)
		if (strcmp(s->cfg.methods[i].name, name) == 0)
			return &s->cfg.methods[i];
	return NULL;
}

static int call(struct sup_sock *s, struct sock_client *c, const char *name,
		const json_t *params, json_t **result, struct sup_rpc_error *err)
{
	const struct sup_rpc_method *m;

	if (strcmp(name, "subscribe") == 0)
		return subscribe(s, c, params, result, err);
	if (strcmp(name, "unsubscribe") == 0)
		return unsubscribe(s, c, params, result, err);
	m = find_method(s, name);
	if (!m)
		return sup_rpc_fail(err, SUP_RPC_METHOD_NOT_FOUND, "method not found: %s", name);
	return m->fn(s->cfg.ctx, &c->peer, params, result, err);
}

/* The envelope's rules; NULL when it is a valid request or notification. */
static const char *envelope_problem(const json_t *msg, const json_t *id)
{
	const json_t *v = json_object_get(msg, "jsonrpc");
	const json_t *p = json_object_get(msg, "params");

	if (!json_is_string(v) || strcmp(json_string_value(v), "2.0") != 0)
		return "invalid request: jsonrpc must be \"2.0\"";
	if (!json_is_string(json_object_get(msg, "method")))
		return "invalid request: method must be a string";
	if (p && !json_is_object(p) && !json_is_array(p))
		return "invalid request: params must be an object or an array";
	if (id && !json_is_string(id) && !json_is_integer(id) && !json_is_null(id))
		return "invalid request: id must be a string, an integer or null";
	return NULL;
}

static void answer(struct sup_sock *s, struct sock_client *c, const json_t *msg)
{
	const json_t *id = json_object_get(msg, "id");
	const char *why = envelope_problem(msg, id);
	struct sup_rpc_error err = {0};
	json_t *result = NULL;
	int rc;

	if (why) {
		bool id_ok = json_is_string(id) || json_is_integer(id);

		sup_sock__error(s, c, id_ok ? id : NULL, SUP_RPC_INVALID_REQUEST, "%s", why);
		return;
	}
	rc = call(s, c, json_string_value(json_object_get(msg, "method")),
		  json_object_get(msg, "params"), &result, &err);
	if (rc < 0) {
		json_decref(result);
		if (!id)
			return;
		if (err.code)
			sup_sock__error(s, c, id, err.code, "%s", err.message);
		else
			sup_sock__error(s, c, id, SUP_RPC_INTERNAL_ERROR, "internal error: %s",
					strerror(-rc));
		return;
	}
	if (id)
		respond(s, c, id, result);
	else
		json_decref(result);
}

void sup_sock__dispatch(struct sup_sock *s, struct sock_client *c, const char *line, size_t len)
{
	json_error_t e;
	json_t *msg;

	s->st.requests++;
	msg = json_loadb(line, len, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &e);
	if (!msg) {
		sup_sock__error(s, c, NULL, SUP_RPC_PARSE_ERROR, "parse error: %s (byte %d)", e.text,
				e.position);
		return;
	}
	if (json_is_array(msg))
		sup_sock__error(s, c, NULL, SUP_RPC_INVALID_REQUEST,
				"invalid request: batch requests are not supported");
	else if (!json_is_object(msg))
		sup_sock__error(s, c, NULL, SUP_RPC_INVALID_REQUEST,
				"invalid request: expected an object");
	else
		answer(s, c, msg);
	json_decref(msg);
}

/* True when @sub takes a notification at @now_ns. The slot advances by one
 * period, so the mean rate is the chosen one even when the caller's ticks
 * jitter around it; after a silence it restarts from now. */
static bool rate_allows(struct sock_sub *sub, int64_t now_ns)
{
	if (!sub->sent_once || sub->period_ns == 0) {
		sub->sent_once = true;
		sub->last_ns = now_ns;
		return true;
	}
	if (now_ns - sub->last_ns < sub->period_ns)
		return false;
	sub->last_ns = now_ns - sub->last_ns < 2 * sub->period_ns ? sub->last_ns + sub->period_ns
								   : now_ns;
	return true;
}

int sup_sock_notify(struct sup_sock *s, const char *topic, const json_t *params, int64_t now_ns)
{
	int idx = topic ? topic_index(s, topic) : -1;
	json_t *m;
	char *text;
	size_t n;
	int sent = 0;

	if (idx < 0)
		return -ENOENT;
	if (!json_is_object(params) && !json_is_array(params))
		return -EINVAL;
	m = json_pack("{s:s, s:s, s:O}", "jsonrpc", "2.0", "method", topic, "params", params);
	text = m ? json_dumps(m, JSON_COMPACT) : NULL;
	json_decref(m);
	if (!text)
		return -ENOMEM;
	n = strlen(text);
	text[n] = '\n';
	for (unsigned i = 0; i < s->cfg.max_clients; i++) {
		struct sock_client *c = &s->clients[i];

		if (c->state != SOCK_LIVE || !c->subs[idx].on)
			continue;
		if (!rate_allows(&c->subs[idx], now_ns)) {
			s->st.throttled++;
			continue;
		}
		if (sup_sock__queue(s, c, text, n + 1) == 0) {
			s->st.notifications++;
			sent++;
		}
	}
	free(text);
	sup_sock__reap_outside(s);
	return sent;
}

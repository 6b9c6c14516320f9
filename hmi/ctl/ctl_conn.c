/* SPDX-License-Identifier: MIT */
/* Which socket, the connection, one call: each failure said once, in the
 * words an operator acts on. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "aalr_conf.h"
#include "ctl_internal.h"

int64_t ctl__now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

int ctl__left_ms(int64_t deadline_ns, int cap_ms)
{
	int64_t left;

	if (!deadline_ns)
		return cap_ms;
	left = (deadline_ns - ctl__now_ns()) / 1000000;
	if (left <= 0)
		return 0;
	return left < cap_ms ? (int)left : cap_ms;
}

/* --config, then $AALR_CONFIG, then the installed one, then the tree's. */
static const char *config_path(const struct ctl *g)
{
	static const char *const defaults[] = {"/etc/aalr/aalr.ini", "config/aalr.ini"};
	const char *env = getenv("AALR_CONFIG");

	if (g->config)
		return g->config;
	if (env && env[0])
		return env;
	for (size_t i = 0; i < sizeof(defaults) / sizeof(defaults[0]); i++)
		if (access(defaults[i], R_OK) == 0)
			return defaults[i];
	return NULL;
}

int ctl__resolve(struct ctl *g)
{
	struct aalr_conf *c;
	char err[512];

	g->config = config_path(g);
	if (g->socket_opt) {
		snprintf(g->socket, sizeof(g->socket), "%s", g->socket_opt);
		return 0;
	}
	if (!g->config)
		return aalr_cli_fail("no configuration: give --config FILE or --socket PATH (or "
				     "set AALR_CONFIG; tried /etc/aalr/aalr.ini, config/aalr.ini)");
	c = malloc(sizeof(*c));
	if (!c)
		return aalr_cli_fail("%s", strerror(ENOMEM));
	if (aalr_conf_load(c, g->config, err, sizeof(err)) != 0) {
		free(c);
		return aalr_cli_fail("%s", err);
	}
	snprintf(g->socket, sizeof(g->socket), "%s", c->supervisor.socket);
	free(c);
	if (!g->socket[0])
		return aalr_cli_fail("%s: [supervisor] socket is empty: this configuration has no "
				     "control socket", g->config);
	return 0;
}

int ctl__connect(struct ctl *g, struct sup_sock_client **out)
{
	char err[256];
	int rc = sup_sock_client_open(out, g->socket, g->timeout_ms, err, sizeof(err));

	if (rc == -ENOENT || rc == -ECONNREFUSED)
		return aalr_cli_fail("aalr-supervisor is not running (no socket at %s): start it "
				     "with `aalr-supervisor --config %s`",
				     g->socket, g->config ? g->config : "FILE");
	if (rc == -EACCES)
		return aalr_cli_fail("%s: permission denied (the socket is for root and the "
				     "socket_group of [supervisor])", g->socket);
	if (rc)
		return aalr_cli_fail("%s: %s", g->socket, err[0] ? err : strerror(-rc));
	return 0;
}

int ctl__print_json(const json_t *j)
{
	if (json_dumpf(j, stdout, JSON_COMPACT) != 0 || fputc('\n', stdout) == EOF ||
	    fflush(stdout) != 0)
		return aalr_cli_fail("stdout: %s", strerror(errno ? errno : EIO));
	return 0;
}

int ctl__call(struct ctl *g, struct sup_sock_client *c, const char *method, json_t *params,
	      json_t **result)
{
	struct sup_rpc_error e = {0};
	int rc = sup_sock_client_call(c, method, params, g->timeout_ms, result, &e);

	json_decref(params);
	if (rc == 0)
		return 0;
	if (rc == -EREMOTEIO) {
		if (g->json) {
			json_t *j = json_pack("{s:{s:i, s:s}}", "error", "code", e.code, "message",
					      e.message);

			if (j)
				(void)ctl__print_json(j);
			json_decref(j);
		}
		return aalr_cli_fail("%s: %s", method, e.message);
	}
	if (rc == -ETIMEDOUT)
		return aalr_cli_fail("%s: no answer from aalr-supervisor within %.3g s (--timeout)",
				     method, g->timeout_ms / 1000.0);
	if (rc == -ECONNRESET || rc == -EPIPE)
		return aalr_cli_fail("%s: aalr-supervisor closed the connection", method);
	return aalr_cli_fail("%s: %s", method, strerror(-rc));
}

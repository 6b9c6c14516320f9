/* SPDX-License-Identifier: MIT */
/* The parent's side: the child process, its requests served with the
 * host's callbacks, the wall-time limit, the one abort path. */
#include "script_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lauxlib.h>

#include "aalr_err.h"

struct sup_script {
	struct sup_script_host host;
	struct sup_script_config cfg;
	char name[SUP_SCRIPT_LABEL_LEN];
	pid_t pid;
	int fd;
	bool ended;
	struct sup_script_result res;
	/* the request being carried out over several steps (mode, wait, probe) */
	bool pending;
	struct sup_script__msg req;
	int64_t deadline_ns;
	/* the child computes between an answer and its next request */
	bool busy;
	int64_t busy_since_ns;
};

void sup_script_config_default(struct sup_script_config *cfg)
{
	cfg->mem_max_bytes = 64u << 20;
	cfg->max_instructions = 200000000u;
	cfg->wall_max_s = 10.0;
	cfg->poll_ms = 10;
	cfg->heat_max_c = 60.0;
}

static int64_t mono_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static int config_check(const struct sup_script_config *c, char *err, size_t errlen)
{
	if (!(c->mem_max_bytes >= (256u << 10)))
		return aalr_fail(err, errlen, -EINVAL, "script: mem_max_bytes must be at least 256 KiB");
	if (!(c->max_instructions >= SUP_SCRIPT__HOOK_EVERY))
		return aalr_fail(err, errlen, -EINVAL, "script: max_instructions must be at least %d",
				 SUP_SCRIPT__HOOK_EVERY);
	if (!(c->wall_max_s > 0 && c->wall_max_s <= SUP_SCRIPT_MAX_WAIT_S))
		return aalr_fail(err, errlen, -EINVAL, "script: wall_max_s must be in (0, 86400]");
	if (!(c->poll_ms >= 0 && c->poll_ms <= 1000))
		return aalr_fail(err, errlen, -EINVAL, "script: poll_ms must be in [0, 1000]");
	if (!(c->heat_max_c > 0 && c->heat_max_c <= 100))
		return aalr_fail(err, errlen, -EINVAL, "script: heat_max_c must be in (0, 100]");
	return 0;
}

static int host_check(const struct sup_script_host *h, char *err, size_t errlen)
{
	if (!h || !h->now_ns || !h->mode_begin || !h->mode_poll || !h->row || !h->stop || !h->heat ||
	    !h->probe_begin || !h->probe_poll || !h->sample || !h->mark || !h->log || !h->trial ||
	    !h->on_abort)
		return aalr_fail(err, errlen, -EINVAL, "script: every host callback must be set");
	return 0;
}

static int name_check(const char *name, char *err, size_t errlen)
{
	size_t n = name ? strlen(name) : 0;

	if (!(n >= 1 && n < SUP_SCRIPT_LABEL_LEN))
		return aalr_fail(err, errlen, -EINVAL, "script: the name must be 1 to %u bytes",
				 SUP_SCRIPT_LABEL_LEN - 1);
	return 0;
}

int sup_script_check(const char *name, const char *text, size_t len, const struct sup_script_config *cfg,
		     char *err, size_t errlen)
{
	struct sup_script_config def;
	char chunkname[SUP_SCRIPT_LABEL_LEN + 2];
	int rc = name_check(name, err, errlen);

	if (rc)
		return rc;
	if (!cfg) {
		sup_script_config_default(&def);
		cfg = &def;
	}
	rc = config_check(cfg, err, errlen);
	if (rc)
		return rc;
	lua_State *L = sup_script__state_new(cfg);

	if (!L)
		return aalr_fail(err, errlen, -ENOMEM, "%s: out of memory creating the interpreter", name);
	snprintf(chunkname, sizeof(chunkname), "=%s", name);
	int st = luaL_loadbufferx(L, text, len, chunkname, "t");

	if (st == LUA_ERRMEM)
		rc = aalr_fail(err, errlen, -ENOMEM, "%s: memory limit of %zu bytes reached", name,
			       cfg->mem_max_bytes);
	else if (st != LUA_OK)
		rc = aalr_fail(err, errlen, -EINVAL, "%s", lua_tostring(L, -1));
	sup_script__state_close(L);
	return rc;
}

/* ---- the end of a run ---------------------------------------------------- */

static void reap(struct sup_script *s, int *status)
{
	/* Never kill(-1) or waitpid(-1): pid is ours only while > 0. */
	if (s->pid > 0) {
		kill(s->pid, SIGKILL);
		while (waitpid(s->pid, status, 0) < 0 && errno == EINTR)
			;
		s->pid = -1;
	}
	close(s->fd);
	s->fd = -1;
}

static void account_busy(struct sup_script *s)
{
	if (s->busy) {
		s->res.wall_used_s += (double)(mono_ns() - s->busy_since_ns) / 1e9;
		s->busy = false;
	}
}

/* The one way a run ends: the child gone, the result final, on_abort once
 * for anything but success. */
static void finish(struct sup_script *s, enum sup_script_state state, const char *reason)
{
	int status;

	if (s->ended)
		return;
	account_busy(s);
	s->ended = true;
	s->pending = false;
	reap(s, &status);
	s->res.state = state;
	snprintf(s->res.reason, sizeof(s->res.reason), "%s", reason ? reason : "");
	if (state != SUP_SCRIPT_DONE)
		s->host.on_abort(s->host.ctx, s->res.reason);
}

static void child_gone(struct sup_script *s)
{
	char why[SUP_SCRIPT_REASON_LEN];
	int status = 0;

	/* Reap first to say how it ended; finish() then finds nothing to kill. */
	while (waitpid(s->pid, &status, 0) < 0 && errno == EINTR)
		;
	if (WIFSIGNALED(status))
		snprintf(why, sizeof(why), "%s: the script's process died (signal %d) without a result",
			 s->name, WTERMSIG(status));
	else
		snprintf(why, sizeof(why), "%s: the script's process exited (%d) without a result", s->name,
			 WEXITSTATUS(status));
	s->pid = -1;
	finish(s, SUP_SCRIPT_ABORTED, why);
}

/* ---- serving requests ---------------------------------------------------- */

static void answer(struct sup_script *s, int rc)
{
	s->req.rc = rc;
	s->pending = false;
	s->res.requests++;
	if (send(s->fd, &s->req, sizeof(s->req), MSG_NOSIGNAL | MSG_DONTWAIT) != (ssize_t)sizeof(s->req)) {
		/* SEQPACKET with one message in flight: only a dead peer refuses. */
		child_gone(s);
		return;
	}
	s->busy = true;
	s->busy_since_ns = mono_ns();
}

static void wait_begin(struct sup_script *s, double secs)
{
	s->deadline_ns = s->host.now_ns(s->host.ctx) + (int64_t)(secs * 1e9);
	s->pending = true;
}

static void serve_trial(struct sup_script *s)
{
	struct sup_script_trial *t = &s->req.u.trial;
	const char *why;

	t->label[sizeof(t->label) - 1] = '\0';
	if (sup_script__row_check(&t->p, &why) || sup_script__wait_check(t->settle_s, &why) ||
	    sup_script__wait_check(t->measure_s, &why) ||
	    !(t->sweep_k <= t->sweep_n && (t->sweep_n == 0 || t->sweep_k >= 1)) ||
	    !(t->sweep_left_s >= 0 && t->sweep_left_s < INFINITY)) {
		answer(s, -EINVAL);
		return;
	}
	t->index = s->res.trials;
	t->speed_truth_mm_s = NAN;
	t->speed_pred_mm_s = NAN;
	t->n_zones = 0;
	t->faults = 0;
	int rc = s->host.trial(s->host.ctx, t);

	if (rc == 0)
		s->res.trials++;
	answer(s, rc);
}

static void serve_sample(struct sup_script *s)
{
	struct sup_script_sample *o = &s->req.u.sample;

	memset(o, 0, sizeof(*o));
	o->angle_deg = NAN;
	o->speed_mm_s = NAN;
	answer(s, s->host.sample(s->host.ctx, o));
}

static void serve(struct sup_script *s)
{
	struct sup_script__msg *m = &s->req;
	struct sup_script_host *h = &s->host;
	const char *why;
	int rc;

	m->text[sizeof(m->text) - 1] = '\0';
	switch (m->op) {
	case SUP_SCRIPT__MODE:
		if (!(m->u.mode == SUP_SCRIPT_AERIAL || m->u.mode == SUP_SCRIPT_AQUATIC))
			return answer(s, -EINVAL);
		rc = h->mode_begin(h->ctx, (enum sup_script_mode)m->u.mode);
		if (rc < 0)
			return answer(s, rc);
		s->pending = true;
		return;
	case SUP_SCRIPT__ROW:
		if (sup_script__row_check(&m->u.row, &why))
			return answer(s, -EINVAL);
		return answer(s, h->row(h->ctx, &m->u.row));
	case SUP_SCRIPT__STOP:
		return answer(s, h->stop(h->ctx));
	case SUP_SCRIPT__WAIT:
	case SUP_SCRIPT__REST:
		if (sup_script__wait_check(m->u.wait_s, &why))
			return answer(s, -EINVAL);
		if (m->op == SUP_SCRIPT__REST && (rc = h->stop(h->ctx)) < 0)
			return answer(s, rc);
		return wait_begin(s, m->u.wait_s);
	case SUP_SCRIPT__MARK:
		return answer(s, h->mark(h->ctx, m->text));
	case SUP_SCRIPT__SAMPLE:
		return serve_sample(s);
	case SUP_SCRIPT__HEAT:
		if (sup_script__heat_check(m->u.heat.zone_mask, m->u.heat.target_c, s->cfg.heat_max_c, &why))
			return answer(s, -EINVAL);
		return answer(s, h->heat(h->ctx, m->u.heat.zone_mask, m->u.heat.target_c));
	case SUP_SCRIPT__PROBE:
		rc = h->probe_begin(h->ctx);
		if (rc < 0)
			return answer(s, rc);
		s->pending = true;
		return;
	case SUP_SCRIPT__TRIAL:
		return serve_trial(s);
	case SUP_SCRIPT__LOG:
		return answer(s, h->log(h->ctx, m->text));
	case SUP_SCRIPT__PROGRESS:
		m->u.progress.label[sizeof(m->u.progress.label) - 1] = '\0';
		if (sup_script__progress_check(&m->u.progress, &why))
			return answer(s, -EINVAL);
		return answer(s, h->progress ? h->progress(h->ctx, &m->u.progress) : 0);
	case SUP_SCRIPT__DONE:
		return finish(s, SUP_SCRIPT_DONE, NULL);
	case SUP_SCRIPT__FAIL:
		return finish(s, SUP_SCRIPT_ABORTED, m->text);
	default: {
		char why_op[SUP_SCRIPT_REASON_LEN];

		snprintf(why_op, sizeof(why_op), "%s: protocol: unknown request %u", s->name, m->op);
		return finish(s, SUP_SCRIPT_ABORTED, why_op);
	}
	}
}

/* The pending call, polled: answered when it is over. */
static void poll_pending(struct sup_script *s)
{
	struct sup_script_host *h = &s->host;
	int rc;

	switch (s->req.op) {
	case SUP_SCRIPT__MODE:
		rc = h->mode_poll(h->ctx);
		if (rc != 0)
			answer(s, rc < 0 ? rc : 0);
		return;
	case SUP_SCRIPT__PROBE: {
		double k = NAN;
		bool rigid = false;

		rc = h->probe_poll(h->ctx, &k, &rigid);
		if (rc == 0)
			return;
		s->req.u.probe.k_nm_rad = k;
		s->req.u.probe.rigid = rigid;
		answer(s, rc < 0 ? rc : 0);
		return;
	}
	default: /* WAIT, REST */
		if (h->now_ns(h->ctx) >= s->deadline_ns)
			answer(s, 0);
		return;
	}
}

static void check_wall(struct sup_script *s)
{
	char why[SUP_SCRIPT_REASON_LEN];

	if (!s->busy)
		return;
	double used = s->res.wall_used_s + (double)(mono_ns() - s->busy_since_ns) / 1e9;

	if (used < s->cfg.wall_max_s)
		return;
	snprintf(why, sizeof(why),
		 "%s: wall-time limit of %.3g s reached outside robot calls (stopped: a loop, or a"
		 " library call such as a pattern match that did not return)",
		 s->name, s->cfg.wall_max_s);
	finish(s, SUP_SCRIPT_ABORTED, why);
}

/* While a call is pending the child only waits for its answer: anything
 * on the socket is its end (a crash, a kill) or a breach of the protocol.
 * Without this look a child killed during wait(3600) would be noticed an
 * hour later. */
static bool pending_child_alive(struct sup_script *s)
{
	struct sup_script__msg extra;
	ssize_t n = recv(s->fd, &extra, sizeof(extra), MSG_DONTWAIT);
	char why[SUP_SCRIPT_REASON_LEN];

	if (n < 0 && (errno == EAGAIN || errno == EINTR))
		return true;
	if (n <= 0) {
		child_gone(s);
		return false;
	}
	snprintf(why, sizeof(why), "%s: protocol: a request while one is pending", s->name);
	finish(s, SUP_SCRIPT_ABORTED, why);
	return false;
}

int sup_script_step(struct sup_script *s)
{
	while (!s->ended) {
		if (s->pending) {
			if (!pending_child_alive(s))
				break;
			poll_pending(s);
			if (s->pending)
				break;
			continue;
		}
		ssize_t n = recv(s->fd, &s->req, sizeof(s->req), MSG_DONTWAIT);

		if (n < 0 && (errno == EAGAIN || errno == EINTR))
			break;
		if (n <= 0) {
			child_gone(s);
			break;
		}
		account_busy(s);
		if (n != (ssize_t)sizeof(s->req)) {
			char why[SUP_SCRIPT_REASON_LEN];

			snprintf(why, sizeof(why), "%s: protocol: a message of %zd bytes", s->name, n);
			finish(s, SUP_SCRIPT_ABORTED, why);
			break;
		}
		serve(s);
	}
	if (!s->ended)
		check_wall(s);
	return s->ended ? 0 : 1;
}

int sup_script_timeout_ms(const struct sup_script *s)
{
	if (s->ended)
		return 0;
	if (s->pending)
		return s->cfg.poll_ms;
	double left_ms = (s->cfg.wall_max_s - s->res.wall_used_s) * 1e3 -
			 (s->busy ? (double)(mono_ns() - s->busy_since_ns) / 1e6 : 0.0);

	if (!(left_ms < 1000.0))
		return 1000;
	return left_ms > 1.0 ? (int)ceil(left_ms) : 1;
}

int sup_script_fd(const struct sup_script *s)
{
	return s->fd;
}

int sup_script_abort(struct sup_script *s, const char *reason)
{
	if (s->ended)
		return -EALREADY;
	finish(s, SUP_SCRIPT_ABORTED, reason ? reason : "aborted");
	return 0;
}

const struct sup_script_result *sup_script_result(const struct sup_script *s)
{
	return &s->res;
}

int sup_script_start(struct sup_script **out, const char *name, const char *text, size_t len,
		     const struct sup_script_host *host, const struct sup_script_config *cfg,
		     char *err, size_t errlen)
{
	struct sup_script_config def;
	int sv[2];
	int rc = host_check(host, err, errlen);

	if (rc || (rc = name_check(name, err, errlen)))
		return rc;
	if (!text)
		return aalr_fail(err, errlen, -EINVAL, "%s: no script text", name);
	if (!cfg) {
		sup_script_config_default(&def);
		cfg = &def;
	}
	if ((rc = config_check(cfg, err, errlen)))
		return rc;
	struct sup_script *s = calloc(1, sizeof(*s));

	if (!s)
		return aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", name);
	s->host = *host;
	s->cfg = *cfg;
	snprintf(s->name, sizeof(s->name), "%s", name);
	if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) < 0) {
		rc = aalr_fail(err, errlen, -errno, "%s: socketpair: %s", name, strerror(errno));
		goto err_free;
	}
	pid_t parent = getpid();

	s->pid = fork();
	if (s->pid < 0) {
		rc = aalr_fail(err, errlen, -errno, "%s: fork: %s", name, strerror(errno));
		goto err_close;
	}
	if (s->pid == 0) {
		close(sv[0]);
		sup_script__child(sv[1], parent, s->name, text, len, &s->cfg);
	}
	close(sv[1]);
	s->fd = sv[0];
	s->busy = true;
	s->busy_since_ns = mono_ns();
	s->res.state = SUP_SCRIPT_RUNNING;
	*out = s;
	return 0;

err_close:
	close(sv[0]);
	close(sv[1]);
err_free:
	free(s);
	return rc;
}

void sup_script_free(struct sup_script *s)
{
	if (!s)
		return;
	if (!s->ended)
		finish(s, SUP_SCRIPT_ABORTED, "freed while running");
	free(s);
}

int sup_script_run(const char *name, const char *text, size_t len, const struct sup_script_host *host,
		   const struct sup_script_config *cfg, struct sup_script_result *res, char *err,
		   size_t errlen)
{
	struct sup_script *s;
	int rc = sup_script_start(&s, name, text, len, host, cfg, err, errlen);

	if (rc)
		return rc;
	while (sup_script_step(s)) {
		struct pollfd p = {.fd = sup_script_fd(s), .events = POLLIN};

		poll(&p, 1, sup_script_timeout_ms(s));
	}
	if (res)
		*res = s->res;
	rc = s->res.state == SUP_SCRIPT_DONE ? 0 : -ECANCELED;
	if (rc)
		aalr_fail(err, errlen, rc, "%s", s->res.reason);
	sup_script_free(s);
	return rc;
}

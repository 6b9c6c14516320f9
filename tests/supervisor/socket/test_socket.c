/* SPDX-License-Identifier: MIT */
/*
 * The control socket: the file (mode, group, stale and live), the JSON-RPC
 * protocol byte for byte, subscriptions and their rate, and abuse (a 10 MB
 * line, a client that never reads, 1,000 rapid connects, a uid outside the
 * group). A server thread serves the protocol tests; the tests that fork
 * serve from the test's own thread, so the child is forked from a process
 * with one thread.
 */
#include <errno.h>
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_emu.h"
#include "aalr_reap.h"
#include "sup_socket.h"

#define WAIT_MS 20000
#define TEST_GID 4242

/* ---- the example handler set: what aalr-supervisor will register ---- */

struct robot {
	double target_c;
	int zone;
	const char *mode;
	bool rowing;
	int estops;
	int64_t clock_ns;	/* the notifications' clock: advanced by emit */
	struct sup_sock *srv;	/* for emit and stats, set after open */
};

static int h_status(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		    json_t **result, struct sup_rpc_error *err)
{
	struct robot *r = ctx;

	(void)params;
	(void)err;
	*result = json_pack("{s:s, s:f, s:i, s:b, s:i, s:I}", "mode", r->mode, "target_c",
			    r->target_c, "zone", r->zone, "rowing", r->rowing, "estops",
			    r->estops, "uid", (json_int_t)peer->uid);
	return 0;
}

/* {"zone": 1..4 (optional, 0: all), "target_c": [0, 80]}: every param read
 * before anything changes. */
static int h_heat(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	static const char *const names[] = {"zone", "target_c", NULL};
	struct robot *r = ctx;
	long long zone = 0;
	double t;
	int rc;

	(void)peer;
	rc = sup_rpc_params_only(params, names, err);
	if (rc >= 0)
		rc = sup_rpc_param_int(params, "zone", false, 1, 4, &zone, err);
	if (rc >= 0)
		rc = sup_rpc_param_double(params, "target_c", true, 0, 80, &t, err);
	if (rc < 0)
		return rc;
	r->zone = (int)zone;
	r->target_c = t;
	*result = json_true();
	return 0;
}

static int h_mode(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	struct robot *r = ctx;
	const char *m;
	int rc = sup_rpc_param_string(params, "mode", true, 16, &m, err);

	(void)peer;
	if (rc < 0)
		return rc;
	if (strcmp(m, "aerial") && strcmp(m, "aquatic"))
		return sup_rpc_fail(err, SUP_RPC_INVALID_PARAMS,
				    "invalid params: mode: '%s' is not aerial or aquatic", m);
	r->mode = strcmp(m, "aerial") == 0 ? "aerial" : "aquatic";
	*result = json_true();
	return 0;
}

static int h_row(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		 json_t **result, struct sup_rpc_error *err)
{
	struct robot *r = ctx;
	double amp, f;
	bool accel = false;
	int rc;

	(void)peer;
	rc = sup_rpc_param_double(params, "amplitude_deg", true, 1, 180, &amp, err);
	if (rc >= 0)
		rc = sup_rpc_param_double(params, "freq_hz", true, 0.05, 2, &f, err);
	if (rc >= 0)
		rc = sup_rpc_param_bool(params, "accel", false, &accel, err);
	if (rc < 0)
		return rc;
	r->rowing = true;
	*result = json_true();
	return 0;
}

static int h_stop(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	(void)peer;
	(void)params;
	(void)err;
	((struct robot *)ctx)->rowing = false;
	*result = json_true();
	return 0;
}

static int h_estop(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		   json_t **result, struct sup_rpc_error *err)
{
	(void)peer;
	(void)params;
	(void)err;
	((struct robot *)ctx)->estops++;
	*result = NULL;
	return 0;
}

static int h_ok(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		json_t **result, struct sup_rpc_error *err)
{
	(void)ctx;
	(void)peer;
	(void)params;
	(void)err;
	*result = json_true();
	return 0;
}

static int h_fail_io(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		     json_t **result, struct sup_rpc_error *err)
{
	(void)ctx;
	(void)peer;
	(void)params;
	(void)err;
	*result = json_true();	/* released by the server on refusal */
	return -EIO;
}

static int h_busy(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	(void)ctx;
	(void)peer;
	(void)params;
	(void)result;
	return sup_rpc_fail(err, 7, "a script is running");
}

/* {"topic", "n", "step_ns", "bytes"}: n notifications of a "bytes"-long
 * payload, the clock advancing step_ns before each. */
static int h_emit(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	struct robot *r = ctx;
	const char *topic;
	long long n, step, bytes = 0, sent = 0;
	char *pad;
	int rc;

	(void)peer;
	rc = sup_rpc_param_string(params, "topic", true, 32, &topic, err);
	if (rc >= 0)
		rc = sup_rpc_param_int(params, "n", true, 1, 100000, &n, err);
	if (rc >= 0)
		rc = sup_rpc_param_int(params, "step_ns", true, 0, 1000000000, &step, err);
	if (rc >= 0)
		rc = sup_rpc_param_int(params, "bytes", false, 0, 65536, &bytes, err);
	if (rc < 0)
		return rc;
	pad = calloc(1, (size_t)bytes + 1);
	if (!pad)
		return -ENOMEM;
	memset(pad, 'x', (size_t)bytes);
	for (long long i = 0; i < n; i++) {
		json_t *p = json_pack("{s:I, s:s}", "i", (json_int_t)i, "pad", pad);

		r->clock_ns += step;
		rc = sup_sock_notify(r->srv, topic, p, r->clock_ns);
		json_decref(p);
		if (rc < 0) {
			free(pad);
			return rc;
		}
		sent += rc;
	}
	free(pad);
	*result = json_pack("{s:I}", "sent", (json_int_t)sent);
	return 0;
}

static int h_stats(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		   json_t **result, struct sup_rpc_error *err)
{
	struct sup_sock_stats st;

	(void)peer;
	(void)params;
	(void)err;
	sup_sock_stats(((struct robot *)ctx)->srv, &st);
	*result = json_pack("{s:i, s:I, s:I, s:I, s:I, s:I, s:I, s:I}", "clients", st.clients,
			    "refused_limit", (json_int_t)st.refused_limit, "refused_cred",
			    (json_int_t)st.refused_cred, "dropped_slow", (json_int_t)st.dropped_slow,
			    "dropped_long", (json_int_t)st.dropped_long, "in_buf_max_bytes",
			    (json_int_t)st.in_buf_max_bytes, "out_queue_max_bytes",
			    (json_int_t)st.out_queue_max_bytes, "accepted", (json_int_t)st.accepted);
	return 0;
}

static const struct sup_rpc_method methods[] = {
	{"status", h_status}, {"mode", h_mode},	  {"row", h_row},	{"stop", h_stop},
	{"heat", h_heat},     {"run", h_ok},	  {"abort", h_ok},	{"reset", h_ok},
	{"estop", h_estop},   {"trials", h_ok},	  {"runs", h_ok},	{"emit", h_emit},
	{"stats", h_stats},   {"fail_io", h_fail_io}, {"busy", h_busy},
};

static const struct sup_sock_topic topics[] = {
	{"telemetry", 50},
	{"events", 0},
};

/* ---- a server in a thread, and its teardown bounded ---- */

struct fixture {
	char dir[64];
	char path[108];
	struct robot robot;
	struct sup_sock_config cfg;
	struct sup_sock *srv;
	pthread_t thread;
	bool running;
	atomic_bool stop;
};

static void *serve(void *arg)
{
	struct fixture *f = arg;

	while (!atomic_load(&f->stop))
		sup_sock_service(f->srv, 20);
	return NULL;
}

static void fixture_config(struct fixture *f)
{
	f->robot = (struct robot){.target_c = 20, .mode = "aerial", .clock_ns = 1000000000};
	f->cfg = (struct sup_sock_config){
		.path = f->path, .gid = (gid_t)-1, .methods = methods,
		.n_methods = sizeof(methods) / sizeof(methods[0]), .topics = topics,
		.n_topics = 2, .ctx = &f->robot};
}

static int make_dir(void **state)
{
	struct fixture *f = calloc(1, sizeof(*f));

	if (!f)
		return -1;
	strcpy(f->dir, "/tmp/aalr-sock-XXXXXX");
	if (!mkdtemp(f->dir))
		return -1;
	snprintf(f->path, sizeof(f->path), "%s/sup.sock", f->dir);
	fixture_config(f);
	*state = f;
	return 0;
}

static int start(struct fixture *f)
{
	char err[256] = "";
	int rc = sup_sock_open(&f->srv, &f->cfg, err, sizeof(err));

	if (rc) {
		print_error("sup_sock_open: %s\n", err);
		return rc;
	}
	f->robot.srv = f->srv;
	if (pthread_create(&f->thread, NULL, serve, f))
		return -1;
	f->running = true;
	return 0;
}

static int setup_running(void **state)
{
	if (make_dir(state))
		return -1;
	return start(*state);
}

static int teardown(void **state)
{
	struct fixture *f = *state;

	if (f->running) {
		atomic_store(&f->stop, true);
		pthread_join(f->thread, NULL);
	}
	sup_sock_close(f->srv);
	unlink(f->path);
	rmdir(f->dir);
	free(f);
	return 0;
}

/* ---- raw lines, for exact bytes ---- */

static int raw_connect(const char *path)
{
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);

	strcpy(a.sun_path, path);
	if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof(a)) < 0) {
		if (fd >= 0)
			close(fd);
		return -1;
	}
	return fd;
}

static void raw_send(int fd, const char *s)
{
	assert_int_equal(send(fd, s, strlen(s), MSG_NOSIGNAL), (ssize_t)strlen(s));
}

static void expect_line(int fd, const char *want)
{
	char line[4096];

	assert_int_equal(aalr_read_line(fd, line, sizeof(line), WAIT_MS), 0);
	assert_string_equal(line, want);
}

/* Send @req, expect the error @code with @message exactly, id @id_json. */
static void expect_error(int fd, const char *req, const char *id_json, int code,
			 const char *message)
{
	char want[1024];

	snprintf(want, sizeof(want),
		 "{\"jsonrpc\":\"2.0\",\"id\":%s,\"error\":{\"code\":%d,\"message\":\"%s\"}}",
		 id_json, code, message);
	raw_send(fd, req);
	expect_line(fd, want);
}

static struct sup_sock_client *client(const char *path)
{
	struct sup_sock_client *c = NULL;
	char err[256];

	assert_int_equal(sup_sock_client_open(&c, path, WAIT_MS, err, sizeof(err)), 0);
	return c;
}

static json_t *call_ok(struct sup_sock_client *c, const char *method, json_t *params)
{
	struct sup_rpc_error e = {0};
	json_t *res = NULL;
	int rc = sup_sock_client_call(c, method, params, WAIT_MS, &res, &e);

	if (rc)
		print_error("%s: %d %d %s\n", method, rc, e.code, e.message);
	assert_int_equal(rc, 0);
	json_decref(params);
	return res;
}

static long long stat_of(struct sup_sock_client *c, const char *key)
{
	json_t *st = call_ok(c, "stats", NULL);
	long long v = json_integer_value(json_object_get(st, key));

	json_decref(st);
	return v;
}

/* The robot's status as the server sees it, compact. */
static void expect_status(struct sup_sock_client *c, const char *want)
{
	json_t *st = call_ok(c, "status", NULL);
	char *s;

	json_object_del(st, "uid");
	s = json_dumps(st, JSON_COMPACT);
	assert_string_equal(s, want);
	free(s);
	json_decref(st);
}

#define STATUS0 \
	"{\"mode\":\"aerial\",\"target_c\":20.0,\"zone\":0,\"rowing\":false,\"estops\":0}"

/* ---- the socket file ---- */

static void the_socket_file_gets_the_configured_mode_and_group(void **state)
{
	struct fixture *f = *state;
	struct stat st;

	if (geteuid() != 0)
		skip();
	f->cfg.gid = TEST_GID;
	assert_int_equal(start(f), 0);
	assert_int_equal(stat(f->path, &st), 0);
	assert_true(S_ISSOCK(st.st_mode));
	assert_int_equal(st.st_mode & 07777, 0660);
	assert_int_equal(st.st_gid, TEST_GID);
}

static void a_group_is_found_by_name_and_an_unknown_name_is_refused(void **state)
{
	struct fixture *f = *state;
	struct sup_sock *s = NULL;
	struct group *g = getgrgid(getegid());
	char err[256] = "";
	struct stat st;

	assert_non_null(g);
	f->cfg.group = g->gr_name;
	f->cfg.mode = 0600;
	assert_int_equal(sup_sock_open(&s, &f->cfg, err, sizeof(err)), 0);
	assert_int_equal(stat(f->path, &st), 0);
	assert_int_equal(st.st_mode & 07777, 0600);
	assert_int_equal(st.st_gid, getegid());
	sup_sock_close(s);
	assert_int_equal(stat(f->path, &st), -1);	/* close removes its own file */

	f->cfg.group = "no-such-group-aalr";
	assert_int_equal(sup_sock_open(&s, &f->cfg, err, sizeof(err)), -ENOENT);
	assert_string_equal(err, "group 'no-such-group-aalr': no such group");
	assert_int_equal(stat(f->path, &st), -1);
}

static void a_stale_socket_file_is_replaced(void **state)
{
	struct fixture *f = *state;
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	int fd = socket(AF_UNIX, SOCK_STREAM, 0);
	struct sup_sock_client *c;

	strcpy(a.sun_path, f->path);
	assert_int_equal(bind(fd, (struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(listen(fd, 4), 0);
	close(fd);	/* a dead server: the file stays, nobody listens */
	assert_int_equal(start(f), 0);
	c = client(f->path);
	expect_status(c, STATUS0);
	sup_sock_client_close(c);
}

static void a_live_server_at_the_path_is_refused_and_keeps_serving(void **state)
{
	struct fixture *f = *state;
	struct sup_sock *s2 = NULL;
	struct sup_sock_client *c;
	char err[256] = "";

	assert_int_equal(sup_sock_open(&s2, &f->cfg, err, sizeof(err)), -EADDRINUSE);
	assert_null(s2);
	assert_non_null(strstr(err, ": a server is listening there"));
	c = client(f->path);
	expect_status(c, STATUS0);
	sup_sock_client_close(c);
}

static void a_path_that_is_not_a_socket_is_refused_and_left_alone(void **state)
{
	struct fixture *f = *state;
	struct sup_sock *s = NULL;
	char err[256] = "";
	struct stat st;
	int fd = open(f->path, O_CREAT | O_WRONLY, 0644);

	assert_true(fd >= 0);
	close(fd);
	assert_int_equal(sup_sock_open(&s, &f->cfg, err, sizeof(err)), -EEXIST);
	assert_int_equal(stat(f->path, &st), 0);
	assert_true(S_ISREG(st.st_mode));
}

static void a_bad_config_is_refused_before_anything_is_created(void **state)
{
	static const struct sup_rpc_method dup[] = {{"status", h_status}, {"status", h_ok}};
	static const struct sup_rpc_method builtin[] = {{"subscribe", h_ok}};
	static const struct sup_sock_topic nan_rate[] = {{"telemetry", __builtin_nan("")}};
	static const struct sup_sock_topic inf_rate[] = {{"telemetry", __builtin_inf()}};
	struct fixture *f = *state;
	struct sup_sock_config c;
	struct sup_sock *s = NULL;
	char err[256];
	struct stat st;
	char longp[200];

	c = f->cfg, c.max_request_bytes = 10;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	c = f->cfg, c.mode = 01777;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	c = f->cfg, c.methods = dup, c.n_methods = 2;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "method 'status' twice");
	c = f->cfg, c.methods = builtin, c.n_methods = 1;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "method 'subscribe' is built in");
	c = f->cfg, c.topics = nan_rate, c.n_topics = 1;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "topic 'telemetry': max_rate_hz nan not in [0, 1e6]");
	c = f->cfg, c.topics = inf_rate, c.n_topics = 1;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	memset(longp, 'a', sizeof(longp) - 1);
	longp[sizeof(longp) - 1] = '\0';
	c = f->cfg, c.path = longp;
	assert_int_equal(sup_sock_open(&s, &c, err, sizeof(err)), -EINVAL);
	assert_null(s);
	assert_int_equal(stat(f->path, &st), -1);
}

/* ---- the protocol ---- */

static void a_request_gets_exactly_one_response_with_its_id(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);

	assert_true(fd >= 0);
	raw_send(fd, "{\"jsonrpc\":\"2.0\",\"id\":\"a\",\"method\":\"heat\","
		     "\"params\":{\"target_c\":45.5}}\n");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":\"a\",\"result\":true}");
	/* Three in one write, answered in order, each by its own id; a null
	 * result and a null id are answers too; a CRLF line is one line. */
	raw_send(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"stop\"}\n"
		     "{\"jsonrpc\":\"2.0\",\"id\":\"two\",\"method\":\"estop\"}\r\n"
		     "\n"
		     "{\"jsonrpc\":\"2.0\",\"id\":null,\"method\":\"run\",\"params\":[]}\n");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":true}");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":\"two\",\"result\":null}");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":null,\"result\":true}");
	close(fd);
}

static void notifications_get_no_response_not_even_an_error(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	struct sup_sock_client *c;

	assert_true(fd >= 0);
	raw_send(fd, "{\"jsonrpc\":\"2.0\",\"method\":\"estop\"}\n"
		     "{\"jsonrpc\":\"2.0\",\"method\":\"fly\"}\n"
		     "{\"jsonrpc\":\"2.0\",\"method\":\"heat\",\"params\":{\"target_c\":\"hot\"}}\n"
		     "{\"jsonrpc\":\"2.0\",\"method\":\"fail_io\"}\n"
		     "{\"jsonrpc\":\"2.0\",\"id\":7,\"method\":\"stop\"}\n");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":7,\"result\":true}");
	close(fd);
	c = client(f->path);
	expect_status(c, "{\"mode\":\"aerial\",\"target_c\":20.0,\"zone\":0,\"rowing\":false,"
			 "\"estops\":1}");
	sup_sock_client_close(c);
}

static void malformed_json_and_non_finite_numbers_are_parse_errors_and_change_nothing(
	void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	struct sup_sock_client *c;
	const int pe = SUP_RPC_PARSE_ERROR;

	assert_true(fd >= 0);
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\n", "null", pe,
		     "parse error: string or '}' expected near end of file (byte 17)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"heat\",\"params\":"
			 "{\"target_c\":NaN}}\n", "null", pe,
		     "parse error: invalid token near 'NaN' (byte 64)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"heat\",\"params\":"
			 "{\"target_c\":Infinity}}\n", "null", pe,
		     "parse error: invalid token near 'Infinity' (byte 69)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"heat\",\"params\":"
			 "{\"target_c\":1e999}}\n", "null", pe,
		     "parse error: real number overflow near '1e999' (byte 66)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"heat\",\"params\":"
			 "{\"target_c\":-1e999}}\n", "null", pe,
		     "parse error: real number overflow near '-1e999' (byte 67)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"id\":2,\"method\":\"stop\"}\n", "null",
		     pe, "parse error: duplicate object key near '\\\"id\\\"' (byte 28)");
	close(fd);
	c = client(f->path);
	expect_status(c, STATUS0);
	sup_sock_client_close(c);
}

static void invalid_requests_get_32600_with_the_reason(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	const int ir = SUP_RPC_INVALID_REQUEST;

	assert_true(fd >= 0);
	expect_error(fd, "[{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"estop\"}]\n", "null", ir,
		     "invalid request: batch requests are not supported");
	expect_error(fd, "[]\n", "null", ir, "invalid request: batch requests are not supported");
	expect_error(fd, "42\n", "null", ir, "invalid request: expected an object");
	expect_error(fd, "{\"id\":3,\"method\":\"estop\"}\n", "3", ir,
		     "invalid request: jsonrpc must be \\\"2.0\\\"");
	expect_error(fd, "{\"jsonrpc\":\"1.0\",\"id\":3,\"method\":\"estop\"}\n", "3", ir,
		     "invalid request: jsonrpc must be \\\"2.0\\\"");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":\"x\",\"method\":5}\n", "\"x\"", ir,
		     "invalid request: method must be a string");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":4,\"method\":\"heat\",\"params\":\"x\"}\n",
		     "4", ir, "invalid request: params must be an object or an array");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1.5,\"method\":\"estop\"}\n", "null", ir,
		     "invalid request: id must be a string, an integer or null");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":{},\"method\":\"estop\"}\n", "null", ir,
		     "invalid request: id must be a string, an integer or null");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"method\":7}\n", "null", ir,
		     "invalid request: method must be a string");
	close(fd);
}

static void unknown_methods_and_handler_failures_get_their_codes(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);

	assert_true(fd >= 0);
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"fly\"}\n", "1",
		     SUP_RPC_METHOD_NOT_FOUND, "method not found: fly");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":2,\"method\":\"fail_io\"}\n", "2",
		     SUP_RPC_INTERNAL_ERROR, "internal error: Input/output error");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"busy\"}\n", "3", 7,
		     "a script is running");
	close(fd);
}

static void wrong_params_are_refused_naming_the_param_and_change_nothing(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	struct sup_sock_client *c;
	const int ip = SUP_RPC_INVALID_PARAMS;

	assert_true(fd >= 0);
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"heat\","
			 "\"params\":{\"target_c\":\"hot\"}}\n", "1", ip,
		     "invalid params: target_c: expected a number");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":2,\"method\":\"heat\","
			 "\"params\":{\"target_c\":500}}\n", "2", ip,
		     "invalid params: target_c: 500 not in [0, 80]");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"heat\","
			 "\"params\":{\"target_c\":-1e-300}}\n", "3", ip,
		     "invalid params: target_c: -1e-300 not in [0, 80]");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":4,\"method\":\"heat\",\"params\":{}}\n",
		     "4", ip, "invalid params: target_c: missing");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":5,\"method\":\"heat\","
			 "\"params\":{\"target_c\":40,\"zone\":1.5}}\n", "5", ip,
		     "invalid params: zone: expected an integer");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":6,\"method\":\"heat\","
			 "\"params\":{\"target_c\":40,\"zone\":5}}\n", "6", ip,
		     "invalid params: zone: 5 not in [1, 4]");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":7,\"method\":\"heat\","
			 "\"params\":{\"target_c\":40,\"power\":1}}\n", "7", ip,
		     "invalid params: power: unknown param");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":8,\"method\":\"heat\",\"params\":[40]}\n",
		     "8", ip, "invalid params: expected an object");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":9,\"method\":\"mode\","
			 "\"params\":{\"mode\":\"subterranean-voyage\"}}\n", "9", ip,
		     "invalid params: mode: longer than 16 bytes or holds a NUL");
	/* jansson refuses \u0000 in a string (no JSON_ALLOW_NUL): a parse error. */
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":9,\"method\":\"mode\","
			 "\"params\":{\"mode\":\"sub\\u0000way\"}}\n", "null",
		     SUP_RPC_PARSE_ERROR, "parse error: \\\\u0000 is not allowed without "
		     "JSON_ALLOW_NUL near '\\\"sub\\\\u0000way\\\"' (byte 71)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":10,\"method\":\"mode\","
			 "\"params\":{\"mode\":\"space\"}}\n", "10", ip,
		     "invalid params: mode: 'space' is not aerial or aquatic");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":11,\"method\":\"row\",\"params\":"
			 "{\"amplitude_deg\":90,\"freq_hz\":0.5,\"accel\":1}}\n", "11", ip,
		     "invalid params: accel: expected true or false");
	close(fd);
	c = client(f->path);
	expect_status(c, STATUS0);
	sup_sock_client_close(c);
}

static void the_param_helpers_refuse_out_of_range_values_nan_included(void **state)
{
	struct sup_rpc_error e = {0};
	json_t *p = json_pack("{s:f, s:I}", "x", 2.5, "big", (json_int_t)1 << 40);
	double d = -1;
	long long i = -1;
	const char *s = NULL;

	(void)state;
	/* json_real() refuses NaN and Inf, so a json_t never holds one; a
	 * NaN bound must still refuse everything (the in-range test). */
	assert_null(json_real(__builtin_nan("")));
	assert_null(json_real(__builtin_inf()));
	assert_int_equal(sup_rpc_param_double(p, "x", true, 0, __builtin_nan(""), &d, &e), -EINVAL);
	assert_int_equal(e.code, SUP_RPC_INVALID_PARAMS);
	assert_string_equal(e.message, "invalid params: x: 2.5 not in [0, nan]");
	assert_int_equal(sup_rpc_param_double(p, "x", true, 0, 3, &d, &e), 1);
	assert_true(d == 2.5);
	assert_int_equal(sup_rpc_param_double(p, "y", false, 0, 3, &d, &e), 0);
	assert_true(d == 2.5);
	assert_int_equal(sup_rpc_param_int(p, "big", true, 0, 1000, &i, &e), -EINVAL);
	assert_string_equal(e.message, "invalid params: big: 1099511627776 not in [0, 1000]");
	assert_int_equal(i, -1);
	assert_int_equal(sup_rpc_param_string(p, "x", true, 8, &s, &e), -EINVAL);
	assert_string_equal(e.message, "invalid params: x: expected a string");
	assert_int_equal(sup_rpc_param_double(NULL, "x", true, 0, 1, &d, &e), -EINVAL);
	assert_string_equal(e.message, "invalid params: x: missing");
	json_decref(p);
}

/* Reads lines until the response to @id, counting notifications of @method. */
static int count_until_response(struct sup_sock_client *c, long long id, const char *method,
				json_t **result)
{
	int n = 0;

	for (;;) {
		json_t *m = NULL;
		const char *meth;

		assert_int_equal(sup_sock_client_read(c, WAIT_MS, &m), 0);
		meth = json_string_value(json_object_get(m, "method"));
		if (meth) {
			assert_string_equal(meth, method);
			n++;
		} else {
			assert_int_equal(json_integer_value(json_object_get(m, "id")), id);
			*result = json_incref(json_object_get(m, "result"));
			json_decref(m);
			return n;
		}
		json_decref(m);
	}
}

static void send_emit(struct sup_sock_client *c, long long id, const char *topic, int n,
		      long long step_ns, int bytes)
{
	char req[256];

	snprintf(req, sizeof(req),
		 "{\"jsonrpc\":\"2.0\",\"id\":%lld,\"method\":\"emit\",\"params\":{\"topic\":\"%s\","
		 "\"n\":%d,\"step_ns\":%lld,\"bytes\":%d}}\n", id, topic, n, step_ns, bytes);
	assert_int_equal(sup_sock_client_send(c, req, strlen(req), WAIT_MS), 0);
}

static void a_subscriber_gets_notifications_at_its_chosen_rate(void **state)
{
	struct fixture *f = *state;
	struct sup_sock_client *c = client(f->path);
	json_t *res;
	char *s;

	res = call_ok(c, "subscribe", json_pack("{s:s, s:f}", "topic", "telemetry", "rate_hz", 10.0));
	s = json_dumps(res, JSON_COMPACT);
	assert_string_equal(s, "{\"topic\":\"telemetry\",\"rate_hz\":10.0}");
	free(s);
	json_decref(res);
	/* 1,000 at 1 ms: one per 100 ms goes out, the first at once. */
	send_emit(c, 100, "telemetry", 1000, 1000000, 0);
	assert_int_equal(count_until_response(c, 100, "telemetry", &res), 10);
	assert_int_equal(json_integer_value(json_object_get(res, "sent")), 10);
	json_decref(res);
	/* Not subscribed to events: nothing; then subscribed, every one. */
	send_emit(c, 101, "events", 5, 0, 0);
	assert_int_equal(count_until_response(c, 101, "events", &res), 0);
	json_decref(res);
	json_decref(call_ok(c, "subscribe", json_pack("{s:s}", "topic", "events")));
	send_emit(c, 102, "events", 5, 0, 0);
	assert_int_equal(count_until_response(c, 102, "events", &res), 5);
	json_decref(res);
	json_decref(call_ok(c, "unsubscribe", json_pack("{s:s}", "topic", "events")));
	send_emit(c, 103, "events", 5, 0, 0);
	assert_int_equal(count_until_response(c, 103, "events", &res), 0);
	json_decref(res);
	sup_sock_client_close(c);
}

static void a_bad_subscription_is_refused(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	const int ip = SUP_RPC_INVALID_PARAMS;

	assert_true(fd >= 0);
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"gossip\"}}\n", "1", ip,
		     "invalid params: topic: no topic 'gossip'");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":2,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"telemetry\",\"rate_hz\":0}}\n", "2", ip,
		     "invalid params: rate_hz: 0 not in [0.001, 50]");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":3,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"telemetry\",\"rate_hz\":51}}\n", "3", ip,
		     "invalid params: rate_hz: 51 not in [0.001, 50]");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":4,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"events\",\"rate_hz\":1}}\n", "4", ip,
		     "invalid params: rate_hz: topic 'events' has no rate");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":5,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"telemetry\",\"rate_hz\":NaN}}\n", "null",
		     SUP_RPC_PARSE_ERROR, "parse error: invalid token near 'NaN' (byte 88)");
	expect_error(fd, "{\"jsonrpc\":\"2.0\",\"id\":6,\"method\":\"subscribe\","
			 "\"params\":{\"topic\":\"telemetry\",\"every\":1}}\n", "6", ip,
		     "invalid params: every: unknown param");
	close(fd);
}


static void a_half_closed_client_still_gets_its_answers_then_eof(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	char line[256];

	assert_true(fd >= 0);
	raw_send(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"stop\"}\n"
		     "{\"jsonrpc\":\"2.0\",\"id\":2,\"method\":\"stop\"}\n");
	assert_int_equal(shutdown(fd, SHUT_WR), 0);
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":true}");
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":2,\"result\":true}");
	assert_int_equal(aalr_read_line(fd, line, sizeof(line), WAIT_MS), -1);	/* EOF */
	close(fd);
}

static void many_clients_at_once_each_get_their_own_answers(void **state)
{
	struct fixture *f = *state;
	int fd[32];
	char req[128], want[128];

	for (int i = 0; i < 32; i++) {
		fd[i] = raw_connect(f->path);
		assert_true(fd[i] >= 0);
	}
	for (int i = 0; i < 32; i++) {
		snprintf(req, sizeof(req), "{\"jsonrpc\":\"2.0\",\"id\":%d,\"method\":\"runs\"}\n", i);
		raw_send(fd[i], req);
	}
	for (int i = 31; i >= 0; i--) {
		snprintf(want, sizeof(want), "{\"jsonrpc\":\"2.0\",\"id\":%d,\"result\":true}", i);
		expect_line(fd[i], want);
		close(fd[i]);
	}
}

static int setup_short_lines(void **state)
{
	struct fixture *f;

	if (make_dir(state))
		return -1;
	f = *state;
	f->cfg.max_request_bytes = 256;
	return start(f);
}

/* A request of @len bytes (the '\n' not counted), padded inside a string. */
static void padded_request(char *buf, size_t len)
{
	const char *head = "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"stop\",\"params\":{\"p\":\"";
	size_t h = strlen(head);

	memcpy(buf, head, h);
	memset(buf + h, 'x', len - h - 3);
	memcpy(buf + len - 3, "\"}}\n", 5);
}

static void a_line_of_exactly_the_cap_is_served_and_one_byte_more_is_not(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	char req[300], line[256];

	assert_true(fd >= 0);
	padded_request(req, 256);
	assert_int_equal(strlen(req), 257);
	raw_send(fd, req);
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":true}");
	padded_request(req, 257);
	raw_send(fd, req);
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":null,\"error\":{\"code\":-32002,\"message\":"
			"\"request too long: more than 256 bytes without a newline\"}}");
	assert_int_equal(aalr_read_line(fd, line, sizeof(line), WAIT_MS), -1);
	close(fd);
}

static void a_call_to_a_server_that_never_answers_times_out(void **state)
{
	struct fixture *f = *state;
	struct sockaddr_un a = {.sun_family = AF_UNIX};
	int lfd = socket(AF_UNIX, SOCK_STREAM, 0);
	struct sup_sock_client *c;
	json_t *res = NULL;

	strcpy(a.sun_path, f->path);
	assert_int_equal(bind(lfd, (struct sockaddr *)&a, sizeof(a)), 0);
	assert_int_equal(listen(lfd, 4), 0);
	c = client(f->path);	/* in the backlog, never accepted */
	assert_int_equal(sup_sock_client_call(c, "status", NULL, 50, &res, NULL), -ETIMEDOUT);
	assert_null(res);
	sup_sock_client_close(c);
	close(lfd);
}


static int setup_unthreaded(void **state)
{
	struct fixture *f;
	char err[256] = "";

	if (make_dir(state))
		return -1;
	f = *state;
	if (sup_sock_open(&f->srv, &f->cfg, err, sizeof(err)))
		return -1;
	f->robot.srv = f->srv;
	return 0;
}

/* The caller's loop sees one fd: readable in its own epoll when a client
 * connects, and one service pass then has work. */
static void the_servers_fd_wakes_the_callers_epoll(void **state)
{
	struct fixture *f = *state;
	struct epoll_event ev = {.events = EPOLLIN}, out;
	int ep = epoll_create1(EPOLL_CLOEXEC);
	int fd;

	assert_true(ep >= 0);
	assert_int_equal(epoll_ctl(ep, EPOLL_CTL_ADD, sup_sock_fd(f->srv), &ev), 0);
	assert_int_equal(epoll_wait(ep, &out, 1, 0), 0);
	assert_int_equal(sup_sock_service(f->srv, 0), 0);
	fd = raw_connect(f->path);
	assert_true(fd >= 0);
	assert_int_equal(epoll_wait(ep, &out, 1, WAIT_MS), 1);
	assert_int_equal(sup_sock_service(f->srv, 0), 1);
	raw_send(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"trials\"}\n");
	assert_int_equal(epoll_wait(ep, &out, 1, WAIT_MS), 1);
	assert_int_equal(sup_sock_service(f->srv, 0), 1);
	expect_line(fd, "{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":true}");
	close(fd);
	close(ep);
}

static void notify_refuses_an_unknown_topic_and_a_scalar_and_reaches_no_one_unsubscribed(
	void **state)
{
	struct fixture *f = *state;
	json_t *obj = json_object(), *num = json_integer(3);

	assert_int_equal(sup_sock_notify(f->srv, "gossip", obj, 0), -ENOENT);
	assert_int_equal(sup_sock_notify(f->srv, NULL, obj, 0), -ENOENT);
	assert_int_equal(sup_sock_notify(f->srv, "events", num, 0), -EINVAL);
	assert_int_equal(sup_sock_notify(f->srv, "events", NULL, 0), -EINVAL);
	assert_int_equal(sup_sock_notify(f->srv, "events", obj, 0), 0);
	json_decref(obj);
	json_decref(num);
}


/* Service passes from this thread until @fd has something to read (bounded). */
static void serve_until_readable(struct sup_sock *srv, int fd)
{
	struct timespec t0;

	clock_gettime(CLOCK_MONOTONIC, &t0);
	for (;;) {
		struct pollfd p = {.fd = fd, .events = POLLIN};

		if (poll(&p, 1, 0) == 1)
			return;
		assert_true(aalr_ms_since(&t0) < WAIT_MS);
		assert_true(sup_sock_service(srv, 100) >= 0);
	}
}

/* Out of descriptors, accept fails and the connection stays in the backlog:
 * the listening fd stays readable and a level-triggered loop would spin on
 * it. The server must take the connection off anyway and refuse it. */
static void out_of_descriptors_a_connect_is_refused_not_left_spinning(void **state)
{
	struct fixture *f = *state;
	struct rlimit old, low;
	int c1 = raw_connect(f->path), c2 = raw_connect(f->path);
	int probe = dup(0), n, rc;
	char line[256];

	assert_true(c1 >= 0 && c2 >= 0 && probe >= 0);
	close(probe);
	assert_int_equal(getrlimit(RLIMIT_NOFILE, &old), 0);
	/* Room for c1's server end, none for c2's. */
	low = old;
	low.rlim_cur = (rlim_t)probe + 1;
	assert_int_equal(setrlimit(RLIMIT_NOFILE, &low), 0);
	n = sup_sock_service(f->srv, WAIT_MS);
	rc = aalr_read_line(c2, line, sizeof(line), 2000);
	assert_int_equal(setrlimit(RLIMIT_NOFILE, &old), 0);
	assert_int_equal(n, 1);
	assert_int_equal(rc, 0);
	assert_string_equal(line, "{\"jsonrpc\":\"2.0\",\"id\":null,\"error\":{\"code\":-32000,"
				  "\"message\":\"too many connections (out of file descriptors)\"}}");
	assert_int_equal(sup_sock_service(f->srv, 0), 0);	/* nothing left to spin on */
	raw_send(c1, "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"abort\"}\n");
	serve_until_readable(f->srv, c1);
	expect_line(c1, "{\"jsonrpc\":\"2.0\",\"id\":1,\"result\":true}");
	close(c1);
	close(c2);
}


/* More than the kernel's socket buffer for a client that is not reading
 * yet: the rest waits in its queue and goes out on EPOLLOUT once it reads,
 * in order, nothing lost. Another client triggers the burst, so its answer
 * proves the whole burst was queued before the first read. */
static void output_beyond_the_socket_buffer_is_queued_and_delivered_in_order(void **state)
{
	struct fixture *f = *state;
	struct sup_sock_client *c = client(f->path), *trigger = client(f->path);
	json_t *res = NULL;
	int n = 0;

	json_decref(call_ok(c, "subscribe", json_pack("{s:s}", "topic", "events")));
	res = call_ok(trigger, "emit", json_pack("{s:s, s:i, s:i, s:i}", "topic", "events", "n",
						 600, "step_ns", 0, "bytes", 1000));
	assert_int_equal(json_integer_value(json_object_get(res, "sent")), 600);
	json_decref(res);
	assert_true(stat_of(trigger, "out_queue_max_bytes") >= 65536);
	for (n = 0; n < 600; n++) {
		json_t *m = NULL;

		assert_int_equal(sup_sock_client_read(c, WAIT_MS, &m), 0);
		assert_int_equal(json_integer_value(json_object_get(json_object_get(m, "params"),
								    "i")), n);
		json_decref(m);
	}
	assert_int_equal(stat_of(trigger, "dropped_slow"), 0);
	expect_status(c, STATUS0);
	sup_sock_client_close(trigger);
	sup_sock_client_close(c);
}

/* ---- abuse ---- */

static void ten_megabytes_without_a_newline_close_the_connection_at_the_cap(void **state)
{
	struct fixture *f = *state;
	int fd = raw_connect(f->path);
	size_t total = 10u << 20, sent = 0;
	char chunk[65536], line[512];
	struct sup_sock_client *c;
	struct timespec t0;

	assert_true(fd >= 0);
	memset(chunk, 'x', sizeof(chunk));
	assert_int_equal(fcntl(fd, F_SETFL, O_NONBLOCK), 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (sent < total && aalr_ms_since(&t0) < WAIT_MS) {
		struct pollfd p = {.fd = fd, .events = POLLOUT};
		ssize_t n;

		poll(&p, 1, 100);
		n = send(fd, chunk, sizeof(chunk), MSG_NOSIGNAL);
		if (n < 0 && (errno == EPIPE || errno == ECONNRESET))
			break;
		if (n > 0)
			sent += (size_t)n;
	}
	assert_true(sent < total);	/* the server stopped reading and closed */
	assert_int_equal(aalr_read_line(fd, line, sizeof(line), WAIT_MS), 0);
	assert_string_equal(line, "{\"jsonrpc\":\"2.0\",\"id\":null,\"error\":{\"code\":-32002,"
				  "\"message\":\"request too long: more than 65536 bytes without a "
				  "newline\"}}");
	assert_int_equal(aalr_read_line(fd, line, sizeof(line), WAIT_MS), -1);	/* closed */
	close(fd);
	c = client(f->path);
	assert_int_equal(stat_of(c, "dropped_long"), 1);
	assert_int_equal(stat_of(c, "in_buf_max_bytes"), 65537);
	sup_sock_client_close(c);
}

static int setup_small_queue(void **state)
{
	struct fixture *f;

	if (make_dir(state))
		return -1;
	f = *state;
	f->cfg.max_queue_bytes = 65536;
	return start(f);
}

static void a_client_that_never_reads_is_dropped_at_its_queue_cap(void **state)
{
	struct fixture *f = *state;
	struct sup_sock_client *silent = client(f->path), *reader = client(f->path);
	json_t *res;
	int round;

	json_decref(call_ok(silent, "subscribe", json_pack("{s:s}", "topic", "events")));
	json_decref(call_ok(reader, "subscribe", json_pack("{s:s}", "topic", "events")));
	/* 64 KiB of notifications a round, all read by the reader before the
	 * next; the silent one fills its socket buffer, then its queue. */
	for (round = 0; round < 200; round++) {
		send_emit(reader, 1000 + round, "events", 64, 0, 1000);
		assert_int_equal(count_until_response(reader, 1000 + round, "events", &res), 64);
		json_decref(res);
		if (stat_of(reader, "dropped_slow") == 1)
			break;
	}
	assert_true(round < 200);
	assert_int_equal(stat_of(reader, "clients"), 1);
	assert_int_equal(stat_of(reader, "out_queue_max_bytes"), 65536);
	expect_status(reader, STATUS0);
	sup_sock_client_close(silent);
	sup_sock_client_close(reader);
}

static int setup_eight_clients(void **state)
{
	struct fixture *f;

	if (make_dir(state))
		return -1;
	f = *state;
	f->cfg.max_clients = 8;
	return start(f);
}

static void a_thousand_rapid_connects_are_refused_at_the_limit_and_service_goes_on(void **state)
{
	struct fixture *f = *state;
	struct sup_sock_client *held[8], *burst[50], *late = NULL;
	struct timespec t0;

	for (int i = 0; i < 8; i++) {
		held[i] = client(f->path);
		expect_status(held[i], STATUS0);	/* admitted */
	}
	for (int b = 0; b < 20; b++) {
		for (int i = 0; i < 50; i++)
			burst[i] = client(f->path);
		for (int i = 0; i < 50; i++) {
			json_t *m = NULL;
			char *s;

			assert_int_equal(sup_sock_client_read(burst[i], WAIT_MS, &m), 0);
			s = json_dumps(m, JSON_COMPACT);
			assert_string_equal(s, "{\"jsonrpc\":\"2.0\",\"id\":null,\"error\":{\"code\":"
					       "-32000,\"message\":\"too many connections (limit 8)\"}}");
			free(s);
			json_decref(m);
			assert_int_equal(sup_sock_client_read(burst[i], WAIT_MS, &m), -ECONNRESET);
			sup_sock_client_close(burst[i]);
		}
	}
	assert_int_equal(stat_of(held[0], "refused_limit"), 1000);
	assert_int_equal(stat_of(held[0], "clients"), 8);
	/* A slot freed is a slot taken again. */
	sup_sock_client_close(held[7]);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (stat_of(held[0], "clients") != 7 && aalr_ms_since(&t0) < WAIT_MS)
		;
	late = client(f->path);
	expect_status(late, STATUS0);
	for (int i = 0; i < 7; i++) {
		expect_status(held[i], STATUS0);
		sup_sock_client_close(held[i]);
	}
	sup_sock_client_close(late);
}

/* ---- peers: forked children as other users, served from this thread ---- */

static int setup_dir_only(void **state)
{
	struct fixture *f;
	char err[256] = "";

	if (make_dir(state))
		return -1;
	f = *state;
	if (geteuid() != 0)
		return 0;
	chmod(f->dir, 0755);
	f->cfg.gid = TEST_GID;
	f->cfg.mode = 0666;	/* the file lets anyone connect: the peer check decides */
	if (sup_sock_open(&f->srv, &f->cfg, err, sizeof(err)))
		return -1;
	f->robot.srv = f->srv;
	return 0;
}

/* In the child: become nobody with @gid and @groups, call status, print the
 * outcome on @out: "ok UID" or "error CODE MESSAGE" or "errno N". */
static void child_call(const char *path, gid_t gid, const gid_t *groups, size_t n, int out)
{
	struct sup_sock_client *c = NULL;
	struct sup_rpc_error e = {0};
	json_t *res = NULL;
	char err[256];
	int rc;

	if (setgroups(n, groups) || setgid(gid) || setuid(65534))
		_exit(3);
	rc = sup_sock_client_open(&c, path, WAIT_MS, err, sizeof(err));
	if (!rc)
		rc = sup_sock_client_call(c, "status", NULL, WAIT_MS, &res, &e);
	if (rc == 0)
		dprintf(out, "ok %lld\n", (long long)json_integer_value(json_object_get(res, "uid")));
	else if (rc == -EREMOTEIO)
		dprintf(out, "error %d %s\n", e.code, e.message);
	else
		dprintf(out, "errno %d\n", -rc);
	_exit(0);
}

/* Fork a child as nobody, serve until it is done, and return its line. */
static void run_peer(struct fixture *f, gid_t gid, const gid_t *groups, size_t n, char *line,
		     size_t len)
{
	int p[2];
	pid_t pid;
	struct timespec t0;
	int status = -1;

	assert_int_equal(pipe(p), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		close(p[0]);
		child_call(f->path, gid, groups, n, p[1]);
	}
	close(p[1]);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (aalr_ms_since(&t0) < WAIT_MS) {
		sup_sock_service(f->srv, 10);
		status = aalr_reap_within(pid, 0);
		if (status != -1)
			break;
	}
	if (status == -1)
		status = aalr_reap_bounded(pid, 0);
	assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
	assert_int_equal(aalr_read_line(p[0], line, len, WAIT_MS), 0);
	close(p[0]);
}

static void a_uid_outside_the_group_is_refused_with_one_error_line(void **state)
{
	struct fixture *f = *state;
	struct sup_sock_stats st;
	char line[512];

	if (geteuid() != 0)
		skip();
	run_peer(f, 65534, NULL, 0, line, sizeof(line));
	assert_string_equal(line, "error -32001 permission denied: uid 65534 is not root, the "
				  "server's uid or in group 4242");
	sup_sock_stats(f->srv, &st);
	assert_int_equal(st.refused_cred, 1);
	assert_int_equal(st.accepted, 0);
}

static void a_uid_in_the_group_is_admitted_by_primary_or_supplementary_gid(void **state)
{
	struct fixture *f = *state;
	const gid_t groups[] = {100, TEST_GID};
	struct sup_sock_stats st;
	char line[512];

	if (geteuid() != 0)
		skip();
	run_peer(f, TEST_GID, NULL, 0, line, sizeof(line));
	assert_string_equal(line, "ok 65534");
	AALR_EMU_SKIP("qemu-user 7.2 does not pass getsockopt(SO_PEERGROUPS) through, so a "
		      "peer's supplementary groups cannot be seen");
	run_peer(f, 65534, groups, 2, line, sizeof(line));
	assert_string_equal(line, "ok 65534");
	sup_sock_stats(f->srv, &st);
	assert_int_equal(st.refused_cred, 0);
	assert_int_equal(st.accepted, 2);
}

static void mode_0660_keeps_others_out_at_the_file(void **state)
{
	struct fixture *f = *state;
	char line[512], err[256];

	if (geteuid() != 0)
		skip();
	sup_sock_close(f->srv);
	f->cfg.mode = 0660;
	assert_int_equal(sup_sock_open(&f->srv, &f->cfg, err, sizeof(err)), 0);
	f->robot.srv = f->srv;
	run_peer(f, 65534, NULL, 0, line, sizeof(line));
	assert_string_equal(line, "errno 13");	/* EACCES at connect() */
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(the_socket_file_gets_the_configured_mode_and_group,
						make_dir, teardown),
		cmocka_unit_test_setup_teardown(
			a_group_is_found_by_name_and_an_unknown_name_is_refused, make_dir, teardown),
		cmocka_unit_test_setup_teardown(a_stale_socket_file_is_replaced, make_dir,
						teardown),
		cmocka_unit_test_setup_teardown(
			a_live_server_at_the_path_is_refused_and_keeps_serving, setup_running,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_path_that_is_not_a_socket_is_refused_and_left_alone, make_dir, teardown),
		cmocka_unit_test_setup_teardown(a_bad_config_is_refused_before_anything_is_created,
						make_dir, teardown),
		cmocka_unit_test_setup_teardown(a_request_gets_exactly_one_response_with_its_id,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(notifications_get_no_response_not_even_an_error,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(
			malformed_json_and_non_finite_numbers_are_parse_errors_and_change_nothing,
			setup_running, teardown),
		cmocka_unit_test_setup_teardown(invalid_requests_get_32600_with_the_reason,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(
			unknown_methods_and_handler_failures_get_their_codes, setup_running,
			teardown),
		cmocka_unit_test_setup_teardown(
			wrong_params_are_refused_naming_the_param_and_change_nothing, setup_running,
			teardown),
		cmocka_unit_test(the_param_helpers_refuse_out_of_range_values_nan_included),
		cmocka_unit_test_setup_teardown(a_half_closed_client_still_gets_its_answers_then_eof,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(many_clients_at_once_each_get_their_own_answers,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(
			a_line_of_exactly_the_cap_is_served_and_one_byte_more_is_not,
			setup_short_lines, teardown),
		cmocka_unit_test_setup_teardown(a_call_to_a_server_that_never_answers_times_out,
						make_dir, teardown),
		cmocka_unit_test_setup_teardown(the_servers_fd_wakes_the_callers_epoll,
						setup_unthreaded, teardown),
		cmocka_unit_test_setup_teardown(
			notify_refuses_an_unknown_topic_and_a_scalar_and_reaches_no_one_unsubscribed,
			setup_unthreaded, teardown),
		cmocka_unit_test_setup_teardown(
			out_of_descriptors_a_connect_is_refused_not_left_spinning, setup_unthreaded,
			teardown),
		cmocka_unit_test_setup_teardown(a_subscriber_gets_notifications_at_its_chosen_rate,
						setup_running, teardown),
		cmocka_unit_test_setup_teardown(a_bad_subscription_is_refused, setup_running,
						teardown),
		cmocka_unit_test_setup_teardown(
			output_beyond_the_socket_buffer_is_queued_and_delivered_in_order,
			setup_running, teardown),
		cmocka_unit_test_setup_teardown(
			ten_megabytes_without_a_newline_close_the_connection_at_the_cap,
			setup_running, teardown),
		cmocka_unit_test_setup_teardown(a_client_that_never_reads_is_dropped_at_its_queue_cap,
						setup_small_queue, teardown),
		cmocka_unit_test_setup_teardown(
			a_thousand_rapid_connects_are_refused_at_the_limit_and_service_goes_on,
			setup_eight_clients, teardown),
		cmocka_unit_test_setup_teardown(
			a_uid_outside_the_group_is_refused_with_one_error_line, setup_dir_only,
			teardown),
		cmocka_unit_test_setup_teardown(
			a_uid_in_the_group_is_admitted_by_primary_or_supplementary_gid,
			setup_dir_only, teardown),
		cmocka_unit_test_setup_teardown(mode_0660_keeps_others_out_at_the_file,
						setup_dir_only, teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * `aalr trials` against a stand-in supervisor: this process serves the
 * control socket (supervisor/socket, a `runs` method answering what the
 * case says) while `aalr` runs as a child in a folder of its own that has
 * a runs/ of the same names. No stack: what is proved is how aalr finds a
 * run folder from what `runs` answers.
 */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/stat.h>

#include <cmocka.h>
#include <jansson.h>

#include "aalr_emu.h"
#include "aalr_reap.h"
#include "sup_socket.h"

#define RUN_MS 30000

struct fx {
	char dir[64];       /* aalr's working directory, and the socket's */
	char sock[96];
	char runs_dir[128]; /* what `runs` answers */
	struct sup_sock *s;
	pid_t pid;
	char out[8192], err[2048];
};

static struct fx F;

static void write_text(const char *path, const char *text)
{
	FILE *f = fopen(path, "w");

	assert_non_null(f);
	assert_true(fputs(text, f) >= 0);
	assert_int_equal(fclose(f), 0);
}

static void read_text(const char *path, char *buf, size_t cap)
{
	FILE *f = fopen(path, "r");
	size_t n = 0;

	if (f) {
		n = fread(buf, 1, cap - 1, f);
		fclose(f);
	}
	buf[n] = '\0';
}

static int m_runs(void *ctx, const struct sup_sock_peer *peer, const json_t *params,
		  json_t **result, struct sup_rpc_error *err)
{
	(void)ctx;
	(void)peer;
	(void)params;
	(void)err;
	*result = json_pack("{s:s, s:[s, s], s:n}", "runs_dir", F.runs_dir, "runs", "w", "x",
			    "current");
	return *result ? 0 : -ENOMEM;
}

static const struct sup_rpc_method methods[] = {{"runs", m_runs}};

static int setup(void **state)
{
	const struct sup_sock_config c = {
		.path = F.sock, .gid = (gid_t)-1, .methods = methods, .n_methods = 1,
	};
	char path[160], err[256];

	(void)state;
	memset(&F, 0, sizeof(F));
	snprintf(F.dir, sizeof(F.dir), "/tmp/aalr-ctlt-XXXXXX");
	if (!mkdtemp(F.dir))
		return -1;
	snprintf(F.sock, sizeof(F.sock), "%s/sup.sock", F.dir);
	/* aalr's own runs/: what a relative runs_dir would read */
	snprintf(path, sizeof(path), "%s/runs", F.dir);
	if (mkdir(path, 0700) != 0)
		return -1;
	snprintf(path, sizeof(path), "%s/runs/x", F.dir);
	if (mkdir(path, 0700) != 0)
		return -1;
	snprintf(path, sizeof(path), "%s/runs/x/trials.csv", F.dir);
	write_text(path, "index,label\n0,\"here\"\n");
	return sup_sock_open(&F.s, &c, err, sizeof(err)) == 0 ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[96];

	(void)state;
	if (F.pid > 0) {
		kill(F.pid, SIGKILL);
		(void)aalr_reap_within(F.pid, 5000);
	}
	F.pid = 0;
	sup_sock_close(F.s);
	F.s = NULL;
	if (strncmp(F.dir, "/tmp/aalr-ctlt-", 15) == 0) {
		snprintf(cmd, sizeof(cmd), "rm -rf '%s'", F.dir);
		(void)!system(cmd);
	}
	return 0;
}

/* `aalr trials [RUN] --socket SOCK [--json]` in F.dir, the socket served
 * meanwhile: its exit code, its output in F.out and F.err. */
static int trials(const char *run, bool json)
{
	const char *argv[8] = {AALR_BIN, "trials"};
	char out[96], err[96];
	struct timespec t0;
	int n = 2, st = -1;

	if (run)
		argv[n++] = run;
	argv[n++] = "--socket";
	argv[n++] = F.sock;
	if (json)
		argv[n++] = "--json";
	argv[n] = NULL;
	snprintf(out, sizeof(out), "%s/aalr.out", F.dir);
	snprintf(err, sizeof(err), "%s/aalr.err", F.dir);
	F.pid = fork();
	if (F.pid == 0) {
		int o = open(out, O_WRONLY | O_CREAT | O_TRUNC, 0600);
		int e = open(err, O_WRONLY | O_CREAT | O_TRUNC, 0600);

		prctl(PR_SET_PDEATHSIG, SIGKILL);
		if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0 || chdir(F.dir) != 0)
			_exit(126);
		unsetenv("AALR_CONFIG");
		aalr_emu_execv(AALR_BIN, (char *const *)argv);
		_exit(127);
	}
	assert_true(F.pid > 0);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (aalr_ms_since(&t0) < RUN_MS) {
		(void)sup_sock_service(F.s, 20);
		st = aalr_reap_within(F.pid, 0);
		if (st != -1)
			break;
	}
	if (st == -1)
		fail_msg("aalr trials did not exit within %d ms", RUN_MS);
	F.pid = 0;
	read_text(out, F.out, sizeof(F.out));
	read_text(err, F.err, sizeof(F.err));
	assert_true(WIFEXITED(st));
	return WEXITSTATUS(st);
}

/* A supervisor of before runs_dir was absolute names it relative to its own
 * working directory: read here it would be another folder's trials. */
static void a_relative_runs_dir_is_refused_not_read_in_our_directory(void **state)
{
	static const char want[] =
		"aalr: trials: the supervisor's runs_dir 'runs' is not absolute (an older "
		"aalr-supervisor?): give the run folder's path\n";

	(void)state;
	snprintf(F.runs_dir, sizeof(F.runs_dir), "runs");
	assert_int_equal(trials("x", false), 1);
	assert_string_equal(F.err, want);
	assert_string_equal(F.out, "");
	assert_int_equal(trials(NULL, true), 1);
	assert_string_equal(F.err, want);
	assert_string_equal(F.out, "");
	snprintf(F.runs_dir, sizeof(F.runs_dir), "%s", "");
	assert_int_equal(trials("x", false), 1);
	assert_string_equal(F.err, "aalr: trials: the supervisor's runs_dir '' is not absolute "
				   "(an older aalr-supervisor?): give the run folder's path\n");
}

/* An absolute runs_dir: a name in it, and without a latest link its last
 * folder. */
static void an_absolute_runs_dir_is_read_by_name_and_for_the_latest(void **state)
{
	char want[256];
	json_t *j;

	(void)state;
	snprintf(F.runs_dir, sizeof(F.runs_dir), "%s/runs", F.dir);
	assert_int_equal(trials("x", true), 0);
	j = json_loads(F.out, 0, NULL);
	assert_non_null(j);
	snprintf(want, sizeof(want), "%s/runs/x", F.dir);
	assert_string_equal(json_string_value(json_object_get(j, "run")), want);
	assert_int_equal(json_array_size(json_object_get(j, "trials")), 1);
	json_decref(j);
	assert_int_equal(trials(NULL, false), 0);
	snprintf(want, sizeof(want), "%s/runs/x: 1 trial(s)\n", F.dir);
	assert_int_equal(strncmp(F.out, want, strlen(want)), 0);
	assert_string_equal(F.err, "");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(
			a_relative_runs_dir_is_refused_not_read_in_our_directory, setup, teardown),
		cmocka_unit_test_setup_teardown(
			an_absolute_runs_dir_is_read_by_name_and_for_the_latest, setup, teardown),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

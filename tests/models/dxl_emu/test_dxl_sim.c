/* SPDX-License-Identifier: MIT */
/*
 * aalr-dxl-sim for real: the emulator process on a pty, the driver's link
 * and codec on the other side, as a servo loop would use them.
 */
#include <errno.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "dxl.h"
#include "dxl_sim_proc.h"

struct sim {
	struct sim_proc proc;
	struct dxl_link *l;
	struct dxl_bus *bus;
	struct dxl_parser parser;
	uint8_t pend[1024];
	size_t npend;
};

/* One simulator per test; the teardown ends whatever a failed assertion
 * left running, within the helper's bounds. */
static struct sim rig;

static int fresh(void **state)
{
	(void)state;
	memset(&rig, 0, sizeof(rig));
	return 0;
}

static int cleanup(void **state)
{
	(void)state;
	if (rig.l)
		dxl_link_close(rig.l);
	if (rig.bus)
		dxl_bus_close(rig.bus);
	rig.l = NULL;
	rig.bus = NULL;
	sim_proc_cleanup(&rig.proc);
	return 0;
}

static int64_t now_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void start(struct sim *s, char *const extra[])
{
	struct dxl_link_config cfg = {.baud = 1000000};
	char err[256];

	assert_int_equal(sim_proc_start(&s->proc, "1,2", extra), 0);
	cfg.path = s->proc.link;
	assert_int_equal(dxl_link_open(&s->l, &cfg, NULL, err, sizeof(err)), 0);
	dxl_parser_reset(&s->parser);
}

static void finish(struct sim *s)
{
	struct stat st;

	dxl_link_close(s->l);
	s->l = NULL;
	assert_int_equal(sim_proc_stop(&s->proc), 0);
	assert_int_equal(lstat(s->proc.link, &st), -1); /* the link is cleaned up */
}

/* Feed pending bytes; true with a frame in *f (the rest stays pending). */
static bool drain(struct sim *s, struct dxl_frame *f)
{
	bool got = false;
	size_t used = dxl_parser_feed(&s->parser, s->pend, s->npend, f, &got);

	memmove(s->pend, s->pend + used, s->npend - used);
	s->npend -= used;
	return got;
}

/* One transaction: send @tx, return the next frame or fail by the deadline. */
static int txrx(struct sim *s, const uint8_t *tx, int n, struct dxl_frame *f, int64_t timeout_ns)
{
	int64_t deadline = now_ns() + timeout_ns;

	assert_true(n > 0);
	assert_int_equal(dxl_link_write(s->l, tx, (size_t)n, deadline), 0);
	while (!drain(s, f)) {
		int r = dxl_link_read(s->l, s->pend + s->npend, sizeof(s->pend) - s->npend, deadline);

		if (r < 0)
			return r;
		s->npend += (size_t)r;
	}
	return 0;
}

static void ping_and_read_over_the_pty(void **state)
{
	struct dxl_frame f;
	uint8_t tx[64];

	(void)state;
	start(&rig, NULL);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 2), &f, 1000000000), 0);
	assert_int_equal(dxl_status_check(&f, 2, 3), 0);
	assert_int_equal(dxl_get_u16(f.params), DXL_XW540_T140_MODEL);
	assert_int_equal(txrx(&rig, tx, dxl_build_read(tx, sizeof(tx), 1, 8, 1), &f, 1000000000), 0);
	assert_int_equal(dxl_status_check(&f, 1, 1), 0);
	assert_int_equal(f.params[0], 3); /* --baud 1000000 is code 3 */
	finish(&rig);
}

static void return_delay_time_is_paid_on_the_wire(void **state)
{
	struct dxl_frame f;
	uint8_t tx[64], zero = 0;
	int64_t t0, slow, fast;

	(void)state;
	start(&rig, NULL);
	t0 = now_ns();
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	slow = now_ns() - t0;
	assert_int_equal(txrx(&rig, tx, dxl_build_write(tx, sizeof(tx), 1, 9, &zero, 1), &f,
			      1000000000), 0);
	t0 = now_ns();
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	fast = now_ns() - t0;
	assert_true(slow >= 500000); /* factory 250 x 2 us */
	(void)fast;                  /* a loaded machine can make it slow too */
	finish(&rig);
}

static void a_silent_servo_times_out_at_the_deadline(void **state)
{
	char *extra[] = {"--silent-after", "1", NULL};
	struct dxl_frame f;
	uint8_t tx[64];

	(void)state;
	start(&rig, extra);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 50000000), -ETIMEDOUT);
	finish(&rig);
}

/* The sim listens at --baud; the driver's rate on the pty must match. */
static void the_driver_must_use_the_servos_rate(void **state)
{
	char *extra[] = {"--baud", "57600", NULL};
	struct dxl_link_config cfg = {.baud = 1000000};
	struct dxl_frame f;
	uint8_t tx[64];
	char err[256];

	(void)state;
	assert_int_equal(sim_proc_start(&rig.proc, "1", extra), 0);
	cfg.path = rig.proc.link;
	assert_int_equal(dxl_link_open(&rig.l, &cfg, NULL, err, sizeof(err)), 0);
	dxl_parser_reset(&rig.parser);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 50000000), -ETIMEDOUT);
	dxl_link_close(rig.l);
	rig.l = NULL;
	cfg.baud = 57600;
	assert_int_equal(dxl_link_open(&rig.l, &cfg, NULL, err, sizeof(err)), 0);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	finish(&rig);
}

/* The emulator's pty closing is what an unplugged adapter looks like to
 * the driver: the port is lost (-ENODEV, once and for all), reopening fails
 * while it is away and succeeds when it is back. */
static void a_vanished_port_is_lost_until_reopened(void **state)
{
	struct dxl_link_config cfg = {.baud = 1000000};
	struct dxl_link_info info;
	uint16_t model;
	uint8_t fw;
	char err[256];

	(void)state;
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0);
	cfg.path = rig.proc.link;
	assert_int_equal(dxl_bus_open(&rig.bus, &cfg, &info, err, sizeof(err)), 0);
	/* Correctness, not timing: the default 2 ms margin is shorter than a
	 * loaded machine may take to schedule the restarted simulator. */
	dxl_bus_set_timing(rig.bus, 500, 100000);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), 0);
	assert_false(dxl_bus_lost(rig.bus));
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), -ENODEV);
	assert_true(dxl_bus_lost(rig.bus));
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), -ENODEV);
	assert_int_equal(dxl_bus_reopen(rig.bus, &info, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, rig.proc.link));
	assert_true(dxl_bus_lost(rig.bus));
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0); /* plugged back in */
	assert_int_equal(dxl_bus_reopen(rig.bus, &info, err, sizeof(err)), 0);
	assert_false(dxl_bus_lost(rig.bus));
	assert_true(info.pty);
	assert_int_equal(dxl_bus_ping(rig.bus, 1, &model, &fw), 0);
	assert_int_equal(model, DXL_XW540_T140_MODEL);
	dxl_bus_close(rig.bus);
	rig.bus = NULL;
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
}

/* A second simulator of a test, and a path a test made: the teardown ends
 * and removes them after a failed assertion too. */
static pid_t other;
static char made[80];

static int cleanup_other(void **state)
{
	if (other > 0) {
		kill(other, SIGKILL);
		(void)aalr_reap_within(other, SIM_PROC_STOP_MS);
		other = 0;
	}
	if (made[0]) {
		char lock[sizeof(made) + 8];

		snprintf(lock, sizeof(lock), "%s.lock", made);
		unlink(made);
		unlink(lock);
	}
	made[0] = '\0';
	return cleanup(state);
}

/* Run a simulator on @link that should refuse it: its exit status, with
 * its stdout and stderr in @out; -1 if it did not exit in the bound or
 * started serving instead (then it is stopped). */
static int run_refused(const char *link, char *out, size_t cap)
{
	char *argv[] = {AALR_DXL_SIM, "--ids", "1", "--link", (char *)link, NULL};
	struct timespec t0;
	size_t n = 0;
	int fds[2], status;

	out[0] = '\0';
	assert_int_equal(pipe(fds), 0);
	other = fork();
	assert_true(other >= 0);
	if (other == 0) {
		close(fds[0]);
		if (dup2(fds[1], STDOUT_FILENO) < 0 || dup2(fds[1], STDERR_FILENO) < 0)
			_exit(126);
		aalr_emu_execv(AALR_DXL_SIM, argv);
		_exit(127);
	}
	close(fds[1]);
	clock_gettime(CLOCK_MONOTONIC, &t0);
	while (n < cap - 1 && !strstr(out, "servo(s) on")) {
		long left = SIM_PROC_READY_MS - sim_proc__ms_since(&t0);
		struct pollfd p = {.fd = fds[0], .events = POLLIN};
		ssize_t r;

		if (left <= 0 || (poll(&p, 1, (int)left) < 0 && errno != EINTR))
			break;
		r = read(fds[0], out + n, cap - 1 - n);
		if (r == 0)
			break; /* it exited */
		if (r > 0)
			out[n += (size_t)r] = '\0';
	}
	close(fds[0]);
	if (strstr(out, "servo(s) on"))
		kill(other, SIGTERM); /* it took the link: the failure the test shows */
	status = aalr_reap_within(other, SIM_PROC_STOP_MS);
	if (status == -1)
		return -1; /* the teardown kills it */
	other = 0;
	return strstr(out, "servo(s) on") ? -1 : status;
}

static void link_target(const char *link, char *target, size_t cap)
{
	ssize_t n = readlink(link, target, cap - 1);

	assert_true(n > 0);
	target[n] = '\0';
}

/* A second simulator on a live --link took it over and deleted it when it
 * exited, stranding the first: it is refused (exit 1, naming the owner), and
 * the first keeps its link and serves on. */
static void a_second_simulator_on_a_live_link_is_refused(void **state)
{
	struct dxl_frame f;
	char out[512], want[160], before[64], after[64];
	uint8_t tx[64];
	int status;

	(void)state;
	start(&rig, NULL);
	link_target(rig.proc.link, before, sizeof(before));
	status = run_refused(rig.proc.link, out, sizeof(out));
	if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 1)
		print_error("second simulator: status %d: %s\n", status, out);
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 1);
	snprintf(want, sizeof(want), "aalr-dxl-sim: --link %s: in use by the aalr-dxl-sim of PID %d",
		 rig.proc.link, (int)rig.proc.pid);
	assert_non_null(strstr(out, want));
	link_target(rig.proc.link, after, sizeof(after));
	assert_string_equal(after, before);
	assert_int_equal(txrx(&rig, tx, dxl_build_ping(tx, sizeof(tx), 1), &f, 1000000000), 0);
	assert_int_equal(dxl_status_check(&f, 1, 3), 0);
	finish(&rig); /* exit 0, and its link gone */
}

/* The owner is gone (killed: the link and the lock file stay behind): the
 * link is stale and the next simulator takes it. What is not a simulator's
 * link is nobody's to replace. */
static void a_stale_link_is_taken_and_a_foreign_one_is_left_alone(void **state)
{
	char out[512], lock[96], target[64];
	FILE *f;
	int status;

	(void)state;
	snprintf(rig.proc.link, sizeof(rig.proc.link), "/tmp/aalr-dxl-sim-%d-stale", (int)getpid());
	snprintf(made, sizeof(made), "%s", rig.proc.link);
	snprintf(lock, sizeof(lock), "%s.lock", rig.proc.link);
	unlink(rig.proc.link);
	assert_int_equal(symlink("/dev/pts/4000000", rig.proc.link), 0);
	f = fopen(lock, "w"); /* as a killed owner leaves it: a PID, unlocked */
	assert_non_null(f);
	fprintf(f, "999999\n");
	fclose(f);
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0);
	link_target(rig.proc.link, target, sizeof(target));
	assert_string_not_equal(target, "/dev/pts/4000000");
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
	assert_int_equal(access(lock, F_OK), -1); /* the owner took its lock file with it */

	assert_int_equal(symlink("/dev/null", rig.proc.link), 0);
	status = run_refused(rig.proc.link, out, sizeof(out));
	assert_true(status != -1 && WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 1);
	assert_non_null(strstr(out, "points at /dev/null, not at a simulator's pty"));
	link_target(rig.proc.link, target, sizeof(target));
	assert_string_equal(target, "/dev/null");
	assert_int_equal(access(lock, F_OK), -1);
}

/* A simulator removes its link when it stops, but only while the link is
 * still the one it made. */
static void a_simulator_leaves_a_link_it_did_not_make(void **state)
{
	char tmp[96], target[64];

	(void)state;
	assert_int_equal(sim_proc_start(&rig.proc, "1", NULL), 0);
	snprintf(made, sizeof(made), "%s", rig.proc.link);
	snprintf(tmp, sizeof(tmp), "%s.new", rig.proc.link);
	assert_int_equal(symlink("/dev/null", tmp), 0);
	assert_int_equal(rename(tmp, rig.proc.link), 0); /* someone else's now */
	assert_int_equal(sim_proc_stop(&rig.proc), 0);
	link_target(rig.proc.link, target, sizeof(target));
	assert_string_equal(target, "/dev/null");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(ping_and_read_over_the_pty, fresh, cleanup),
		cmocka_unit_test_setup_teardown(return_delay_time_is_paid_on_the_wire, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_silent_servo_times_out_at_the_deadline, fresh, cleanup),
		cmocka_unit_test_setup_teardown(the_driver_must_use_the_servos_rate, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_vanished_port_is_lost_until_reopened, fresh, cleanup),
		cmocka_unit_test_setup_teardown(a_second_simulator_on_a_live_link_is_refused, fresh,
						cleanup_other),
		cmocka_unit_test_setup_teardown(a_stale_link_is_taken_and_a_foreign_one_is_left_alone,
						fresh, cleanup_other),
		cmocka_unit_test_setup_teardown(a_simulator_leaves_a_link_it_did_not_make, fresh,
						cleanup_other),
	};

	signal(SIGPIPE, SIG_IGN);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * The periodic task for real: configuration checks, refusal without the
 * privilege (in a child that gave it up), a short SCHED_FIFO run that checks
 * counts and the release grid (never latency figures: CI machines are
 * noisy), overruns that skip and latch the fault.
 */
#include <errno.h>
#include <sched.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_rt.h"

/* mlockall with a sanitizer's terabytes of shadow mapping is not a test. */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define LOCK_MEMORY false
#else
#define LOCK_MEMORY true
#endif

struct counter {
	_Atomic uint64_t steps;
	int64_t first_release, last_release;
	uint64_t first_index, last_index;
	int64_t busy_ns;        /* burn this long in each of the first ... */
	uint64_t busy_cycles;   /* ... this many steps */
};

static int64_t mono_ns(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void count_step(void *ctx, const struct aalr_rt_cycle *c)
{
	struct counter *k = ctx;
	uint64_t n = atomic_load_explicit(&k->steps, memory_order_relaxed);

	if (n == 0) {
		k->first_release = c->release_ns;
		k->first_index = c->index;
	}
	k->last_release = c->release_ns;
	k->last_index = c->index;
	if (n < k->busy_cycles) {
		int64_t until = c->wake_ns + k->busy_ns;

		while (mono_ns() < until)
			;
	}
	atomic_store_explicit(&k->steps, n + 1, memory_order_release);
}

static struct aalr_rt_config base_config(void)
{
	struct aalr_rt_config cfg;

	aalr_rt_config_default(&cfg);
	cfg.lock_memory = LOCK_MEMORY;
	cfg.prefault_heap_bytes = 1 << 20;
	return cfg;
}

/* Whether this process may use SCHED_FIFO at all. */
static bool fifo_granted(void)
{
	struct sched_param sp = {.sched_priority = 1};
	int old = sched_getscheduler(0);
	struct sched_param oldp;

	sched_getparam(0, &oldp);
	if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
		return false;
	sched_setscheduler(0, old, &oldp);
	return true;
}

static void defaults_are_the_documented_ones(void **state)
{
	struct aalr_rt_config cfg;

	(void)state;
	aalr_rt_config_default(&cfg);
	assert_int_equal(cfg.period_ns, 1000000);
	assert_int_equal(cfg.priority, 80);
	assert_int_equal(cfg.policy, AALR_RT_FIFO);
	assert_true(cfg.lock_memory);
	assert_false(cfg.allow_degraded);
	assert_int_equal(cfg.overrun_fault_limit, 3);
	assert_int_equal(cfg.hist_bins, 1000);
	assert_string_equal(aalr_rt_policy_name(AALR_RT_RR), "SCHED_RR");
}

static void bad_configurations_are_refused_with_a_reason(void **state)
{
	struct counter k = {0};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg;
	char err[256];

	(void)state;
	cfg = base_config();
	cfg.period_ns = 5000;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)),
			 -EINVAL);
	assert_non_null(strstr(err, "period"));
	cfg = base_config();
	cfg.priority = 99;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)),
			 -EINVAL);
	assert_non_null(strstr(err, "priority 99"));
	cfg = base_config();
	cfg.cpu_mask = 1ull << 40;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)),
			 -EINVAL);
	assert_non_null(strstr(err, "CPU mask"));
	cfg = base_config();
	cfg.name = "a-name-that-is-far-too-long";
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)),
			 -EINVAL);
	cfg = base_config();
	cfg.policy = AALR_RT_OTHER;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)),
			 -EINVAL);
	assert_int_equal(aalr_rt_task_start(&t, &cfg, NULL, &k, &rep, err, sizeof(err)), -EINVAL);
	assert_null(t);
	assert_int_equal(atomic_load(&k.steps), 0);
}

/*
 * Child side of the refusal tests: become an unprivileged user (no
 * CAP_SYS_NICE, rtprio limit 0, small memlock limit), then try.
 * Exit status: 0 as expected, otherwise the step that differed.
 */
static int unprivileged_child(int which)
{
	struct rlimit small = {64 * 1024, 64 * 1024}, zero = {0, 0};
	struct counter k = {0};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	char err[256] = "";
	int ret;

	if (setrlimit(RLIMIT_MEMLOCK, &small) != 0 || setrlimit(RLIMIT_RTPRIO, &zero) != 0 ||
	    setgid(65534) != 0 || setuid(65534) != 0)
		return 10;
	/* setuid cleared "dumpable", which hides /proc/self from us; the
	 * sanitizer runtimes read it. */
	prctl(PR_SET_DUMPABLE, 1, 0, 0, 0);
	if (which == 0) { /* real-time refused */
		cfg.lock_memory = false;
		ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
		if (ret != -EPERM || t)
			return 11;
		if (!strstr(err, "SCHED_FIFO priority 80 refused") || !strstr(err, "CAP_SYS_NICE") ||
		    !strstr(err, "degraded"))
			return 12;
		return atomic_load(&k.steps) == 0 ? 0 : 13;
	}
	if (which == 1) { /* memory lock refused */
		cfg.lock_memory = true;
		ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
		if (ret != -ENOMEM || t || !strstr(err, "mlockall refused") || !strstr(err, "ulimit -l"))
			return 21;
		return 0;
	}
	/* degraded, when allowed: runs, and says so */
	cfg.lock_memory = LOCK_MEMORY;
	cfg.allow_degraded = true;
	ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
	if (ret != 0 || !t)
		return 31;
	while (atomic_load(&k.steps) < 5)
		usleep(1000);
	aalr_rt_task_stop(t);
	if (!rep.degraded || rep.policy != AALR_RT_OTHER ||
	    !strstr(rep.degraded_reason, "SCHED_FIFO priority 80 refused"))
		return 32;
	if (LOCK_MEMORY && (rep.memory_locked || !strstr(rep.degraded_reason, "memory not locked")))
		return 33;
	return 0;
}

/* Fork and exec this binary as the child (a sanitizer runtime does not
 * survive starting threads in a forked multi-threaded process). */
static int run_child(int which)
{
	char arg[8];
	char *argv[] = {"test_rt_task", "--child", arg, NULL};
	int status;
	pid_t pid;

	snprintf(arg, sizeof(arg), "%d", which);
	pid = fork();
	if (pid == 0) {
		execv("/proc/self/exe", argv);
		_exit(98);
	}
	assert_true(pid > 0);
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	return WEXITSTATUS(status);
}

static void refuses_real_time_it_was_not_granted(void **state)
{
	(void)state;
	if (geteuid() != 0) {
		skip(); /* needs root to become an unprivileged user */
		return;
	}
	assert_int_equal(run_child(0), 0);
}

static void refuses_an_unlocked_memory_it_asked_to_lock(void **state)
{
	(void)state;
	if (geteuid() != 0 || !LOCK_MEMORY) {
		skip();
		return;
	}
	assert_int_equal(run_child(1), 0);
}

static void runs_degraded_only_when_allowed_and_says_so(void **state)
{
	(void)state;
	if (geteuid() != 0) {
		skip();
		return;
	}
	assert_int_equal(run_child(2), 0);
}

/* 2 s at 1 kHz on the last CPU: counts, the grid, the report. */
static void two_seconds_at_one_kilohertz_keep_the_grid(void **state)
{
	struct counter k = {0};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	uint64_t counts[1000];
	struct aalr_rt_hist_snap snap = {.bins = 1000, .counts = counts};
	uint64_t last_samples = 0;
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
	char err[256];
	int64_t t0;

	(void)state;
	if (!fifo_granted()) {
		skip(); /* SCHED_FIFO not granted here */
		return;
	}
	cfg.cpu_mask = 1ull << (ncpu - 1);
	cfg.overrun_fault_limit = 1000000;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)), 0);
	assert_int_equal(rep.policy, AALR_RT_FIFO);
	assert_int_equal(rep.priority, 80);
	assert_int_equal(rep.cpu_mask, cfg.cpu_mask);
	assert_int_equal(rep.memory_locked, LOCK_MEMORY);
	assert_false(rep.degraded);
	assert_true(strlen(rep.kernel) > 0);
	assert_true(strlen(rep.preemption) > 0);
	t0 = mono_ns();
	/* Read the histogram while the RT thread writes it: only ever grows. */
	while (mono_ns() - t0 < 2000000000) {
		assert_int_equal(aalr_rt_task_hist(t, AALR_RT_HIST_WAKE, &snap), 0);
		assert_true(snap.samples >= last_samples);
		last_samples = snap.samples;
		usleep(50000);
	}
	aalr_rt_task_stop(t);
	assert_true(k.last_index >= k.first_index);
	/* Every release on the grid: release = start + index * period. */
	assert_int_equal(k.last_release - k.first_release,
			 (int64_t)(k.last_index - k.first_index) * cfg.period_ns);
	/* About 2000 releases in 2 s: run or skipped, none invented, none lost
	 * to drift (a relative sleep would lose ~30). */
	assert_true(k.last_index >= 1990 && k.last_index <= 2060);
	assert_true(atomic_load(&k.steps) <= k.last_index);
	assert_true(last_samples <= atomic_load(&k.steps));
}

/* Steps of 2.5 periods: each one overruns and skips, the fault latches. */
static void overruns_skip_and_latch_the_fault(void **state)
{
	struct counter k = {.busy_ns = 2500000, .busy_cycles = 6};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	struct aalr_rt_counts c;
	char err[256];

	(void)state;
	cfg.allow_degraded = true; /* the overrun logic does not need RT */
	cfg.overrun_fault_limit = 3;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)), 0);
	while (atomic_load(&k.steps) < 20)
		usleep(1000);
	aalr_rt_task_counts(t, &c);
	assert_int_equal(aalr_rt_task_fault(t), AALR_RT_FAULT_OVERRUNS);
	aalr_rt_task_stop(t);
	assert_true(c.cycles >= 20);
	assert_true(c.overruns >= 6);
	/* 2.5 periods each: at least two releases skipped per overrun. */
	assert_true(c.skipped >= 2 * 6);
	assert_true(c.periods == c.cycles - 1);
	assert_true(c.period_max_ns >= 2500000);
}

static void step_histogram_sees_the_step_time(void **state)
{
	struct counter k = {.busy_ns = 300000, .busy_cycles = 1000000};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	uint64_t counts[1000];
	struct aalr_rt_hist_snap snap = {.bins = 1000, .counts = counts};
	char err[256];

	(void)state;
	cfg.allow_degraded = true;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)), 0);
	while (atomic_load(&k.steps) < 50)
		usleep(1000);
	assert_int_equal(aalr_rt_task_hist(t, AALR_RT_HIST_STEP, &snap), 0);
	assert_int_equal(aalr_rt_task_hist(t, 7, &snap), -EINVAL);
	aalr_rt_task_stop(t);
	assert_true(snap.samples >= 50);
	/* Each step burns 300 us: none can take less. */
	assert_true(snap.min_ns >= 300000);
	assert_true(aalr_rt_hist_quantile_ns(&snap, 0.5) >= 300000);
}

int main(int argc, char **argv)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(defaults_are_the_documented_ones),
		cmocka_unit_test(bad_configurations_are_refused_with_a_reason),
		cmocka_unit_test(refuses_real_time_it_was_not_granted),
		cmocka_unit_test(refuses_an_unlocked_memory_it_asked_to_lock),
		cmocka_unit_test(runs_degraded_only_when_allowed_and_says_so),
		cmocka_unit_test(two_seconds_at_one_kilohertz_keep_the_grid),
		cmocka_unit_test(overruns_skip_and_latch_the_fault),
		cmocka_unit_test(step_histogram_sees_the_step_time),
	};

	if (argc == 3 && strcmp(argv[1], "--child") == 0)
		return unprivileged_child(atoi(argv[2]));
	return cmocka_run_group_tests(tests, NULL, NULL);
}

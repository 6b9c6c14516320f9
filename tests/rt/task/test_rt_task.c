/* SPDX-License-Identifier: MIT */
/*
 * The periodic task for real: the process setup once (a task start without
 * it refused, a second one refused), configuration checks, refusal without
 * the privilege (in a child that gave it up), a short SCHED_FIFO run that
 * checks counts and the release grid (never latency figures: CI machines
 * are noisy), overruns that skip and latch the fault, and a loop that never
 * allocates.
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

#include "aalr_emu.h"
#include "aalr_nomalloc.h"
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

/* Wait for @n steps, at most 30 s (a loaded CI machine, not a timing
 * threshold). */
static bool wait_steps(_Atomic uint64_t *steps, uint64_t n)
{
	int64_t give_up = mono_ns() + 30000000000ll;

	while (atomic_load_explicit(steps, memory_order_acquire) < n)
		if (mono_ns() > give_up)
			return false;
		else
			usleep(1000);
	return true;
}

static struct aalr_rt_config base_config(void)
{
	struct aalr_rt_config cfg;

	aalr_rt_config_default(&cfg);
	return cfg;
}

static struct aalr_rt_process_config base_process_config(void)
{
	struct aalr_rt_process_config pc;

	aalr_rt_process_config_default(&pc);
	pc.lock_memory = LOCK_MEMORY;
	pc.prefault_heap_bytes = 1 << 20;
	return pc;
}

/* What this process's setup (the group setup) obtained. */
static struct aalr_rt_process_report process_rep;

/* Once for the whole run, as a main would; degraded when the memory lock is
 * not granted, so that the tests that need no privilege still run. */
static int setup_process(void **state)
{
	struct aalr_rt_process_config pc = base_process_config();
	char err[256];

	(void)state;
	pc.allow_degraded = true;
	if (aalr_rt_process_setup(&pc, &process_rep, err, sizeof(err)) != 0) {
		fprintf(stderr, "process setup: %s\n", err);
		return -1;
	}
	return 0;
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
	struct aalr_rt_process_config pc;

	(void)state;
	aalr_rt_config_default(&cfg);
	assert_int_equal(cfg.period_ns, 1000000);
	assert_int_equal(cfg.priority, 80);
	assert_int_equal(cfg.policy, AALR_RT_FIFO);
	assert_false(cfg.dma_latency_hold);
	assert_false(cfg.allow_degraded);
	assert_int_equal(cfg.overrun_fault_limit, 3);
	assert_int_equal(cfg.hist_bins, 1000);
	assert_int_equal(cfg.stack_bytes, 256 * 1024);
	assert_string_equal(aalr_rt_policy_name(AALR_RT_RR), "SCHED_RR");
	aalr_rt_process_config_default(&pc);
	assert_true(pc.lock_memory);
	assert_int_equal(pc.prefault_heap_bytes, 8 * 1024 * 1024);
	assert_false(pc.allow_degraded);
}

/* A second setup does nothing (a memory lock cannot be taken back, nor its
 * settings changed) and says so; the first one's report stands. */
static void a_second_process_setup_is_refused_and_changes_nothing(void **state)
{
	struct aalr_rt_process_config pc = base_process_config();
	struct aalr_rt_process_report rep;
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report trep;
	struct aalr_rt_config cfg = base_config();
	struct counter k = {0};
	char err[256] = "";

	(void)state;
	pc.lock_memory = !LOCK_MEMORY;
	memset(&rep, 0xa5, sizeof(rep));
	assert_int_equal(aalr_rt_process_setup(&pc, &rep, err, sizeof(err)), -EALREADY);
	assert_non_null(strstr(err, "aalr_rt_process_setup() already ran"));
	assert_int_equal(rep.memory_locked, process_rep.memory_locked);
	assert_int_equal(rep.degraded, process_rep.degraded);
	assert_string_equal(rep.degraded_reason, process_rep.degraded_reason);
	assert_int_equal(aalr_rt_process_setup(NULL, &rep, err, sizeof(err)), -EINVAL);
	/* and tasks still start on the first setup */
	cfg.allow_degraded = true;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, count_step, &k, &trep, err, sizeof(err)), 0);
	aalr_rt_task_stop(t);
	assert_int_equal(trep.memory_locked, process_rep.memory_locked);
}

/* mlockall's locks do not pass to a forked child: its task start is
 * refused until it sets up itself. */
static void a_forked_child_must_set_up_its_own_process(void **state)
{
	int status;
	pid_t pid;

	(void)state;
	pid = fork();
	if (pid == 0) {
		struct aalr_rt_config cfg = base_config();
		struct aalr_rt_task *t = NULL;
		struct aalr_rt_report rep;
		struct counter k = {0};
		char err[256] = "";
		int ret;

		cfg.allow_degraded = true;
		ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
		_exit(ret == -EINVAL && !t && strstr(err, "aalr_rt_process_setup()") ? 0 : 1);
	}
	assert_true(pid > 0);
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	assert_int_equal(WEXITSTATUS(status), 0);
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
	struct aalr_rt_process_config pc = base_process_config();
	char err[256] = "";
	int ret;

	if (setrlimit(RLIMIT_MEMLOCK, &small) != 0 || setrlimit(RLIMIT_RTPRIO, &zero) != 0 ||
	    setgid(65534) != 0 || setuid(65534) != 0)
		return 10;
	/* setuid cleared "dumpable", which hides /proc/self from us; the
	 * sanitizer runtimes read it. */
	prctl(PR_SET_DUMPABLE, 1, 0, 0, 0);
	if (which == 0) { /* real-time refused */
		pc.lock_memory = false;
		if (aalr_rt_process_setup(&pc, NULL, err, sizeof(err)) != 0)
			return 14;
		ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
		if (ret != -EPERM || t)
			return 11;
		if (!strstr(err, "SCHED_FIFO priority 80 refused") || !strstr(err, "CAP_SYS_NICE") ||
		    !strstr(err, "degraded"))
			return 12;
		return atomic_load(&k.steps) == 0 ? 0 : 13;
	}
	if (which == 1) { /* memory lock refused, before any thread */
		pc.lock_memory = true;
		ret = aalr_rt_process_setup(&pc, NULL, err, sizeof(err));
		if (ret != -ENOMEM || !strstr(err, "mlockall refused") || !strstr(err, "ulimit -l"))
			return 21;
		/* a refused setup is no setup */
		ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
		if (ret != -EINVAL || t || !strstr(err, "aalr_rt_process_setup()"))
			return 22;
		return 0;
	}
	/* degraded, when allowed: runs, and says so */
	pc.allow_degraded = true;
	if (aalr_rt_process_setup(&pc, NULL, err, sizeof(err)) != 0)
		return 34;
	cfg.allow_degraded = true;
	ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
	if (ret != 0 || !t)
		return 31;
	if (!wait_steps(&k.steps, 5))
		return 35;
	aalr_rt_task_stop(t);
	if (!rep.degraded || rep.policy != AALR_RT_OTHER ||
	    !strstr(rep.degraded_reason, "SCHED_FIFO priority 80 refused"))
		return 32;
	if (LOCK_MEMORY && (rep.memory_locked || !strstr(rep.degraded_reason, "memory not locked")))
		return 33;
	return 0;
}

/*
 * Child side of the setup-order test (a fresh process, no privilege
 * needed): a task start before the process setup is refused and names it;
 * after the setup the same start runs.
 */
static int setup_order_child(void)
{
	struct counter k = {0};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	struct aalr_rt_process_config pc = base_process_config();
	char err[256] = "";
	int ret;

	cfg.allow_degraded = true;
	pc.allow_degraded = true;
	ret = aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err));
	if (ret != -EINVAL || t || !strstr(err, "aalr_rt_process_setup() was not called"))
		return 41;
	if (atomic_load(&k.steps) != 0)
		return 42;
	if (aalr_rt_process_setup(&pc, NULL, err, sizeof(err)) != 0)
		return 43;
	if (aalr_rt_task_start(&t, &cfg, count_step, &k, &rep, err, sizeof(err)) != 0 || !t)
		return 44;
	if (!wait_steps(&k.steps, 3))
		return 45;
	aalr_rt_task_stop(t);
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
		aalr_emu_exec_self(argv);
		_exit(98);
	}
	assert_true(pid > 0);
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFEXITED(status));
	return WEXITSTATUS(status);
}

static void a_task_start_before_the_process_setup_is_refused(void **state)
{
	(void)state;
	assert_int_equal(run_child(3), 0);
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
	assert_true(wait_steps(&k.steps, 20));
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
	assert_true(wait_steps(&k.steps, 50));
	assert_int_equal(aalr_rt_task_hist(t, AALR_RT_HIST_STEP, &snap), 0);
	assert_int_equal(aalr_rt_task_hist(t, 7, &snap), -EINVAL);
	aalr_rt_task_stop(t);
	assert_true(snap.samples >= 50);
	/* Each step burns 300 us: none can take less. */
	assert_true(snap.min_ns >= 300000);
	assert_true(aalr_rt_hist_quantile_ns(&snap, 0.5) >= 300000);
}

/*
 * The loop's own path between two steps (clock, absolute sleep, histogram
 * and period records, overrun accounting and skipping) on the RT thread
 * itself: counted from the end of the first step to the start of step
 * NOMALLOC_SPAN, with a few steps that overrun so the skip path runs too.
 */
#define NOMALLOC_SPAN 300

struct nomalloc_probe {
	struct counter k;
	unsigned selftest, calls;
};

static void counting_step(void *ctx, const struct aalr_rt_cycle *c)
{
	struct nomalloc_probe *p = ctx;
	uint64_t n = atomic_load_explicit(&p->k.steps, memory_order_relaxed);

	if (n == 0) {
		p->selftest = aalr_nomalloc_selftest();
		aalr_nomalloc_begin();
	} else if (n == NOMALLOC_SPAN) {
		p->calls = aalr_nomalloc_end();
	} else if (n >= 100 && n < 103) {
		int64_t until = c->wake_ns + 2500000; /* 2.5 periods */

		while (mono_ns() < until)
			;
	}
	atomic_store_explicit(&p->k.steps, n + 1, memory_order_release);
}

static void the_loop_never_allocates(void **state)
{
	struct nomalloc_probe p = {.selftest = 0};
	struct aalr_rt_task *t = NULL;
	struct aalr_rt_report rep;
	struct aalr_rt_config cfg = base_config();
	struct aalr_rt_counts c;
	char err[256];

	(void)state;
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	cfg.allow_degraded = true;
	cfg.overrun_fault_limit = 1000000;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, counting_step, &p, &rep, err, sizeof(err)), 0);
	assert_true(wait_steps(&p.k.steps, NOMALLOC_SPAN + 1));
	aalr_rt_task_counts(t, &c);
	aalr_rt_task_stop(t);
	assert_int_equal(p.selftest, 2); /* the wrappers count on the RT thread too */
	assert_int_equal(p.calls, 0);
	assert_true(c.overruns >= 3);
}

int main(int argc, char **argv)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(defaults_are_the_documented_ones),
		cmocka_unit_test(a_task_start_before_the_process_setup_is_refused),
		cmocka_unit_test(a_second_process_setup_is_refused_and_changes_nothing),
		cmocka_unit_test(a_forked_child_must_set_up_its_own_process),
		cmocka_unit_test(bad_configurations_are_refused_with_a_reason),
		cmocka_unit_test(refuses_real_time_it_was_not_granted),
		cmocka_unit_test(refuses_an_unlocked_memory_it_asked_to_lock),
		cmocka_unit_test(runs_degraded_only_when_allowed_and_says_so),
		cmocka_unit_test(two_seconds_at_one_kilohertz_keep_the_grid),
		cmocka_unit_test(overruns_skip_and_latch_the_fault),
		cmocka_unit_test(step_histogram_sees_the_step_time),
		cmocka_unit_test(the_loop_never_allocates),
	};

	if (argc == 3 && strcmp(argv[1], "--child") == 0)
		return atoi(argv[2]) == 3 ? setup_order_child() : unprivileged_child(atoi(argv[2]));
	return cmocka_run_group_tests(tests, setup_process, NULL);
}

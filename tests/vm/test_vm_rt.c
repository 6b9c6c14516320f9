/* SPDX-License-Identifier: MIT */
/*
 * In the VM: the process setup and the RT task on Debian's PREEMPT_RT
 * kernel. As root it must get the memory lock, SCHED_FIFO and its priority,
 * and report the kernel as PREEMPT_RT; as a user without the limits it must
 * refuse with a reason (or run degraded when told to, and say so). Timing
 * under qemu's TCG means nothing: only what was granted is checked.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_rt.h"
#include "vm_test.h"

static void step(void *ctx, const struct aalr_rt_cycle *c)
{
	(void)c;
	(*(volatile uint64_t *)ctx)++;
}

static void the_kernel_is_preempt_rt(void **state)
{
	FILE *f = fopen("/sys/kernel/realtime", "r");
	int v = 0;

	(void)state;
	assert_non_null(f);
	assert_int_equal(fscanf(f, "%d", &v), 1);
	fclose(f);
	assert_int_equal(v, 1);
}

static void root_gets_fifo_priority_and_the_memory_lock(void **state)
{
	struct aalr_rt_config cfg;
	struct aalr_rt_report rep;
	struct aalr_rt_task *t;
	struct aalr_rt_counts n;
	volatile uint64_t steps = 0;
	char err[256];

	(void)state;
	aalr_rt_config_default(&cfg);
	cfg.name = "vm-rt";
	cfg.cpu_mask = 1u << 1;
	assert_int_equal(aalr_rt_task_start(&t, &cfg, step, (void *)&steps, &rep, err, sizeof(err)), 0);
	printf("# kernel %s; preemption %s; policy %s %d; cpus %#llx; memlock %d; degraded %d\n", rep.kernel,
	       rep.preemption, aalr_rt_policy_name(rep.policy), rep.priority, (unsigned long long)rep.cpu_mask,
	       rep.memory_locked, rep.degraded);
	assert_non_null(strstr(rep.preemption, "PREEMPT_RT"));
	assert_int_equal(rep.policy, AALR_RT_FIFO);
	assert_int_equal(rep.priority, 80);
	assert_int_equal(rep.cpu_mask, 1u << 1);
	assert_true(rep.memory_locked);
	assert_false(rep.degraded);
	vm_sleep_ms(300);
	aalr_rt_task_counts(t, &n);
	aalr_rt_task_stop(t);
	assert_true(n.cycles > 0);
	assert_true(steps > 0);
}

#define KEEP ((rlim_t)-2) /* leave that limit as it is (lowering needs no privilege) */

/* In a child: drop to nobody with the given limits, start, report. */
static int start_as_user(rlim_t rtprio, rlim_t memlock, bool lock, bool degraded, char *msg, size_t cap)
{
	int p[2], status;
	pid_t pid;

	if (pipe(p) != 0)
		return -999;
	pid = fork();
	if (pid == 0) {
		struct rlimit r1 = {rtprio, rtprio}, r2 = {memlock, memlock};
		struct aalr_rt_process_config pc;
		struct aalr_rt_config cfg;
		struct aalr_rt_report rep;
		struct aalr_rt_task *t;
		volatile uint64_t steps = 0;
		char err[256] = "";
		int ret;

		close(p[0]);
		if ((rtprio != KEEP && setrlimit(RLIMIT_RTPRIO, &r1)) ||
		    (memlock != KEEP && setrlimit(RLIMIT_MEMLOCK, &r2)) || setgid(65534) || setuid(65534))
			_exit(100);
		/* a forked child sets up its own process: memory locks are not inherited */
		aalr_rt_process_config_default(&pc);
		pc.prefault_heap_bytes = 1 << 20;
		pc.allow_degraded = degraded;
		pc.lock_memory = lock;
		aalr_rt_config_default(&cfg);
		cfg.allow_degraded = degraded;
		ret = aalr_rt_process_setup(&pc, NULL, err, sizeof(err));
		if (ret == 0)
			ret = aalr_rt_task_start(&t, &cfg, step, (void *)&steps, &rep, err, sizeof(err));
		if (ret == 0) {
			snprintf(err, sizeof(err), "degraded=%d %s", rep.degraded, rep.degraded_reason);
			aalr_rt_task_stop(t);
		}
		if (write(p[1], err, strlen(err)) < 0)
			_exit(101);
		_exit(ret == 0 ? 0 : -ret);
	}
	close(p[1]);
	ssize_t n = read(p[0], msg, cap - 1);

	msg[n > 0 ? n : 0] = '\0';
	close(p[0]);
	if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status))
		return -998;
	printf("# as nobody (rtprio %ld, memlock %ld, lock %d, degraded %d): exit %d: %s\n",
	       rtprio == KEEP ? -1L : (long)rtprio, memlock == KEEP ? -1L : (long)memlock, lock, degraded,
	       WEXITSTATUS(status), msg);
	return WEXITSTATUS(status);
}

static void without_the_limits_it_refuses_with_a_reason(void **state)
{
	char msg[256];

	(void)state;
	/* no real-time priority allowed (memory not locked, to see this refusal
	 * alone): refused */
	assert_int_equal(start_as_user(0, KEEP, false, false, msg, sizeof(msg)), EPERM);
	assert_non_null(strstr(msg, "SCHED_FIFO"));
	/* no memory lock allowed: refused before any thread starts */
	assert_int_equal(start_as_user(KEEP, 64 * 1024, true, false, msg, sizeof(msg)), ENOMEM);
	assert_non_null(strstr(msg, "mlockall refused"));
	/* told to run degraded: it runs, and says so */
	assert_int_equal(start_as_user(0, 64 * 1024, true, true, msg, sizeof(msg)), 0);
	assert_non_null(strstr(msg, "degraded=1"));
}

/* Once, as a main does, before any thread; the children set up their own. */
static int setup_process(void **state)
{
	struct aalr_rt_process_config pc;
	char err[256];

	(void)state;
	aalr_rt_process_config_default(&pc);
	pc.prefault_heap_bytes = 1 << 20;
	if (aalr_rt_process_setup(&pc, NULL, err, sizeof(err)) != 0) {
		printf("# process setup: %s\n", err);
		return -1;
	}
	return 0;
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(the_kernel_is_preempt_rt),
		cmocka_unit_test(root_gets_fifo_priority_and_the_memory_lock),
		cmocka_unit_test(without_the_limits_it_refuses_with_a_reason),
	};

	setvbuf(stdout, NULL, _IOLBF, 0);
	return cmocka_run_group_tests(tests, setup_process, NULL);
}

/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <semaphore.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_err.h"
#include "rt_internal.h"

struct aalr_rt_task {
	struct aalr_rt_config cfg;
	aalr_rt_step_fn step;
	void *ctx;
	pthread_t thread;
	sem_t started;          /* the thread has read back what it obtained */
	sem_t go;               /* the starter accepted it (or set stop) */
	struct aalr_rt_report *rep;
	bool sched_fallback;    /* RT refused, degraded to SCHED_OTHER as allowed */
	int dma_fd;
	_Atomic int stop;
	_Atomic int fault;
	struct rt_hist hist[2];
	_Atomic uint64_t cycles, overruns, skipped, periods;
	_Atomic uint32_t streak;
	struct rt_range period;
};

void aalr_rt_config_default(struct aalr_rt_config *cfg)
{
	*cfg = (struct aalr_rt_config){
		.name = "aalr-rt",
		.period_ns = 1000000,
		.priority = 80,
		.policy = AALR_RT_FIFO,
		.cpu_mask = 0,
		.dma_latency_hold = false,
		.allow_degraded = false,
		.overrun_fault_limit = 3,
		.hist_bins = 1000,
		.stack_bytes = 256 * 1024,
	};
}

const char *aalr_rt_policy_name(enum aalr_rt_policy policy)
{
	return policy == AALR_RT_FIFO ? "SCHED_FIFO"
	       : policy == AALR_RT_RR ? "SCHED_RR"
				      : "SCHED_OTHER";
}


static void degrade(struct aalr_rt_report *rep, const char *why)
{
	size_t used = strlen(rep->degraded_reason);

	rep->degraded = true;
	snprintf(rep->degraded_reason + used, sizeof(rep->degraded_reason) - used, "%s%s",
		 used ? "; " : "", why);
}

static int check_config(const struct aalr_rt_config *c, char *err, size_t len)
{
	long ncpu = sysconf(_SC_NPROCESSORS_ONLN);

	if (!(c->period_ns >= 10000 && c->period_ns <= NSEC_PER_SEC))
		return aalr_fail(err, len, -EINVAL, "period %lld ns is outside 10 us .. 1 s",
			    (long long)c->period_ns);
	if (c->policy != AALR_RT_FIFO && c->policy != AALR_RT_RR)
		return aalr_fail(err, len, -EINVAL, "policy must be SCHED_FIFO or SCHED_RR");
	if (!(c->priority >= 1 && c->priority <= 98))
		return aalr_fail(err, len, -EINVAL, "priority %d is outside 1 .. 98", c->priority);
	if (!(c->hist_bins >= 1 && c->hist_bins <= 1000000))
		return aalr_fail(err, len, -EINVAL, "histogram of %u bins is outside 1 .. 1000000",
			    c->hist_bins);
	if (!(c->stack_bytes >= 64 * 1024))
		return aalr_fail(err, len, -EINVAL, "stack of %zu bytes is below 64 KiB", c->stack_bytes);
	if (!c->name || strlen(c->name) > 15)
		return aalr_fail(err, len, -EINVAL, "thread name must be 1 .. 15 characters");
	if (ncpu > 0 && ncpu < 64 && (c->cpu_mask >> ncpu))
		return aalr_fail(err, len, -EINVAL, "CPU mask 0x%llx names CPUs beyond the %ld online",
			    (unsigned long long)c->cpu_mask, ncpu);
	return 0;
}

/* The /dev/cpu_dma_latency hold: system-wide while the fd stays open, so
 * the task holds it from start to stop. */
static int hold_dma_latency(struct aalr_rt_task *t, char *err, size_t len)
{
	const struct aalr_rt_config *c = &t->cfg;
	int ret;

	if (!c->dma_latency_hold)
		return 0;
	ret = aalr_rt__os_dma_latency_hold();
	if (ret >= 0) {
		t->dma_fd = ret;
		t->rep->dma_latency_held = true;
		return 0;
	}
	if (!c->allow_degraded)
		return aalr_fail(err, len, ret,
				 "cannot hold /dev/cpu_dma_latency at 0 (%s): run as "
				 "root, or allow degraded mode",
				 strerror(-ret));
	degrade(t->rep, "no /dev/cpu_dma_latency hold");
	return 0;
}

/* The process setup's share of the report; its degradation is listed
 * first, as it happened first. */
static int take_process_report(struct aalr_rt_report *rep, char *err, size_t len)
{
	struct aalr_rt_process_report proc;

	if (aalr_rt__process_report(&proc) < 0)
		return aalr_fail(err, len, -EINVAL,
				 "aalr_rt_process_setup() was not called in this process: "
				 "call it once, in main, before any thread starts");
	rep->memory_locked = proc.memory_locked;
	if (proc.degraded)
		degrade(rep, proc.degraded_reason);
	return 0;
}

/* Touch the stack the loop will use, so that it never faults later. */
static void __attribute__((noinline)) prefault_stack(size_t bytes)
{
	char buf[bytes];

	memset(buf, 0, bytes);
	/* Keep the stores: the compiler must assume the asm reads buf. */
	__asm__ __volatile__("" : : "r"(buf) : "memory");
}

/* Bytes of this thread's stack below the current frame, less a margin for
 * the frames above prefault_stack() (libc TLS sits at the top of it too). */
static size_t stack_left(void)
{
	pthread_attr_t attr;
	void *base = NULL;
	size_t size = 0;
	char here;

	if (pthread_getattr_np(pthread_self(), &attr) != 0)
		return 0;
	pthread_attr_getstack(&attr, &base, &size);
	pthread_attr_destroy(&attr);
	if ((uintptr_t)&here - (uintptr_t)base < 64 * 1024)
		return 0;
	return (uintptr_t)&here - (uintptr_t)base - 32 * 1024;
}

static void account_overrun(struct aalr_rt_task *t, uint64_t skipped)
{
	uint32_t streak = 0;

	if (skipped) {
		aalr_rt__add(&t->overruns, 1);
		aalr_rt__add(&t->skipped, skipped);
		streak = atomic_load_explicit(&t->streak, memory_order_relaxed) + 1;
		if (streak >= t->cfg.overrun_fault_limit)
			atomic_store_explicit(&t->fault, AALR_RT_FAULT_OVERRUNS,
					      memory_order_release);
	}
	atomic_store_explicit(&t->streak, streak, memory_order_relaxed);
}

/* The loop. Only the clock, the absolute sleep and the step: no allocation,
 * no other syscall, no exit. */
static void run_loop(struct aalr_rt_task *t)
{
	struct rt_sched s;
	int64_t prev_wake = 0;

	aalr_rt__sched_init(&s, aalr_rt__os_now_ns(), t->cfg.period_ns);
	while (!atomic_load_explicit(&t->stop, memory_order_acquire)) {
		int64_t release = aalr_rt__sched_next_ns(&s), wake, end;
		struct aalr_rt_cycle cyc;

		aalr_rt__os_sleep_until_ns(release);
		wake = aalr_rt__os_now_ns();
		cyc = (struct aalr_rt_cycle){
			.index = s.k,
			.release_ns = release,
			.wake_ns = wake,
			.period_ns = prev_wake ? wake - prev_wake : t->cfg.period_ns,
		};
		t->step(t->ctx, &cyc);
		end = aalr_rt__os_now_ns();
		aalr_rt__hist_record(&t->hist[AALR_RT_HIST_WAKE], wake - release);
		aalr_rt__hist_record(&t->hist[AALR_RT_HIST_STEP], end - wake);
		if (prev_wake) {
			aalr_rt__range_record(&t->period, wake - prev_wake);
			aalr_rt__add(&t->periods, 1);
		}
		prev_wake = wake;
		aalr_rt__add(&t->cycles, 1);
		account_overrun(t, aalr_rt__sched_advance(&s, end));
	}
}

static void read_back(struct aalr_rt_task *t)
{
	struct sched_param sp;
	cpu_set_t set;
	int policy;

	if (pthread_getschedparam(pthread_self(), &policy, &sp) == 0) {
		t->rep->policy = aalr_rt__os_policy_from(policy);
		t->rep->priority = sp.sched_priority;
	}
	t->rep->cpu_mask = 0;
	if (sched_getaffinity(0, sizeof(set), &set) == 0)
		for (int cpu = 0; cpu < 64; cpu++)
			if (CPU_ISSET(cpu, &set))
				t->rep->cpu_mask |= 1ull << cpu;
}

static void *rt_main(void *arg)
{
	struct aalr_rt_task *t = arg;

	pthread_setname_np(pthread_self(), t->cfg.name);
	prefault_stack(stack_left());
	read_back(t);
	if (t->rep->policy == AALR_RT_OTHER)
		aalr_rt__os_timer_slack_min();
	sem_post(&t->started);
	while (sem_wait(&t->go) != 0)
		;
	run_loop(t);
	return NULL;
}

static int create_thread(struct aalr_rt_task *t, bool rt)
{
	const struct aalr_rt_config *c = &t->cfg;
	struct sched_param sp = {.sched_priority = c->priority};
	pthread_attr_t attr;
	cpu_set_t set;
	int ret;

	pthread_attr_init(&attr);
	pthread_attr_setstacksize(&attr, c->stack_bytes);
	if (rt) {
		pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
		pthread_attr_setschedpolicy(&attr, aalr_rt__os_policy(c->policy));
		pthread_attr_setschedparam(&attr, &sp);
	}
	if (c->cpu_mask) {
		CPU_ZERO(&set);
		for (int cpu = 0; cpu < 64; cpu++)
			if (c->cpu_mask & (1ull << cpu))
				CPU_SET(cpu, &set);
		pthread_attr_setaffinity_np(&attr, sizeof(set), &set);
	}
	ret = pthread_create(&t->thread, &attr, rt_main, t);
	pthread_attr_destroy(&attr);
	return -ret;
}

static int spawn(struct aalr_rt_task *t, char *err, size_t len)
{
	const struct aalr_rt_config *c = &t->cfg;
	const char *pol = aalr_rt_policy_name(c->policy);
	int ret = create_thread(t, true);

	if (ret == -EPERM && c->allow_degraded) {
		char why[96];

		snprintf(why, sizeof(why), "%s priority %d refused, running SCHED_OTHER", pol,
			 c->priority);
		degrade(t->rep, why);
		t->sched_fallback = true;
		ret = create_thread(t, false);
	}
	if (ret == -EPERM)
		return aalr_fail(err, len, -EPERM,
			    "%s priority %d refused (%s): run as root, or give the user "
			    "CAP_SYS_NICE or an rtprio limit >= %d (limits.conf), or allow "
			    "degraded mode",
			    pol, c->priority, strerror(EPERM), c->priority);
	if (ret == -EINVAL && c->cpu_mask)
		return aalr_fail(err, len, -EINVAL,
			    "CPU mask 0x%llx refused (%s): name CPUs this process may use",
			    (unsigned long long)c->cpu_mask, strerror(EINVAL));
	if (ret < 0)
		return aalr_fail(err, len, ret, "cannot create the RT thread: %s", strerror(-ret));
	return 0;
}

/* The thread reports what it got; anything short of the request without
 * permission to degrade stops it before its first cycle. */
static int judge(struct aalr_rt_task *t, char *err, size_t len)
{
	const struct aalr_rt_config *c = &t->cfg;
	struct aalr_rt_report *rep = t->rep;

	if (!t->sched_fallback && (rep->policy != c->policy || rep->priority != c->priority))
		return aalr_fail(err, len, -EPERM, "asked for %s %d, got %s %d",
			    aalr_rt_policy_name(c->policy), c->priority,
			    aalr_rt_policy_name(rep->policy), rep->priority);
	if (c->cpu_mask && rep->cpu_mask != c->cpu_mask)
		return aalr_fail(err, len, -EPERM, "asked for CPUs 0x%llx, got 0x%llx",
			    (unsigned long long)c->cpu_mask, (unsigned long long)rep->cpu_mask);
	return 0;
}

static void task_free(struct aalr_rt_task *t)
{
	aalr_rt__hist_free(&t->hist[0]);
	aalr_rt__hist_free(&t->hist[1]);
	if (t->dma_fd >= 0)
		close(t->dma_fd);
	sem_destroy(&t->started);
	sem_destroy(&t->go);
	free(t);
}

int aalr_rt_task_start(struct aalr_rt_task **out, const struct aalr_rt_config *cfg,
		       aalr_rt_step_fn step, void *ctx, struct aalr_rt_report *rep,
		       char *err, size_t errlen)
{
	struct aalr_rt_task *t;
	int ret;

	if (!out || !cfg || !step || !rep)
		return aalr_fail(err, errlen, -EINVAL, "aalr_rt_task_start: NULL argument");
	ret = check_config(cfg, err, errlen);
	if (ret < 0)
		return ret;
	memset(rep, 0, sizeof(*rep));
	ret = take_process_report(rep, err, errlen);
	if (ret < 0)
		return ret;
	t = calloc(1, sizeof(*t));
	if (!t)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	t->cfg = *cfg;
	t->step = step;
	t->ctx = ctx;
	t->rep = rep;
	t->dma_fd = -1;
	aalr_rt__range_init(&t->period);
	sem_init(&t->started, 0, 0);
	sem_init(&t->go, 0, 0);
	aalr_rt__sysinfo_fill(rep, cfg->cpu_mask);
	if ((ret = aalr_rt__hist_init(&t->hist[0], cfg->hist_bins)) < 0 ||
	    (ret = aalr_rt__hist_init(&t->hist[1], cfg->hist_bins)) < 0) {
		aalr_fail(err, errlen, ret, "cannot allocate histograms: %s", strerror(-ret));
		goto err_free;
	}
	ret = hold_dma_latency(t, err, errlen);
	if (ret < 0)
		goto err_free;
	ret = spawn(t, err, errlen);
	if (ret < 0)
		goto err_free;
	while (sem_wait(&t->started) != 0)
		;
	ret = judge(t, err, errlen);
	if (ret < 0)
		atomic_store_explicit(&t->stop, 1, memory_order_release);
	sem_post(&t->go);
	if (ret < 0) {
		pthread_join(t->thread, NULL);
		goto err_free;
	}
	*out = t;
	return 0;

err_free:
	task_free(t);
	return ret;
}

void aalr_rt_task_stop(struct aalr_rt_task *t)
{
	if (!t)
		return;
	atomic_store_explicit(&t->stop, 1, memory_order_release);
	pthread_join(t->thread, NULL);
	task_free(t);
}

int aalr_rt_task_fault(const struct aalr_rt_task *t)
{
	return atomic_load_explicit(&t->fault, memory_order_acquire);
}

void aalr_rt_task_counts(const struct aalr_rt_task *t, struct aalr_rt_counts *c)
{
	c->cycles = atomic_load_explicit(&t->cycles, memory_order_relaxed);
	c->overruns = atomic_load_explicit(&t->overruns, memory_order_relaxed);
	c->skipped = atomic_load_explicit(&t->skipped, memory_order_relaxed);
	c->overrun_streak = atomic_load_explicit(&t->streak, memory_order_relaxed);
	c->periods = atomic_load_explicit(&t->periods, memory_order_relaxed);
	c->period_min_ns = atomic_load_explicit(&t->period.min_ns, memory_order_relaxed);
	c->period_max_ns = atomic_load_explicit(&t->period.max_ns, memory_order_relaxed);
	c->period_sum_ns = atomic_load_explicit(&t->period.sum_ns, memory_order_relaxed);
	if (c->periods == 0)
		c->period_min_ns = c->period_max_ns = 0;
}

int aalr_rt_task_hist(const struct aalr_rt_task *t, enum aalr_rt_hist_id id,
		      struct aalr_rt_hist_snap *snap)
{
	if (!t || (id != AALR_RT_HIST_WAKE && id != AALR_RT_HIST_STEP))
		return -EINVAL;
	return aalr_rt__hist_snapshot(&t->hist[id], snap);
}

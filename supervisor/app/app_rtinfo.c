/* SPDX-License-Identifier: MIT */
/* What meta.json says of aalr-rt: its RT thread's policy, priority and CPU
 * affinity as the kernel has them (not as the config asked), the kernel
 * and its preemption model. */
#include <dirent.h>
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#include "sup_app.h"

const char *sup_app_preemption_model(const char *uname_version, bool sys_kernel_realtime)
{
	if (sys_kernel_realtime || (uname_version && strstr(uname_version, "PREEMPT_RT")))
		return "PREEMPT_RT";
	if (uname_version && strstr(uname_version, "PREEMPT_DYNAMIC"))
		return "PREEMPT_DYNAMIC";
	return uname_version && strstr(uname_version, "PREEMPT") ? "PREEMPT" : "none or voluntary";
}

static const char *policy_name(int policy)
{
	switch (policy) {
	case SCHED_FIFO: return "SCHED_FIFO";
	case SCHED_RR: return "SCHED_RR";
	case SCHED_OTHER: return "SCHED_OTHER";
	case SCHED_BATCH: return "SCHED_BATCH";
	case SCHED_IDLE: return "SCHED_IDLE";
	default: return "?";
	}
}

/* @set as a list of ranges, "1" or "0-1,3"; "" when it does not fit. */
static void cpu_list(const cpu_set_t *set, char *buf, size_t len)
{
	size_t n = 0;

	buf[0] = '\0';
	for (int c = 0; c < CPU_SETSIZE; c++) {
		int e = c;
		int w;

		if (!CPU_ISSET(c, set))
			continue;
		while (e + 1 < CPU_SETSIZE && CPU_ISSET(e + 1, set))
			e++;
		w = e > c ? snprintf(buf + n, len - n, "%s%d-%d", n ? "," : "", c, e)
			  : snprintf(buf + n, len - n, "%s%d", n ? "," : "", c);
		if (w < 0 || (size_t)w >= len - n) {
			buf[0] = '\0';
			return;
		}
		n += (size_t)w;
		c = e;
	}
}

/* Thread @tid's facts; false when it went away or cannot be read. */
static bool thread_facts(pid_t tid, struct sup_app_rt_thread *t)
{
	struct sched_param sp;
	cpu_set_t set;
	int policy = sched_getscheduler(tid);

	if (policy < 0 || sched_getparam(tid, &sp) != 0 || sched_getaffinity(tid, sizeof(set), &set) != 0)
		return false;
	t->tid = tid;
	t->priority = sp.sched_priority;
	snprintf(t->policy, sizeof(t->policy), "%s", policy_name(policy & ~SCHED_RESET_ON_FORK));
	cpu_list(&set, t->affinity, sizeof(t->affinity));
	t->cpu = -1;
	for (int c = 0; CPU_COUNT(&set) == 1 && c < CPU_SETSIZE; c++)
		if (CPU_ISSET(c, &set))
			t->cpu = c;
	return true;
}

static bool is_rt(const struct sup_app_rt_thread *t)
{
	return strcmp(t->policy, "SCHED_FIFO") == 0 || strcmp(t->policy, "SCHED_RR") == 0;
}

int sup_app_rt_thread_find(pid_t pid, struct sup_app_rt_thread *out)
{
	struct sup_app_rt_thread rt = {0}, main_t = {0}, any = {0}, t;
	char path[64];
	struct dirent *e;
	DIR *d;

	if (pid <= 0)
		return -EINVAL;
	snprintf(path, sizeof(path), "/proc/%d/task", (int)pid);
	d = opendir(path);
	if (!d)
		return errno == ENOENT ? -ESRCH : -errno;
	/* The RT thread is the one with a real-time policy (the highest
	 * priority of them); with none, the main thread: it shows the policy
	 * the run was degraded to. */
	while ((e = readdir(d))) {
		char *end;
		long tid = strtol(e->d_name, &end, 10);

		if (e->d_name[0] == '.' || *end || tid <= 0 || !thread_facts((pid_t)tid, &t))
			continue;
		if (is_rt(&t) && (rt.tid == 0 || t.priority > rt.priority))
			rt = t;
		if (tid == pid)
			main_t = t;
		if (any.tid == 0)
			any = t;
	}
	closedir(d);
	t = rt.tid ? rt : main_t.tid ? main_t : any;
	if (t.tid == 0)
		return -ESRCH;
	*out = t;
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* What the system is: kernel, preemption model, isolation, governor. */
#include <stdio.h>
#include <string.h>
#include <sys/utsname.h>

#include "rt_internal.h"

/* First line of @path into @buf without the newline; "" when unreadable. */
static void read_line(const char *path, char *buf, size_t len)
{
	FILE *f = fopen(path, "r");

	buf[0] = '\0';
	if (!f)
		return;
	if (!fgets(buf, (int)len, f))
		buf[0] = '\0';
	fclose(f);
	buf[strcspn(buf, "\n")] = '\0';
}

/* debugfs lists the models with the active one in parentheses. */
static int preempt_from_debugfs(char *out, size_t len)
{
	char line[128], *open, *close;

	read_line("/sys/kernel/debug/sched/preempt", line, sizeof(line));
	open = strchr(line, '(');
	close = open ? strchr(open, ')') : NULL;
	if (!open || !close)
		return -1;
	*close = '\0';
	snprintf(out, len, "%s (debugfs)", open + 1);
	return 0;
}

static void preemption_model(char *out, size_t len, const struct utsname *u)
{
	char rt[8];

	read_line("/sys/kernel/realtime", rt, sizeof(rt));
	if (strcmp(rt, "1") == 0) {
		snprintf(out, len, "PREEMPT_RT (/sys/kernel/realtime)");
		return;
	}
	if (preempt_from_debugfs(out, len) == 0)
		return;
	if (strstr(u->version, "PREEMPT_RT"))
		snprintf(out, len, "PREEMPT_RT (uname)");
	else if (strstr(u->version, "PREEMPT_DYNAMIC"))
		snprintf(out, len, "dynamic (uname; debugfs not mounted)");
	else if (strstr(u->version, "PREEMPT"))
		snprintf(out, len, "full (uname)");
	else
		snprintf(out, len, "none or voluntary (uname)");
}

void aalr_rt__sysinfo_fill(struct aalr_rt_report *rep, uint64_t cpu_mask)
{
	struct utsname u;
	char path[96];
	int cpu = 0;

	if (uname(&u) == 0) {
		snprintf(rep->kernel, sizeof(rep->kernel), "%.40s %.50s", u.release, u.version);
		preemption_model(rep->preemption, sizeof(rep->preemption), &u);
	}
	read_line("/sys/devices/system/cpu/isolated", rep->isolated, sizeof(rep->isolated));
	read_line("/sys/devices/system/cpu/nohz_full", rep->nohz_full, sizeof(rep->nohz_full));
	while (cpu < 63 && cpu_mask && !(cpu_mask & (1ull << cpu)))
		cpu++;
	snprintf(path, sizeof(path), "/sys/devices/system/cpu/cpu%d/cpufreq/scaling_governor",
		 cpu);
	read_line(path, rep->governor, sizeof(rep->governor));
	if (!rep->governor[0])
		snprintf(rep->governor, sizeof(rep->governor), "n/a");
}

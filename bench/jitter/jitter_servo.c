/* SPDX-License-Identifier: MIT */
/*
 * aalr-jitter --workload servo-sim: aalr-rt's own cycle (rtapp_cycle, the
 * library aalr-rt links) as the RT task's step, against an aalr-sim this
 * process starts on a private copy of the config, with this process as the
 * supervisor (lease, torque on, a rowing stroke) and the logger (telemetry
 * drained), so the step measured is the rowing one.
 *
 * The private copy is the config's effective form (aalr_conf_print) with
 * every path moved into a fresh directory and a segment name of our own, so
 * a running simulator, controller or another benchmark is never met.
 */
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <inttypes.h>
#include <libgen.h>
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "aalr_cli.h"
#include "jitter.h"
#include "rtapp.h"
#include "sim_truth.h"

#define SIM_READY_MS 20000
#define SIM_STOP_MS 5000
#define SCRIPT_MS 10000       /* torque on, then rowing: each within this */
#define TORQUE_MS 3000        /* torque on, before the arms still off are asked again */
#define TRIES 3               /* bring-up */
#define TORQUE_TRIES 5        /* torque on */
#define SERVICE_MS 10         /* lease and drains while the script waits */
#define RING_PAIRS 20000u     /* the push + pop micro-benchmark */

static int64_t now_ns(void)
{
	struct timespec t;

	clock_gettime(CLOCK_MONOTONIC, &t);
	return (int64_t)t.tv_sec * 1000000000 + t.tv_nsec;
}

static void sleep_ms(int ms)
{
	struct timespec ts = {.tv_sec = ms / 1000, .tv_nsec = (long)(ms % 1000) * 1000000};

	nanosleep(&ts, NULL);
}

struct jx_servo_env {
	char dir[64];              /* the private directory, /tmp/aalr-jitter-XXXXXX */
	char ini[96];              /* the private copy in it */
	char shm_name[64], truth_shm[64];
	char sim[PATH_MAX];        /* aalr-sim next to us */
	struct aalr_conf conf;     /* the private copy, loaded */
	struct rtapp_config cfg;   /* points into conf */
	bool blocking, wire_pacing;
	uint32_t baud, latency_timer_ms;
};

/* ---- the private copy ---- */

/* @v with the prefix @from replaced by @to, or @to + @v when @v is not
 * under @from (an absolute path kept whole below the private directory). */
static void relocate(char *out, size_t cap, const char *v, const char *from, const char *to)
{
	size_t n = strlen(from);

	if (n && strncmp(v, from, n) == 0 && (v[n] == '/' || v[n] == '\0'))
		snprintf(out, cap, "%s%s", to, v + n);
	else
		snprintf(out, cap, "%s%s", to, v);
}

/* The value of the last --set for @section.@key, or NULL; each one for it
 * marked in @used. */
static const char *set_value(const struct jitter_opts *o, const char *section, const char *key,
			     bool *used)
{
	size_t sl = strlen(section), kl = strlen(key);
	const char *v = NULL;

	for (unsigned i = 0; i < o->n_sets; i++) {
		const char *s = o->sets[i];

		if (strncmp(s, section, sl) == 0 && s[sl] == '.' && strncmp(s + sl + 1, key, kl) == 0 &&
		    s[sl + 1 + kl] == '=') {
			used[i] = true;
			v = s + sl + 2 + kl;
		}
	}
	return v;
}

/* The effective config of @c as text, rewritten for the private run:
 * paths into env->dir, our segment name, the flags' overrides. Each line
 * is "key = value" under "[section]" (aalr_conf_print's form). */
static int rewrite(const struct aalr_conf *c, const struct jitter_opts *o, struct jx_servo_env *env,
		   FILE *out, char *err, size_t errlen)
{
	char *text = NULL, *save = NULL, section[64] = "";
	size_t len = 0;
	bool used[JX_MAX_SETS] = {false};
	FILE *mem = open_memstream(&text, &len);
	char period[32], mode[16];

	if (!mem || aalr_conf_print(c, mem) != 0 || fclose(mem) != 0) {
		free(text);
		snprintf(err, errlen, "cannot print the configuration");
		return -ENOMEM;
	}
	snprintf(period, sizeof(period), "%lld", (long long)o->interval_us);
	snprintf(mode, sizeof(mode), "%s", o->bus_mode == JX_BUS_BLOCKING ? "blocking" : "split");
	for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
		char key[64], val[AALR_CONF_PATH_SIZE + 64];
		const char *eq = strstr(line, " = "), *set;
		const char *sec_kind = section;

		if (line[0] == '[') {
			snprintf(section, sizeof(section), "%.*s", (int)strcspn(line + 1, "]"), line + 1);
			fprintf(out, "\n%s\n", line);
			continue;
		}
		if (line[0] == ';' || !eq) {
			fprintf(out, "%s\n", line);
			continue;
		}
		snprintf(key, sizeof(key), "%.*s", (int)(eq - line), line);
		snprintf(val, sizeof(val), "%s", eq + 3);
		/* [zone.N], [arm.N]: the kind for the path rules */
		if (!strncmp(section, "zone.", 5))
			sec_kind = "zone";
		if (!strcmp(section, "shm") && !strcmp(key, "socket"))
			continue; /* ours is a POSIX segment */
		if (!strcmp(section, "bus") && !strcmp(key, "port"))
			relocate(val, sizeof(val), eq + 3, c->sim.state_dir, env->dir);
		else if (!strcmp(section, "sim") && !strcmp(key, "link"))
			relocate(val, sizeof(val), eq + 3, c->sim.state_dir, env->dir);
		else if (!strcmp(section, "sim") && !strcmp(key, "state_dir"))
			snprintf(val, sizeof(val), "%s", env->dir);
		else if (!strcmp(sec_kind, "zone") &&
			 (!strcmp(key, "value_file") || !strncmp(key, "sensor_path", 11)))
			relocate(val, sizeof(val), eq + 3, c->sim.state_dir, env->dir);
		else if (!strcmp(section, "shm") && !strcmp(key, "name"))
			snprintf(val, sizeof(val), "%s", env->shm_name);
		else if (!strcmp(section, "shm") && !strcmp(key, "transport"))
			snprintf(val, sizeof(val), "posix");
		else if (!strcmp(section, "rt") && !strcmp(key, "period_us") && o->interval_set)
			snprintf(val, sizeof(val), "%s", period);
		else if (!strcmp(section, "bus") && !strcmp(key, "mode") && o->bus_mode != JX_BUS_CONFIG)
			snprintf(val, sizeof(val), "%s", mode);
		set = set_value(o, section, key, used);
		if (set)
			snprintf(val, sizeof(val), "%s", set);
		fprintf(out, "%s = %s\n", key, val);
	}
	free(text);
	for (unsigned i = 0; i < o->n_sets; i++)
		if (!used[i]) {
			snprintf(err, errlen, "--set %s: no such key in the configuration (want "
				 "section.key=value, a key of --config's file or its defaults)",
				 o->sets[i]);
			return -EINVAL;
		}
	return 0;
}

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
	(void)sb;
	(void)flag;
	(void)ftw;
	(void)remove(path);
	return 0;
}

void jx_servo_cleanup(struct jx_servo_env *env)
{
	if (env->truth_shm[0])
		(void)shm_unlink(env->truth_shm); /* gone already unless the sim was killed */
	if (env->shm_name[0])
		(void)shm_unlink(env->shm_name);
	if (env->dir[0] && strncmp(env->dir, "/tmp/aalr-jitter-", 17) == 0)
		(void)nftw(env->dir, rm_one, 8, FTW_DEPTH | FTW_PHYS);
	env->dir[0] = env->truth_shm[0] = env->shm_name[0] = '\0';
}

/* aalr-sim next to this program's binary. */
static int find_sim(char *out, size_t cap)
{
	char self[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);

	if (n <= 0)
		return -errno;
	self[n] = '\0';
	snprintf(out, cap, "%s/aalr-sim", dirname(self));
	return access(out, X_OK) == 0 ? 0 : -errno;
}

int jx_servo_prepare(struct jitter_opts *o, struct jx_servo_env **out, char *err, size_t errlen)
{
	static struct aalr_conf user;
	static struct jx_servo_env one;
	struct jx_servo_env *env = &one;
	char why[400];
	FILE *f;
	int ret;

	memset(env, 0, sizeof(*env));
	if (!o->config)
		o->config = JX_SERVO_CONFIG;
	ret = aalr_conf_load(&user, o->config, why, sizeof(why));
	if (ret) {
		snprintf(err, errlen, "--config %s", why);
		return ret;
	}
	/* The plant is aalr-sim: a bus on its pty and heaters it can read. */
	if (user.bus.usb_vid || user.bus.usb_pid) {
		snprintf(err, errlen, "--config %s: bus.usb finds a USB adapter; servo-sim needs "
			 "bus.port on aalr-sim's link (as config/sim.ini)", o->config);
		return -EINVAL;
	}
	for (unsigned z = 0; z < AALR_CONF_MAX_ZONES; z++)
		if (user.zones[z].present && user.zones[z].backend != AALR_CONF_HEATER_FILE) {
			snprintf(err, errlen, "--config %s: zone.%u.backend is not file; servo-sim "
				 "needs heaters aalr-sim can read (as config/sim.ini)", o->config, z + 1);
			return -EINVAL;
		}
	ret = find_sim(env->sim, sizeof(env->sim));
	if (ret) {
		snprintf(err, errlen, "--workload servo-sim: no aalr-sim next to this program (%s: %s)",
			 env->sim, strerror(-ret));
		return -ENOEXEC;
	}
	snprintf(env->dir, sizeof(env->dir), "/tmp/aalr-jitter-XXXXXX");
	if (!mkdtemp(env->dir)) {
		ret = -errno;
		env->dir[0] = '\0';
		snprintf(err, errlen, "--workload servo-sim: a private directory in /tmp: %s",
			 strerror(-ret));
		return ret;
	}
	snprintf(env->shm_name, sizeof(env->shm_name), "/aalr-jitter-%d-%.6s", (int)getpid(),
		 env->dir + 17);
	snprintf(env->truth_shm, sizeof(env->truth_shm), "/aalr-jitter-sim-%d-%.6s", (int)getpid(),
		 env->dir + 17);
	snprintf(env->ini, sizeof(env->ini), "%.63s/servo-sim.ini", env->dir);
	f = fopen(env->ini, "w");
	if (!f) {
		ret = -errno;
		snprintf(err, errlen, "%s: %s", env->ini, strerror(-ret));
		goto fail;
	}
	fprintf(f, "; aalr-jitter's private copy of %s\n", o->config);
	ret = rewrite(&user, o, env, f, err, errlen);
	if (fclose(f) != 0 && !ret) {
		ret = -EIO;
		snprintf(err, errlen, "%s: cannot write it", env->ini);
	}
	if (ret)
		goto fail;
	ret = aalr_conf_load(&env->conf, env->ini, why, sizeof(why));
	if (ret) {
		/* -i, --bus-mode or a --set refused by the file's own rules:
		 * named by the flag, not by a line of a file about to go. */
		const char *r = why, *flag = "--set";
		char word[96] = "";

		size_t il = strlen(env->ini);

		if (!strncmp(why, env->ini, il) && (r = strstr(why + il + 1, ": ")) != NULL)
			r += 2;
		else
			r = why;
		for (unsigned i = 0; i < o->n_sets; i++) {
			size_t k = strcspn(o->sets[i], "=");

			if (!strncmp(r, o->sets[i], k) && r[k] == ':')
				snprintf(word, sizeof(word), "--set %.80s", o->sets[i]);
		}
		if (o->interval_set && !strncmp(r, "rt.period_us:", 13))
			snprintf(word, sizeof(word), "-i %lld", (long long)o->interval_us);
		if (o->bus_mode != JX_BUS_CONFIG && !strncmp(r, "bus.mode:", 9))
			snprintf(word, sizeof(word), "--bus-mode");
		snprintf(err, errlen, "%s: %s", word[0] ? word : flag, r);
		goto fail;
	}
	ret = rtapp_config_from_conf(&env->cfg, &env->conf, o->allow_degraded, why, sizeof(why));
	if (ret) {
		snprintf(err, errlen, "--config %s: %s", o->config, why);
		goto fail;
	}
	env->blocking = env->conf.bus.mode == AALR_CONF_BUS_BLOCKING;
	o->interval_us = env->conf.rt.period_us; /* -i's, --set's or the file's */
	env->baud = env->conf.bus.baud;
	env->latency_timer_ms = env->conf.sim.latency_timer_ms;
	env->wire_pacing = env->conf.sim.wire_pacing;
	/* The benchmark's flags rule the task, as for the bare one. */
	env->cfg.rt.priority = o->priority;
	env->cfg.rt.cpu_mask = 1ull << o->cpu;
	env->cfg.rt.hist_bins = o->hist_us;
	env->cfg.rt.dma_latency_hold = true;
	env->cfg.rt.allow_degraded = o->allow_degraded;
	env->cfg.rt.overrun_fault_limit = UINT32_MAX; /* the controller judges its own */
	if (rtapp_bus_budget_warning(&env->cfg, why, sizeof(why)))
		aalr_cli_warn("%s", why); /* as aalr-rt says it; measured all the same */
	snprintf(o->servo_dir, sizeof(o->servo_dir), "%.63s", env->dir);
	snprintf(o->servo_shm, sizeof(o->servo_shm), "%.63s", env->shm_name);
	snprintf(o->servo_truth, sizeof(o->servo_truth), "%.63s", env->truth_shm);
	*out = env;
	return 0;
fail:
	jx_servo_cleanup(env);
	return ret;
}

/* ---- the simulator as a child ---- */

struct sim_child {
	pid_t pid;
	int out;
};

static int reap(pid_t pid, int ms)
{
	int64_t until = now_ns() + (int64_t)ms * 1000000;
	int status;

	for (;;) {
		pid_t r = waitpid(pid, &status, WNOHANG);

		if (r == pid)
			return status;
		if ((r < 0 && errno != EINTR) || now_ns() >= until)
			return -1;
		sleep_ms(2);
	}
}

static void sim_stop(struct sim_child *s)
{
	if (s->pid > 0) {
		kill(s->pid, SIGTERM);
		if (reap(s->pid, SIM_STOP_MS) == -1) {
			kill(s->pid, SIGKILL);
			(void)reap(s->pid, SIM_STOP_MS);
		}
	}
	if (s->out >= 0)
		close(s->out);
	s->pid = 0;
	s->out = -1;
}

/* Its readiness line, "aalr-sim: N servo(s) on ...", within SIM_READY_MS
 * (or until @tick says stop). 0, or -1 with @line the last text read. */
static int sim_ready(struct sim_child *s, char *line, size_t cap, jx_tick_fn tick, void *arg)
{
	int64_t until = now_ns() + (int64_t)SIM_READY_MS * 1000000;
	size_t n = 0;

	line[0] = '\0';
	while (n < cap - 1) {
		struct pollfd p = {.fd = s->out, .events = POLLIN};
		ssize_t r;

		if (now_ns() >= until || (tick && !tick(arg, 0)))
			return -1;
		if (poll(&p, 1, 100) < 0 && errno != EINTR)
			return -1;
		if (!(p.revents & (POLLIN | POLLHUP)))
			continue;
		r = read(s->out, line + n, 1);
		if (r == 0)
			return -1;
		if (r < 0) {
			if (errno == EINTR || errno == EAGAIN)
				continue;
			return -1;
		}
		if (line[n] == '\n') {
			line[n] = '\0';
			if (!strncmp(line, "aalr-sim: ", 10) && strstr(line, " servo(s) on "))
				return 0;
			n = 0;
			continue;
		}
		line[++n] = '\0';
	}
	return -1;
}

static int sim_start(struct sim_child *s, const struct jx_servo_env *env, int priority,
		     jx_tick_fn tick, void *arg, char *err, size_t errlen)
{
	char prio[16], line[256];
	char *argv[] = {(char *)env->sim, "--config", (char *)env->ini, "--truth-shm",
			(char *)env->truth_shm, priority > 0 ? "--priority" : NULL, prio, NULL};
	pid_t parent = getpid();
	int out[2];

	snprintf(prio, sizeof(prio), "%d", priority);
	s->pid = 0;
	s->out = -1;
	if (pipe2(out, O_CLOEXEC) != 0) {
		snprintf(err, errlen, "aalr-sim: pipe: %s", strerror(errno));
		return -errno;
	}
	s->pid = fork();
	if (s->pid == 0) {
		/* Gone with us, whatever ends us; but a ^C at the terminal is
		 * ours alone, so that the controller stops before its plant. */
		if (prctl(PR_SET_PDEATHSIG, SIGTERM) != 0 || getppid() != parent ||
		    setpgid(0, 0) != 0)
			_exit(125);
		if (dup2(out[1], STDOUT_FILENO) < 0)
			_exit(126);
		execv(argv[0], argv);
		_exit(127);
	}
	close(out[1]);
	if (s->pid < 0) {
		int e = errno;

		s->pid = 0;
		close(out[0]);
		snprintf(err, errlen, "aalr-sim: fork: %s", strerror(e));
		return -e;
	}
	s->out = out[0];
	if (sim_ready(s, line, sizeof(line), tick, arg) == 0)
		return 0;
	sim_stop(s);
	snprintf(err, errlen, "aalr-sim (%.120s) did not say it was ready within %d s%s%.100s", env->sim,
		 SIM_READY_MS / 1000, line[0] ? "; it said: " : " (see its message above)", line);
	return -ETIMEDOUT;
}

/* ---- the supervisor's part ---- */

struct servo_ctx {
	struct aalr_client cl;
	int64_t last_renew_ns;
	uint64_t tel, tel_gaps, tel_last;
	uint32_t first_fault;
	char first_reason[AALR_ABI_REASON_LEN];
	jx_tick_fn tick;
	void *arg;
};

/* The lease renewed (every 50 ms: a quarter of the shortest timeout the
 * config allows is more), telemetry and events drained. */
static void service(struct servo_ctx *x)
{
	struct aalr_abi_telemetry t;
	struct aalr_abi_event ev;
	int64_t now = now_ns();

	if (now - x->last_renew_ns >= 50000000) {
		(void)aalr_client_renew_lease(&x->cl);
		x->last_renew_ns = now;
	}
	while (aalr_client_pop_telemetry(&x->cl, &t) == 0) {
		if (x->tel && t.seq != x->tel_last + 1)
			x->tel_gaps++;
		x->tel_last = t.seq;
		x->tel++;
	}
	while (aalr_client_pop_event(&x->cl, &ev) == 0)
		if (ev.kind == AALR_EV_FAULT && !x->first_fault) {
			x->first_fault = ev.code;
			snprintf(x->first_reason, sizeof(x->first_reason), "%s", ev.reason);
		}
}

static bool servo_tick(void *arg, int64_t elapsed_ms)
{
	struct servo_ctx *x = arg;

	service(x);
	return x->tick ? x->tick(x->arg, elapsed_ms) : true;
}

static uint32_t want_arms; /* all_torque()'s: a bit per arm */

static bool all_torque(const struct aalr_abi_status *st)
{
	for (uint32_t i = 0; i < st->n_arms && i < AALR_ABI_MAX_ARMS; i++)
		if ((want_arms & (1u << i)) && !st->arms[i].now.torque_on)
			return false;
	return true;
}

/* The arms of @all still off, or @all when the status cannot be read. */
static uint32_t arms_off(struct servo_ctx *x, uint32_t all)
{
	struct aalr_abi_status st;
	uint32_t off = 0;

	if (aalr_client_status(&x->cl, &st) != 0)
		return all;
	for (uint32_t i = 0; i < st.n_arms && i < AALR_ABI_MAX_ARMS; i++)
		if ((all & (1u << i)) && !st.arms[i].now.torque_on)
			off |= 1u << i;
	return off;
}

static bool rowing(const struct aalr_abi_status *st)
{
	return st->state == AALR_STATE_ROWING;
}

/* Serve until @done or a fault, within @ms: 0, -ECANCELED (a fault or an
 * interrupt), -ETIMEDOUT. */
static int await(struct servo_ctx *x, bool (*done)(const struct aalr_abi_status *), int ms)
{
	int64_t until = now_ns() + (int64_t)ms * 1000000;
	struct aalr_abi_status st;

	for (;;) {
		if (!servo_tick(x, 0))
			return -ECANCELED;
		if (aalr_client_status(&x->cl, &st) == 0) {
			if (st.fault)
				return -ECANCELED;
			if (done(&st))
				return 0;
		}
		if (now_ns() >= until)
			return -ETIMEDOUT;
		sleep_ms(SERVICE_MS);
	}
}

/* TORQUE on for every arm (the driver's no-jump path), then a ROW, and
 * a heat target so that the thermal side switches heaters too. */
static int script(struct servo_ctx *x, uint32_t n_arms, uint32_t n_zones, char *err,
		  size_t errlen)
{
	struct aalr_abi_setpoint sp;
	int ret = 0;

	(void)aalr_client_renew_lease(&x->cl);
	x->last_renew_ns = now_ns();
	/* Every arm in one setpoint: torque on is a Sync Write inside the
	 * step, read back in the next slots, so four at once cost the loop
	 * nothing. A switch whose read-back came late is refused, torque left
	 * off (the no-jump rule): the arms still off are asked again, as a
	 * supervisor would. */
	want_arms = (1u << n_arms) - 1;
	ret = -ETIMEDOUT;
	for (int k = 0; k < TORQUE_TRIES && ret == -ETIMEDOUT; k++) {
		sp = (struct aalr_abi_setpoint){.kind = AALR_SP_TORQUE, .on = 1,
						.arm_mask = arms_off(x, want_arms)};
		if (!sp.arm_mask) { /* on already: the last read-back was late, not lost */
			ret = 0;
			break;
		}
		if (aalr_client_push(&x->cl, &sp) < 0)
			return -EAGAIN;
		ret = await(x, all_torque, TORQUE_MS);
	}
	if (ret == -ETIMEDOUT) {
		snprintf(err, errlen, "servo-sim: torque not on for arms 0x%x, asked %d times, %d s "
			 "each", arms_off(x, want_arms), TORQUE_TRIES, TORQUE_MS / 1000);
		return ret;
	}
	if (ret)
		return ret;
	if (n_zones) {
		sp = (struct aalr_abi_setpoint){.kind = AALR_SP_HEAT, .on = 1,
						.zone_mask = (1u << n_zones) - 1};
		for (uint32_t z = 0; z < n_zones && z < AALR_ABI_MAX_ZONES; z++)
			sp.target_c[z] = JX_SERVO_TARGET_C;
		if (aalr_client_push(&x->cl, &sp) < 0)
			return -EAGAIN;
	}
	sp = (struct aalr_abi_setpoint){.kind = AALR_SP_ROW, .amplitude_deg = JX_SERVO_AMPLITUDE_DEG,
					.freq_hz = JX_SERVO_FREQ_HZ};
	if (aalr_client_push(&x->cl, &sp) < 0)
		return -EAGAIN;
	ret = await(x, rowing, SCRIPT_MS);
	if (ret == -ETIMEDOUT)
		snprintf(err, errlen, "servo-sim: not rowing within %d s of the ROW setpoint",
			 SCRIPT_MS / 1000);
	return ret;
}

/* ---- the window ---- */

/* @b - @a of a histogram into @d (counts allocated by the caller): the
 * window between two snapshots of one task. min and max are exact when the
 * window set them, else the edges of its lowest and highest bins. */
static void snap_diff(const struct aalr_rt_hist_snap *a, const struct aalr_rt_hist_snap *b,
		      struct aalr_rt_hist_snap *d)
{
	int64_t lo = -1, hi = -1;

	for (uint32_t i = 0; i < d->bins && i < a->bins && i < b->bins; i++) {
		d->counts[i] = b->counts[i] - a->counts[i];
		if (d->counts[i]) {
			if (lo < 0)
				lo = i;
			hi = i;
		}
	}
	d->overflow = b->overflow - a->overflow;
	d->samples = b->samples - a->samples;
	d->sum_ns = b->sum_ns - a->sum_ns;
	d->min_ns = b->min_ns < a->min_ns || lo < 0 ? b->min_ns : lo * 1000;
	if (b->max_ns > a->max_ns || d->overflow)
		d->max_ns = b->max_ns;
	else
		d->max_ns = hi < 0 ? 0 : hi * 1000;
}

struct snaps {
	struct aalr_rt_hist_snap wake, step;
	struct aalr_rt_counts counts;
	struct aalr_abi_status st;
	struct sim_truth truth;
	double steal_ms;
	int64_t t_ns;
};

static int snaps_alloc(struct snaps *s, uint32_t bins)
{
	memset(s, 0, sizeof(*s));
	s->wake = (struct aalr_rt_hist_snap){.bins = bins, .counts = calloc(bins, 8)};
	s->step = (struct aalr_rt_hist_snap){.bins = bins, .counts = calloc(bins, 8)};
	return s->wake.counts && s->step.counts ? 0 : -ENOMEM;
}

static void snaps_free(struct snaps *s)
{
	free(s->wake.counts);
	free(s->step.counts);
}

static void take(struct snaps *s, const struct aalr_rt_task *t, const struct servo_ctx *x,
		 struct aalr_status *truth, int cpu)
{
	aalr_rt_task_hist(t, AALR_RT_HIST_WAKE, &s->wake);
	aalr_rt_task_hist(t, AALR_RT_HIST_STEP, &s->step);
	aalr_rt_task_counts(t, &s->counts);
	(void)aalr_client_status(&x->cl, &s->st);
	if (truth)
		(void)aalr_status_read(truth, &s->truth, 0, NULL);
	s->steal_ms = jx_steal_ms(cpu);
	s->t_ns = now_ns();
}

static int cmp_i64(const void *a, const void *b)
{
	int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;

	return x < y ? -1 : x > y;
}

/* @n pairs of one telemetry push and one setpoint pop (empty ring, the
 * usual cycle's) on the controller's own rings, each timed, the record
 * drained again untimed; p50 and p99 into @p50, @p99. The RT task is
 * stopped, so this thread is their producer/consumer now. */
static void ring_pairs(struct rtapp *app, struct servo_ctx *x, uint32_t n, bool timed,
		       double *p50, double *p99)
{
	static int64_t d[RING_PAIRS];
	static struct aalr_abi_setpoint sp[CTRL_MAX_SETPOINTS];
	struct aalr_abi_telemetry rec = {0}, back;

	for (uint32_t i = 0; i < n; i++) {
		int64_t t0 = now_ns();

		rec.seq = i + 1;
		(void)aalr_ring_push(&app->telemetry, &rec, sizeof(rec));
		(void)aalr_ring_pop_n(&app->setpoints, sp, CTRL_MAX_SETPOINTS, sizeof(sp[0]));
		if (timed && i < RING_PAIRS)
			d[i] = now_ns() - t0;
		(void)aalr_client_pop_telemetry(&x->cl, &back);
	}
	if (!timed)
		return;
	n = n < RING_PAIRS ? n : RING_PAIRS;
	qsort(d, n, sizeof(d[0]), cmp_i64);
	*p50 = (double)d[n / 2];
	*p99 = (double)d[(uint64_t)n * 99 / 100];
}

/* The pairs on ring slots not used yet in this run (their pages touched
 * for the first time: what the first lap of the ring costs the cycle),
 * then, after a whole lap more, on slots used before (every later lap). */
static void ring_bench(struct rtapp *app, struct servo_ctx *x, struct jx_servo_figs *f)
{
	int64_t z[1000];

	if (f->telemetry + f->tel_before + RING_PAIRS <= AALR_ABI_TELEMETRY_CAPACITY)
		ring_pairs(app, x, RING_PAIRS, true, &f->ring_cold_p50_ns, &f->ring_cold_p99_ns);
	ring_pairs(app, x, AALR_ABI_TELEMETRY_CAPACITY, false, NULL, NULL);
	ring_pairs(app, x, RING_PAIRS, true, &f->ring_p50_ns, &f->ring_p99_ns);
	for (int i = 0; i < 1000; i++) {
		int64_t t0 = now_ns();

		z[i] = now_ns() - t0; /* the clock read inside each pair's figure */
	}
	qsort(z, 1000, sizeof(z[0]), cmp_i64);
	f->clock_p50_ns = (double)z[500];
}

static int attach_truth(struct aalr_shm **shm, struct aalr_status *st, const char *name)
{
	struct aalr_shm_region_spec spec = {.id = SIM_TRUTH_REGION_ID,
					    .kind = AALR_SHM_KIND_STATUS,
					    .size = aalr_status_footprint(sizeof(struct sim_truth))};
	const struct aalr_shm_config cfg = {.name = name, .regions = &spec, .n_regions = 1};
	char err[200];
	size_t size;
	void *mem;

	if (aalr_shm_attach(shm, &cfg, AALR_SHM_READ_ONLY, err, sizeof(err)) != 0)
		return -1;
	mem = aalr_shm_region(*shm, SIM_TRUTH_REGION_ID, &size);
	if (!mem || aalr_status_attach(st, mem, size, sizeof(struct sim_truth)) != 0) {
		aalr_shm_close(*shm);
		*shm = NULL;
		return -1;
	}
	return 0;
}

static void figures(struct jx_servo_figs *f, const struct jx_servo_env *env,
		    const struct snaps *a, const struct snaps *b, bool have_truth)
{
	struct rtapp_bus_budget bb;
	uint64_t missed = 0;

	f->cycles = b->counts.cycles - a->counts.cycles;
	f->n_arms = env->cfg.n_arms;
	f->baud = env->baud;
	f->blocking = env->blocking;
	f->latency_timer_ms = env->latency_timer_ms;
	f->wire_pacing = env->wire_pacing;
	f->period_us = env->cfg.rt.period_ns / 1000;
	for (uint32_t i = 0; i < env->cfg.n_arms && i < AALR_ABI_MAX_ARMS; i++)
		missed += b->st.arms[i].comm_errors - a->st.arms[i].comm_errors;
	f->missed_replies = missed;
	/* The physical figure as aalr-rt states it at start (rtapp.h). */
	rtapp_bus_budget(&env->cfg, &bb);
	f->phys_bytes = bb.bytes;
	f->phys_us = (double)bb.wire_ns / 1000.0;
	f->budget_us = (double)bb.total_ns / 1000.0;
	f->have_truth = have_truth;
	if (have_truth && f->cycles) {
		f->bus_bytes = (b->truth.bus_rx_bytes - a->truth.bus_rx_bytes) +
			       (b->truth.bus_tx_bytes - a->truth.bus_tx_bytes);
		f->bytes_per_cycle = (double)f->bus_bytes / (double)f->cycles;
		f->wire_us_per_cycle = f->bytes_per_cycle * 10.0 / (double)env->baud * 1e6;
		f->sim_late_steps = b->truth.late_steps - a->truth.late_steps;
	}
}

int jx_servo_run(const struct jitter_opts *o, struct jx_servo_env *env, struct jitter_run *run,
		 struct aalr_rt_report *rep, jx_tick_fn tick, void *arg)
{
	static struct rtapp app;
	static struct servo_ctx x;
	struct aalr_client_where where = {.name = env->shm_name, .transport = AALR_SHM_POSIX};
	struct jx_servo_figs *f = &run->servo;
	struct sim_child sim = {.pid = 0, .out = -1};
	struct aalr_shm *truth_shm = NULL;
	struct aalr_status truth;
	struct aalr_rt_task *task = NULL;
	struct snaps s0, s1;
	struct aalr_abi_status st;
	bool app_open = false, attached = false;
	char err[400] = "";
	int ret;

	memset(f, 0, sizeof(*f));
	memset(&x, 0, sizeof(x));
	x.tick = tick;
	x.arg = arg;
	if (snaps_alloc(&s0, o->hist_us) || snaps_alloc(&s1, o->hist_us)) {
		snaps_free(&s0);
		snaps_free(&s1);
		(void)aalr_cli_fail("cannot allocate the histograms (%u us)", o->hist_us);
		return -ENOMEM;
	}
	/* Below the controller, so that it is the plant that waits. */
	ret = sim_start(&sim, env, rep->degraded ? 0 : (o->priority > 10 ? o->priority - 10 : 1),
			tick, arg, err, sizeof(err));
	if (ret)
		goto out;
	if (attach_truth(&truth_shm, &truth, env->truth_shm) != 0)
		truth_shm = NULL; /* the bytes are then not reported */
	/* A starved simulator can miss bring-up's deadlines (a ping, a
	 * setting's reply): tried again, and said. */
	for (int k = 1; (ret = rtapp_open(&app, &env->cfg, err, sizeof(err))) != 0 && k < TRIES;
	     k++) {
		aalr_cli_progress_end();
		aalr_cli_warn("servo-sim: the controller's bring-up failed (%s); again (%d/%d)", err,
			      k + 1, TRIES);
		if (tick && !tick(arg, 0))
			break;
		sleep_ms(200);
	}
	if (ret)
		goto out;
	app_open = true;
	ret = rtapp_publish(&app, err, sizeof(err));
	if (!ret)
		ret = aalr_rt_task_start(&task, &env->cfg.rt, rtapp_cycle, &app, rep, err,
					 sizeof(err));
	if (ret)
		goto out;
	atomic_store(&app.degraded, rep->degraded);
	ret = aalr_client_attach(&x.cl, &where,
				 AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS | AALR_CLIENT_TELEMETRY,
				 err, sizeof(err));
	if (ret)
		goto out;
	attached = true;
	ret = script(&x, env->cfg.n_arms, env->cfg.n_zones, err, sizeof(err));
	if (ret == -EAGAIN)
		snprintf(err, sizeof(err), "servo-sim: the setpoint ring is full");
	if (ret && ret != -ECANCELED)
		goto out;
	if (ret == 0) {
		/* The measured window: rowing, from here to the end. */
		take(&s0, task, &x, truth_shm ? &truth : NULL, o->cpu);
		f->tel_before = x.tel;
		{
			int64_t t0 = now_ns(), end = t0 + o->duration_ms * 1000000;

			for (int64_t now = t0; now < end; now = now_ns()) {
				int64_t next = now + 100000000 < end ? now + 100000000 : end;
				struct timespec ts = {.tv_sec = next / 1000000000,
						      .tv_nsec = next % 1000000000};

				if (!servo_tick(&x, (now - t0) / 1000000))
					break;
				clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
			}
		}
		take(&s1, task, &x, truth_shm ? &truth : NULL, o->cpu);
		service(&x);
		snap_diff(&s0.wake, &s1.wake, &run->wake);
		snap_diff(&s0.step, &s1.step, &run->step);
		run->overruns = s1.counts.overruns - s0.counts.overruns;
		run->skipped = s1.counts.skipped - s0.counts.skipped;
		run->steal_ms = s1.steal_ms - s0.steal_ms;
		run->avg_us = run->wake.samples ? (double)run->wake.sum_ns /
							  (double)run->wake.samples / 1000.0
						: 0;
		figures(f, env, &s0, &s1, truth_shm != NULL);
	}
	aalr_rt_task_stop(task);
	task = NULL;
	service(&x);
	f->telemetry = x.tel - f->tel_before;
	f->telemetry_gaps = x.tel_gaps;
	if (ret == 0)
		ring_bench(&app, &x, f);
	if (aalr_status_read(&app.status, &st, 0, NULL) == 0) {
		f->telemetry_drops = st.telemetry_drops;
		f->fault = st.fault;
		snprintf(f->state, sizeof(f->state), "%s", aalr_abi_state_name(st.state));
		snprintf(f->fault_reason, sizeof(f->fault_reason), "%s", st.fault_reason);
	}
	if (!f->fault && x.first_fault) {
		f->fault = x.first_fault;
		snprintf(f->fault_reason, sizeof(f->fault_reason), "%s", x.first_reason);
	}
	f->valid = ret == 0;
	if (ret == -ECANCELED && !f->fault) {
		/* interrupted before rowing: nothing measured */
		ret = 0;
		run->wake.samples = 0;
	} else if (ret == -ECANCELED) {
		ret = 0; /* faulted while starting: reported as a fault */
	}
out:
	if (task)
		aalr_rt_task_stop(task);
	if (attached)
		aalr_client_close(&x.cl);
	if (app_open)
		rtapp_close(&app);
	if (truth_shm)
		aalr_shm_close(truth_shm);
	sim_stop(&sim);
	snaps_free(&s0);
	snaps_free(&s1);
	if (ret) {
		aalr_cli_progress_end();
		(void)aalr_cli_fail("%s", err[0] ? err : strerror(-ret));
	}
	return ret;
}

/* ---- what it prints ---- */

void jx_print_servo(FILE *out, const struct jitter_run *r)
{
	const struct jx_servo_figs *f = &r->servo;

	if (f->valid) {
		fprintf(out, "  servo-sim: %s bus at %" PRIu32 " bit/s%s, latency timer %" PRIu32
			" ms, %" PRId64 " us period, %" PRIu32 " servo(s): %" PRIu64 " cycles",
			f->blocking ? "blocking" : "split", f->baud,
			f->wire_pacing ? " (wire paced)" : " (NOT wire paced)", f->latency_timer_ms,
			f->period_us, f->n_arms, f->cycles);
		if (f->have_truth)
			fprintf(out, ", %.1f B/cycle on the wire = %.0f us (one Sync Read + Sync "
				"Write: %.0f B = %.0f us, x%.2f)", f->bytes_per_cycle,
				f->wire_us_per_cycle, f->phys_bytes, f->phys_us,
				f->bytes_per_cycle / f->phys_bytes);
		fprintf(out, "; with return delays and the latency timer %.0f us of the %" PRId64
			" us period; replies missed %" PRIu64 "; plant late steps %" PRIu64 "\n",
			f->budget_us, f->period_us, f->missed_replies, f->sim_late_steps);
		fprintf(out, "  servo-sim: telemetry %" PRIu64 " records drained, %" PRIu64
			" gaps, %" PRIu64 " dropped; telemetry push + setpoint pop p50/p99 %.0f/%.0f ns, "
			"on ring pages not touched yet %.0f/%.0f ns (one clock read %.0f ns included)\n",
			f->telemetry, f->telemetry_gaps, f->telemetry_drops, f->ring_p50_ns,
			f->ring_p99_ns, f->ring_cold_p50_ns, f->ring_cold_p99_ns, f->clock_p50_ns);
	}
	if (f->fault)
		fprintf(out, "  servo-sim: CONTROLLER FAULTED: %s (%s), state %s\n",
			aalr_abi_fault_name(f->fault), f->fault_reason, f->state);
	else
		fprintf(out, "  servo-sim: controller state %s, no fault\n",
			f->state[0] ? f->state : "?");
	fflush(out);
}

static double ratio(double a, double b)
{
	return a / b;
}

void jx_print_servo_compare(FILE *out, const struct jitter_run *runs, unsigned n, bool compare)
{
	/* The servo-sim runs that measured a rowing window, and no other:
	 * a run that faulted before it has no samples, not a latency of 0. */
	static struct jitter_run ok[64];
	unsigned k = 0;

	for (unsigned i = 0; i < n && k < 64; i++)
		if (strcmp(runs[i].impl, "servo-sim") == 0 && runs[i].servo.valid &&
		    runs[i].wake.samples)
			ok[k++] = runs[i];
	double s99 = jx_median_q_us(ok, k, "servo-sim", 0.99);
	double s999 = jx_median_q_us(ok, k, "servo-sim", 0.999);
	double b99 = jx_median_q_us(runs, n, "aalr", 0.99);
	double b999 = jx_median_q_us(runs, n, "aalr", 0.999);
	double c99 = jx_median_q_us(runs, n, "cyclictest", 0.99);
	double c999 = jx_median_q_us(runs, n, "cyclictest", 0.999);

	fprintf(out, "\nservo-sim medians over %u of %u rounds  servo-sim   bare aalr   ratio%s\n", k,
		n ? runs[n - 1].round : 0, compare ? "   cyclictest   ratio  budget" : "");
	fprintf(out, "  p99 wake latency (us)      %8.1f    %8.1f   %5.2f", s99, b99,
		ratio(s99, b99));
	if (compare)
		fprintf(out, "    %8.1f   %5.2f   %4.2f", c99, ratio(s99, c99), JX_BUDGET_P99);
	fprintf(out, "\n  p99.9 wake latency (us)    %8.1f    %8.1f   %5.2f", s999, b999,
		ratio(s999, b999));
	if (compare)
		fprintf(out, "    %8.1f   %5.2f   %4.2f", c999, ratio(s999, c999), JX_BUDGET_P999);
	fprintf(out, "\n  (reported, not judged: --verify judges the bare task)\n");
	fflush(out);
}

void jx_json_servo(FILE *f, const struct jitter_run *r)
{
	const struct jx_servo_figs *s = &r->servo;

	fprintf(f, ", \"servo_sim\": {\"measured\": %s, \"bus_mode\": \"%s\", \"baud\": %" PRIu32
		", \"wire_pacing\": %s, \"latency_timer_ms\": %" PRIu32 ", \"period_us\": %" PRId64
		", \"servos\": %" PRIu32 ", \"cycles\": %" PRIu64,
		s->valid ? "true" : "false", s->blocking ? "blocking" : "split", s->baud,
		s->wire_pacing ? "true" : "false", s->latency_timer_ms, s->period_us, s->n_arms,
		s->cycles);
	if (s->have_truth && s->cycles)
		fprintf(f, ", \"bus_bytes\": %" PRIu64 ", \"bytes_per_cycle\": %.2f, "
			"\"wire_us_per_cycle\": %.1f", s->bus_bytes, s->bytes_per_cycle,
			s->wire_us_per_cycle);
	else
		fprintf(f, ", \"bus_bytes\": null, \"bytes_per_cycle\": null, "
			"\"wire_us_per_cycle\": null");
	fprintf(f, ", \"physical_bytes_per_cycle\": %.0f, \"physical_us_per_cycle\": %.1f, "
		"\"budget_us_per_cycle\": %.1f, "
		"\"missed_replies\": %" PRIu64 ", \"sim_late_steps\": %" PRIu64
		", \"telemetry_records\": %" PRIu64 ", \"telemetry_gaps\": %" PRIu64
		", \"telemetry_drops\": %" PRIu64 ", \"ring_pair_p50_ns\": %.0f, "
		"\"ring_pair_p99_ns\": %.0f, \"ring_pair_cold_p50_ns\": %.0f, "
		"\"ring_pair_cold_p99_ns\": %.0f, \"clock_read_ns\": %.0f, \"state\": \"%s\", "
		"\"fault\": {\"code\": \"%s\", \"code_num\": %" PRIu32 ", \"reason\": \"",
		s->phys_bytes, s->phys_us, s->budget_us, s->missed_replies, s->sim_late_steps, s->telemetry,
		s->telemetry_gaps, s->telemetry_drops, s->ring_p50_ns, s->ring_p99_ns,
		s->ring_cold_p50_ns, s->ring_cold_p99_ns, s->clock_p50_ns,
		s->state, aalr_abi_fault_name(s->fault), s->fault);
	for (const char *c = s->fault_reason; *c; c++)
		if (*c == '"' || *c == '\\')
			fprintf(f, "\\%c", *c);
		else if ((unsigned char)*c >= 0x20)
			fputc(*c, f);
	fprintf(f, "\"}}");
}

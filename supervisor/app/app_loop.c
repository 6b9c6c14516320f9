/* SPDX-License-Identifier: MIT */
/* aalr-supervisor's loop: one epoll set (the tick, the script's socket,
 * the run log's completions, the signals), one thread. */
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <libgen.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"
#include "aalr_time.h"
#include "app_internal.h"

#define SCRIPT_MAX_BYTES (1024 * 1024)

enum { TAG_TICK = 1, TAG_SIGNAL = 2, TAG_SCRIPT = 3, TAG_LOG = 4, TAG_SOCK = 5 };

void sup_app__say(struct sup_app *a, const char *what, const char *fmt, ...)
{
	struct timespec ts;
	struct tm tm;
	char when[32], text[1024];
	size_t n;
	va_list ap;

	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	strftime(when, sizeof(when), "%Y-%m-%dT%H:%M:%S", &tm);
	n = (size_t)snprintf(text, sizeof(text), "%s: ", what);
	va_start(ap, fmt);
	if (n < sizeof(text))
		(void)vsnprintf(text + n, sizeof(text) - n, fmt, ap);
	va_end(ap);
	printf("%s.%03ldZ %s\n", when, ts.tv_nsec / 1000000, text);
	fflush(stdout);
	/* the line is printed in any case; a note the log has no room for is
	 * counted there (lines_lost) */
	if (a && a->log)
		(void)sup_log_note(a->log, aalr_mono_ns(), text);
	if (a)
		sup_app__rpc_line(a, text);
}

/* The client numbers what it pushes; the machine numbers the ring (its
 * ACCEPTED waits name its seq): the client pushes the machine's seq. */
static int push(struct sup_app *a, struct aalr_abi_setpoint *sp)
{
	uint64_t seq = sp->seq;
	int64_t r;

	a->cl.seq = seq - 1;
	r = aalr_client_push(&a->cl, sp);
	if (r != (int64_t)seq) {
		a->counts.setpoints_lost++;
		sup_app__say(a, "rt", "setpoint %" PRIu64 " (kind %" PRIu32 ") not pushed: %s", seq,
			     sp->kind, strerror(r < 0 ? (int)-r : EPROTO));
		return r < 0 ? (int)r : -EPROTO;
	}
	a->counts.setpoints++;
	return 0;
}

int sup_app__push_own(struct sup_app *a, struct aalr_abi_setpoint *sp)
{
	sp->seq = modes_take_seq(&a->m);
	return push(a, sp);
}

void sup_app__handle_out(struct sup_app *a)
{
	struct modes_out *o = &a->out;

	for (uint32_t i = 0; i < o->n_setpoints; i++)
		(void)push(a, &o->sp[i]);
	for (uint32_t i = 0; i < o->n_logs; i++)
		sup_app__say(a, "mode", "%s", o->log[i]);
	if (o->logs_dropped)
		sup_app__say(a, "mode", "%" PRIu32 " more line(s) dropped", o->logs_dropped);
	if (o->probe_wanted)
		sup_app__probe_want(a, SUP_APP__PROBE_MODES);
	o->n_setpoints = o->n_logs = o->logs_dropped = 0;
	o->probe_wanted = false;
}

static void note_event(struct sup_app *a, const struct aalr_abi_event *ev)
{
	if (ev->kind == AALR_EV_FAULT)
		a->fault_t[a->n_fault_t++ % SUP_APP__FAULT_TIMES] = ev->t_mono_ns;
	if (ev->kind == AALR_EV_REJECTED)
		sup_app__say(a, "rt", "setpoint %" PRIu64 " refused: %.24s: %.96s", ev->ref_seq,
			     ev->field, ev->reason);
}

static void tick(struct sup_app *a)
{
	struct aalr_abi_event ev;
	int64_t now = aalr_mono_ns();

	a->counts.ticks++;
	if (aalr_client_renew_lease(&a->cl) == 0)
		a->counts.renewals++;
	if (aalr_client_status(&a->cl, &a->st) == 0 && a->st.abi_version == AALR_ABI_VERSION) {
		a->have_status = true;
		a->counts.statuses++;
		sup_app_heat_medium(&a->heat, a->st.medium, NAN);
		(void)modes_status(&a->m, &a->st, now, &a->out);
	} else {
		(void)modes_request(&a->m, MODES_IN_TICK, now, &a->out);
	}
	sup_app__handle_out(a);
	for (uint32_t n = 0; n < AALR_ABI_EVENT_CAPACITY && aalr_client_pop_event(&a->cl, &ev) == 0;
	     n++) {
		a->counts.events++;
		note_event(a, &ev);
		(void)modes_rt_event(&a->m, &ev, aalr_mono_ns(), &a->out);
		if (a->log)
			(void)sup_log_event(a->log, &ev); /* no room: counted in lines_lost */
		sup_app__rpc_event(a, &ev);
		sup_app__handle_out(a);
	}
	sup_app__probe_tick(a);
	sup_app__drain(a);
	sup_app__rpc_tick(a);
}

static int watch(struct sup_app *a, int fd, uint64_t tag)
{
	struct epoll_event e = {.events = EPOLLIN, .data.u64 = tag};

	return epoll_ctl(a->epfd, EPOLL_CTL_ADD, fd, &e) == 0 ? 0 : -errno;
}

static void attach_truth(struct sup_app *a)
{
	const struct aalr_shm_region_spec spec = {
		.id = SIM_TRUTH_REGION_ID, .kind = AALR_SHM_KIND_STATUS,
		.size = aalr_status_footprint(sizeof(struct sim_truth)),
	};
	const struct aalr_shm_config cfg = {.name = a->cfg.conf.supervisor.truth_shm,
					    .regions = &spec, .n_regions = 1};
	char err[256];
	size_t size;
	void *mem;

	a->truth_speed_mps = NAN;
	if (!cfg.name[0] || aalr_shm_attach(&a->truth_shm, &cfg, AALR_SHM_READ_ONLY, err,
					    sizeof(err)) != 0)
		return;
	mem = aalr_shm_region(a->truth_shm, SIM_TRUTH_REGION_ID, &size);
	a->have_truth = mem && aalr_status_attach(&a->truth, mem, size, sizeof(struct sim_truth)) == 0;
}

static int attach(struct sup_app *a, char *err, size_t errlen)
{
	const struct aalr_conf_shm *s = &a->cfg.conf.shm;
	struct aalr_client_where w = {
		.name = s->name,
		.transport = s->transport == AALR_CONF_SHM_SEALED ? AALR_SHM_SEALED : AALR_SHM_POSIX,
		.socket_path = s->socket,
	};
	char why[256] = "";
	int rc = aalr_client_attach(&a->cl, &w,
				    AALR_CLIENT_SETPOINTS | AALR_CLIENT_EVENTS |
					    AALR_CLIENT_TELEMETRY,
				    why, sizeof(why));

	if (rc == -ENOENT)
		return aalr_fail(err, errlen, rc, "aalr-rt is not running (no segment %s)", s->name);
	if (rc == -ESTALE)
		return aalr_fail(err, errlen, rc, "aalr-rt is not running (segment %s is stale: %s)",
				 s->name, why);
	if (rc)
		return aalr_fail(err, errlen, rc, "segment %s: %s", s->name, why);
	a->attached = true;
	return 0;
}

static int setup_fds(struct sup_app *a, char *err, size_t errlen)
{
	struct itimerspec its = {
		.it_interval = {a->tick_ns / 1000000000, a->tick_ns % 1000000000},
		.it_value = {a->tick_ns / 1000000000, a->tick_ns % 1000000000},
	};
	sigset_t ss;

	sigemptyset(&ss);
	sigaddset(&ss, SIGTERM);
	sigaddset(&ss, SIGINT);
	if (sigprocmask(SIG_BLOCK, &ss, NULL) != 0)
		return aalr_fail(err, errlen, -errno, "sigprocmask: %s", strerror(errno));
	a->sfd = signalfd(-1, &ss, SFD_CLOEXEC | SFD_NONBLOCK);
	a->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
	a->epfd = epoll_create1(EPOLL_CLOEXEC);
	if (a->sfd < 0 || a->tfd < 0 || a->epfd < 0)
		return aalr_fail(err, errlen, -errno, "signalfd/timerfd/epoll: %s", strerror(errno));
	if (timerfd_settime(a->tfd, 0, &its, NULL) != 0 || watch(a, a->tfd, TAG_TICK) != 0 ||
	    watch(a, a->sfd, TAG_SIGNAL) != 0)
		return aalr_fail(err, errlen, -errno, "timerfd/epoll: %s", strerror(errno));
	return 0;
}

/* The preemption model as this machine's kernel says it (RT runs on the
 * same kernel; its own report is not in the status block). */
static const char *preemption(const struct utsname *u)
{
	char rt[4] = "";
	FILE *f = fopen("/sys/kernel/realtime", "r");

	if (f) {
		if (!fgets(rt, sizeof(rt), f))
			rt[0] = '\0';
		fclose(f);
	}
	return sup_app_preemption_model(u->version, rt[0] == '1');
}

/* The run log: RT's facts from its status block (the first one is written
 * before anyone can attach, so a reader only waits out a torn read). */
static void open_log(struct sup_app *a)
{
	const struct aalr_conf *c = &a->cfg.conf;
	struct aalr_abi_status st;
	struct aalr_shm_info info;
	struct sup_app_rt_thread th;
	bool have_th;
	struct utsname u;
	char err[256];
	int rc = -EAGAIN;

	for (int i = 0; i < 1000 && rc == -EAGAIN; i++)
		rc = aalr_client_status(&a->cl, &st);
	if (rc != 0)
		memset(&st, 0, sizeof(st));
	if (uname(&u) != 0)
		memset(&u, 0, sizeof(u));
	/* the segment's creator is aalr-rt; its RT thread as the kernel has it */
	aalr_shm_info(a->cl.shm, &info);
	have_th = sup_app_rt_thread_find(info.creator_pid, &th) == 0;
	const struct sup_log_config lc = {
		.runs_dir = a->runs_dir,
		.name = a->cfg.name && a->cfg.name[0] ? a->cfg.name : NULL,
		.n_arms = c->n_arms,
		.n_zones = c->n_zones,
		.config_text = a->cfg.config_text,
		.backend = SUP_LOG_BACKEND_AUTO,
		.rt = {
			.policy = have_th ? th.policy : NULL,
			.priority = have_th ? th.priority : -1,
			.affinity = have_th && th.affinity[0] ? th.affinity : NULL,
			.tid = have_th ? th.tid : 0,
			.cpu = have_th ? th.cpu : -1,
			.kernel = u.release[0] ? u.release : NULL,
			.preemption = preemption(&u),
			.degraded = st.degraded != 0,
			.period_ns = st.period_ns,
			.instance = st.started_mono_ns,
		},
	};

	rc = sup_log_open(&a->log, &lc, &a->cl.telemetry, err, sizeof(err));
	if (rc) {
		a->log = NULL;
		a->counts.log_stops++;
		sup_app__say(a, "log", "not opened: %s; running without a run log", err);
		return;
	}
	sup_log_set_observer(a->log, sup_app__take, a);
}

/* A relative runs_dir is the supervisor's working directory's, which no
 * client shares: it is fixed here, once, against this process's. */
static int runs_dir_abs(struct sup_app *a, char *err, size_t errlen)
{
	const char *d = a->cfg.conf.supervisor.runs_dir[0] ? a->cfg.conf.supervisor.runs_dir
							    : "runs";
	char cwd[PATH_MAX];
	int n;

	if (d[0] == '/')
		n = snprintf(a->runs_dir, sizeof(a->runs_dir), "%s", d);
	else if (!getcwd(cwd, sizeof(cwd)))
		return aalr_fail(err, errlen, -errno, "runs_dir %s: the working directory: %s", d,
				 strerror(errno));
	else
		n = snprintf(a->runs_dir, sizeof(a->runs_dir), "%s/%s",
			     strcmp(cwd, "/") == 0 ? "" : cwd, d);
	if (n < 0 || (size_t)n >= sizeof(a->runs_dir))
		return aalr_fail(err, errlen, -ENAMETOOLONG, "runs_dir %s: path too long", d);
	return 0;
}

int sup_app_open(struct sup_app **out, const struct sup_app_config *cfg, char *err,
		 size_t errlen)
{
	struct sup_app *a = calloc(1, sizeof(*a));
	int rc;

	if (!a)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	a->cfg = *cfg;
	a->epfd = a->tfd = a->sfd = -1;
	a->script_mode = -1;
	a->tick_ns = (int64_t)llround(1e9 / cfg->conf.supervisor.tick_hz);
	rc = runs_dir_abs(a, err, errlen);
	if (rc)
		goto err_free;
	a->hist = calloc(SUP_APP_HISTORY, sizeof(*a->hist));
	if (!a->hist) {
		rc = aalr_fail(err, errlen, -ENOMEM, "out of memory");
		goto err_free;
	}
	rc = modes_init(&a->m, &cfg->modes, aalr_mono_ns(), err, errlen);
	if (rc)
		goto err_free;
	rc = attach(a, err, errlen);
	if (rc)
		goto err_free;
	attach_truth(a);
	aalr_seq_reset_any(&a->seq);
	sup_app_model_init(&a->model, &a->cfg.conf);
	sup_app_heat_init(&a->heat);
	rc = setup_fds(a, err, errlen);
	if (rc)
		goto err_free;
	if (!cfg->no_log) {
		open_log(a);
		if (a->log && watch(a, sup_log_fd(a->log), TAG_LOG) != 0) {
			rc = aalr_fail(err, errlen, -errno, "epoll: %s", strerror(errno));
			goto err_free;
		}
	}
	rc = sup_app__rpc_open(a, err, errlen);
	if (rc)
		goto err_free;
	if (a->sock && watch(a, sup_sock_fd(a->sock), TAG_SOCK) != 0) {
		rc = aalr_fail(err, errlen, -errno, "epoll: %s", strerror(errno));
		goto err_free;
	}
	*out = a;
	return 0;
err_free:
	sup_app_close(a);
	return rc;
}

static int read_script(const char *path, char **text, size_t *len, char *err, size_t errlen)
{
	FILE *f = fopen(path, "rb");
	char *buf;
	size_t n;

	if (!f)
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	buf = malloc(SCRIPT_MAX_BYTES + 1);
	if (!buf) {
		fclose(f);
		return aalr_fail(err, errlen, -ENOMEM, "%s: out of memory", path);
	}
	n = fread(buf, 1, SCRIPT_MAX_BYTES + 1, f);
	if (ferror(f) || n > SCRIPT_MAX_BYTES) {
		fclose(f);
		free(buf);
		return aalr_fail(err, errlen, n > SCRIPT_MAX_BYTES ? -EFBIG : -EIO,
				 "%s: %s", path, n > SCRIPT_MAX_BYTES ? "larger than 1 MiB"
								      : "read error");
	}
	fclose(f);
	buf[n] = '\0'; /* the run log keeps it as a string */
	*text = buf;
	*len = n;
	return 0;
}

/* The script's own folder; one that cannot open leaves the logger
 * stopped (said once by the drain), the run goes on. */
static void begin_run(struct sup_app *a, const char *name, const char *text)
{
	char err[256];

	if (!a->log)
		return;
	sup_app__drain(a);
	sup_app__log_fold(a);
	if (sup_log_begin_run(a->log, name, text, err, sizeof(err)) != 0)
		sup_app__say(a, "log", "the run's folder: %s", err);
}

int sup_app__run_text(struct sup_app *a, const char *name, const char *text, size_t len,
		      char *err, size_t errlen)
{
	struct sup_script_host h;
	int rc;

	if (a->script)
		return aalr_fail(err, errlen, -EBUSY, "a script runs already");
	sup_app__host(a, &h);
	rc = sup_script_start(&a->script, name, text, len, &h, &a->cfg.script, err, errlen);
	if (rc)
		return rc;
	rc = watch(a, sup_script_fd(a->script), TAG_SCRIPT);
	if (rc) {
		sup_script_free(a->script);
		a->script = NULL;
		return aalr_fail(err, errlen, rc, "epoll: %s", strerror(-rc));
	}
	begin_run(a, name, text);
	sup_app__say(a, "script", "started %s", name);
	return 0;
}

int sup_app_run_script(struct sup_app *a, const char *path, char *err, size_t errlen)
{
	char name[256], *text = NULL;
	size_t len = 0;
	int rc;

	if (a->script)
		return aalr_fail(err, errlen, -EBUSY, "a script runs already");
	rc = read_script(path, &text, &len, err, errlen);
	if (rc)
		return rc;
	snprintf(name, sizeof(name), "%s", path);
	rc = sup_app__run_text(a, basename(name), text, len, err, errlen);
	free(text);
	return rc;
}

void sup_app__script_end(struct sup_app *a)
{
	const struct sup_script_result *r = sup_script_result(a->script);
	bool aborted = r->state == SUP_SCRIPT_ABORTED;

	a->sweep_on = false;
	char err[256];

	sup_app__say(a, "script", "%s: %" PRIu32 " trial(s), %" PRIu32 " request(s)%s%s",
		     aborted ? "aborted" : "done", r->trials, r->requests, aborted ? ": " : "",
		     aborted ? r->reason : "");
	if (a->log) {
		sup_app__drain(a); /* the run's last records into its folder */
		sup_app__log_fold(a);
		if (sup_log_end_run(a->log, aborted ? "aborted" : "ok", aborted ? r->reason : NULL,
				    err, sizeof(err)) != 0)
			sup_app__say(a, "log", "the run's end: %s", err);
	}
	(void)epoll_ctl(a->epfd, EPOLL_CTL_DEL, sup_script_fd(a->script), NULL);
	sup_script_free(a->script);
	a->script = NULL;
	a->script_mode = -1;
	if (a->cfg.exit_after_run) {
		a->exit_code = aborted ? 1 : 0;
		a->stop = true;
	}
}

static void script_step(struct sup_app *a)
{
	if (a->script && sup_script_step(a->script) == 0)
		sup_app__script_end(a);
}

static void on_signal(struct sup_app *a)
{
	struct signalfd_siginfo si;

	while (read(a->sfd, &si, sizeof(si)) == (ssize_t)sizeof(si)) {
		sup_app__say(a, "supervisor", "signal %s: stopping", strsignal((int)si.ssi_signo));
		if (a->script) {
			(void)sup_script_abort(a->script, "the supervisor was stopped");
			sup_app__script_end(a);
		}
		a->exit_code = 0; /* a stop asked for, not a failed run */
		a->stop = true;
	}
}

void sup_app_ready(struct sup_app *a)
{
	if (a->ready)
		return;
	tick(a);
	a->ready = true;
	printf("aalr-supervisor: ready: shm %s, lease renewed, pid %d\n", a->cfg.conf.shm.name,
	       (int)getpid());
	fflush(stdout);
}

int sup_app_loop(struct sup_app *a)
{
	struct epoll_event ev[8];
	uint64_t expirations;

	sup_app_ready(a);
	while (!a->stop) {
		int n = epoll_wait(a->epfd, ev, 8, -1);

		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0)
			return -errno;
		for (int i = 0; i < n && !a->stop; i++) {
			switch (ev[i].data.u64) {
			case TAG_TICK:
				if (read(a->tfd, &expirations, sizeof(expirations)) > 0) {
					tick(a);
					script_step(a);
				}
				break;
			case TAG_SCRIPT: script_step(a); break;
			case TAG_LOG: sup_app__drain(a); break;
			case TAG_SOCK: (void)sup_sock_service(a->sock, 0); break;
			case TAG_SIGNAL: on_signal(a); break;
			}
		}
	}
	sup_app__say(a, "supervisor",
		     "stopped: %" PRIu64 " tick(s), %" PRIu64 " lease renewal(s), telemetry %" PRIu64
		     " received, %" PRIu64 " lost in %" PRIu64 " gap(s), %" PRIu64
		     " stale; %" PRIu64 " setpoint(s) pushed, %" PRIu64 " not; %" PRIu64
		     " trial(s); log %s: %" PRIu64 " row(s) written, %" PRIu64 " lost, %" PRIu64
		     " line(s) lost",
		     a->counts.ticks, a->counts.renewals, a->counts.telemetry,
		     a->counts.telemetry_lost, a->counts.telemetry_gaps, a->counts.telemetry_stale,
		     a->counts.setpoints, a->counts.setpoints_lost, a->counts.trials,
		     a->log ? "on" : "off", a->counts.log_written, a->counts.log_lost,
		     a->counts.log_lines_lost);
	return a->exit_code;
}

void sup_app_counts(const struct sup_app *a, struct sup_app_counts *out)
{
	*out = a->counts;
}

void sup_app_close(struct sup_app *a)
{
	if (!a)
		return;
	sup_sock_close(a->sock);
	a->sock = NULL;
	sup_script_free(a->script);
	/* before the detach: it drains the ring, and hands records to us */
	sup_log_close(a->log);
	a->log = NULL;
	if (a->epfd >= 0)
		close(a->epfd);
	if (a->tfd >= 0)
		close(a->tfd);
	if (a->sfd >= 0)
		close(a->sfd);
	aalr_shm_close(a->truth_shm);
	if (a->attached)
		aalr_client_close(&a->cl);
	free(a->hist);
	free(a);
}

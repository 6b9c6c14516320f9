/* SPDX-License-Identifier: MIT */
/*
 * Experiment scripts: a sandboxed Lua 5.4 interpreter and the script API
 * (issue 15). The robot sits behind struct sup_script_host, a table of
 * callbacks the supervisor implements (tests implement a fake one).
 *
 * Where the script runs, and why: in a child process (fork) that talks to
 * the parent over a SOCK_SEQPACKET socketpair. Each API call is one request
 * and one response; the parent carries them out with the host callbacks.
 * A C function of the Lua library (string.find on a pathological pattern)
 * never returns to the instruction-count hook, so only something outside
 * the interpreter can stop it, and a thread cannot be stopped safely (no
 * pthread_cancel point in the matcher; killing it would leave the heap and
 * its locks in whatever state it had). A process can be SIGKILLed at any
 * instant and takes its heap with it; the parent's loop, the RT lease and
 * the logger never wait on the script. The child dies with the parent
 * (PR_SET_PDEATHSIG), so a supervisor that is restarted never finds, and
 * never resumes, a script of its previous life.
 *
 * Limits (struct sup_script_config), each ending the run with a reason:
 *  - memory: the child's lua_Alloc refuses beyond mem_max_bytes;
 *  - instructions: a count hook, over the whole run; not catchable by
 *    pcall (the child reports and exits from the hook);
 *  - wall time: the real time the script spends computing, that is outside
 *    the API calls (a wait(30) costs none of it), summed over the run; the
 *    parent SIGKILLs the child when it is used up.
 * The sandbox: base (without dofile, loadfile, print, collectgarbage; load
 * takes text chunks only), string (without string.dump), table, math. No
 * os, io, package/require, debug, coroutine, utf8.
 *
 * Errors read "SCRIPT:LINE: message", SCRIPT being the name given to
 * sup_script_start(). Any end other than success (a Lua error, a limit, an
 * abort, a child that died, a host that refused and the script did not
 * catch it) calls host->on_abort(reason) exactly once, and the result is
 * marked aborted with that reason.
 *
 * Threads: a struct sup_script belongs to the thread that started it. The
 * host's callbacks run in that thread, inside sup_script_step(). The child
 * is forked without exec and runs only Lua and this library: start scripts
 * from a process whose other threads (if any) hold no lock the child needs
 * (glibc's malloc is reset across fork; the supervisor has one loop).
 */
#ifndef SUP_SCRIPT_H
#define SUP_SCRIPT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SUP_SCRIPT_MAX_ZONES 4u
#define SUP_SCRIPT_LABEL_LEN 64u   /* mark() and trial labels, with the NUL */
#define SUP_SCRIPT_TEXT_LEN 512u   /* log() text, with the NUL (longer is cut) */
#define SUP_SCRIPT_REASON_LEN 256u
/* The longest wait(), rest(), settle or measure: a day. */
#define SUP_SCRIPT_MAX_WAIT_S 86400.0
/* The largest sweep (trials), and the longest list of one parameter. */
#define SUP_SCRIPT_MAX_TRIALS 100000u
#define SUP_SCRIPT_MAX_LIST 64u
#define SUP_SCRIPT_MAX_REPS 1000u

enum sup_script_mode {
	SUP_SCRIPT_AERIAL = 0,
	SUP_SCRIPT_AQUATIC = 1,
};

/* The widest stroke any plan takes (rt/ctl/stroke.h's, which this layer
 * may not include); the robot's envelope is narrower and its host checks
 * that (aalr-supervisor: the config's [envelope]). */
#define SUP_SCRIPT_MAX_AMPLITUDE_DEG 180.0
#define SUP_SCRIPT_MAX_FREQ_HZ 5.0

/* row{}: the stroke (rt/ctl/stroke.h's meaning, centre 0; the ranges
 * above). */
struct sup_script_row {
	double amplitude_deg; /* peak to peak */
	double freq_hz;
	double accel_dps2;    /* 0: constant speed within each stroke */
	double offset_deg;    /* power/recovery asymmetry */
};

/* sample(): the latest status. Unknown numbers are NaN. */
struct sup_script_sample {
	int64_t t_ns;          /* the host's clock */
	uint64_t seq;          /* telemetry sequence number */
	char mode[16];         /* "aerial", "to_aquatic", ..., as the host names it */
	bool rowing;
	uint32_t fault;        /* 0 none */
	double angle_deg;      /* the arms' stroke angle */
	double speed_mm_s;     /* ground truth when a simulator runs, else NaN */
	uint32_t n_zones;      /* <= SUP_SCRIPT_MAX_ZONES */
	double temp_c[SUP_SCRIPT_MAX_ZONES];
};

/* One trial's record: what the script set and measured, then what the host
 * adds over the telemetry range [seq_first, seq_last]. */
struct sup_script_trial {
	uint32_t index;        /* 0, 1, ... within the run */
	char label[SUP_SCRIPT_LABEL_LEN];
	struct sup_script_row p;
	double settle_s;
	double measure_s;
	int64_t start_ns;      /* the measurement's span, host clock */
	int64_t end_ns;
	uint64_t seq_first;
	uint64_t seq_last;
	uint32_t sweep_k;      /* a sweep's trial: 1 .. sweep_n; 0 for trial{} */
	uint32_t sweep_n;      /* the sweep's trials; 0 for trial{} */
	double sweep_left_s;   /* a sweep's: the script's own seconds left after this
				* trial (as struct sup_script_progress counts them); 0 */
	/* filled by host->trial() */
	double speed_truth_mm_s; /* mean, simulator ground truth; NaN none */
	double speed_pred_mm_s;  /* the plant model on the measured angle trace; NaN none */
	uint32_t n_zones;
	double temp_c[SUP_SCRIPT_MAX_ZONES]; /* means */
	uint32_t faults;         /* fault events within the span */
};

/* A sweep's progress, said before each of its trials and once at its end. */
struct sup_script_progress {
	uint32_t done;         /* trials of the sweep finished */
	uint32_t total;        /* trials in the sweep, >= 1; done == total: over */
	double left_s;         /* the script's own time left in the sweep (rests,
				* settles, measures; a row's ramp not counted), >= 0 */
	char label[SUP_SCRIPT_LABEL_LEN]; /* the trial starting; "" at the end */
};

/*
 * The robot. Every callback returns at once (the parent's loop must not
 * block); the ones that take time are a begin and a poll. Return values are
 * 0 or -errno unless said; a -errno becomes a Lua error in the script
 * ("SCRIPT:LINE: row: the robot refused: <strerror>"). Arguments arrive
 * checked (ranges as in the API), text NUL-terminated.
 */
struct sup_script_host {
	void *ctx;
	/* CLOCK_MONOTONIC in ns, or a test's fast clock: wait() and the trial
	 * times run on it. */
	int64_t (*now_ns)(void *ctx);
	/* Start a transition; poll: 1 done, 0 still going, -errno failed. */
	int (*mode_begin)(void *ctx, enum sup_script_mode m);
	int (*mode_poll)(void *ctx);
	/* Row with @r (starts, or changes at the next stroke boundary). */
	int (*row)(void *ctx, const struct sup_script_row *r);
	/* Stop rowing at the end of the current stroke. */
	int (*stop)(void *ctx);
	/* Target @target_c in the zones of @zone_mask (bit i = zone i + 1). */
	int (*heat)(void *ctx, uint32_t zone_mask, double target_c);
	/* The stiffness probe; poll: 1 done (*k_nm_rad, *rigid set), 0 going, -errno. */
	int (*probe_begin)(void *ctx);
	int (*probe_poll)(void *ctx, double *k_nm_rad, bool *rigid);
	int (*sample)(void *ctx, struct sup_script_sample *out);
	int (*mark)(void *ctx, const char *label);
	int (*log)(void *ctx, const char *text);
	/* Fill @t's host fields over its telemetry range and record it. */
	int (*trial)(void *ctx, struct sup_script_trial *t);
	/* A sweep's progress (may be NULL: then it is only checked). */
	int (*progress)(void *ctx, const struct sup_script_progress *p);
	/* The script-abort safe state: stop at a stroke end, heat held or off
	 * per the supervisor's config. Called once per aborted run. */
	void (*on_abort)(void *ctx, const char *reason);
};

struct sup_script_config {
	size_t mem_max_bytes;      /* the interpreter's heap */
	uint64_t max_instructions; /* Lua VM instructions over the run */
	double wall_max_s;         /* the script's own computing time over the run */
	int poll_ms;               /* sup_script_run()'s period while a robot call is pending */
	double heat_max_c;         /* heat()'s highest target */
};

enum sup_script_state {
	SUP_SCRIPT_RUNNING = 0,
	SUP_SCRIPT_DONE,           /* the script returned */
	SUP_SCRIPT_ABORTED,        /* failed or stopped: reason says why */
};

struct sup_script_result {
	enum sup_script_state state;
	char reason[SUP_SCRIPT_REASON_LEN]; /* "" when done */
	uint32_t trials;           /* recorded */
	uint32_t requests;         /* API calls served */
	double wall_used_s;        /* the script's own computing time */
};

struct sup_script;

/* [any] The defaults: 64 MiB, 2e8 instructions, 10 s, 10 ms, 60 degC. */
void sup_script_config_default(struct sup_script_config *cfg);

/*
 * [init] Compile @text (@len bytes, text only) as script @name in a
 * sandboxed state and throw it away: a syntax check. 0, or -EINVAL with
 * "NAME:LINE: message" in @err; -ENOMEM.
 */
int sup_script_check(const char *name, const char *text, size_t len, const struct sup_script_config *cfg,
		     char *err, size_t errlen);

/*
 * [init] Start script @name (@text, @len bytes) in a child process. @host
 * (all callbacks set) and @cfg (NULL: defaults) are copied; @host->ctx must
 * outlive the run. The script is compiled in the child: a syntax error is
 * the run's first result (aborted, on_abort called), not an error here.
 * Returns 0 and *@out (free with sup_script_free()); -EINVAL (a NULL
 * callback, a bad config, an empty name), -ENOMEM, or the errno of
 * socketpair/fork, with the reason in @err.
 */
int sup_script_start(struct sup_script **out, const char *name, const char *text, size_t len,
		     const struct sup_script_host *host, const struct sup_script_config *cfg,
		     char *err, size_t errlen);

/* [any] The socket to watch for POLLIN (the child's requests and its end). */
int sup_script_fd(const struct sup_script *s);

/*
 * [any] Serve what is due: read the child's requests, carry them out, poll
 * the pending robot call, enforce the wall-time limit. Never blocks.
 * Returns 1 while the script runs, 0 once it has ended (see the result).
 */
int sup_script_step(struct sup_script *s);

/*
 * [any] Milliseconds the caller may sleep before the next step when the
 * socket stays quiet: poll_ms while a robot call is pending, else the wall
 * time left (at most 1000); 0 when ended.
 */
int sup_script_timeout_ms(const struct sup_script *s);

/*
 * [any] Stop the script now (SIGKILL), with @reason: on_abort(@reason) is
 * called and the result marked aborted. -EALREADY when it has ended.
 */
int sup_script_abort(struct sup_script *s, const char *reason);

/* [any] The run's result; valid until sup_script_free(). */
const struct sup_script_result *sup_script_result(const struct sup_script *s);

/* [init] Abort the script if it still runs ("freed"), reap it, free. NULL ok. */
void sup_script_free(struct sup_script *s);

/*
 * [init] Start, serve until the end (poll on the socket), free: the whole
 * run in one call, for tests and tools. 0 when the script is done; -ECANCELED
 * when aborted (reason in @res and @err); a sup_script_start() error.
 */
int sup_script_run(const char *name, const char *text, size_t len, const struct sup_script_host *host,
		   const struct sup_script_config *cfg, struct sup_script_result *res, char *err,
		   size_t errlen);

#endif /* SUP_SCRIPT_H */

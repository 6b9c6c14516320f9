/* SPDX-License-Identifier: MIT */
/*
 * sup_app: the parts of aalr-supervisor (issue 15), a library so tests can
 * drive them. One thread, one epoll loop: a timerfd tick, the script's
 * socket, the run log's completions, the control socket and a signalfd
 * (no thread per client). Each tick renews the RT lease, feeds the status
 * and every event to the mode machine (supervisor/modes), pushes what it
 * hands back, services the run log (supervisor/logger: the telemetry
 * ring's one consumer, which hands each record it takes to the trial
 * accumulators and the plant model's prediction, with exact gap
 * accounting) and steps the script.
 *
 * The run log: sup_app_open() opens it in cfg.conf.supervisor.runs_dir
 * (a relative one made absolute against the working directory first, and
 * so named by the socket's runs and status: -ENAMETOOLONG, or getcwd's
 * error, refuses the start)
 * with the session's name, the config's text and what RT's status block
 * says (instance = started_mono_ns, so a restarted supervisor resumes the
 * dead one's folder without loss); every RT event goes to events.log after
 * the mode machine has it, every line printed also as a note, each trial
 * to trials.csv, and each script run gets its own folder (status "ok", or
 * "aborted" with the reason). A logger that cannot open or that stops
 * (ENOSPC, EROFS) is said once on stdout ("log: ..."); the supervisor goes
 * on, draining the ring itself or through the stopped logger, counting.
 *
 * The control socket ([supervisor] socket, mode 0660, socket_group; one
 * that cannot be made refuses the start): JSON-RPC 2.0 lines, methods
 * status (the mode, RT's state, loop timing, stroke, arms and zones with
 * the thermal model's time to each target, the melt targets and the melt's
 * time left, the sweep under way, the trials recorded, the run log), mode {mode}, row {amplitude, freq, accel?, offset?}, stop, heat
 * {zone: "all" | 1..n, target_c}, run {path} | {text, name?}, abort,
 * reset, estop, trials, runs, medium {medium: "air" | "water" | "rowing",
 * ambient_c?} (a MEDIUM setpoint: RT's heater safety judges the loss by it,
 * and only whoever moves the robot knows it; the ambient is the thermal
 * model's), and subscribe to "events" (RT's events and
 * every printed line, unthrottled) or "telemetry" (the latest record's
 * seq, mode, rowing, fault, at most 50 Hz). A bad param: -32602 naming it,
 * nothing changed; a refusal by the machine or the script host: code 1,
 * "refused: WHAT: reason".
 *
 * The supervisor attaches /aalr through shm/client only (no rt/, no
 * drivers/): the setpoint ring's producer, the event and the telemetry
 * rings' consumer, the lease's renewer.
 *
 * Output (stdout, one line each, flushed per line): the readiness line
 * "aalr-supervisor: ready: shm NAME, lease renewed, pid P" once attached and
 * the lease renewed; "UTC mode: <the machine's line>" for every transition
 * and refusal; "UTC script: ..." for mark(), log() and the run's end;
 * "UTC trial: ..." for each trial (key=value pairs, see sup_app_trial_line()).
 *
 * A script's sample().mode names the machine's state: start, aerial,
 * to_aquatic, aquatic, aquatic_halted, to_aerial_stop, to_aerial_home,
 * to_aerial_cool, to_aerial_probe, fault, fault_reset, estop.
 *
 * Not thread-safe: everything belongs to the thread that opened it.
 */
#ifndef SUP_APP_H
#define SUP_APP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include "aalr_abi.h"
#include "aalr_conf.h"
#include "modes.h"
#include "sup_probe.h"
#include "sup_script.h"
#include "swim.h"
#include "tmodel.h"

/* Profile Acceleration's unit in deg/s^2 (214.577 rev/min^2, the XW540's
 * control table; rt/ctl/stroke.h's STROKE_ACCEL_REG_DPS2, which the
 * supervisor may not include): RT runs accel_dps2 = accel_reg x this. */
#define SUP_APP_ACCEL_REG_DPS2 21.4577

/* The trials' history: prefix sums for this many telemetry records (262 s
 * at 500 Hz); a trial that reaches further back gets NaN means. */
#define SUP_APP_HISTORY 131072u


/* What the config and the command line decide. */
struct sup_app_config {
	struct aalr_conf conf;       /* the INI file, loaded */
	struct modes_config modes;   /* from conf.supervisor */
	struct sup_script_config script;
	struct sup_probe_config probe; /* from conf.supervisor.probe_* (sup_app_probe_config) */
	const char *name;            /* --name (NULL: conf.supervisor.name) */
	const char *config_text;     /* the INI's text, for meta.json (NULL none) */
	bool no_log;                 /* no run log: the loop drains the ring itself */
	bool exit_after_run;         /* stop the loop when the script ends */
};

/*
 * [init] @out from the loaded @conf: the mode machine's fields, the
 * stiffness probe's (sup_app_probe_config()), the script's heat_max_c (the
 * zones' lowest target_max_c). 0, or -EINVAL with the reason:
 * modes_config_check()'s, sup_probe_config_check()'s, a tick that does not
 * renew the lease at least 4 times per lease.timeout_ms.
 */
int sup_app_config_from(struct sup_app_config *out, const struct aalr_conf *conf, char *err,
			size_t errlen);

/*
 * [init] The stiffness probe's config from [supervisor]: probe_deflection_deg,
 * _settle_s, _measure_s, _kt_nm_a, probe_rigid_nm_rad; held_deg =
 * home_centre_deg (the machine homes the arms there before it probes);
 * its own timeout 0.9 x probe_timeout_s (at most 600 s), so the probe
 * says why it gave up before the machine's timeout faults without a
 * reason. 0, or -EINVAL with sup_probe_config_check()'s reason.
 *
 * In the loop the probe runs when the machine enters TO_AERIAL.PROBING
 * (its result, K_J per arm, goes back as MODES_IN_PROBE: rigid -> AERIAL,
 * else FAULT) and for a script's probe_stiffness() in AERIAL (the weakest
 * arm's K_J and whether every arm is rigid; -EBUSY elsewhere). Each is
 * said on stdout and in events.log: "probe: K_J (N m/rad): arm 1 0.0537,
 * ...; rigid" or "probe: failed: why". The joints must be in a stiffness
 * fixture (aalr-sim: [sim] clamp or the FIFO's clamp on): whoever runs the
 * cycle closes it; the supervisor cannot.
 */
int sup_app_probe_config(struct sup_probe_config *out, const struct aalr_conf_supervisor *s,
			 char *err, size_t errlen);

/* aalr-rt's RT thread as the kernel has it, for meta.json's RT report. */
struct sup_app_rt_thread {
	int32_t tid;
	char policy[16];       /* "SCHED_FIFO", "SCHED_OTHER", ... */
	int32_t priority;      /* sched_param's: 1..99 under SCHED_FIFO, 0 otherwise */
	char affinity[64];     /* the CPUs it may run on, "1" or "0-1"; "" too many to list */
	int32_t cpu;           /* the one CPU it is pinned to; -1 more than one */
};

/*
 * [init] Process @pid's RT thread, among the threads in /proc/PID/task
 * (sched_getscheduler, sched_getparam, sched_getaffinity on each): the
 * SCHED_FIFO or SCHED_RR one of the highest priority; with none (a
 * degraded run), the main thread. 0, or -EINVAL (@pid not positive),
 * -ESRCH (no such process, or no thread readable), -errno of /proc.
 */
int sup_app_rt_thread_find(pid_t pid, struct sup_app_rt_thread *out);

/* [any] The preemption model from uname's version string and whether
 * /sys/kernel/realtime reads 1: "PREEMPT_RT", "PREEMPT_DYNAMIC",
 * "PREEMPT" or "none or voluntary" (static). */
const char *sup_app_preemption_model(const char *uname_version, bool sys_kernel_realtime);

/* A trial's prefix sums, per telemetry record. */
struct sup_app_acc {
	uint64_t seq;                /* the record's; 0 empty */
	double n;
	double truth_sum, truth_n;   /* m/s */
	double pred_sum, pred_n;     /* m/s */
	double temp_sum[AALR_ABI_MAX_ZONES], temp_n[AALR_ABI_MAX_ZONES]; /* degC */
};

struct sup_app;

/*
 * [init] Attach /aalr (conf.shm) with every supervisor role, the sim's
 * truth segment when it is there, start the mode machine, the timerfd and
 * the epoll set; block SIGTERM and SIGINT into a signalfd. 0, or -errno
 * with one line in @err: "aalr-rt is not running (no segment /aalr)",
 * "... layout version ..." (aalr_client_attach()'s), -EINVAL (config).
 * @out is freed with sup_app_close().
 */
int sup_app_open(struct sup_app **out, const struct sup_app_config *cfg, char *err,
		 size_t errlen);

/* [init] The first tick (the lease renewed, the status and the events
 * fed to the machine), then the readiness line. Once; sup_app_loop() calls
 * it when nobody did. */
void sup_app_ready(struct sup_app *a);

/* [init] Start script @path (read whole, at most 1 MiB) now. 0, or -errno
 * with the reason (a script already runs: -EBUSY). */
int sup_app_run_script(struct sup_app *a, const char *path, char *err, size_t errlen);

/*
 * [init] The loop, until SIGTERM/SIGINT (a running script is aborted into
 * the script-abort safe state first) or, with exit_after_run, the script's
 * end. Returns 0, 1
 * when exit_after_run and the script was aborted, or -errno (epoll).
 */
int sup_app_loop(struct sup_app *a);

/* [init] Detach and free. NULL ok. */
void sup_app_close(struct sup_app *a);

/* [any] Counters, for tests and the final line. */
struct sup_app_counts {
	uint64_t ticks, renewals, statuses, events, setpoints, setpoints_lost;
	uint64_t telemetry, telemetry_lost, telemetry_gaps, telemetry_stale;
	uint64_t trials;
	uint64_t log_written, log_lost; /* telemetry rows, over every folder */
	uint64_t log_lines_lost, log_stops;
};
void sup_app_counts(const struct sup_app *a, struct sup_app_counts *out);

/* ---- the pure parts, exported for the unit test ---- */

/*
 * [any] The script's stroke as a ROW: accel_reg = accel_dps2 / the unit,
 * rounded to the nearest register value, and checked against @env (the
 * config's [envelope]): 0, or -EINVAL with *@why: a value not finite or
 * beyond the envelope, an accel above 0 that rounds to register 0 (it
 * would be constant speed) or above max_accel_reg.
 */
int sup_app_row_params(const struct sup_script_row *r, const struct aalr_conf_envelope *env,
		       struct modes_row_params *out, const char **why);

/* The plant model driven by the measured servo angles (models/swim as
 * aalr-sim couples it to its emulated servos): each record's present
 * positions and velocities, converted to stroke angles by the arms'
 * direction and zero offset, are the arms' motion for the 1 ms steps up to
 * the record's time; the water and the body do the rest. In water (the
 * model's default medium) on the config's [sim] body, with liquid joints. */
struct sup_app_model {
	struct swim swim;
	bool on;                     /* four arms: the model runs */
	int64_t t_ns;                /* the model's time, the last record's clock; 0 none */
	int32_t direction[AALR_ABI_MAX_ARMS];
	double zero_offset_deg[AALR_ABI_MAX_ARMS];
	struct swim_config sc;
};

/* [init] Set @m up for @c's arms (four, else it never runs). */
void sup_app_model_init(struct sup_app_model *m, const struct aalr_conf *c);

/* [any] One telemetry record: the body's predicted speed after it, m/s,
 * or NaN (a reply missing in the record, the model not running, or the
 * first record after a gap of more than 100 ms: the model starts again
 * from rest there). */
double sup_app_model_step(struct sup_app_model *m, const struct aalr_abi_telemetry *t);

/* [any] Means over the records (first, last] from the history @h
 * (SUP_APP_HISTORY slots, slot = seq % SUP_APP_HISTORY): fills @t's host
 * fields (NaN where nothing was measured). 0, or -ERANGE (a bound not in
 * the history: every mean NaN). */
int sup_app_trial_means(const struct sup_app_acc *h, uint32_t n_zones, struct sup_script_trial *t);

/* [any] One trial as one line (no newline) into @buf. */
void sup_app_trial_line(const struct sup_script_trial *t, char *buf, size_t len);

/*
 * The heating's time left, from the joints' thermal model (models/thermal,
 * the plant aalr-sim runs): one model per zone, stepped with the PID's duty
 * of every telemetry record, so its hidden nodes (heater layer, gallium)
 * follow what the cover's sensor cannot show. A model whose sensor drifts
 * more than SUP_APP_HEAT_RESYNC_K from the reading (a start, a gap, a plant
 * unlike the model) starts again at the reading, every node there and the
 * gallium's phase by the reading's side of the melting point. The medium
 * is RT's (its status block), the ambient the operator's (the socket's
 * medium, ambient_c; SUP_APP_HEAT_AMBIENT_C until said).
 */
#define SUP_APP_HEAT_RESYNC_K 1.5
#define SUP_APP_HEAT_AMBIENT_C 20.0
#define SUP_APP_HEAT_MAX_S 3600.0

struct sup_app_heat {
	struct tmodel m[AALR_ABI_MAX_ZONES];
	bool synced[AALR_ABI_MAX_ZONES];
	int64_t t_ns[AALR_ABI_MAX_ZONES]; /* the model's time: its last record's clock */
	uint32_t resyncs[AALR_ABI_MAX_ZONES];
	uint32_t medium;               /* enum aalr_abi_medium */
	double ambient_c;
};

/* [init] Every zone unsynced, in air at SUP_APP_HEAT_AMBIENT_C. */
void sup_app_heat_init(struct sup_app_heat *h);

/* [any] The medium (enum aalr_abi_medium; others leave it) and the ambient
 * (finite, -20..50 degC; otherwise left) the models lose heat to. */
void sup_app_heat_medium(struct sup_app_heat *h, uint32_t medium, double ambient_c);

/* [any] One telemetry record: each of its first @n_zones zones with a
 * reading steps its model to the record's time at the record's duty. */
void sup_app_heat_take(struct sup_app_heat *h, const struct aalr_abi_telemetry *t, uint32_t n_zones);

/* [any] Seconds until zone @z's sensor reads @target_c at full power from
 * the model's state now: 0 when it already does, NaN when the zone has no
 * model yet, @target_c is not finite, or full power cannot get there within
 * SUP_APP_HEAT_MAX_S in this medium. */
double sup_app_heat_left_s(const struct sup_app_heat *h, uint32_t z, double target_c);

#endif /* SUP_APP_H */

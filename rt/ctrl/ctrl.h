/* SPDX-License-Identifier: MIT */
/*
 * ctrl: the controller's step (servo trajectory, thermal PID, safety) as a
 * pure core that does no I/O. The aalr-rt process gathers a cycle's inputs
 * (servo replies, sensor samples, the lease, the clock) into struct
 * ctrl_inputs, hands them and the popped setpoints to the core, and carries
 * out struct ctrl_outputs (goals to send, torque switches, Hardware Error
 * Status reads, heater levels, events, one telemetry record).
 *
 * One cycle, in this order (every call [rt]: no allocation, no printing,
 * no system call, bounded time):
 *
 *   process: dxl_bus_sync_read_finish()      this cycle's replies
 *            tsens_latest() per sensor, the lease region, the clock
 *   ctrl_feedback(c, &in)
 *   process: pop setpoints (at most CTRL_MAX_SETPOINTS per cycle)
 *   ctrl_setpoint(c, &sp)                    for each
 *   ctrl_step(c, &out)
 *   process: heater_set() per zone from out.heater_on[]
 *            torque off: dxl_bus_torque(id, false) per arm
 *            for each arm with read_hw_error: a read of Hardware Error
 *              Status, and (when the process armed it) of Bus Watchdog,
 *              reported in a later cycle's inputs
 *            one dxl_bus_sync_write() of the goals with send_goal
 *            torque on: one Sync Write of Torque Enable = 1 to every arm
 *              asking (their goal, = present, went out just before), then
 *              a read of Torque Enable and ctrl_torque_done(c, arm,
 *              result, goal_raw) with what it says
 *            dxl_bus_sync_read_begin() of Present Current .. Position
 *            push out.events[] and out.telemetry; ctrl_status() into the
 *              status block
 *
 * Faults latch with a code (enum aalr_abi_fault) and a reason, are posted
 * once as AALR_EV_FAULT and, while latched, every cycle's outputs go
 * through ctrl_outputs_safe(): every heater off, the servos as the fault's
 * class says (struct ctrl_config.safe_action). The core never switches a
 * servo's torque on by itself: only a TORQUE setpoint does, and only with
 * no fault latched.
 *
 * Angles: the stroke angle theta_rel (stroke.h, envelope.h) and the
 * servo's angle, servo_deg = zero_offset_deg + direction * theta_rel; a
 * Goal/Present Position register counts 4096 per turn from 0 deg
 * (servo_deg = raw * 360 / 4096).
 *
 * One thread owns a struct ctrl; nothing here locks.
 */
#ifndef CTRL_H
#define CTRL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"
#include "envelope.h"
#include "stroke.h"
#include "tpid.h"
#include "tsafe.h"

#define CTRL_MAX_ARMS AALR_ABI_MAX_ARMS
#define CTRL_MAX_ZONES AALR_ABI_MAX_ZONES
#define CTRL_MAX_SENSORS 2u
/* Events one cycle can carry (setpoint answers and faults); more are
 * counted in events_dropped and their seq numbers skipped. */
#define CTRL_MAX_EVENTS 32u
/* Setpoints the process should pop per cycle: each is answered by one
 * event, so this many always fit beside the cycle's faults. */
#define CTRL_MAX_SETPOINTS 16u
/* The latency histograms' resolution and span (1 us bins, the last one
 * "at or above"). */
#define CTRL_HIST_BINS 2048u
/* How close (stroke angle) every arm must hold to the first before a ROW
 * may start from a stop: the generator starts from the first arm's angle. */
#define CTRL_TOGETHER_DEG 1.0
/* How many cycles a torque-on waits for a good reply of its arm (a loaded
 * line misses one now and then) before it fails: 0.1 s at 500 Hz. */
#define CTRL_TORQUE_WAIT_CYCLES 50u

/* The fault classes, each with its own servo action. */
enum ctrl_class {
	CTRL_CLASS_SERVO = 0, /* SERVO_COMM, SERVO_HW_ERROR, PORT_LOST, INVALID */
	CTRL_CLASS_THERMAL,   /* SENSOR*, every tsafe fault, HEATER_IO */
	CTRL_CLASS_LEASE,     /* LEASE */
	CTRL_CLASS_OVERRUN,   /* OVERRUN */
	CTRL_CLASS_COUNT
};

/* What the servos do under a fault, weakest first: of several latched
 * faults the strongest action holds.
 * On a dead bus (SERVO_COMM, PORT_LOST) nothing the core asks for may
 * arrive: TORQUE_OFF still requests torque off for every arm and sends no
 * more goals; a servo that hears the request stops there, one that hears
 * nothing holds its last goal until its Bus Watchdog (armed at start-up by
 * the process) trips and stops it. HOLD on a dead bus is the same minus
 * the request. */
enum ctrl_safe_action {
	CTRL_SAFE_STOP_THEN_HOLD = 0, /* rowing: on to the next stroke end, then hold */
	CTRL_SAFE_HOLD = 1,           /* brake at hold_decel_dps2, then hold there */
	CTRL_SAFE_TORQUE_OFF = 2,     /* no more goals; torque off requested */
};

enum ctrl_torque_req {
	CTRL_TORQUE_NONE = 0,
	CTRL_TORQUE_ON,  /* Torque Enable = 1, after this cycle's goal (the arm's
			  * present position in this cycle's reply: no jump) */
	CTRL_TORQUE_OFF, /* dxl_bus_torque(id, false) */
};

struct ctrl_arm_config {
	uint8_t servo_id;       /* 0 .. 252 */
	int direction;          /* +1 or -1 */
	double zero_offset_deg; /* servo angle at theta_rel = 0 */
	double min_deg, max_deg; /* servo angle limits; goals are sent only within
				  * these and the envelope's pos_min/max_deg as
				  * this arm is mounted */
	int zone;               /* its heater zone, -1 none */
};

struct ctrl_zone_config {
	struct tpid_config pid;
	struct tsafe_config safe;
	double pid_rate_hz;     /* the PID's and tsafe_check()'s rate */
	double target_max_c;    /* a HEAT target above is refused (<= tsafe's own) */
	uint32_t n_sensors;     /* 1, or 2 (redundant: tsafe compares them) */
};

struct ctrl_config {
	int64_t period_ns;              /* the RT period (500 Hz: 2 ms) */
	uint32_t n_arms;                /* 1 .. CTRL_MAX_ARMS */
	struct ctrl_arm_config arm[CTRL_MAX_ARMS];
	uint32_t n_zones;               /* 0 .. CTRL_MAX_ZONES */
	struct ctrl_zone_config zone[CTRL_MAX_ZONES];
	struct envelope env;
	double homing_dps, homing_dps2; /* HOME: speed and acceleration */
	double hold_decel_dps2;         /* HOLD and fault braking */
	int64_t servo_timeout_ns;       /* no good reply for this long of the loop's
					 * running time (ctrl_arm.silent_ns): SERVO_COMM */
	int64_t lease_timeout_ns;       /* the supervisor's lease; 0: not checked (benches) */
	int64_t lease_grace_ns;         /* from init, for the first renewal */
	uint32_t overrun_fault_count;   /* consecutive overruns: OVERRUN; 0: never */
	uint32_t hw_error_read_every;   /* cycles between Hardware Error Status reads
					 * (one arm each time); 0: only after an Alert */
	double ambient_c;               /* tsafe's ambient (the coldest credible) */
	enum ctrl_safe_action safe_action[CTRL_CLASS_COUNT];
};

/* ---- inputs, one set per cycle ---- */

struct ctrl_arm_in {
	int result;             /* of this cycle's sync read slot: 0, -ETIMEDOUT,
				 * -EAGAIN (left out), -EIO, -EPROTO, -EREMOTEIO,
				 * -ENODEV; -ENODATA: not asked this cycle (the
				 * split slot read Hardware Error Status), no news */
	uint8_t error;          /* the status error byte (0 and -EREMOTEIO) */
	int16_t current_raw;    /* Present Current, 2.69 mA */
	int32_t velocity_raw;   /* Present Velocity, 0.229 rev/min */
	int32_t position_raw;   /* Present Position, 4096 per turn */
	bool hw_error_valid;    /* the Hardware Error Status read asked for
				 * last cycle succeeded: */
	uint8_t hw_error;       /* its byte */
	bool bus_watchdog_valid; /* a Bus Watchdog read (asked by the process
				  * after a Hardware Error Status read, when it
				  * armed the watchdog) succeeded: */
	int8_t bus_watchdog;    /* its byte: 1 .. 127 armed; -1 tripped (the
				 * servo stopped and refuses goals), 0 off (it
				 * lost its RAM settings): both latch SERVO_COMM */
};

struct ctrl_sensor_in {
	int status;             /* tsens_latest()'s enum tsens_status */
	int32_t temp_mC;        /* its sample (TSENS_NO_TEMP_MC: none) */
	int64_t age_ns;         /* its age (INT64_MAX: none) */
};

struct ctrl_zone_in {
	struct ctrl_sensor_in sensor[CTRL_MAX_SENSORS];
	bool heater_io_error;   /* last cycle's heater write failed */
};

struct ctrl_inputs {
	int64_t now_ns;             /* CLOCK_MONOTONIC of this cycle's deadline */
	uint32_t wake_latency_ns;
	uint32_t last_step_ns;      /* the previous cycle's step, I/O included */
	bool overrun;               /* this wake missed its period */
	bool port_lost;             /* dxl_bus_lost() */
	uint64_t lease_counter;     /* struct aalr_abi_lease, as read */
	int32_t lease_pid;
	double supply_v;            /* heater supply, 0: not measured */
	uint64_t telemetry_drops;   /* the rings' counts, for the status block */
	uint64_t event_drops;
	struct ctrl_arm_in arm[CTRL_MAX_ARMS];
	struct ctrl_zone_in zone[CTRL_MAX_ZONES];
};

/* ---- outputs, one set per cycle ---- */

struct ctrl_arm_out {
	bool send_goal;             /* in this cycle's Sync Write */
	int32_t goal_raw;           /* Goal Position; within the arm's limits */
	enum ctrl_torque_req torque; /* ON comes with send_goal, goal_raw = the
				      * present position of this cycle's reply */
	bool read_hw_error;         /* read Hardware Error Status after the step */
};

struct ctrl_outputs {
	struct ctrl_arm_out arm[CTRL_MAX_ARMS];
	bool rearm_watchdogs;       /* a reset cleared SERVO_COMM: clear, then arm
				     * every servo's Bus Watchdog again (an outage
				     * that faulted may have tripped one before a
				     * read could see it), and read it back */
	bool heater_on[CTRL_MAX_ZONES];
	uint32_t n_events;
	uint32_t events_dropped;    /* this cycle */
	struct aalr_abi_event events[CTRL_MAX_EVENTS];
	struct aalr_abi_telemetry telemetry;
};

/* ---- the state (the caller's memory; statically allocatable) ---- */

enum ctrl_motion {
	CTRL_MOTION_IDLE = 0,  /* no arm has torque: nothing sent */
	CTRL_MOTION_HOLD,      /* each arm holds its own angle */
	CTRL_MOTION_GEN,       /* the generator drives every arm (rowing or stopping) */
	CTRL_MOTION_HOMING,    /* each arm on its own move to the centre */
	CTRL_MOTION_BRAKE,     /* decelerating to a hold */
};

struct ctrl_arm {
	bool torque_on;
	bool torque_pending;        /* on requested, ctrl_torque_done() not yet */
	uint32_t torque_waited;     /* cycles its torque-on waited for a reply */
	enum ctrl_torque_req req;   /* for the next outputs */
	double hold_rel_deg;        /* where it holds */
	double goal_rel_deg;        /* the last goal, stroke angle */
	double vel_dps;             /* of the goal, for braking */
	struct stroke_move home;    /* HOMING's move */
	int32_t lo_raw, hi_raw;     /* the limits in ticks */
	int32_t goal_raw;           /* last sent */
	/* The loop's running time since its last good reply: each cycle
	 * without one adds the time since the previous cycle, at most a
	 * period, so a stall of the loop itself is not charged to the servo
	 * (its request went out just before the next deadline). */
	int64_t silent_ns;
	int last_result;
	uint8_t error, hw_error;
	bool alert, hw_read_wanted;
	bool hw_error_fresh;        /* read this cycle */
	bool news;                  /* this cycle's slot carried its status */
	bool watchdog_fresh;        /* Bus Watchdog read this cycle: */
	int8_t bus_watchdog;        /* its last value */
	bool watchdog_seen;         /* read at least once */
	int16_t current_raw;
	int32_t velocity_raw, position_raw;
	bool have_position;
	uint32_t comm_errors, clamps;
};

struct ctrl_zone {
	struct tpid pid;
	struct tsafe safe;
	int64_t pid_period_ns, last_pid_ns;
	bool heating;               /* HEAT on with a target */
	double target_c;
	double duty;
	bool primed;                /* a first sample came */
	bool heater_on;
	bool unreachable_told;
	uint32_t fault;             /* enum aalr_abi_fault of the zone */
	struct tsafe_input tin;     /* the last check's, for a reset */
	struct ctrl_sensor_in s[CTRL_MAX_SENSORS];
	bool io_error;
};

struct ctrl_hist {
	uint32_t bin[CTRL_HIST_BINS];
	uint32_t n;
	uint32_t p99_ns, max_ns;    /* p99 over the last full window; max since start */
};

struct ctrl {
	struct ctrl_config cfg;
	int64_t t0_ns, now_ns;
	int64_t ran_ns;             /* when this cycle ran: its wake, not its deadline */
	uint64_t cycles;
	enum ctrl_motion motion;
	struct stroke_gen gen;
	struct stroke_params row;   /* the stroke in force (or last) */
	uint32_t row_accel_reg, pending_accel_reg;
	bool rowing;                /* the generator runs */
	bool stop_at_end;           /* STOP: hold at the next stroke end */
	uint32_t strokes;           /* boundaries passed since start */
	enum stroke_phase last_phase;
	uint32_t last_gen_stroke;
	double home_t0_s, home_to_deg; /* HOMING: when, and the centre */
	enum tobserve_medium medium;
	double supply_v;
	struct ctrl_arm arm[CTRL_MAX_ARMS];
	struct ctrl_zone zone[CTRL_MAX_ZONES];
	/* faults */
	uint32_t fault;             /* the first latched, AALR_FAULT_NONE none */
	char fault_reason[AALR_ABI_REASON_LEN];
	uint32_t latched_mask;      /* bit per enum aalr_abi_fault, each posted once */
	bool port_lost;
	uint32_t overrun_run;
	uint64_t overruns;
	/* the lease, on RT's clock */
	uint64_t lease_counter;
	int32_t lease_pid;
	bool lease_seen;            /* the counter has changed since init */
	int64_t lease_seen_ns;      /* when it last changed */
	bool lease_expired;
	/* stats */
	struct ctrl_hist wake, step;
	int64_t hist_window_ns;
	uint32_t last_wake_ns, last_step_ns;
	uint64_t telemetry_drops, event_drops;
	uint64_t sp_applied, sp_rejected, sp_last_seq;
	uint32_t hw_read_next;      /* the arm the periodic read asks next */
	bool rearm_wanted;          /* for the next outputs' rearm_watchdogs */
	/* this cycle's events, moved into the outputs by ctrl_step() */
	uint64_t ev_seq;
	uint32_t n_ev, ev_dropped;
	struct aalr_abi_event ev[CTRL_MAX_EVENTS];
	uint32_t state_told;
};

/* ---- the calls ---- */

/* The paper's robot against aalr-sim, one arm (ID 1, zero 180 deg,
 * direction +1, limits 180 +/- 65 deg, zone 0) and one zone (tsafe's
 * defaults, the VSJ's PID, 10 Hz), the default envelope, 500 Hz, servo
 * timeout 20 ms, lease 1 s (grace 5 s), 5 overruns, a Hardware Error
 * Status read every 50 cycles, homing 30 deg/s at 300 deg/s^2, braking at
 * 2000 deg/s^2; safe actions: servo faults torque off, thermal hold, lease
 * stop then hold, overrun hold. [any] */
void ctrl_config_default(struct ctrl_config *cfg);

/* 0, or -EINVAL with a one-line reason naming the field ("arm[1].max_deg:
 * ...") in @err: counts out of range, an ID twice, limits crossed or not
 * finite or outside [0, 360] deg, an arm's limits with no overlap with
 * the envelope's positions as it is mounted, a zone's tpid,
 * tsafe or envelope refused, rates and times not positive (the PID
 * period at least one RT period), a servo safe action of STOP_THEN_HOLD
 * (the bus itself failed: there is nothing to row on). [init] */
int ctrl_config_check(const struct ctrl_config *cfg, char *err, size_t errlen);

/* Check @cfg and start at @now_ns: idle, every arm's torque taken as off,
 * every heater off, no fault; the servos were pinged by the caller, so
 * each arm's comm timeout runs from @now_ns (call it just before the loop's
 * first cycle), as does the lease's start-up grace. 0 or -EINVAL (as
 * ctrl_config_check()), @c then unusable. [init] */
int ctrl_init(struct ctrl *c, const struct ctrl_config *cfg, int64_t now_ns, char *err,
	      size_t errlen);

/* This cycle's inputs (@in->now_ns not before the last one's: a clock
 * going back is taken as no time passing). Records; judges nothing (that
 * is ctrl_step()'s). 0, or -EINVAL for NULL. [rt] */
int ctrl_feedback(struct ctrl *c, const struct ctrl_inputs *in);

/*
 * Apply one setpoint, or refuse it. Every field the kind uses is checked
 * first (finite, within the envelope, each arm's limits and the zones'
 * targets, masks within n_arms / n_zones and not empty, on 0 or 1, kind
 * known), then the state (torque, fault, motion). Accepted: an
 * AALR_EV_ACCEPTED event with ref_seq, returns 0. Refused: nothing
 * changes, an AALR_EV_REJECTED event with ref_seq, the field and the
 * reason (FAULT_RESET: AALR_EV_RESET_REFUSED naming the persisting
 * cause); returns -EINVAL (a field's value), -ERANGE (outside the
 * envelope or a limit) or -EBUSY (not now: state, torque, a fault).
 *   ROW       all arms' torque on, no fault; from a hold every arm within
 *             CTRL_TOGETHER_DEG of the first; starts from there (an
 *             approach move), while rowing the new stroke is taken at the
 *             next stroke boundary
 *   STOP      rowing: on to the next stroke end, then hold there
 *   HOLD      brake at hold_decel_dps2, then hold
 *   HOME      from a hold: each arm to centre_deg at the homing speed
 *   TORQUE    on (no fault, not moving): at the next cycle whose reply of
 *             the arm is good (up to CTRL_TORQUE_WAIT_CYCLES of failed
 *             replies or slots that carried another read are waited out),
 *             with no Alert and no hardware error, the outputs carry
 *             goal := that present position and torque on together (no
 *             jump, no wait on the line); no good reply in time, an Alert
 *             or a position outside the limits fails it instead (an
 *             AALR_EV_INFO, torque stays off); the arm moves only after
 *             ctrl_torque_done(); off: at once
 *   HEAT      the masked zones' targets (tsafe_target_check(), target_max_c;
 *             on needs a first sensor sample and no fault), or off
 *   MEDIUM    tsafe's medium
 *   FAULT_RESET  clears every latched fault when no cause persists: each
 *             arm answering within the timeout with no Alert and no
 *             hardware error bits, the port back, the sensors clear,
 *             tsafe_reset() accepting, the lease renewed, no overrun
 *             this cycle. Torque and heating stay off until asked again.
 *             Clearing SERVO_COMM asks for every Bus Watchdog to be armed
 *             again (rearm_watchdogs): one still tripped after it latches
 *             again at its read.
 * -EINVAL without an event for @c or @sp NULL. [rt]
 */
int ctrl_setpoint(struct ctrl *c, const struct aalr_abi_setpoint *sp);

/* A torque-on request of the outputs was carried out: @result 0 when the
 * servo's Torque Enable reads 1 after it, -EIO when it reads 0 (the servo
 * refused: a shutdown), the read's -errno when it failed; @present_raw
 * the goal the outputs sent with it. The arm holds @present_raw from the
 * next goal on (no jump);
 * outside its limits, torque off is requested again (holding it there
 * would clamp the goal: a jump to the limit); failed, it stays off, a
 * Hardware Error Status read is asked for, torque off is requested (the
 * servo may have taken it while its answer was lost) and an AALR_EV_INFO
 * names the arm. Torque off needs no answer. 0, or -EINVAL (@c NULL, @arm out of
 * range), -ENOENT (no torque on pending for it: a fault dropped it, and
 * the outputs asked for torque off instead). [rt] */
int ctrl_torque_done(struct ctrl *c, uint32_t arm, int result, int32_t present_raw);

/* The cycle: faults judged on the inputs, trajectory, goals (clamped to
 * each arm's limits and counted), thermal, safe outputs under a fault,
 * this cycle's events and telemetry record. Fills every field of @out.
 * The telemetry's goal_mdeg is the last goal sent (this cycle's when
 * send_goal). Events: AALR_EV_FAULT once per fault code until a reset,
 * AALR_EV_STATE on every state change, AALR_EV_STROKE when a changed
 * stroke takes effect at a boundary, AALR_EV_UNREACHABLE once per
 * episode, and the setpoints' answers. [rt] */
void ctrl_step(struct ctrl *c, struct ctrl_outputs *out);

/* The one safe-state path: every heater off (and its heating request
 * dropped), the servos per @cls's configured action. ctrl_step() calls it
 * every cycle a fault is latched; the process may call it after
 * ctrl_step() on a failure of its own (@out as ctrl_step() left it). [rt] */
void ctrl_outputs_safe(struct ctrl *c, enum ctrl_class cls, struct ctrl_outputs *out);

/* The class of fault @code (CTRL_CLASS_SERVO for codes out of range). [any] */
enum ctrl_class ctrl_fault_class(uint32_t code);

/* The status block's payload now (degraded and the pids are the
 * process's to fill). [rt] */
void ctrl_status(const struct ctrl *c, struct aalr_abi_status *st);

/* The latched fault (AALR_FAULT_NONE none), its reason ("" none), the
 * state (enum aalr_abi_state). [any] */
uint32_t ctrl_fault(const struct ctrl *c);
const char *ctrl_fault_reason(const struct ctrl *c);
uint32_t ctrl_state(const struct ctrl *c);

#endif /* CTRL_H */

/* SPDX-License-Identifier: MIT */
/*
 * modes: the supervisor's aerial <-> aquatic mode machine, pure and
 * I/O-free. The program feeds it what it derives from the RT side (status
 * samples, RT events), the operator's and scripts' requests, the stiffness
 * probe's result and the time (a CLOCK_MONOTONIC now_ns passed in; nothing
 * here reads a clock); each call hands back the setpoints to push (seq and
 * sent_mono_ns filled: the machine is the setpoint ring's one sender), log
 * lines (every transition with its reason) and whether to run the
 * stiffness probe now.
 *
 *   START        the first status decides: a latched fault -> FAULT, else
 *                the way to AERIAL (nothing is assumed about the joints)
 *   AERIAL       heater off, arms homed and held, joints rigid
 *   TO_AQUATIC   every zone heated to the aquatic target (melt in air);
 *                done when every zone reads above melt + margin for the
 *                dwell; timeout -> FAULT naming the zones and temperatures
 *   AQUATIC      rowing allowed, heating on; a target the heater cannot
 *                reach is normal in water. Refreezing (a zone near the
 *                nucleation point, or a recalescence jump) -> STOP at a
 *                stroke end (when rowing), AQUATIC_HALTED (no rowing;
 *                mode aerial, or mode aquatic to melt again)
 *   TO_AERIAL    STOPPING (STOP at a stroke end) -> HOMING (torque on if
 *                off, HOME to the centre at the homing speed; RT's INFO
 *                that the torque on failed -> FAULT at once, not after
 *                the home timeout) -> COOLING
 *                (heater off; every zone frozen for the dwell) ->
 *                PROBING (optional) -> AERIAL
 *   FAULT        from any RT fault (its event, or a status that reads one:
 *                the event may have been dropped) and from the machine's
 *                own timeouts; RESETTING after a reset request; left
 *                for START only when RT accepted the FAULT_RESET and its
 *                status then reads no fault
 *   ESTOP        from anywhere: torque off and heater off at once; left
 *                only by an explicit reset (to START)
 *
 * Frozen needs evidence. Fully melted gallium supercools (models.md 3): a
 * joint at 25 degC may be liquid. A zone counts as frozen when, since it
 * was last seen above melt + margin, its reading fell to at least
 * recal_undercool_k below the melting point, then jumped up by at least
 * recal_rise_k (the recalescence: the cover sensor in 5 degC water shows a
 * jump of about 10 K, not all the way back to 29.76 degC), and then fell
 * again, freeze_drop_k below the jump's peak and below freeze_below_c (the
 * freezing plateau is over). A zone never seen melted by this supervisor
 * (a restart) is unknown; below freeze_below_c it is left to the
 * stiffness probe, and with the probe off it is not frozen.
 *
 * The machine is a table, walked in order, first match wins: rows of
 * (state, input) -> guard, action, next state, the timeout the next state
 * arms (modes_row()). Timeouts fire as a MODES_IN_TIMEOUT input before the
 * input that finds them expired, so the program feeds a status or a
 * MODES_IN_TICK at least every second. Transitions that wait on RT (STOP,
 * TORQUE, HOME, FAULT_RESET) count a status only when it was written at or
 * after the setpoint's ACCEPTED event (its now_mono_ns), so a sample read
 * before RT popped the setpoint cannot pass for its result.
 *
 * The stiffness probe is the program's: on entering TO_AERIAL.PROBING the
 * output's probe_wanted is set; run it while out->state is PROBING and
 * report it with MODES_IN_PROBE (K_J per arm). MEDIUM setpoints are not the
 * machine's either (it cannot tell air from water).
 *
 * One thread owns a struct modes; nothing here locks or allocates.
 * struct modes is transparent so the program can allocate it statically
 * and the HMI/tests can read the zones' evidence; only modes_*() write it.
 */
#ifndef MODES_H
#define MODES_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_abi.h"

#define MODES_MAX_SETPOINTS 12u
#define MODES_MAX_LOGS 8u
#define MODES_LOG_LEN 512u

enum modes_state {
	MODES_START = 0,
	MODES_AERIAL,
	MODES_TO_AQUATIC,
	MODES_AQUATIC,
	MODES_AQUATIC_HALTED,
	MODES_TO_AERIAL_STOPPING,
	MODES_TO_AERIAL_HOMING,
	MODES_TO_AERIAL_COOLING,
	MODES_TO_AERIAL_PROBING,
	MODES_FAULT,
	MODES_FAULT_RESETTING,
	MODES_ESTOP,
	MODES_STATE_COUNT,
	MODES_ANY = 0xfe,  /* table rows only: every state */
	MODES_SAME = 0xff, /* table rows only: no transition */
};

enum modes_in {
	MODES_IN_STATUS = 0,     /* .status */
	MODES_IN_RT_FAULT,       /* .event: AALR_EV_FAULT */
	MODES_IN_RT_ACCEPTED,    /* .event: AALR_EV_ACCEPTED */
	MODES_IN_RT_REJECTED,    /* .event: AALR_EV_REJECTED or _RESET_REFUSED */
	MODES_IN_RT_STATE,       /* .event: AALR_EV_STATE */
	MODES_IN_RT_UNREACHABLE, /* .event: AALR_EV_UNREACHABLE */
	MODES_IN_RT_INFO,        /* .event: AALR_EV_INFO (a torque on that failed matters) */
	MODES_IN_RT_OTHER,       /* .event: any other kind (ignored) */
	MODES_IN_REQ_AQUATIC,
	MODES_IN_REQ_AERIAL,
	MODES_IN_REQ_ROW,        /* .row */
	MODES_IN_REQ_STOP,
	MODES_IN_REQ_ESTOP,
	MODES_IN_REQ_RESET,
	MODES_IN_PROBE,          /* .probe */
	MODES_IN_TICK,           /* time only */
	MODES_IN_TIMEOUT,        /* internal: the state's timeout expired */
	MODES_IN_COUNT
};

struct modes_row_params {
	double amplitude_deg;    /* peak to peak, > 0 */
	double freq_hz;          /* > 0 */
	double offset_deg;
	double centre_deg;
	uint32_t accel_reg;      /* 0 constant speed */
};

/* The stiffness probe's result, per arm: K_J = delta torque / delta angle. */
struct modes_probe {
	uint32_t n_arms;
	double k_nm_rad[AALR_ABI_MAX_ARMS];
};

struct modes_input {
	enum modes_in kind;
	int64_t now_ns;                       /* CLOCK_MONOTONIC, not before the last */
	const struct aalr_abi_status *status; /* STATUS */
	const struct aalr_abi_event *event;   /* RT_* */
	struct modes_row_params row;          /* REQ_ROW */
	struct modes_probe probe;             /* PROBE */
};

struct modes_out {
	uint32_t n_setpoints;
	struct aalr_abi_setpoint sp[MODES_MAX_SETPOINTS];
	uint32_t n_logs;
	uint32_t logs_dropped;
	char log[MODES_MAX_LOGS][MODES_LOG_LEN];
	bool probe_wanted;       /* run the stiffness probe now, report with MODES_IN_PROBE */
	uint32_t state;          /* enum modes_state after the call */
};

struct modes_config {
	double melt_c;               /* gallium's melting point (29.76) */
	double aquatic_target_c;     /* TO_AQUATIC and AQUATIC heat target (40) */
	double melted_margin_k;      /* liquid: above melt_c + this (2) */
	double melted_dwell_s;       /* that long, every zone (10) */
	double to_aquatic_timeout_s; /* (600) */
	double nucleation_c;         /* where liquid gallium nucleates (melt - 20 K) */
	double refreeze_margin_k;    /* AQUATIC halts at nucleation_c + this (5) */
	double recal_undercool_k;    /* a jump counts from this far below melt (5) */
	double recal_rise_k;         /* the jump, at least (3) */
	double freeze_drop_k;        /* below the jump's peak after it (2) */
	double freeze_below_c;       /* and below this (26) */
	double frozen_dwell_s;       /* every zone frozen this long (10) */
	double stop_timeout_s;       /* STOP to a hold (15) */
	double home_timeout_s;       /* torque on and HOME to a hold (60) */
	double home_centre_deg;      /* HOME's stroke centre (0) */
	double freeze_timeout_s;     /* COOLING (900: 5 degC water freezes in ~85 s) */
	uint32_t probe_on;           /* 1: the stiffness probe before AERIAL (1) */
	double probe_rigid_nm_rad;   /* every arm's K_J at least this (0.03) */
	double probe_timeout_s;      /* (60) */
	double reset_timeout_s;      /* RT's answer to FAULT_RESET (5) */
};

/* A zone's evidence, as the machine tracks it. */
struct modes_zone {
	bool valid;              /* the last sample had a reading */
	double temp_c;
	bool liquid_seen;        /* above melt + margin since the last freeze */
	bool recalesced;         /* the jump seen since then */
	double min_c;            /* lowest since liquid_seen (the jump's base) */
	double peak_c;           /* highest since the jump */
	double jump_from_c, jump_to_c;
};

struct modes {
	struct modes_config cfg;
	int64_t melted_dwell_ns, frozen_dwell_ns;
	uint32_t state;
	int64_t now_ns, entered_ns;
	int64_t deadline_ns;     /* the state's timeout; 0 none */
	uint32_t timeout_id;     /* which (enum in modes.c) */
	uint64_t next_seq;
	/* the RT side, from the last status */
	bool have_status;
	uint32_t rt_state, rt_fault, n_arms, n_zones;
	int64_t rt_now_ns;
	bool torque_on[AALR_ABI_MAX_ARMS];
	char rt_reason[AALR_ABI_REASON_LEN];
	uint32_t fault_code;     /* the fault FAULT was entered for (enum aalr_abi_fault) */
	struct modes_zone zone[AALR_ABI_MAX_ZONES];
	int64_t dwell_since_ns;  /* the condition of the dwell held since; -1 not */
	/* the setpoint a state waits on */
	uint64_t wait_seq;       /* 0 none */
	int64_t wait_acc_ns;     /* RT's time of its ACCEPTED; -1 not yet */
	bool homing_torque;      /* HOMING asked for torque first */
	bool row_sent;           /* a ROW pushed since the last STOP: the status may not show it yet */
	/* this call */
	int32_t last_row;       /* the row the last input matched, -1 none */
	int32_t timeout_row;    /* the row a timeout matched in the last call, -1 none */
	int rc;
	char why[MODES_LOG_LEN];
	struct modes_out *out;
};

/* Defaults as in struct modes_config's comments. [any] */
void modes_config_default(struct modes_config *cfg);

/* 0, or -EINVAL with a one-line reason naming the field in @err: any
 * value not finite or out of its range, aquatic_target_c not above
 * melt_c + melted_margin_k, nucleation_c + refreeze_margin_k not below
 * melt_c - recal_undercool_k, freeze_below_c not below melt_c, a timeout
 * not longer than its dwell, probe_on not 0 or 1. [init] */
int modes_config_check(const struct modes_config *cfg, char *err, size_t errlen);

/* Check @cfg and start in MODES_START at @now_ns, setpoint seq from 1.
 * 0 or -EINVAL (as modes_config_check()). [init] */
int modes_init(struct modes *m, const struct modes_config *cfg, int64_t now_ns, char *err,
	       size_t errlen);

/*
 * One input. @out is cleared, then filled. Returns 0 (handled, or nothing
 * to do), and for requests: -EBUSY refused in this state, -EINVAL bad
 * parameters (NaN/Inf, not positive), each with a log line saying why and
 * no change. -EINVAL also for NULL arguments, a kind out of range, or a
 * STATUS/RT input without its record. [any]
 */
int modes_feed(struct modes *m, const struct modes_input *in, struct modes_out *out);

/* The same for the common inputs; modes_rt_event() maps the event's kind
 * to its MODES_IN_RT_*. [any] */
int modes_status(struct modes *m, const struct aalr_abi_status *st, int64_t now_ns,
		 struct modes_out *out);
int modes_rt_event(struct modes *m, const struct aalr_abi_event *ev, int64_t now_ns,
		   struct modes_out *out);
int modes_request(struct modes *m, enum modes_in kind, int64_t now_ns, struct modes_out *out);

/* The next setpoint seq, for a setpoint the program sends beside the
 * machine (a script's HEAT, the stiffness probe's steps): the machine
 * numbers the setpoint ring, and RT's ACCEPTED/REJECTED name a setpoint by
 * its seq, so every setpoint takes its seq here. [any] */
uint64_t modes_take_seq(struct modes *m);

/* "START", "AERIAL", "TO_AQUATIC", ..., "TO_AERIAL.COOLING", "ESTOP"; "?"
 * out of range. [any] */
const char *modes_state_name(uint32_t state);
/* "status", "rt-fault", ..., "timeout"; "?" out of range. [any] */
const char *modes_in_name(uint32_t in);

/* The table, for tests and documentation: @n receives its length. [any] */
struct modes_row_info {
	uint32_t state;          /* enum modes_state, or MODES_ANY */
	uint32_t in;             /* enum modes_in */
	uint32_t next;           /* enum modes_state, or MODES_SAME */
	uint32_t timeout;        /* the timeout the next state arms, 0 none */
	bool guarded;
	const char *what;        /* the row in words */
};
const struct modes_row_info *modes_row(uint32_t i);
uint32_t modes_n_rows(void);

#endif /* MODES_H */

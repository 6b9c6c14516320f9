/* SPDX-License-Identifier: MIT */
/*
 * aalr_abi: everything that crosses the process boundary of the /aalr
 * segment, defined once. aalr-rt creates the segment with this layout; the
 * supervisor, the HMI, tests and viewers attach it through this header and
 * shm only (they never include rt/ or drivers/).
 *
 *   region                kind    writer → reader(s)
 *   AALR_ABI_SETPOINTS    ring    supervisor → RT (struct aalr_abi_setpoint)
 *   AALR_ABI_TELEMETRY    ring    RT → logger, one record per cycle
 *                                 (struct aalr_abi_telemetry, ~65 s at 500 Hz)
 *   AALR_ABI_EVENTS       ring    RT → supervisor (struct aalr_abi_event)
 *   AALR_ABI_STATUS       status  RT → anyone (struct aalr_abi_status, seqlock)
 *   AALR_ABI_LEASE        raw     supervisor → RT (struct aalr_abi_lease)
 *
 * Every record is fixed-size, a multiple of 8 bytes, made of fixed-width
 * integers and IEEE doubles at their natural alignment, so amd64 and arm64
 * share one format; the sizes and offsets are asserted at compile time
 * below. Any change to a record or region changes AALR_ABI_VERSION, which
 * the segment's layout (region sizes) and each record carry, and attach
 * refuses a segment of another version. Units are in every field name.
 * Setpoints carry doubles on purpose: a NaN or Inf from a script must reach
 * the RT side's validation (and be refused there), not vanish in a
 * conversion.
 */
#ifndef AALR_ABI_H
#define AALR_ABI_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "aalr_shm.h"

#define AALR_ABI_VERSION 1u
#define AALR_ABI_MAX_ARMS 4u
#define AALR_ABI_MAX_ZONES 4u
#define AALR_ABI_REASON_LEN 96u

/* Region ids in the segment. */
enum aalr_abi_region {
	AALR_ABI_SETPOINTS = 1,
	AALR_ABI_TELEMETRY = 2,
	AALR_ABI_EVENTS = 3,
	AALR_ABI_STATUS = 4,
	AALR_ABI_LEASE = 5,
};

/* Ring capacities, records. Telemetry: 2^15 = 65.5 s at 500 Hz. */
#define AALR_ABI_SETPOINT_CAPACITY 256u
#define AALR_ABI_TELEMETRY_CAPACITY 32768u
#define AALR_ABI_EVENT_CAPACITY 1024u

/* ---- setpoints: supervisor → RT ---------------------------------------- */

enum aalr_abi_setpoint_kind {
	AALR_SP_ROW = 1,         /* start, or change at the next stroke boundary */
	AALR_SP_STOP = 2,        /* stop rowing at the next stroke end */
	AALR_SP_HOME = 3,        /* to centre_deg (all arms) at the homing speed */
	AALR_SP_TORQUE = 4,      /* on (no jump) / off, arms in arm_mask */
	AALR_SP_HEAT = 5,        /* zone targets; NaN-free, off = heater_on 0 */
	AALR_SP_MEDIUM = 6,      /* the medium the joints are in (tsafe's bound) */
	AALR_SP_FAULT_RESET = 7, /* refused while the cause persists */
	AALR_SP_HOLD = 8,        /* stop now (bounded deceleration) and hold */
};

enum aalr_abi_medium {
	AALR_MEDIUM_AIR = 0,
	AALR_MEDIUM_WATER = 1,
	AALR_MEDIUM_ROWING = 2,
};

struct aalr_abi_setpoint {
	uint64_t seq;            /* the sender's, from 1, +1 per setpoint */
	int64_t sent_mono_ns;    /* CLOCK_MONOTONIC when pushed */
	uint32_t kind;           /* enum aalr_abi_setpoint_kind */
	uint32_t arm_mask;       /* TORQUE: bit i = arm i; else ignored */
	uint32_t zone_mask;      /* HEAT: bit i = zone i */
	uint32_t on;             /* TORQUE, HEAT: 1 on, 0 off */
	/* ROW (the stroke), HOME (centre_deg) */
	double amplitude_deg;    /* peak to peak */
	double freq_hz;
	double offset_deg;       /* power/recovery asymmetry */
	double centre_deg;       /* stroke centre */
	uint32_t accel_reg;      /* 0 = constant speed, else the paper's alpha */
	uint32_t medium;         /* MEDIUM: enum aalr_abi_medium */
	double target_c[AALR_ABI_MAX_ZONES]; /* HEAT: per zone in zone_mask */
};

/* ---- events: RT → supervisor -------------------------------------------- */

enum aalr_abi_event_kind {
	AALR_EV_FAULT = 1,       /* a fault latched: code, reason */
	AALR_EV_FAULT_CLEARED = 2,
	AALR_EV_RESET_REFUSED = 3,
	AALR_EV_STATE = 4,       /* the RT state changed (value = new state) */
	AALR_EV_REJECTED = 5,    /* a setpoint refused: ref_seq, field, reason */
	AALR_EV_ACCEPTED = 6,    /* a setpoint applied (or scheduled): ref_seq */
	AALR_EV_STROKE = 7,      /* a stroke boundary passed (value = strokes) */
	AALR_EV_INFO = 8,        /* reason holds the text */
	AALR_EV_UNREACHABLE = 9, /* a zone's target is out of the heater's reach */
};

/* The RT side's fault codes (what latched; the reason says the detail). */
enum aalr_abi_fault {
	AALR_FAULT_NONE = 0,
	AALR_FAULT_SERVO_COMM = 1,     /* no valid reply within the servo timeout */
	AALR_FAULT_SERVO_HW_ERROR = 2, /* Alert / hardware error status bits */
	AALR_FAULT_PORT_LOST = 3,      /* the serial port went away */
	AALR_FAULT_SENSOR = 4,         /* a sensor latched a fault (tsens) */
	AALR_FAULT_SENSOR_STALE = 5,
	AALR_FAULT_MIN_TEMP = 6,
	AALR_FAULT_MAX_TEMP = 7,
	AALR_FAULT_HEATING_FAILED = 8,
	AALR_FAULT_RUNAWAY = 9,
	AALR_FAULT_DISAGREE = 10,
	AALR_FAULT_HEATER_LEASE = 11,  /* the PID stopped renewing the heater */
	AALR_FAULT_INVALID = 12,       /* a non-finite value inside the loop */
	AALR_FAULT_LEASE = 13,         /* the supervisor's lease expired */
	AALR_FAULT_OVERRUN = 14,       /* consecutive missed periods */
	AALR_FAULT_HEATER_IO = 15,     /* the heater line could not be written */
	AALR_FAULT_COUNT
};

struct aalr_abi_event {
	uint64_t seq;            /* RT's, from 1, +1 per event pushed or dropped */
	int64_t t_mono_ns;
	uint32_t kind;           /* enum aalr_abi_event_kind */
	uint32_t code;           /* FAULT*: enum aalr_abi_fault */
	uint64_t ref_seq;        /* REJECTED/ACCEPTED: the setpoint's seq */
	int32_t index;           /* arm or zone the event is about, -1 none */
	uint32_t value;          /* STATE: new state; STROKE: count; else 0 */
	char field[24];          /* REJECTED: the field refused, NUL-terminated */
	char reason[AALR_ABI_REASON_LEN]; /* NUL-terminated */
};

/* ---- telemetry: RT → logger, one per cycle ------------------------------ */

struct aalr_abi_arm_sample {
	int32_t goal_mdeg;       /* transmitted this cycle */
	int32_t present_mdeg;    /* from the last reply */
	int32_t velocity_mdeg_s;
	int32_t current_ma;
	uint8_t hw_error;        /* Hardware Error Status bits, last read */
	uint8_t alert;           /* Alert bit of the last reply */
	uint8_t torque_on;
	uint8_t reply_ok;        /* this cycle's reply arrived and parsed */
	uint32_t reserved;
};

struct aalr_abi_zone_sample {
	int32_t temp_mc;         /* the sample the PID used; INT32_MAX none */
	int32_t target_mc;       /* 0 when off */
	uint16_t duty_permille;  /* the PID's output */
	uint8_t heater_on;       /* the line's level this cycle */
	uint8_t fault;           /* enum aalr_abi_fault of the zone, 0 none */
	uint32_t sample_age_ms;  /* age of temp_mc; UINT32_MAX none */
};

struct aalr_abi_telemetry {
	uint64_t seq;            /* cycle number, from 1 */
	int64_t t_mono_ns;       /* the cycle's deadline */
	uint32_t wake_latency_ns;
	uint32_t step_ns;        /* the step's own time */
	uint32_t state;          /* enum aalr_abi_state */
	uint32_t fault;          /* enum aalr_abi_fault, latched; 0 none */
	int32_t phase_urad;      /* stroke phase, 0 .. 2*pi*1e6 */
	uint32_t strokes;        /* completed strokes */
	uint64_t overruns;
	struct aalr_abi_arm_sample arms[AALR_ABI_MAX_ARMS];
	struct aalr_abi_zone_sample zones[AALR_ABI_MAX_ZONES];
};

/* ---- status block: RT → anyone (seqlock) --------------------------------- */

enum aalr_abi_state {
	AALR_STATE_IDLE = 0,     /* torque off, heater off (start-up) */
	AALR_STATE_HOLD = 1,     /* holding position */
	AALR_STATE_ROWING = 2,
	AALR_STATE_STOPPING = 3, /* rowing to the next stroke end */
	AALR_STATE_HOMING = 4,
	AALR_STATE_FAULT = 5,    /* latched; outputs safe */
};

struct aalr_abi_arm_status {
	struct aalr_abi_arm_sample now;
	uint32_t servo_id;
	uint32_t comm_errors;    /* replies missed or refused, since start */
	uint32_t goal_clamps;    /* goals clamped to the arm's limits, since start */
	uint32_t reserved;
};

struct aalr_abi_zone_status {
	struct aalr_abi_zone_sample now;
	uint32_t unreachable;    /* tsafe: at full power below the target */
	uint32_t reserved;
};

struct aalr_abi_status {
	uint32_t abi_version;    /* AALR_ABI_VERSION */
	uint32_t state;          /* enum aalr_abi_state */
	uint32_t fault;          /* enum aalr_abi_fault, latched; 0 none */
	uint32_t medium;         /* enum aalr_abi_medium */
	char fault_reason[AALR_ABI_REASON_LEN];
	int64_t now_mono_ns;     /* when written */
	int64_t started_mono_ns;
	uint64_t cycles;
	uint64_t overruns;
	uint32_t period_ns;
	uint32_t wake_p99_ns;    /* over the last second */
	uint32_t wake_max_ns;    /* since start */
	uint32_t step_p99_ns;
	uint32_t step_max_ns;
	uint32_t n_arms;
	uint32_t n_zones;
	uint32_t degraded;       /* running without the RT it asked for */
	/* the stroke in force */
	double amplitude_deg;
	double freq_hz;
	double offset_deg;
	double centre_deg;
	uint32_t accel_reg;
	uint32_t strokes;
	/* the supervisor's lease, as RT sees it */
	uint32_t lease_age_ms;   /* UINT32_MAX: never renewed */
	uint32_t lease_expired;
	uint64_t telemetry_drops;
	uint64_t event_drops;
	uint64_t setpoints_applied;
	uint64_t setpoints_rejected;
	uint64_t last_setpoint_seq; /* the last one popped (applied or not) */
	struct aalr_abi_arm_status arms[AALR_ABI_MAX_ARMS];
	struct aalr_abi_zone_status zones[AALR_ABI_MAX_ZONES];
};

/* ---- lease: supervisor → RT --------------------------------------------- */

/* The supervisor renews it (counter + 1, then its clock) at least every
 * lease timeout / 4; RT judges it by when it saw the counter change, on its
 * own clock, so a supervisor's clock or a stuck writer cannot fake it. */
struct aalr_abi_lease {
	_Atomic uint64_t counter;
	_Atomic int64_t renewed_mono_ns;
	_Atomic int32_t holder_pid;   /* 0 when released */
	uint32_t reserved;
	uint64_t pad[13];             /* one 128-byte region */
};

/*
 * The segment layout for this ABI: fills @specs (AALR_ABI_N_REGIONS
 * entries) with the regions above. Returns AALR_ABI_N_REGIONS. [any]
 */
#define AALR_ABI_N_REGIONS 5u
uint32_t aalr_abi_layout(struct aalr_shm_region_spec specs[AALR_ABI_N_REGIONS]);

/* "servo-comm", "servo-hw-error", ... for an enum aalr_abi_fault; "?"
 * out of range. The names are a contract (status --json, logs). [any] */
const char *aalr_abi_fault_name(uint32_t code);
/* "idle", "hold", "rowing", "stopping", "homing", "fault". [any] */
const char *aalr_abi_state_name(uint32_t state);

/* ---- the format, fixed: the same numbers on every architecture ---------- */

_Static_assert(sizeof(struct aalr_abi_setpoint) == 104, "setpoint record");
_Static_assert(offsetof(struct aalr_abi_setpoint, kind) == 16, "setpoint.kind");
_Static_assert(offsetof(struct aalr_abi_setpoint, amplitude_deg) == 32, "setpoint.amplitude");
_Static_assert(offsetof(struct aalr_abi_setpoint, accel_reg) == 64, "setpoint.accel_reg");
_Static_assert(offsetof(struct aalr_abi_setpoint, target_c) == 72, "setpoint.target_c");
_Static_assert(sizeof(struct aalr_abi_event) == 160, "event record");
_Static_assert(offsetof(struct aalr_abi_event, ref_seq) == 24, "event.ref_seq");
_Static_assert(offsetof(struct aalr_abi_event, field) == 40, "event.field");
_Static_assert(offsetof(struct aalr_abi_event, reason) == 64, "event.reason");
_Static_assert(sizeof(struct aalr_abi_arm_sample) == 24, "arm sample");
_Static_assert(sizeof(struct aalr_abi_zone_sample) == 16, "zone sample");
_Static_assert(sizeof(struct aalr_abi_telemetry) == 208, "telemetry record");
_Static_assert(offsetof(struct aalr_abi_telemetry, arms) == 48, "telemetry.arms");
_Static_assert(offsetof(struct aalr_abi_telemetry, zones) == 144, "telemetry.zones");
_Static_assert(sizeof(struct aalr_abi_arm_status) == 40, "arm status");
_Static_assert(sizeof(struct aalr_abi_status) % 8 == 0, "status payload: 8-byte words");
_Static_assert(sizeof(struct aalr_abi_lease) == 128, "lease region");
_Static_assert(sizeof(struct aalr_abi_setpoint) % 8 == 0 && sizeof(struct aalr_abi_event) % 8 == 0 &&
		       sizeof(struct aalr_abi_telemetry) % 8 == 0,
	       "ring records are multiples of 8 bytes");

#endif /* AALR_ABI_H */

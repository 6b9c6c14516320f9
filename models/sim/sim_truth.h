/* SPDX-License-Identifier: MIT */
/*
 * sim_truth: aalr-sim's ground truth, the payload of the status block in its
 * own POSIX shared-memory segment (default "/aalr-sim", one region of kind
 * AALR_SHM_KIND_STATUS with id SIM_TRUTH_REGION_ID). The simulator writes it
 * after every plant step; tests and the supervisor's trial-speed check
 * attach the segment read-only and read it with aalr_status_read(). The
 * controller never reads it: it is what the robot's sensors cannot tell.
 *
 * Fixed size, 8-byte fields (the status block copies words), units in the
 * names. A change of layout bumps SIM_TRUTH_VERSION, and attach checks the
 * payload size.
 */
#ifndef SIM_TRUTH_H
#define SIM_TRUTH_H

#include <stdint.h>

#define SIM_TRUTH_VERSION 3u
#define SIM_TRUTH_REGION_ID 1u
#define SIM_TRUTH_DEFAULT_SHM "/aalr-sim"
#define SIM_TRUTH_ARMS 4
#define SIM_TRUTH_ZONES 4

/* zone faults, sim_truth_zone.faults */
#define SIM_FAULT_SENSOR_FROZEN 0x1u
#define SIM_FAULT_SENSOR_DETACHED 0x2u
#define SIM_FAULT_SENSOR_CRC 0x4u
#define SIM_FAULT_HEATER_DISCONNECTED 0x8u

struct sim_truth_arm {
	uint32_t servo_id;
	int32_t direction;        /* 1 or -1 */
	uint32_t hw_error;        /* the servo's Hardware Error Status */
	uint32_t silent;          /* servo-silent is on */
	double servo_deg;         /* the shaft, 0..360 (2048 pulses = 180) */
	double stroke_deg;        /* direction x (servo - zero offset) */
	double vel_dps;           /* the shaft's speed */
	double load_nm;           /* the water and the joints on the shaft, shaft frame */
	double kappa;             /* the paddle's area fraction */
	uint32_t clamped;         /* in the stiffness fixture (sim_clamp_torque) */
	uint32_t zone;            /* the zone whose joints these are, 1..4; 0 none */
	double clamp_deg;         /* the shaft's angle when the clamp closed */
	double joint_liquid;      /* the arm's joints' liquid fraction, 0..1 */
	double joint_k_nm_rad;    /* their K_J now (tmodel_joint_stiffness, rowing plane) */
	double clamp_nm;          /* the clamped joint's torque on the shaft, shaft frame; 0 unclamped */
};

struct sim_truth_zone {
	uint32_t heater_on;       /* the heater heats now: file "1", writer alive, connected */
	uint32_t writer_alive;    /* someone holds the value file's writer lock */
	uint32_t faults;          /* SIM_FAULT_* */
	uint32_t pad;
	double base_c, heater_c, gallium_c, cover_c; /* the model's nodes (one joint) */
	double liquid;            /* the gallium's liquid fraction, 0..1 */
	double sensor_c;          /* what the sensor reads now (lagged cover, or ambient when detached) */
	double written_c;         /* the value in the last w1_slave file written (1/16 degC steps) */
	double on_s;              /* total time heated */
	uint64_t sensor_writes;   /* w1_slave files written */
	uint64_t bad_values;      /* polls of a value file that held neither "0" nor "1" */
};

struct sim_truth {
	uint32_t version;         /* SIM_TRUTH_VERSION */
	uint32_t pid;             /* the simulator's */
	uint32_t n_arms, n_zones;
	uint64_t steps;           /* plant steps of 1 ms */
	uint64_t late_steps;      /* steps that started a whole period or more late */
	uint64_t skipped_steps;   /* periods given up when further behind than the catch-up bound */
	uint64_t step_ns_max;     /* the plant step's wall time, worst so far */
	double t_s;               /* plant time */
	double body_x_m, body_y_m, body_psi_rad; /* the pool's frame (rail: x only) */
	double body_speed_mps;    /* surge */
	double body_fx_n;         /* the arms' force on the body, surge */
	uint32_t medium;          /* enum sim_medium now: 0 air, 1 water, 2 rowing */
	uint32_t medium_changes;  /* medium commands applied */
	double ambient_c;         /* the medium's temperature now */
	uint64_t bus_rx_bytes, bus_tx_bytes, bus_replies, bus_replies_silenced;
	struct sim_truth_arm arm[SIM_TRUTH_ARMS];
	struct sim_truth_zone zone[SIM_TRUTH_ZONES];
};

#endif /* SIM_TRUTH_H */

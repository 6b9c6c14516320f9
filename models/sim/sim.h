/* SPDX-License-Identifier: MIT */
/*
 * sim: the plant aalr-sim runs, as a library testable without processes.
 *
 * One plant step (SIM_STEP_S, 1 ms): the emulated servos (models/dxl_emu,
 * the bus side) move under the load they were left; each arm's water and
 * joints (models/swim's coupling step, with the emulator's shaft as the
 * arm's servo: one servo state) give the load for the next step and push
 * the body; each heater zone's VSJ (models/thermal) heats while its heater
 * is on. Arm N of the config is swim's arm N (+45, -45, +135, -135 deg);
 * the stroke angle is direction x (shaft - zero offset).
 *
 * Around the plant, the robot's interfaces as files (sim_heater_*, sim_w1_*)
 * and the run-time fault commands (sim_cmd_*). aalr-sim (sim_main.c) owns
 * the threads, the pty, the FIFO and the shared memory.
 *
 * Not thread-safe: one owner at a time (aalr-sim serialises the bus thread,
 * the step thread and the command handler with one mutex). Allocates in
 * sim_plant_new() only.
 */
#ifndef SIM_H
#define SIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#include "dxl_emu.h"
#include "sim_truth.h"

#define SIM_STEP_S 0.001
#define SIM_MAX_ARMS 4u
#define SIM_MAX_ZONES 4u
#define SIM_PATH_SIZE 128u

enum sim_medium {
	SIM_MEDIUM_AIR = 0,    /* no water on the arms; still air on the joints */
	SIM_MEDIUM_WATER = 1,  /* still water */
	SIM_MEDIUM_ROWING = 2, /* water; the joints cooled as by rowing water */
};

enum sim_body {
	SIM_BODY_RAIL = 0,
	SIM_BODY_HELD = 1,
	SIM_BODY_PLANAR = 2,
};

struct sim_arm_config {
	uint8_t servo_id;       /* 0..252, distinct */
	int direction;          /* 1 or -1 */
	double zero_offset_deg; /* the shaft's position at stroke angle 0, 0..360 */
	unsigned zone;          /* the zone whose joint model is this arm's joints, 1..n_zones;
				 * 0 none: the joints keep initial_c's phase */
};

struct sim_zone_config {
	char value_file[SIM_PATH_SIZE];  /* the heater's value file (the controller writes it) */
	char sensor_path[SIM_PATH_SIZE]; /* the w1_slave (or temperature) file it writes */
	bool temperature_file;           /* write the "temperature" file's format (mC) */
};

/* The simulator's own configuration, independent of the INI format. */
struct sim_config {
	unsigned n_arms, n_zones;       /* 1..4, 0..4 */
	struct sim_arm_config arm[SIM_MAX_ARMS];
	struct sim_zone_config zone[SIM_MAX_ZONES];
	uint32_t baud;                  /* the servos' Baud Rate (dxl_baud_code's table) */
	double initial_c;               /* the joints at start, -20..60 */
	double ambient_c;               /* air or water, -20..50 */
	enum sim_medium medium;
	enum sim_body body;
	bool wire_pacing;               /* replies at the baud's byte time */
	uint32_t latency_timer_ms;      /* charged per reply burst, 0..255 */
	uint32_t sensor_period_ms;      /* between w1_slave files, 100..10000 */
	char state_dir[SIM_PATH_SIZE];  /* the lock and the FIFO */
	char link[SIM_PATH_SIZE];       /* the pty's symlink */
	char truth_shm[64];             /* the ground truth's segment, "/name" */
	struct dxl_emu_faults emu_faults; /* aalr-dxl-sim's switches, for the whole bus (0: off) */
	bool clamp;                     /* the arms start in the stiffness fixture (sim_clamp_torque) */
};

/* The defaults: four arms IDs 1-4 (directions +1, -1, +1, -1, zero 180,
 * zone 0), no zone, no clamp, 1 Mbaud, 20 degC air and joints, rail, pacing on, 1 ms latency
 * timer, 750 ms sensor period (a DS18B20's conversion), /tmp/aalr-sim,
 * its "dxl" link, SIM_TRUTH_DEFAULT_SHM. [any] */
void sim_config_default(struct sim_config *c);

/* 0, or -EINVAL with *@why (static) naming what is out of range. NaN and
 * Inf are out of every range. [any] */
int sim_config_check(const struct sim_config *c, const char **why);

struct sim_plant;

/* A plant for @c (checked as sim_config_check does), at rest: shafts at
 * their zero offsets, torque off, joints at initial_c (liquid above the
 * melting point, solid below). *@out on success; free with
 * sim_plant_free(). 0, -EINVAL (reason in @err) or -ENOMEM. [init] */
int sim_plant_new(struct sim_plant **out, const struct sim_config *c, char *err, size_t errlen);
void sim_plant_free(struct sim_plant *p);

/* The emulator the bus serves: owned by @p, valid while it lives. [any] */
struct dxl_emu *sim_plant_emu(struct sim_plant *p);

/* One step of SIM_STEP_S with zone z's heater value @heater_on[z] (file
 * "1" and its writer alive; n_zones entries, NULL: all off). A
 * disconnected heater does not heat whatever the file says. [rt] */
void sim_plant_step(struct sim_plant *p, const bool *heater_on, const bool *writer_alive);

/* What zone @z's sensor reads now: the lagged cover temperature, or the
 * ambient when detached. NaN for no such zone. [rt] */
double sim_plant_sensor_c(const struct sim_plant *p, unsigned z);

/* Zone @z's faults now (SIM_FAULT_*), 0 for no such zone. [rt] */
uint32_t sim_plant_zone_faults(const struct sim_plant *p, unsigned z);

/* Note that @temp_c was written to zone @z's sensor file. [rt] */
void sim_plant_note_written(struct sim_plant *p, unsigned z, double temp_c);

/* Count bus traffic and late steps into the truth. [rt] */
void sim_plant_note_bus(struct sim_plant *p, uint64_t rx_bytes, uint64_t tx_bytes,
			uint64_t replies, uint64_t silenced);
void sim_plant_note_timing(struct sim_plant *p, uint64_t late, uint64_t skipped,
			   uint64_t step_ns);

/* Whether the status packet starting at @data (@len bytes from there, at
 * least its first 5) comes from a servo that is silent now: its bytes never
 * reach the wire. (The split switch cuts packets anywhere: the caller walks
 * the reply stream packet by packet.) [rt] */
bool sim_plant_reply_silenced(const struct sim_plant *p, const uint8_t *data, size_t len);

/* The ground truth now. [rt] */
void sim_plant_truth(const struct sim_plant *p, struct sim_truth *out);

/*
 * The stiffness fixture (models.md 3, "The stiffness probe"): the paper's
 * rig (P, Fig. 4c) around each arm. The clamp holds the links in the pose
 * they had when it closed, so the water and the body no longer act on the
 * servo; what the servo feels is the joint bent by its deflection from the
 * angle it had then: tau = -K_J(liquid) x deflection on the shaft
 * (tmodel_joint_stiffness()'s K_J in the rowing plane, linear: the probe
 * stays below the solid gallium's yield moment). The arm's joints are its
 * zone's model (sim_arm_config.zone), else initial_c's phase.
 *
 * The torque for @liquid (0..1) and @deflection_deg (shaft degrees from the
 * clamped angle, |d| <= 90), N m: 0, or -EINVAL (NaN, Inf or out of range),
 * *@torque_nm untouched then. [any]
 */
int sim_clamp_torque(double liquid, double deflection_deg, double *torque_nm);

/* A run-time fault command, one FIFO line:
 *	servo-silent ID on|off       the servo hears but never answers
 *	hw-error ID BITS             raise Hardware Error Status BITS (1..0xff)
 *	sensor-frozen ZONE on|off    the sensor stops answering: a read of its file
 *	                             hangs, as on a hung 1-Wire bus
 *	sensor-detached ZONE on|off  the sensor reads the ambient
 *	sensor-crc ZONE on|off       the sensor file says crc=.. NO
 *	heater-disconnected ZONE on|off  the heater does not heat
 *	clamp on|off                 every arm into the stiffness fixture at its
 *	                             present angle (sim_clamp_torque), or out
 *	medium air|water|rowing AMBIENT_C  the robot into that medium at AMBIENT_C
 *	                             (a whole number, SIM_AMBIENT_MIN_C..MAX_C, as
 *	                             [sim] ambient_c): the joints' h and ambient,
 *	                             the arms' and the body's fluid (the lab
 *	                             assistant who puts the melted robot in the
 *	                             water and takes the frozen one out)
 * IDs 0..252, zones 1..4, numbers decimal or 0x hex (AMBIENT_C decimal,
 * an optional '-'). */
enum sim_cmd_kind {
	SIM_CMD_SERVO_SILENT = 1,
	SIM_CMD_HW_ERROR,
	SIM_CMD_SENSOR_FROZEN,
	SIM_CMD_SENSOR_DETACHED,
	SIM_CMD_SENSOR_CRC,
	SIM_CMD_HEATER_DISCONNECTED,
	SIM_CMD_CLAMP,
	SIM_CMD_MEDIUM,
};

/* The ambient's range, [sim] ambient_c and the medium command alike. */
#define SIM_AMBIENT_MIN_C (-20)
#define SIM_AMBIENT_MAX_C 50

struct sim_cmd {
	enum sim_cmd_kind kind;
	uint32_t target;  /* servo ID, or zone 1..4; clamp: 0 */
	bool on;
	uint8_t bits;     /* hw-error */
	enum sim_medium medium; /* medium */
	int32_t ambient_c;      /* medium: SIM_AMBIENT_MIN_C..SIM_AMBIENT_MAX_C */
};

/* Parse one line (no newline, or one at the end) strictly: the command
 * word, its operands, nothing else, single blanks or tabs between. 0, or
 * -EINVAL with *@why (static) saying what is wrong; *@out untouched then. [any] */
int sim_cmd_parse(const char *line, struct sim_cmd *out, const char **why);

/* Apply @c to @p: 0, or -ENOENT (*@why: no such servo / zone in this
 * plant), -EINVAL (*@why: a command sim_cmd_parse() would not give, such
 * as a medium or ambient out of range), nothing changed. A medium applies
 * from the next step on: the joints keep their heat and phase (fully
 * melted gallium put in 20 degC water stays supercooled), only the
 * surroundings change. [rt] */
int sim_plant_command(struct sim_plant *p, const struct sim_cmd *c, const char **why);

/*
 * The heater value file as the plant reads it. The controller's heater
 * driver holds an OFD write lock on the file while it lives (heater.h); a
 * "1" counts only while that lock is held, so a SIGKILLed writer's "1" is
 * off (the pull-down's job on the robot). Absent or unreadable: off.
 */
struct sim_heater_in {
	int fd;
	dev_t dev;
	ino_t ino;
	uint32_t polls;
	uint64_t bad_values;  /* content neither "0" nor "1" (counted as off) */
};

void sim_heater_in_init(struct sim_heater_in *h);

/* Poll @path: *@on is true when it holds "1" (with or without a newline)
 * and *@writer_alive. Reopens the file when it was replaced (checked every
 * 100 polls) or not yet there. 0, or -errno of a file that cannot be read
 * (then both false). [any; a pread and an fcntl per call] */
int sim_heater_poll(struct sim_heater_in *h, const char *path, bool *on, bool *writer_alive);
void sim_heater_in_close(struct sim_heater_in *h);

/* A DS18B20 w1_slave text for @temp_c (rounded to 1/16 degC, as the 12-bit
 * conversion): the scratchpad with its Dallas CRC-8, "crc=xx YES" (or a
 * wrong CRC and "NO" when @crc_bad), then "t=" in mC as w1_therm computes
 * it. Written to @buf (at least 80 bytes); its length, or -ERANGE (outside
 * the DS18B20's -55..125 degC, NaN included) or -ENOSPC. [any] */
int sim_w1_format(char *buf, size_t len, double temp_c, bool crc_bad);

/* The value w1_slave's "t=" gives for @temp_c, mC. [any] */
int32_t sim_w1_mC(double temp_c);

/* Write zone @zc's sensor file atomically (a temporary file in the same
 * directory, then rename): readers see the old file or the new one. 0 or
 * -errno. [init: file I/O, aalr-sim's main thread] */
int sim_w1_write(const struct sim_zone_config *zc, double temp_c, bool crc_bad);

/*
 * A frozen sensor: zone @zc's sensor file replaced (rename) by a FIFO that
 * nobody writes, so a reader's open() blocks, as a read of w1_slave never
 * returns while the 1-Wire bus hangs. A regular file that is merely not
 * rewritten would not do: on the robot every read of w1_slave is a fresh
 * conversion, so the reader could not tell it from a steady temperature.
 * sim_w1_release() lets a reader blocked on it go (it reads end of file);
 * sim_w1_write() then puts a regular file back. 0 or -errno. [init]
 */
int sim_w1_hang(const struct sim_zone_config *zc);
void sim_w1_release(const struct sim_zone_config *zc);

/*
 * The wire: a pty moves bytes at memory speed, a 1 Mbaud line at 10 us a
 * byte (start, 8 data, stop). Half duplex: the instruction occupies the
 * line for its bytes, then each reply after its Return Delay Time for its
 * bytes. Then the USB adapter (sim_wire_usb()).
 */
struct sim_wire {
	int64_t byte_ns;       /* 0: no pacing */
	int64_t latency_ns;    /* 0: no adapter modelled */
	int64_t busy_until_ns; /* the line is in use until then */
	int64_t timer_ns;      /* the latency timer's last restart */
};

/* An FTDI USB packet's data: 64 bytes less the 2 modem status bytes. */
#define SIM_WIRE_USB_DATA 62u

void sim_wire_init(struct sim_wire *w, uint32_t baud, bool pacing, uint32_t latency_timer_ms);

/* @n bytes from the host read at @now_ns: when their last byte has crossed
 * the line. [any] */
int64_t sim_wire_receive(struct sim_wire *w, int64_t now_ns, size_t n);

/* A reply of @len bytes due @delay_ns after the instruction ended at
 * @end_ns: when its last byte has crossed the line. [any] */
int64_t sim_wire_reply(struct sim_wire *w, int64_t end_ns, int64_t delay_ns, size_t len);

/*
 * The FTDI adapter between the line and the host (FT232R/BM, as in the
 * U2D2; FTDI AN232B-04, "Small Amounts of Data and End of Buffer
 * Conditions"): it sends a USB packet when its buffer holds 62 data bytes,
 * or when its latency timer, which measures the time since it last sent
 * to the host and restarts at every packet, runs out (with whatever it
 * holds, or the 2 status bytes alone: the host keeps polling, so on an
 * idle line the timer runs out every latency_ns). A reply that ends at a
 * random time so waits 0 .. latency_ns, not always latency_ns; bytes past
 * a full packet wait for the timer the full packet restarted. @n bytes
 * that finished crossing the line at @arrive_ns[i] (non-decreasing, each
 * call's after the last one's deliveries, as aalr-sim serves one
 * instruction at a time) reach the host at @deliver_ns[i]. latency_ns 0:
 * as they arrive. [any]
 */
void sim_wire_usb(struct sim_wire *w, const int64_t *arrive_ns, int64_t *deliver_ns, size_t n);

#endif /* SIM_H */

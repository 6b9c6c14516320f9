/* SPDX-License-Identifier: MIT */
/*
 * rtapp: the aalr-rt process's parts, between its command line (main.c)
 * and the pieces it drives (rt/ctrl's core, rt/task, the dxl bus, heater,
 * tsens, the /aalr segment).
 *
 *   app_conf.c     struct aalr_conf -> every other module's config    [init]
 *   app_bringup.c  open and check the bus, servos, heaters, sensors,
 *                  the segment; close them again                       [init]
 *   app_cycle.c    one RT cycle, in ctrl.h's order                     [rt]
 *   app_status.c   `aalr-rt status`: the status block as text or JSON  [init]
 *
 * One struct rtapp per process, statically allocatable; the RT thread owns
 * everything in it but the atomics the main thread uses to ask for a
 * shutdown and to watch the state.
 */
#ifndef RTAPP_H
#define RTAPP_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "aalr_abi.h"
#include "aalr_client.h"
#include "aalr_conf.h"
#include "aalr_ring.h"
#include "aalr_rt.h"
#include "aalr_shm.h"
#include "aalr_status.h"
#include "ctrl.h"
#include "dxl.h"
#include "heater.h"
#include "tsens.h"

/* The status read each cycle: Present Current (126, 2 bytes), Present
 * Velocity (128, 4), Present Position (132, 4). */
#define RTAPP_READ_ADDR DXL_ADDR_PRESENT_CURRENT
#define RTAPP_READ_LEN 10u

/* The one-byte reads that take a split slot of their own instead of the
 * status read (each asked for some arms): Hardware Error Status (70), then
 * Bus Watchdog (98) for the same arms in the next slot (the control table
 * has undefined addresses between them, and a read spanning one is an
 * Access Error), and Torque Enable (64) after a torque-on. */
enum rtapp_slot {
	RTAPP_SLOT_HW = 0,
	RTAPP_SLOT_WATCHDOG,
	RTAPP_SLOT_TORQUE,
	RTAPP_SLOT_COUNT,
	RTAPP_SLOT_STATUS = RTAPP_SLOT_COUNT, /* the status read */
};

/* Torque Enable read-backs of one torque-on that may go unanswered (a
 * late or lost reply on a loaded line) before it counts as failed; each
 * one asked again after a status read, so the arms' replies (and their
 * timeouts) go on meanwhile: about 0.1 s at 500 Hz. */
#define RTAPP_TORQUE_ASKS 25u

/* Every config aalr-rt derives from the file (app_conf.c). */
struct rtapp_config {
	struct ctrl_config ctrl;
	struct aalr_rt_config rt;
	struct aalr_rt_process_config process;
	struct dxl_link_config link;
	uint32_t return_delay_us, margin_us;
	uint32_t latency_timer_ms;        /* [bus] latency_timer_ms */
	uint32_t watchdog_units;          /* of 20 ms */
	bool blocking;                    /* [bus] mode = blocking */
	uint32_t n_arms;                  /* as ctrl.n_arms */
	uint8_t servo_id[CTRL_MAX_ARMS];
	int32_t lo_raw[CTRL_MAX_ARMS], hi_raw[CTRL_MAX_ARMS]; /* Min/Max Position Limit */
	uint32_t n_zones;                 /* as ctrl.n_zones, zones compacted in file order */
	struct heater_config heater[CTRL_MAX_ZONES];
	struct tsens_config sensor[CTRL_MAX_ZONES][CTRL_MAX_SENSORS];
	uint32_t sensor_period_ms[CTRL_MAX_ZONES];
	uint32_t n_sensors[CTRL_MAX_ZONES];
	struct aalr_client_where where;
	bool use_group;
	char group[32];
	int cpu;                          /* -1 none */
};

/* Derive @out from @c (pointers in @out point into @c: keep it). 0, or
 * -EINVAL with the reason (ctrl_config_check()'s, a group that does not
 * exist). [init] */
int rtapp_config_from_conf(struct rtapp_config *out, const struct aalr_conf *c,
			   bool allow_degraded, char *err, size_t errlen);

/* The bus's share of a period. A cycle puts on the wire one Sync Write of
 * the goals (14 + 5 n bytes), one Sync Read of the status block (14 + n)
 * and n status packets (21 each): 136 bytes for four servos. Each byte is
 * 10 bits; the replies wait the servos' Return Delay Time each and the
 * adapter's latency timer once. */
struct rtapp_bus_budget {
	uint32_t bytes;
	int64_t wire_ns, delay_ns, latency_ns;
	int64_t total_ns;                 /* the sum: what a period must hold */
};

void rtapp_bus_budget(const struct rtapp_config *cfg, struct rtapp_bus_budget *b); /* [any] */

/* A warning for a bus that cannot carry a cycle in the period: true with
 * the text in @buf ("bus: 4 servo(s) need 136 bytes a cycle, ..."), false
 * (and "") when it fits. [any] */
bool rtapp_bus_budget_warning(const struct rtapp_config *cfg, char *buf, size_t len);

/* What the main thread asks of the RT thread (rtapp.cmd). */
enum rtapp_cmd {
	RTAPP_CMD_NONE = 0,
	RTAPP_CMD_STOP,       /* heaters off; a rowing stroke on to its end, then hold */
	RTAPP_CMD_HOLD,       /* brake and hold now */
	RTAPP_CMD_TORQUE_OFF, /* every arm's torque off */
};

struct rtapp {
	const struct rtapp_config *cfg;
	struct ctrl ctrl;
	struct ctrl_inputs in;
	struct ctrl_outputs out;
	struct dxl_bus *bus;
	struct heater *heater[CTRL_MAX_ZONES];
	struct tsens_reader *reader[CTRL_MAX_ZONES][CTRL_MAX_SENSORS];
	int port_lock;                    /* fd holding the port's flock, -1 none */
	char link_warning[320];           /* dxl_link_info's, for main to show; "" none */
	struct aalr_shm *shm;
	struct aalr_ring setpoints, telemetry, events;
	struct aalr_status status;
	const struct aalr_abi_lease *lease;
	/* the bus between cycles */
	uint8_t rx[CTRL_MAX_ARMS * RTAPP_READ_LEN];
	int results[CTRL_MAX_ARMS];
	bool read_pending;
	enum rtapp_slot read_slot;        /* what the pending request reads: the
					   * status, or one byte of the asked arms */
	bool read_is_hw;                  /* read_slot is one of the byte slots
					   * (not the status read); the name is
					   * older than the watchdog's and torque's
					   * slots, and tests/vm reads it */
	bool asked[RTAPP_SLOT_COUNT][CTRL_MAX_ARMS]; /* split: for a slot to come */
	bool hw_valid[CTRL_MAX_ARMS];
	uint8_t hw_error[CTRL_MAX_ARMS];
	bool wd_valid[CTRL_MAX_ARMS];
	int8_t bus_watchdog[CTRL_MAX_ARMS];
	int32_t torque_goal[CTRL_MAX_ARMS]; /* the goal sent with a torque-on */
	int torque_result[CTRL_MAX_ARMS];   /* its Torque Enable read, for
					     * ctrl_torque_done() */
	bool torque_answered[CTRL_MAX_ARMS];
	uint32_t torque_asks[CTRL_MAX_ARMS]; /* read-backs asked for it */
	bool status_first;                /* the next slot is the status read
					   * (a read-back is asked again after it) */
	bool heater_error[CTRL_MAX_ZONES];
	struct aalr_abi_setpoint sp_buf[CTRL_MAX_SETPOINTS];
	struct aalr_abi_status st_buf;
	/* counts */
	uint64_t last_index;
	uint32_t last_step_ns;
	uint64_t telemetry_drops, event_drops;
	uint64_t cycles;
	_Atomic bool degraded;            /* set by main after the task started */
	int32_t pid;
	/* main thread <-> RT thread */
	_Atomic int cmd;                  /* enum rtapp_cmd, consumed by the cycle */
	_Atomic uint32_t state;           /* ctrl_state() after each cycle */
	_Atomic uint32_t torque_arms;     /* bit per arm with torque on */
	_Atomic uint64_t cycles_done;
};

/* Open everything of @cfg into @a (zeroed first) in an order that leaves
 * nothing behind on failure: the segment (refused when another live
 * aalr-rt holds it), the bus (each servo pinged and its model checked,
 * torque off, the RAM/EEPROM settings and the Bus Watchdog written), the
 * heaters (off), the sensor readers, then ctrl_init(). The segment is
 * formatted but not published (rtapp_publish()). 0 or -errno with a
 * one-line reason; on failure everything opened is closed again. [init] */
int rtapp_open(struct rtapp *a, const struct rtapp_config *cfg, char *err, size_t errlen);

/* Publish the segment (attachers may come) and start ctrl's clock: call
 * just before the RT task starts. [init] */
int rtapp_publish(struct rtapp *a, char *err, size_t errlen);

/* Close everything: heaters off and released, readers stopped, the bus
 * closed (torque as the RT thread left it), the segment removed. Only
 * after the RT thread stopped. Accepts a partly opened @a. [init] */
void rtapp_close(struct rtapp *a);

/* The RT task's step: one cycle (ctrl.h's order). @ctx is a struct rtapp.
 * [rt] */
void rtapp_cycle(void *ctx, const struct aalr_rt_cycle *cy);

/* The same with the pieces a test gives: the cycle at @now_ns, @wake_ns
 * after it, overrun or not. [rt] */
void rtapp_cycle_at(struct rtapp *a, int64_t now_ns, int64_t wake_ns, bool overrun);

/* `aalr-rt status`: print @st as text, or as one JSON object with @json.
 * 0 or -EIO. [init] */
int rtapp_print_status(FILE *f, const struct aalr_abi_status *st, bool json);

#endif /* RTAPP_H */

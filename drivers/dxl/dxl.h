/* SPDX-License-Identifier: MIT */
/*
 * dxl: a DYNAMIXEL Protocol 2.0 bus on a serial line.
 *
 * The link (dxl_link.c) opens the U2D2 through libserialport or a
 * pseudo-terminal through termios; the bus (dxl_bus.c) runs transactions on
 * it and keeps each servo's state. Packets and the control table come from
 * dxl_proto.h, which this header includes.
 *
 * Errors are 0 or a count on success, -errno otherwise.
 */
#ifndef DXL_H
#define DXL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dxl_proto.h"

/* ---- the serial link (dxl_link.c): a U2D2 through libserialport, or a
 * pseudo-terminal through termios (libserialport cannot open ptys: it needs
 * a sysfs entry and modem-line ioctls). Setup is [init]; the RT path then
 * does its own ppoll/read/write on the descriptor with deadlines. ---- */

#define DXL_U2D2_VID 0x0403u
#define DXL_U2D2_PID 0x6014u

struct dxl_port_desc {
	char name[64];        /* /dev/ttyUSB0 */
	char description[96]; /* USB product string, or the port's description */
	uint16_t vid, pid;    /* 0 when not USB */
	char serial[64];      /* USB serial number, "" when unknown */
};

/* Serial ports the system has (libserialport). Returns how many were
 * written to @ports (at most @max) or -errno. [init] */
int dxl_link_list(struct dxl_port_desc *ports, size_t max);

struct dxl_link_config {
	const char *path;       /* device, /dev/serial/by-id/... or a pty; NULL: find by USB id */
	uint16_t vid, pid;      /* path NULL: the adapter to look for (0, 0: the U2D2) */
	const char *serial;     /* path NULL: its USB serial number; NULL: any */
	uint32_t baud;          /* 9600 .. 4500000 */
	bool set_latency_timer; /* write 1 ms when the FTDI latency timer is above it */
};

struct dxl_link_info {
	char path[128];          /* the device opened (symlinks resolved) */
	bool pty;                /* opened with termios as a pseudo-terminal */
	char description[96];
	int latency_timer_ms;    /* the FTDI latency timer, -1 when the port has none */
	char warning[320];       /* "" or one line to show the operator */
};

struct dxl_link;

/*
 * Open the port of @cfg, raw 8N1 at @cfg->baud, non-blocking, input
 * flushed; report in @info (may be NULL). On success *@out is set; free
 * with dxl_link_close(). Returns 0 or -EINVAL (baud, arguments), -ENOENT
 * (no such path), -ENODEV (no adapter with that USB id/serial), -EACCES,
 * -EBUSY or another -errno; @err holds a one-line reason.
 */
int dxl_link_open(struct dxl_link **out, const struct dxl_link_config *cfg,
		  struct dxl_link_info *info, char *err, size_t errlen);

/* Close; accepts NULL. [init] */
void dxl_link_close(struct dxl_link *l);

/*
 * The device went away (USB adapter unplugged, or the pty's other end
 * closed): every call since answers -ENODEV. [any]
 */
bool dxl_link_lost(const struct dxl_link *l);

/*
 * Close the port and open it again from the configuration it was opened
 * with: the same path, or the USB adapter found again by VID:PID (and
 * serial), wherever it came back. 0, or dxl_link_open's codes with @err;
 * the link stays lost until this succeeds. [init]
 */
int dxl_link_reopen(struct dxl_link *l, struct dxl_link_info *info, char *err, size_t errlen);

uint32_t dxl_link_baud(const struct dxl_link *l);     /* [any] */
/* Time of one byte on the wire (10 bits) in ns. [any] */
int64_t dxl_link_byte_ns(const struct dxl_link *l);

/* Write all @n bytes by @deadline_ns (CLOCK_MONOTONIC). 0, -ETIMEDOUT,
 * -ENODEV (the port is lost) or -errno. [rt] */
int dxl_link_write(struct dxl_link *l, const uint8_t *buf, size_t n, int64_t deadline_ns);

/* Read what is there, waiting until at least one byte arrives or
 * @deadline_ns passes. Returns bytes read (> 0), -ETIMEDOUT, -ENODEV (the
 * port is lost) or -errno. [rt] */
int dxl_link_read(struct dxl_link *l, uint8_t *buf, size_t cap, int64_t deadline_ns);

/* Drop input not read yet (late bytes of a timed-out reply). 0 or -errno. [rt] */
int dxl_link_discard_input(struct dxl_link *l);

/* ---- the bus (dxl_bus.c): transactions on a link, per-servo state ----
 * Every transaction discards stale input first, sends, and waits for its
 * status packets until a deadline computed from the bytes on the wire, the
 * Return Delay Time and a margin. The servo-loop calls (read, write,
 * sync read, sync write) are [rt]: no allocation, only the link's syscalls.
 * Results: 0 (or a count), -ETIMEDOUT (no status by the deadline), -EIO
 * (bad CRC), -EPROTO (not the reply asked for), -EREMOTEIO (the servo
 * answered with an error number: see dxl_bus_servo()->last_error), -ENODEV
 * (the port is lost: dxl_bus_reopen()). */

#define DXL_BUS_MAX_SERVOS 16u

struct dxl_servo_state {
	uint8_t id;
	bool known;             /* has answered at least once */
	uint8_t last_error;     /* error byte of its last status packet */
	bool alert;             /* the Alert bit in its last status packet */
	uint8_t hw_error;       /* Hardware Error Status as last read */
	uint64_t tx, rx;        /* instructions addressed to it, statuses from it */
	uint64_t crc_errors, timeouts, errors;
	int64_t last_good_ns;   /* CLOCK_MONOTONIC of its last good status */
};

struct dxl_bus;

/* Open the link of @cfg as a bus (see dxl_link_open()). [init] */
int dxl_bus_open(struct dxl_bus **out, const struct dxl_link_config *cfg,
		 struct dxl_link_info *info, char *err, size_t errlen);
void dxl_bus_close(struct dxl_bus *b);

/* The port went away (unplugged): transactions answer -ENODEV. [any] */
bool dxl_bus_lost(const struct dxl_bus *b);

/* Open the port again (dxl_link_reopen()); the parser starts afresh and the
 * servos' state is kept. What the servos lost with the power is the
 * caller's to restore (dxl_bus_recover()). [init] */
int dxl_bus_reopen(struct dxl_bus *b, struct dxl_link_info *info, char *err, size_t errlen);

/* The Return Delay Time the servos use (us; the factory's is 500) and the
 * extra margin of every deadline (us; default 2000, for USB turnaround). */
void dxl_bus_set_timing(struct dxl_bus *b, uint32_t return_delay_us, uint32_t margin_us);

/* The parser's counters: frames, CRC errors, resyncs (bytes skipped) and
 * impossible lengths, over the bus's life (not per servo: garbage has no
 * sender). [any] */
void dxl_bus_counts(const struct dxl_bus *b, struct dxl_parser_counts *c);

/* State of servo @id (NULL when the bus has never addressed it). [any] */
const struct dxl_servo_state *dxl_bus_servo(const struct dxl_bus *b, uint8_t id);

int dxl_bus_ping(struct dxl_bus *b, uint8_t id, uint16_t *model, uint8_t *firmware);
int dxl_bus_read(struct dxl_bus *b, uint8_t id, uint16_t addr, uint16_t len, uint8_t *out);
int dxl_bus_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		  uint16_t len);

/*
 * Sync read @len bytes at @addr from @n servos into @out (n * len bytes).
 * Each servo's result goes to @results[i] (0 or a -errno as above); one
 * missing servo does not fail the others. Returns how many answered well.
 */
int dxl_bus_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		      size_t n, uint8_t *out, int *results);
int dxl_bus_sync_write(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		       const uint8_t *data, size_t n);

/* Fast Sync Read: the same as dxl_bus_sync_read() in one combined reply
 * (a missing servo then fails the whole frame: every result -ETIMEDOUT). */
int dxl_bus_fast_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
			   size_t n, uint8_t *out, int *results);

/* Bulk read: item i's len bytes into out + the sum of the lens before it;
 * per-item results as for sync read. Returns how many answered well. */
int dxl_bus_bulk_read(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n,
		      uint8_t *out, int *results);
int dxl_bus_bulk_write(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n);

/* REG WRITE now, ACTION later (broadcast ACTION: no reply to read). */
int dxl_bus_reg_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		      uint16_t len);
int dxl_bus_action(struct dxl_bus *b, uint8_t id);

/* CLEAR the multi-turn count (only while stopped, else -EREMOTEIO). */
int dxl_bus_clear(struct dxl_bus *b, uint8_t id);

/* Factory reset: refused with -EPERM unless @i_mean_it (see the builder). */
int dxl_bus_factory_reset(struct dxl_bus *b, uint8_t id, uint8_t mode, bool i_mean_it);

/* Torque on without a jump: Goal Position := Present Position first. Off
 * is a plain write. [init or rt] */
int dxl_bus_torque(struct dxl_bus *b, uint8_t id, bool on);

/* Reboot @id (clears a latched hardware error), wait for it to answer
 * again, re-apply @n RAM settings (addr, size, value) and check that
 * Hardware Error Status reads 0. Torque stays off. [init] */
struct dxl_setting {
	uint16_t addr;
	uint8_t size;
	int32_t value;
};
int dxl_bus_recover(struct dxl_bus *b, uint8_t id, const struct dxl_setting *settings, size_t n);

#endif /* DXL_H */

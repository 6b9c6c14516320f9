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

/* The device @cfg names, found but not opened: @cfg->path as given, or the
 * USB adapter's tty (/dev/ttyUSB0) found by VID:PID (and serial) as
 * dxl_link_open() finds it, into @path (@cap bytes). For a caller that
 * locks the device before opening it: an open flushes the line, and with
 * it the replies another process on the bus waits for. 0, or -EINVAL
 * (NULL arguments), -ENAMETOOLONG (@cap too small), -ENODEV (no such
 * adapter), another -errno (the ports cannot be listed), with @err.
 * [init] */
int dxl_link_find(const struct dxl_link_config *cfg, char *path, size_t cap, char *err,
		  size_t errlen);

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
 * Return Delay Time and a margin. The deadline is checked before every
 * read, so bytes that keep coming (a flood) cannot hold a call past it.
 * The servo-loop calls (read, write, sync read, fast sync read, sync
 * write) are [rt]: no allocation, only the link's syscalls (test_dxl_bus_rt
 * counts the allocator calls).
 *
 * Stale replies: Protocol 2.0 has no sequence number, so a reply that
 * comes after its deadline looks like the answer to the next request of
 * the same ID and length. After a transaction timed out, met a bad CRC or
 * a reply of the wrong shape, or saw a status from an ID it did not ask
 * (its "reply window" W: its deadline minus its start), the IDs whose
 * reply may still come are suspect, and the next transaction that waits
 * for a reply from a suspect ID first waits until the line has been quiet
 * for W since then (or since the last stray byte), dropping what comes
 * (a stale reply from any other ID is told apart by its ID). So a reply up
 * to one window late is never taken for another; a later one can still
 * be. The cost: nothing for other IDs (a scan) or when the next call comes
 * W or more after the failure (a flush), at most W otherwise (2.8 ms for a 1-byte read at 1 Mbps, RDT
 * 500 us and the default margin), and if stray bytes keep coming it gives up after 4 W
 * with -ETIMEDOUT, having sent nothing and counted nothing.
 *
 * Results: 0 (or a count), -ETIMEDOUT (no status by the deadline, or the
 * line did not go quiet as above), -EIO (bad CRC), -EPROTO (not the reply
 * asked for), -EREMOTEIO (the servo answered with an error number: see
 * dxl_bus_servo()->last_error), -ENODEV (the port is lost:
 * dxl_bus_reopen()).
 *
 * Arguments are checked before a byte goes out: a call refused for its
 * arguments has written nothing, waited for nothing and changed no servo's
 * state (not even its tx count). The codes, listed per call below:
 *  -EINVAL  a NULL bus or a NULL pointer the call needs; an ID out of range
 *           (a servo is 0 .. DXL_MAX_ID; DXL_BROADCAST_ID only where a call
 *           says so); a length of 0 or an @addr + @len past 0x10000; a list
 *           of 0 or more than DXL_BUS_MAX_SERVOS servos, or with an ID twice;
 *  -ENOSPC  the instruction, or the status packet it asks for (counted with
 *           the worst-case stuffing), would not fit DXL_MAX_FRAME, as the
 *           codec says for its builders: a read of more than
 *           DXL_BUS_MAX_READ bytes, a sync/bulk write too big for one frame;
 *  -EPERM   dxl_bus_factory_reset() without @i_mean_it. */

/* Servos one bus keeps state for, and the longest list of one sync or bulk
 * instruction. */
#define DXL_BUS_MAX_SERVOS 16u
/* The most data bytes one status packet can be asked for: 11 + 760 + 760 / 3
 * stuffing bytes fill DXL_MAX_FRAME. */
#define DXL_BUS_MAX_READ 760u

struct dxl_servo_state {
	uint8_t id;
	bool known;             /* has answered at least once */
	uint8_t last_error;     /* error byte of its last status packet */
	bool alert;             /* the Alert bit in its last status packet */
	uint8_t hw_error;       /* Hardware Error Status as last read */
	uint64_t tx, rx;        /* instructions addressed to it, statuses from it */
	uint64_t crc_errors, timeouts, errors;
	uint64_t late;          /* replies that came after their deadline (split
				 * reads: recognised and dropped before the next
				 * request, so the servo is asked again at once) */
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

/* Model number and firmware version of servo @id (@model, @firmware may be
 * NULL). -EINVAL: @b NULL, @id above DXL_MAX_ID (a broadcast ping has as
 * many replies as servos). [init] */
int dxl_bus_ping(struct dxl_bus *b, uint8_t id, uint16_t *model, uint8_t *firmware);

/* Read @len bytes at @addr from servo @id into @out. -EINVAL: @b or @out
 * NULL, @id above DXL_MAX_ID, @len 0, @addr + @len past 0x10000; -ENOSPC:
 * @len above DXL_BUS_MAX_READ. [rt] */
int dxl_bus_read(struct dxl_bus *b, uint8_t id, uint16_t addr, uint16_t len, uint8_t *out);

/* Write @len bytes of @data at @addr to servo @id, or to every servo with
 * DXL_BROADCAST_ID (no status then). -EINVAL: @b or @data NULL, @id neither
 * a servo nor the broadcast, @len 0, @addr + @len past 0x10000; -ENOSPC:
 * the frame does not fit DXL_MAX_FRAME. [rt] */
int dxl_bus_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		  uint16_t len);

/*
 * Sync read @len bytes at @addr from @n servos into @out (n * len bytes).
 * Each servo's result goes to @results[i] (0 or a -errno as above), its
 * data to out + i * len (left as it was when it failed). Replies are
 * matched to their slot by ID in whatever order and with whatever gaps they
 * come, so a missing or corrupt reply costs only its own servo: slot i's
 * reply is due after the instruction, i + 1 statuses, i + 1 return delays
 * and the margin, and the call returns once every slot still waited for is
 * past due. A bad CRC cannot say whose frame it was: it is charged to the
 * first slot still waited for (replies come in list order), as -EIO and
 * in that servo's crc_errors. Returns how many answered well.
 * -EINVAL: @b, @ids, @out or @results NULL, @n 0 or above
 * DXL_BUS_MAX_SERVOS, an ID above DXL_MAX_ID or twice, @len 0, @addr + @len
 * past 0x10000; -ENOSPC: @len above DXL_BUS_MAX_READ. [rt]
 */
int dxl_bus_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		      size_t n, uint8_t *out, int *results);

/*
 * The split-phase form of dxl_bus_sync_read(), for a loop that must not
 * sleep on the adapter's latency: begin sends the request at the end of
 * one cycle, finish collects the replies at the start of the next.
 * begin: the same checks and codes as dxl_bus_sync_read(), plus -EBUSY (one
 * is already pending). It never waits on the line: a servo still suspect
 * after a failure (see "Stale replies" above) is left out of the request
 * instead of waited for (its slot answers -EAGAIN at finish; the bus trusts
 * it again once its late reply has come, whole and from it, wherever it
 * lands: in the next begin or in a finish that did not ask it, counted in
 * dxl_bus_servo()->late; or once the line has been quiet for the window).
 * Transactions that wait for no reply (sync and bulk writes, broadcasts)
 * leave unread input where it is, for that recognition. Returns how many
 * servos were asked (0: all left out; finish still completes the call).
 * finish: the replies that have come, matched by slot as in
 * dxl_bus_sync_read(); it waits for missing ones until @wait_until_ns at
 * most (a time already past: not at all; 0: the line's own deadline, as
 * dxl_bus_sync_read() waits: the blocking form), and returns how many answered
 * well; @out and @results as for dxl_bus_sync_read(), sized for begin's
 * @n. -EINVAL: NULL arguments; -ENOMSG: nothing pending.
 * Between begin and finish the bus is the pending call's: only
 * dxl_bus_sync_read_pending() may be called (other transactions would
 * discard its replies). [rt]
 */
int dxl_bus_sync_read_begin(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
			    size_t n);
int dxl_bus_sync_read_finish(struct dxl_bus *b, int64_t wait_until_ns, uint8_t *out,
			     int *results);
bool dxl_bus_sync_read_pending(const struct dxl_bus *b);

/* Sync write @len bytes at @addr to @n servos, ID i's from data + i * len
 * (no status comes back). -EINVAL: @b, @ids or @data NULL, @n 0 or above
 * DXL_BUS_MAX_SERVOS, an ID above DXL_MAX_ID or twice, @len 0, @addr + @len
 * past 0x10000; -ENOSPC: the frame does not fit DXL_MAX_FRAME. [rt] */
int dxl_bus_sync_write(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		       const uint8_t *data, size_t n);

/* Fast Sync Read: the same as dxl_bus_sync_read() in one combined reply
 * (a missing servo then fails the whole frame: every result -ETIMEDOUT).
 * Codes as for dxl_bus_sync_read(), but -ENOSPC when the combined reply,
 * 8 + n * (4 + len) bytes, does not fit DXL_MAX_FRAME. [rt] */
int dxl_bus_fast_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
			   size_t n, uint8_t *out, int *results);

/* Bulk read: item i's len bytes into out + the sum of the lens before it;
 * per-item results as for sync read. Returns how many answered well.
 * -EINVAL: @b, @items, @out or @results NULL, @n 0 or above
 * DXL_BUS_MAX_SERVOS, an item's ID above DXL_MAX_ID or twice, its len 0 or
 * its addr + len past 0x10000; -ENOSPC: an item's len above
 * DXL_BUS_MAX_READ. [init] */
int dxl_bus_bulk_read(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n,
		      uint8_t *out, int *results);

/* Bulk write (no status comes back). -EINVAL as for dxl_bus_bulk_read(),
 * and an item's data NULL; -ENOSPC: the frame does not fit DXL_MAX_FRAME.
 * [init] */
int dxl_bus_bulk_write(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n);

/* REG WRITE now, ACTION later (broadcast ACTION: no reply to read).
 * dxl_bus_reg_write() has dxl_bus_write()'s codes; dxl_bus_action():
 * -EINVAL for @b NULL or @id neither a servo nor the broadcast. [init] */
int dxl_bus_reg_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		      uint16_t len);
int dxl_bus_action(struct dxl_bus *b, uint8_t id);

/* CLEAR the multi-turn count (only while stopped, else -EREMOTEIO).
 * -EINVAL: @b NULL, @id neither a servo nor the broadcast. [init] */
int dxl_bus_clear(struct dxl_bus *b, uint8_t id);

/* Factory reset (see the builder for @mode). -EINVAL: @b NULL; then -EPERM
 * unless @i_mean_it; then -EINVAL for @mode not 0xFF, 0x01 or 0x02 or @id
 * neither a servo nor the broadcast. [init] */
int dxl_bus_factory_reset(struct dxl_bus *b, uint8_t id, uint8_t mode, bool i_mean_it);

/* Torque on without a jump: Hardware Error Status must read 0, then Goal
 * Position := Present Position, then Torque Enable. While the servo reports
 * a hardware error it refuses with -EIO and leaves torque off: the bits
 * are in dxl_bus_servo()->hw_error (dxl_hw_error_describe() names them).
 * Only a reboot clears a shutdown (dxl_bus_recover()). Off is a plain
 * write, to one servo or to all (DXL_BROADCAST_ID), always sent. -EINVAL:
 * @b NULL, @id above DXL_MAX_ID (on), neither a servo nor the broadcast
 * (off). [init or rt] */
int dxl_bus_torque(struct dxl_bus *b, uint8_t id, bool on);

/* Reboot @id (clears a latched hardware error), wait up to about a second
 * by the clock for it to answer again, re-apply @n RAM settings (addr,
 * size, value) and check that Hardware Error Status reads 0 (else
 * -EREMOTEIO). Torque stays off. A ping answered late while it boots is
 * drained (see stale replies above), not taken for a later read.
 * -EINVAL, before the reboot: @b NULL, @id above DXL_MAX_ID, @settings
 * NULL with @n > 0, a setting's size not 1, 2 or 4 or its addr + size past
 * 0x10000. [init] */
struct dxl_setting {
	uint16_t addr;
	uint8_t size;
	int32_t value;
};
int dxl_bus_recover(struct dxl_bus *b, uint8_t id, const struct dxl_setting *settings, size_t n);

/* ---- the Bus Watchdog (@98): a servo that hears no packet for units x
 * 20 ms while its torque is on trips it (reads -1), stops where it is and
 * refuses goal writes (-EREMOTEIO, Data Range Error in last_error) until
 * the watchdog is cleared; re-arming a tripped watchdog is refused the
 * same way, so clear, then set. The servo loop arms it so that a servo
 * whose controller dies stops by itself. ---- */
#define DXL_BUS_WATCHDOG_MS_PER_UNIT 20u
#define DXL_BUS_WATCHDOG_MAX_UNITS 127u

/* Arm servo @id's watchdog at @units_20ms x 20 ms (1 .. 127), or switch it
 * off with 0; DXL_BROADCAST_ID arms every servo (no status then). -EINVAL:
 * @b NULL, @units_20ms above DXL_BUS_WATCHDOG_MAX_UNITS, @id neither a
 * servo nor the broadcast. Else dxl_bus_write()'s codes. [init or rt] */
int dxl_bus_watchdog_set(struct dxl_bus *b, uint8_t id, uint8_t units_20ms);

/* Read servo @id's watchdog into @units_20ms: 0 off, 1 .. 127 armed, -1
 * tripped. -EINVAL: @b or @units_20ms NULL, @id above DXL_MAX_ID; -EPROTO:
 * a value no servo reports (below -1); else dxl_bus_read()'s codes; on any
 * error @units_20ms is left alone. [init or rt] */
int dxl_bus_watchdog_get(struct dxl_bus *b, uint8_t id, int8_t *units_20ms);

/* Clear a trip (and disarm): write 0. Codes as dxl_bus_watchdog_set().
 * [init or rt] */
int dxl_bus_watchdog_clear(struct dxl_bus *b, uint8_t id);

#endif /* DXL_H */

/* SPDX-License-Identifier: MIT */
/*
 * dxl: DYNAMIXEL Protocol 2.0.
 *
 * This header is the module's whole contract. The codec part (this file's
 * first half, dxl_packet.c) is pure: it builds instruction packets into
 * caller buffers and parses status packets incrementally, with no I/O and
 * no allocation, so the RT servo loop and the emulator share it.
 *
 * Framing: FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAMS | CRC_L CRC_H,
 * LEN counting INST..CRC; everything little-endian. Byte stuffing: in
 * INST..PARAMS every FF FF FD gets one more FD; the CRC (CRC-16/BUYPASS,
 * poly 0x8005) covers the stuffed bytes from the first FF.
 *
 * Errors are 0 or a count on success, -errno otherwise. Context: every
 * codec function is [any] (pure, bounded, allocation-free).
 */
#ifndef DXL_H
#define DXL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define DXL_BROADCAST_ID 0xFEu
#define DXL_MAX_ID 0xFCu          /* 252 */
/* Largest frame handled, stuffed, header to CRC. */
#define DXL_MAX_FRAME 1024u
/* Largest parameter block of one packet before stuffing. */
#define DXL_MAX_PARAMS (DXL_MAX_FRAME - 10u)

enum dxl_inst {
	DXL_INST_PING = 0x01,
	DXL_INST_READ = 0x02,
	DXL_INST_WRITE = 0x03,
	DXL_INST_REG_WRITE = 0x04,
	DXL_INST_ACTION = 0x05,
	DXL_INST_FACTORY_RESET = 0x06,
	DXL_INST_REBOOT = 0x08,
	DXL_INST_CLEAR = 0x10,
	DXL_INST_STATUS = 0x55,
	DXL_INST_SYNC_READ = 0x82,
	DXL_INST_SYNC_WRITE = 0x83,
	DXL_INST_FAST_SYNC_READ = 0x8A,
	DXL_INST_BULK_READ = 0x92,
	DXL_INST_BULK_WRITE = 0x93,
	DXL_INST_FAST_BULK_READ = 0x9A,
};

/* The status error byte: bit 7 is the Alert (a hardware error is latched,
 * see Hardware Error Status), bits 0-6 the error number. */
#define DXL_ERR_ALERT 0x80u
#define DXL_ERR_NUMBER(e) ((e) & 0x7Fu)

enum dxl_err_number {
	DXL_ERR_NONE = 0,
	DXL_ERR_RESULT_FAIL = 1,
	DXL_ERR_INSTRUCTION = 2,
	DXL_ERR_CRC = 3,
	DXL_ERR_DATA_RANGE = 4,
	DXL_ERR_DATA_LENGTH = 5,
	DXL_ERR_DATA_LIMIT = 6,
	DXL_ERR_ACCESS = 7,
};

/* Name of an error number ("Data Range Error", ...), "unknown" otherwise. */
const char *dxl_err_name(uint8_t number);

/* CRC-16 of Protocol 2.0 (poly 0x8005, init @crc = 0, no reflection). */
uint16_t dxl_crc16(uint16_t crc, const uint8_t *data, size_t n);

/* ---- building instruction packets ----
 * Each writes one complete frame (stuffed, CRC appended) into @buf of @cap
 * bytes and returns its length, or -EINVAL (bad ID or arguments) or -ENOSPC
 * (does not fit @cap or DXL_MAX_FRAME). */

int dxl_build(uint8_t *buf, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params,
	      size_t nparams);
int dxl_build_ping(uint8_t *buf, size_t cap, uint8_t id);
int dxl_build_read(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr, uint16_t len);
int dxl_build_write(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data,
		    uint16_t len);
int dxl_build_reg_write(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr,
			const uint8_t *data, uint16_t len);
int dxl_build_action(uint8_t *buf, size_t cap, uint8_t id);
int dxl_build_reboot(uint8_t *buf, size_t cap, uint8_t id);
int dxl_build_clear(uint8_t *buf, size_t cap, uint8_t id);

/* Factory reset wipes the servo's settings: refused (-EPERM) unless
 * @i_mean_it. @mode: 0xFF all, 0x01 all but ID, 0x02 all but ID and baud. */
int dxl_build_factory_reset(uint8_t *buf, size_t cap, uint8_t id, uint8_t mode,
			    bool i_mean_it);

/* Sync read of @len bytes at @addr from @n IDs (broadcast); @fast selects
 * Fast Sync Read (0x8A, one combined reply). */
int dxl_build_sync_read(uint8_t *buf, size_t cap, uint16_t addr, uint16_t len,
			const uint8_t *ids, size_t n, bool fast);

/* Sync write of @len bytes at @addr: @data holds n * len bytes, ID i's at
 * data + i * len. */
int dxl_build_sync_write(uint8_t *buf, size_t cap, uint16_t addr, uint16_t len,
			 const uint8_t *ids, const uint8_t *data, size_t n);

struct dxl_bulk_item {
	uint8_t id;
	uint16_t addr;
	uint16_t len;
	const uint8_t *data; /* bulk write only: len bytes */
};

/* Bulk read (each ID at most once, else -EINVAL); @fast: Fast Bulk Read. */
int dxl_build_bulk_read(uint8_t *buf, size_t cap, const struct dxl_bulk_item *items, size_t n,
			bool fast);
int dxl_build_bulk_write(uint8_t *buf, size_t cap, const struct dxl_bulk_item *items,
			 size_t n);

/* ---- parsing ---- */

/* One frame as parsed: parameters unstuffed. */
struct dxl_frame {
	uint8_t id;
	uint8_t inst;        /* DXL_INST_STATUS for a status packet */
	uint8_t error;       /* status packets: the error byte; 0 otherwise */
	uint16_t nparams;    /* status: data bytes after the error byte */
	const uint8_t *params; /* valid until the next dxl_parser_feed() */
};

struct dxl_parser_counts {
	uint64_t frames;     /* valid frames delivered */
	uint64_t crc_errors; /* complete frames with a bad CRC (dropped) */
	uint64_t resyncs;    /* bytes skipped while looking for a header */
	uint64_t bad_length; /* headers whose LEN cannot be a frame */
};

/* Incremental parser state; transparent for embedding, fields private. */
struct dxl_parser {
	uint8_t buf[DXL_MAX_FRAME];   /* the frame being assembled, stuffed */
	uint8_t params[DXL_MAX_FRAME]; /* the delivered frame, unstuffed */
	size_t have;
	struct dxl_parser_counts counts;
};

void dxl_parser_reset(struct dxl_parser *p);

/*
 * Take bytes from @data (@n of them) until a complete valid frame is
 * assembled or the bytes run out; garbage, broken headers, impossible
 * lengths and bad CRCs are skipped and counted. Returns the bytes consumed;
 * when a frame is complete *@frame is filled and *@got set true (the rest
 * of @data is then for the next call). Bytes skipped after a bad CRC may
 * hold a whole frame: a call with @n = 0 delivers it.
 */
size_t dxl_parser_feed(struct dxl_parser *p, const uint8_t *data, size_t n,
		       struct dxl_frame *frame, bool *got);

/*
 * Check a frame as the reply to an instruction for @id that should carry
 * @len data bytes: 0, -EPROTO (not a status packet), -ENXIO (another ID),
 * -EMSGSIZE (another data length; an error status with no data is not
 * this: check dxl_status_error() first).
 */
int dxl_status_check(const struct dxl_frame *f, uint8_t id, uint16_t len);

/*
 * One servo's block of a Fast Sync/Bulk Read reply (ID 0xFE, blocks of
 * err, id, data[len], crc, not stuffed). @index selects the block, @lens
 * the data length of each block in order (all equal for a fast sync read).
 * Returns 0 with *@err, *@id and *@data set, or -EMSGSIZE / -EPROTO.
 */
int dxl_fast_block(const struct dxl_frame *f, const uint16_t *lens, size_t nblocks,
		   size_t index, uint8_t *err, uint8_t *id, const uint8_t **data);

/* Little-endian field access. */
static inline uint16_t dxl_get_u16(const uint8_t *p)
{
	return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t dxl_get_u32(const uint8_t *p)
{
	return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
	       ((uint32_t)p[3] << 24);
}

static inline void dxl_put_u16(uint8_t *p, uint16_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
}

static inline void dxl_put_u32(uint8_t *p, uint32_t v)
{
	p[0] = (uint8_t)v;
	p[1] = (uint8_t)(v >> 8);
	p[2] = (uint8_t)(v >> 16);
	p[3] = (uint8_t)(v >> 24);
}

/* ---- the XW540-T140 control table, as data (dxl_table.c) ----
 * One source for the servo loop, the tools and the emulator. Units are those
 * of the default (velocity-based) profile; in time-based profile mode the
 * Profile Velocity and Profile Acceleration registers count milliseconds. */

#define DXL_XW540_T140_MODEL 1180u

enum dxl_access {
	DXL_ACCESS_R = 1,
	DXL_ACCESS_RW = 3,
};

struct dxl_item {
	const char *key;     /* CLI name: "present_position" */
	const char *name;    /* e-Manual name: "Present Position" */
	uint16_t addr;
	uint8_t size;        /* bytes: 1, 2 or 4 */
	bool is_signed;
	uint8_t access;      /* enum dxl_access */
	bool has_range;      /* min/max below apply to writes */
	int32_t min, max;    /* raw */
	int32_t init;        /* factory value (0 where the e-Manual gives none) */
	double si_per_lsb;   /* SI value of one raw unit (0: no unit) */
	const char *si_unit; /* "rad", "rad/s", "rad/s^2", "A", "V", "degC", "s", "" */
};

/* Hardware Error Status bits in words ("input voltage, overload"), "none"
 * for 0; into @buf, which is returned. */
const char *dxl_hw_error_describe(uint8_t bits, char *buf, size_t len);

/* Baud Rate item codes: dxl_baud_code(57600) = 1; -1 for a rate that is
 * not a DYNAMIXEL one. dxl_baud_rate(code) is the inverse (0 if none). */
int dxl_baud_code(uint32_t baud);
uint32_t dxl_baud_rate(uint8_t code);

/* EEPROM items (below this address) are writable only with torque off. */
#define DXL_EEPROM_END 64u

/* Every item, sorted by address; @n receives the count. */
const struct dxl_item *dxl_table(size_t *n);

/* The item called @key ("goal_position") or @name ("Goal Position"), or NULL. */
const struct dxl_item *dxl_table_find(const char *key_or_name);

/* The item starting at @addr, or NULL (gaps and mid-item addresses). */
const struct dxl_item *dxl_table_at(uint16_t addr);

/* Raw value of @it from its little-endian bytes at @p, sign-extended. */
int32_t dxl_item_decode(const struct dxl_item *it, const uint8_t *p);

/* Write raw @v as @it's bytes at @p (truncated to the item's size). */
void dxl_item_encode(const struct dxl_item *it, int32_t v, uint8_t *p);

/* Raw to SI (raw when the item has no unit). */
double dxl_item_to_si(const struct dxl_item *it, int32_t raw);

/* SI to raw, rounded to nearest; -ERANGE when outside the item's range or
 * the raw type, -EINVAL when the item has no unit. */
int dxl_item_from_si(const struct dxl_item *it, double si, int32_t *raw);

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

/* ---- the bus (dxl.c): transactions on a link, per-servo state ----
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

/* SPDX-License-Identifier: MIT */
/*
 * dxl_proto: DYNAMIXEL Protocol 2.0 without I/O.
 *
 * The codec (dxl_packet.c) builds instruction packets into caller buffers and
 * parses status packets incrementally; the XW540-T140 control table
 * (dxl_table.c) names every register with its size, range and SI unit. No
 * I/O, no allocation, no library: the bus (dxl.h), the servo emulator
 * (models/dxl_emu) and the fuzzers share it.
 *
 * Framing: FF FF FD 00 | ID | LEN_L LEN_H | INST | PARAMS | CRC_L CRC_H,
 * LEN counting INST..CRC; everything little-endian. Byte stuffing: in
 * INST..PARAMS every FF FF FD gets one more FD; the CRC (CRC-16/BUYPASS,
 * poly 0x8005) covers the stuffed bytes from the first FF.
 *
 * Errors are 0 or a count on success, -errno otherwise. Context: every
 * codec function is [any] (pure, bounded, allocation-free).
 */
#ifndef DXL_PROTO_H
#define DXL_PROTO_H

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

/* The name of Hardware Error Status bit @bit (0..7): "input voltage" (0),
 * "overheating" (2), "motor encoder" (3), "electrical shock" (4),
 * "overload" (5); NULL for the bits the XW540 does not define. One table
 * for every formatter (dxl_hw_error_describe(), the controller's own
 * allocation-free one). [any] */
const char *dxl_hw_error_bit_name(unsigned bit);
#define DXL_HW_ERROR_KNOWN_BITS 0x3Du

/* Baud Rate item codes: dxl_baud_code(57600) = 1; -1 for a rate that is
 * not a DYNAMIXEL one. dxl_baud_rate(code) is the inverse (0 if none). */
int dxl_baud_code(uint32_t baud);
uint32_t dxl_baud_rate(uint8_t code);

/* EEPROM items (below this address) are writable only with torque off. */
#define DXL_EEPROM_END 64u

/* One past the last address of the table (Indirect Data 56 is at 661). */
#define DXL_TABLE_END 662u

/*
 * The addresses and sizes of the items the bus, the tools and the emulator
 * use by name: DXL_ADDR_<KEY> and DXL_SIZE_<KEY> for the item whose key is
 * <key> ("torque_enable": DXL_ADDR_TORQUE_ENABLE). dxl_table() stays the
 * one source: test_dxl_table checks every pair against dxl_table_find(key),
 * so a new pair goes into that test too.
 */
#define DXL_ADDR_MODEL_NUMBER             0u
#define DXL_SIZE_MODEL_NUMBER             2u
#define DXL_ADDR_FIRMWARE_VERSION         6u
#define DXL_SIZE_FIRMWARE_VERSION         1u
#define DXL_ADDR_ID                       7u
#define DXL_SIZE_ID                       1u
#define DXL_ADDR_BAUD_RATE                8u
#define DXL_SIZE_BAUD_RATE                1u
#define DXL_ADDR_RETURN_DELAY_TIME        9u
#define DXL_SIZE_RETURN_DELAY_TIME        1u
#define DXL_ADDR_DRIVE_MODE              10u
#define DXL_SIZE_DRIVE_MODE               1u
#define DXL_ADDR_OPERATING_MODE          11u
#define DXL_SIZE_OPERATING_MODE           1u
#define DXL_ADDR_MOVING_THRESHOLD        24u
#define DXL_SIZE_MOVING_THRESHOLD         4u
#define DXL_ADDR_TEMPERATURE_LIMIT       31u
#define DXL_SIZE_TEMPERATURE_LIMIT        1u
#define DXL_ADDR_PWM_LIMIT               36u
#define DXL_SIZE_PWM_LIMIT                2u
#define DXL_ADDR_CURRENT_LIMIT           38u
#define DXL_SIZE_CURRENT_LIMIT            2u
#define DXL_ADDR_VELOCITY_LIMIT          44u
#define DXL_SIZE_VELOCITY_LIMIT           4u
#define DXL_ADDR_MAX_POSITION_LIMIT      48u
#define DXL_SIZE_MAX_POSITION_LIMIT       4u
#define DXL_ADDR_MIN_POSITION_LIMIT      52u
#define DXL_SIZE_MIN_POSITION_LIMIT       4u
#define DXL_ADDR_SHUTDOWN                63u
#define DXL_SIZE_SHUTDOWN                 1u
#define DXL_ADDR_TORQUE_ENABLE           64u
#define DXL_SIZE_TORQUE_ENABLE            1u
#define DXL_ADDR_STATUS_RETURN_LEVEL     68u
#define DXL_SIZE_STATUS_RETURN_LEVEL      1u
#define DXL_ADDR_REGISTERED_INSTRUCTION  69u
#define DXL_SIZE_REGISTERED_INSTRUCTION   1u
#define DXL_ADDR_HARDWARE_ERROR_STATUS   70u
#define DXL_SIZE_HARDWARE_ERROR_STATUS    1u
#define DXL_ADDR_POSITION_P_GAIN         84u
#define DXL_SIZE_POSITION_P_GAIN          2u
#define DXL_ADDR_BUS_WATCHDOG            98u
#define DXL_SIZE_BUS_WATCHDOG             1u
#define DXL_ADDR_GOAL_PWM               100u
#define DXL_SIZE_GOAL_PWM                 2u
#define DXL_ADDR_GOAL_CURRENT           102u
#define DXL_SIZE_GOAL_CURRENT             2u
#define DXL_ADDR_GOAL_VELOCITY          104u
#define DXL_SIZE_GOAL_VELOCITY            4u
#define DXL_ADDR_PROFILE_ACCELERATION   108u
#define DXL_SIZE_PROFILE_ACCELERATION     4u
#define DXL_ADDR_PROFILE_VELOCITY       112u
#define DXL_SIZE_PROFILE_VELOCITY         4u
#define DXL_ADDR_GOAL_POSITION          116u
#define DXL_SIZE_GOAL_POSITION            4u
#define DXL_ADDR_REALTIME_TICK          120u
#define DXL_SIZE_REALTIME_TICK            2u
#define DXL_ADDR_MOVING                 122u
#define DXL_SIZE_MOVING                   1u
#define DXL_ADDR_MOVING_STATUS          123u
#define DXL_SIZE_MOVING_STATUS            1u
#define DXL_ADDR_PRESENT_PWM            124u
#define DXL_SIZE_PRESENT_PWM              2u
#define DXL_ADDR_PRESENT_CURRENT        126u
#define DXL_SIZE_PRESENT_CURRENT          2u
#define DXL_ADDR_PRESENT_VELOCITY       128u
#define DXL_SIZE_PRESENT_VELOCITY         4u
#define DXL_ADDR_PRESENT_POSITION       132u
#define DXL_SIZE_PRESENT_POSITION         4u
#define DXL_ADDR_VELOCITY_TRAJECTORY    136u
#define DXL_SIZE_VELOCITY_TRAJECTORY      4u
#define DXL_ADDR_POSITION_TRAJECTORY    140u
#define DXL_SIZE_POSITION_TRAJECTORY      4u
#define DXL_ADDR_PRESENT_INPUT_VOLTAGE  144u
#define DXL_SIZE_PRESENT_INPUT_VOLTAGE    2u
#define DXL_ADDR_PRESENT_TEMPERATURE    146u
#define DXL_SIZE_PRESENT_TEMPERATURE      1u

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

#endif /* DXL_PROTO_H */

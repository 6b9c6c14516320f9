/* SPDX-License-Identifier: MIT */
/*
 * The bus: one transaction at a time on a link, status packets checked
 * against what was asked (ID, length, instruction), errors and the Alert
 * bit kept per servo. The codec is dxl_packet.c, the link dxl_link.c.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dxl.h"
#include "aalr_time.h"

struct dxl_bus {
	struct dxl_link *link;
	struct dxl_parser parser;
	uint8_t tx[DXL_MAX_FRAME];
	uint8_t pend[DXL_MAX_FRAME]; /* received, not parsed yet */
	size_t npend;
	struct dxl_servo_state servo[DXL_BUS_MAX_SERVOS];
	size_t nservo;
	int64_t rdt_ns, margin_ns;
};

int dxl_bus_open(struct dxl_bus **out, const struct dxl_link_config *cfg,
		 struct dxl_link_info *info, char *err, size_t errlen)
{
	struct dxl_bus *b = calloc(1, sizeof(*b));
	int ret;

	if (!b)
		return -ENOMEM;
	ret = dxl_link_open(&b->link, cfg, info, err, errlen);
	if (ret < 0) {
		free(b);
		return ret;
	}
	dxl_parser_reset(&b->parser);
	b->rdt_ns = 500000;
	b->margin_ns = 2000000;
	*out = b;
	return 0;
}

void dxl_bus_close(struct dxl_bus *b)
{
	if (!b)
		return;
	dxl_link_close(b->link);
	free(b);
}

bool dxl_bus_lost(const struct dxl_bus *b)
{
	return dxl_link_lost(b->link);
}

int dxl_bus_reopen(struct dxl_bus *b, struct dxl_link_info *info, char *err, size_t errlen)
{
	int ret = dxl_link_reopen(b->link, info, err, errlen);

	dxl_parser_reset(&b->parser);
	b->npend = 0;
	return ret;
}

void dxl_bus_set_timing(struct dxl_bus *b, uint32_t return_delay_us, uint32_t margin_us)
{
	b->rdt_ns = (int64_t)return_delay_us * 1000;
	b->margin_ns = (int64_t)margin_us * 1000;
}

static struct dxl_servo_state *state(struct dxl_bus *b, uint8_t id)
{
	for (size_t i = 0; i < b->nservo; i++)
		if (b->servo[i].id == id)
			return &b->servo[i];
	if (b->nservo == DXL_BUS_MAX_SERVOS)
		return NULL;
	b->servo[b->nservo] = (struct dxl_servo_state){.id = id};
	return &b->servo[b->nservo++];
}

void dxl_bus_counts(const struct dxl_bus *b, struct dxl_parser_counts *c)
{
	*c = b->parser.counts;
}

const struct dxl_servo_state *dxl_bus_servo(const struct dxl_bus *b, uint8_t id)
{
	for (size_t i = 0; i < b->nservo; i++)
		if (b->servo[i].id == id)
			return &b->servo[i];
	return NULL;
}

/* Deadline for sending @tx_bytes and getting @rx_bytes back in @replies
 * status packets. */
static int64_t deadline(const struct dxl_bus *b, size_t tx_bytes, size_t rx_bytes,
			size_t replies)
{
	return aalr_mono_ns() + (int64_t)(tx_bytes + rx_bytes) * dxl_link_byte_ns(b->link) +
	       (int64_t)replies * b->rdt_ns + b->margin_ns;
}

/* ---- argument checks: every public call runs its own before it builds a
 * packet, so that a refused call has sent nothing and touched no servo's
 * state (dxl.h lists each call's codes) ---- */

/* The largest status packet carrying @len data bytes: header, INST, error,
 * the data with a stuffed FD after every third byte at worst, CRC. */
#define STATUS_MAX(len) (11u + (len) + (len) / 3u)

_Static_assert(STATUS_MAX(DXL_BUS_MAX_READ) <= DXL_MAX_FRAME &&
		       STATUS_MAX(DXL_BUS_MAX_READ + 1u) > DXL_MAX_FRAME,
	       "DXL_BUS_MAX_READ is the longest read whose status fits DXL_MAX_FRAME");

static size_t status_max(size_t len)
{
	return STATUS_MAX(len);
}

/* A status packet of @len data bytes always fits the parser: 0 or -ENOSPC. */
static int check_reply(size_t len)
{
	return len <= DXL_BUS_MAX_READ ? 0 : -ENOSPC;
}

/* [@addr, @addr + @len) is a non-empty span of the 16-bit address space. */
static bool span_ok(uint16_t addr, uint16_t len)
{
	return len >= 1u && (uint32_t)addr + len <= 0x10000u;
}

/* One servo, which answers alone: 0 .. DXL_MAX_ID. */
static bool servo_id_ok(uint8_t id)
{
	return id <= DXL_MAX_ID;
}

/* One servo, or all of them (no status comes back then). */
static bool target_id_ok(uint8_t id)
{
	return id <= DXL_MAX_ID || id == DXL_BROADCAST_ID;
}

/* A list of servos: 1 .. DXL_BUS_MAX_SERVOS distinct servo IDs. */
static bool ids_ok(const uint8_t *ids, size_t n)
{
	if (!ids || !(n >= 1 && n <= DXL_BUS_MAX_SERVOS))
		return false;
	for (size_t i = 0; i < n; i++) {
		if (!servo_id_ok(ids[i]))
			return false;
		for (size_t j = 0; j < i; j++)
			if (ids[j] == ids[i])
				return false;
	}
	return true;
}

/* Bulk items: 1 .. DXL_BUS_MAX_SERVOS of them, distinct servo IDs, each a
 * span (with its data when @need_data). */
static bool items_ok(const struct dxl_bulk_item *items, size_t n, bool need_data)
{
	if (!items || !(n >= 1 && n <= DXL_BUS_MAX_SERVOS))
		return false;
	for (size_t i = 0; i < n; i++) {
		if (!servo_id_ok(items[i].id) || !span_ok(items[i].addr, items[i].len) ||
		    (need_data && !items[i].data))
			return false;
		for (size_t j = 0; j < i; j++)
			if (items[j].id == items[i].id)
				return false;
	}
	return true;
}

/* A write of @len bytes of @data at @addr to @id (WRITE, REG WRITE). The
 * frame's size is the builder's to check (-ENOSPC). */
static int check_write(const struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		       uint16_t len)
{
	return b && data && target_id_ok(id) && span_ok(addr, len) ? 0 : -EINVAL;
}

/* A sync read of @len bytes at @addr from @n servos, @fast or not. */
static int check_sync_read(const struct dxl_bus *b, uint16_t addr, uint16_t len,
			   const uint8_t *ids, size_t n, const uint8_t *out, const int *results,
			   bool fast)
{
	if (!b || !out || !results || !ids_ok(ids, n) || !span_ok(addr, len))
		return -EINVAL;
	/* The fast reply is one frame of n blocks (err, id, data, crc),
	 * not stuffed. */
	if (fast)
		return 8u + n * (4u + (size_t)len) <= DXL_MAX_FRAME ? 0 : -ENOSPC;
	return check_reply(len);
}

/* Start a transaction: nothing stale may be taken for its reply. */
static int send(struct dxl_bus *b, int len, int64_t until)
{
	if (len < 0)
		return len;
	b->npend = 0;
	b->parser.have = 0;
	dxl_link_discard_input(b->link);
	return dxl_link_write(b->link, b->tx, (size_t)len, until);
}

/* The next frame by @until. */
static int receive(struct dxl_bus *b, struct dxl_frame *f, int64_t until)
{
	for (;;) {
		uint64_t crc_before = b->parser.counts.crc_errors;
		bool got = false;
		size_t used = dxl_parser_feed(&b->parser, b->pend, b->npend, f, &got);
		int r;

		memmove(b->pend, b->pend + used, b->npend - used);
		b->npend -= used;
		if (got)
			return 0;
		if (b->parser.counts.crc_errors != crc_before && b->npend == 0)
			return -EIO;
		r = dxl_link_read(b->link, b->pend + b->npend, sizeof(b->pend) - b->npend, until);
		if (r < 0)
			return r;
		b->npend += (size_t)r;
	}
}

/* Wait for @id's status with @len data bytes; account for it. */
static int expect(struct dxl_bus *b, uint8_t id, uint16_t len, struct dxl_frame *f,
		  int64_t until)
{
	/* A fast reply comes from 0xFE: its servos are accounted by the caller. */
	struct dxl_servo_state *s = id == DXL_BROADCAST_ID ? NULL : state(b, id);
	int ret;

	if (s)
		s->tx++;
	for (;;) {
		ret = receive(b, f, until);
		if (ret < 0)
			break;
		/* Echoes (RS-485 adapters) and other devices' packets: skip. */
		if (f->inst != DXL_INST_STATUS || f->id != id)
			continue;
		if (s) {
			s->rx++;
			s->known = true;
			s->last_error = f->error;
			s->alert = (f->error & DXL_ERR_ALERT) != 0;
		}
		if (DXL_ERR_NUMBER(f->error)) {
			ret = -EREMOTEIO;
			break;
		}
		if (f->nparams != len) {
			ret = -EPROTO;
			break;
		}
		if (s)
			s->last_good_ns = aalr_mono_ns();
		return 0;
	}
	if (s) {
		s->timeouts += ret == -ETIMEDOUT;
		s->crc_errors += ret == -EIO;
		s->errors++;
	}
	return ret;
}

int dxl_bus_ping(struct dxl_bus *b, uint8_t id, uint16_t *model, uint8_t *firmware)
{
	struct dxl_frame f;
	int n, ret;
	int64_t until;

	/* Every servo answers a broadcast ping: that is no one model. */
	if (!b || !servo_id_ok(id))
		return -EINVAL;
	n = dxl_build_ping(b->tx, sizeof(b->tx), id);
	until = deadline(b, n > 0 ? (size_t)n : 0, status_max(3), 1);
	ret = send(b, n, until);
	if (ret < 0 || (ret = expect(b, id, 3, &f, until)) < 0)
		return ret;
	if (model)
		*model = dxl_get_u16(f.params);
	if (firmware)
		*firmware = f.params[2];
	return 0;
}

int dxl_bus_read(struct dxl_bus *b, uint8_t id, uint16_t addr, uint16_t len, uint8_t *out)
{
	struct dxl_frame f;
	int n, ret;
	int64_t until;

	if (!b || !out || !servo_id_ok(id) || !span_ok(addr, len))
		return -EINVAL;
	ret = check_reply(len);
	if (ret < 0)
		return ret;
	n = dxl_build_read(b->tx, sizeof(b->tx), id, addr, len);
	until = deadline(b, n > 0 ? (size_t)n : 0, status_max(len), 1);
	ret = send(b, n, until);
	if (ret < 0 || (ret = expect(b, id, len, &f, until)) < 0)
		return ret;
	memcpy(out, f.params, len);
	if (addr <= DXL_ADDR_HARDWARE_ERROR_STATUS && addr + len > DXL_ADDR_HARDWARE_ERROR_STATUS) {
		struct dxl_servo_state *s = state(b, id);

		if (s)
			s->hw_error = out[DXL_ADDR_HARDWARE_ERROR_STATUS - addr];
	}
	return 0;
}

int dxl_bus_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		  uint16_t len)
{
	struct dxl_frame f;
	int n, ret = check_write(b, id, addr, data, len);
	int64_t until;

	if (ret < 0)
		return ret;
	n = dxl_build_write(b->tx, sizeof(b->tx), id, addr, data, len);
	until = deadline(b, n > 0 ? (size_t)n : 0, status_max(0), id == DXL_BROADCAST_ID ? 0 : 1);
	ret = send(b, n, until);
	if (ret < 0 || id == DXL_BROADCAST_ID)
		return ret;
	return expect(b, id, 0, &f, until);
}

int dxl_bus_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		      size_t n, uint8_t *out, int *results)
{
	struct dxl_frame f;
	int tx, ret = check_sync_read(b, addr, len, ids, n, out, results, false), good = 0;
	int64_t until;

	if (ret < 0)
		return ret;
	tx = dxl_build_sync_read(b->tx, sizeof(b->tx), addr, len, ids, n, false);
	until = deadline(b, tx > 0 ? (size_t)tx : 0, n * status_max(len), n);
	ret = send(b, tx, until);
	if (ret < 0)
		return ret;
	/* Replies come in list order; a missing one costs only its slot. */
	for (size_t i = 0; i < n; i++) {
		results[i] = expect(b, ids[i], len, &f, until);
		if (results[i] == 0) {
			memcpy(out + i * len, f.params, len);
			good++;
		} else if (results[i] == -ETIMEDOUT) {
			/* Nothing more will come: the rest time out too. */
			for (size_t j = i + 1; j < n; j++) {
				struct dxl_servo_state *s = state(b, ids[j]);

				results[j] = -ETIMEDOUT;
				if (s) {
					s->tx++;
					s->timeouts++;
					s->errors++;
				}
			}
			break;
		}
	}
	return good;
}

int dxl_bus_sync_write(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		       const uint8_t *data, size_t n)
{
	int tx;

	if (!b || !data || !ids_ok(ids, n) || !span_ok(addr, len))
		return -EINVAL;
	tx = dxl_build_sync_write(b->tx, sizeof(b->tx), addr, len, ids, data, n);
	return send(b, tx, deadline(b, tx > 0 ? (size_t)tx : 0, 0, 0));
}

/* A no-data instruction to @id, acknowledged unless broadcast; @len is what
 * its builder returned (checked by the caller's own checks first). */
static int simple(struct dxl_bus *b, uint8_t id, int len)
{
	struct dxl_frame f;
	int64_t until = deadline(b, len > 0 ? (size_t)len : 0, status_max(0),
				 id == DXL_BROADCAST_ID ? 0 : 1);
	int ret = send(b, len, until);

	if (ret < 0 || id == DXL_BROADCAST_ID)
		return ret;
	return expect(b, id, 0, &f, until);
}

int dxl_bus_reg_write(struct dxl_bus *b, uint8_t id, uint16_t addr, const uint8_t *data,
		      uint16_t len)
{
	int ret = check_write(b, id, addr, data, len);

	if (ret < 0)
		return ret;
	return simple(b, id, dxl_build_reg_write(b->tx, sizeof(b->tx), id, addr, data, len));
}

int dxl_bus_action(struct dxl_bus *b, uint8_t id)
{
	if (!b || !target_id_ok(id))
		return -EINVAL;
	return simple(b, id, dxl_build_action(b->tx, sizeof(b->tx), id));
}

int dxl_bus_clear(struct dxl_bus *b, uint8_t id)
{
	if (!b || !target_id_ok(id))
		return -EINVAL;
	return simple(b, id, dxl_build_clear(b->tx, sizeof(b->tx), id));
}

int dxl_bus_factory_reset(struct dxl_bus *b, uint8_t id, uint8_t mode, bool i_mean_it)
{
	if (!b)
		return -EINVAL;
	if (!i_mean_it)
		return -EPERM;
	if (!target_id_ok(id) || !(mode == 0xFF || mode == 0x01 || mode == 0x02))
		return -EINVAL;
	return simple(b, id, dxl_build_factory_reset(b->tx, sizeof(b->tx), id, mode, i_mean_it));
}

int dxl_bus_bulk_write(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n)
{
	int tx;

	if (!b || !items_ok(items, n, true))
		return -EINVAL;
	tx = dxl_build_bulk_write(b->tx, sizeof(b->tx), items, n);
	return send(b, tx, deadline(b, tx > 0 ? (size_t)tx : 0, 0, 0));
}

int dxl_bus_bulk_read(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n,
		      uint8_t *out, int *results)
{
	struct dxl_frame f;
	size_t rx = 0, off = 0;
	int tx, ret, good = 0;
	int64_t until;

	if (!b || !out || !results || !items_ok(items, n, false))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		ret = check_reply(items[i].len);
		if (ret < 0)
			return ret;
		rx += status_max(items[i].len);
	}
	tx = dxl_build_bulk_read(b->tx, sizeof(b->tx), items, n, false);
	until = deadline(b, tx > 0 ? (size_t)tx : 0, rx, n);
	ret = send(b, tx, until);
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < n; off += items[i].len, i++) {
		results[i] = expect(b, items[i].id, items[i].len, &f, until);
		if (results[i] == 0) {
			memcpy(out + off, f.params, items[i].len);
			good++;
		}
	}
	return good;
}

int dxl_bus_fast_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
			   size_t n, uint8_t *out, int *results)
{
	uint16_t lens[DXL_BUS_MAX_SERVOS];
	struct dxl_frame f;
	int tx, ret = check_sync_read(b, addr, len, ids, n, out, results, true), good = 0;
	int64_t until;

	if (ret < 0)
		return ret;
	tx = dxl_build_sync_read(b->tx, sizeof(b->tx), addr, len, ids, n, true);
	until = deadline(b, tx > 0 ? (size_t)tx : 0, 8 + n * (4u + len), n);
	ret = send(b, tx, until);
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < n; i++)
		lens[i] = len;
	/* Blocks: id + data (+ crc) for the first, err + id + data (+ crc)
	 * after; the last one's CRC is the frame's. */
	ret = expect(b, DXL_BROADCAST_ID, (uint16_t)(n * (1u + len) + 3u * (n - 1)), &f, until);
	for (size_t i = 0; i < n; i++) {
		struct dxl_servo_state *s = state(b, ids[i]);
		const uint8_t *d;
		uint8_t err, id;

		results[i] = ret;
		if (ret == 0 && dxl_fast_block(&f, lens, n, i, &err, &id, &d) == 0) {
			results[i] = id != ids[i] ? -EPROTO
				     : DXL_ERR_NUMBER(err) ? -EREMOTEIO : 0;
			if (s) {
				s->tx++;
				s->rx++;
				s->known = true;
				s->last_error = err;
				s->alert = (err & DXL_ERR_ALERT) != 0;
			}
			if (results[i] == 0) {
				memcpy(out + i * len, d, len);
				good++;
				if (s)
					s->last_good_ns = aalr_mono_ns();
			}
		}
	}
	return ret < 0 ? ret : good;
}

int dxl_bus_torque(struct dxl_bus *b, uint8_t id, bool on)
{
	uint8_t pos[DXL_SIZE_PRESENT_POSITION], one = on;
	int ret;

	/* On reads the servo's position first: one servo, not a broadcast. */
	if (!b || !(on ? servo_id_ok(id) : target_id_ok(id)))
		return -EINVAL;
	if (on) {
		/* Never a jump: hold where it is before the torque comes on. */
		ret = dxl_bus_read(b, id, DXL_ADDR_PRESENT_POSITION, DXL_SIZE_PRESENT_POSITION,
				   pos);
		if (ret < 0)
			return ret;
		ret = dxl_bus_write(b, id, DXL_ADDR_GOAL_POSITION, pos, DXL_SIZE_GOAL_POSITION);
		if (ret < 0)
			return ret;
	}
	return dxl_bus_write(b, id, DXL_ADDR_TORQUE_ENABLE, &one, DXL_SIZE_TORQUE_ENABLE);
}

int dxl_bus_recover(struct dxl_bus *b, uint8_t id, const struct dxl_setting *settings, size_t n)
{
	struct dxl_frame f;
	int len, ret;
	int64_t until;
	uint8_t hw = 0xFF;

	if (!b || !servo_id_ok(id) || (n && !settings))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		uint8_t size = settings[i].size;

		if (!(size == 1 || size == 2 || size == 4) || !span_ok(settings[i].addr, size))
			return -EINVAL;
	}
	len = dxl_build_reboot(b->tx, sizeof(b->tx), id);
	until = deadline(b, len > 0 ? (size_t)len : 0, status_max(0), 1);
	ret = send(b, len, until);
	if (ret < 0)
		return ret;
	(void)expect(b, id, 0, &f, until); /* the reboot's own status, if any */
	/* Answering again means booted; give it up to a second. */
	for (int i = 0; i < 100; i++) {
		ret = dxl_bus_ping(b, id, NULL, NULL);
		if (ret == 0)
			break;
		usleep(10000);
	}
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < n; i++) {
		uint8_t v[4];

		dxl_put_u32(v, (uint32_t)settings[i].value);
		ret = dxl_bus_write(b, id, settings[i].addr, v, settings[i].size);
		if (ret < 0)
			return ret;
	}
	ret = dxl_bus_read(b, id, DXL_ADDR_HARDWARE_ERROR_STATUS, DXL_SIZE_HARDWARE_ERROR_STATUS,
			   &hw);
	if (ret < 0)
		return ret;
	return hw == 0 ? 0 : -EREMOTEIO;
}

/* ---- the Bus Watchdog ---- */

int dxl_bus_watchdog_set(struct dxl_bus *b, uint8_t id, uint8_t units_20ms)
{
	if (!(units_20ms <= DXL_BUS_WATCHDOG_MAX_UNITS))
		return -EINVAL;
	return dxl_bus_write(b, id, DXL_ADDR_BUS_WATCHDOG, &units_20ms, DXL_SIZE_BUS_WATCHDOG);
}

int dxl_bus_watchdog_get(struct dxl_bus *b, uint8_t id, int8_t *units_20ms)
{
	uint8_t raw;
	int ret;

	if (!units_20ms)
		return -EINVAL;
	ret = dxl_bus_read(b, id, DXL_ADDR_BUS_WATCHDOG, DXL_SIZE_BUS_WATCHDOG, &raw);
	if (ret < 0)
		return ret;
	/* The item is signed: -1 (0xFF) is the trip, 0x80 .. 0xFE no servo says. */
	if (!((int8_t)raw >= -1))
		return -EPROTO;
	*units_20ms = (int8_t)raw;
	return 0;
}

int dxl_bus_watchdog_clear(struct dxl_bus *b, uint8_t id)
{
	return dxl_bus_watchdog_set(b, id, 0);
}

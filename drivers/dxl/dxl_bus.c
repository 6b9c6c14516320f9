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
	/* The transaction under way: when its instruction went out and when
	 * its last status is due. */
	int64_t t0_ns, until_ns;
	/* A reply may still be on its way from a failed transaction (Protocol
	 * 2.0 has no sequence number): the next one that waits for a reply
	 * from a suspect ID (a bit per ID) first waits for the line to be
	 * quiet for quiet_ns, counted from fail_ns or the last stray byte. A
	 * stale reply from any other ID is skipped by its ID. */
	uint8_t suspect[256 / 8];
	bool any_suspect;
	int64_t fail_ns, quiet_ns;
	/* A split sync read under way (dxl_bus_sync_read_begin()): what was
	 * asked, of whom, and which of the caller's slots were left out as
	 * suspect. Its data lands in scratch when slots were left out. */
	bool pending;
	uint16_t p_len;
	int p_tx;
	size_t p_n, p_sent;
	uint8_t p_ids[DXL_BUS_MAX_SERVOS];    /* the caller's list */
	uint8_t p_sent_ids[DXL_BUS_MAX_SERVOS];
	uint8_t p_slot[DXL_BUS_MAX_SERVOS];   /* sent k -> caller's slot */
	int p_results[DXL_BUS_MAX_SERVOS];
	uint8_t scratch[DXL_BUS_MAX_SERVOS * DXL_BUS_MAX_READ];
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

/* When, from @t0_ns, @tx_bytes sent and @rx_bytes back in @replies status
 * packets are due. */
static int64_t due(const struct dxl_bus *b, int64_t t0_ns, size_t tx_bytes, size_t rx_bytes,
		   size_t replies)
{
	return t0_ns + (int64_t)(tx_bytes + rx_bytes) * dxl_link_byte_ns(b->link) +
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

/* The transaction under way failed, or met a frame it did not ask for:
 * a reply from @id may still come. Until the line has been quiet for as
 * long as this transaction's whole reply window, no reply from @id is
 * trusted. */
static void distrust(struct dxl_bus *b, uint8_t id)
{
	int64_t window_ns = b->until_ns - b->t0_ns;

	if (!b->any_suspect || window_ns > b->quiet_ns)
		b->quiet_ns = window_ns;
	b->suspect[id / 8] |= (uint8_t)(1u << (id % 8));
	b->any_suspect = true;
	b->fail_ns = aalr_mono_ns();
}

static void distrust_all(struct dxl_bus *b, const uint8_t *ids, size_t n)
{
	for (size_t i = 0; i < n; i++)
		distrust(b, ids[i]);
}

/* A reply from one of @ids (@n of them) could be a stale one. */
static bool suspect(const struct dxl_bus *b, const uint8_t *ids, size_t n)
{
	if (!b->any_suspect)
		return false;
	for (size_t i = 0; i < n; i++)
		if (b->suspect[ids[i] / 8] & (1u << (ids[i] % 8)))
			return true;
	return false;
}

/* Stray bytes may keep the line busy for at most this many quiet windows
 * before the next transaction gives up (a flood, a babbling device). */
#define QUIET_MAX_WINDOWS 4

/*
 * Wait until nothing has arrived for quiet_ns (since the failure, or the
 * last stray byte), dropping what comes. A stale reply is due within one
 * reply window of its deadline: it lands here, not in the next
 * transaction. Free when the caller's next call comes later than that
 * (the window has passed: a flush is enough); at most QUIET_MAX_WINDOWS
 * windows, then -ETIMEDOUT.
 */
static int quiet(struct dxl_bus *b)
{
	int64_t now = aalr_mono_ns(), give_up = now + QUIET_MAX_WINDOWS * b->quiet_ns;
	int64_t calm = b->fail_ns + b->quiet_ns;
	int r = dxl_link_discard_input(b->link);

	while (r == 0 && now < calm) {
		r = dxl_link_read(b->link, b->pend, sizeof(b->pend), calm < give_up ? calm : give_up);
		now = aalr_mono_ns();
		if (r > 0) {
			r = now < give_up ? 0 : -ETIMEDOUT;
			calm = now + b->quiet_ns;
		} else if (r == -ETIMEDOUT && now >= calm) {
			r = 0;
		}
	}
	if (r == 0) {
		memset(b->suspect, 0, sizeof(b->suspect));
		b->any_suspect = false;
	} else
		b->fail_ns = calm - b->quiet_ns; /* still busy: the window starts again */
	return r;
}

/*
 * Start a transaction of @len instruction bytes (what its builder
 * returned) and @rx_bytes back in @replies status packets from @ids (@n of
 * them): nothing stale may be taken for its reply. Sets t0_ns and
 * until_ns.
 */
static int send(struct dxl_bus *b, int len, size_t rx_bytes, size_t replies,
		const uint8_t *ids, size_t n)
{
	int ret;

	if (len < 0)
		return len;
	if (b->pending)
		return -EBUSY; /* it would discard the split sync read's replies */
	b->npend = 0;
	b->parser.have = 0;
	/* What waits for no reply reads nothing, so it leaves the input
	 * alone: a late reply queued there is the only thing that can let its
	 * suspect servo back in before the quiet window has passed (the next
	 * split begin recognises it), and a flush here threw it away. */
	if (replies == 0)
		ret = 0;
	else
		ret = suspect(b, ids, n) ? quiet(b) : dxl_link_discard_input(b->link);
	if (ret < 0)
		return ret;
	b->npend = 0;
	b->t0_ns = aalr_mono_ns();
	b->until_ns = due(b, b->t0_ns, (size_t)len, rx_bytes, replies);
	return dxl_link_write(b->link, b->tx, (size_t)len, b->until_ns);
}

/* The next frame by @until; -EIO when a frame with a bad CRC went by and
 * nothing is left to parse. The deadline is checked before every read, so
 * that bytes which keep coming (a flood) cannot hold the call past it. */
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
		if (aalr_mono_ns() >= until)
			return -ETIMEDOUT;
		r = dxl_link_read(b->link, b->pend + b->npend, sizeof(b->pend) - b->npend, until);
		if (r < 0)
			return r;
		b->npend += (size_t)r;
	}
}

/* Take status @f as @s's (NULL: a fast reply's, accounted by the caller)
 * answer with @len data bytes: 0, -EREMOTEIO or -EPROTO. */
static int take(struct dxl_bus *b, struct dxl_servo_state *s, const struct dxl_frame *f,
		uint16_t len)
{
	if (s) {
		s->rx++;
		s->known = true;
		s->last_error = f->error;
		s->alert = (f->error & DXL_ERR_ALERT) != 0;
	}
	if (DXL_ERR_NUMBER(f->error))
		return -EREMOTEIO;
	if (f->nparams != len) {
		distrust(b, f->id); /* the shape of another request's reply */
		return -EPROTO;
	}
	if (s)
		s->last_good_ns = aalr_mono_ns();
	return 0;
}

/* Count failure @ret against @s (may be NULL). */
static void count_failure(struct dxl_servo_state *s, int ret)
{
	if (!s)
		return;
	s->timeouts += ret == -ETIMEDOUT;
	s->crc_errors += ret == -EIO;
	s->errors++;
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
		/* Echoes (RS-485 adapters): skip. */
		if (f->inst != DXL_INST_STATUS)
			continue;
		/* Another servo's status: a late one, or another device. */
		if (f->id != id) {
			distrust(b, f->id);
			continue;
		}
		ret = take(b, s, f, len);
		if (ret == 0)
			return 0;
		break;
	}
	if (ret == -ETIMEDOUT || ret == -EIO)
		distrust(b, id);
	count_failure(s, ret);
	return ret;
}

int dxl_bus_ping(struct dxl_bus *b, uint8_t id, uint16_t *model, uint8_t *firmware)
{
	struct dxl_frame f;
	int n, ret;

	/* Every servo answers a broadcast ping: that is no one model. */
	if (!b || !servo_id_ok(id))
		return -EINVAL;
	n = dxl_build_ping(b->tx, sizeof(b->tx), id);
	ret = send(b, n, status_max(3), 1, &id, 1);
	if (ret < 0 || (ret = expect(b, id, 3, &f, b->until_ns)) < 0)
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

	if (!b || !out || !servo_id_ok(id) || !span_ok(addr, len))
		return -EINVAL;
	ret = check_reply(len);
	if (ret < 0)
		return ret;
	n = dxl_build_read(b->tx, sizeof(b->tx), id, addr, len);
	ret = send(b, n, status_max(len), 1, &id, 1);
	if (ret < 0 || (ret = expect(b, id, len, &f, b->until_ns)) < 0)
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

	if (ret < 0)
		return ret;
	n = dxl_build_write(b->tx, sizeof(b->tx), id, addr, data, len);
	ret = send(b, n, status_max(0), id == DXL_BROADCAST_ID ? 0 : 1, &id, 1);
	if (ret < 0 || id == DXL_BROADCAST_ID)
		return ret;
	return expect(b, id, 0, &f, b->until_ns);
}

/* @id is one of @ids (@n of them). */
static bool in_list(const uint8_t *ids, size_t n, uint8_t id)
{
	for (size_t i = 0; i < n; i++)
		if (ids[i] == id)
			return true;
	return false;
}

/*
 * A whole status frame, good CRC, from suspect @id, which was not asked
 * since it became suspect (a split read leaves it out; anything else waits
 * for the quiet line first): it is that ID's one outstanding reply, and its
 * last word. The ID is trusted again, and the line's quiet window is not
 * restarted: restarting it on the very reply that ends the doubt kept the
 * ID (and every other suspect) out of the split read for as long as
 * replies kept coming late, past the servo timeout on a loaded machine.
 */
static void late_reply(struct dxl_bus *b, uint8_t id)
{
	struct dxl_servo_state *st = state(b, id);

	b->suspect[id / 8] &= (uint8_t)~(1u << (id % 8));
	if (st)
		st->late++;
}

/* Slot @i of a sync read is still waited for. */
#define SLOT_OPEN 1

/*
 * Sync read replies, matched to their slots by ID in whatever order and
 * with whatever gaps they come. Slot i's reply is due after the
 * instruction, i + 1 statuses and i + 1 return delays (and the margin): the
 * wait ends when every open slot is past due, so a missing servo costs its
 * own share of the deadline and no more. A frame with a bad CRC cannot say
 * whose it was: it is charged to the first open slot (replies come in list
 * order).
 */
static int sync_replies(struct dxl_bus *b, uint16_t len, const uint8_t *ids, size_t n,
			int tx, int64_t until_ns, uint8_t *out, int *results)
{
	struct dxl_servo_state *s[DXL_BUS_MAX_SERVOS];
	uint64_t crc_seen = b->parser.counts.crc_errors;
	size_t first = 0, last = n; /* open slots lie in [first, last) */
	int good = 0;

	for (size_t i = 0; i < n; i++) {
		s[i] = state(b, ids[i]);
		if (s[i])
			s[i]->tx++;
		results[i] = SLOT_OPEN;
	}
	while (first < last) {
		struct dxl_frame f;
		int64_t until = due(b, b->t0_ns, (size_t)tx, last * status_max(len), last);
		int r;

		if (until_ns != 0)
			until = until_ns; /* the caller's deadline instead of the line's */
		r = receive(b, &f, until);
		size_t k;

		for (; b->parser.counts.crc_errors > crc_seen && first < last; crc_seen++) {
			results[first] = -EIO;
			distrust_all(b, ids, n); /* whose it was is not known */
			count_failure(s[first], -EIO);
		}
		if (r == 0 && f.inst == DXL_INST_STATUS) {
			for (k = first; k < last && !(results[k] == SLOT_OPEN && ids[k] == f.id); k++)
				;
			if (k == last && suspect(b, &f.id, 1) && !in_list(ids, n, f.id)) {
				late_reply(b, f.id);
			} else if (k == last) {
				distrust(b, f.id); /* a late one, or another device's */
			} else {
				results[k] = take(b, s[k], &f, len);
				if (results[k] == 0) {
					memcpy(out + k * len, f.params, len);
					good++;
				} else {
					count_failure(s[k], results[k]);
				}
			}
		} else if (r < 0 && r != -EIO) {
			for (k = first; k < last; k++) {
				if (results[k] != SLOT_OPEN)
					continue;
				results[k] = r;
				count_failure(s[k], r);
				if (r == -ETIMEDOUT)
					distrust(b, ids[k]);
			}
			break;
		}
		while (first < last && results[first] != SLOT_OPEN)
			first++;
		while (last > first && results[last - 1] != SLOT_OPEN)
			last--;
	}
	return good;
}

int dxl_bus_sync_read(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
		      size_t n, uint8_t *out, int *results)
{
	int tx, ret = check_sync_read(b, addr, len, ids, n, out, results, false);

	if (ret < 0)
		return ret;
	tx = dxl_build_sync_read(b->tx, sizeof(b->tx), addr, len, ids, n, false);
	ret = send(b, tx, n * status_max(len), n, ids, n);
	if (ret < 0)
		return ret;
	return sync_replies(b, len, ids, n, tx, 0, out, results);
}

/*
 * The non-waiting form of the suspect rule: a suspect ID is trusted again
 * once the line has been quiet for its window, or as soon as its late reply
 * has come. A suspect ID has exactly one reply outstanding (nothing is sent
 * to it while it is suspect: a split read leaves it out, any other
 * transaction first waits for the quiet line), so a whole status frame from
 * it, with a good CRC, is that reply and the last word it will say: it is
 * dropped (counted as late) and the ID asked again at once. Anything else
 * that arrives (garbage, a broken or partial frame, another ID's status)
 * starts the window again. Nothing here waits: what is still suspect is
 * left out of the request instead (its slot answers -EAGAIN).
 */
static int calm_nowait(struct dxl_bus *b)
{
	int64_t now = aalr_mono_ns();
	int r;

	b->parser.have = 0;
	while ((r = dxl_link_read(b->link, b->pend, sizeof(b->pend), 0)) > 0) {
		struct dxl_parser_counts before = b->parser.counts;
		size_t off = 0, used = (size_t)r;
		bool stray = false;

		while (off < used) {
			struct dxl_frame f;
			bool got = false;

			off += dxl_parser_feed(&b->parser, b->pend + off, used - off, &f, &got);
			if (!got)
				continue;
			if (f.inst == DXL_INST_STATUS && suspect(b, &f.id, 1)) {
				late_reply(b, f.id);
			} else {
				stray = true;
			}
		}
		if (stray || b->parser.have != 0 || b->parser.counts.crc_errors != before.crc_errors ||
		    b->parser.counts.resyncs != before.resyncs ||
		    b->parser.counts.bad_length != before.bad_length)
			b->fail_ns = now; /* the line is still busy with something */
	}
	b->parser.have = 0;
	if (r != -ETIMEDOUT)
		return r;
	b->any_suspect = false;
	for (size_t i = 0; i < sizeof(b->suspect) && !b->any_suspect; i++)
		b->any_suspect = b->suspect[i] != 0;
	if (b->any_suspect && now >= b->fail_ns + b->quiet_ns) {
		memset(b->suspect, 0, sizeof(b->suspect));
		b->any_suspect = false;
	}
	return 0;
}

int dxl_bus_sync_read_begin(struct dxl_bus *b, uint16_t addr, uint16_t len, const uint8_t *ids,
			    size_t n)
{
	int tx, ret;

	if (!b || !ids_ok(ids, n) || !span_ok(addr, len))
		return -EINVAL;
	if (b->pending)
		return -EBUSY;
	ret = check_reply(len);
	if (ret < 0)
		return ret;
	if (b->any_suspect) {
		ret = calm_nowait(b);
		if (ret < 0)
			return ret;
	}
	b->p_sent = 0;
	for (size_t i = 0; i < n; i++) {
		b->p_ids[i] = ids[i];
		b->p_results[i] = -EAGAIN;
		if (suspect(b, &ids[i], 1))
			continue;
		b->p_slot[b->p_sent] = (uint8_t)i;
		b->p_sent_ids[b->p_sent++] = ids[i];
	}
	b->p_n = n;
	b->p_len = len;
	b->p_tx = 0;
	if (b->p_sent > 0) {
		/* No ID sent is suspect, so send() only flushes and writes. */
		tx = dxl_build_sync_read(b->tx, sizeof(b->tx), addr, len, b->p_sent_ids, b->p_sent,
					 false);
		ret = send(b, tx, b->p_sent * status_max(len), b->p_sent, b->p_sent_ids, b->p_sent);
		if (ret < 0)
			return ret;
		b->p_tx = tx;
	}
	b->pending = true;
	return (int)b->p_sent;
}

bool dxl_bus_sync_read_pending(const struct dxl_bus *b)
{
	return b && b->pending;
}

int dxl_bus_sync_read_finish(struct dxl_bus *b, int64_t wait_until_ns, uint8_t *out,
			     int *results)
{
	int64_t now;
	bool all_sent;
	int good = 0, r;

	if (!b || !out || !results)
		return -EINVAL;
	if (!b->pending)
		return -ENOMSG;
	b->pending = false;
	all_sent = b->p_sent == b->p_n;
	if (b->p_sent > 0) {
		/* What has come so far: the wait below ends at once when its
		 * deadline has passed, so it must find the replies parsed. */
		now = aalr_mono_ns();
		while (b->npend < sizeof(b->pend) &&
		       (r = dxl_link_read(b->link, b->pend + b->npend, sizeof(b->pend) - b->npend,
					  0)) > 0)
			b->npend += (size_t)r;
		good = sync_replies(b, b->p_len, b->p_sent_ids, b->p_sent, b->p_tx,
				    wait_until_ns == 0 ? 0 : wait_until_ns > now ? wait_until_ns : now,
				    all_sent ? out : b->scratch, all_sent ? results : b->p_results);
	}
	if (all_sent)
		return good;
	for (size_t k = 0; k < b->p_sent; k++) {
		size_t i = b->p_slot[k];

		results[i] = b->p_results[k];
		if (results[i] == 0)
			memcpy(out + i * b->p_len, b->scratch + k * b->p_len, b->p_len);
	}
	for (size_t i = 0; i < b->p_n; i++) {
		bool sent = false;

		for (size_t k = 0; k < b->p_sent && !sent; k++)
			sent = b->p_slot[k] == i;
		if (!sent)
			results[i] = -EAGAIN;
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
	return send(b, tx, 0, 0, NULL, 0);
}

/* A no-data instruction to @id, acknowledged unless broadcast; @len is what
 * its builder returned (checked by the caller's own checks first). */
static int simple(struct dxl_bus *b, uint8_t id, int len)
{
	struct dxl_frame f;
	int ret = send(b, len, status_max(0), id == DXL_BROADCAST_ID ? 0 : 1, &id, 1);

	if (ret < 0 || id == DXL_BROADCAST_ID)
		return ret;
	return expect(b, id, 0, &f, b->until_ns);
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
	return send(b, tx, 0, 0, NULL, 0);
}

int dxl_bus_bulk_read(struct dxl_bus *b, const struct dxl_bulk_item *items, size_t n,
		      uint8_t *out, int *results)
{
	uint8_t ids[DXL_BUS_MAX_SERVOS] = {0};
	struct dxl_frame f;
	size_t rx = 0, off = 0;
	int tx, ret, good = 0;

	if (!b || !out || !results || !items_ok(items, n, false))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		ret = check_reply(items[i].len);
		if (ret < 0)
			return ret;
		rx += status_max(items[i].len);
	}
	tx = dxl_build_bulk_read(b->tx, sizeof(b->tx), items, n, false);
	for (size_t i = 0; i < n; i++)
		ids[i] = items[i].id;
	ret = send(b, tx, rx, n, ids, n);
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < n; off += items[i].len, i++) {
		results[i] = expect(b, items[i].id, items[i].len, &f, b->until_ns);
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
	static const uint8_t fast_id = DXL_BROADCAST_ID; /* the combined reply's */
	uint16_t lens[DXL_BUS_MAX_SERVOS];
	struct dxl_frame f;
	int tx, ret = check_sync_read(b, addr, len, ids, n, out, results, true), good = 0;

	if (ret < 0)
		return ret;
	tx = dxl_build_sync_read(b->tx, sizeof(b->tx), addr, len, ids, n, true);
	ret = send(b, tx, 8 + n * (4u + len), n, &fast_id, 1);
	if (ret < 0)
		return ret;
	for (size_t i = 0; i < n; i++)
		lens[i] = len;
	/* Blocks: id + data (+ crc) for the first, err + id + data (+ crc)
	 * after; the last one's CRC is the frame's. */
	ret = expect(b, DXL_BROADCAST_ID, (uint16_t)(n * (1u + len) + 3u * (n - 1)), &f,
		     b->until_ns);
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
	uint8_t pos[DXL_SIZE_PRESENT_POSITION], one = on, hw = 0;
	int ret;

	/* On reads the servo's position first: one servo, not a broadcast. */
	if (!b || !(on ? servo_id_ok(id) : target_id_ok(id)))
		return -EINVAL;
	if (on) {
		/* A latched shutdown locks torque off until a reboot: asking
		 * would fail or, on a servo that took it, drive a faulty one. */
		ret = dxl_bus_read(b, id, DXL_ADDR_HARDWARE_ERROR_STATUS,
				   DXL_SIZE_HARDWARE_ERROR_STATUS, &hw);
		if (ret < 0)
			return ret;
		if (hw != 0)
			return -EIO;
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
	int64_t give_up;
	uint8_t hw = 0xFF;

	if (!b || !servo_id_ok(id) || (n && !settings))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		uint8_t size = settings[i].size;

		if (!(size == 1 || size == 2 || size == 4) || !span_ok(settings[i].addr, size))
			return -EINVAL;
	}
	len = dxl_build_reboot(b->tx, sizeof(b->tx), id);
	ret = send(b, len, status_max(0), 1, &id, 1);
	if (ret < 0)
		return ret;
	(void)expect(b, id, 0, &f, b->until_ns); /* the reboot's own status, if any */
	/* Answering again means booted; give it up to a second by the clock
	 * (a count of tries would stretch with each ping's own timeout). A
	 * ping answered late is drained before the next transaction, so it
	 * cannot shift the reads below by one. */
	give_up = aalr_mono_ns() + 1000000000;
	do {
		ret = dxl_bus_ping(b, id, NULL, NULL);
		if (ret == 0)
			break;
		usleep(10000);
	} while (aalr_mono_ns() < give_up);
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

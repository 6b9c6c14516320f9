/* SPDX-License-Identifier: MIT */
/*
 * Protocol 2.0 codec: building, stuffing, CRC, incremental parsing.
 * Pure: no I/O, no allocation, bounded work per byte.
 */
#include <errno.h>
#include <string.h>

#include "dxl_proto.h"

#define HEADER_LEN 7u /* FF FF FD 00 ID LEN_L LEN_H */

/*
 * CRC-16/BUYPASS table: entry i is the CRC register after shifting byte i in
 * MSB-first, poly 0x8005 (c = i << 8, then 8 times c = c & 0x8000 ? (c << 1) ^
 * 0x8005 : c << 1). Written out: generating it with nested macros took clang
 * 40 s per compile. test_dxl_packet recomputes every entry bitwise.
 */
static const uint16_t crc_table[256] = {
	0x0000, 0x8005, 0x800F, 0x000A, 0x801B, 0x001E, 0x0014, 0x8011,
	0x8033, 0x0036, 0x003C, 0x8039, 0x0028, 0x802D, 0x8027, 0x0022,
	0x8063, 0x0066, 0x006C, 0x8069, 0x0078, 0x807D, 0x8077, 0x0072,
	0x0050, 0x8055, 0x805F, 0x005A, 0x804B, 0x004E, 0x0044, 0x8041,
	0x80C3, 0x00C6, 0x00CC, 0x80C9, 0x00D8, 0x80DD, 0x80D7, 0x00D2,
	0x00F0, 0x80F5, 0x80FF, 0x00FA, 0x80EB, 0x00EE, 0x00E4, 0x80E1,
	0x00A0, 0x80A5, 0x80AF, 0x00AA, 0x80BB, 0x00BE, 0x00B4, 0x80B1,
	0x8093, 0x0096, 0x009C, 0x8099, 0x0088, 0x808D, 0x8087, 0x0082,
	0x8183, 0x0186, 0x018C, 0x8189, 0x0198, 0x819D, 0x8197, 0x0192,
	0x01B0, 0x81B5, 0x81BF, 0x01BA, 0x81AB, 0x01AE, 0x01A4, 0x81A1,
	0x01E0, 0x81E5, 0x81EF, 0x01EA, 0x81FB, 0x01FE, 0x01F4, 0x81F1,
	0x81D3, 0x01D6, 0x01DC, 0x81D9, 0x01C8, 0x81CD, 0x81C7, 0x01C2,
	0x0140, 0x8145, 0x814F, 0x014A, 0x815B, 0x015E, 0x0154, 0x8151,
	0x8173, 0x0176, 0x017C, 0x8179, 0x0168, 0x816D, 0x8167, 0x0162,
	0x8123, 0x0126, 0x012C, 0x8129, 0x0138, 0x813D, 0x8137, 0x0132,
	0x0110, 0x8115, 0x811F, 0x011A, 0x810B, 0x010E, 0x0104, 0x8101,
	0x8303, 0x0306, 0x030C, 0x8309, 0x0318, 0x831D, 0x8317, 0x0312,
	0x0330, 0x8335, 0x833F, 0x033A, 0x832B, 0x032E, 0x0324, 0x8321,
	0x0360, 0x8365, 0x836F, 0x036A, 0x837B, 0x037E, 0x0374, 0x8371,
	0x8353, 0x0356, 0x035C, 0x8359, 0x0348, 0x834D, 0x8347, 0x0342,
	0x03C0, 0x83C5, 0x83CF, 0x03CA, 0x83DB, 0x03DE, 0x03D4, 0x83D1,
	0x83F3, 0x03F6, 0x03FC, 0x83F9, 0x03E8, 0x83ED, 0x83E7, 0x03E2,
	0x83A3, 0x03A6, 0x03AC, 0x83A9, 0x03B8, 0x83BD, 0x83B7, 0x03B2,
	0x0390, 0x8395, 0x839F, 0x039A, 0x838B, 0x038E, 0x0384, 0x8381,
	0x0280, 0x8285, 0x828F, 0x028A, 0x829B, 0x029E, 0x0294, 0x8291,
	0x82B3, 0x02B6, 0x02BC, 0x82B9, 0x02A8, 0x82AD, 0x82A7, 0x02A2,
	0x82E3, 0x02E6, 0x02EC, 0x82E9, 0x02F8, 0x82FD, 0x82F7, 0x02F2,
	0x02D0, 0x82D5, 0x82DF, 0x02DA, 0x82CB, 0x02CE, 0x02C4, 0x82C1,
	0x8243, 0x0246, 0x024C, 0x8249, 0x0258, 0x825D, 0x8257, 0x0252,
	0x0270, 0x8275, 0x827F, 0x027A, 0x826B, 0x026E, 0x0264, 0x8261,
	0x0220, 0x8225, 0x822F, 0x022A, 0x823B, 0x023E, 0x0234, 0x8231,
	0x8213, 0x0216, 0x021C, 0x8219, 0x0208, 0x820D, 0x8207, 0x0202,
};

uint16_t dxl_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
	for (size_t i = 0; i < n; i++)
		crc = (uint16_t)((crc << 8) ^ crc_table[((crc >> 8) ^ data[i]) & 0xFFu]);
	return crc;
}

const char *dxl_err_name(uint8_t number)
{
	static const char *names[] = {
		"no error", "Result Fail", "Instruction Error", "CRC Error",
		"Data Range Error", "Data Length Error", "Data Limit Error", "Access Error",
	};

	return number < sizeof(names) / sizeof(names[0]) ? names[number] : "unknown error";
}

/* ---- building ---- */

/*
 * Copy @n bytes to @out stuffing every FF FF FD with one more FD. @prev2 /
 * @prev1 are the two bytes before (the stuffing window spans INST and the
 * parameters as one stream). Returns bytes written or -ENOSPC.
 */
static int stuff(uint8_t *out, size_t cap, const uint8_t *in, size_t n, uint8_t *prev2,
		 uint8_t *prev1)
{
	size_t w = 0;

	for (size_t i = 0; i < n; i++) {
		if (w >= cap)
			return -ENOSPC;
		out[w++] = in[i];
		if (*prev2 == 0xFF && *prev1 == 0xFF && in[i] == 0xFD) {
			if (w >= cap)
				return -ENOSPC;
			out[w++] = 0xFD;
			/* The added FD starts a fresh window: FF FF FD FD FD
			 * needs no second stuffing. */
			*prev2 = 0xFD;
			*prev1 = 0xFD;
			continue;
		}
		*prev2 = *prev1;
		*prev1 = in[i];
	}
	return (int)w;
}

/* Build from up to two parameter pieces (so that callers need no scratch
 * buffer to prepend an address to data). */
static int build2(uint8_t *buf, size_t cap, uint8_t id, uint8_t inst, const uint8_t *a,
		  size_t na, const uint8_t *b, size_t nb)
{
	uint8_t prev2 = 0, prev1 = 0;
	size_t limit = cap < DXL_MAX_FRAME ? cap : DXL_MAX_FRAME, w;
	uint16_t crc;
	int ret;

	if ((id > DXL_MAX_ID && id != DXL_BROADCAST_ID) || (na && !a) || (nb && !b))
		return -EINVAL;
	if (limit < HEADER_LEN + 3)
		return -ENOSPC;
	buf[0] = 0xFF;
	buf[1] = 0xFF;
	buf[2] = 0xFD;
	buf[3] = 0x00;
	buf[4] = id;
	w = HEADER_LEN;
	ret = stuff(buf + w, limit - w - 2, &inst, 1, &prev2, &prev1);
	if (ret < 0)
		return ret;
	w += (size_t)ret;
	ret = stuff(buf + w, limit - w - 2, a, na, &prev2, &prev1);
	if (ret < 0)
		return ret;
	w += (size_t)ret;
	ret = stuff(buf + w, limit - w - 2, b, nb, &prev2, &prev1);
	if (ret < 0)
		return ret;
	w += (size_t)ret;
	dxl_put_u16(buf + 5, (uint16_t)(w - HEADER_LEN + 2));
	crc = dxl_crc16(0, buf, w);
	dxl_put_u16(buf + w, crc);
	return (int)(w + 2);
}

int dxl_build(uint8_t *buf, size_t cap, uint8_t id, uint8_t inst, const uint8_t *params,
	      size_t nparams)
{
	return build2(buf, cap, id, inst, params, nparams, NULL, 0);
}

int dxl_build_ping(uint8_t *buf, size_t cap, uint8_t id)
{
	return build2(buf, cap, id, DXL_INST_PING, NULL, 0, NULL, 0);
}

int dxl_build_read(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr, uint16_t len)
{
	uint8_t p[4];

	if (len == 0)
		return -EINVAL;
	dxl_put_u16(p, addr);
	dxl_put_u16(p + 2, len);
	return build2(buf, cap, id, DXL_INST_READ, p, 4, NULL, 0);
}

static int build_write(uint8_t *buf, size_t cap, uint8_t id, uint8_t inst, uint16_t addr,
		       const uint8_t *data, uint16_t len)
{
	uint8_t p[2];

	if (len == 0)
		return -EINVAL;
	dxl_put_u16(p, addr);
	return build2(buf, cap, id, inst, p, 2, data, len);
}

int dxl_build_write(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr, const uint8_t *data,
		    uint16_t len)
{
	return build_write(buf, cap, id, DXL_INST_WRITE, addr, data, len);
}

int dxl_build_reg_write(uint8_t *buf, size_t cap, uint8_t id, uint16_t addr,
			const uint8_t *data, uint16_t len)
{
	return build_write(buf, cap, id, DXL_INST_REG_WRITE, addr, data, len);
}

int dxl_build_action(uint8_t *buf, size_t cap, uint8_t id)
{
	return build2(buf, cap, id, DXL_INST_ACTION, NULL, 0, NULL, 0);
}

int dxl_build_reboot(uint8_t *buf, size_t cap, uint8_t id)
{
	return build2(buf, cap, id, DXL_INST_REBOOT, NULL, 0, NULL, 0);
}

int dxl_build_clear(uint8_t *buf, size_t cap, uint8_t id)
{
	/* The e-Manual's fixed key: 01 'D' 'X' 'L' '"'. */
	static const uint8_t key[5] = {0x01, 0x44, 0x58, 0x4C, 0x22};

	return build2(buf, cap, id, DXL_INST_CLEAR, key, sizeof(key), NULL, 0);
}

int dxl_build_factory_reset(uint8_t *buf, size_t cap, uint8_t id, uint8_t mode,
			    bool i_mean_it)
{
	if (!i_mean_it)
		return -EPERM;
	if (mode != 0xFF && mode != 0x01 && mode != 0x02)
		return -EINVAL;
	return build2(buf, cap, id, DXL_INST_FACTORY_RESET, &mode, 1, NULL, 0);
}

static bool ids_ok(const uint8_t *ids, size_t n)
{
	if (!ids || n == 0)
		return false;
	for (size_t i = 0; i < n; i++) {
		if (ids[i] > DXL_MAX_ID)
			return false;
		for (size_t j = 0; j < i; j++)
			if (ids[j] == ids[i])
				return false;
	}
	return true;
}

int dxl_build_sync_read(uint8_t *buf, size_t cap, uint16_t addr, uint16_t len,
			const uint8_t *ids, size_t n, bool fast)
{
	uint8_t p[4];

	if (len == 0 || !ids_ok(ids, n))
		return -EINVAL;
	dxl_put_u16(p, addr);
	dxl_put_u16(p + 2, len);
	return build2(buf, cap, DXL_BROADCAST_ID,
		      fast ? DXL_INST_FAST_SYNC_READ : DXL_INST_SYNC_READ, p, 4, ids, n);
}

/* Builders whose parameters interleave per servo assemble them in a local
 * block first: bounded by DXL_MAX_PARAMS, on the stack. */
int dxl_build_sync_write(uint8_t *buf, size_t cap, uint16_t addr, uint16_t len,
			 const uint8_t *ids, const uint8_t *data, size_t n)
{
	uint8_t p[DXL_MAX_PARAMS];
	size_t w = 4;

	if (len == 0 || !data || !ids_ok(ids, n))
		return -EINVAL;
	if (4 + n * (1 + (size_t)len) > sizeof(p))
		return -ENOSPC;
	dxl_put_u16(p, addr);
	dxl_put_u16(p + 2, len);
	for (size_t i = 0; i < n; i++) {
		p[w++] = ids[i];
		memcpy(p + w, data + i * len, len);
		w += len;
	}
	return build2(buf, cap, DXL_BROADCAST_ID, DXL_INST_SYNC_WRITE, p, w, NULL, 0);
}

static bool bulk_ok(const struct dxl_bulk_item *items, size_t n, bool need_data)
{
	if (!items || n == 0)
		return false;
	for (size_t i = 0; i < n; i++) {
		if (items[i].id > DXL_MAX_ID || items[i].len == 0 || (need_data && !items[i].data))
			return false;
		for (size_t j = 0; j < i; j++)
			if (items[j].id == items[i].id)
				return false;
	}
	return true;
}

int dxl_build_bulk_read(uint8_t *buf, size_t cap, const struct dxl_bulk_item *items, size_t n,
			bool fast)
{
	uint8_t p[DXL_MAX_PARAMS];
	size_t w = 0;

	if (!bulk_ok(items, n, false))
		return -EINVAL;
	if (n * 5 > sizeof(p))
		return -ENOSPC;
	for (size_t i = 0; i < n; i++) {
		p[w] = items[i].id;
		dxl_put_u16(p + w + 1, items[i].addr);
		dxl_put_u16(p + w + 3, items[i].len);
		w += 5;
	}
	return build2(buf, cap, DXL_BROADCAST_ID,
		      fast ? DXL_INST_FAST_BULK_READ : DXL_INST_BULK_READ, p, w, NULL, 0);
}

int dxl_build_bulk_write(uint8_t *buf, size_t cap, const struct dxl_bulk_item *items,
			 size_t n)
{
	uint8_t p[DXL_MAX_PARAMS];
	size_t w = 0;

	if (!bulk_ok(items, n, true))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		if (w + 5 + items[i].len > sizeof(p))
			return -ENOSPC;
		p[w] = items[i].id;
		dxl_put_u16(p + w + 1, items[i].addr);
		dxl_put_u16(p + w + 3, items[i].len);
		memcpy(p + w + 5, items[i].data, items[i].len);
		w += 5 + items[i].len;
	}
	return build2(buf, cap, DXL_BROADCAST_ID, DXL_INST_BULK_WRITE, p, w, NULL, 0);
}

/* ---- parsing ---- */

void dxl_parser_reset(struct dxl_parser *p)
{
	p->have = 0;
	memset(&p->counts, 0, sizeof(p->counts));
}

/* Whether buf[0..have) can still be the start of a frame. */
static bool prefix_ok(const uint8_t *b, size_t have)
{
	static const uint8_t hdr[4] = {0xFF, 0xFF, 0xFD, 0x00};

	for (size_t i = 0; i < have && i < 4; i++)
		if (b[i] != hdr[i])
			return false;
	if (have > 4 && b[4] > DXL_MAX_ID && b[4] != DXL_BROADCAST_ID)
		return false;
	return true;
}

/* Drop the first byte and any following ones that cannot start a frame. */
static void resync(struct dxl_parser *p)
{
	do {
		memmove(p->buf, p->buf + 1, --p->have);
		p->counts.resyncs++;
	} while (p->have && !prefix_ok(p->buf, p->have));
}

/* Remove one FD from every FF FF FD FD in @in; returns the length. */
static size_t unstuff(uint8_t *out, const uint8_t *in, size_t n)
{
	size_t w = 0;

	for (size_t i = 0; i < n; i++) {
		/* Compare with the *input* stream: the SDK compacted in place
		 * and re-read bytes it had already moved. */
		if (i >= 3 && in[i] == 0xFD && in[i - 1] == 0xFD && in[i - 2] == 0xFF &&
		    in[i - 3] == 0xFF)
			continue;
		out[w++] = in[i];
	}
	return w;
}

/* The first @flen bytes of buf are a whole frame: check it, deliver it,
 * keep what follows it for the next scan. */
static bool finish(struct dxl_parser *p, size_t flen, struct dxl_frame *f)
{
	size_t body = flen - HEADER_LEN - 2;
	const uint8_t *inst = p->buf + HEADER_LEN;
	size_t n;

	if (dxl_crc16(0, p->buf, flen - 2) != dxl_get_u16(p->buf + flen - 2)) {
		p->counts.crc_errors++;
		resync(p);
		return false;
	}
	/* Unstuff INST..params as one stream (the window spans INST), except
	 * the fast replies from ID 0xFE, which are sent unstuffed. */
	if (p->buf[4] == DXL_BROADCAST_ID && inst[0] == DXL_INST_STATUS) {
		memcpy(p->params, inst, body);
		n = body;
	} else {
		n = unstuff(p->params, inst, body);
	}
	f->id = p->buf[4];
	f->inst = p->params[0];
	if (f->inst == DXL_INST_STATUS && n >= 2) {
		f->error = p->params[1];
		f->params = p->params + 2;
		f->nparams = (uint16_t)(n - 2);
	} else {
		f->error = 0;
		f->params = p->params + 1;
		f->nparams = (uint16_t)(n - 1);
	}
	p->counts.frames++;
	p->have -= flen;
	memmove(p->buf, p->buf + flen, p->have);
	return true;
}

/* Look at what is buffered: deliver a frame if one is complete. */
static bool scan(struct dxl_parser *p, struct dxl_frame *f)
{
	while (p->have) {
		size_t len;

		if (!prefix_ok(p->buf, p->have)) {
			resync(p);
			continue;
		}
		if (p->have < HEADER_LEN)
			return false;
		len = dxl_get_u16(p->buf + 5);
		/* INST + CRC at least; the whole frame must fit. */
		if (len < 3 || HEADER_LEN + len > DXL_MAX_FRAME) {
			p->counts.bad_length++;
			resync(p);
			continue;
		}
		if (p->have < HEADER_LEN + len)
			return false;
		if (finish(p, HEADER_LEN + len, f))
			return true;
	}
	return false;
}

size_t dxl_parser_feed(struct dxl_parser *p, const uint8_t *data, size_t n,
		       struct dxl_frame *frame, bool *got)
{
	size_t used = 0;

	/* Bytes left from a frame that failed its CRC may hold a whole one. */
	*got = scan(p, frame);
	while (!*got && used < n) {
		p->buf[p->have++] = data[used++];
		*got = scan(p, frame);
	}
	return used;
}

int dxl_status_check(const struct dxl_frame *f, uint8_t id, uint16_t len)
{
	if (f->inst != DXL_INST_STATUS)
		return -EPROTO;
	if (f->id != id)
		return -ENXIO;
	if (f->nparams != len)
		return -EMSGSIZE;
	return 0;
}

int dxl_fast_block(const struct dxl_frame *f, const uint16_t *lens, size_t nblocks,
		   size_t index, uint8_t *err, uint8_t *id, const uint8_t **data)
{
	/* The frame's own error byte is block 0's; f->params starts at block
	 * 0's ID. Block k (k > 0) is err, id, data, crc. */
	size_t off = 0, need = 0;

	if (f->inst != DXL_INST_STATUS || f->id != DXL_BROADCAST_ID || index >= nblocks)
		return -EPROTO;
	for (size_t k = 0; k < nblocks; k++)
		need += (k ? 1u : 0u) + 1u + lens[k] + (k + 1 < nblocks ? 2u : 0u);
	if (f->nparams != need)
		return -EMSGSIZE;
	for (size_t k = 0; k < index; k++)
		off += (k ? 1u : 0u) + 1u + lens[k] + 2u;
	if (index == 0) {
		*err = f->error;
		*id = f->params[0];
		*data = f->params + 1;
	} else {
		*err = f->params[off];
		*id = f->params[off + 1];
		*data = f->params + off + 2;
	}
	return 0;
}

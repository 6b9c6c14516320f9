/* SPDX-License-Identifier: MIT */
/*
 * Protocol 2.0 codec: the e-Manual's example packets byte for byte,
 * stuffing both ways (the payload DynamixelSDK mis-decodes included),
 * resync, CRC errors, lengths, IDs, error numbers, fast replies.
 */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "dxl_proto.h"

#define BUF 256

static void assert_packet(const uint8_t *got, int len, const uint8_t *want, size_t wlen)
{
	assert_int_equal(len, (int)wlen);
	assert_memory_equal(got, want, wlen);
}

/* Feed @n bytes, expecting exactly one frame at the end of them. */
static struct dxl_frame parse_one(struct dxl_parser *p, const uint8_t *b, size_t n)
{
	struct dxl_frame f;
	bool got = false;
	size_t used = dxl_parser_feed(p, b, n, &f, &got);

	assert_true(got);
	assert_int_equal(used, n);
	return f;
}

static void crc_matches_the_catalogue_and_the_sdk_table(void **state)
{
	const uint8_t check[] = "123456789";
	static const uint16_t sdk_first[5] = {0x0000, 0x8005, 0x800F, 0x000A, 0x801B};

	(void)state;
	assert_int_equal(dxl_crc16(0, check, 9), 0xFEE8);
	for (uint8_t i = 0; i < 5; i++) {
		/* A single byte b through a zero register is table[b]. */
		assert_int_equal(dxl_crc16(0, &i, 1), sdk_first[i]);
	}
}

/* The RT loop builds its Sync Read and Sync Write and parses the replies with
 * the codec every cycle. */
static void building_and_parsing_never_allocate(void **state)
{
	static struct dxl_parser p;
	const uint8_t ids[4] = {1, 2, 3, 4};
	uint8_t buf[DXL_MAX_FRAME], goal[16] = {0}, status[32];
	struct dxl_frame f;
	int frames = 0;

	(void)state;
	dxl_parser_reset(&p);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 10000; i++) {
		int n = dxl_build_sync_read(buf, sizeof(buf), 126, 10, ids, 4, false);
		int m = dxl_build_sync_write(buf, sizeof(buf), 116, 4, ids, goal, 4);
		/* A status packet of ID 1 with 4 data bytes, then parsed. */
		uint8_t data[4] = {(uint8_t)i, 0, 0, 0};
		int k = dxl_build(status, sizeof(status), 1, DXL_INST_STATUS, data, 4);
		bool got = false;
		size_t used = 0;

		while (used < (size_t)k && !got)
			used += dxl_parser_feed(&p, status + used, (size_t)k - used, &f, &got);
		frames += n > 0 && m > 0 && got && dxl_status_check(&f, 1, 3) == 0;
	}
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(frames, 10000);
}

/* The written-out table against the polynomial, bit by bit, for every byte
 * and for a register that is not zero. */
static uint16_t crc_bitwise(uint16_t crc, const uint8_t *d, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		crc ^= (uint16_t)(d[i] << 8);
		for (int b = 0; b < 8; b++)
			crc = (uint16_t)(crc & 0x8000u ? ((unsigned)crc << 1) ^ 0x8005u : (unsigned)crc << 1);
	}
	return crc;
}

static void crc_table_matches_the_polynomial_bit_by_bit(void **state)
{
	(void)state;
	for (unsigned v = 0; v < 256; v++) {
		uint8_t b = (uint8_t)v;

		assert_int_equal(dxl_crc16(0, &b, 1), crc_bitwise(0, &b, 1));
		assert_int_equal(dxl_crc16(0xA5C3, &b, 1), crc_bitwise(0xA5C3, &b, 1));
	}
}

static void ping_packets_are_the_emanual_ones(void **state)
{
	static const uint8_t ping1[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E};
	static const uint8_t pingb[] = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x03, 0x00, 0x01, 0x31, 0x42};
	uint8_t b[BUF];

	(void)state;
	assert_packet(b, dxl_build_ping(b, sizeof(b), 1), ping1, sizeof(ping1));
	assert_packet(b, dxl_build_ping(b, sizeof(b), DXL_BROADCAST_ID), pingb, sizeof(pingb));
}

static void read_and_sync_packets_are_the_emanual_ones(void **state)
{
	static const uint8_t read[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x07, 0x00, 0x02,
				       0x84, 0x00, 0x04, 0x00, 0x1D, 0x15};
	static const uint8_t sync_read[] = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82,
					    0x84, 0x00, 0x04, 0x00, 0x01, 0x02, 0xCE, 0xFA};
	static const uint8_t ids[2] = {1, 2};
	uint8_t data[8] = {150, 0, 0, 0, 170, 0, 0, 0};
	uint8_t b[BUF];
	int n;

	(void)state;
	assert_packet(b, dxl_build_read(b, sizeof(b), 1, 132, 4), read, sizeof(read));
	assert_packet(b, dxl_build_sync_read(b, sizeof(b), 132, 4, ids, 2, false), sync_read,
		      sizeof(sync_read));
	/* Sync write of Goal Position 116/4: ID 1 = 150, ID 2 = 170. */
	{
		static const uint8_t sync_write[] = {
			0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x11, 0x00, 0x83, 0x74, 0x00, 0x04, 0x00,
			0x01, 0x96, 0x00, 0x00, 0x00, 0x02, 0xAA, 0x00, 0x00, 0x00, 0x82, 0x87};

		n = dxl_build_sync_write(b, sizeof(b), 116, 4, ids, data, 2);
		assert_packet(b, n, sync_write, sizeof(sync_write));
	}
}

static void bulk_packets_are_the_emanual_ones(void **state)
{
	/* Bulk read: ID 1 Present Voltage (144, 2), ID 2 Present Temperature
	 * (146, 1). Bulk write: ID 1 Max Voltage Limit (32, 2) = 160, ID 2
	 * Temperature Limit (31, 1) = 80. */
	static const uint8_t v160[2] = {0xA0, 0x00}, v80[1] = {0x50};
	static const uint8_t bulk_read[] = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x0D, 0x00, 0x92, 0x01,
					    0x90, 0x00, 0x02, 0x00, 0x02, 0x92, 0x00, 0x01, 0x00,
					    0x1A, 0x05};
	static const uint8_t bulk_write[] = {0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x10, 0x00, 0x93,
					     0x01, 0x20, 0x00, 0x02, 0x00, 0xA0, 0x00, 0x02,
					     0x1F, 0x00, 0x01, 0x00, 0x50, 0xB7, 0x68};
	struct dxl_bulk_item rd[2] = {{1, 144, 2, NULL}, {2, 146, 1, NULL}};
	struct dxl_bulk_item wr[2] = {{1, 32, 2, v160}, {2, 31, 1, v80}};
	uint8_t b[BUF];
	int n;

	(void)state;
	n = dxl_build_bulk_read(b, sizeof(b), rd, 2, false);
	assert_packet(b, n, bulk_read, sizeof(bulk_read));
	n = dxl_build_bulk_write(b, sizeof(b), wr, 2);
	assert_packet(b, n, bulk_write, sizeof(bulk_write));
}

/* The e-Manual's status replies to those examples parse with their data. */
static void emanual_status_replies_parse(void **state)
{
	static const uint8_t sync1[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x55, 0x00,
					0xA6, 0x00, 0x00, 0x00, 0x8C, 0xC0};
	static const uint8_t sync2[] = {0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x08, 0x00, 0x55, 0x00,
					0x1F, 0x08, 0x00, 0x00, 0xBA, 0xBE};
	static const uint8_t bulk1[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x06, 0x00, 0x55, 0x00,
					0x77, 0x00, 0xC3, 0x69};
	static const uint8_t bulk2[] = {0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x05, 0x00, 0x55, 0x00,
					0x24, 0x8B, 0xA9};
	struct dxl_parser p;
	struct dxl_frame f;

	(void)state;
	dxl_parser_reset(&p);
	f = parse_one(&p, sync1, sizeof(sync1));
	assert_int_equal(dxl_status_check(&f, 1, 4), 0);
	assert_int_equal(dxl_get_u32(f.params), 166);
	f = parse_one(&p, sync2, sizeof(sync2));
	assert_int_equal(dxl_status_check(&f, 2, 4), 0);
	assert_int_equal(dxl_get_u32(f.params), 2079);
	f = parse_one(&p, bulk1, sizeof(bulk1));
	assert_int_equal(dxl_status_check(&f, 1, 2), 0);
	assert_int_equal(dxl_get_u16(f.params), 119);
	f = parse_one(&p, bulk2, sizeof(bulk2));
	assert_int_equal(dxl_status_check(&f, 2, 1), 0);
	assert_int_equal(f.params[0], 36);
	assert_int_equal(p.counts.crc_errors, 0);
}

static void plain_status_parses(void **state)
{
	static const uint8_t ok[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x04, 0x00, 0x55, 0x00, 0xA1, 0x0C};
	struct dxl_parser p;
	struct dxl_frame f;

	(void)state;
	dxl_parser_reset(&p);
	f = parse_one(&p, ok, sizeof(ok));
	assert_int_equal(f.id, 1);
	assert_int_equal(f.inst, DXL_INST_STATUS);
	assert_int_equal(f.error, 0);
	assert_int_equal(f.nparams, 0);
	assert_int_equal(dxl_status_check(&f, 1, 0), 0);
	assert_int_equal(p.counts.frames, 1);
}

static void write_data_containing_the_header_is_stuffed(void **state)
{
	static const uint8_t data[4] = {0xFF, 0xFF, 0xFD, 0x01};
	uint8_t b[BUF];
	int n = dxl_build_write(b, sizeof(b), 3, 116, data, 4);

	(void)state;
	/* INST 03, addr 74 00, then FF FF FD FD 01: LEN = 1 + 2 + 5 + 2. */
	assert_int_equal(n, 7 + 10);
	assert_int_equal(dxl_get_u16(b + 5), 10);
	assert_int_equal(b[10], 0xFF);
	assert_int_equal(b[11], 0xFF);
	assert_int_equal(b[12], 0xFD);
	assert_int_equal(b[13], 0xFD);
	assert_int_equal(b[14], 0x01);
	assert_int_equal(dxl_get_u16(b + n - 2), dxl_crc16(0, b, (size_t)n - 2));
}

/* The payload the SDK's removeStuffing turns into FF FF FD FF FD 00 00 FB. */
static void status_payload_the_sdk_misdecodes_round_trips(void **state)
{
	static const uint8_t value[8] = {0xFF, 0xFF, 0xFD, 0xFF, 0xFD, 0xFD, 0x00, 0x00};
	static const uint8_t wire[9] = {0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFD, 0xFD, 0x00, 0x00};
	uint8_t params[9], b[BUF];
	struct dxl_parser p;
	struct dxl_frame f;
	int n;

	(void)state;
	params[0] = 0x00; /* error byte */
	memcpy(params + 1, value, 8);
	n = dxl_build(b, sizeof(b), 1, DXL_INST_STATUS, params, 9);
	assert_int_equal(n, 7 + 2 + 9 + 2);
	assert_memory_equal(b + 9, wire, sizeof(wire));
	dxl_parser_reset(&p);
	f = parse_one(&p, b, (size_t)n);
	assert_int_equal(dxl_status_check(&f, 1, 8), 0);
	assert_memory_equal(f.params, value, 8);
}

/* Every short payload made of FF, FD and 00 survives build + parse. */
static void stuffing_round_trips_every_small_payload(void **state)
{
	static const uint8_t alphabet[3] = {0xFF, 0xFD, 0x00};
	uint8_t payload[7], params[8], b[BUF];
	struct dxl_parser p;
	unsigned total = 0;

	(void)state;
	dxl_parser_reset(&p);
	for (int len = 1; len <= 7; len++) {
		int combos = 1;

		for (int i = 0; i < len; i++)
			combos *= 3;
		for (int c = 0; c < combos; c++) {
			struct dxl_frame f;
			int x = c, n;

			for (int i = 0; i < len; i++, x /= 3)
				payload[i] = alphabet[x % 3];
			params[0] = 0x00;
			memcpy(params + 1, payload, (size_t)len);
			n = dxl_build(b, sizeof(b), 7, DXL_INST_STATUS, params, (size_t)len + 1);
			assert_true(n > 0);
			f = parse_one(&p, b, (size_t)n);
			assert_int_equal(f.nparams, len);
			assert_memory_equal(f.params, payload, (size_t)len);
			total++;
		}
	}
	assert_int_equal(total, 3 + 9 + 27 + 81 + 243 + 729 + 2187);
	assert_int_equal(p.counts.crc_errors + p.counts.resyncs, 0);
}

static void garbage_before_and_between_frames_is_skipped(void **state)
{
	uint8_t stream[BUF], b[BUF];
	struct dxl_parser p;
	struct dxl_frame f;
	bool got;
	size_t w = 0, used;
	int n = dxl_build(b, sizeof(b), 5, DXL_INST_STATUS, (const uint8_t[]){0x00, 0x2A}, 2);
	static const uint8_t junk[] = {0x00, 0xFF, 0x13, 0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFF};

	(void)state;
	memcpy(stream + w, junk, sizeof(junk));
	w += sizeof(junk);
	memcpy(stream + w, b, (size_t)n);
	w += (size_t)n;
	memcpy(stream + w, junk, 3);
	w += 3;
	memcpy(stream + w, b, (size_t)n);
	w += (size_t)n;
	dxl_parser_reset(&p);
	used = dxl_parser_feed(&p, stream, w, &f, &got);
	assert_true(got);
	assert_int_equal(f.id, 5);
	assert_int_equal(f.params[0], 0x2A);
	used += dxl_parser_feed(&p, stream + used, w - used, &f, &got);
	assert_true(got);
	assert_int_equal(used, w);
	assert_int_equal(p.counts.frames, 2);
	assert_true(p.counts.resyncs >= sizeof(junk));
	/* Byte by byte gives the same. */
	dxl_parser_reset(&p);
	for (size_t i = 0, frames = 0; i < w; i++) {
		dxl_parser_feed(&p, stream + i, 1, &f, &got);
		frames += got;
		if (i == w - 1)
			assert_int_equal(frames, 2);
	}
}

static void a_bad_crc_drops_the_frame_and_counts_it(void **state)
{
	uint8_t b[BUF];
	struct dxl_parser p;
	struct dxl_frame f;
	bool got;
	int n = dxl_build_ping(b, sizeof(b), 1);

	(void)state;
	b[n - 1] ^= 0x01;
	dxl_parser_reset(&p);
	assert_int_equal(dxl_parser_feed(&p, b, (size_t)n, &f, &got), (size_t)n);
	assert_false(got);
	assert_int_equal(p.counts.crc_errors, 1);
	assert_int_equal(p.counts.frames, 0);
}

/* A header that promised more than came: the real frame behind it is found
 * once the false one fails its CRC. */
static void a_frame_inside_a_truncated_one_is_recovered(void **state)
{
	uint8_t stream[BUF], b[BUF];
	struct dxl_parser p;
	struct dxl_frame f;
	bool got;
	size_t w = 0, used;
	int n = dxl_build(b, sizeof(b), 9, DXL_INST_STATUS, (const uint8_t[]){0x00, 0x11, 0x22}, 3);
	static const uint8_t broken[] = {0xFF, 0xFF, 0xFD, 0x00, 0x02, 0x0C, 0x00, 0x55, 0x00};

	(void)state;
	memcpy(stream, broken, sizeof(broken)); /* says 12 bytes follow LEN */
	w = sizeof(broken);
	memcpy(stream + w, b, (size_t)n);
	w += (size_t)n;
	dxl_parser_reset(&p);
	used = dxl_parser_feed(&p, stream, w, &f, &got);
	if (!got) {
		/* All bytes taken by the false frame: the real one is buffered. */
		assert_int_equal(used, w);
		dxl_parser_feed(&p, NULL, 0, &f, &got);
	}
	assert_true(got);
	assert_int_equal(f.id, 9);
	assert_int_equal(f.nparams, 2);
	assert_int_equal(f.params[1], 0x22);
	assert_int_equal(p.counts.crc_errors, 1);
}

static void impossible_lengths_are_refused(void **state)
{
	static const uint8_t short_len[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x02, 0x00};
	static const uint8_t long_len[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF};
	struct dxl_parser p;
	struct dxl_frame f;
	bool got;

	(void)state;
	dxl_parser_reset(&p);
	dxl_parser_feed(&p, short_len, sizeof(short_len), &f, &got);
	assert_false(got);
	dxl_parser_feed(&p, long_len, sizeof(long_len), &f, &got);
	assert_false(got);
	assert_int_equal(p.counts.bad_length, 2);
}

static void status_checks_name_the_mismatch(void **state)
{
	uint8_t b[BUF];
	struct dxl_parser p;
	struct dxl_frame f;
	int n;

	(void)state;
	dxl_parser_reset(&p);
	n = dxl_build(b, sizeof(b), 2, DXL_INST_STATUS, (const uint8_t[]){0x84, 1, 2, 3, 4}, 5);
	f = parse_one(&p, b, (size_t)n);
	assert_int_equal(dxl_status_check(&f, 2, 4), 0);
	assert_int_equal(dxl_status_check(&f, 3, 4), -ENXIO);
	assert_int_equal(dxl_status_check(&f, 2, 2), -EMSGSIZE);
	assert_true(f.error & DXL_ERR_ALERT);
	assert_int_equal(DXL_ERR_NUMBER(f.error), DXL_ERR_DATA_RANGE);
	/* An echoed instruction (RS-485 adapters echo) is not a status. */
	n = dxl_build_read(b, sizeof(b), 2, 132, 4);
	f = parse_one(&p, b, (size_t)n);
	assert_int_equal(f.inst, DXL_INST_READ);
	assert_int_equal(dxl_status_check(&f, 2, 4), -EPROTO);
}

static void every_error_number_has_a_name(void **state)
{
	(void)state;
	assert_string_equal(dxl_err_name(DXL_ERR_RESULT_FAIL), "Result Fail");
	assert_string_equal(dxl_err_name(DXL_ERR_INSTRUCTION), "Instruction Error");
	assert_string_equal(dxl_err_name(DXL_ERR_CRC), "CRC Error");
	assert_string_equal(dxl_err_name(DXL_ERR_DATA_RANGE), "Data Range Error");
	assert_string_equal(dxl_err_name(DXL_ERR_DATA_LENGTH), "Data Length Error");
	assert_string_equal(dxl_err_name(DXL_ERR_DATA_LIMIT), "Data Limit Error");
	assert_string_equal(dxl_err_name(DXL_ERR_ACCESS), "Access Error");
	assert_string_equal(dxl_err_name(99), "unknown error");
}

static void builders_refuse_bad_arguments(void **state)
{
	static const uint8_t dup[2] = {3, 3}, bad[1] = {0xFD}, one[1] = {1};
	uint8_t b[BUF], small[8];

	(void)state;
	assert_int_equal(dxl_build_ping(b, sizeof(b), 0xFD), -EINVAL);
	assert_int_equal(dxl_build_ping(b, sizeof(b), 0xFF), -EINVAL);
	assert_int_equal(dxl_build_read(b, sizeof(b), 1, 132, 0), -EINVAL);
	assert_int_equal(dxl_build_sync_read(b, sizeof(b), 132, 4, dup, 2, false), -EINVAL);
	assert_int_equal(dxl_build_sync_read(b, sizeof(b), 132, 4, bad, 1, false), -EINVAL);
	assert_int_equal(dxl_build_read(small, sizeof(small), 1, 132, 4), -ENOSPC);
	assert_int_equal(dxl_build_factory_reset(b, sizeof(b), 1, 0xFF, false), -EPERM);
	assert_int_equal(dxl_build_factory_reset(b, sizeof(b), 1, 0x05, true), -EINVAL);
	assert_true(dxl_build_factory_reset(b, sizeof(b), 1, 0x02, true) > 0);
	assert_int_equal(dxl_build_sync_read(b, sizeof(b), 132, 4, one, 1, true), 15);
	assert_int_equal(b[7], DXL_INST_FAST_SYNC_READ);
	{
		static const uint8_t clear[] = {0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x08, 0x00, 0x10,
						0x01, 0x44, 0x58, 0x4C, 0x22, 0xB1, 0xDC};

		assert_packet(b, dxl_build_clear(b, sizeof(b), 1), clear, sizeof(clear));
	}
}

/* Fast Sync Read reply for IDs 1 and 2, 4 bytes each: one frame from 0xFE,
 * blocks err, id, data, crc, the last block's CRC being the frame's. */
static void fast_sync_read_reply_splits_per_servo(void **state)
{
	uint8_t params[1 + 1 + 4 + 2 + 1 + 1 + 4], b[BUF];
	static const uint16_t lens[2] = {4, 4};
	struct dxl_parser p;
	struct dxl_frame f;
	const uint8_t *data;
	uint8_t err, id;
	int n;

	(void)state;
	params[0] = 0x00;                       /* err of ID 1 */
	params[1] = 1;
	dxl_put_u32(params + 2, 2048);
	params[6] = params[7] = 0;              /* its CRC: not checked by readers */
	params[8] = DXL_ERR_ALERT;              /* ID 2 has a latched hardware error */
	params[9] = 2;
	dxl_put_u32(params + 10, 1000);
	n = dxl_build(b, sizeof(b), DXL_BROADCAST_ID, DXL_INST_STATUS, params, sizeof(params));
	dxl_parser_reset(&p);
	f = parse_one(&p, b, (size_t)n);
	assert_int_equal(dxl_fast_block(&f, lens, 2, 0, &err, &id, &data), 0);
	assert_int_equal(id, 1);
	assert_int_equal(err, 0);
	assert_int_equal(dxl_get_u32(data), 2048);
	assert_int_equal(dxl_fast_block(&f, lens, 2, 1, &err, &id, &data), 0);
	assert_int_equal(id, 2);
	assert_int_equal(err, DXL_ERR_ALERT);
	assert_int_equal(dxl_get_u32(data), 1000);
	assert_int_equal(dxl_fast_block(&f, lens, 1, 0, &err, &id, &data), -EMSGSIZE);
	assert_int_equal(dxl_fast_block(&f, lens, 2, 2, &err, &id, &data), -EPROTO);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(crc_matches_the_catalogue_and_the_sdk_table),
		cmocka_unit_test(crc_table_matches_the_polynomial_bit_by_bit),
		cmocka_unit_test(building_and_parsing_never_allocate),
		cmocka_unit_test(ping_packets_are_the_emanual_ones),
		cmocka_unit_test(read_and_sync_packets_are_the_emanual_ones),
		cmocka_unit_test(bulk_packets_are_the_emanual_ones),
		cmocka_unit_test(emanual_status_replies_parse),
		cmocka_unit_test(plain_status_parses),
		cmocka_unit_test(write_data_containing_the_header_is_stuffed),
		cmocka_unit_test(status_payload_the_sdk_misdecodes_round_trips),
		cmocka_unit_test(stuffing_round_trips_every_small_payload),
		cmocka_unit_test(garbage_before_and_between_frames_is_skipped),
		cmocka_unit_test(a_bad_crc_drops_the_frame_and_counts_it),
		cmocka_unit_test(a_frame_inside_a_truncated_one_is_recovered),
		cmocka_unit_test(impossible_lengths_are_refused),
		cmocka_unit_test(status_checks_name_the_mismatch),
		cmocka_unit_test(every_error_number_has_a_name),
		cmocka_unit_test(builders_refuse_bad_arguments),
		cmocka_unit_test(fast_sync_read_reply_splits_per_servo),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/*
 * libFuzzer target: the parser on frames that are valid by construction.
 * Raw bytes rarely get past the CRC (fuzz_dxl_parser), so here the fuzzer's
 * bytes are the contents (ID, instruction, parameters) and dxl_build()
 * stuffs them and fixes the CRC. The property is the round trip: build ->
 * stuff -> parse, in any chunking, gives every frame back, the same and in
 * order, with no CRC error and no byte skipped.
 *
 * Input: a chunking byte, then records [id, inst, n, n parameter bytes].
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "dxl_proto.h"

#define MAX_FRAMES 32

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

struct sent {
	uint8_t id, inst;
	const uint8_t *params;
	size_t n;
};

static void expect_same(const struct sent *s, const struct dxl_frame *f)
{
	if (f->id != s->id || f->inst != s->inst)
		abort();
	if (s->inst == DXL_INST_STATUS) {
		/* the error byte is the first parameter of a status packet */
		if (f->error != s->params[0] || f->nparams != s->n - 1 ||
		    memcmp(f->params, s->params + 1, s->n - 1) != 0)
			abort();
		(void)dxl_status_check(f, s->id, f->nparams);
	} else if (f->nparams != s->n || (s->n && memcmp(f->params, s->params, s->n) != 0)) {
		abort();
	}
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static uint8_t wire[MAX_FRAMES * DXL_MAX_FRAME];
	static struct dxl_parser p;
	struct sent sent[MAX_FRAMES];
	const struct dxl_parser_counts *c = &p.counts;
	size_t nsent = 0, len = 0, off = 1, got_n = 0, chunk;

	if (size < 1)
		return 0;
	chunk = 1 + data[0] % 64;
	while (off + 3 <= size && nsent < MAX_FRAMES) {
		struct sent *s = &sent[nsent];
		size_t n = data[off + 2];
		int w;

		/* IDs a frame can carry: 0 .. 252 and the broadcast */
		s->id = data[off] % 254 == 253 ? DXL_BROADCAST_ID : data[off] % 254;
		s->inst = data[off + 1];
		off += 3;
		if (n > size - off)
			n = size - off;
		s->params = data + off;
		s->n = n;
		off += n;
		/* A status needs its error byte; a status from 0xFE is a fast
		 * reply, which goes unstuffed (dxl_parser) and dxl_build does not
		 * make. */
		if (s->inst == DXL_INST_STATUS && (n == 0 || s->id == DXL_BROADCAST_ID))
			continue;
		w = dxl_build(wire + len, sizeof(wire) - len, s->id, s->inst, s->params, n);
		if (w < 0)
			abort(); /* every such frame fits: n <= 255 */
		len += (size_t)w;
		nsent++;
	}
	dxl_parser_reset(&p);
	for (size_t at = 0; at < len;) {
		struct dxl_frame f;
		bool got;
		size_t k = len - at < chunk ? len - at : chunk;
		size_t used = dxl_parser_feed(&p, wire + at, k, &f, &got);

		at += used;
		if (got) {
			if (got_n >= nsent)
				abort();
			expect_same(&sent[got_n++], &f);
		} else if (used == 0) {
			abort(); /* no progress without a frame */
		}
	}
	if (got_n != nsent || c->frames != nsent || c->crc_errors || c->resyncs || c->bad_length)
		abort();
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * libFuzzer target: the emulator's instruction handling. The input is a
 * series of instructions (ID, instruction, parameter count, parameters)
 * framed with a valid CRC, so the fuzzer reaches the instruction logic,
 * followed by raw bytes. It never crashes, and every reply it sends is a
 * frame with a valid CRC.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "dxl_proto.h"
#include "dxl_emu.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const uint8_t ids[3] = {1, 2, 3};
	struct dxl_emu *e;
	struct dxl_parser p;

	uint8_t frame[DXL_MAX_FRAME];
	size_t off = 0;

	if (dxl_emu_new(&e, ids, 3) != 0)
		abort();
	while (off + 3 <= size && data[off] != 0xFF) {
		size_t n = data[off + 2];
		int len;

		if (off + 3 + n > size)
			break;
		len = dxl_build(frame, sizeof(frame), data[off] % 4 == 3 ? DXL_BROADCAST_ID
								      : data[off] % 4,
				data[off + 1], data + off + 3, n);
		if (len > 0)
			dxl_emu_receive(e, frame, (size_t)len);
		dxl_emu_step(e, 0.001);
		off += 3 + n;
	}
	dxl_emu_receive(e, data + off, size - off);
	dxl_emu_step(e, 0.01);
	dxl_parser_reset(&p);
	for (size_t i = 0; i < dxl_emu_replies(e); i++) {
		const struct dxl_emu_reply *r = dxl_emu_reply(e, i);
		struct dxl_frame f;
		bool got = false;
		size_t used = dxl_parser_feed(&p, r->data, r->len, &f, &got);

		if (!got || used != r->len || f.inst != DXL_INST_STATUS)
			abort();
	}
	if (p.counts.crc_errors)
		abort();
	dxl_emu_free(e);
	return 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * libFuzzer target: the status parser on arbitrary bytes, in arbitrary
 * chunks. Whatever arrives, every frame it delivers is internally
 * consistent and fits its buffers, and nothing reads out of bounds.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "dxl_proto.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct dxl_parser p;
	struct dxl_frame f;
	uint16_t lens[4] = {4, 4, 4, 4};
	size_t off = 0;

	dxl_parser_reset(&p);
	while (off < size) {
		/* The first byte of each step picks the chunk size. */
		size_t chunk = 1 + data[off] % 32;
		bool got;

		if (chunk > size - off)
			chunk = size - off;
		off += dxl_parser_feed(&p, data + off, chunk, &f, &got);
		if (got) {
			uint8_t err, id;
			const uint8_t *d;

			if (f.nparams > DXL_MAX_FRAME)
				abort();
			if (f.nparams)
				(void)(f.params[0] + f.params[f.nparams - 1]);
			(void)dxl_status_check(&f, f.id, f.nparams);
			for (size_t k = 0; k < 4; k++)
				if (dxl_fast_block(&f, lens, 4, k, &err, &id, &d) == 0)
					(void)(d[0] + d[3]);
		}
	}
	return 0;
}

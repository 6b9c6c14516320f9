/* SPDX-License-Identifier: MIT */
/* The reasons' text, built without the printf family (the RT path). */
#include <math.h>
#include <string.h>

#include "ctrl_internal.h"
#include "dxl_proto.h"

void ctrl__fmt_init(struct ctrl__fmt *f, char *buf, size_t len)
{
	f->buf = buf;
	f->len = len;
	f->n = 0;
	if (len)
		buf[0] = '\0';
}

static void put(struct ctrl__fmt *f, char ch)
{
	if (f->n + 1 < f->len) {
		f->buf[f->n++] = ch;
		f->buf[f->n] = '\0';
	}
}

void ctrl__fmt_s(struct ctrl__fmt *f, const char *s)
{
	while (s && *s)
		put(f, *s++);
}

void ctrl__fmt_u(struct ctrl__fmt *f, uint64_t v)
{
	char d[20];
	int n = 0;

	do {
		d[n++] = (char)('0' + v % 10);
		v /= 10;
	} while (v && n < 20);
	while (n)
		put(f, d[--n]);
}

void ctrl__fmt_x2(struct ctrl__fmt *f, uint8_t v)
{
	static const char hex[] = "0123456789abcdef";

	ctrl__fmt_s(f, "0x");
	put(f, hex[v >> 4]);
	put(f, hex[v & 15]);
}

void ctrl__fmt_d1(struct ctrl__fmt *f, double v)
{
	if (isnan(v)) {
		ctrl__fmt_s(f, "nan");
		return;
	}
	if (v < 0) {
		put(f, '-');
		v = -v;
	}
	/* Beyond 1e15 a tenth is below a double's resolution anyway. */
	if (!(v < 1e15)) {
		ctrl__fmt_s(f, isinf(v) ? "inf" : "huge");
		return;
	}
	uint64_t tenths = (uint64_t)(v * 10 + 0.5);

	ctrl__fmt_u(f, tenths / 10);
	put(f, '.');
	put(f, (char)('0' + tenths % 10));
}

void ctrl__fmt_hw_bits(struct ctrl__fmt *f, uint8_t bits)
{
	bool any = false;

	/* The XW540's Hardware Error Status bits (docs/dynamixel.md, item 70). */
	for (unsigned b = 0; b < 8; b++) {
		if ((bits & (1u << b)) && dxl_hw_error_bit_name(b)) {
			ctrl__fmt_s(f, any ? ", " : "");
			ctrl__fmt_s(f, dxl_hw_error_bit_name(b));
			any = true;
		}
	}
	if (bits & (uint8_t)~DXL_HW_ERROR_KNOWN_BITS)
		ctrl__fmt_s(f, any ? ", unknown bits" : "unknown bits");
	else if (!any)
		ctrl__fmt_s(f, "none");
}

void ctrl__copy(char *dst, size_t len, const char *s)
{
	struct ctrl__fmt f;

	ctrl__fmt_init(&f, dst, len);
	ctrl__fmt_s(&f, s);
}

/* SPDX-License-Identifier: MIT */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "png_pixels.h"

static uint32_t be32(const uint8_t *p)
{
	return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static int slurp(const char *path, uint8_t **buf, size_t *len)
{
	FILE *f = fopen(path, "rb");
	long n;

	if (!f)
		return -errno;
	if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
		fclose(f);
		return -EIO;
	}
	*buf = malloc((size_t)n + 1);
	if (!*buf) {
		fclose(f);
		return -ENOMEM;
	}
	*len = fread(*buf, 1, (size_t)n, f);
	fclose(f);
	return *len == (size_t)n ? 0 : -EIO;
}

static int paeth(int a, int b, int c)
{
	int p = a + b - c, pa = abs(p - a), pb = abs(p - b), pc = abs(p - c);

	return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/* Undo the filters of @raw in place (rows of 1 + @stride bytes). */
static int unfilter(uint8_t *raw, uint32_t h, size_t stride, unsigned bpp)
{
	for (uint32_t y = 0; y < h; y++) {
		uint8_t *row = raw + y * (stride + 1), *cur = row + 1;
		const uint8_t *prev = y ? raw + (y - 1) * (stride + 1) + 1 : NULL;

		for (size_t x = 0; x < stride; x++) {
			int a = x >= bpp ? cur[x - bpp] : 0, b = prev ? prev[x] : 0;
			int c = prev && x >= bpp ? prev[x - bpp] : 0;

			switch (row[0]) {
			case 0: break;
			case 1: cur[x] = (uint8_t)(cur[x] + a); break;
			case 2: cur[x] = (uint8_t)(cur[x] + b); break;
			case 3: cur[x] = (uint8_t)(cur[x] + (a + b) / 2); break;
			case 4: cur[x] = (uint8_t)(cur[x] + paeth(a, b, c)); break;
			default: return -EINVAL;
			}
		}
	}
	return 0;
}

int png_read(const char *path, struct png_image *img)
{
	static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
	uint8_t *buf = NULL, *idat = NULL, *raw = NULL, plte[768] = {0};
	size_t len = 0, idat_len = 0, pos = 8, stride;
	unsigned bpp;
	uLongf raw_len;
	int ret;

	memset(img, 0, sizeof(*img));
	ret = slurp(path, &buf, &len);
	if (ret < 0)
		goto out;
	ret = -EINVAL;
	if (len < 33 || memcmp(buf, sig, 8) != 0 || memcmp(buf + 12, "IHDR", 4) != 0)
		goto out;
	img->width = be32(buf + 16);
	img->height = be32(buf + 20);
	img->bit_depth = buf[24];
	img->colour_type = buf[25];
	if (img->bit_depth != 8 || buf[28] != 0 || img->width == 0 || img->height == 0 ||
	    img->width > 16384 || img->height > 16384)
		goto out;
	bpp = img->colour_type == 2 ? 3 : img->colour_type == 6 ? 4 : img->colour_type == 3 ? 1 : 0;
	if (!bpp)
		goto out;
	idat = malloc(len);
	if (!idat) {
		ret = -ENOMEM;
		goto out;
	}
	while (pos + 12 <= len) {
		uint32_t n = be32(buf + pos);
		const uint8_t *type = buf + pos + 4, *data = buf + pos + 8;

		if (n > len - pos - 12)
			goto out;
		if (memcmp(type, "IDAT", 4) == 0) {
			memcpy(idat + idat_len, data, n);
			idat_len += n;
		} else if (memcmp(type, "PLTE", 4) == 0 && n <= sizeof(plte)) {
			memcpy(plte, data, n);
		} else if (memcmp(type, "IEND", 4) == 0) {
			break;
		}
		pos += 12 + n;
	}
	stride = (size_t)img->width * bpp;
	raw_len = (uLongf)((stride + 1) * img->height);
	raw = malloc(raw_len);
	if (!raw) {
		ret = -ENOMEM;
		goto out;
	}
	if (uncompress(raw, &raw_len, idat, (uLong)idat_len) != Z_OK ||
	    raw_len != (stride + 1) * img->height || unfilter(raw, img->height, stride, bpp) < 0)
		goto out;
	img->rgb = malloc((size_t)img->width * img->height * 3);
	if (!img->rgb) {
		ret = -ENOMEM;
		goto out;
	}
	for (uint32_t y = 0; y < img->height; y++)
		for (uint32_t x = 0; x < img->width; x++) {
			const uint8_t *s = raw + y * (stride + 1) + 1 + (size_t)x * bpp;
			uint8_t *d = img->rgb + ((size_t)y * img->width + x) * 3;

			memcpy(d, bpp == 1 ? plte + 3 * s[0] : s, 3);
		}
	ret = 0;
out:
	free(buf);
	free(idat);
	free(raw);
	return ret;
}

void png_free(struct png_image *img)
{
	free(img->rgb);
	img->rgb = NULL;
}

const uint8_t *png_at(const struct png_image *img, uint32_t x, uint32_t y)
{
	return img->rgb + ((size_t)y * img->width + x) * 3;
}

int png_near(const uint8_t *p, const char *hex, int tol)
{
	unsigned r, g, b;

	if (sscanf(hex, "#%2x%2x%2x", &r, &g, &b) != 3)
		return 0;
	return abs(p[0] - (int)r) <= tol && abs(p[1] - (int)g) <= tol && abs(p[2] - (int)b) <= tol;
}

/* SPDX-License-Identifier: MIT */
/*
 * Just enough PNG for tests/hmi/plot: the signature, IHDR, and the pixels
 * of a non-interlaced 8-bit RGB, RGBA or palette image (what gnuplot's png
 * terminal writes), inflated with zlib and unfiltered, as RGB.
 */
#ifndef PNG_PIXELS_H
#define PNG_PIXELS_H

#include <stdint.h>

struct png_image {
	uint32_t width, height;
	uint8_t bit_depth, colour_type;
	uint8_t *rgb;  /* width * height * 3, rows from the top; NULL when only the header was read */
};

/* Read @path: 0; -EINVAL (not a PNG, or one this reader does not decode:
 * then width/height are still set when IHDR was read), -errno of the file,
 * -ENOMEM. Free with png_free(). */
int png_read(const char *path, struct png_image *img);
void png_free(struct png_image *img);

/* The pixel at (@x, @y) from the top left, 3 bytes. */
const uint8_t *png_at(const struct png_image *img, uint32_t x, uint32_t y);

/* "#rrggbb" matches @p within @tol in every channel. */
int png_near(const uint8_t *p, const char *hex, int tol);

#endif

/* SPDX-License-Identifier: MIT */
#include "aalr_err.h"

#include <stdarg.h>
#include <stdio.h>

int aalr_fail(char *err, size_t len, int code, const char *fmt, ...)
{
	va_list ap;

	if (err && len) {
		va_start(ap, fmt);
		vsnprintf(err, len, fmt, ap);
		va_end(ap);
	}
	return code;
}

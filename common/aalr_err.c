/* SPDX-License-Identifier: MIT */
#include "aalr_err.h"

#include <stdarg.h>
#include <stdio.h>

int aalr_vfail(char *err, size_t len, int code, const char *fmt, va_list ap)
{
	if (err && len)
		vsnprintf(err, len, fmt, ap);
	return code;
}

int aalr_fail(char *err, size_t len, int code, const char *fmt, ...)
{
	va_list ap;

	va_start(ap, fmt);
	code = aalr_vfail(err, len, code, fmt, ap);
	va_end(ap);
	return code;
}

/* SPDX-License-Identifier: MIT */
/*
 * The one-line error convention of the [init] paths: a function that can
 * refuse takes (char *err, size_t err_len), writes its reason there and
 * returns a negative errno. aalr_fail() does both in one statement:
 *
 *	return aalr_fail(err, len, -ENOENT, "no chip labelled '%s'", label);
 *
 * Not for the RT path (it formats). Every [init] call that can say why it
 * refused uses this form (shm, dxl, heater, rt/task).
 *
 * The other form, for pure validators that may run in the RT thread
 * ([rt]/[any]: stroke_plan(), swim_init(), the envelope checks): a
 * `const char **why` that receives a static string, so nothing formats or
 * copies on that path.
 */
#ifndef AALR_ERR_H
#define AALR_ERR_H

#include <stdarg.h>
#include <stddef.h>

/* Format into @err (when @err and @len are non-zero) and return @code. */
int aalr_fail(char *err, size_t len, int code, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

/* The same with a va_list, for a module's own wrapper around it. */
int aalr_vfail(char *err, size_t len, int code, const char *fmt, va_list ap)
	__attribute__((format(printf, 4, 0)));

#endif /* AALR_ERR_H */

/* SPDX-License-Identifier: MIT */
/*
 * Strict numbers for command lines: the whole text is the number (no
 * leading blanks, no trailing characters, not empty), and it lies in
 * [lo, hi]; anything else is a usage error whose one-line reason names the
 * flag, in the form the tools print and exit 2 with:
 *
 *	--baud nonsense: want an integer in [9600, 4500000]
 *
 * Integers are decimal, or hexadecimal after 0x (no octal: "010" is ten).
 * Doubles are what strtod reads; NaN and Inf fail the range test (so they
 * are refused unless a bound is infinite). On any error *out is untouched.
 * Codes: 0; -EINVAL (not a number of that kind, a NULL argument, lo > hi);
 * -ERANGE (a number outside [lo, hi], or beyond the type). [init]
 */
#ifndef AALR_CLI_H
#define AALR_CLI_H

#include <stddef.h>
#include <stdint.h>

int aalr_cli_parse_double(const char *flag, const char *text, double lo, double hi,
			  double *out, char *err, size_t errlen);
int aalr_cli_parse_u64(const char *flag, const char *text, uint64_t lo, uint64_t hi,
		       uint64_t *out, char *err, size_t errlen);
int aalr_cli_parse_i64(const char *flag, const char *text, int64_t lo, int64_t hi,
		       int64_t *out, char *err, size_t errlen);

#endif /* AALR_CLI_H */

/* SPDX-License-Identifier: MIT */
#include "aalr_cli.h"

#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdlib.h>

#include "aalr_err.h"

/* strto* skip leading blanks themselves: a blank is refused here instead,
 * so "--hz ' 5'" is not quietly 5. */
static bool starts_clean(const char *text)
{
	return text[0] && !isspace((unsigned char)text[0]);
}

int aalr_cli_parse_double(const char *flag, const char *text, double lo, double hi,
			  double *out, char *err, size_t errlen)
{
	char *end;
	double v;

	if (!flag || !text || !out || !(lo <= hi))
		return aalr_fail(err, errlen, -EINVAL, "%s: bad parser call", flag ? flag : "?");
	errno = 0;
	v = starts_clean(text) ? strtod(text, &end) : 0.0;
	if (!starts_clean(text) || *end || end == text)
		return aalr_fail(err, errlen, -EINVAL, "%s %s: want a number in [%g, %g]", flag,
				 text, lo, hi);
	if (!(v >= lo && v <= hi))
		return aalr_fail(err, errlen, -ERANGE, "%s %s: want a number in [%g, %g]", flag,
				 text, lo, hi);
	*out = v;
	return 0;
}

/* The digits of @text as a magnitude, decimal or 0x hex; -EINVAL or -ERANGE. */
static int magnitude(const char *digits, uint64_t *m)
{
	int base = 10;
	char *end;

	if (digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
		base = 16;
		digits += 2;
	}
	/* strtoull takes a sign or blanks of its own: digits only from here. */
	if (!isxdigit((unsigned char)digits[0]) || (base == 10 && !isdigit((unsigned char)digits[0])))
		return -EINVAL;
	errno = 0;
	*m = strtoull(digits, &end, base);
	if (*end)
		return -EINVAL;
	return errno == ERANGE ? -ERANGE : 0;
}

int aalr_cli_parse_u64(const char *flag, const char *text, uint64_t lo, uint64_t hi,
		       uint64_t *out, char *err, size_t errlen)
{
	uint64_t v = 0;
	int ret;

	if (!flag || !text || !out || !(lo <= hi))
		return aalr_fail(err, errlen, -EINVAL, "%s: bad parser call", flag ? flag : "?");
	ret = magnitude(text[0] == '+' ? text + 1 : text, &v);
	if (ret == 0 && !(v >= lo && v <= hi))
		ret = -ERANGE;
	if (ret < 0)
		return aalr_fail(err, errlen, ret, "%s %s: want an integer in [%" PRIu64 ", %" PRIu64
				 "]", flag, text, lo, hi);
	*out = v;
	return 0;
}

int aalr_cli_parse_i64(const char *flag, const char *text, int64_t lo, int64_t hi,
		       int64_t *out, char *err, size_t errlen)
{
	bool neg = text && text[0] == '-';
	uint64_t m = 0;
	int64_t v = 0;
	int ret;

	if (!flag || !text || !out || !(lo <= hi))
		return aalr_fail(err, errlen, -EINVAL, "%s: bad parser call", flag ? flag : "?");
	ret = magnitude(text[0] == '-' || text[0] == '+' ? text + 1 : text, &m);
	if (ret == 0 && m > (neg ? (uint64_t)INT64_MAX + 1 : (uint64_t)INT64_MAX))
		ret = -ERANGE;
	if (ret == 0) {
		v = neg ? (m == (uint64_t)INT64_MAX + 1 ? INT64_MIN : -(int64_t)m) : (int64_t)m;
		if (!(v >= lo && v <= hi))
			ret = -ERANGE;
	}
	if (ret < 0)
		return aalr_fail(err, errlen, ret, "%s %s: want an integer in [%" PRId64 ", %" PRId64
				 "]", flag, text, lo, hi);
	*out = v;
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* aalr-model's argument parsing, shared by its command files (model_tool.h). */
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>

#include "model_tool.h"

bool model_number(const char *opt, const char *s, double lo, double hi, double *out)
{
	char *end;
	double v;

	errno = 0;
	v = strtod(s, &end);
	if (errno || end == s || *end || !(v >= lo && v <= hi)) {
		fprintf(stderr, "aalr-model: --%s %s: want a number in [%g, %g]\n", opt, s, lo, hi);
		return false;
	}
	*out = v;
	return true;
}

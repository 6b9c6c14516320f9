/* SPDX-License-Identifier: MIT */
/* aalr-model's argument parsing, shared by its command files (model_tool.h),
 * on the project's one strict number parser (common/aalr_cli.h). */
#include <stdbool.h>
#include <stdio.h>

#include "aalr_cli.h"
#include "model_tool.h"

bool model_number(const char *opt, const char *s, double lo, double hi, double *out)
{
	char flag[48], err[160];

	snprintf(flag, sizeof(flag), "--%s", opt);
	if (aalr_cli_parse_double(flag, s, lo, hi, out, err, sizeof(err)) != 0) {
		aalr_cli_usage("%s", err);
		return false;
	}
	return true;
}

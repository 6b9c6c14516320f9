/* SPDX-License-Identifier: MIT */
/* The in-range tests of the API's arguments: the child raises them as Lua
 * errors, the parent applies them again to what arrives on the socket. */
#include "script_internal.h"

#include <errno.h>

#include "stroke.h"

int sup_script__row_check(const struct sup_script_row *r, const char **why)
{
	struct stroke_params p = {
		.amplitude_deg = r->amplitude_deg,
		.freq_hz = r->freq_hz,
		.accel_dps2 = r->accel_dps2,
		.offset_deg = r->offset_deg,
		.centre_deg = 0.0,
	};
	struct stroke_plan plan;

	/* The RT side's own plan is the authority on what a stroke can be. */
	return stroke_plan(&p, &plan, why);
}

int sup_script__wait_check(double s, const char **why)
{
	if (!(s >= 0.0 && s <= SUP_SCRIPT_MAX_WAIT_S)) {
		if (why)
			*why = "seconds must be a number in [0, 86400]";
		return -EINVAL;
	}
	return 0;
}

int sup_script__heat_check(uint32_t zone_mask, double target_c, double max_c, const char **why)
{
	if (!(zone_mask != 0 && zone_mask < (1u << SUP_SCRIPT_MAX_ZONES))) {
		if (why)
			*why = "zone must be \"all\" or a zone number in [1, 4]";
		return -EINVAL;
	}
	if (!(target_c >= 0.0 && target_c <= max_c)) {
		if (why)
			*why = "target_c must be a number in [0, heat_max_c] (0: off)";
		return -EINVAL;
	}
	return 0;
}

/* SPDX-License-Identifier: MIT */
/* The in-range tests of the API's arguments: the child raises them as Lua
 * errors, the parent applies them again to what arrives on the socket. */
#include "script_internal.h"

#include <errno.h>
#include <math.h>

/* The ranges only: the robot's envelope is the host's to check (row
 * returns its refusal at once), and RT's own plan check names a stroke it
 * refuses in its REJECTED event. */
int sup_script__row_check(const struct sup_script_row *r, const char **why)
{
	const char *w = NULL;

	if (!(r->amplitude_deg > 0 && r->amplitude_deg <= SUP_SCRIPT_MAX_AMPLITUDE_DEG))
		w = "amplitude_deg must be in (0, 180]";
	else if (!(r->freq_hz > 0 && r->freq_hz <= SUP_SCRIPT_MAX_FREQ_HZ))
		w = "freq_hz must be in (0, 5]";
	else if (!(r->accel_dps2 >= 0 && r->accel_dps2 < INFINITY))
		w = "accel_dps2 must be in [0, inf) (0: constant speed)";
	else if (!(r->offset_deg > -180 && r->offset_deg < 180))
		w = "offset_deg must be in (-180, 180)";
	if (w && why)
		*why = w;
	return w ? -EINVAL : 0;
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

int sup_script__progress_check(const struct sup_script_progress *p, const char **why)
{
	const char *w = NULL;

	if (!(p->total >= 1 && p->total <= SUP_SCRIPT_MAX_TRIALS))
		w = "progress total must be in [1, 100000]";
	else if (!(p->done <= p->total))
		w = "progress done must be in [0, total]";
	else if (!(p->left_s >= 0.0 && p->left_s < INFINITY))
		w = "progress left_s must be a finite number >= 0";
	if (w && why)
		*why = w;
	return w ? -EINVAL : 0;
}

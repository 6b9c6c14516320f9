/* SPDX-License-Identifier: MIT */
/* The supervisor's configuration, and the script's stroke as the ABI means it. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "aalr_err.h"
#include "sup_app.h"

static void modes_from(struct modes_config *m, const struct aalr_conf_supervisor *s)
{
	*m = (struct modes_config){
		.melt_c = s->melt_c,
		.aquatic_target_c = s->aquatic_target_c,
		.melted_margin_k = s->melted_margin_k,
		.melted_dwell_s = s->melted_dwell_s,
		.to_aquatic_timeout_s = s->to_aquatic_timeout_s,
		.nucleation_c = s->nucleation_c,
		.refreeze_margin_k = s->refreeze_margin_k,
		.recal_undercool_k = s->recal_undercool_k,
		.recal_rise_k = s->recal_rise_k,
		.freeze_drop_k = s->freeze_drop_k,
		.freeze_below_c = s->freeze_below_c,
		.frozen_dwell_s = s->frozen_dwell_s,
		.stop_timeout_s = s->stop_timeout_s,
		.home_timeout_s = s->home_timeout_s,
		.home_centre_deg = s->home_centre_deg,
		.freeze_timeout_s = s->freeze_timeout_s,
		.probe_on = s->probe_on ? 1u : 0u,
		.probe_rigid_nm_rad = s->probe_rigid_nm_rad,
		.probe_timeout_s = s->probe_timeout_s,
		.reset_timeout_s = s->reset_timeout_s,
	};
}

int sup_app_config_from(struct sup_app_config *out, const struct aalr_conf *conf, char *err,
			size_t errlen)
{
	struct sup_app_config c;
	double lease_s = conf->lease.timeout_ms / 1000.0;
	char why[256];

	memset(&c, 0, sizeof(c));
	c.conf = *conf;
	modes_from(&c.modes, &conf->supervisor);
	if (modes_config_check(&c.modes, why, sizeof(why)) != 0)
		return aalr_fail(err, errlen, -EINVAL, "supervisor: %s", why);
	/* The lease is renewed once per tick; RT wants it at least every
	 * timeout / 4 (aalr_abi.h). */
	if (!(4.0 / conf->supervisor.tick_hz <= lease_s))
		return aalr_fail(err, errlen, -EINVAL,
				 "supervisor.tick_hz: %g Hz renews the lease fewer than 4 times in "
				 "lease.timeout_ms %u",
				 conf->supervisor.tick_hz, conf->lease.timeout_ms);
	if (sup_app_probe_config(&c.probe, &conf->supervisor, err, errlen) != 0)
		return -EINVAL;
	if (strchr(conf->supervisor.name, '/'))
		return aalr_fail(err, errlen, -EINVAL, "supervisor.name %s: want a name without '/'",
				 conf->supervisor.name);
	sup_script_config_default(&c.script);
	for (unsigned z = 0; z < AALR_CONF_MAX_ZONES; z++)
		if (conf->zones[z].present && conf->zones[z].target_max_c < c.script.heat_max_c)
			c.script.heat_max_c = conf->zones[z].target_max_c;
	*out = c;
	return 0;
}

static int refuse(const char **why, const char *w)
{
	if (why)
		*why = w;
	return -EINVAL;
}

int sup_app_row_params(const struct sup_script_row *r, const struct aalr_conf_envelope *env,
		       struct modes_row_params *out, const char **why)
{
	double reg;

	if (!(r->amplitude_deg > 0 && r->amplitude_deg <= env->max_amplitude_deg))
		return refuse(why, "amplitude beyond the envelope's max_amplitude_deg");
	if (!(r->freq_hz > 0 && r->freq_hz <= env->max_freq_hz))
		return refuse(why, "freq beyond the envelope's max_freq_hz");
	if (!(fabs(r->offset_deg) <= env->max_offset_deg))
		return refuse(why, "offset beyond the envelope's max_offset_deg");
	if (!(r->accel_dps2 >= 0 && r->accel_dps2 <= env->max_accel_reg * SUP_APP_ACCEL_REG_DPS2))
		return refuse(why, "accel beyond the envelope's max_accel_reg");
	/* The ABI carries the register (RT's accel_dps2 = reg x 21.4577): the
	 * nearest one, but never 0 for an accelerated stroke. */
	reg = round(r->accel_dps2 / SUP_APP_ACCEL_REG_DPS2);
	if (r->accel_dps2 > 0 && reg < 1)
		return refuse(why, "accel below half of one register unit (10.7 deg/s^2): use 0 for "
				   "constant speed");
	*out = (struct modes_row_params){
		.amplitude_deg = r->amplitude_deg,
		.freq_hz = r->freq_hz,
		.offset_deg = r->offset_deg,
		.centre_deg = 0,
		.accel_reg = (uint32_t)reg,
	};
	return 0;
}

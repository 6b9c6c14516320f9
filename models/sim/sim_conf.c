/* SPDX-License-Identifier: MIT */
/* aalr-sim's configuration from the INI file; see sim_conf.h. */
#include <errno.h>
#include <string.h>

#include "aalr_err.h"
#include "sim_conf.h"

static int zone_fill(struct sim_zone_config *z, const struct aalr_conf_zone *cz, unsigned n,
		     const char *file, char *err, size_t errlen)
{
	if (cz->backend != AALR_CONF_HEATER_FILE)
		return aalr_fail(err, errlen, -EINVAL,
				 "%s: zone.%u.backend: gpio: aalr-sim reads value files only "
				 "(backend = file, as config/sim.ini has)", file, n);
	if (cz->sensor != AALR_CONF_SENSOR_DS18B20)
		return aalr_fail(err, errlen, -EINVAL,
				 "%s: zone.%u.sensor: ntc: aalr-sim writes DS18B20 files only", file, n);
	memcpy(z->value_file, cz->value_file, sizeof(z->value_file));
	memcpy(z->sensor_path, cz->sensor_path.path, sizeof(z->sensor_path));
	z->temperature_file = cz->sensor_path.w1_temperature_file;
	return 0;
}

/* [zone.N] as the plant counts its zones: the present ones in order, from
 * 1; 0 for none (the loader has checked that [zone.N] exists). */
static unsigned zone_index(const struct aalr_conf *c, uint32_t n)
{
	unsigned k = 0;

	if (!(n >= 1 && n <= AALR_CONF_MAX_ZONES) || !c->zones[n - 1].present)
		return 0;
	for (unsigned i = 0; i < n; i++)
		k += c->zones[i].present;
	return k;
}

int sim_conf_fill(struct sim_config *out, const struct aalr_conf *c, const char *file, char *err,
		  size_t errlen)
{
	_Static_assert(SIM_PATH_SIZE == AALR_CONF_PATH_SIZE, "paths fit either way");
	_Static_assert((int)SIM_MEDIUM_ROWING == (int)AALR_CONF_MEDIUM_ROWING &&
		       (int)SIM_MEDIUM_WATER == (int)AALR_CONF_MEDIUM_WATER &&
		       (int)SIM_BODY_PLANAR == (int)AALR_CONF_BODY_PLANAR &&
		       (int)SIM_BODY_HELD == (int)AALR_CONF_BODY_HELD, "the same words");
	struct sim_config s;
	int ret;

	sim_config_default(&s);
	s.n_arms = 0;
	for (unsigned i = 0; i < AALR_CONF_MAX_ARMS; i++) {
		const struct aalr_conf_arm *a = &c->arms[i];

		if (!a->present)
			continue;
		s.arm[s.n_arms++] = (struct sim_arm_config){
			.servo_id = (uint8_t)a->servo_id,
			.direction = a->direction,
			.zero_offset_deg = a->zero_offset_deg,
			.zone = zone_index(c, a->zone),
		};
	}
	for (unsigned i = 0; i < AALR_CONF_MAX_ZONES; i++) {
		if (!c->zones[i].present)
			continue;
		ret = zone_fill(&s.zone[s.n_zones], &c->zones[i], i + 1, file, err, errlen);
		if (ret != 0)
			return ret;
		s.n_zones++;
	}
	s.baud = c->bus.baud;
	s.initial_c = c->sim.initial_c;
	s.ambient_c = c->sim.ambient_c;
	s.medium = (enum sim_medium)c->sim.medium;
	s.body = (enum sim_body)c->sim.body;
	s.wire_pacing = c->sim.wire_pacing;
	s.latency_timer_ms = c->sim.latency_timer_ms;
	s.clamp = c->sim.clamp;
	memcpy(s.state_dir, c->sim.state_dir, sizeof(s.state_dir));
	memcpy(s.link, c->sim.link, sizeof(s.link));
	if (c->bus.port[0] && strcmp(c->bus.port, c->sim.link) != 0)
		return aalr_fail(err, errlen, -EINVAL,
				 "%s: bus.port: %s is not sim.link %s: the controller would open a "
				 "line nobody serves", file, c->bus.port, c->sim.link);
	*out = s;
	return 0;
}

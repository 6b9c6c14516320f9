/* SPDX-License-Identifier: MIT */
/*
 * The heating's time left: the joints' thermal model shadowing each zone
 * (see sup_app.h). Pure, no allocation: the status reply computes it on
 * demand from a copy.
 */
#include <math.h>
#include <string.h>

#include "sup_app.h"

/* Longer than this between two readings of a zone and its model starts
 * again (the supervisor was away, or the sensor was). */
#define HEAT_GAP_NS 5000000000LL
/* tmodel_step()'s stable step, and the forecast's. */
#define STEP_MAX_S 0.2
#define FORECAST_STEP_S 0.1

static double h_of(uint32_t medium)
{
	switch (medium) {
	case AALR_MEDIUM_WATER: return TMODEL_H_WATER;
	case AALR_MEDIUM_ROWING: return TMODEL_H_ROWING;
	default: return TMODEL_H_AIR;
	}
}

void sup_app_heat_init(struct sup_app_heat *h)
{
	memset(h, 0, sizeof(*h));
	h->medium = AALR_MEDIUM_AIR;
	h->ambient_c = SUP_APP_HEAT_AMBIENT_C;
}

void sup_app_heat_medium(struct sup_app_heat *h, uint32_t medium, double ambient_c)
{
	if (medium == AALR_MEDIUM_AIR || medium == AALR_MEDIUM_WATER || medium == AALR_MEDIUM_ROWING)
		h->medium = medium;
	if (ambient_c >= -20.0 && ambient_c <= 50.0)
		h->ambient_c = ambient_c;
	for (unsigned z = 0; z < AALR_ABI_MAX_ZONES; z++) {
		h->m[z].cfg.h_w_m2k = h_of(h->medium);
		h->m[z].cfg.ambient_c = h->ambient_c;
	}
}

static void resync(struct sup_app_heat *h, unsigned z, double reading_c, int64_t t_ns)
{
	struct tmodel_config c;

	tmodel_config_default(&c);
	c.ambient_c = h->ambient_c;
	c.h_w_m2k = h_of(h->medium);
	c.start_c = reading_c;
	tmodel_init(&h->m[z], &c);
	h->synced[z] = true;
	h->t_ns[z] = t_ns;
	h->resyncs[z]++;
}

void sup_app_heat_take(struct sup_app_heat *h, const struct aalr_abi_telemetry *t, uint32_t n_zones)
{
	for (unsigned z = 0; z < n_zones && z < AALR_ABI_MAX_ZONES; z++) {
		const struct aalr_abi_zone_sample *s = &t->zones[z];
		double r = s->temp_mc / 1000.0, duty = s->duty_permille / 1000.0;
		int64_t dt_ns = t->t_mono_ns - h->t_ns[z];

		if (s->temp_mc == INT32_MAX)
			continue;
		if (!(duty >= 0.0 && duty <= 1.0))
			duty = duty > 1.0 ? 1.0 : 0.0;
		if (!h->synced[z] || !(dt_ns >= 0 && dt_ns <= HEAT_GAP_NS)) {
			resync(h, z, r, t->t_mono_ns);
			continue;
		}
		for (double left = dt_ns / 1e9; left > 0; left -= STEP_MAX_S)
			tmodel_step(&h->m[z], duty, left < STEP_MAX_S ? left : STEP_MAX_S);
		h->t_ns[z] = t->t_mono_ns;
		if (!(fabs(h->m[z].sensor_c - r) <= SUP_APP_HEAT_RESYNC_K))
			resync(h, z, r, t->t_mono_ns);
	}
}

double sup_app_heat_left_s(const struct sup_app_heat *h, uint32_t z, double target_c)
{
	struct tmodel m;

	if (!(z < AALR_ABI_MAX_ZONES && h->synced[z] && isfinite(target_c)))
		return NAN;
	m = h->m[z];
	if (m.sensor_c >= target_c)
		return 0;
	/* the cover's ceiling at full power, a bound on the sensor's: no
	 * hour-long forecast for a target out of reach */
	if (!(tmodel_steady_cover_c(&m.cfg, 1.0) > target_c))
		return NAN;
	for (double t_s = 0; t_s < SUP_APP_HEAT_MAX_S; t_s += FORECAST_STEP_S) {
		tmodel_step(&m, 1.0, FORECAST_STEP_S);
		if (m.sensor_c >= target_c)
			return t_s + FORECAST_STEP_S;
	}
	return NAN;
}

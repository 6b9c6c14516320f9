/* SPDX-License-Identifier: MIT */
/* The one place a struct aalr_conf becomes every other module's config. */
#include <errno.h>
#include <grp.h>
#include <math.h>
#include <string.h>

#include "aalr_err.h"
#include "rtapp.h"

#define MS 1000000LL

/* A servo angle in Goal Position ticks (4096 a turn), rounded outward
 * (@up: up) so the servo's limit registers never refuse a goal the
 * controller allows (it rounds its own limits inward), and within the
 * register's 0 .. 4095. */
static int32_t deg_to_raw(double servo_deg, bool up)
{
	double t = servo_deg * 4096.0 / 360.0;
	int32_t raw = (int32_t)(up ? ceil(t) : floor(t));

	return raw < 0 ? 0 : raw > 4095 ? 4095 : raw;
}

static void zone_configs(struct rtapp_config *o, uint32_t k, const struct aalr_conf_zone *z)
{
	struct ctrl_zone_config *cz = &o->ctrl.zone[k];
	struct tsafe_config *s = &cz->safe;
	const struct aalr_conf_sensor_path *paths[CTRL_MAX_SENSORS] = {&z->sensor_path,
								       &z->sensor_path2};

	tsafe_config_default(s); /* the thermal model's constants stay tsafe's */
	s->min_c = z->min_c;
	s->max_c = z->max_c;
	s->target_margin_c = z->max_c - z->target_max_c;
	s->reset_hyst_c = z->reset_hyst_c;
	s->stale_ns = z->stale_ms * MS;
	s->fail_margin_c = z->fail_margin_c;
	s->fail_ns = z->fail_ms * MS;
	s->melt_band_c = z->melt_band_c;
	s->runaway_hyst_c = z->runaway_hyst_c;
	s->runaway_ns = z->runaway_ms * MS;
	s->unreachable_ns = z->unreachable_ms * MS;
	s->disagree_c = z->disagree_c;
	s->disagree_ns = z->disagree_ms * MS;
	s->lease_ns = z->lease_ms * MS;
	s->medium_grace_ns = z->medium_grace_ms * MS;
	s->ambient_margin_c = z->ambient_margin_c;
	cz->pid = (struct tpid_config){
		.kp = z->kp, .ki = z->ki, .kd = z->kd, .d_filter_s = z->d_filter_s,
		.out_min = 0, .out_max = z->duty_max, .ramp_c_per_s = z->ramp_c_per_s,
		.window_ns = z->window_ms * MS, .min_on_ns = z->min_on_ms * MS,
		.min_off_ns = z->min_off_ms * MS, .target_min_c = z->min_c,
		.target_max_c = z->target_max_c,
	};
	cz->pid_rate_hz = z->pid_rate_hz;
	cz->target_max_c = z->target_max_c;
	cz->n_sensors = z->sensor_path2.path[0] ? 2 : 1;

	o->heater[k] = (struct heater_config){
		.backend = z->backend == AALR_CONF_HEATER_GPIO ? HEATER_GPIOD : HEATER_FILE,
		.chip = z->chip, .line = z->line, .consumer = "aalr-rt",
		.path = z->value_file,
	};
	o->n_sensors[k] = cz->n_sensors;
	o->sensor_period_ms[k] = z->sensor_period_ms;
	for (uint32_t j = 0; j < cz->n_sensors; j++) {
		const struct aalr_conf_sensor_path *p = paths[j];
		struct tsens_config *t = &o->sensor[k][j];

		memset(t, 0, sizeof(*t));
		t->root = p->root;
		t->min_mC = -55000; /* the DS18B20's range; an NTC reads no wider */
		t->max_mC = 125000;
		if (z->sensor == AALR_CONF_SENSOR_DS18B20) {
			t->kind = TSENS_DS18B20;
			t->w1_id = p->w1_id;
			t->w1_temperature_file = p->w1_temperature_file;
		} else {
			t->kind = TSENS_NTC_IIO;
			t->iio_device = p->iio_device;
			t->iio_channel = p->iio_channel;
			t->ntc = (struct tsens_ntc){.r_fixed_ohm = z->ntc_r_fixed_ohm,
						    .supply_v = z->ntc_supply_v,
						    .r0_ohm = z->ntc_r0_ohm, .t0_c = z->ntc_t0_c,
						    .beta = z->ntc_beta};
		}
	}
}

int rtapp_config_from_conf(struct rtapp_config *o, const struct aalr_conf *c,
			   bool allow_degraded, char *err, size_t errlen)
{
	struct ctrl_config *k = &o->ctrl;
	int zone_index[AALR_CONF_MAX_ZONES];

	memset(o, 0, sizeof(*o));
	ctrl_config_default(k); /* homing and braking accelerations, safe actions */
	k->period_ns = (int64_t)c->rt.period_us * 1000;
	k->servo_timeout_ns = c->bus.servo_timeout_ms * MS;
	k->lease_timeout_ns = c->lease.timeout_ms * MS;
	/* A supervisor started after aalr-rt has this long for its first
	 * renewal (ctrl's default), or the timeout when that is longer. */
	if (k->lease_grace_ns < k->lease_timeout_ns)
		k->lease_grace_ns = k->lease_timeout_ns;
	k->overrun_fault_count = c->rt.overrun_fault_count;
	k->homing_dps = c->envelope.homing_speed_deg_s;
	envelope_default(&k->env);
	k->env.amplitude_max_deg = c->envelope.max_amplitude_deg;
	k->env.freq_max_hz = c->envelope.max_freq_hz;
	k->env.accel_reg_max = c->envelope.max_accel_reg;
	if (k->env.accel_reg_min > k->env.accel_reg_max)
		k->env.accel_reg_min = k->env.accel_reg_max;
	k->env.offset_max_deg = c->envelope.max_offset_deg;

	o->n_zones = 0;
	for (uint32_t z = 0; z < AALR_CONF_MAX_ZONES; z++) {
		zone_index[z] = -1;
		if (!c->zones[z].present)
			continue;
		zone_index[z] = (int)o->n_zones;
		zone_configs(o, o->n_zones++, &c->zones[z]);
	}
	k->n_zones = o->n_zones;

	o->n_arms = 0;
	for (uint32_t i = 0; i < AALR_CONF_MAX_ARMS; i++) {
		const struct aalr_conf_arm *a = &c->arms[i];
		struct ctrl_arm_config *ka = &k->arm[o->n_arms];
		double e1, e2;

		if (!a->present)
			continue;
		e1 = a->zero_offset_deg + a->direction * a->min_deg;
		e2 = a->zero_offset_deg + a->direction * a->max_deg;
		*ka = (struct ctrl_arm_config){
			.servo_id = (uint8_t)a->servo_id, .direction = a->direction,
			.zero_offset_deg = a->zero_offset_deg,
			.min_deg = e1 < e2 ? e1 : e2, .max_deg = e1 < e2 ? e2 : e1,
			.zone = a->zone ? zone_index[a->zone - 1] : -1,
		};
		o->servo_id[o->n_arms] = (uint8_t)a->servo_id;
		o->lo_raw[o->n_arms] = deg_to_raw(ka->min_deg, false);
		o->hi_raw[o->n_arms] = deg_to_raw(ka->max_deg, true);
		o->n_arms++;
	}
	k->n_arms = o->n_arms;
	if (ctrl_config_check(k, err, errlen) != 0)
		return -EINVAL;

	aalr_rt_config_default(&o->rt);
	o->rt.name = "aalr-rt";
	o->rt.period_ns = k->period_ns;
	o->rt.priority = c->rt.priority;
	o->rt.policy = AALR_RT_FIFO;
	o->rt.cpu_mask = c->rt.cpu >= 0 ? 1ull << c->rt.cpu : 0;
	o->rt.dma_latency_hold = c->rt.dma_latency_us == 0;
	o->rt.allow_degraded = allow_degraded || c->rt.allow_degraded;
	o->rt.overrun_fault_limit = c->rt.overrun_fault_count;
	o->cpu = c->rt.cpu;
	aalr_rt_process_config_default(&o->process);
	o->process.allow_degraded = o->rt.allow_degraded;

	o->link = (struct dxl_link_config){
		.path = c->bus.port[0] ? c->bus.port : NULL,
		.vid = c->bus.usb_vid, .pid = c->bus.usb_pid,
		.serial = c->bus.usb_serial[0] ? c->bus.usb_serial : NULL,
		.baud = c->bus.baud,
		.set_latency_timer = c->bus.latency_timer_ms <= 1,
	};
	o->return_delay_us = c->bus.return_delay_us;
	o->latency_timer_ms = c->bus.latency_timer_ms;
	o->margin_us = c->bus.margin_us;
	o->watchdog_units = c->bus.watchdog_ms / DXL_BUS_WATCHDOG_MS_PER_UNIT;
	o->blocking = c->bus.mode == AALR_CONF_BUS_BLOCKING;

	o->where = (struct aalr_client_where){
		.name = c->shm.name,
		.transport = c->shm.transport == AALR_CONF_SHM_SEALED ? AALR_SHM_SEALED
								       : AALR_SHM_POSIX,
		.socket_path = c->shm.socket,
	};
	if (c->shm.group[0]) {
		memcpy(o->group, c->shm.group, sizeof(o->group));
		o->use_group = true;
	}
	return aalr_fail(err, errlen, 0, "%s", "");
}

void rtapp_bus_budget(const struct rtapp_config *cfg, struct rtapp_bus_budget *b)
{
	uint32_t n = cfg->n_arms;

	b->bytes = (14 + 5 * n) + (14 + n) + n * (11 + RTAPP_READ_LEN);
	b->wire_ns = cfg->link.baud ? (int64_t)b->bytes * 10 * 1000000000 / cfg->link.baud : 0;
	b->delay_ns = (int64_t)n * cfg->return_delay_us * 1000;
	b->latency_ns = (int64_t)cfg->latency_timer_ms * 1000000;
	b->total_ns = b->wire_ns + b->delay_ns + b->latency_ns;
}

bool rtapp_bus_budget_warning(const struct rtapp_config *cfg, char *buf, size_t len)
{
	struct rtapp_bus_budget b;

	rtapp_bus_budget(cfg, &b);
	if (len)
		buf[0] = '\0';
	if (b.total_ns <= cfg->rt.period_ns)
		return false;
	snprintf(buf, len,
		 "bus: %u servo(s) need %u bytes a cycle, %lld us at %u bit/s + %lld us return delay "
		 "+ %lld us latency timer = %lld us > rt.period_us %lld: replies will be missed "
		 "(raise bus.baud or rt.period_us)",
		 cfg->n_arms, b.bytes, (long long)(b.wire_ns / 1000), cfg->link.baud,
		 (long long)(b.delay_ns / 1000), (long long)(b.latency_ns / 1000),
		 (long long)(b.total_ns / 1000), (long long)(cfg->rt.period_ns / 1000));
	return true;
}

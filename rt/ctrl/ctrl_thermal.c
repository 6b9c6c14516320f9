/* SPDX-License-Identifier: MIT */
/* The heater zones: PID at its own rate on the latest sample, the line
 * time-proportioned every cycle, tsafe's lease every cycle and its checks
 * every PID period. */
#include <math.h>

#include "ctrl_internal.h"
#include "tsens.h"

uint32_t ctrl__tsafe_code(enum tsafe_fault f)
{
	switch (f) {
	case TSAFE_OK:
		return AALR_FAULT_NONE;
	case TSAFE_MIN_TEMP:
		return AALR_FAULT_MIN_TEMP;
	case TSAFE_MAX_TEMP:
		return AALR_FAULT_MAX_TEMP;
	case TSAFE_STALE:
		return AALR_FAULT_SENSOR_STALE;
	case TSAFE_HEATING_FAILED:
		return AALR_FAULT_HEATING_FAILED;
	case TSAFE_RUNAWAY:
		return AALR_FAULT_RUNAWAY;
	case TSAFE_DISAGREE:
		return AALR_FAULT_DISAGREE;
	case TSAFE_LEASE:
		return AALR_FAULT_HEATER_LEASE;
	case TSAFE_INVALID:
		break;
	}
	return AALR_FAULT_INVALID;
}

void ctrl__tsafe_input(const struct ctrl *c, uint32_t z, struct tsafe_input *in)
{
	const struct ctrl_zone *zn = &c->zone[z];

	*in = (struct tsafe_input){
		.now_ns = c->now_ns,
		.temp_c = zn->s[0].temp_mC / 1000.0,
		.age_ns = zn->s[0].age_ns,
		.redundant = c->cfg.zone[z].n_sensors == 2,
		.temp2_c = zn->s[1].temp_mC / 1000.0,
		.age2_ns = zn->s[1].age_ns,
		.target_c = zn->heating ? zn->target_c : 0,
		.duty = zn->duty,
		.duty_max = c->cfg.zone[z].pid.out_max,
		.medium = c->medium,
		.ambient_c = c->cfg.ambient_c,
		.supply_v = c->supply_v,
	};
}

static void tsafe_reason(const struct ctrl *c, uint32_t z, char *buf, size_t len)
{
	const struct tsafe *s = &c->zone[z].safe;
	struct ctrl__fmt f;

	ctrl__fmt_init(&f, buf, len);
	ctrl__fmt_s(&f, "zone ");
	ctrl__fmt_u(&f, z + 1); /* as the status and the supervisor count them */
	switch (s->fault) {
	case TSAFE_MIN_TEMP:
	case TSAFE_MAX_TEMP:
		ctrl__fmt_s(&f, s->fault == TSAFE_MIN_TEMP ? ": below min_c, " : ": above max_c, ");
		ctrl__fmt_d1(&f, s->value);
		ctrl__fmt_s(&f, " degC against ");
		ctrl__fmt_d1(&f, s->limit);
		ctrl__fmt_s(&f, " degC");
		return;
	case TSAFE_STALE:
		ctrl__fmt_s(&f, ": sensor stale, sample ");
		ctrl__fmt_d1(&f, s->value);
		ctrl__fmt_s(&f, " s old, stale_ns ");
		ctrl__fmt_d1(&f, s->limit);
		ctrl__fmt_s(&f, " s");
		return;
	case TSAFE_HEATING_FAILED:
		ctrl__fmt_s(&f, ": heating failed: ");
		ctrl__fmt_s(&f, s->reason ? s->reason : "below the observer's bound");
		return;
	case TSAFE_RUNAWAY:
		ctrl__fmt_s(&f, ": runaway, fell below the target while not heating hard");
		return;
	case TSAFE_DISAGREE:
		ctrl__fmt_s(&f, ": the two sensors disagree by more than disagree_c");
		return;
	case TSAFE_LEASE:
		ctrl__fmt_s(&f, ": the PID stopped renewing the heater's lease");
		return;
	case TSAFE_INVALID:
		ctrl__fmt_s(&f, ": an input of the heater checks is not a finite, valid value");
		return;
	case TSAFE_OK:
		break;
	}
	ctrl__fmt_s(&f, ": ok");
}

/* A zone shows the first fault it had. */
static void zone_fault(struct ctrl_zone *zn, uint32_t code)
{
	if (zn->fault == AALR_FAULT_NONE)
		zn->fault = code;
}

static void zone_trip(struct ctrl *c, uint32_t z)
{
	char why[AALR_ABI_REASON_LEN];
	uint32_t code = ctrl__tsafe_code(tsafe_fault(&c->zone[z].safe));

	zone_fault(&c->zone[z], code);
	if (ctrl__latched(c, code))
		return;
	tsafe_reason(c, z, why, sizeof(why));
	ctrl__latch(c, code, (int32_t)z, why);
}

static void sensor_faults(struct ctrl *c, uint32_t z)
{
	struct ctrl_zone *zn = &c->zone[z];

	for (uint32_t k = 0; k < c->cfg.zone[z].n_sensors; k++) {
		char why[AALR_ABI_REASON_LEN];
		struct ctrl__fmt f;

		if (!tsens_status_is_fault((enum tsens_status)zn->s[k].status))
			continue;
		zone_fault(zn, AALR_FAULT_SENSOR);
		if (ctrl__latched(c, AALR_FAULT_SENSOR))
			continue;
		ctrl__fmt_init(&f, why, sizeof(why));
		ctrl__fmt_s(&f, "zone ");
		ctrl__fmt_u(&f, z + 1);
		ctrl__fmt_s(&f, ": sensor ");
		ctrl__fmt_u(&f, k + 1);
		ctrl__fmt_s(&f, " latched a fault: ");
		ctrl__fmt_s(&f, tsens_status_name((enum tsens_status)zn->s[k].status));
		ctrl__latch(c, AALR_FAULT_SENSOR, (int32_t)z, why);
	}
	if (zn->io_error) {
		zone_fault(zn, AALR_FAULT_HEATER_IO);
		ctrl__latch(c, AALR_FAULT_HEATER_IO, (int32_t)z, "the heater line could not be written");
	}
}

static void pid_period(struct ctrl *c, uint32_t z)
{
	struct ctrl_zone *zn = &c->zone[z];
	double dt = (double)(c->now_ns - zn->last_pid_ns) * 1e-9, duty = 0;

	zn->last_pid_ns = c->now_ns;
	ctrl__tsafe_input(c, z, &zn->tin);
	if (zn->heating && zn->primed)
		duty = tpid_step(&zn->pid, zn->tin.temp_c, dt);
	tsafe_renew(&zn->safe, c->now_ns);
	/* Checked with the duty applied since the last check, before the new one. */
	if (zn->primed && !tsafe_check(&zn->safe, &zn->tin))
		zone_trip(c, z);
	zn->duty = duty;
	if (tsafe_unreachable(&zn->safe) && !zn->unreachable_told) {
		char why[AALR_ABI_REASON_LEN];
		struct ctrl__fmt f;

		ctrl__fmt_init(&f, why, sizeof(why));
		ctrl__fmt_s(&f, "zone ");
		ctrl__fmt_u(&f, z + 1);
		ctrl__fmt_s(&f, ": at full power below the target, no longer rising");
		ctrl__event(c, AALR_EV_UNREACHABLE, 0, 0, (int32_t)z, 0, "", why);
	}
	zn->unreachable_told = tsafe_unreachable(&zn->safe);
}

void ctrl__thermal_step(struct ctrl *c, struct ctrl_outputs *out)
{
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		struct ctrl_zone *zn = &c->zone[z];
		bool on = false;

		sensor_faults(c, z);
		/* The PID first when it is due: the lease guards a PID that stops
		 * while the loop runs, and judged before its turn it charged a
		 * stall of the loop itself (a cycle 1.5 s late) to the PID. */
		if (!(c->now_ns - zn->last_pid_ns < zn->pid_period_ns))
			pid_period(c, z);
		if (!tsafe_check_cycle(&zn->safe, c->now_ns))
			zone_trip(c, z);
		if (zn->heating && zn->fault == AALR_FAULT_NONE && c->fault == AALR_FAULT_NONE)
			on = tpid_output(&zn->pid, c->now_ns);
		zn->heater_on = on;
		out->heater_on[z] = on;
	}
}

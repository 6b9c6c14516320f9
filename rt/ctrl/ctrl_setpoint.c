/* SPDX-License-Identifier: MIT */
/* Setpoints: every field checked before anything changes; each one
 * answered on the event output. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "ctrl_internal.h"
#include "tsens.h"

static int reject(struct ctrl *c, const struct aalr_abi_setpoint *sp, int rc, const char *field,
		  const char *why)
{
	c->sp_rejected++;
	ctrl__event(c, AALR_EV_REJECTED, 0, sp->seq, -1, sp->kind, field, why);
	return rc;
}

static int accept(struct ctrl *c, const struct aalr_abi_setpoint *sp, const char *what)
{
	c->sp_applied++;
	ctrl__event(c, AALR_EV_ACCEPTED, 0, sp->seq, -1, sp->kind, "", what);
	return 0;
}

/* The envelope's reasons start with the parameter they refuse. */
static const char *field_of(const char *why)
{
	static const struct {
		const char *prefix, *field;
	} map[] = {
		{"amplitude", "amplitude_deg"}, {"freq", "freq_hz"},     {"accel", "accel_reg"},
		{"offset", "offset_deg"},       {"centre", "centre_deg"}, {"the stroke's", "amplitude_deg"},
		{"the faster", "freq_hz"},
	};

	for (size_t i = 0; why && i < sizeof(map) / sizeof(map[0]); i++)
		if (strncmp(why, map[i].prefix, strlen(map[i].prefix)) == 0)
			return map[i].field;
	return "stroke";
}

static bool mask_ok(uint32_t mask, uint32_t n)
{
	return mask != 0 && (mask >> n) == 0;
}

/* Whether every arm's servo angle for stroke angle @rel is within its goal range. */
static bool arms_reach(const struct ctrl *c, double rel)
{
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		const struct ctrl_arm_config *a = &c->cfg.arm[i];
		double deg = a->zero_offset_deg + a->direction * rel;

		if (!(deg * 4096.0 / 360.0 >= c->arm[i].lo_raw && deg * 4096.0 / 360.0 <= c->arm[i].hi_raw))
			return false;
	}
	return true;
}

static bool all_torque_on(const struct ctrl *c)
{
	for (uint32_t i = 0; i < c->cfg.n_arms; i++)
		if (!c->arm[i].torque_on || c->arm[i].torque_pending)
			return false;
	return true;
}

static bool moving(const struct ctrl *c)
{
	return c->motion == CTRL_MOTION_GEN || c->motion == CTRL_MOTION_HOMING ||
	       c->motion == CTRL_MOTION_BRAKE;
}

static int sp_row(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	const char *why = NULL;
	struct stroke_params p;
	int rc;

	if (!isfinite(sp->amplitude_deg))
		return reject(c, sp, -EINVAL, "amplitude_deg", "not a finite number");
	if (!isfinite(sp->freq_hz))
		return reject(c, sp, -EINVAL, "freq_hz", "not a finite number");
	if (!isfinite(sp->offset_deg))
		return reject(c, sp, -EINVAL, "offset_deg", "not a finite number");
	if (!isfinite(sp->centre_deg))
		return reject(c, sp, -EINVAL, "centre_deg", "not a finite number");
	if (!(sp->accel_reg <= ENVELOPE_ACCEL_REG_LIMIT))
		return reject(c, sp, -EINVAL, "accel_reg", "above the register's 32767");
	p = (struct stroke_params){
		.amplitude_deg = sp->amplitude_deg, .freq_hz = sp->freq_hz,
		.accel_dps2 = sp->accel_reg ? stroke_accel_from_reg(sp->accel_reg) : 0,
		.offset_deg = sp->offset_deg, .centre_deg = sp->centre_deg,
	};
	rc = envelope_check_stroke(&c->cfg.env, &p, &why);
	if (rc)
		return reject(c, sp, rc, field_of(why), why);
	if (!arms_reach(c, p.centre_deg + p.amplitude_deg / 2) ||
	    !arms_reach(c, p.centre_deg - p.amplitude_deg / 2))
		return reject(c, sp, -ERANGE, "amplitude_deg",
			      "the stroke's extremes are beyond an arm's min_deg/max_deg");
	if (c->fault != AALR_FAULT_NONE)
		return reject(c, sp, -EBUSY, "kind", "a fault is latched: reset it first");
	if (!all_torque_on(c))
		return reject(c, sp, -EBUSY, "kind", "an arm's torque is off: switch it on first");
	if (c->motion == CTRL_MOTION_GEN) {
		c->stop_at_end = false;
		rc = stroke_gen_set(&c->gen, &p, &why);
		if (rc)
			return reject(c, sp, rc, field_of(why), why);
		c->pending_accel_reg = sp->accel_reg;
		return accept(c, sp, "taken at the next stroke boundary");
	}
	if (c->motion != CTRL_MOTION_HOLD)
		return reject(c, sp, -EBUSY, "kind", "homing or braking: wait for the hold");
	for (uint32_t i = 1; i < c->cfg.n_arms; i++)
		if (!(fabs(c->arm[i].hold_rel_deg - c->arm[0].hold_rel_deg) <= CTRL_TOGETHER_DEG))
			return reject(c, sp, -EBUSY, "kind", "the arms hold apart: home them first");
	rc = ctrl__row_start(c, &p, &why);
	if (rc)
		return reject(c, sp, rc, field_of(why), why);
	c->row = p;
	c->row_accel_reg = c->pending_accel_reg = sp->accel_reg;
	return accept(c, sp, "rowing: an approach to the stroke's start, then the strokes");
}

static int sp_home(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	double centre = sp->centre_deg;

	if (!isfinite(centre))
		return reject(c, sp, -EINVAL, "centre_deg", "not a finite number");
	if (!(fabs(centre) <= c->cfg.env.centre_max_abs_deg) || !envelope_goal_ok(&c->cfg.env, centre))
		return reject(c, sp, -ERANGE, "centre_deg",
			      "outside the envelope's [-centre_max_abs_deg, centre_max_abs_deg]");
	if (!arms_reach(c, centre))
		return reject(c, sp, -ERANGE, "centre_deg", "beyond an arm's min_deg/max_deg");
	if (c->fault != AALR_FAULT_NONE)
		return reject(c, sp, -EBUSY, "kind", "a fault is latched: reset it first");
	if (!all_torque_on(c))
		return reject(c, sp, -EBUSY, "kind", "an arm's torque is off: switch it on first");
	if (c->motion != CTRL_MOTION_HOLD)
		return reject(c, sp, -EBUSY, "kind", "not holding: stop first");
	ctrl__home_start(c, centre);
	return accept(c, sp, "homing at the homing speed");
}

static int sp_torque(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	if (!mask_ok(sp->arm_mask, c->cfg.n_arms))
		return reject(c, sp, -EINVAL, "arm_mask", "empty, or names an arm beyond n_arms");
	if (!(sp->on == 0 || sp->on == 1))
		return reject(c, sp, -EINVAL, "on", "want 0 or 1");
	if (sp->on) {
		if (c->fault != AALR_FAULT_NONE)
			return reject(c, sp, -EBUSY, "kind", "a fault is latched: reset it first");
		if (moving(c))
			return reject(c, sp, -EBUSY, "kind", "moving: hold first");
	}
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		struct ctrl_arm *a = &c->arm[i];

		if (!(sp->arm_mask & (1u << i)))
			continue;
		if (!sp->on) {
			a->req = CTRL_TORQUE_OFF;
			a->torque_on = a->torque_pending = false;
			a->hold_rel_deg = a->goal_rel_deg;
		} else if (!a->torque_on && !a->torque_pending) {
			a->req = CTRL_TORQUE_ON;
			a->torque_pending = true;
			a->torque_waited = 0;
		}
	}
	return accept(c, sp, sp->on ? "torque on requested (no jump)" : "torque off");
}

static int sp_heat(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	if (!mask_ok(sp->zone_mask, c->cfg.n_zones))
		return reject(c, sp, -EINVAL, "zone_mask", "empty, or names a zone beyond n_zones");
	if (!(sp->on == 0 || sp->on == 1))
		return reject(c, sp, -EINVAL, "on", "want 0 or 1");
	if (sp->on) {
		for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
			const struct ctrl_zone_config *zc = &c->cfg.zone[z];
			static const char *const fields[CTRL_MAX_ZONES] = {"target_c[0]", "target_c[1]",
									  "target_c[2]", "target_c[3]"};
			double t = sp->target_c[z];
			const char *why = NULL;

			if (!(sp->zone_mask & (1u << z)))
				continue;
			if (!isfinite(t))
				return reject(c, sp, -EINVAL, fields[z], "not a finite number");
			if (tsafe_target_check(&zc->safe, t, &why))
				return reject(c, sp, -ERANGE, fields[z], why);
			if (!(t <= zc->target_max_c && t >= zc->pid.target_min_c && t <= zc->pid.target_max_c))
				return reject(c, sp, -ERANGE, fields[z], "above the zone's target_max_c");
			if (!c->zone[z].primed)
				return reject(c, sp, -EBUSY, fields[z], "no sensor sample yet");
		}
		if (c->fault != AALR_FAULT_NONE)
			return reject(c, sp, -EBUSY, "kind", "a fault is latched: reset it first");
	}
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		struct ctrl_zone *zn = &c->zone[z];

		if (!(sp->zone_mask & (1u << z)))
			continue;
		if (!sp->on) {
			zn->heating = false;
			zn->duty = 0;
			continue;
		}
		if (!zn->heating)
			tpid_reset(&zn->pid, zn->s[0].temp_mC / 1000.0, 0);
		tpid_set_target(&zn->pid, sp->target_c[z], NULL);
		zn->target_c = sp->target_c[z];
		zn->heating = true;
	}
	return accept(c, sp, sp->on ? "heating to the targets" : "heating off");
}

static int refuse_reset(struct ctrl *c, const struct aalr_abi_setpoint *sp, uint32_t code,
			int32_t index, const char *why)
{
	c->sp_rejected++;
	ctrl__event(c, AALR_EV_RESET_REFUSED, code, sp->seq, index, 0, "", why);
	return -EBUSY;
}

static bool latched(const struct ctrl *c, uint32_t code)
{
	return (c->latched_mask & (1u << code)) != 0;
}

static int sp_reset(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	struct tsafe safe[CTRL_MAX_ZONES];
	uint32_t was = c->fault;

	if (c->fault == AALR_FAULT_NONE)
		return accept(c, sp, "no fault latched");
	for (uint32_t i = 0; i < c->cfg.n_arms; i++) {
		const struct ctrl_arm *a = &c->arm[i];

		if (latched(c, AALR_FAULT_SERVO_COMM) &&
		    (a->last_result != 0 || !(a->silent_ns <= c->cfg.servo_timeout_ns)))
			return refuse_reset(c, sp, AALR_FAULT_SERVO_COMM, (int32_t)i,
					    "a servo still does not answer");
		if (a->hw_error != 0 || a->alert)
			return refuse_reset(c, sp, AALR_FAULT_SERVO_HW_ERROR, (int32_t)i,
					    "a servo still reports a hardware error (reboot it)");
	}
	if (c->port_lost)
		return refuse_reset(c, sp, AALR_FAULT_PORT_LOST, -1, "the serial port is still lost");
	if (c->lease_expired)
		return refuse_reset(c, sp, AALR_FAULT_LEASE, -1, "the supervisor's lease is still expired");
	if (c->overrun_run > 0 && latched(c, AALR_FAULT_OVERRUN))
		return refuse_reset(c, sp, AALR_FAULT_OVERRUN, -1, "the loop still overruns");
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		const struct ctrl_zone *zn = &c->zone[z];
		struct tsafe_input in;

		for (uint32_t k = 0; k < c->cfg.zone[z].n_sensors; k++)
			if (tsens_status_is_fault((enum tsens_status)zn->s[k].status))
				return refuse_reset(c, sp, AALR_FAULT_SENSOR, (int32_t)z,
						    "a sensor still reports a fault");
		if (zn->io_error)
			return refuse_reset(c, sp, AALR_FAULT_HEATER_IO, (int32_t)z,
					    "the heater line still cannot be written");
		/* On a copy: a refusal must leave every zone as it was. */
		safe[z] = zn->safe;
		if (tsafe_fault(&safe[z]) == TSAFE_OK)
			continue;
		ctrl__tsafe_input(c, z, &in);
		in.target_c = 0;
		in.duty = 0;
		if (tsafe_reset(&safe[z], &in))
			return refuse_reset(c, sp, ctrl__tsafe_code(tsafe_fault(&safe[z])), (int32_t)z,
					    "the heater check's cause persists");
	}
	for (uint32_t z = 0; z < c->cfg.n_zones; z++) {
		c->zone[z].safe = safe[z];
		c->zone[z].fault = AALR_FAULT_NONE;
	}
	/* A tripped watchdog is a cause only the host removes: re-arming it is
	 * part of the reset, and its read-back judges again. */
	if (latched(c, AALR_FAULT_SERVO_COMM))
		c->rearm_wanted = true;
	c->fault = AALR_FAULT_NONE;
	c->fault_reason[0] = '\0';
	c->latched_mask = 0;
	ctrl__event(c, AALR_EV_FAULT_CLEARED, was, sp->seq, -1, 0, "", "reset: no cause persists");
	return accept(c, sp, "faults cleared; torque and heating stay off until asked");
}

int ctrl_setpoint(struct ctrl *c, const struct aalr_abi_setpoint *sp)
{
	if (!c || !sp)
		return -EINVAL;
	c->sp_last_seq = sp->seq;
	switch (sp->kind) {
	case AALR_SP_ROW:
		return sp_row(c, sp);
	case AALR_SP_STOP:
		if (c->motion == CTRL_MOTION_GEN) {
			c->stop_at_end = true;
			return accept(c, sp, "stopping at the next stroke end");
		}
		return accept(c, sp, "not rowing: nothing to stop");
	case AALR_SP_HOLD:
		ctrl__brake(c);
		return accept(c, sp, "braking to a hold");
	case AALR_SP_HOME:
		return sp_home(c, sp);
	case AALR_SP_TORQUE:
		return sp_torque(c, sp);
	case AALR_SP_HEAT:
		return sp_heat(c, sp);
	case AALR_SP_MEDIUM:
		if (!(sp->medium <= AALR_MEDIUM_ROWING))
			return reject(c, sp, -EINVAL, "medium", "want 0 air, 1 water, 2 rowing");
		c->medium = (enum tobserve_medium)sp->medium;
		return accept(c, sp, "medium set");
	case AALR_SP_FAULT_RESET:
		return sp_reset(c, sp);
	default:
		return reject(c, sp, -EINVAL, "kind", "not a setpoint kind");
	}
}

int ctrl_torque_done(struct ctrl *c, uint32_t arm, int result, int32_t present_raw)
{
	struct ctrl_arm *a;

	if (!c || arm >= c->cfg.n_arms)
		return -EINVAL;
	a = &c->arm[arm];
	if (!a->torque_pending)
		return -ENOENT;
	a->torque_pending = false;
	if (result != 0) {
		ctrl__event(c, AALR_EV_INFO, 0, 0, (int32_t)arm, 0, "",
			    "torque on failed: it stays off (see the arm's hw_error)");
		a->hw_read_wanted = true;
		/* A lost answer may hide a servo that took it. */
		a->req = CTRL_TORQUE_OFF;
		return 0;
	}
	if (!(present_raw >= a->lo_raw && present_raw <= a->hi_raw)) {
		/* Holding it there would clamp the first goal: a jump to the limit. */
		a->req = CTRL_TORQUE_OFF;
		ctrl__event(c, AALR_EV_INFO, 0, 0, (int32_t)arm, 0, "",
			    "the servo is outside min_deg/max_deg: torque off again (move it by hand)");
		return 0;
	}
	a->torque_on = true;
	a->hold_rel_deg = a->goal_rel_deg = ctrl__rel_from_raw(&c->cfg.arm[arm], present_raw);
	a->vel_dps = 0;
	a->position_raw = present_raw;
	return 0;
}

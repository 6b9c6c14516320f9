/* SPDX-License-Identifier: MIT */
/*
 * The emulated servo's motion. In the position modes (3, 4, 5) the shaft is
 * models/xw540's XW540 dynamics: the servo's own profile toward Goal
 * Position (velocity-based: Profile Velocity/Acceleration, capped by the
 * Velocity Limit; time-based, Drive Mode bit 2: the move and ramp times),
 * the P-gain duty, the supply-scaled torque-speed line, the mode 5 current
 * limit from Goal Current, the load torque set by dxl_emu_set_load(), and
 * overload (duty saturated > 2 s: Hardware Error 0x20, torque off). The
 * inertia is models/xw540's default, rotor plus one VSPM arm in water. In
 * velocity mode (1) the output follows Goal Velocity within Profile
 * Acceleration, kinematically. Present Current is the motor's torque over
 * k_t (signed), Present Temperature a first-order heating from it.
 */
#include <math.h>
#include <stdlib.h>

#include "dxl_emu_servo.h"

/* Raw units: 0.229 rpm = 0.229 / 60 * 4096 pulses/s;
 * 214.577 rev/min^2 = 214.577 / 3600 * 4096 pulses/s^2. */
#define VEL_UNIT (0.229 / 60.0 * 4096.0)
#define ACC_UNIT (214.577 / 3600.0 * 4096.0)
#define PULSE_PER_DEG (4096.0 / 360.0)
#define CURRENT_LSB_A 0.00269
#define VOLT_LSB 0.1
/* Temperature: first order toward ambient + K * I^2 (an assumption, not a
 * datasheet figure: about +19 degC at 2.5 A, time constant 2 minutes). */
#define AMBIENT_C 30.0
#define HEAT_C_PER_A2 3.0
#define TEMP_TAU_S 120.0

static bool position_mode(const struct emu_servo *s)
{
	uint8_t mode = s->mem[DXL_ADDR_OPERATING_MODE];

	return mode == 3 || mode == 4 || mode == 5;
}

void dxl_emu__motion_reset(struct emu_servo *s)
{
	struct xw540_params p;
	double volts = dxl_emu__get(s, DXL_ADDR_PRESENT_INPUT_VOLTAGE) * VOLT_LSB;

	if (s->temp_c == 0)
		s->temp_c = AMBIENT_C;
	xw540_params_default(&p);
	if (volts >= 6 && volts <= 16.8)
		p.supply_v = volts;
	p.p_gain = dxl_emu__get(s, DXL_ADDR_POSITION_P_GAIN);
	xw540_init(&s->dyn, &p, dxl_emu__get(s, DXL_ADDR_PRESENT_POSITION) / PULSE_PER_DEG);
}

/* Registers -> the dynamics: mode, gain, current limit, profile, torque;
 * the goal when @goal (a Goal Position write) or when torque comes on. */
void dxl_emu__motion_apply(struct emu_servo *s, bool goal)
{
	struct xw540 *d = &s->dyn;
	uint32_t pv = (uint32_t)dxl_emu__get(s, DXL_ADDR_PROFILE_VELOCITY);
	uint32_t pa = (uint32_t)dxl_emu__get(s, DXL_ADDR_PROFILE_ACCELERATION);
	uint32_t vlim = (uint32_t)dxl_emu__get(s, DXL_ADDR_VELOCITY_LIMIT);

	d->mode = s->mem[DXL_ADDR_OPERATING_MODE] == 5 ? XW540_MODE_CURRENT_POSITION
						       : XW540_MODE_POSITION;
	d->goal_current_a = abs((int16_t)dxl_emu__get(s, DXL_ADDR_GOAL_CURRENT)) * CURRENT_LSB_A;
	d->p.p_gain = dxl_emu__get(s, DXL_ADDR_POSITION_P_GAIN);
	d->time_based = (s->mem[DXL_ADDR_DRIVE_MODE] & 0x04) != 0;
	if (!d->time_based && vlim > 0 && (pv == 0 || pv > vlim))
		pv = vlim; /* Velocity Limit caps Profile Velocity */
	d->pv = pv;
	d->pa = pa;
	bool on = s->mem[DXL_ADDR_TORQUE_ENABLE] && position_mode(s);

	if (on != d->torque_on) {
		d->hw_error = 0; /* the emulator keeps Hardware Error Status itself */
		xw540_torque(d, on);
		goal = on;
	}
	if (on && goal)
		xw540_set_goal(d, (int32_t)dxl_emu__get(s, DXL_ADDR_GOAL_POSITION) / PULSE_PER_DEG);
}

static bool profiling(const struct emu_servo *s)
{
	return s->dyn.torque_on && (fabs(s->dyn.prof_deg - s->dyn.goal_deg) > 1e-9 || s->dyn.prof_dps != 0);
}

static void velocity_step(struct emu_servo *s, double dt)
{
	double goal = dxl_emu__get(s, DXL_ADDR_GOAL_VELOCITY) * VEL_UNIT / PULSE_PER_DEG;
	double a = dxl_emu__get(s, DXL_ADDR_PROFILE_ACCELERATION) * ACC_UNIT / PULSE_PER_DEG;
	double dv = goal - s->dyn.vel_dps;

	if (a > 0 && fabs(dv) > a * dt)
		dv = dv > 0 ? a * dt : -a * dt;
	s->dyn.vel_dps += dv;
	s->dyn.pos_deg += s->dyn.vel_dps * dt;
	s->dyn.torque_nm = 0;
}

/* Heat from the current; over the Temperature Limit, the Overheating
 * error (0x04), and torque off when Shutdown has that bit. */
static void heat(struct emu_servo *s, double dt, int32_t cur_raw)
{
	double amps = cur_raw * CURRENT_LSB_A;
	double target = AMBIENT_C + HEAT_C_PER_A2 * amps * amps;

	s->temp_c += (target - s->temp_c) * (dt / TEMP_TAU_S);
	s->mem[DXL_ADDR_PRESENT_TEMPERATURE] = (uint8_t)lround(s->temp_c);
	if (s->temp_c > s->mem[DXL_ADDR_TEMPERATURE_LIMIT]) {
		s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] |= 0x04;
		if (s->mem[DXL_ADDR_SHUTDOWN] & 0x04)
			s->mem[DXL_ADDR_TORQUE_ENABLE] = 0;
	}
}

static void publish(struct emu_servo *s, double dt)
{
	double pos_pulse = s->dyn.pos_deg * PULSE_PER_DEG;
	int32_t vel = (int32_t)lround(s->dyn.vel_dps * PULSE_PER_DEG / VEL_UNIT);
	double amps = s->dyn.torque_nm != 0 ? copysign(s->dyn.current_a, s->dyn.torque_nm) : 0;
	int32_t cur = (int32_t)lround(amps / CURRENT_LSB_A);
	int32_t lim = dxl_emu__get(s, DXL_ADDR_CURRENT_LIMIT);
	int32_t threshold = dxl_emu__get(s, DXL_ADDR_MOVING_THRESHOLD);
	bool prof = profiling(s);
	bool moving = prof || abs(vel) > threshold;
	bool in_position =
		fabs(dxl_emu__get(s, DXL_ADDR_GOAL_POSITION) - pos_pulse) <= threshold + 1;

	if (!s->mem[DXL_ADDR_TORQUE_ENABLE])
		cur = 0;
	cur = cur > lim ? lim : cur < -lim ? -lim : cur;
	dxl_emu__set(s, DXL_ADDR_PRESENT_POSITION, (int32_t)lround(pos_pulse));
	dxl_emu__set(s, DXL_ADDR_PRESENT_VELOCITY, vel);
	dxl_emu__set(s, DXL_ADDR_PRESENT_CURRENT, cur);
	dxl_emu__set(s, DXL_ADDR_POSITION_TRAJECTORY,
		     (int32_t)lround(s->dyn.prof_deg * PULSE_PER_DEG));
	dxl_emu__set(s, DXL_ADDR_VELOCITY_TRAJECTORY,
		     (int32_t)lround(s->dyn.prof_dps * PULSE_PER_DEG / VEL_UNIT));
	dxl_emu__set(s, DXL_ADDR_PRESENT_PWM, (int32_t)lround(s->dyn.duty * 885));
	dxl_emu__set(s, DXL_ADDR_MOVING, moving);
	/* Moving Status: 0x01 in position, 0x02 profile under way. */
	dxl_emu__set(s, DXL_ADDR_MOVING_STATUS, (prof ? 0x02 : 0) | (in_position ? 0x01 : 0));
	dxl_emu__set(s, DXL_ADDR_REALTIME_TICK, (int32_t)fmod(s->tick_ms, 32768.0));
	heat(s, dt, cur);
}

void dxl_emu__motion_step(struct emu_servo *s, double dt_s)
{
	s->tick_ms += dt_s * 1000.0;
	if (dt_s > 0) {
		if (s->mem[DXL_ADDR_TORQUE_ENABLE] && s->mem[DXL_ADDR_OPERATING_MODE] == 1) {
			velocity_step(s, dt_s);
		} else {
			/* position modes, or torque off: the shaft under its load */
			xw540_step(&s->dyn, s->load_nm, dt_s);
			if (s->dyn.hw_error & XW540_HW_OVERLOAD) {
				s->mem[DXL_ADDR_HARDWARE_ERROR_STATUS] |= XW540_HW_OVERLOAD;
				/* the dynamics turned torque off themselves */
				s->mem[DXL_ADDR_TORQUE_ENABLE] = 0;
				s->dyn.hw_error = 0;
			}
		}
	}
	publish(s, dt_s);
}

void dxl_emu__motion_stop(struct emu_servo *s)
{
	/* Hold here: the profile ends at the present position (the position
	 * modes), the commanded speed is gone (velocity mode). */
	s->dyn.goal_deg = s->dyn.pos_deg;
	s->dyn.prof_deg = s->dyn.pos_deg;
	s->dyn.prof_dps = 0;
	if (s->mem[DXL_ADDR_OPERATING_MODE] == 1)
		s->dyn.vel_dps = 0;
}

bool dxl_emu__motion_moving(const struct emu_servo *s)
{
	return profiling(s) || fabs(s->dyn.vel_dps * PULSE_PER_DEG) > 0.5;
}

void dxl_emu__motion_clear_turns(struct emu_servo *s)
{
	double turns = floor(s->dyn.pos_deg / 360.0) * 360.0;

	s->dyn.pos_deg -= turns;
	s->dyn.goal_deg -= turns;
	s->dyn.prof_deg -= turns;
	publish(s, 0);
}

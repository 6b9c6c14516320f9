/* SPDX-License-Identifier: MIT */
/*
 * The emulated servo's motion: the profile the XW540 runs toward a goal
 * (velocity-based: Profile Velocity/Acceleration as limits; time-based,
 * Drive Mode bit 2: Profile Velocity is the move time and Profile
 * Acceleration the ramp time, at most half of it), the velocity limit, and
 * Present Current from a load torque. Kinematic: the output follows its
 * profile exactly; the torque-limited dynamics are models/servo's.
 */
#include <math.h>
#include <stdlib.h>

#include "dxl_emu_internal.h"

/* Raw units to pulses: 0.229 rpm = 0.229 / 60 * 4096 pulses/s;
 * 214.577 rev/min^2 = 214.577 / 3600 * 4096 pulses/s^2. */
#define VEL_UNIT (0.229 / 60.0 * 4096.0)
#define ACC_UNIT (214.577 / 3600.0 * 4096.0)
/* Stall torque constant at 12 V, N m per A (e-Manual: 6.9 N m at 4.9 A). */
#define KT_NM_PER_A 1.408
#define CURRENT_LSB_A 0.00269
/* Temperature: first order toward ambient + K * I^2 (an assumption, not a
 * datasheet figure: about +19 degC at 2.5 A, time constant 2 minutes). */
#define AMBIENT_C 30.0
#define HEAT_C_PER_A2 3.0
#define TEMP_TAU_S 120.0

void _emu_motion_reset(struct emu_servo *s)
{
	if (s->temp_c == 0)
		s->temp_c = AMBIENT_C;
	s->pos_pulse = _emu_get(s, 132);
	s->vel_pulse_s = 0;
	s->target_pulse = s->pos_pulse;
	s->profiling = false;
}

static bool position_mode(const struct emu_servo *s)
{
	return s->mem[11] == 3 || s->mem[11] == 4 || s->mem[11] == 5;
}

void _emu_motion_new_goal(struct emu_servo *s)
{
	double vlim = _emu_get(s, 44) * VEL_UNIT, d;

	if (!s->mem[64] || !position_mode(s)) {
		s->profiling = false;
		return;
	}
	s->target_pulse = _emu_get(s, 116);
	d = fabs(s->target_pulse - s->pos_pulse);
	if (s->mem[10] & 0x04) {
		double t = _emu_get(s, 112) / 1000.0, ta = _emu_get(s, 108) / 1000.0;

		if (ta > t / 2)
			ta = t / 2;
		s->vmax = t > 0 ? d / (t - ta) : 0;
		s->amax = ta > 0 ? s->vmax / ta : 0;
	} else {
		s->vmax = _emu_get(s, 112) * VEL_UNIT;
		s->amax = _emu_get(s, 108) * ACC_UNIT;
	}
	if (s->vmax == 0 || s->vmax > vlim)
		s->vmax = vlim;
	s->profiling = d >= 0.5;
}

/* One step of a trapezoid toward the target. */
static void profile_step(struct emu_servo *s, double dt)
{
	double rem = s->target_pulse - s->pos_pulse, dir = rem >= 0 ? 1 : -1;
	double speed = s->vel_pulse_s * dir, a = s->amax;

	if (fabs(rem) < 0.5 && fabs(s->vel_pulse_s) < a * dt + 1) {
		s->pos_pulse = s->target_pulse;
		s->vel_pulse_s = 0;
		s->profiling = false;
		return;
	}
	if (a > 0 && speed > 0 && speed * speed / (2 * a) >= fabs(rem))
		speed -= a * dt;                /* brake to stop on the target */
	else
		speed = a > 0 ? speed + a * dt : s->vmax;
	if (speed > s->vmax)
		speed = s->vmax;
	if (speed < 0)
		speed = 0;
	if (speed * dt > fabs(rem))
		speed = fabs(rem) / dt;         /* land, never overshoot */
	s->vel_pulse_s = speed * dir;
	s->pos_pulse += s->vel_pulse_s * dt;
}

static void velocity_step(struct emu_servo *s, double dt)
{
	double goal = _emu_get(s, 104) * VEL_UNIT, a = _emu_get(s, 108) * ACC_UNIT;
	double dv = goal - s->vel_pulse_s;

	if (a > 0 && fabs(dv) > a * dt)
		dv = dv > 0 ? a * dt : -a * dt;
	s->vel_pulse_s += dv;
	s->pos_pulse += s->vel_pulse_s * dt;
}

/* Heat from the current; over the Temperature Limit, the Overheating
 * error (0x04), and torque off when Shutdown has that bit. */
static void heat(struct emu_servo *s, double dt, int32_t cur_raw)
{
	double amps = cur_raw * CURRENT_LSB_A;
	double target = AMBIENT_C + HEAT_C_PER_A2 * amps * amps;

	s->temp_c += (target - s->temp_c) * (dt / TEMP_TAU_S);
	s->mem[146] = (uint8_t)lround(s->temp_c);
	if (s->temp_c > s->mem[31]) {
		s->mem[70] |= 0x04;
		if (s->mem[63] & 0x04)
			s->mem[64] = 0;
	}
}

static void publish(struct emu_servo *s, double dt)
{
	int32_t vel = (int32_t)lround(s->vel_pulse_s / VEL_UNIT);
	int32_t cur = (int32_t)lround(s->load_nm / KT_NM_PER_A / CURRENT_LSB_A);
	int32_t lim = _emu_get(s, 38);
	bool moving = s->profiling || abs(vel) > _emu_get(s, 24);

	if (!s->mem[64])
		cur = 0;
	cur = cur > lim ? lim : cur < -lim ? -lim : cur;
	_emu_set(s, 132, (int32_t)lround(s->pos_pulse));
	_emu_set(s, 128, vel);
	_emu_set(s, 126, cur);
	_emu_set(s, 140, (int32_t)lround(s->pos_pulse));
	_emu_set(s, 136, vel);
	_emu_set(s, 122, moving);
	/* Moving Status: 0x01 in position, 0x02 profile under way. */
	_emu_set(s, 123, (s->profiling ? 0x02 : 0) |
			 (fabs(s->target_pulse - s->pos_pulse) < 1 ? 0x01 : 0));
	_emu_set(s, 120, (int32_t)fmod(s->tick_ms, 32768.0));
	heat(s, dt, cur);
}

void _emu_motion_step(struct emu_servo *s, double dt_s)
{
	s->tick_ms += dt_s * 1000.0;
	if (dt_s > 0 && s->mem[64]) {
		if (position_mode(s) && s->profiling)
			profile_step(s, dt_s);
		else if (s->mem[11] == 1)
			velocity_step(s, dt_s);
		else
			s->vel_pulse_s = 0;
	} else if (!s->mem[64]) {
		s->vel_pulse_s = 0;
		s->profiling = false;
	}
	publish(s, dt_s);
}

bool _emu_motion_moving(const struct emu_servo *s)
{
	return s->profiling || fabs(s->vel_pulse_s) > 0.5;
}

void _emu_motion_clear_turns(struct emu_servo *s)
{
	s->pos_pulse = fmod(s->pos_pulse, 4096.0);
	if (s->pos_pulse < 0)
		s->pos_pulse += 4096.0;
	s->target_pulse = s->pos_pulse;
	publish(s, 0);
}

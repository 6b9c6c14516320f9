/* SPDX-License-Identifier: MIT */
/*
 * XW540-T140-R control table (e-Manual xw540-t140 and the control_table_*
 * pages it includes; docs/dynamixel.md section 2).
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dxl_proto.h"

/* SI per raw unit. */
#define PULSE (2.0 * M_PI / 4096.0)          /* rad: 0.088 deg */
#define RPM_0229 (0.229 * 2.0 * M_PI / 60.0) /* rad/s */
#define ACC_UNIT (214.577 * 2.0 * M_PI / 3600.0) /* rad/s^2: 214.577 rev/min^2 */
#define MA_269 0.00269                       /* A */
#define PWM_UNIT 0.00113                     /* fraction of full PWM: 0.113 % */

#define R(k, n, a, s, sg, init, u, unit)                                                    \
	{k, n, a, s, sg, DXL_ACCESS_R, false, 0, 0, init, u, unit}
#define W(k, n, a, s, sg, lo, hi, init, u, unit)                                            \
	{k, n, a, s, sg, DXL_ACCESS_RW, true, lo, hi, init, u, unit}

static const struct dxl_item items[] = {
	R("model_number", "Model Number", 0, 2, false, 1180, 0, ""),
	R("model_information", "Model Information", 2, 4, false, 0, 0, ""),
	R("firmware_version", "Firmware Version", 6, 1, false, 0, 0, ""),
	W("id", "ID", 7, 1, false, 0, 252, 1, 0, ""),
	W("baud_rate", "Baud Rate", 8, 1, false, 0, 7, 1, 0, ""),
	W("return_delay_time", "Return Delay Time", 9, 1, false, 0, 254, 250, 2e-6, "s"),
	W("drive_mode", "Drive Mode", 10, 1, false, 0, 13, 0, 0, ""),
	W("operating_mode", "Operating Mode", 11, 1, false, 0, 16, 3, 0, ""),
	W("secondary_id", "Secondary(Shadow) ID", 12, 1, false, 0, 255, 255, 0, ""),
	W("protocol_type", "Protocol Type", 13, 1, false, 1, 2, 2, 0, ""),
	W("homing_offset", "Homing Offset", 20, 4, true, -1044479, 1044479, 0, PULSE, "rad"),
	W("moving_threshold", "Moving Threshold", 24, 4, false, 0, 1023, 10, RPM_0229, "rad/s"),
	W("temperature_limit", "Temperature Limit", 31, 1, false, 0, 100, 80, 1, "degC"),
	W("max_voltage_limit", "Max Voltage Limit", 32, 2, false, 95, 160, 160, 0.1, "V"),
	W("min_voltage_limit", "Min Voltage Limit", 34, 2, false, 95, 160, 95, 0.1, "V"),
	W("pwm_limit", "PWM Limit", 36, 2, false, 0, 885, 885, PWM_UNIT, ""),
	W("current_limit", "Current Limit", 38, 2, false, 0, 2047, 2047, MA_269, "A"),
	W("velocity_limit", "Velocity Limit", 44, 4, false, 0, 1023, 304, RPM_0229, "rad/s"),
	W("max_position_limit", "Max Position Limit", 48, 4, false, 0, 4095, 4095, PULSE, "rad"),
	W("min_position_limit", "Min Position Limit", 52, 4, false, 0, 4095, 0, PULSE, "rad"),
	W("startup_configuration", "Startup Configuration", 60, 1, false, 0, 3, 0, 0, ""),
	W("shutdown", "Shutdown", 63, 1, false, 0, 255, 52, 0, ""),
	W("torque_enable", "Torque Enable", 64, 1, false, 0, 1, 0, 0, ""),
	W("status_return_level", "Status Return Level", 68, 1, false, 0, 2, 2, 0, ""),
	R("registered_instruction", "Registered Instruction", 69, 1, false, 0, 0, ""),
	R("hardware_error_status", "Hardware Error Status", 70, 1, false, 0, 0, ""),
	W("velocity_i_gain", "Velocity I Gain", 76, 2, false, 0, 16383, 1920, 0, ""),
	W("velocity_p_gain", "Velocity P Gain", 78, 2, false, 0, 16383, 100, 0, ""),
	W("position_d_gain", "Position D Gain", 80, 2, false, 0, 16383, 0, 0, ""),
	W("position_i_gain", "Position I Gain", 82, 2, false, 0, 16383, 0, 0, ""),
	W("position_p_gain", "Position P Gain", 84, 2, false, 0, 16383, 800, 0, ""),
	W("feedforward_2nd_gain", "Feedforward 2nd Gain", 88, 2, false, 0, 16383, 0, 0, ""),
	W("feedforward_1st_gain", "Feedforward 1st Gain", 90, 2, false, 0, 16383, 0, 0, ""),
	W("bus_watchdog", "Bus Watchdog", 98, 1, true, -1, 127, 0, 0.02, "s"),
	W("goal_pwm", "Goal PWM", 100, 2, true, -885, 885, 0, PWM_UNIT, ""),
	W("goal_current", "Goal Current", 102, 2, true, -2047, 2047, 0, MA_269, "A"),
	W("goal_velocity", "Goal Velocity", 104, 4, true, -1023, 1023, 0, RPM_0229, "rad/s"),
	W("profile_acceleration", "Profile Acceleration", 108, 4, false, 0, 32767, 0, ACC_UNIT,
	  "rad/s^2"),
	W("profile_velocity", "Profile Velocity", 112, 4, false, 0, 32767, 0, RPM_0229, "rad/s"),
	W("goal_position", "Goal Position", 116, 4, true, -1048575, 1048575, 0, PULSE, "rad"),
	R("realtime_tick", "Realtime Tick", 120, 2, false, 0, 0.001, "s"),
	R("moving", "Moving", 122, 1, false, 0, 0, ""),
	R("moving_status", "Moving Status", 123, 1, false, 0, 0, ""),
	R("present_pwm", "Present PWM", 124, 2, true, 0, PWM_UNIT, ""),
	R("present_current", "Present Current", 126, 2, true, 0, MA_269, "A"),
	R("present_velocity", "Present Velocity", 128, 4, true, 0, RPM_0229, "rad/s"),
	R("present_position", "Present Position", 132, 4, true, 0, PULSE, "rad"),
	R("velocity_trajectory", "Velocity Trajectory", 136, 4, true, 0, RPM_0229, "rad/s"),
	R("position_trajectory", "Position Trajectory", 140, 4, true, 0, PULSE, "rad"),
	R("present_input_voltage", "Present Input Voltage", 144, 2, false, 0, 0.1, "V"),
	R("present_temperature", "Present Temperature", 146, 1, false, 0, 1, "degC"),
	R("backup_ready", "Backup Ready", 147, 1, false, 0, 0, ""),
};

const struct dxl_item *dxl_table(size_t *n)
{
	if (n)
		*n = sizeof(items) / sizeof(items[0]);
	return items;
}

const struct dxl_item *dxl_table_find(const char *key_or_name)
{
	if (!key_or_name)
		return NULL;
	for (size_t i = 0; i < sizeof(items) / sizeof(items[0]); i++)
		if (strcmp(items[i].key, key_or_name) == 0 || strcmp(items[i].name, key_or_name) == 0)
			return &items[i];
	return NULL;
}

const struct dxl_item *dxl_table_at(uint16_t addr)
{
	for (size_t i = 0; i < sizeof(items) / sizeof(items[0]); i++)
		if (items[i].addr == addr)
			return &items[i];
	return NULL;
}

int32_t dxl_item_decode(const struct dxl_item *it, const uint8_t *p)
{
	switch (it->size) {
	case 1:
		return it->is_signed ? (int32_t)(int8_t)p[0] : (int32_t)p[0];
	case 2:
		return it->is_signed ? (int32_t)(int16_t)dxl_get_u16(p) : (int32_t)dxl_get_u16(p);
	default:
		return (int32_t)dxl_get_u32(p);
	}
}

void dxl_item_encode(const struct dxl_item *it, int32_t v, uint8_t *p)
{
	if (it->size == 1)
		p[0] = (uint8_t)v;
	else if (it->size == 2)
		dxl_put_u16(p, (uint16_t)v);
	else
		dxl_put_u32(p, (uint32_t)v);
}

double dxl_item_to_si(const struct dxl_item *it, int32_t raw)
{
	return it->si_per_lsb != 0 ? raw * it->si_per_lsb : raw;
}

int dxl_item_from_si(const struct dxl_item *it, double si, int32_t *raw)
{
	double r;

	if (it->si_per_lsb == 0)
		return -EINVAL;
	r = nearbyint(si / it->si_per_lsb);
	if (!(r >= INT32_MIN && r <= INT32_MAX))
		return -ERANGE;
	if (it->has_range && (r < it->min || r > it->max))
		return -ERANGE;
	*raw = (int32_t)r;
	return 0;
}

const char *dxl_hw_error_bit_name(unsigned bit)
{
	static const char *const names[8] = {
		[0] = "input voltage", [2] = "overheating", [3] = "motor encoder",
		[4] = "electrical shock", [5] = "overload",
	};

	return bit < 8 ? names[bit] : NULL;
}

const char *dxl_hw_error_describe(uint8_t bits, char *buf, size_t len)
{
	size_t w = 0;

	if (len == 0)
		return buf;
	buf[0] = '\0';
	for (unsigned b = 0; b < 8; b++)
		if ((bits & (1u << b)) && dxl_hw_error_bit_name(b))
			w += (size_t)snprintf(buf + w, w < len ? len - w : 0, "%s%s", w ? ", " : "",
					      dxl_hw_error_bit_name(b));
	if (!buf[0])
		snprintf(buf, len, "%s", bits ? "unknown bits" : "none");
	return buf;
}

static const uint32_t baud_rates[8] = {9600, 57600, 115200, 1000000,
				       2000000, 3000000, 4000000, 4500000};

int dxl_baud_code(uint32_t baud)
{
	for (int i = 0; i < 8; i++)
		if (baud_rates[i] == baud)
			return i;
	return -1;
}

uint32_t dxl_baud_rate(uint8_t code)
{
	return code < 8 ? baud_rates[code] : 0;
}

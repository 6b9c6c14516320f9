/* SPDX-License-Identifier: MIT */
/* The XW540-T140 control table as data: layout, lookups, codecs, units. */
#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_proto.h"

static void items_are_sorted_disjoint_and_well_formed(void **state)
{
	size_t n;
	const struct dxl_item *t = dxl_table(&n);

	(void)state;
	assert_true(n >= 50);
	for (size_t i = 0; i < n; i++) {
		assert_true(t[i].size == 1 || t[i].size == 2 || t[i].size == 4);
		assert_true(t[i].access == DXL_ACCESS_R || t[i].access == DXL_ACCESS_RW);
		assert_true(!t[i].has_range || t[i].min <= t[i].max);
		assert_true(!t[i].has_range || (t[i].init >= t[i].min && t[i].init <= t[i].max));
		if (i)
			assert_true(t[i - 1].addr + t[i - 1].size <= t[i].addr);
		assert_ptr_equal(dxl_table_find(t[i].key), &t[i]);
		assert_ptr_equal(dxl_table_find(t[i].name), &t[i]);
		assert_ptr_equal(dxl_table_at(t[i].addr), &t[i]);
	}
}

static void the_items_the_servo_loop_uses_are_where_the_emanual_says(void **state)
{
	const struct dxl_item *it;

	(void)state;
	it = dxl_table_find("model_number");
	assert_int_equal(it->addr, 0);
	assert_int_equal(it->init, DXL_XW540_T140_MODEL);
	it = dxl_table_find("Torque Enable");
	assert_int_equal(it->addr, 64);
	assert_int_equal(it->size, 1);
	it = dxl_table_find("goal_position");
	assert_int_equal(it->addr, 116);
	assert_int_equal(it->size, 4);
	assert_true(it->is_signed);
	assert_int_equal(dxl_table_find("present_current")->addr, 126);
	assert_int_equal(dxl_table_find("present_velocity")->addr, 128);
	assert_int_equal(dxl_table_find("present_position")->addr, 132);
	assert_int_equal(dxl_table_find("hardware_error_status")->addr, 70);
	assert_int_equal(dxl_table_find("return_delay_time")->init, 250);
	assert_int_equal(dxl_table_find("baud_rate")->init, 1);
	assert_int_equal(dxl_table_find("present_temperature")->addr, 146);
}

/* Every DXL_ADDR_/DXL_SIZE_ pair of dxl_proto.h, with the key it names. */
#define NAMED(key, KEY) {#key, DXL_ADDR_##KEY, DXL_SIZE_##KEY}

static void every_named_address_and_size_is_the_tables_entry(void **state)
{
	static const struct {
		const char *key;
		unsigned addr, size;
	} named[] = {
		NAMED(model_number, MODEL_NUMBER),
		NAMED(firmware_version, FIRMWARE_VERSION),
		NAMED(id, ID),
		NAMED(baud_rate, BAUD_RATE),
		NAMED(return_delay_time, RETURN_DELAY_TIME),
		NAMED(drive_mode, DRIVE_MODE),
		NAMED(operating_mode, OPERATING_MODE),
		NAMED(moving_threshold, MOVING_THRESHOLD),
		NAMED(temperature_limit, TEMPERATURE_LIMIT),
		NAMED(pwm_limit, PWM_LIMIT),
		NAMED(current_limit, CURRENT_LIMIT),
		NAMED(velocity_limit, VELOCITY_LIMIT),
		NAMED(max_position_limit, MAX_POSITION_LIMIT),
		NAMED(min_position_limit, MIN_POSITION_LIMIT),
		NAMED(shutdown, SHUTDOWN),
		NAMED(torque_enable, TORQUE_ENABLE),
		NAMED(status_return_level, STATUS_RETURN_LEVEL),
		NAMED(registered_instruction, REGISTERED_INSTRUCTION),
		NAMED(hardware_error_status, HARDWARE_ERROR_STATUS),
		NAMED(position_p_gain, POSITION_P_GAIN),
		NAMED(goal_pwm, GOAL_PWM),
		NAMED(goal_current, GOAL_CURRENT),
		NAMED(goal_velocity, GOAL_VELOCITY),
		NAMED(profile_acceleration, PROFILE_ACCELERATION),
		NAMED(profile_velocity, PROFILE_VELOCITY),
		NAMED(goal_position, GOAL_POSITION),
		NAMED(realtime_tick, REALTIME_TICK),
		NAMED(moving, MOVING),
		NAMED(moving_status, MOVING_STATUS),
		NAMED(present_pwm, PRESENT_PWM),
		NAMED(present_current, PRESENT_CURRENT),
		NAMED(present_velocity, PRESENT_VELOCITY),
		NAMED(present_position, PRESENT_POSITION),
		NAMED(velocity_trajectory, VELOCITY_TRAJECTORY),
		NAMED(position_trajectory, POSITION_TRAJECTORY),
		NAMED(present_input_voltage, PRESENT_INPUT_VOLTAGE),
		NAMED(present_temperature, PRESENT_TEMPERATURE),
		NAMED(bus_watchdog, BUS_WATCHDOG),
	};
	size_t n;
	const struct dxl_item *t = dxl_table(&n);

	(void)state;
	for (size_t i = 0; i < sizeof(named) / sizeof(named[0]); i++) {
		const struct dxl_item *it = dxl_table_find(named[i].key);

		assert_non_null(it);
		assert_string_equal(it->key, named[i].key);
		assert_int_equal(it->addr, named[i].addr);
		assert_int_equal(it->size, named[i].size);
		assert_ptr_equal(dxl_table_at((uint16_t)named[i].addr), it);
	}
	/* The table's end lies past every item. */
	assert_true(t[n - 1].addr + t[n - 1].size <= DXL_TABLE_END);
}

static void gaps_and_unknown_names_are_not_items(void **state)
{
	(void)state;
	assert_null(dxl_table_at(65)); /* the XW540 has no LED */
	assert_null(dxl_table_at(133)); /* inside Present Position */
	assert_null(dxl_table_at(14));
	assert_null(dxl_table_find("led"));
	assert_null(dxl_table_find(NULL));
}

static void eeprom_is_exactly_the_items_below_64(void **state)
{
	size_t n;
	const struct dxl_item *t = dxl_table(&n);

	(void)state;
	assert_true(dxl_table_find("max_position_limit")->addr < DXL_EEPROM_END);
	assert_true(dxl_table_find("torque_enable")->addr >= DXL_EEPROM_END);
	for (size_t i = 0; i < n; i++)
		if (t[i].addr < DXL_EEPROM_END)
			assert_true(t[i].addr + t[i].size <= DXL_EEPROM_END);
}

static void values_decode_with_their_sign(void **state)
{
	const struct dxl_item *pos = dxl_table_find("present_position");
	const struct dxl_item *cur = dxl_table_find("present_current");
	const struct dxl_item *volt = dxl_table_find("present_input_voltage");
	uint8_t b[4];

	(void)state;
	dxl_item_encode(pos, -5, b);
	assert_int_equal(dxl_get_u32(b), 0xFFFFFFFBu);
	assert_int_equal(dxl_item_decode(pos, b), -5);
	dxl_item_encode(cur, -1, b);
	assert_int_equal(b[0], 0xFF);
	assert_int_equal(b[1], 0xFF);
	assert_int_equal(dxl_item_decode(cur, b), -1);
	dxl_item_encode(volt, 0xFFFF, b);
	assert_int_equal(dxl_item_decode(volt, b), 65535);
}

static void units_convert_both_ways(void **state)
{
	const struct dxl_item *pos = dxl_table_find("goal_position");
	const struct dxl_item *cur = dxl_table_find("present_current");
	const struct dxl_item *vel = dxl_table_find("present_velocity");
	const struct dxl_item *id = dxl_table_find("id");
	int32_t raw;

	(void)state;
	assert_true(fabs(dxl_item_to_si(pos, 2048) - M_PI) < 1e-12);
	assert_true(fabs(dxl_item_to_si(cur, -1) + 0.00269) < 1e-12);
	/* 304 x 0.229 rpm = 69.6 rpm */
	assert_true(fabs(dxl_item_to_si(vel, 304) - 69.616 * 2 * M_PI / 60) < 1e-9);
	assert_int_equal(dxl_item_from_si(pos, M_PI / 2, &raw), 0);
	assert_int_equal(raw, 1024);
	assert_int_equal(dxl_item_from_si(pos, 1e6, &raw), -ERANGE);
	assert_int_equal(dxl_item_from_si(id, 3, &raw), -EINVAL);
	assert_true(dxl_item_to_si(id, 3) == 3);
}

static void hardware_errors_read_as_words(void **state)
{
	char buf[96];

	(void)state;
	assert_string_equal(dxl_hw_error_describe(0, buf, sizeof(buf)), "none");
	assert_string_equal(dxl_hw_error_describe(0x21, buf, sizeof(buf)), "input voltage, overload");
	assert_string_equal(dxl_hw_error_describe(0x04, buf, sizeof(buf)), "overheating");
	/* The one table both formatters read: the XW540 defines bits 0, 2..5. */
	assert_string_equal(dxl_hw_error_bit_name(0), "input voltage");
	assert_string_equal(dxl_hw_error_bit_name(2), "overheating");
	assert_string_equal(dxl_hw_error_bit_name(3), "motor encoder");
	assert_string_equal(dxl_hw_error_bit_name(4), "electrical shock");
	assert_string_equal(dxl_hw_error_bit_name(5), "overload");
	assert_null(dxl_hw_error_bit_name(1));
	assert_null(dxl_hw_error_bit_name(6));
	assert_null(dxl_hw_error_bit_name(7));
	assert_null(dxl_hw_error_bit_name(8));
	assert_string_equal(dxl_hw_error_describe(0xC2, buf, sizeof(buf)), "unknown bits");
	assert_string_equal(dxl_hw_error_describe(0x02, buf, sizeof(buf)), "unknown bits");
	assert_string_equal(dxl_hw_error_describe(0x3D, buf, 12), "input volta");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(items_are_sorted_disjoint_and_well_formed),
		cmocka_unit_test(the_items_the_servo_loop_uses_are_where_the_emanual_says),
		cmocka_unit_test(every_named_address_and_size_is_the_tables_entry),
		cmocka_unit_test(gaps_and_unknown_names_are_not_items),
		cmocka_unit_test(eeprom_is_exactly_the_items_below_64),
		cmocka_unit_test(values_decode_with_their_sign),
		cmocka_unit_test(units_convert_both_ways),
		cmocka_unit_test(hardware_errors_read_as_words),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* aalr-dxl against aalr-dxl-sim: outputs and exit codes a person relies on. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_sim_proc.h"

static struct sim_proc sim;
static char out[4096];

/* Run aalr-dxl with @args (stderr folded in); its exit status. */
static int tool(const char *args)
{
	char cmd[512];
	FILE *p;
	size_t n;
	int status;

	snprintf(cmd, sizeof(cmd), "%s --baud 1000000 %s 2>&1", AALR_DXL_TOOL, args);
	p = popen(cmd, "r");
	assert_non_null(p);
	n = fread(out, 1, sizeof(out) - 1, p);
	out[n] = '\0';
	status = pclose(p);
	return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static int setup(void **state)
{
	(void)state;
	return sim_proc_start(&sim, "1,3", NULL);
}

static int teardown(void **state)
{
	(void)state;
	return sim_proc_stop(&sim);
}

static void ping_names_the_model(void **state)
{
	char args[128];

	(void)state;
	snprintf(args, sizeof(args), "ping %s 3", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "model 1180 (XW540-T140)"));
	snprintf(args, sizeof(args), "ping %s 2", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "no reply from ID 2"));
	assert_non_null(strstr(out, "scan"));
}

static void read_and_write_speak_items_and_units(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "write %s 1 goal_position 1.5707963 --si", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "goal_position (116) = 1024"));
	snprintf(args, sizeof(args), "read %s 1 goal_position", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "= 90.000 deg"));
	snprintf(args, sizeof(args), "read %s 1 no_such_item", sim.link);
	assert_int_equal(tool(args), 2);
	snprintf(args, sizeof(args), "write %s 1 present_position 5", sim.link);
	assert_int_equal(tool(args), 2);
	assert_non_null(strstr(out, "read-only"));
}

static void a_refusal_says_why(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "write %s 1 torque_enable 1", sim.link);
	assert_int_equal(tool(args), 0);
	snprintf(args, sizeof(args), "write %s 1 return_delay_time 0", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "Access Error"));
	assert_non_null(strstr(out, "torque off"));
	snprintf(args, sizeof(args), "write %s 1 torque_enable 0", sim.link);
	assert_int_equal(tool(args), 0);
}

static void setup_dry_run_changes_nothing(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "setup %s 3 --rdt 0 --max-pos 3000 --dry-run", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "would set"));
	assert_non_null(strstr(out, "max_position_limit (48) = 3000"));
	snprintf(args, sizeof(args), "read %s 3 return_delay_time", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "return_delay_time (9) = 250"));
	snprintf(args, sizeof(args), "setup %s 3 --rdt 0", sim.link);
	assert_int_equal(tool(args), 0);
	snprintf(args, sizeof(args), "read %s 3 return_delay_time", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "return_delay_time (9) = 0"));
}

static void scan_finds_every_servo(void **state)
{
	char args[128];

	(void)state;
	snprintf(args, sizeof(args), "scan %s", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "ID   1"));
	assert_non_null(strstr(out, "ID   3"));
	assert_null(strstr(out, "ID   2"));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(ping_names_the_model),
		cmocka_unit_test(read_and_write_speak_items_and_units),
		cmocka_unit_test(a_refusal_says_why),
		cmocka_unit_test(setup_dry_run_changes_nothing),
		cmocka_unit_test(scan_finds_every_servo),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}

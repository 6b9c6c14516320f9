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

	snprintf(cmd, sizeof(cmd), "%s %s --baud 1000000 %s 2>&1", aalr_emu(), AALR_DXL_TOOL, args);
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
	return sim_proc_stop(&sim) == 0 ? 0 : -1;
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
	/* --margin-ms 10 gives each ID two 10 ms chances (the default is 5 on a
	 * pty) at 8 s a scan instead of 4.5. A loaded machine can still keep the
	 * simulator off the CPU for both, and a margin that rules that out (the
	 * hostile test needed 200 ms under sanitizers) would make a scan take
	 * minutes: so a scan that missed a servo is still run again (at most
	 * three times) before the test calls it a failure. */
	snprintf(args, sizeof(args), "scan %s --margin-ms 10", sim.link);
	for (int k = 0; k < 3; k++) {
		assert_int_equal(tool(args), 0);
		if (strstr(out, "ID   1") && strstr(out, "ID   3"))
			break;
	}
	assert_non_null(strstr(out, "ID   1"));
	assert_non_null(strstr(out, "ID   3"));
	assert_null(strstr(out, "ID   2"));
}

static int lines(const char *s)
{
	int n = 0;

	for (; *s; s++)
		n += *s == '\n';
	return n;
}

/* Each refused number: exit 2, one line naming the flag and the text. */
static void expect_usage_error(const char *args, const char *says)
{
	int status = tool(args);

	if (status != 2 || !strstr(out, says) || lines(out) != 1)
		print_error("%s -> %d:\n%s", args, status, out);
	assert_int_equal(status, 2);
	assert_non_null(strstr(out, says));
	assert_int_equal(lines(out), 1);
}

static void numbers_are_parsed_strictly_and_usage_errors_exit_2(void **state)
{
	static const struct {
		const char *fmt, *says;
	} bad[] = {
		{"--baud nonsense ping PORT 1", "--baud nonsense: want an integer in [9600, 4500000]"},
		{"--baud 1000000x ping PORT 1", "--baud 1000000x: want an integer"},
		{"--baud 4294967297 ping PORT 1", "--baud 4294967297: want an integer"},
		{"--baud 12345 ping PORT 1", "--baud 12345: want 9600 57600"},
		{"monitor PORT 1 --count abc", "--count abc: want an integer in [1, 1000000000]"},
		{"monitor PORT 1 --count -1", "--count -1: want an integer"},
		{"monitor PORT 1 --hz abc", "--hz abc: want a number in [0.01, 1000]"},
		{"monitor PORT 1 --hz nan", "--hz nan: want a number"},
		{"monitor PORT 1 --hz inf", "--hz inf: want a number"},
		{"monitor PORT 1 --hz 0", "--hz 0: want a number"},
		{"ping PORT 1x", "ID 1x: want an integer in [0, 252]"},
		{"ping PORT ''", "ID : want an integer"},
		{"read PORT 1 present_position abc", "LEN abc: want an integer in [1, 256]"},
		{"write PORT 1 goal_position 12abc", "goal_position 12abc: want an integer"},
		{"write PORT 1 return_delay_time 255", "return_delay_time 255: want an integer in [0, 254]"},
		{"setup PORT 1 --rdt 251", "--rdt 251: the servo counts in 2 us"},
		{"setup PORT 1 --rdt x", "--rdt x: want an integer in [0, 508]"},
		{"setup PORT 1 --max-pos 4096", "--max-pos 4096: want an integer in [0, 4095]"},
		{"setup PORT 1 --min-pos 3000 --max-pos 1000", "--min-pos 3000 is above --max-pos 1000"},
		{"setup PORT 1", "setup: nothing to set"},
		{"setup PORT 1 --new-baud 1e6", "--new-baud 1e6: want an integer"},
	};
	char args[256];

	(void)state;
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		const char *at = strstr(bad[i].fmt, "PORT");

		snprintf(args, sizeof(args), "%.*s%s%s", (int)(at - bad[i].fmt), bad[i].fmt,
			 sim.link, at + 4);
		expect_usage_error(args, bad[i].says);
	}
	/* an empty ITEM is no address 0 */
	snprintf(args, sizeof(args), "read %s 1 ''", sim.link);
	assert_int_equal(tool(args), 2);
	assert_non_null(strstr(out, "is no item or address"));
	/* a good --count ends the monitor */
	snprintf(args, sizeof(args), "monitor %s 1 --count 2 --hz 100", sim.link);
	assert_int_equal(tool(args), 0);
	assert_int_equal(lines(out), 3);
}

static void an_unknown_command_is_named_before_any_port_is_opened(void **state)
{
	(void)state;
	assert_int_equal(tool("fly /nonexistent/aalr-port 1"), 2);
	assert_non_null(strstr(out, "aalr-dxl: unknown command fly (see aalr-dxl --help)\n"));
	assert_null(strstr(out, "/nonexistent"));
	/* usage errors of a known command touch no port either */
	assert_int_equal(tool("read /nonexistent/aalr-port 1 no_such_item"), 2);
	assert_null(strstr(out, "/nonexistent"));
}

static void setup_writes_only_what_was_asked_and_refuses_inconsistent_limits(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "setup %s 1 --max-pos 3000", sim.link);
	assert_int_equal(tool(args), 0);
	assert_null(strstr(out, "return_delay_time"));
	snprintf(args, sizeof(args), "read %s 1 return_delay_time", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "return_delay_time (9) = 250")); /* the factory's, kept */
	snprintf(args, sizeof(args), "setup %s 1 --min-pos 3500", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "--min-pos 3500 is above ID 1's max_position_limit 3000"));
	snprintf(args, sizeof(args), "read %s 1 min_position_limit", sim.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "min_position_limit (52) = 0"));
	/* a goal outside the limits never reaches the servo */
	snprintf(args, sizeof(args), "write %s 1 goal_position 3500", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "goal_position 3500 is outside ID 1's position limits [0, 3000]"));
	snprintf(args, sizeof(args), "write %s 1 goal_position 5000", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "outside ID 1's position limits"));
	snprintf(args, sizeof(args), "setup %s 1 --max-pos 4095", sim.link);
	assert_int_equal(tool(args), 0);
	snprintf(args, sizeof(args), "write %s 1 goal_position 3500", sim.link);
	assert_int_equal(tool(args), 0);
}

static void reading_an_undefined_address_gives_no_write_hint(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "read %s 1 14", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "Access Error (no control-table item there)"));
	assert_null(strstr(out, "torque off"));
}

static void rebooting_an_absent_id_says_no_reply(void **state)
{
	char args[160];

	(void)state;
	snprintf(args, sizeof(args), "reboot %s 2", sim.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "no reply from ID 2"));
	assert_null(strstr(out, "rebooted"));
}

static struct sim_proc shut;

static int stop_shut(void **state)
{
	(void)state;
	sim_proc_cleanup(&shut);
	return 0;
}

static void torque_on_during_a_shutdown_is_refused_and_says_reboot(void **state)
{
	char *const extra[] = {"--hw-error", "1:0x20", NULL};
	char args[160];

	(void)state;
	memset(&shut, 0, sizeof(shut));
	assert_int_equal(sim_proc_start(&shut, "1", extra), 0);
	snprintf(args, sizeof(args), "write %s 1 torque_enable 1", shut.link);
	assert_int_equal(tool(args), 1);
	assert_non_null(strstr(out, "ID 1 is shut down (overload"));
	assert_non_null(strstr(out, "until a reboot"));
	assert_null(strstr(out, "torque_enable (64) = 1"));
	snprintf(args, sizeof(args), "read %s 1 torque_enable", shut.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "torque_enable (64) = 0"));
	snprintf(args, sizeof(args), "reboot %s 1", shut.link);
	assert_int_equal(tool(args), 0);
	snprintf(args, sizeof(args), "write %s 1 torque_enable 1", shut.link);
	assert_int_equal(tool(args), 0);
	assert_non_null(strstr(out, "torque_enable (64) = 1"));
	assert_int_equal(sim_proc_stop(&shut), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(ping_names_the_model),
		cmocka_unit_test(read_and_write_speak_items_and_units),
		cmocka_unit_test(a_refusal_says_why),
		cmocka_unit_test(setup_dry_run_changes_nothing),
		cmocka_unit_test(scan_finds_every_servo),
		cmocka_unit_test(numbers_are_parsed_strictly_and_usage_errors_exit_2),
		cmocka_unit_test(an_unknown_command_is_named_before_any_port_is_opened),
		cmocka_unit_test(setup_writes_only_what_was_asked_and_refuses_inconsistent_limits),
		cmocka_unit_test(reading_an_undefined_address_gives_no_write_hint),
		cmocka_unit_test(rebooting_an_absent_id_says_no_reply),
		cmocka_unit_test_teardown(torque_on_during_a_shutdown_is_refused_and_says_reboot,
					  stop_shut),
	};

	return cmocka_run_group_tests(tests, setup, teardown);
}

/* SPDX-License-Identifier: MIT */
/* aalr_cli: whole strings, ranges, the flag in the reason, *out untouched on error. */
#include <errno.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "aalr_cli.h"

static char err[128];

static void whole_integers_in_range_are_taken(void **state)
{
	uint64_t u = 7;
	int64_t i = 7;

	(void)state;
	assert_int_equal(aalr_cli_parse_u64("--baud", "1000000", 9600, 4500000, &u, err,
					    sizeof(err)), 0);
	assert_int_equal(u, 1000000);
	assert_int_equal(aalr_cli_parse_u64("--x", "0x34", 0, 255, &u, err, sizeof(err)), 0);
	assert_int_equal(u, 0x34);
	assert_int_equal(aalr_cli_parse_u64("--x", "010", 0, 255, &u, err, sizeof(err)), 0);
	assert_int_equal(u, 10); /* no octal */
	assert_int_equal(aalr_cli_parse_u64("--x", "+5", 0, 255, &u, err, sizeof(err)), 0);
	assert_int_equal(u, 5);
	assert_int_equal(aalr_cli_parse_u64("--x", "18446744073709551615", 0, UINT64_MAX, &u,
					    err, sizeof(err)), 0);
	assert_true(u == UINT64_MAX);
	assert_int_equal(aalr_cli_parse_i64("--pos", "-4095", -4095, 4095, &i, err, sizeof(err)), 0);
	assert_int_equal(i, -4095);
	assert_int_equal(aalr_cli_parse_i64("--pos", "-9223372036854775808", INT64_MIN, 0, &i, err,
					    sizeof(err)), 0);
	assert_true(i == INT64_MIN);
	assert_int_equal(aalr_cli_parse_i64("--pos", "0x10", 0, 100, &i, err, sizeof(err)), 0);
	assert_int_equal(i, 16);
}

static void junk_and_empty_integers_are_refused_naming_the_flag(void **state)
{
	static const char *bad[] = {"nonsense", "1000000x", "", " 5", "5 ", "-5", "--5", "0x",
				    "1e6", "1.0", "0xg", "+-1", "+"};
	uint64_t u = 7;

	(void)state;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_int_equal(aalr_cli_parse_u64("--baud", bad[k], 0, 4500000, &u, err,
						    sizeof(err)), -EINVAL);
		assert_int_equal(u, 7);
	}
	assert_int_equal(aalr_cli_parse_u64("--baud", "nonsense", 9600, 4500000, &u, err,
					    sizeof(err)), -EINVAL);
	assert_string_equal(err, "--baud nonsense: want an integer in [9600, 4500000]");
}

static void integers_out_of_range_are_refused(void **state)
{
	uint64_t u = 7;
	int64_t i = 7;

	(void)state;
	/* 2^32 + 1: a cast to uint32_t made it 1 */
	assert_int_equal(aalr_cli_parse_u64("--baud", "4294967297", 9600, 4500000, &u, err,
					    sizeof(err)), -ERANGE);
	assert_string_equal(err, "--baud 4294967297: want an integer in [9600, 4500000]");
	assert_int_equal(aalr_cli_parse_u64("--x", "18446744073709551616", 0, UINT64_MAX, &u, err,
					    sizeof(err)), -ERANGE);
	assert_int_equal(aalr_cli_parse_u64("--count", "0", 1, 10, &u, err, sizeof(err)), -ERANGE);
	assert_int_equal(u, 7);
	assert_int_equal(aalr_cli_parse_i64("--pos", "4096", 0, 4095, &i, err, sizeof(err)), -ERANGE);
	assert_int_equal(aalr_cli_parse_i64("--pos", "-1", 0, 4095, &i, err, sizeof(err)), -ERANGE);
	assert_int_equal(aalr_cli_parse_i64("--pos", "9223372036854775808", INT64_MIN, INT64_MAX,
					    &i, err, sizeof(err)), -ERANGE);
	assert_int_equal(aalr_cli_parse_i64("--pos", "-9223372036854775809", INT64_MIN,
					    INT64_MAX, &i, err, sizeof(err)), -ERANGE);
	assert_int_equal(i, 7);
}

static void doubles_are_whole_finite_and_in_range(void **state)
{
	static const char *bad[] = {"abc", "", " 1", "1 ", "1.5x", "10Hz"};
	double d = 7;

	(void)state;
	assert_int_equal(aalr_cli_parse_double("--hz", "2.5", 0.01, 1000, &d, err, sizeof(err)), 0);
	assert_true(d == 2.5);
	assert_int_equal(aalr_cli_parse_double("--hz", "1e3", 0.01, 1000, &d, err, sizeof(err)), 0);
	assert_true(d == 1000);
	d = 7;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_int_equal(aalr_cli_parse_double("--hz", bad[k], 0.01, 1000, &d, err,
						       sizeof(err)), -EINVAL);
		assert_true(d == 7);
	}
	assert_int_equal(aalr_cli_parse_double("--hz", "abc", 0.01, 1000, &d, err, sizeof(err)),
			 -EINVAL);
	assert_string_equal(err, "--hz abc: want a number in [0.01, 1000]");
	assert_int_equal(aalr_cli_parse_double("--hz", "1000.5", 0.01, 1000, &d, err, sizeof(err)),
			 -ERANGE);
	assert_int_equal(aalr_cli_parse_double("--hz", "0", 0.01, 1000, &d, err, sizeof(err)),
			 -ERANGE);
	assert_true(d == 7);
}

static void nan_and_inf_fail_the_range_test(void **state)
{
	static const char *bad[] = {"nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e999"};
	double d = 7;

	(void)state;
	for (size_t k = 0; k < sizeof(bad) / sizeof(bad[0]); k++) {
		assert_int_equal(aalr_cli_parse_double("--hz", bad[k], 0.01, 1000, &d, err,
						       sizeof(err)), -ERANGE);
		assert_true(d == 7);
	}
	/* an infinite bound lets Inf through, never NaN */
	assert_int_equal(aalr_cli_parse_double("--x", "inf", 0, INFINITY, &d, err, sizeof(err)), 0);
	assert_true(isinf(d));
	assert_int_equal(aalr_cli_parse_double("--x", "nan", -INFINITY, INFINITY, &d, err,
					       sizeof(err)), -ERANGE);
	/* NaN bounds are a bad call */
	assert_int_equal(aalr_cli_parse_double("--x", "1", NAN, 2, &d, err, sizeof(err)), -EINVAL);
}

static void null_arguments_and_inverted_ranges_are_bad_calls(void **state)
{
	uint64_t u = 7;
	int64_t i = 7;
	double d = 7;

	(void)state;
	assert_int_equal(aalr_cli_parse_u64("--x", NULL, 0, 1, &u, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_u64(NULL, "1", 0, 1, &u, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_u64("--x", "1", 0, 1, NULL, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_u64("--x", "1", 2, 1, &u, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_i64("--x", NULL, 0, 1, &i, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_i64("--x", "1", 2, 1, &i, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_double("--x", NULL, 0, 1, &d, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_parse_double("--x", "1", 2, 1, &d, NULL, 0), -EINVAL);
	assert_int_equal(u, 7);
	assert_int_equal(i, 7);
	assert_true(d == 7);
}

static void the_name_is_the_basename_and_the_version_is_the_builds(void **state)
{
	(void)state;
	aalr_cli_begin("/some/where/build/bin/aalr-example");
	assert_string_equal(aalr_cli_name(), "aalr-example");
	aalr_cli_begin("aalr-plain");
	assert_string_equal(aalr_cli_name(), "aalr-plain");
	/* "MAJOR.MINOR.PATCH" first, "(git ...)" after it in a checkout. */
	assert_true(aalr_cli_version_text()[0] >= '0' && aalr_cli_version_text()[0] <= '9');
	assert_non_null(strchr(aalr_cli_version_text(), '.'));
}

static void usage_errors_exit_2_and_failures_1(void **state)
{
	(void)state;
	assert_int_equal(aalr_cli_usage("--x 3: want an integer in [%d, %d]", 4, 5), 2);
	assert_int_equal(aalr_cli_bad_option("--nope=3"), 2);
	assert_int_equal(aalr_cli_bad_operand("stray"), 2);
	assert_int_equal(aalr_cli_fail("it broke"), 1);
}

/* What aalr_cli_help() prints for @doc, read back from a temporary stdout. */
static void help_text(const struct aalr_cli_doc *doc, char *buf, size_t len)
{
	FILE *tmp = tmpfile();
	int saved = dup(STDOUT_FILENO);
	size_t n;

	assert_non_null(tmp);
	assert_true(saved >= 0);
	fflush(stdout);
	assert_true(dup2(fileno(tmp), STDOUT_FILENO) >= 0);
	assert_int_equal(aalr_cli_help(doc), 0);
	fflush(stdout);
	assert_true(dup2(saved, STDOUT_FILENO) >= 0);
	close(saved);
	rewind(tmp);
	n = fread(buf, 1, len - 1, tmp);
	buf[n] = '\0';
	fclose(tmp);
}

static void help_lists_dash_h_unless_the_program_gives_it_another_meaning(void **state)
{
	struct aalr_cli_doc doc = {.summary = "an example", .usage = "[OPTIONS]"};
	char text[2048];

	(void)state;
	aalr_cli_begin("aalr-example");
	help_text(&doc, text, sizeof(text));
	assert_int_equal(strncmp(text, "aalr-example: an example\n", 25), 0);
	assert_non_null(strstr(text, "\n  -h, --help "));
	doc.no_short_help = true;
	help_text(&doc, text, sizeof(text));
	assert_null(strstr(text, "-h, --help"));
	assert_non_null(strstr(text, "\n      --help          this text, then exit 0\n"));
}

static void output_paths_are_checked_and_dash_is_stdout(void **state)
{
	char path[] = "/tmp/aalr-cli-out-XXXXXX";
	FILE *f = (FILE *)1;
	int fd;

	(void)state;
	assert_int_equal(aalr_cli_open_out("--json", "-", &f, err, sizeof(err)), 0);
	assert_ptr_equal(f, stdout);
	assert_int_equal(aalr_cli_close_out(f), 0); /* flushed, not closed */
	assert_int_equal(fputs("", stdout) >= 0, 1);

	f = (FILE *)1;
	assert_int_equal(aalr_cli_open_out("--json", "/nonexistent-aalr/x.json", &f, err,
					   sizeof(err)), -ENOENT);
	assert_null(f);
	assert_string_equal(err, "--json /nonexistent-aalr/x.json: No such file or directory");
	assert_int_equal(aalr_cli_open_out("--csv", "", &f, err, sizeof(err)), -EINVAL);
	assert_string_equal(err, "--csv: want a file name or - (stdout)");

	fd = mkstemp(path);
	assert_true(fd >= 0);
	close(fd);
	assert_int_equal(aalr_cli_open_out("--csv", path, &f, err, sizeof(err)), 0);
	assert_true(f && f != stdout);
	assert_true(fputs("a,b\n", f) >= 0);
	assert_int_equal(aalr_cli_close_out(f), 0);
	assert_int_equal(aalr_cli_close_out(NULL), 0);
	unlink(path);

	/* A full disk is an error at close, not a silent short file. */
	f = fopen("/dev/full", "w");
	if (f) {
		fputs("x", f);
		assert_int_equal(aalr_cli_close_out(f), -ENOSPC);
	}
}

static void cpus_are_checked_against_the_affinity(void **state)
{
	cpu_set_t set;
	int first = -1;

	(void)state;
	assert_int_equal(sched_getaffinity(0, sizeof(set), &set), 0);
	for (int c = 0; c < CPU_SETSIZE && first < 0; c++)
		if (CPU_ISSET(c, &set))
			first = c;
	assert_int_equal(aalr_cli_check_cpu("--cpu", first, err, sizeof(err)), 0);
	assert_int_equal(aalr_cli_check_cpu("--cpu", -1, err, sizeof(err)), -EINVAL);
	assert_int_equal(aalr_cli_check_cpu("--cpu", CPU_SETSIZE + 5, err, sizeof(err)), -EINVAL);
	assert_non_null(strstr(err, "no such CPU (this process may use "));
	assert_int_equal(strncmp(err, "--cpu 1029: ", 12), 0);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(whole_integers_in_range_are_taken),
		cmocka_unit_test(junk_and_empty_integers_are_refused_naming_the_flag),
		cmocka_unit_test(integers_out_of_range_are_refused),
		cmocka_unit_test(doubles_are_whole_finite_and_in_range),
		cmocka_unit_test(nan_and_inf_fail_the_range_test),
		cmocka_unit_test(null_arguments_and_inverted_ranges_are_bad_calls),
		cmocka_unit_test(the_name_is_the_basename_and_the_version_is_the_builds),
		cmocka_unit_test(usage_errors_exit_2_and_failures_1),
		cmocka_unit_test(help_lists_dash_h_unless_the_program_gives_it_another_meaning),
		cmocka_unit_test(output_paths_are_checked_and_dash_is_stdout),
		cmocka_unit_test(cpus_are_checked_against_the_affinity),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

/* SPDX-License-Identifier: MIT */
/* hmi/simrun's files: the script's run folder found, a log copied. */
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "simrun_internal.h"

static char dir[64];

static int setup(void **state)
{
	(void)state;
	snprintf(dir, sizeof(dir), "/tmp/aalr-simrun-world-XXXXXX");
	return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
	char cmd[128];

	(void)state;
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	return system(cmd) == 0 ? 0 : -1;
}

static void folder(const char *name)
{
	char path[200];

	snprintf(path, sizeof(path), "%s/%s", dir, name);
	assert_int_equal(mkdir(path, 0755), 0);
}

static void latest(const char *target)
{
	char path[200];

	snprintf(path, sizeof(path), "%s/latest", dir);
	(void)unlink(path);
	assert_int_equal(symlink(target, path), 0);
}

static void write_file(const char *path, const char *text, size_t n)
{
	int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);

	assert_true(fd >= 0);
	assert_int_equal(write(fd, text, n), (ssize_t)n);
	assert_int_equal(close(fd), 0);
}

static void latest_names_the_scripts_folder_while_it_runs(void **state)
{
	char out[256], want[256];

	(void)state;
	folder("20261217T040000Z-t.lua");
	folder("20261217T041000Z-t.lua");
	folder("20261217T041000Z-session");
	latest("20261217T040000Z-t.lua");
	assert_int_equal(simrun__run_dir(dir, "t.lua", out, sizeof(out)), 0);
	snprintf(want, sizeof(want), "%s/20261217T040000Z-t.lua", dir);
	assert_string_equal(out, want);
}

/* A script that failed at once: the supervisor had moved latest on to the
 * next session's folder before aalr sim read it. */
static void a_script_that_ended_before_we_looked_is_its_newest_folder(void **state)
{
	char out[256], want[256];

	(void)state;
	folder("20261217T040000Z-t.lua");
	folder("20261217T041000Z-t.lua");
	folder("20261217T041001Z-session");
	folder("20261217T042000Z-other-t.lua.x");
	latest("20261217T041001Z-session");
	assert_int_equal(simrun__run_dir(dir, "t.lua", out, sizeof(out)), 0);
	snprintf(want, sizeof(want), "%s/20261217T041000Z-t.lua", dir);
	assert_string_equal(out, want);
}

static void no_folder_of_the_script_is_enoent(void **state)
{
	char out[256] = "x";

	(void)state;
	folder("20261217T041001Z-session");
	latest("20261217T041001Z-session");
	assert_int_equal(simrun__run_dir(dir, "t.lua", out, sizeof(out)), -ENOENT);
	assert_string_equal(out, "");
	/* "-t.lua" alone is no folder of t.lua's: it lacks the UTC part */
	folder("-t.lua");
	assert_int_equal(simrun__run_dir(dir, "t.lua", out, sizeof(out)), -ENOENT);
	/* a path longer than @out */
	folder("20261217T040000Z-t.lua");
	assert_int_equal(simrun__run_dir(dir, "t.lua", out, 10), -ENAMETOOLONG);
	assert_string_equal(out, "");
}

/* Bytes, not lines: a log longer than the copy's buffer and without a final
 * newline arrives whole. */
static void a_log_is_copied_byte_for_byte(void **state)
{
	static char text[200000], back[200001];
	char from[128], to[128], err[256];
	FILE *f;
	size_t n;

	(void)state;
	for (size_t i = 0; i < sizeof(text); i++)
		text[i] = (char)('a' + i % 26);
	text[1000] = '\n';
	snprintf(from, sizeof(from), "%s/aalr-rt.log", dir);
	snprintf(to, sizeof(to), "%s/copy.log", dir);
	write_file(from, text, sizeof(text));
	write_file(to, "old and longer than nothing", 27);
	assert_int_equal(simrun__file_copy(from, to, err, sizeof(err)), 0);
	f = fopen(to, "r");
	assert_non_null(f);
	n = fread(back, 1, sizeof(back), f);
	fclose(f);
	assert_int_equal(n, sizeof(text));
	assert_memory_equal(back, text, sizeof(text));
}

static void a_copy_that_cannot_be_made_names_the_file(void **state)
{
	char from[128], to[160], err[256];

	(void)state;
	snprintf(from, sizeof(from), "%s/absent.log", dir);
	snprintf(to, sizeof(to), "%s/copy.log", dir);
	assert_int_equal(simrun__file_copy(from, to, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "absent.log: No such file or directory"));
	assert_int_equal(access(to, F_OK), -1);
	write_file(from, "x\n", 2);
	snprintf(to, sizeof(to), "%s/no-such-dir/copy.log", dir);
	assert_int_equal(simrun__file_copy(from, to, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "no-such-dir/copy.log: No such file or directory"));
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test_setup_teardown(latest_names_the_scripts_folder_while_it_runs, setup,
						teardown),
		cmocka_unit_test_setup_teardown(
			a_script_that_ended_before_we_looked_is_its_newest_folder, setup, teardown),
		cmocka_unit_test_setup_teardown(no_folder_of_the_script_is_enoent, setup, teardown),
		cmocka_unit_test_setup_teardown(a_log_is_copied_byte_for_byte, setup, teardown),
		cmocka_unit_test_setup_teardown(a_copy_that_cannot_be_made_names_the_file, setup,
						teardown),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

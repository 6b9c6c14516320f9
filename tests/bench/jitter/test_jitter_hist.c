/* SPDX-License-Identifier: MIT */
/* aalr-jitter's histogram files: cyclictest's --histfile format both ways,
 * so that both sides of a comparison go through the same statistics. */
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "jitter.h"

/* What rt-tests 2.4's cyclictest -h 8 --histfile writes for one thread. */
static const char cyclictest_file[] =
	"# /dev/cpu_dma_latency set to 0us\n"
	"# Histogram\n"
	"000000 000000\n"
	"000001 000000\n"
	"000002 000003\n"
	"000003 000090\n"
	"000004 000005\n"
	"000005 000000\n"
	"000006 000001\n"
	"000007 000000\n"
	"# Total: 000000099\n"
	"# Min Latencies: 00002\n"
	"# Avg Latencies: 00004\n"
	"# Max Latencies: 02309\n"
	"# Histogram Overflows: 00001\n"
	"# Histogram Overflow at cycle number:\n"
	"# Thread 0: 00041\n";

static char *temp_file(const char *text)
{
	static char path[64];
	int fd;

	snprintf(path, sizeof(path), "/tmp/test-jitter-XXXXXX");
	fd = mkstemp(path);
	assert_true(fd >= 0);
	if (text)
		assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
	close(fd);
	return path;
}

static void reads_a_cyclictest_histogram(void **state)
{
	uint64_t counts[8];
	struct aalr_rt_hist_snap s = {.bins = 8, .counts = counts};
	char *path = temp_file(cyclictest_file);
	double avg;

	(void)state;
	assert_int_equal(jx_read_histfile(path, &s, &avg), 0);
	unlink(path);
	assert_int_equal(s.samples, 100);
	assert_int_equal(s.overflow, 1);
	assert_int_equal(counts[3], 90);
	assert_int_equal(counts[6], 1);
	assert_int_equal(s.min_ns, 2000);
	assert_int_equal(s.max_ns, 2309000);
	assert_true(avg == 4.0);
	assert_int_equal(aalr_rt_hist_quantile_ns(&s, 0.5), 3000);
	assert_int_equal(aalr_rt_hist_quantile_ns(&s, 0.99), 6000);
	assert_int_equal(aalr_rt_hist_quantile_ns(&s, 0.999), 2309000);
}

static void what_it_writes_it_reads_back(void **state)
{
	uint64_t out[8] = {0, 4, 0, 7, 0, 0, 0, 2}, in[8];
	struct aalr_rt_hist_snap w = {.bins = 8, .counts = out, .overflow = 3, .samples = 16,
				      .min_ns = 1200, .max_ns = 45600, .sum_ns = 0};
	struct aalr_rt_hist_snap r = {.bins = 8, .counts = in};
	char *path = temp_file(NULL);
	FILE *f = fopen(path, "w");
	double avg;

	(void)state;
	assert_non_null(f);
	assert_int_equal(jx_write_histfile(f, &w, 6.6), 0);
	assert_int_equal(fclose(f), 0);
	assert_int_equal(jx_read_histfile(path, &r, &avg), 0);
	unlink(path);
	assert_memory_equal(in, out, sizeof(out));
	assert_int_equal(r.samples, 16);
	assert_int_equal(r.overflow, 3);
	assert_int_equal(r.min_ns, 1000); /* whole microseconds, as cyclictest */
	assert_int_equal(r.max_ns, 45000);
	assert_true(avg == 7.0);
}

static void a_file_without_totals_is_refused(void **state)
{
	uint64_t counts[8];
	struct aalr_rt_hist_snap s = {.bins = 8, .counts = counts};
	char *path = temp_file("000000 000001\n# Max Latencies: 00002\n");
	double avg;

	(void)state;
	assert_int_equal(jx_read_histfile(path, &s, &avg), -EINVAL);
	unlink(path);
	assert_int_equal(jx_read_histfile("/nonexistent/x", &s, &avg), -ENOENT);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(reads_a_cyclictest_histogram),
		cmocka_unit_test(what_it_writes_it_reads_back),
		cmocka_unit_test(a_file_without_totals_is_refused),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

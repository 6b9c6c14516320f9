/* SPDX-License-Identifier: MIT */
/*
 * In the VM: the heater's libgpiod backend against gpio-sim, a chip
 * labelled pinctrl-rp1 (the Pi 5's header) with 8 lines. gpio-sim shows
 * each line's value in sysfs (AALR_VM_GPIO_SYSFS/sim_gpioN/value): what the
 * output drives, or the pull (down) once the line is released.
 */
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>
#include <gpiod.h>

#include "heater.h"
#include "vm_test.h"

#define LINE 3

static int sim_value(unsigned line)
{
	char p[256], c = '?';
	int fd, v = -1;

	snprintf(p, sizeof(p), "%s/sim_gpio%u/value", vm_env("AALR_VM_GPIO_SYSFS", "/nonexistent"), line);
	fd = open(p, O_RDONLY);
	if (fd >= 0) {
		if (read(fd, &c, 1) == 1)
			v = c == '1' ? 1 : c == '0' ? 0 : -1;
		close(fd);
	}
	return v;
}

static struct heater_config gpio(const char *chip, unsigned line)
{
	return (struct heater_config){.backend = HEATER_GPIOD, .chip = chip, .line = line};
}

static void by_label_the_line_starts_low_and_follows(void **state)
{
	struct heater_config c = gpio("pinctrl-rp1", LINE);
	struct heater *h;
	char err[256];

	(void)state;
	assert_int_equal(sim_value(LINE), 0); /* the pull, before anyone drives it */
	assert_int_equal(heater_open(&h, &c, err, sizeof(err)), 0);
	assert_int_equal(sim_value(LINE), 0);
	assert_int_equal(heater_set(h, true), 0);
	assert_true(heater_is_on(h));
	assert_int_equal(sim_value(LINE), 1);
	assert_int_equal(sim_value(LINE + 1), 0); /* only that line */
	assert_int_equal(heater_set(h, false), 0);
	assert_int_equal(sim_value(LINE), 0);
	assert_int_equal(heater_set(h, true), 0);
	heater_close(h); /* drives low, then releases */
	assert_int_equal(sim_value(LINE), 0);
}

static void by_name_and_path_too_and_bad_ones_refused(void **state)
{
	struct heater_config c = gpio("gpiochip0", LINE);
	struct heater *h;
	char err[256];

	(void)state;
	assert_int_equal(heater_open(&h, &c, err, sizeof(err)), 0);
	assert_int_equal(heater_set(h, true), 0);
	assert_int_equal(sim_value(LINE), 1);
	heater_close(h);
	c = gpio("/dev/gpiochip0", LINE);
	assert_int_equal(heater_open(&h, &c, err, sizeof(err)), 0);
	heater_close(h);
	c = gpio("pinctrl-bcm2835", LINE);
	assert_int_equal(heater_open(&h, &c, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "pinctrl-bcm2835"));
	c = gpio("pinctrl-rp1", 8); /* the chip has lines 0..7 */
	assert_int_equal(heater_open(&h, &c, err, sizeof(err)), -EINVAL);
	assert_int_equal(sim_value(LINE), 0);
}

static void a_line_in_use_is_busy(void **state)
{
	struct heater_config c = gpio("pinctrl-rp1", LINE);
	struct heater *a, *b;
	char err[256];

	(void)state;
	assert_int_equal(heater_open(&a, &c, err, sizeof(err)), 0);
	assert_int_equal(heater_set(a, true), 0);
	assert_int_equal(heater_open(&b, &c, err, sizeof(err)), -EBUSY);
	assert_true(strlen(err) > 0);
	printf("# %s\n", err);
	assert_int_equal(sim_value(LINE), 1); /* the refused open changed nothing */
	/* what gpioinfo shows: an output used by "aalr-heater" */
	struct gpiod_chip *chip = gpiod_chip_open_by_label("pinctrl-rp1");
	struct gpiod_line *line;

	assert_non_null(chip);
	line = gpiod_chip_get_line(chip, LINE);
	assert_non_null(line);
	assert_true(gpiod_line_is_used(line));
	assert_int_equal(gpiod_line_direction(line), GPIOD_LINE_DIRECTION_OUTPUT);
	assert_string_equal(gpiod_line_consumer(line), "aalr-heater");
	gpiod_chip_close(chip);
	heater_close(a);
}

/* The wiring requirement, for real: a controller killed with the heater on
 * loses the line, and the pull takes it low. */
static void a_killed_process_releases_the_line_to_the_pull(void **state)
{
	int ready[2], status;
	char c = 0;
	pid_t pid;

	(void)state;
	assert_int_equal(pipe(ready), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		struct heater_config cc = gpio("pinctrl-rp1", LINE);
		struct heater *h;
		char err[256];

		if (heater_open(&h, &cc, err, sizeof(err)) != 0 || heater_set(h, true) != 0)
			_exit(1);
		if (write(ready[1], "r", 1) != 1)
			_exit(2);
		for (;;)
			pause();
	}
	close(ready[1]);
	assert_int_equal(read(ready[0], &c, 1), 1);
	assert_int_equal(sim_value(LINE), 1);
	assert_int_equal(kill(pid, SIGKILL), 0);
	assert_int_equal(waitpid(pid, &status, 0), pid);
	assert_true(WIFSIGNALED(status));
	for (double t0 = vm_now_s(); sim_value(LINE) != 0 && vm_now_s() - t0 < 5;)
		vm_sleep_ms(10);
	assert_int_equal(sim_value(LINE), 0);
	close(ready[0]);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(by_label_the_line_starts_low_and_follows),
		cmocka_unit_test(by_name_and_path_too_and_bad_ones_refused),
		cmocka_unit_test(a_line_in_use_is_busy),
		cmocka_unit_test(a_killed_process_releases_the_line_to_the_pull),
	};

	setvbuf(stdout, NULL, _IOLBF, 0);
	return cmocka_run_group_tests(tests, NULL, NULL);
}

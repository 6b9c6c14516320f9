/* SPDX-License-Identifier: MIT */
/* The heater: the file backend fully, libgpiod's error paths (this kernel
 * has no GPIO chip: line-busy runs only where one exists). */
#include <dirent.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "aalr_nomalloc.h"
#include "heater.h"

static void file_content(const char *path, char *buf, size_t len)
{
	int fd = open(path, O_RDONLY);
	ssize_t n;

	assert_true(fd >= 0);
	n = read(fd, buf, len - 1);
	close(fd);
	assert_true(n >= 0);
	buf[n] = '\0';
}

/* Does anyone hold a write lock on @path (the writer's liveness, heater.h)? */
static bool writer_lock_held(const char *path)
{
	struct flock fl = {.l_type = F_RDLCK, .l_whence = SEEK_SET};
	int fd = open(path, O_RDONLY | O_CLOEXEC);

	assert_true(fd >= 0);
	assert_int_equal(fcntl(fd, F_OFD_GETLK, &fl), 0);
	close(fd);
	return fl.l_type != F_UNLCK;
}

static void file_backend_starts_off_switches_and_ends_off(void **state)
{
	char path[] = "/tmp/heater-XXXXXX", buf[8];
	struct heater_config cfg = {.backend = HEATER_FILE, .path = path};
	struct heater *h;
	char err[128];
	int fd = mkstemp(path);

	(void)state;
	assert_int_equal(write(fd, "1\nstale", 7), 7); /* left on by someone */
	close(fd);
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), 0);
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "0\n"); /* off at once, and nothing stale after */
	assert_false(heater_is_on(h));
	assert_int_equal(heater_set(h, true), 0);
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "1\n");
	assert_true(heater_is_on(h));
	assert_int_equal(heater_set(h, false), 0);
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "0\n");
	assert_int_equal(heater_set(h, true), 0);
	heater_close(h); /* closing turns it off */
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "0\n");
	heater_close(NULL);
	unlink(path);
}

/* The RT thread switches the heater every cycle (time-proportioning). */
static void switching_never_allocates(void **state)
{
	char path[] = "/tmp/heater-XXXXXX", buf[8];
	struct heater_config cfg = {.backend = HEATER_FILE, .path = path};
	struct heater *h;
	char err[128];
	int fd = mkstemp(path), bad = 0;

	(void)state;
	close(fd);
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), 0);
	assert_int_equal(aalr_nomalloc_selftest(), 2);
	aalr_nomalloc_begin();
	for (int i = 0; i < 2000; i++)
		bad += heater_set(h, i % 3 == 0) != 0;
	assert_int_equal(aalr_nomalloc_end(), 0);
	assert_int_equal(bad, 0);
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "0\n"); /* 1999 % 3 != 0: the last command was off */
	heater_close(h);
	unlink(path);
}

static void file_backend_refuses_what_it_cannot_open(void **state)
{
	struct heater_config cfg = {.backend = HEATER_FILE, .path = "/nonexistent/dir/value"};
	struct heater *h = NULL;
	char err[128];

	(void)state;
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "/nonexistent/dir/value"));
	cfg.path = NULL;
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -EINVAL);
	cfg.backend = 7;
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -EINVAL);
	assert_null(h);
}

static bool any_gpio_chip(void)
{
	DIR *d = opendir("/dev");
	struct dirent *e;
	bool found = false;

	while (d && (e = readdir(d)))
		found |= strncmp(e->d_name, "gpiochip", 8) == 0;
	if (d)
		closedir(d);
	return found;
}

static void gpiod_backend_refuses_a_missing_chip_or_label(void **state)
{
	struct heater_config cfg = {.backend = HEATER_GPIOD, .chip = "gpiochip97", .line = 4};
	struct heater *h = NULL;
	char err[160];

	(void)state;
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "gpiochip97"));
	cfg.chip = "no-such-label";
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -ENOENT);
	assert_non_null(strstr(err, "gpiodetect"));
	cfg.chip = "/dev/gpiochip97";
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -ENOENT);
	cfg.chip = NULL;
	assert_int_equal(heater_open(&h, &cfg, err, sizeof(err)), -EINVAL);
	assert_null(h);
}

static void gpiod_backend_refuses_a_busy_line(void **state)
{
	struct heater_config cfg = {.backend = HEATER_GPIOD, .chip = "gpiochip0", .line = 0};
	struct heater *a = NULL, *b = NULL;
	char err[160];

	(void)state;
	if (!any_gpio_chip()) {
		skip(); /* no GPIO chip on this kernel (issue 7's VM has gpio-sim) */
		return;
	}
	assert_int_equal(heater_open(&a, &cfg, err, sizeof(err)), 0);
	assert_int_equal(heater_open(&b, &cfg, err, sizeof(err)), -EBUSY);
	assert_non_null(strstr(err, "another consumer"));
	heater_close(a);
}

/*
 * What heater.h warns about: the file keeps "1" after its writer is
 * SIGKILLed (no release, unlike a GPIO line), so the simulator reading it
 * must treat a dead writer as heater off itself: the writer's lock, held
 * while it lives, is gone once the kernel has buried it.
 */
static void file_backend_keeps_on_after_its_writer_is_killed(void **state)
{
	char path[] = "/tmp/heater-XXXXXX", buf[8] = "";
	struct heater_config cfg = {.backend = HEATER_FILE, .path = path};
	int fd = mkstemp(path), ready[2], status = 0;
	struct pollfd pfd;
	char c = 0;
	pid_t pid;
	int polled;

	(void)state;
	close(fd);
	assert_int_equal(pipe(ready), 0);
	pid = fork();
	assert_true(pid >= 0);
	if (pid == 0) {
		struct heater *h;
		char err[128];

		close(ready[0]);
		/* Bounded even if the test dies before it kills us. */
		prctl(PR_SET_PDEATHSIG, SIGKILL);
		alarm(60);
		if (heater_open(&h, &cfg, err, sizeof(err)) != 0 || heater_set(h, true) != 0)
			_exit(1);
		if (write(ready[1], "R", 1) != 1)
			_exit(1);
		for (;;)
			pause();
	}
	close(ready[1]);
	pfd = (struct pollfd){.fd = ready[0], .events = POLLIN};
	polled = poll(&pfd, 1, 30000);
	if (polled == 1 && read(ready[0], &c, 1) != 1)
		c = 0;
	bool held_alive = c == 'R' && writer_lock_held(path);
	/* Kill and reap before any assertion can return early. */
	kill(pid, SIGKILL);
	waitpid(pid, &status, 0);
	close(ready[0]);
	assert_int_equal(polled, 1);
	assert_int_equal(c, 'R'); /* the child switched it on */
	assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "1\n"); /* still "on": nobody released it */
	assert_true(held_alive);
	assert_false(writer_lock_held(path)); /* but its writer is gone */
	unlink(path);
}

/* Two controllers on one value file would fight over it, as two consumers
 * of one GPIO line would: the second is refused while the first lives. */
static void a_second_file_writer_is_refused_with_ebusy(void **state)
{
	char path[] = "/tmp/heater-XXXXXX", err[128] = "", buf[8];
	struct heater_config cfg = {.backend = HEATER_FILE, .path = path};
	struct heater *a = NULL, *b = NULL;
	int fd = mkstemp(path);

	(void)state;
	close(fd);
	assert_int_equal(heater_open(&a, &cfg, err, sizeof(err)), 0);
	assert_int_equal(heater_set(a, true), 0);
	assert_int_equal(heater_open(&b, &cfg, err, sizeof(err)), -EBUSY);
	assert_null(b);
	assert_non_null(strstr(err, "another writer holds it"));
	file_content(path, buf, sizeof(buf));
	assert_string_equal(buf, "1\n"); /* the refused open changed nothing */
	heater_close(a);
	assert_false(writer_lock_held(path));
	assert_int_equal(heater_open(&b, &cfg, err, sizeof(err)), 0);
	heater_close(b);
	unlink(path);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(file_backend_starts_off_switches_and_ends_off),
		cmocka_unit_test(file_backend_refuses_what_it_cannot_open),
		cmocka_unit_test(file_backend_keeps_on_after_its_writer_is_killed),
		cmocka_unit_test(a_second_file_writer_is_refused_with_ebusy),
		cmocka_unit_test(switching_never_allocates),
		cmocka_unit_test(gpiod_backend_refuses_a_missing_chip_or_label),
		cmocka_unit_test(gpiod_backend_refuses_a_busy_line),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}

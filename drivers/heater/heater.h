/* SPDX-License-Identifier: MIT */
/*
 * heater: the joint heater's switch (the L298N input), on a GPIO line
 * through libgpiod (Debian 12: the v1 API), or a value file for the
 * simulator. One small interface; libgpiod's -1/errno becomes -errno here.
 *
 * Wiring requirement: the line is requested as an output at 0, and when the
 * process dies the kernel releases it, so the board's pull-down must hold
 * the L298N input low: a crashed controller then leaves the heater off.
 *
 * The file backend has no such release: a writer killed by SIGKILL (or any
 * death that skips heater_close()) leaves "1\n" in the file for ever. So
 * the writer holds an open-file-description write lock on the whole file
 * (fcntl F_OFD_SETLK) from heater_open() on, which the kernel drops when
 * the writer dies, however it dies. A reader (aalr-sim's thermal plant)
 * counts the heater on only while "1" is in the file AND someone holds that
 * lock (F_OFD_GETLK on its own descriptor reports it), which is what the
 * pull-down does on the robot. The lock also makes a second writer of the
 * same file fail with -EBUSY, as a GPIO line held by another consumer does.
 *
 * heater_open()/heater_close() are [init]; heater_set() is [rt]: one
 * syscall (the GPIO value ioctl, or one pwrite).
 */
#ifndef HEATER_H
#define HEATER_H

#include <stdbool.h>
#include <stddef.h>

enum heater_backend {
	HEATER_GPIOD = 1,
	HEATER_FILE = 2,
};

struct heater_config {
	enum heater_backend backend;
	/* gpiod: the chip by path ("/dev/gpiochip0"), name ("gpiochip0") or
	 * label ("pinctrl-rp1", the Pi 5's header, whose chip number moved
	 * between kernel versions), and the line offset on it. */
	const char *chip;
	unsigned line;
	const char *consumer;    /* gpiod consumer name; "aalr-heater" if NULL */
	const char *path;        /* file: the value file ("0\n" / "1\n"), created */
};

struct heater;

/* Open and drive low. On success *@out is set; free with heater_close().
 * Returns 0 or -ENOENT (no such chip or file), -EINVAL (no such line or bad
 * configuration), -EBUSY (line used by another consumer, or the value file's
 * lock held by another writer), -EACCES or
 * another -errno, with a one-line reason in @err. */
int heater_open(struct heater **out, const struct heater_config *cfg, char *err,
		size_t errlen);

/* Switch the heater. 0 or -errno (then the state is unknown: treat as a
 * fault). [rt] */
int heater_set(struct heater *h, bool on);

/* What was last commanded successfully. [any] */
bool heater_is_on(const struct heater *h);

/* Drive low, release the line (or close the file). Accepts NULL. [init] */
void heater_close(struct heater *h);

#endif /* HEATER_H */

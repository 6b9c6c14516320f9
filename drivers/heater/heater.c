/* SPDX-License-Identifier: MIT */
/* The two backends behind heater.h. */
#include <errno.h>
#include <fcntl.h>
#include <gpiod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "aalr_err.h"
#include "heater.h"

struct heater {
	enum heater_backend backend;
	struct gpiod_chip *chip;
	struct gpiod_line *line;
	int fd;
	bool on;
};


/* libgpiod v1 reports -1 and errno: -errno from here on. */
static int gpiod_errno(void)
{
	return errno > 0 ? -errno : -EIO;
}

static struct gpiod_chip *open_chip(const char *chip)
{
	struct gpiod_chip *c;

	if (chip[0] == '/')
		return gpiod_chip_open(chip);
	c = gpiod_chip_open_by_name(chip);
	return c ? c : gpiod_chip_open_by_label(chip);
}

static int open_gpiod(struct heater *h, const struct heater_config *cfg, char *err, size_t len)
{
	const char *consumer = cfg->consumer ? cfg->consumer : "aalr-heater";
	int ret;

	if (!cfg->chip)
		return aalr_fail(err, len, -EINVAL, "heater: no GPIO chip given");
	errno = 0;
	h->chip = open_chip(cfg->chip);
	if (!h->chip) {
		ret = gpiod_errno();
		return aalr_fail(err, len, ret == -EINVAL ? -ENOENT : ret,
			    "heater: no GPIO chip '%s' (path, name or label; gpiodetect lists them)",
			    cfg->chip);
	}
	h->line = gpiod_chip_get_line(h->chip, cfg->line);
	if (!h->line) {
		ret = aalr_fail(err, len, -EINVAL, "heater: chip '%s' has no line %u", cfg->chip,
			   cfg->line);
		goto err_close;
	}
	if (gpiod_line_request_output(h->line, consumer, 0) < 0) {
		ret = gpiod_errno();
		aalr_fail(err, len, ret, "heater: line %u of '%s': %s%s", cfg->line, cfg->chip,
		     strerror(-ret), ret == -EBUSY ? " (another consumer has it: gpioinfo)" : "");
		goto err_close;
	}
	return 0;
err_close:
	gpiod_chip_close(h->chip);
	h->chip = NULL;
	return ret;
}

static int write_file(int fd, bool on)
{
	/* One syscall, always the whole content at offset 0. */
	return pwrite(fd, on ? "1\n" : "0\n", 2, 0) == 2 ? 0 : (errno ? -errno : -EIO);
}

/* The writer's lock (heater.h): whole file, on the open file description,
 * so it goes with the last close of this fd or with the process. */
static int lock_file(int fd, const char *path, char *err, size_t len)
{
	struct flock fl = {.l_type = F_WRLCK, .l_whence = SEEK_SET};

	if (fcntl(fd, F_OFD_SETLK, &fl) == 0)
		return 0;
	if (errno == EAGAIN || errno == EACCES)
		return aalr_fail(err, len, -EBUSY, "heater: %s: another writer holds it", path);
	return aalr_fail(err, len, -errno, "heater: %s: lock: %s", path, strerror(errno));
}

static int open_file(struct heater *h, const struct heater_config *cfg, char *err, size_t len)
{
	int ret;

	h->fd = open(cfg->path, O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
	if (h->fd < 0)
		return aalr_fail(err, len, -errno, "heater: %s: %s", cfg->path, strerror(errno));
	ret = lock_file(h->fd, cfg->path, err, len);
	if (ret == 0)
		ret = write_file(h->fd, false);
	if (ret == 0 && ftruncate(h->fd, 2) != 0)
		ret = -errno;
	if (ret < 0) {
		close(h->fd);
		h->fd = -1;
	}
	return ret;
}

int heater_open(struct heater **out, const struct heater_config *cfg, char *err, size_t len)
{
	struct heater *h;
	int ret;

	if (!out || !cfg)
		return aalr_fail(err, len, -EINVAL, "heater: NULL argument");
	h = calloc(1, sizeof(*h));
	if (!h)
		return aalr_fail(err, len, -ENOMEM, "out of memory");
	h->backend = cfg->backend;
	h->fd = -1;
	if (cfg->backend == HEATER_GPIOD) {
		ret = open_gpiod(h, cfg, err, len);
	} else if (cfg->backend == HEATER_FILE && cfg->path) {
		ret = open_file(h, cfg, err, len);
	} else {
		ret = aalr_fail(err, len, -EINVAL, "heater: backend must be gpiod (chip, line) or file (path)");
	}
	if (ret < 0) {
		free(h);
		return ret;
	}
	*out = h;
	return 0;
}

int heater_set(struct heater *h, bool on)
{
	int ret;

	if (h->backend == HEATER_GPIOD)
		ret = gpiod_line_set_value(h->line, on) < 0 ? gpiod_errno() : 0;
	else
		ret = write_file(h->fd, on);
	if (ret == 0)
		h->on = on;
	return ret;
}

bool heater_is_on(const struct heater *h)
{
	return h->on;
}

void heater_close(struct heater *h)
{
	if (!h)
		return;
	(void)heater_set(h, false);
	if (h->backend == HEATER_GPIOD) {
		gpiod_line_release(h->line);
		gpiod_chip_close(h->chip);
	} else {
		close(h->fd);
	}
	free(h);
}

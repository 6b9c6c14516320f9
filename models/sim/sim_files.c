/* SPDX-License-Identifier: MIT */
/* The robot's file interfaces as the plant sees them: the heater value file it
 * reads, the DS18B20 files it writes; see sim.h. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sim.h"

/* How often (in polls) a value file is checked for having been replaced. */
#define REOPEN_CHECK_POLLS 100u

void sim_heater_in_init(struct sim_heater_in *h)
{
	memset(h, 0, sizeof(*h));
	h->fd = -1;
}

void sim_heater_in_close(struct sim_heater_in *h)
{
	if (h->fd >= 0)
		close(h->fd);
	h->fd = -1;
}

static int reopen(struct sim_heater_in *h, const char *path)
{
	struct stat st;

	h->fd = open(path, O_RDONLY | O_CLOEXEC);
	if (h->fd < 0)
		return -errno;
	if (fstat(h->fd, &st) == 0) {
		h->dev = st.st_dev;
		h->ino = st.st_ino;
	}
	return 0;
}

/* A writer that removed and recreated the file writes to another inode. */
static bool replaced(const struct sim_heater_in *h, const char *path)
{
	struct stat st;

	return stat(path, &st) != 0 || st.st_dev != h->dev || st.st_ino != h->ino;
}

/* Whoever holds the writer's lock (heater.h): F_OFD_GETLK reports a lock
 * that conflicts with the read lock we ask about, i.e. any write lock. */
static bool lock_held(int fd)
{
	struct flock fl = {.l_type = F_RDLCK, .l_whence = SEEK_SET};

	return fcntl(fd, F_OFD_GETLK, &fl) == 0 && fl.l_type != F_UNLCK;
}

int sim_heater_poll(struct sim_heater_in *h, const char *path, bool *on, bool *writer_alive)
{
	char b[4];
	ssize_t n;
	int ret;

	*on = *writer_alive = false;
	if (h->fd >= 0 && ++h->polls % REOPEN_CHECK_POLLS == 0 && replaced(h, path))
		sim_heater_in_close(h);
	if (h->fd < 0 && (ret = reopen(h, path)) != 0)
		return ret;
	n = pread(h->fd, b, sizeof(b), 0);
	if (n < 0) {
		ret = -errno;
		sim_heater_in_close(h);
		return ret;
	}
	*writer_alive = lock_held(h->fd);
	/* Empty: the writer has just created it (heater_open writes "0\n" next). */
	if (n == 0)
		return 0;
	if ((n == 1 || (n == 2 && b[1] == '\n')) && (b[0] == '0' || b[0] == '1'))
		*on = b[0] == '1' && *writer_alive;
	else
		h->bad_values++;
	return 0;
}

/* Dallas/Maxim CRC-8 (x^8 + x^5 + x^4 + 1, reflected), as the DS18B20 and
 * w1 compute it. */
static uint8_t crc8(const uint8_t *p, size_t n)
{
	uint8_t crc = 0;

	for (size_t i = 0; i < n; i++) {
		uint8_t b = p[i];

		for (int k = 0; k < 8; k++) {
			bool mix = (crc ^ b) & 1;

			crc >>= 1;
			if (mix)
				crc ^= 0x8C;
			b >>= 1;
		}
	}
	return crc;
}

static int16_t raw_of(double temp_c)
{
	return (int16_t)lround(temp_c * 16.0);
}

int32_t sim_w1_mC(double temp_c)
{
	/* w1_therm: (s16)raw * 1000 / 16, C's division (toward zero). */
	return (int32_t)raw_of(temp_c) * 1000 / 16;
}

int sim_w1_format(char *buf, size_t len, double temp_c, bool crc_bad)
{
	uint8_t sp[9];
	int16_t raw;
	int n;

	if (!(temp_c >= -55 && temp_c <= 125))
		return -ERANGE;
	raw = raw_of(temp_c);
	/* 12-bit conversion: TH 0x4b, TL 0x46, config 0x7f, then the reserved
	 * bytes a real part shows (ff, 0x10 minus the fraction, 10). */
	sp[0] = (uint8_t)(raw & 0xff);
	sp[1] = (uint8_t)((uint16_t)raw >> 8);
	sp[2] = 0x4b;
	sp[3] = 0x46;
	sp[4] = 0x7f;
	sp[5] = 0xff;
	sp[6] = (uint8_t)(0x10 - (raw & 0x0f));
	sp[7] = 0x10;
	sp[8] = crc8(sp, 8);
	if (crc_bad)
		sp[8] ^= 0x01; /* what a corrupted read gives: w1 computes another CRC */
	n = snprintf(buf, len,
		     "%02x %02x %02x %02x %02x %02x %02x %02x %02x : crc=%02x %s\n"
		     "%02x %02x %02x %02x %02x %02x %02x %02x %02x t=%d\n",
		     sp[0], sp[1], sp[2], sp[3], sp[4], sp[5], sp[6], sp[7], sp[8],
		     crc_bad ? crc8(sp, 8) : sp[8], crc_bad ? "NO" : "YES",
		     sp[0], sp[1], sp[2], sp[3], sp[4], sp[5], sp[6], sp[7], sp[8],
		     sim_w1_mC(temp_c));
	if (n < 0 || (size_t)n >= len)
		return -ENOSPC;
	return n;
}

int sim_w1_write(const struct sim_zone_config *zc, double temp_c, bool crc_bad)
{
	char text[160], tmp[SIM_PATH_SIZE + 8];
	int n, fd, ret = 0;

	if (zc->temperature_file) {
		if (!(temp_c >= -55 && temp_c <= 125))
			return -ERANGE;
		n = snprintf(text, sizeof(text), "%d\n", sim_w1_mC(temp_c));
	} else {
		n = sim_w1_format(text, sizeof(text), temp_c, crc_bad);
		if (n < 0)
			return n;
	}
	snprintf(tmp, sizeof(tmp), "%s.tmp", zc->sensor_path);
	fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (fd < 0)
		return -errno;
	if (write(fd, text, (size_t)n) != n)
		ret = errno ? -errno : -EIO;
	if (close(fd) != 0 && ret == 0)
		ret = -errno;
	if (ret == 0 && rename(tmp, zc->sensor_path) != 0)
		ret = -errno;
	if (ret != 0)
		unlink(tmp);
	return ret;
}

int sim_w1_hang(const struct sim_zone_config *zc)
{
	char tmp[SIM_PATH_SIZE + 8];

	snprintf(tmp, sizeof(tmp), "%s.tmp", zc->sensor_path);
	unlink(tmp);
	if (mkfifo(tmp, 0644) != 0)
		return -errno;
	if (rename(tmp, zc->sensor_path) != 0) {
		int ret = -errno;

		unlink(tmp);
		return ret;
	}
	return 0;
}

void sim_w1_release(const struct sim_zone_config *zc)
{
	/* A reader blocked in open() is let through by a writer's open; with
	 * none there this fails with ENXIO, which is as good. */
	int fd = open(zc->sensor_path, O_WRONLY | O_NONBLOCK | O_CLOEXEC);

	if (fd >= 0)
		close(fd);
}

/* SPDX-License-Identifier: MIT */
/*
 * The serial link. Real adapters go through libserialport (discovery by USB
 * id, open, 8N1, baud); pseudo-terminals through termios. Either way the
 * result is a non-blocking descriptor that the RT path drives itself with
 * ppoll/read/write and absolute deadlines. libserialport's sp_return codes
 * become -errno here, once.
 */
#include <errno.h>
#include <fcntl.h>
#include <libserialport.h>
#include <limits.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "aalr_err.h"
#include "dxl.h"
#include "aalr_cli.h"
#include "aalr_tty.h"
#include "aalr_time.h"

struct dxl_link {
	int fd;
	struct sp_port *port; /* NULL for a pty */
	uint32_t baud;
	bool lost;            /* the device went away (unplugged, or the pty's other end closed) */
	/* the configuration, kept for dxl_link_reopen() */
	struct dxl_link_config cfg;
	char cfg_path[PATH_MAX];
	char cfg_serial[64];
};


/* libserialport's result as -errno. */
static int sp_errno(enum sp_return r)
{
	switch (r) {
	case SP_OK:
		return 0;
	case SP_ERR_ARG:
		return -EINVAL;
	case SP_ERR_MEM:
		return -ENOMEM;
	case SP_ERR_SUPP:
		return -ENOTSUP;
	default: {
		int e = sp_last_error_code();

		return e > 0 ? -e : -EIO;
	}
	}
}

static void copy_str(char *dst, size_t cap, const char *src)
{
	size_t n = src ? strnlen(src, cap - 1) : 0;

	memcpy(dst, src ? src : "", n);
	dst[n] = '\0';
}

int dxl_link_list(struct dxl_port_desc *ports, size_t max)
{
	struct sp_port **list;
	size_t n = 0;
	int ret = sp_errno(sp_list_ports(&list));

	if (ret < 0)
		return ret;
	for (size_t i = 0; list[i] && n < max; i++, n++) {
		struct dxl_port_desc *d = &ports[n];
		int vid = 0, pid = 0;

		memset(d, 0, sizeof(*d));
		copy_str(d->name, sizeof(d->name), sp_get_port_name(list[i]));
		if (sp_get_port_transport(list[i]) == SP_TRANSPORT_USB) {
			sp_get_port_usb_vid_pid(list[i], &vid, &pid);
			copy_str(d->serial, sizeof(d->serial), sp_get_port_usb_serial(list[i]));
			copy_str(d->description, sizeof(d->description),
				 sp_get_port_usb_product(list[i]));
		}
		if (!d->description[0])
			copy_str(d->description, sizeof(d->description),
				 sp_get_port_description(list[i]));
		d->vid = (uint16_t)vid;
		d->pid = (uint16_t)pid;
	}
	sp_free_port_list(list);
	return (int)n;
}

/* The USB adapter with @vid:@pid (and @serial if given) among the ports. */
static int find_usb(const struct dxl_link_config *cfg, char *path, size_t cap, char *err,
		    size_t errlen)
{
	struct dxl_port_desc ports[32];
	uint16_t vid = cfg->vid ? cfg->vid : DXL_U2D2_VID;
	uint16_t pid = cfg->vid ? cfg->pid : DXL_U2D2_PID;
	int n = dxl_link_list(ports, 32);

	if (n < 0)
		return aalr_fail(err, errlen, n, "cannot list serial ports: %s", strerror(-n));
	for (int i = 0; i < n; i++) {
		if (ports[i].vid != vid || ports[i].pid != pid)
			continue;
		if (cfg->serial && strcmp(cfg->serial, ports[i].serial) != 0)
			continue;
		if (strlen(ports[i].name) >= cap)
			return aalr_fail(err, errlen, -ENAMETOOLONG, "%s: path longer than %zu",
					 ports[i].name, cap - 1);
		copy_str(path, cap, ports[i].name);
		return 0;
	}
	return aalr_fail(err, errlen, -ENODEV,
		    "no USB serial adapter %04x:%04x%s%s among %d port(s); plug in the U2D2 "
		    "or give the port's path",
		    vid, pid, cfg->serial ? " with serial " : "", cfg->serial ? cfg->serial : "", n);
}

int dxl_link_find(const struct dxl_link_config *cfg, char *path, size_t cap, char *err,
		  size_t errlen)
{
	if (!cfg || !path || !cap)
		return aalr_fail(err, errlen, -EINVAL, "dxl_link_find: NULL argument");
	if (!cfg->path)
		return find_usb(cfg, path, cap, err, errlen);
	if (strlen(cfg->path) >= cap)
		return aalr_fail(err, errlen, -ENAMETOOLONG, "%s: path longer than %zu", cfg->path,
				 cap - 1);
	copy_str(path, cap, cfg->path);
	return aalr_fail(err, errlen, 0, "%s", "");
}

static int open_pty(struct dxl_link *l, const char *path, uint32_t baud, char *err,
		    size_t errlen)
{
	int ret;

	l->fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
	if (l->fd < 0)
		return aalr_fail(err, errlen, -errno, "open %s: %s", path, strerror(errno));
	ret = aalr_tty_raw(l->fd);
	if (ret == -ENOTTY) {
		aalr_fail(err, errlen, ret, "%s is not a terminal: %s", path, strerror(-ret));
		goto err_close;
	}
	if (ret < 0) {
		aalr_fail(err, errlen, ret, "raw mode on %s: %s", path, strerror(-ret));
		goto err_close;
	}
	/* A pty carries bytes at memory speed whatever the rate; set it anyway
	 * so that the configuration reads back as asked. */
	ret = aalr_tty_set_baud(l->fd, baud);
	if (ret < 0) {
		aalr_fail(err, errlen, ret, "baud %u on %s: %s", baud, path, strerror(-ret));
		goto err_close;
	}
	return 0;
err_close:
	close(l->fd);
	l->fd = -1;
	return ret;
}

static int open_serial(struct dxl_link *l, const char *path, uint32_t baud, char *err,
		       size_t errlen)
{
	int ret = sp_errno(sp_get_port_by_name(path, &l->port));

	if (ret < 0)
		return aalr_fail(err, errlen, ret, "%s is not a serial port libserialport knows: %s",
			    path, strerror(-ret));
	ret = sp_errno(sp_open(l->port, SP_MODE_READ_WRITE));
	if (ret < 0) {
		aalr_fail(err, errlen, ret, "open %s: %s%s", path, strerror(-ret),
		     ret == -EACCES ? " (add the user to group dialout)" : "");
		goto err_free;
	}
	if ((ret = sp_errno(sp_set_baudrate(l->port, (int)baud))) < 0 ||
	    (ret = sp_errno(sp_set_bits(l->port, 8))) < 0 ||
	    (ret = sp_errno(sp_set_parity(l->port, SP_PARITY_NONE))) < 0 ||
	    (ret = sp_errno(sp_set_stopbits(l->port, 1))) < 0 ||
	    (ret = sp_errno(sp_set_flowcontrol(l->port, SP_FLOWCONTROL_NONE))) < 0 ||
	    (ret = sp_errno(sp_get_port_handle(l->port, &l->fd))) < 0) {
		aalr_fail(err, errlen, ret, "configure %s for %u 8N1: %s", path, baud, strerror(-ret));
		goto err_close;
	}
	/* The RT path waits with ppoll: reads must never block. */
	fcntl(l->fd, F_SETFL, fcntl(l->fd, F_GETFL) | O_NONBLOCK);
	return 0;
err_close:
	sp_close(l->port);
err_free:
	sp_free_port(l->port);
	l->port = NULL;
	return ret;
}

/* The FTDI driver holds short packets up to latency_timer ms. */
static void check_latency_timer(const struct dxl_link_config *cfg, struct dxl_link_info *info)
{
	const char *tty = strrchr(info->path, '/');
	char sys[192], buf[16] = "";
	FILE *f;

	info->latency_timer_ms = -1;
	snprintf(sys, sizeof(sys), "/sys/bus/usb-serial/devices/%s/latency_timer",
		 tty ? tty + 1 : info->path);
	f = fopen(sys, "r");
	if (!f)
		return;
	if (fgets(buf, sizeof(buf), f)) {
		int64_t ms;

		/* Whole and in the driver's range, or unknown (-1): a garbled
		 * sysfs value is not taken for a number. */
		buf[strcspn(buf, "\n")] = '\0';
		if (aalr_cli_parse_i64("latency_timer", buf, 0, 255, &ms, NULL, 0) == 0)
			info->latency_timer_ms = (int)ms;
	}
	fclose(f);
	if (info->latency_timer_ms <= 1)
		return;
	if (cfg->set_latency_timer && (f = fopen(sys, "w"))) {
		fputs("1\n", f);
		if (fclose(f) == 0) {
			info->latency_timer_ms = 1;
			return;
		}
	}
	snprintf(info->warning, sizeof(info->warning),
		 "%s: FTDI latency_timer is %d ms, so each reply can wait that long; set it to 1 "
		 "(udev rule ATTR{latency_timer}=\"1\", or allow setting it)",
		 info->path, info->latency_timer_ms);
}

/* Find (when by USB id) and open the port of l->cfg into @l. */
static int open_into(struct dxl_link *l, struct dxl_link_info *info, char *err, size_t errlen)
{
	const struct dxl_link_config *cfg = &l->cfg;
	char found[128], resolved[PATH_MAX];
	const char *path = cfg->path;
	int ret;

	memset(info, 0, sizeof(*info));
	l->fd = -1;
	l->port = NULL;
	if (!path) {
		ret = find_usb(cfg, found, sizeof(found), err, errlen);
		if (ret < 0)
			return ret;
		path = found;
	}
	if (!realpath(path, resolved))
		return aalr_fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
	copy_str(info->path, sizeof(info->path), resolved);
	info->pty = strncmp(resolved, "/dev/pts/", 9) == 0;
	ret = info->pty ? open_pty(l, resolved, cfg->baud, err, errlen)
			: open_serial(l, resolved, cfg->baud, err, errlen);
	if (ret < 0)
		return ret;
	copy_str(info->description, sizeof(info->description),
		 info->pty ? "pseudo-terminal" : sp_get_port_description(l->port));
	if (info->pty)
		info->latency_timer_ms = -1;
	else
		check_latency_timer(cfg, info);
	tcflush(l->fd, TCIOFLUSH);
	l->lost = false;
	return 0;
}

int dxl_link_open(struct dxl_link **out, const struct dxl_link_config *cfg,
		  struct dxl_link_info *info, char *err, size_t errlen)
{
	struct dxl_link_info local;
	struct dxl_link *l;
	int ret;

	if (!info)
		info = &local;
	memset(info, 0, sizeof(*info));
	if (!out || !cfg)
		return aalr_fail(err, errlen, -EINVAL, "dxl_link_open: NULL argument");
	if (dxl_baud_code(cfg->baud) < 0)
		return aalr_fail(err, errlen, -EINVAL,
			    "baud %u is not a DYNAMIXEL rate (9600, 57600, 115200, 1M, 2M, 3M, "
			    "4M, 4.5M)", cfg->baud);
	if ((cfg->path && strlen(cfg->path) >= PATH_MAX) || (cfg->serial && strlen(cfg->serial) >= 64))
		return aalr_fail(err, errlen, -EINVAL, "dxl_link_open: path or serial too long");
	l = calloc(1, sizeof(*l));
	if (!l)
		return aalr_fail(err, errlen, -ENOMEM, "out of memory");
	l->cfg = *cfg;
	if (cfg->path) {
		strcpy(l->cfg_path, cfg->path);
		l->cfg.path = l->cfg_path;
	}
	if (cfg->serial) {
		strcpy(l->cfg_serial, cfg->serial);
		l->cfg.serial = l->cfg_serial;
	}
	l->baud = cfg->baud;
	ret = open_into(l, info, err, errlen);
	if (ret < 0) {
		free(l);
		return ret;
	}
	*out = l;
	return 0;
}

static void close_port(struct dxl_link *l)
{
	if (l->port) {
		sp_close(l->port);
		sp_free_port(l->port);
		l->port = NULL;
	} else if (l->fd >= 0) {
		close(l->fd);
	}
	l->fd = -1;
}

bool dxl_link_lost(const struct dxl_link *l)
{
	return l->lost;
}

int dxl_link_reopen(struct dxl_link *l, struct dxl_link_info *info, char *err, size_t errlen)
{
	struct dxl_link_info local;
	int ret;

	close_port(l);
	l->lost = true; /* until the open below succeeds */
	ret = open_into(l, info ? info : &local, err, errlen);
	if (ret < 0)
		l->lost = true;
	return ret;
}

void dxl_link_close(struct dxl_link *l)
{
	if (!l)
		return;
	close_port(l);
	free(l);
}

uint32_t dxl_link_baud(const struct dxl_link *l)
{
	return l->baud;
}

int64_t dxl_link_byte_ns(const struct dxl_link *l)
{
	return (10ll * 1000000000ll + l->baud - 1) / l->baud;
}

/*
 * The device went away: a USB adapter unplugged hangs its tty up (poll says
 * POLLHUP, write EIO), and a pty whose other end closed does the same.
 * Counted once as lost; every call then answers -ENODEV until reopened.
 */
static int lost(struct dxl_link *l)
{
	l->lost = true;
	return -ENODEV;
}

static bool gone_errno(int e)
{
	return e == EIO || e == ENODEV || e == ENXIO;
}

/* Wait for @events until @deadline_ns: 1 ready, 0 deadline passed, -errno. */
static int wait_fd(struct dxl_link *l, short events, int64_t deadline_ns)
{
	struct pollfd p = {.fd = l->fd, .events = events};

	for (;;) {
		int64_t left = deadline_ns - aalr_mono_ns();
		struct timespec ts;
		int r;

		if (left <= 0)
			return 0;
		ts.tv_sec = (time_t)(left / 1000000000);
		ts.tv_nsec = (long)(left % 1000000000);
		r = ppoll(&p, 1, &ts, NULL);
		if (r > 0 && (p.revents & POLLHUP))
			return lost(l);
		if (r > 0)
			return (p.revents & (POLLERR | POLLNVAL)) ? -EIO : 1;
		if (r == 0)
			return 0;
		if (errno != EINTR)
			return -errno;
	}
}

int dxl_link_write(struct dxl_link *l, const uint8_t *buf, size_t n, int64_t deadline_ns)
{
	size_t done = 0;

	if (l->lost)
		return -ENODEV;
	while (done < n) {
		ssize_t w = write(l->fd, buf + done, n - done);

		if (w > 0) {
			done += (size_t)w;
			continue;
		}
		if (w < 0 && gone_errno(errno))
			return lost(l);
		if (w < 0 && errno != EAGAIN && errno != EINTR)
			return -errno;
		w = wait_fd(l, POLLOUT, deadline_ns);
		if (w < 0)
			return (int)w;
		if (w == 0)
			return -ETIMEDOUT;
	}
	return 0;
}

int dxl_link_read(struct dxl_link *l, uint8_t *buf, size_t cap, int64_t deadline_ns)
{
	if (l->lost)
		return -ENODEV;
	for (;;) {
		ssize_t r = read(l->fd, buf, cap);
		int w;

		if (r > 0)
			return (int)r;
		if (r < 0 && gone_errno(errno))
			return lost(l);
		if (r < 0 && errno != EAGAIN && errno != EINTR)
			return -errno;
		/* r == 0 on a tty with VMIN 0 means no data yet (or a hang-up,
		 * which the poll below reports). */
		w = wait_fd(l, POLLIN, deadline_ns);
		if (w < 0)
			return w;
		if (w == 0)
			return -ETIMEDOUT;
	}
}

int dxl_link_discard_input(struct dxl_link *l)
{
	if (l->lost)
		return -ENODEV;
	if (tcflush(l->fd, TCIFLUSH) == 0)
		return 0;
	return gone_errno(errno) ? lost(l) : -errno;
}

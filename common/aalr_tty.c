/* SPDX-License-Identifier: MIT */
/* Raw mode and pseudo-terminals through termios (the rate is in aalr_tty_baud.c). */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include "aalr_tty.h"

int aalr_tty_raw(int fd)
{
	struct termios t;

	if (tcgetattr(fd, &t) < 0)
		return -errno;
	cfmakeraw(&t);
	t.c_cflag |= CLOCAL | CREAD;
	t.c_cc[VMIN] = 0;
	t.c_cc[VTIME] = 0;
	return tcsetattr(fd, TCSANOW, &t) < 0 ? -errno : 0;
}

int aalr_tty_open_pty(char *slave, size_t len)
{
	int fd = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
	const char *name;
	int flags, ret;

	if (fd < 0)
		return -errno;
	if (grantpt(fd) < 0 || unlockpt(fd) < 0 || !(name = ptsname(fd)))
		goto err_errno;
	if ((size_t)snprintf(slave, len, "%s", name) >= len) {
		ret = -ENAMETOOLONG;
		goto err_close;
	}
	/* Raw on the master too: the slave's opener may never set a mode. */
	ret = aalr_tty_raw(fd);
	if (ret < 0)
		goto err_close;
	flags = fcntl(fd, F_GETFL);
	if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0)
		goto err_errno;
	return fd;
err_errno:
	ret = -errno;
err_close:
	close(fd);
	return ret;
}

/* SPDX-License-Identifier: MIT */
/* Arbitrary line rates (4.5 Mbps has no B constant) through termios2. */
#include <asm/termbits.h>
#include <errno.h>
#include <sys/ioctl.h>

#include "dxl_internal.h"

int _dxl_tty_set_baud(int fd, uint32_t baud)
{
	struct termios2 t;

	if (ioctl(fd, TCGETS2, &t) < 0)
		return -errno;
	t.c_cflag &= ~(tcflag_t)CBAUD;
	t.c_cflag |= BOTHER;
	t.c_ispeed = baud;
	t.c_ospeed = baud;
	return ioctl(fd, TCSETS2, &t) < 0 ? -errno : 0;
}

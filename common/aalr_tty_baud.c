/* SPDX-License-Identifier: MIT */
/* Arbitrary line rates through termios2. Its own file: <asm/termbits.h> and
 * <termios.h> define the same names and cannot meet in one unit. */
#include <asm/termbits.h>
#include <errno.h>
#include <sys/ioctl.h>

#include "aalr_tty.h"

int aalr_tty_set_baud(int fd, uint32_t baud)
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

int aalr_tty_get_baud(int fd, uint32_t *baud)
{
	struct termios2 t;

	if (ioctl(fd, TCGETS2, &t) < 0)
		return -errno;
	*baud = t.c_ospeed;
	return 0;
}

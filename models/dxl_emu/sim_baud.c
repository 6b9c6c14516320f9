/* SPDX-License-Identifier: MIT */
/* The rate the driver set on the pty (the master sees the slave's termios).
 * Its own file: <asm/termbits.h> and <termios.h> cannot meet. */
#include <asm/termbits.h>
#include <stdint.h>
#include <sys/ioctl.h>

uint32_t sim_pty_baud(int master_fd);

uint32_t sim_pty_baud(int master_fd)
{
	struct termios2 t;

	return ioctl(master_fd, TCGETS2, &t) == 0 ? t.c_ospeed : 0;
}

/* SPDX-License-Identifier: MIT */
/*
 * Terminal line helpers shared by the DYNAMIXEL link (drivers/dxl) and the
 * servo simulator (models/dxl_emu): raw mode, any line rate through termios2
 * (4.5 Mbps has no B constant), and a pseudo-terminal pair for the simulator.
 *
 * Every call returns 0 (or a descriptor) or -errno and never prints. [init]
 */
#ifndef AALR_TTY_H
#define AALR_TTY_H

#include <stddef.h>
#include <stdint.h>

/* Raw 8N1, receiver on, modem lines ignored, reads return at once
 * (VMIN = VTIME = 0). 0, -ENOTTY (not a terminal) or -errno. */
int aalr_tty_raw(int fd);

/* Set @fd's line rate to @baud, any rate (termios2 BOTHER). 0 or -errno. */
int aalr_tty_set_baud(int fd, uint32_t baud);

/* The line rate @fd is set to into *@baud. A pty master reports the rate
 * its slave side was given (both ends share one termios). 0 or -errno. */
int aalr_tty_get_baud(int fd, uint32_t *baud);

/*
 * A new pseudo-terminal: returns the master's descriptor (non-blocking,
 * close-on-exec, raw) and writes the slave's path into @slave (@len bytes;
 * -ENAMETOOLONG when it does not fit), or -errno. Close with close(2).
 */
int aalr_tty_open_pty(char *slave, size_t len);

#endif /* AALR_TTY_H */

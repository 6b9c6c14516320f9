/* SPDX-License-Identifier: MIT */
/* For drivers/dxl's own files only. */
#ifndef DXL_INTERNAL_H
#define DXL_INTERNAL_H

#include <stdint.h>

/* Set @fd's line rate to @baud, any rate (termios2 BOTHER). 0 or -errno.
 * In its own file: <asm/termbits.h> and <termios.h> cannot meet. */
int _dxl_tty_set_baud(int fd, uint32_t baud);

#endif /* DXL_INTERNAL_H */

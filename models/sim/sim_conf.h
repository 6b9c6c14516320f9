/* SPDX-License-Identifier: MIT */
/* aalr-sim's own: its struct sim_config from the INI file's (common/conf), so the
 * plant library does not know the file format. For sim_main.c only. */
#ifndef SIM_CONF_H
#define SIM_CONF_H

#include <stddef.h>

#include "aalr_conf.h"
#include "sim.h"

/*
 * Fill @out from @c, loaded from @file: the arms in [arm.N] order (servo
 * ID, direction, zero offset), the zones in [zone.N] order (value file,
 * sensor path; each must be backend = file and sensor = ds18b20), the bus's
 * baud, [sim] (initial and ambient temperature, medium, body, wire pacing,
 * latency timer, state dir, link); the rest at sim_config_default's. A
 * bus.port other than sim.link is refused (the controller would open a
 * line nobody serves). 0, or -EINVAL with "FILE: section.key: reason" in
 * @err. [init]
 */
int sim_conf_fill(struct sim_config *out, const struct aalr_conf *c, const char *file, char *err,
		  size_t errlen);

#endif /* SIM_CONF_H */

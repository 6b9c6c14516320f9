/* SPDX-License-Identifier: MIT */
/*
 * `aalr` ctl commands. aalr_ctl_main() is called by hmi/aalr's dispatcher with
 * argv[0] the command's name (e.g. "status"); it follows common/aalr_cli.h (usage
 * errors: one line, exit 2; failures: exit 1). Returns the exit code. [init]
 */
#ifndef AALR_CTL_H
#define AALR_CTL_H

int aalr_ctl_main(int argc, char **argv);

#endif

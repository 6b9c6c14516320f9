/* SPDX-License-Identifier: MIT */
/*
 * `aalr` plot commands. aalr_plot_main() is called by hmi/aalr's dispatcher with
 * argv[0] the command's name (e.g. "status"); it follows common/aalr_cli.h (usage
 * errors: one line, exit 2; failures: exit 1). Returns the exit code. [init]
 */
#ifndef AALR_PLOT_H
#define AALR_PLOT_H

int aalr_plot_main(int argc, char **argv);

#endif

/* SPDX-License-Identifier: MIT */
/* Placeholder until the module lands: refuses, so nothing pretends to work. */
#include <stdio.h>

#include "aalr_cli.h"
#include "aalr_plot.h"

int aalr_plot_main(int argc, char **argv)
{
	(void)argc;
	fprintf(stderr, "%s: %s: not built yet\n", aalr_cli_name(), argv[0]);
	return 1;
}

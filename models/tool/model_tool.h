/* SPDX-License-Identifier: MIT */
/* aalr-model: its commands (model_main.c: heat, stiffness; model_swim.c: sweep, point,
 * force) and their shared argument parsing (model_args.c). */
#ifndef MODEL_TOOL_H
#define MODEL_TOOL_H

#include <stdbool.h>

/* A number in [lo, hi] for --@opt, or a message on stderr and false. */
bool model_number(const char *opt, const char *s, double lo, double hi, double *out);

int model_cmd_sweep(int argc, char **argv);
int model_cmd_point(int argc, char **argv);
int model_cmd_force(int argc, char **argv);

#endif /* MODEL_TOOL_H */

/* SPDX-License-Identifier: MIT */
/* aalr-model: its commands (model_heat.c: heat, also the program aalr-heat;
 * model_main.c: stiffness; model_swim.c: sweep, point, force) and their
 * shared argument parsing (model_args.c). */
#ifndef MODEL_TOOL_H
#define MODEL_TOOL_H

#include <stdbool.h>

/* A number in [lo, hi] for --@opt, or the one-line usage error on stderr
 * (aalr_cli_usage) and false. */
bool model_number(const char *opt, const char *s, double lo, double hi, double *out);

/* Each command's main: argv[0] is the command's name; the exit code.
 * @own_program: run as aalr-heat (its own --help), not aalr-model heat. */
int model_cmd_heat(int argc, char **argv, bool own_program);
int model_cmd_sweep(int argc, char **argv);
int model_cmd_point(int argc, char **argv);
int model_cmd_force(int argc, char **argv);

#endif /* MODEL_TOOL_H */

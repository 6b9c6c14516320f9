/* SPDX-License-Identifier: MIT */
/*
 * aalr-heat: the name scripts and make demo know for aalr-model heat, kept
 * as a program that runs exactly that command (model_heat.c), so the two
 * cannot drift apart.
 */
#include "aalr_cli.h"
#include "model_tool.h"

int main(int argc, char **argv)
{
	aalr_cli_begin(argv[0]);
	return model_cmd_heat(argc, argv, true);
}

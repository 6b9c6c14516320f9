/* SPDX-License-Identifier: MIT */
/* aalr-conf-reference: docs/config.md, written from common/conf's key table. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aalr_cli.h"
#include "aalr_conf.h"

static const struct aalr_cli_doc doc = {
	.summary = "the configuration reference (Markdown) from the loader's own key table",
	.usage = "[-o FILE]",
	.options =
	"  -o, --output FILE     write to FILE (default: stdout, also '-')\n"
	"  -h, --help            this help\n"
	"      --version         the build's version\n",
	.example = "  build/bin/aalr-conf-reference -o docs/config.md\n",
	.notes =
	"Every key with its unit, default, accepted values and meaning. A key of the table\n"
	"without a line of meaning (common/conf/conf_ref.c) is refused, and nothing written.\n"
	"Exit status: 0 written, 1 refused or not written, 2 usage.\n",
};

int main(int argc, char **argv)
{
	static const struct option lo[] = {
		{"output", required_argument, NULL, 'o'},
		{"help", no_argument, NULL, 'h'},
		{"version", no_argument, NULL, 'V'},
		{NULL, 0, NULL, 0},
	};
	const char *out = "-";
	char err[256], *text = NULL;
	size_t len = 0;
	FILE *mem, *f;
	int ch, ret;

	aalr_cli_begin(argv[0]);
	opterr = 0;
	while ((ch = getopt_long(argc, argv, "ho:", lo, NULL)) != -1) {
		switch (ch) {
		case 'o': out = optarg; break;
		case 'h': return aalr_cli_help(&doc);
		case 'V': return aalr_cli_version();
		default: return aalr_cli_bad_option(argv[optind - 1]);
		}
	}
	if (optind < argc)
		return aalr_cli_bad_operand(argv[optind]);
	/* Whole or not at all: a refused table leaves the old file as it was. */
	mem = open_memstream(&text, &len);
	if (!mem)
		return aalr_cli_fail("out of memory");
	ret = aalr_conf_print_reference(mem, err, sizeof(err));
	if (fclose(mem) != 0 && ret == 0)
		ret = aalr_cli_fail("out of memory");
	else if (ret)
		ret = aalr_cli_fail("%s", err);
	else if (aalr_cli_open_out("--output", out, &f, err, sizeof(err)) != 0)
		ret = aalr_cli_usage("%s", err);
	else if (fwrite(text, 1, len, f) != len || aalr_cli_close_out(f) != 0)
		ret = aalr_cli_fail("%s: write failed", out);
	free(text);
	return ret;
}

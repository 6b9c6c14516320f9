/* SPDX-License-Identifier: MIT */
/*
 * Strict numbers for command lines: the whole text is the number (no
 * leading blanks, no trailing characters, not empty), and it lies in
 * [lo, hi]; anything else is a usage error whose one-line reason names the
 * flag, in the form the tools print and exit 2 with:
 *
 *	--baud nonsense: want an integer in [9600, 4500000]
 *
 * Integers are decimal, or hexadecimal after 0x (no octal: "010" is ten).
 * Doubles are what strtod reads; NaN and Inf fail the range test (so they
 * are refused unless a bound is infinite). On any error *out is untouched.
 * Codes: 0; -EINVAL (not a number of that kind, a NULL argument, lo > hi);
 * -ERANGE (a number outside [lo, hi], or beyond the type). [init]
 */
#ifndef AALR_CLI_H
#define AALR_CLI_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

int aalr_cli_parse_double(const char *flag, const char *text, double lo, double hi,
			  double *out, char *err, size_t errlen);
int aalr_cli_parse_u64(const char *flag, const char *text, uint64_t lo, uint64_t hi,
		       uint64_t *out, char *err, size_t errlen);
int aalr_cli_parse_i64(const char *flag, const char *text, int64_t lo, int64_t hi,
		       int64_t *out, char *err, size_t errlen);

/*
 * The rest of the convention every program follows (README, "Command
 * lines"), written once here:
 *
 *	int main(int argc, char **argv)
 *	{
 *		aalr_cli_begin(argv[0]);      // name = basename, stdout line-buffered
 *		...
 *		case 'H': return aalr_cli_help(&doc);    // stdout, 0
 *		case 'V': return aalr_cli_version();     // stdout, 0
 *		...
 *		if (aalr_cli_parse_u64("--cycles", optarg, 1, 1000000, &n, err, sizeof(err)))
 *			return aalr_cli_usage("%s", err);   // one line on stderr, 2
 *
 * Usage errors are found before any work and before any output file is
 * opened (so a refused command line creates nothing); an output path is
 * then opened with aalr_cli_open_out() before the work starts.
 */

/* What --help prints: "NAME: SUMMARY", a blank line, "Usage: NAME USAGE",
 * the options (each with its unit and default), then the example(s) and
 * any notes. Fields other than summary may be NULL. Text fields are printed
 * as they are (end lines with \n; indent option lines by two spaces). */
struct aalr_cli_doc {
	const char *summary; /* one line: what the program is, no trailing newline */
	const char *usage;   /* after the name, e.g. "[OPTIONS] FILE" (no newline) */
	const char *options; /* "  -x, --long N   what (unit; default D)\n" lines */
	const char *example; /* "  NAME --flag 3\n" lines */
	const char *notes;   /* free text: outputs, exit codes */
	bool no_short_help;  /* -h means something else here (aalr-jitter: the
			      * histogram, as in cyclictest): only --help is listed */
};

/* Call first in main(): remembers basename(@argv0) as the name errors are
 * prefixed with, and makes stdout line-buffered so a pipe sees each line
 * (each record) when it is written. */
void aalr_cli_begin(const char *argv0);

/* The program's name (basename of argv[0]; "aalr" before aalr_cli_begin). */
const char *aalr_cli_name(void);

/* The build's version: git describe of the tree built, or the CMake project
 * version when the tree is not a git checkout. */
const char *aalr_cli_version_text(void);

/* Print the help of @doc to stdout; returns 0 (the exit code). */
int aalr_cli_help(const struct aalr_cli_doc *doc);

/* Print "NAME VERSION" to stdout; returns 0 (the exit code). */
int aalr_cli_version(void);

/* A usage error: "NAME: MESSAGE" on one line of stderr; returns 2 (the exit
 * code). The message names the flag and what it accepts. */
int aalr_cli_usage(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* A runtime failure: "NAME: MESSAGE" on stderr; returns 1 (the exit code). */
int aalr_cli_fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* A warning: "NAME: warning: MESSAGE" on stderr. */
void aalr_cli_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/* The usual catch-all of getopt_long: "unknown option" / "missing value" /
 * "unexpected argument" in the one-line form, naming the argument; returns
 * 2. @arg is argv[optind - 1] for an option error, the stray word for an
 * operand. */
int aalr_cli_bad_option(const char *arg);
int aalr_cli_bad_operand(const char *arg);

/* Open @path for writing before the work starts: "-" is stdout (not to be
 * closed), anything else is created/truncated. On failure *out is NULL and
 * the reason names the flag and the path ("--json /x/y.json: No such file or
 * directory"); -errno. [init] */
int aalr_cli_open_out(const char *flag, const char *path, FILE **out, char *err, size_t errlen);

/* Flush and close a file of aalr_cli_open_out() (stdout is flushed, not
 * closed); 0, or -errno when a write or the close failed (a full disk is
 * an error, not a silent short file). NULL is 0. */
int aalr_cli_close_out(FILE *f);

/* CPU @cpu (of --cpu/--cpus) is one this process may run on: 0, or
 * -EINVAL with the reason naming the flag and the CPUs there are
 * ("--cpu 9: no such CPU (this process may use 0-1)"). [init] */
int aalr_cli_check_cpu(const char *flag, long cpu, char *err, size_t errlen);

/* Progress on long work: a line on stderr rewritten in place, only when
 * stderr is a terminal (otherwise nothing is printed, and the call costs
 * an isatty() once). aalr_cli_progress_end() clears the line. */
bool aalr_cli_progress_on(void);
void aalr_cli_progress(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
void aalr_cli_progress_end(void);

#endif /* AALR_CLI_H */

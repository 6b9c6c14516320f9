# common: the few helpers every layer may use: the one-line error convention
# (aalr_err.h), CLOCK_MONOTONIC in ns (aalr_time.h), the CPU's spin and
# prefetch hints (aalr_cpu.h), terminal lines and ptys (aalr_tty.h), strict
# command-line numbers (aalr_cli.h). Depends on nothing of ours.
add_library(aalr_common STATIC aalr_err.c aalr_tty.c aalr_tty_baud.c aalr_cli.c)
target_include_directories(aalr_common PUBLIC .)

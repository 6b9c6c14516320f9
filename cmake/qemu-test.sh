#!/bin/sh
# ctest's emulator in the arm64 cross tree (CMakeLists.txt sets it):
#
#	qemu-test.sh SKIPLIST PROGRAM ARGS...         PROGRAM under $AALR_EMU (qemu-user)
#	qemu-test.sh SKIPLIST --native NAME CMD...     CMD as it is (an sh test), as NAME
#
# A program (or NAME) listed in SKIPLIST ("NAME reason", # comments) is not run: the
# test prints the reason and exits 77, which its SKIP_RETURN_CODE makes a skip.
set -u
list=$1
shift
if [ "$1" = "--native" ]; then
	name=$2
	shift 2
	native=1
else
	name=$(basename "$1")
	native=0
fi
reason=$(awk -v n="$name" '$1 == n { $1 = ""; sub(/^ +/, ""); print; exit }' "$list")
if [ -n "$reason" ]; then
	echo "SKIP under qemu-user: $name: $reason (tests/arm64-skip.txt)"
	exit 77
fi
[ "$native" -eq 1 ] && exec "$@"
# shellcheck disable=SC2086
exec ${AALR_EMU:?ctest sets AALR_EMU in a cross tree} "$@"

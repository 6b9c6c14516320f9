#!/bin/sh
# check_reference.sh PROGRAM FILE: FILE (docs/config.md) is exactly what PROGRAM
# (aalr-conf-reference) writes; otherwise the difference and how to update it, exit 1.
set -u
prog=$1
doc=$2
tmp=$(mktemp "${TMPDIR:-/tmp}/conf_reference.XXXXXX") || exit 1
trap 'rm -f "$tmp"' EXIT
# shellcheck disable=SC2086
${AALR_EMU:-} "$prog" -o "$tmp" || { echo "conf_reference: $prog failed"; exit 1; }
if ! diff -u "$doc" "$tmp"; then
	echo "conf_reference: $doc is not what the key table says: run make config-reference" \
	     "(build/bin/aalr-conf-reference -o docs/config.md) and commit it"
	exit 1
fi
echo "conf_reference: $doc matches the key table ($(grep -c '^| `' "$doc") keys)"

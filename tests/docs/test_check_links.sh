#!/bin/sh
# check_links.sh itself: on tests/docs/broken.md it must report exactly the
# problems of broken.expected (each bad kind once, none of the good links)
# and exit 1.
#
#	test_check_links.sh ROOT
set -u
here=$(dirname "$0")
out=$(sh "$here/check_links.sh" "$1" tests/docs/broken.md)
rc=$?
if [ "$rc" -ne 1 ]; then
	echo "FAIL: check_links.sh exited $rc on broken.md, want 1"
	exit 1
fi
if [ "$out" != "$(cat "$here/broken.expected")" ]; then
	echo "FAIL: check_links.sh on broken.md said:"
	echo "$out"
	echo "want:"
	cat "$here/broken.expected"
	exit 1
fi
echo "check_links.sh reports every bad reference of broken.md and exits 1"

#!/bin/sh
# Piped, aalr-swimbench's step lines arrive while the protocol is still
# running (issue 13: "fully buffered when piped": nothing came before exit):
#
#	swimbench_piped.sh AALR-SWIMBENCH
#
# The reader takes the first two lines from a pipe and then stops the
# bench with SIGTERM. Line-buffered, the bench is still in the protocol
# (several seconds of work) and dies of the signal; fully buffered, the
# lines come only with its exit, status 0. No timing threshold: the wait
# for the lines is only bounded.
set -u
bench=$1
dir=$(mktemp -d)
pid=
cleanup() {
	[ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null
	rm -rf "$dir"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
mkfifo "$dir/pipe"
${AALR_EMU:-} "$bench" --repeat 1 >"$dir/pipe" 2>"$dir/err" </dev/null &
pid=$!
exec 3<"$dir/pipe"
timeout -k 5 120 head -n 2 <&3 >"$dir/lines"
kill -TERM "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
rc=$?
pid=
exec 3<&-
fails=0
if [ "$rc" -ne 143 ]; then
	echo "FAIL: the bench exited $rc before its first lines were read (want 143, killed in the protocol)"
	fails=1
fi
head -n 1 "$dir/lines" | grep -q '^coupled model' ||
	{ echo "FAIL: first line '$(head -n 1 "$dir/lines")'"; fails=1; }
sed -n 2p "$dir/lines" | grep -q 'ns per step' ||
	{ echo "FAIL: second line '$(sed -n 2p "$dir/lines")'"; fails=1; }
[ "$fails" -eq 0 ] || exit 1
echo "aalr-swimbench: the step lines arrived through a pipe while the protocol ran"

#!/bin/sh
# SPDX-License-Identifier: MIT
#
# log_jitter.sh: does aalr-supervisor's run logging move the RT wake latency?
# (issue 15's benchmark: p99.9 unchanged within the noise band)
#
#   bench/jitter/log_jitter.sh [-D SECONDS] [-r ROUNDS] [-i US] [-a CPU] [BUILD]
#
# A private stack on a copy of config/sim.ini (its own directory, segment
# names and socket; aalr-rt on CPU 0 at -i's period, the lease long enough
# that the rounds without a supervisor do not fault it) runs throughout.
# Rounds alternate: aalr-jitter's bare task (-i, -a CPU, FIFO 80) alone
# ("off"), then the same with aalr-supervisor started beside it, draining
# the telemetry ring into its run folder at the loop's rate ("on"), stopped
# after the round. The noise band is the spread of the "off" rounds against
# each other (max / min of their p99 and p99.9); the verdict compares the
# medians, on / off, with that band. Needs root (SCHED_FIFO) and the build's
# aalr-sim, aalr-rt, aalr-supervisor and aalr-jitter; jq reads the JSON.
# Exit 0 within the band, 3 outside it, 1 the stack did not run, 2 usage.
set -u

D=10
ROUNDS=4
I=2000
CPU=1
usage() {
	echo "usage: log_jitter.sh [-D SECONDS] [-r ROUNDS] [-i US] [-a CPU] [BUILD]" >&2
	exit 2
}
num() { case $2 in '' | *[!0-9]*) echo "log_jitter.sh: $1 $2: want a whole number" >&2; exit 2 ;; esac; }
while getopts D:r:i:a:h opt; do
	case $opt in
	D) num -D "$OPTARG"; D=$OPTARG ;;
	r) num -r "$OPTARG"; ROUNDS=$OPTARG ;;
	i) num -i "$OPTARG"; I=$OPTARG ;;
	a) num -a "$OPTARG"; CPU=$OPTARG ;;
	*) usage ;;
	esac
done
shift $((OPTIND - 1))
[ $# -le 1 ] || usage
[ "$ROUNDS" -ge 2 ] || { echo "log_jitter.sh: -r $ROUNDS: want 2 or more (the band needs two)" >&2; exit 2; }
BUILD=${1:-build}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BIN=$BUILD/bin
for p in aalr-sim aalr-rt aalr-supervisor aalr-jitter; do
	[ -x "$BIN/$p" ] || { echo "log_jitter.sh: no $BIN/$p (build first)" >&2; exit 2; }
done
command -v jq >/dev/null || { echo "log_jitter.sh: needs jq" >&2; exit 2; }

T=$(mktemp -d /tmp/aalr-logjit-XXXXXX) || exit 1
TAG=$(basename "$T" | cut -d- -f3)
SHM=/aalr-logjit-$TAG
SIM_PID= RT_PID= SUP_PID=

stop() { # PID: SIGTERM, then SIGKILL after 10 s
	[ -n "$1" ] || return 0
	kill -TERM "$1" 2>/dev/null
	n=0
	while kill -0 "$1" 2>/dev/null && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
	kill -KILL "$1" 2>/dev/null
	wait "$1" 2>/dev/null
}
cleanup() {
	stop "$SUP_PID"; stop "$RT_PID"; stop "$SIM_PID"
	rm -f "/dev/shm$SHM" "/dev/shm$SHM-sim"
	rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# await FILE PATTERN PID: the child's own ready line within 20 s
await() {
	n=0
	while ! grep -q "$2" "$1" 2>/dev/null; do
		kill -0 "$3" 2>/dev/null || return 1
		[ $n -lt 200 ] || return 1
		sleep 0.1
		n=$((n + 1))
	done
}

# The private copy: every path under $T, segments of our own.
sed -e "s|/tmp/aalr-sim|$T/sim|g" \
	-e "s|^name = /aalr\b.*|name = $SHM|" \
	-e "s|^truth_shm = .*|truth_shm = $SHM-sim|" \
	-e "s|^runs_dir = .*|runs_dir = $T/runs|" \
	-e "s|^period_us = .*|period_us = $I|" \
	-e "s|^cpu = .*|cpu = 0|" \
	-e "s|^timeout_ms = .*|timeout_ms = 60000|" \
	"$SRC/config/sim.ini" >"$T/sim.ini"
mkdir -p "$T/runs" "$T/sim"

"$BIN/aalr-sim" --config "$T/sim.ini" --truth-shm "$SHM-sim" --priority 70 >"$T/sim.out" 2>&1 &
SIM_PID=$!
await "$T/sim.out" " servo(s) on " $SIM_PID || { echo "log_jitter.sh: aalr-sim did not start:" >&2; cat "$T/sim.out" >&2; exit 1; }
"$BIN/aalr-rt" --config "$T/sim.ini" >"$T/rt.out" 2>&1 &
RT_PID=$!
await "$T/rt.out" "aalr-rt: running" $RT_PID || { echo "log_jitter.sh: aalr-rt did not start:" >&2; cat "$T/rt.out" >&2; exit 1; }
echo "log_jitter.sh: stack up in $T (aalr-rt at $I us on CPU 0); $ROUNDS rounds of $D s each way on CPU $CPU"

row() { # KIND ROUND FILE
	jq -r --arg k "$1" --arg r "$2" '.runs[0] | "\($k) \($r) \(."p99_us") \(."p99.9_us") \(.max_us) \(.overruns)"' "$3"
}
: >"$T/rows"
r=1
while [ $r -le "$ROUNDS" ]; do
	"$BIN/aalr-jitter" -i "$I" -a "$CPU" -p 80 -D "$D" --json "$T/off-$r.json" >/dev/null 2>"$T/jit.err" ||
		{ echo "log_jitter.sh: aalr-jitter failed:" >&2; cat "$T/jit.err" >&2; exit 1; }
	row off $r "$T/off-$r.json" >>"$T/rows"
	"$BIN/aalr-supervisor" --config "$T/sim.ini" --name logjit >"$T/sup.out" 2>&1 &
	SUP_PID=$!
	await "$T/sup.out" "aalr-supervisor: ready" $SUP_PID || { echo "log_jitter.sh: aalr-supervisor did not start:" >&2; cat "$T/sup.out" >&2; exit 1; }
	"$BIN/aalr-jitter" -i "$I" -a "$CPU" -p 80 -D "$D" --json "$T/on-$r.json" >/dev/null 2>"$T/jit.err" ||
		{ echo "log_jitter.sh: aalr-jitter failed:" >&2; cat "$T/jit.err" >&2; exit 1; }
	stop "$SUP_PID"
	SUP_PID=
	row on $r "$T/on-$r.json" >>"$T/rows"
	tail -n 2 "$T/rows" | sed 's/^/  /'
	r=$((r + 1))
done
LOGGED=$(cat "$T"/runs/*/telemetry.csv 2>/dev/null | grep -vc '^seq,')

awk -v logged="$LOGGED" -v i="$I" '
function med(a, n,   k, j, t) { for (k = 1; k <= n; k++) for (j = k + 1; j <= n; j++) if (a[j] < a[k]) { t = a[k]; a[k] = a[j]; a[j] = t }
	return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2 }
{ if ($1 == "off") { no++; o99[no] = $3; o999[no] = $4; omax[no] = $5 } else { nn++; n99[nn] = $3; n999[nn] = $4; nmax[nn] = $5 } }
END {
	lo99 = hi99 = o99[1]; lo999 = hi999 = o999[1]
	for (k = 2; k <= no; k++) { if (o99[k] < lo99) lo99 = o99[k]; if (o99[k] > hi99) hi99 = o99[k]
		if (o999[k] < lo999) lo999 = o999[k]; if (o999[k] > hi999) hi999 = o999[k] }
	b99 = hi99 / lo99; b999 = hi999 / lo999
	m = med(o99, no); n = med(n99, nn); p = med(o999, no); q = med(n999, nn); x = med(omax, no); y = med(nmax, nn)
	printf "\nmedians over %d rounds   without   with supervisor   difference   ratio   noise band (off vs off)\n", no
	printf "  p99 wake (us)        %8.1f   %8.1f          %+8.1f     %5.2f   %5.2f\n", m, n, n - m, n / m, b99
	printf "  p99.9 wake (us)      %8.1f   %8.1f          %+8.1f     %5.2f   %5.2f\n", p, q, q - p, q / p, b999
	printf "  max wake (us)        %8.1f   %8.1f          %+8.1f\n", x, y, y - x
	printf "  the supervisor logged %d telemetry rows (%.0f s of the loop at %d us)\n", logged, logged * i / 1e6, i
	ok = q / p <= b999 && p / q <= b999
	printf "%s: p99.9 with the supervisor logging is %.2fx without it, the off rounds spread %.2fx\n", ok ? "WITHIN THE BAND" : "OUTSIDE THE BAND", q / p, b999
	exit ok ? 0 : 3
}' "$T/rows"

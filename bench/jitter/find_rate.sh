#!/bin/sh
# The fastest loop the bus carries: per baud, aalr-jitter --workload servo-sim
# at shorter and shorter periods, each run's replies missed counted; the
# table, then per baud the highest rate with no reply missed (and with
# under 1 % missed, since a loaded machine rarely shows zero).
#
#	bench/jitter/find_rate.sh [-D SECONDS] [-m split|blocking] [BUILD] [BAUD...]
#
# BUILD defaults to build, BAUD to 1000000 4000000 4500000; -D is each run's
# duration (default 3); -m the bus mode (default: the config's). The
# controller gets a servo timeout of 500 ms and tolerates overruns here, so
# that missed replies are counted instead of latching a fault; a baud's
# stepping ends after two periods in a row with half the replies or more
# missed, or a run that fails.
set -u
dur=3
mode=
while getopts D:m:h opt; do
	case $opt in
	D) dur=$OPTARG ;;
	m) mode="--bus-mode $OPTARG" ;;
	*) sed -n '2,16s/^# \{0,1\}//p' "$0"; exit 2 ;;
	esac
done
shift $((OPTIND - 1))
build=${1:-build}
[ $# -gt 0 ] && shift
bauds=${*:-1000000 4000000 4500000}
jit=$build/bin/aalr-jitter
[ -x "$jit" ] || { echo "find_rate.sh: $jit: not built" >&2; exit 2; }
periods="5000 4000 3000 2500 2000 1750 1500 1250 1000 800 600 500"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

# field NAME FILE: the servo-sim run's numeric field NAME from the JSON.
field() {
	sed -n "s/.*\"impl\": \"servo-sim\".*\"$1\": \([-0-9.a-z]*\).*/\1/p" "$2" | head -n 1
}

printf '%-8s %-9s %-7s %-9s %-8s %-8s %-8s %-8s %-9s %-9s %s\n' baud period_us rate_hz cycles missed missed_% B/cycle wire_us budget_us step_p99 fault
for baud in $bauds; do
	best0=none best1=none bad=0
	for p in $periods; do
		# shellcheck disable=SC2086
		"$jit" --workload servo-sim -i "$p" -D "$dur" $mode --set bus.baud="$baud" \
			--set bus.servo_timeout_ms=500 --set rt.overrun_fault_count=1000 \
			--set lease.timeout_ms=2000 --json "$tmp/j.json" >"$tmp/out" 2>"$tmp/err"
		rc=$?
		if [ ! -s "$tmp/j.json" ] || [ -z "$(field cycles "$tmp/j.json")" ]; then
			printf '%-8s %-9s run failed (exit %s): %s\n' "$baud" "$p" "$rc" "$(tail -n 1 "$tmp/err")"
			break
		fi
		cyc=$(field cycles "$tmp/j.json")
		miss=$(field missed_replies "$tmp/j.json")
		n=$(field servos "$tmp/j.json")
		bpc=$(field bytes_per_cycle "$tmp/j.json")
		wire=$(field wire_us_per_cycle "$tmp/j.json")
		s99=$(field step_p99_us "$tmp/j.json")
		budget=$(field budget_us_per_cycle "$tmp/j.json")
		fault=$(sed -n 's/.*"fault": {"code": "\([a-z-]*\)".*/\1/p' "$tmp/j.json" | head -n 1)
		pct=$(awk -v m="$miss" -v c="$cyc" -v n="$n" 'BEGIN { printf "%.2f", (c > 0 && n > 0) ? 100 * m / (c * n) : 100 }')
		rate=$((1000000 / p))
		printf '%-8s %-9s %-7s %-9s %-8s %-8s %-8s %-8s %-9s %-9s %s\n' "$baud" "$p" "$rate" "$cyc" "$miss" "$pct" "$bpc" "$wire" "$budget" "$s99" "$fault"
		if [ "$fault" = none ] && [ "$miss" = 0 ]; then best0=$rate; fi
		if [ "$fault" = none ] && awk -v x="$pct" 'BEGIN { exit !(x < 1) }'; then best1=$rate; fi
		if awk -v x="$pct" 'BEGIN { exit !(x >= 50) }' || [ "$fault" != none ]; then
			bad=$((bad + 1))
			[ "$bad" -ge 2 ] && break
		else
			bad=0
		fi
	done
	echo "$baud bit/s: highest rate with no reply missed: $best0 Hz; with under 1 % missed: $best1 Hz"
done

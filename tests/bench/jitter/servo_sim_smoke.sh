#!/bin/sh
# aalr-jitter --workload servo-sim, short: exit 0, the report's fields there
# (text and JSON), and nothing left behind: no aalr-sim on its private
# directory, no segment, no directory. Correctness only, no timing: the
# overrides make the controller tolerate a loaded CI machine (servo timeout,
# reply margin, overruns, lease; as test_aalr_rt has them), since a fault is
# an exit 1 by design.
#
#	servo_sim_smoke.sh AALR_JITTER
set -u
prog=$1
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT INT TERM
fail() {
	echo "FAIL: $*"
	echo "--- report:"; cat "$out/report"
	echo "--- stderr:"; cat "$out/err"
	exit 1
}

# The robot's own config has no plant to drive: refused, exit 2, before anything.
src=$(cd "$(dirname "$0")/../../.." && pwd)
${AALR_EMU:-} "$prog" --workload servo-sim --config "$src/config/aalr.ini" >"$out/report" 2>"$out/err"
rc=$?
[ "$rc" -eq 2 ] || fail "--config aalr.ini: exit $rc, want 2"
grep -q "^aalr-jitter: --config .*aalr.ini: bus.usb finds a USB adapter" "$out/err" ||
	fail "--config aalr.ini: not the reason wanted"

timeout -k 10 100 ${AALR_EMU:-} "$prog" --workload servo-sim -D 2 --allow-degraded \
	--set bus.servo_timeout_ms=1000 --set bus.margin_us=20000 --set rt.overrun_fault_count=1000 \
	--set lease.timeout_ms=2000 --json "$out/j.json" >"$out/report" 2>"$out/err"
rc=$?
[ "$rc" -eq 0 ] || fail "exit $rc, want 0"

for line in '^aalr  *round 1 ' '^servo-sim  *round 1 .*step p50/p99/max' \
	'servo-sim: split bus at 4000000 bit/s' 'B/cycle on the wire' 'replies missed [0-9]' \
	'telemetry [0-9]* records drained' 'telemetry push + setpoint pop p50/p99' \
	'controller state rowing, no fault' '^servo-sim medians over [0-9]* of [0-9]* rounds'; do
	grep -q "$line" "$out/report" || fail "report: no line matching '$line'"
done
for key in '"workload": "servo-sim"' '"impl": "servo-sim"' '"impl": "aalr"' '"step_p99_us": ' \
	'"overruns": ' '"steal_ms": ' '"p99.9_us": ' '"bus_mode": "split"' '"baud": 4000000' \
	'"bytes_per_cycle": [0-9]' '"physical_bytes_per_cycle": 136' '"missed_replies": ' \
	'"ring_pair_p99_ns": ' '"telemetry_records": [1-9]' '"fault": {"code": "none"'; do
	grep -q "$key" "$out/j.json" || fail "json: no '$key'"
done

# What it made is gone (its names are in the JSON).
dir=$(sed -n 's/^  "private_dir": "\(.*\)",$/\1/p' "$out/j.json")
shm=$(sed -n 's/^  "shm": "\/\(.*\)",$/\1/p' "$out/j.json")
truth=$(sed -n 's/^  "truth_shm": "\/\(.*\)",$/\1/p' "$out/j.json")
case "$dir" in /tmp/aalr-jitter-??????) ;; *) fail "json: private_dir '$dir'" ;; esac
[ -n "$shm" ] && [ -n "$truth" ] || fail "json: no shm names"
[ -e "$dir" ] && fail "$dir is still there"
[ -e "/dev/shm/$shm" ] && fail "segment /$shm is still there"
[ -e "/dev/shm/$truth" ] && fail "segment /$truth is still there"
for p in /proc/[0-9]*; do
	c=$( { tr '\0' ' ' <"$p/cmdline"; } 2>/dev/null)
	case "$c" in *"$dir"*) fail "a process on $dir is still running: $c" ;; esac
done
echo "servo-sim smoke: exit 0, report and JSON complete, $dir and its segments gone"

#!/bin/sh
# make demo: the simulated robot's switch to aquatic mode, with what has landed so far (the RT
# servo loop and the supervisor that will run this as one job are later issues):
#   1. heat the three gallium joints of an arm until melted (the VSJ thermal model),
#   2. bring a servo up over real Protocol 2.0 bytes on a pty (aalr-dxl against aalr-dxl-sim,
#      whose XW540 moves by the servo dynamics) and move it to the stroke's start,
#   3. row at the paper's best accelerated point on the rail (the coupled plant model).
set -eu
BUILD=${1:-build}
bin="$BUILD/bin"
link="${TMPDIR:-/tmp}/aalr-demo-dxl-$$"
simlog="${TMPDIR:-/tmp}/aalr-demo-sim-$$.log"
# $AALR_EMU: the emulator of a cross build tree (ctest sets it; empty natively).
emu=${AALR_EMU:-}
dxl="$emu $bin/aalr-dxl --baud 1000000"
sim_pid=""
trap '[ -n "$sim_pid" ] && kill "$sim_pid" 2>/dev/null; rm -f "$link" "$simlog"' EXIT INT TERM

echo "== 1. aquatic mode: heat the joints until the gallium has melted (3 VSJs, 12 V string, in air)"
$emu "$bin/aalr-heat" | tail -1

echo
echo "== 2. the servo on the bus (Protocol 2.0 at 1 Mbaud on a pty; the emulated XW540-T140)"
$emu "$bin/aalr-dxl-sim" --ids 1 --baud 1000000 --link "$link" >"$simlog" &
sim_pid=$!
# Ready when it says it serves (a positive signal, not the link's existence); 20 s at most.
i=0
until grep -q 'servo(s) on' "$simlog" 2>/dev/null; do
	kill -0 "$sim_pid" 2>/dev/null || { echo "demo: aalr-dxl-sim exited" >&2; exit 1; }
	[ $i -lt 400 ] || { echo "demo: aalr-dxl-sim did not come up in 20 s" >&2; exit 1; }
	sleep 0.05
	i=$((i + 1))
done
$dxl ping "$link" 1
$dxl write "$link" 1 profile_velocity 100 >/dev/null
$dxl write "$link" 1 profile_acceleration 20 >/dev/null
$dxl write "$link" 1 torque_enable 1
$dxl write "$link" 1 goal_position 683   # +60 deg: the start of a 120 deg power stroke
$dxl monitor "$link" 1 --hz 5 --count 10

echo
echo "== 3. row: 110 deg, 1.0 Hz, Profile Acceleration 100, on the test rail (model)"
$emu "$bin/aalr-model" point --amplitude 110 --freq 1.0 --accel 100
echo
echo "(the paper: 46 mm/s at this point; 'aalr-model sweep' prints the whole Fig. 9 grid)"

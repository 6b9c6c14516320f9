#!/bin/sh
# What `cmake --install` puts on the robot, checked in a temporary root:
#
#	test_install.sh CMAKE BUILD_DIR
#
# The build is installed with DESTDIR and prefix /usr (the Debian package's layout);
# the programs, example configurations, docs, udev rule and systemd units must be there;
# `systemd-analyze verify --root` must pass on the units without a word (it only warns,
# exit 0, on an unknown key or a bad value, so any output fails); and the units and the
# rule must agree with the installed config/aalr.ini as `aalr-rt --check` reads it
# (priority, CPU, /run/aalr, /var/lib/aalr, groups, the U2D2's id). Exit 77 with the
# reason where systemd-analyze cannot run.
set -u
cmake=$1
build=$2
command -v systemd-analyze >/dev/null 2>&1 ||
	{ echo "SKIP: no systemd-analyze here (Debian package systemd)"; exit 77; }
host_units=
for d in /usr/lib/systemd/system /lib/systemd/system; do
	[ -f "$d/multi-user.target" ] && { host_units=$d; break; }
done
[ -n "$host_units" ] ||
	{ echo "SKIP: no systemd unit directory here to verify the units against"; exit 77; }

root=$(mktemp -d "${TMPDIR:-/tmp}/test_install.XXXXXX") || exit 1
trap 'rm -rf "$root"' EXIT INT TERM
fails=0
fail() {
	echo "FAIL: $*"
	fails=$((fails + 1))
}

if ! DESTDIR=$root timeout -k 5 120 "$cmake" --install "$build" --prefix /usr \
	>"$root.log" 2>&1; then
	cat "$root.log"
	rm -f "$root.log"
	echo "FAIL: cmake --install"
	exit 1
fi
rm -f "$root.log"

units=$root/usr/lib/systemd/system
for f in usr/bin/aalr usr/bin/aalr-rt usr/bin/aalr-supervisor usr/bin/aalr-sim \
	usr/bin/aalr-dxl usr/bin/aalr-dxl-sim usr/bin/aalr-heat usr/bin/aalr-model \
	usr/bin/aalr-jitter usr/bin/aalr-dxlbench usr/bin/aalr-ringbench usr/bin/aalr-swimbench \
	usr/bin/aalr-logbench \
	usr/share/aalr/config/aalr.ini usr/share/aalr/config/sim.ini \
	usr/share/aalr/config/bench-rig.ini usr/share/aalr/config/README.md \
	usr/lib/udev/rules.d/99-aalr.rules \
	usr/lib/systemd/system/aalr-rt.service usr/lib/systemd/system/aalr-supervisor.service \
	usr/share/doc/aalr/README.md usr/share/doc/aalr/config.md usr/share/doc/aalr/rt-setup.md \
	usr/share/doc/aalr/pi5.md usr/share/aalr/experiments/README.md \
	usr/share/aalr/experiments/paper-quick.lua; do
	[ -s "$root/$f" ] || fail "not installed: /$f"
done
for f in aalr aalr-rt aalr-supervisor; do
	[ -x "$root/usr/bin/$f" ] || fail "/usr/bin/$f is not executable"
done
[ "$fails" -eq 0 ] || exit 1

# The rest of a system for verify to resolve against: the host's units (targets, slices;
# ours are not overwritten) and the shell the ExecStartPost runs.
cp -Rn "$host_units/." "$units/" 2>/dev/null
[ -e "$root/bin" ] || ln -s usr/bin "$root/bin"
[ -e "$root/usr/bin/sh" ] || cp /bin/sh "$root/usr/bin/sh"
out=$(SYSTEMD_LOG_COLOR=0 timeout -k 5 60 systemd-analyze verify --root="$root" --man=no \
	--generators=no "$units/aalr-rt.service" "$units/aalr-supervisor.service" 2>&1)
rc=$?
[ "$rc" -eq 0 ] || fail "systemd-analyze verify: exit $rc"
[ -z "$out" ] || fail "systemd-analyze verify said:
$out"

# The configuration the units start with, as aalr-rt reads it.
eff=$root/effective.ini
# shellcheck disable=SC2086
if ! ${AALR_EMU:-} "$root/usr/bin/aalr-rt" --check "$root/usr/share/aalr/config/aalr.ini" \
	>"$eff" 2>"$root/check.err"; then
	cat "$root/check.err"
	echo "FAIL: aalr-rt --check /usr/share/aalr/config/aalr.ini"
	exit 1
fi
conf() { # SECTION KEY
	awk -v s="[$1]" -v k="$2" '$0 == s { in_s = 1; next } /^\[/ { in_s = 0 }
		in_s && $1 == k { print $3; exit }' "$eff"
}
unit() { # UNIT KEY: the value of the key's last line
	awk -F= -v k="$2" '$1 == k { v = substr($0, length(k) + 2) } END { print v }' "$units/$1"
}
want() { # WHAT GOT EXPECTED
	[ "$2" = "$3" ] || fail "$1: $2, want $3"
}

prio=$(conf rt priority)
want "aalr-rt.service CPUSchedulingPriority ([rt] priority)" \
	"$(unit aalr-rt.service CPUSchedulingPriority)" "$prio"
rtprio=$(unit aalr-rt.service LimitRTPRIO)
[ "$rtprio" -ge "$prio" ] 2>/dev/null ||
	fail "aalr-rt.service LimitRTPRIO=$rtprio is below [rt] priority $prio"
want "aalr-rt.service LimitMEMLOCK" "$(unit aalr-rt.service LimitMEMLOCK)" infinity
want "aalr-rt.service CPUSchedulingPolicy" "$(unit aalr-rt.service CPUSchedulingPolicy)" fifo
cpu=$(conf rt cpu)
aff=$(unit aalr-rt.service CPUAffinity)
# aalr-rt refuses an [rt] cpu outside the affinity it starts with (exit 2, not retried).
case ",$(echo "$aff" | tr ', ' '\n\n' | awk -F- 'NF == 2 { for (i = $1; i <= $2; i++)
	printf "%d,", i; next } NF == 1 { printf "%d,", $1 }')" in
*",$cpu,"*) ;;
*) fail "aalr-rt.service CPUAffinity=$aff lacks [rt] cpu $cpu: aalr-rt would refuse to start" ;;
esac
for u in aalr-rt.service aalr-supervisor.service; do
	want "$u ExecStart's config" "$(unit $u ExecStart | awk '{ print $3 }')" /etc/aalr/aalr.ini
	want "$u ConditionPathExists" "$(unit $u ConditionPathExists)" /etc/aalr/aalr.ini
	want "$u Group ([shm] group)" "$(unit $u Group)" "$(conf shm group)"
done
want "aalr-supervisor.service Group ([supervisor] socket_group)" \
	"$(unit aalr-supervisor.service Group)" "$(conf supervisor socket_group)"
rundir=/run/$(unit aalr-rt.service RuntimeDirectory)
want "[shm] socket's directory (aalr-rt.service RuntimeDirectory)" \
	"$(dirname "$(conf shm socket)")" "$rundir"
want "[supervisor] socket's directory (aalr-rt.service RuntimeDirectory)" \
	"$(dirname "$(conf supervisor socket)")" "$rundir"
case " $(unit aalr-supervisor.service ReadWritePaths) " in
*" $rundir "*) ;;
*) fail "aalr-supervisor.service ReadWritePaths lacks $rundir (its socket's directory)" ;;
esac
state=/var/lib/$(unit aalr-supervisor.service StateDirectory)
want "aalr-supervisor.service WorkingDirectory" "$(unit aalr-supervisor.service WorkingDirectory)" \
	"$state"
case $(conf supervisor runs_dir) in
"$state"/*) ;;
*) fail "[supervisor] runs_dir $(conf supervisor runs_dir) is not under $state (StateDirectory)" ;;
esac
want "aalr-supervisor.service Requires" "$(unit aalr-supervisor.service Requires)" aalr-rt.service
want "aalr-supervisor.service After" "$(unit aalr-supervisor.service After)" aalr-rt.service
rules=$root/usr/lib/udev/rules.d/99-aalr.rules
usb=$(conf bus usb)
grep -q "ATTRS{idVendor}==\"${usb%:*}\", ATTRS{idProduct}==\"${usb#*:}\".*SYMLINK+=\"aalr-dxl\"" \
	"$rules" || fail "99-aalr.rules: no /dev/aalr-dxl for [bus] usb $usb"
grep -q 'ATTR{latency_timer}="1"' "$rules" || fail "99-aalr.rules: no latency_timer=1"
grep -q "KERNEL==\"cpu_dma_latency\", GROUP=\"$(unit aalr-rt.service Group)\"" "$rules" ||
	fail "99-aalr.rules: /dev/cpu_dma_latency not for aalr-rt.service's group"

if [ "$fails" -gt 0 ]; then
	echo "$fails problem(s)"
	exit 1
fi
echo "installed into $root: programs, configs, docs, udev rule and units;" \
	"systemd-analyze verify passes; the units agree with aalr.ini"

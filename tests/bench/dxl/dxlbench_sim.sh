#!/bin/sh
# aalr-dxlbench tells a simulator that could not start from one that started
# and exited, and names it (issue 13: "--sim /nonexistent" said "exited
# (status 0x7f00)"):
#
#	dxlbench_sim.sh AALR-DXLBENCH
#
# $AALR_EMU (set by ctest in a cross tree: qemu-user) goes before the bench; the
# fake simulators are host scripts, which the emulated bench execs natively.
# Each fake simulator fails at once, so each case takes well under a second.
set -u
bench=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT INT TERM
fails=0

# expect RC TEXT SIM: aalr-dxlbench --sim SIM exits RC, one stderr line containing TEXT.
expect() {
	want_rc=$1 text=$2 sim=$3
	timeout -k 5 60 ${AALR_EMU:-} "$bench" --cycles 100 --sim "$sim" >"$dir/out" 2>"$dir/err" </dev/null
	rc=$?
	msg=$(head -n 1 "$dir/err")
	if [ "$rc" -ne "$want_rc" ]; then
		echo "FAIL: --sim $sim: exit $rc, want $want_rc ($msg)"
		fails=$((fails + 1))
	fi
	if [ "$(wc -l <"$dir/err")" -ne 1 ]; then
		echo "FAIL: --sim $sim: $(wc -l <"$dir/err") lines on stderr, want 1"
		fails=$((fails + 1))
	fi
	case "$msg" in
	"aalr-dxlbench: "*"$text"*) ;;
	*)
		echo "FAIL: --sim $sim: '$msg', want '$text'"
		fails=$((fails + 1))
		;;
	esac
}

# Not there, not executable: refused before any work, as usage errors.
expect 2 "--sim: cannot run $dir/none: No such file or directory" "$dir/none"
printf 'x\n' >"$dir/plain"
expect 2 "--sim: cannot run $dir/plain: Permission denied" "$dir/plain"
# Executable by its mode, but exec fails in the child: "cannot run", not "exited".
printf '\177ELF not really\n' >"$dir/notelf"
chmod +x "$dir/notelf"
expect 1 "cannot run $dir/notelf: Exec format error" "$dir/notelf"
printf '#!%s/no-interpreter\n' "$dir" >"$dir/badinterp"
chmod +x "$dir/badinterp"
expect 1 "cannot run $dir/badinterp: No such file or directory" "$dir/badinterp"
# Started, then gone before it served: its exit status or signal, named.
printf '#!/bin/sh\nexit 3\n' >"$dir/three"
chmod +x "$dir/three"
expect 1 "$dir/three exited with status 3 before it served" "$dir/three"
printf '#!/bin/sh\nkill -9 $$\n' >"$dir/killed"
chmod +x "$dir/killed"
expect 1 "$dir/killed was killed by signal 9" "$dir/killed"

[ "$fails" -eq 0 ] || exit 1
echo "aalr-dxlbench: every simulator failure named"

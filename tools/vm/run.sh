#!/bin/sh
# make test-vm: the hardware paths in a qemu VM (Debian's PREEMPT_RT kernel, an emulated FTDI
# USB serial adapter, gpio-sim). BUILD is the CMake build tree with the tests/vm programs and
# aalr-dxl-sim. On the host: aalr-dxl-sim serves servos 1 and 2 on a pty, which qemu's
# usb-serial device carries into the guest; this script reads the guest's console, acts on its
# requests (AALR-VM-REQUEST unplug|replug, through the qemu monitor) and exits with the
# tests' status (AALR-VM-RESULT rc). Under TCG: function only, never timing.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-build}
BUILD=$(cd "$BUILD" && pwd)
VM="$BUILD/vm"
TIMEOUT_S=${AALR_VM_TIMEOUT_S:-900}
say() { printf 'test-vm: %s\n' "$*" >&2; }
die() { say "FAIL: $*"; exit 1; }

[ "$(id -u)" = 0 ] || die "needs root (the image is built with debootstrap and chroot); 'make test' runs without"
for f in tests/vm/test_vm_rt tests/vm/test_vm_heater tests/vm/test_vm_dxl tests/vm/test_vm_rtapp \
	bin/aalr-rt bin/aalr-dxl-sim; do
	[ -x "$BUILD/$f" ] || die "$BUILD/$f missing: build first (make build)"
done
t0=$(date +%s)
"$here/image.sh" "$VM" || die "the VM image could not be built"
command -v qemu-system-x86_64 >/dev/null || die "qemu-system-x86_64 not installed"
command -v socat >/dev/null || die "socat not installed"
say "image ready after $(( $(date +%s) - t0 )) s"

# The payload disk: this build's test programs, aalr-rt (test_vm_rtapp runs it as a
# process) and the guest's runner. Only the payload changes with the build: the cached
# image holds what they link (guest-packages.txt).
pl="$VM/payload"
rm -rf "$pl" "$VM/payload.img"
mkdir -p "$pl/bin"
cp "$BUILD"/tests/vm/test_vm_* "$BUILD/bin/aalr-rt" "$pl/bin/"
install -m 0755 "$here/guest-run.sh" "$pl/guest-run.sh"
mkfs.ext4 -q -L aalr-payload -d "$pl" "$VM/payload.img" 64M || die "mkfs.ext4 of the payload failed"

sim_pid=""
cleanup() {
	[ -n "$sim_pid" ] && kill "$sim_pid" 2>/dev/null && wait "$sim_pid" 2>/dev/null
	rm -f "$VM/monitor.sock" "$VM/result"
	return 0
}
trap cleanup EXIT INT TERM
rm -f "$VM/dxl.pty" "$VM/monitor.sock" "$VM/result"
"$BUILD/bin/aalr-dxl-sim" --ids 1,2 --baud 1000000 --any-rate --link "$VM/dxl.pty" >"$VM/dxl-sim.log" 2>&1 &
sim_pid=$!
i=0
while [ ! -L "$VM/dxl.pty" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
[ -L "$VM/dxl.pty" ] || die "aalr-dxl-sim did not come up ($(cat "$VM/dxl-sim.log"))"

# One HMP command; the monitor answers after the command ran, so keep the connection open a moment.
monitor() {
	{ printf '%s\n' "$1"; sleep 1; } | socat - "UNIX-CONNECT:$VM/monitor.sock" 2>&1 | tr -d '\r' |
		grep -v '^QEMU .* monitor' | grep -v '^(qemu)' | sed 's/^/test-vm: monitor: /' >&2 || true
}
cr=$(printf '\r')
usb_serial="usb-serial,id=dxl0,bus=xhci.0,chardev=dxl,serial=AALRVM1"
say "booting (TCG, 2 vCPUs; timeout ${TIMEOUT_S} s)"
t1=$(date +%s)
{
	timeout "$TIMEOUT_S" qemu-system-x86_64 -accel tcg -cpu max -smp 2 -m 1024 \
		-display none -no-reboot -nodefaults \
		-kernel "$VM/vmlinuz" -initrd "$VM/initrd.img" \
		-append "root=/dev/vda rw console=ttyS0 quiet loglevel=3 init=/sbin/aalr-vm-init" \
		-drive "file=$VM/root.img,format=raw,if=virtio,snapshot=on" \
		-drive "file=$VM/payload.img,format=raw,if=virtio" \
		-device qemu-xhci,id=xhci \
		-chardev "serial,id=dxl,path=$VM/dxl.pty" -device "$usb_serial" \
		-monitor "unix:$VM/monitor.sock,server=on,wait=off" \
		-serial stdio </dev/null 2>&1
	echo "AALR-VM-QEMU-EXIT $?"
} | while IFS= read -r line; do
	line=${line%"$cr"} # the console's CR LF; stripped here, not by a filter that would buffer
	printf '%s\n' "$line"
	case "$line" in
	*"AALR-VM-REQUEST unplug"*) say "unplugging the adapter (device_del)"; monitor "device_del dxl0" ;;
	*"AALR-VM-REQUEST replug"*) say "plugging it back in (device_add)"; monitor "device_add $usb_serial" ;;
	"AALR-VM-RESULT "*) echo "${line#AALR-VM-RESULT }" >"$VM/result" ;;
	"AALR-VM-QEMU-EXIT "*) if [ "${line#AALR-VM-QEMU-EXIT }" = 124 ]; then say "the VM did not finish within ${TIMEOUT_S} s"; fi ;;
	esac
done || true
say "VM ran $(( $(date +%s) - t1 )) s; whole target $(( $(date +%s) - t0 )) s"
[ -f "$VM/result" ] || die "the guest reported no result"
rc=$(cat "$VM/result")
[ "$rc" = 0 ] || die "the hardware-path tests failed in the VM (status $rc)"
say "PASS: libserialport on an FTDI adapter, libgpiod on gpio-sim, RT setup on PREEMPT_RT"

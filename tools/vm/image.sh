#!/bin/sh
# Build (or reuse) the hardware-path test VM under OUT (default build/vm):
#   vmlinuz, initrd.img   Debian's PREEMPT_RT kernel (linux-image-rt-amd64) and its initramfs
#   root.img              ext4: debootstrap --variant=minbase bookworm + guest-packages.txt +
#                         that kernel + aalr-gpio-sim.ko + /sbin/aalr-vm-init
# Everything comes from Debian packages through this machine's apt sources. The result is
# cached: KEY holds the package versions and this directory's files, and a build with the
# same key is reused. Needs root (debootstrap, chroot, mount). Times on 2 cores here:
# debootstrap ~2 min, kernel + initramfs in the chroot ~1 min, gpio-sim ~1 min, image ~10 s.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-build/vm}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
say() { printf 'vm-image: %s\n' "$*" >&2; }
die() { say "$*"; exit 1; }

[ "$(id -u)" = 0 ] || die "needs root (debootstrap, chroot and mount); run 'make test-vm' as root"
list() { grep -v '^#' "$1" | grep -v '^$' | tr '\n' ' '; }
"$here/../deps.sh" "$here/host-packages.txt" >&2 || die "could not install the host packages of $here/host-packages.txt"

# The RT kernel's ABI name and version: the host's headers for it decide, so that the module
# built here and the kernel in the guest are the same build.
hdr=$(dpkg-query -W -f='${Depends}\n' linux-headers-rt-amd64 | tr ',' '\n' | sed -n 's/^ *\(linux-headers-[^ ]*-rt-amd64\).*/\1/p' | head -1)
[ -n "$hdr" ] || die "cannot tell which linux-headers-*-rt-amd64 linux-headers-rt-amd64 installed"
kabi=${hdr#linux-headers-}
kver=$(dpkg-query -W -f='${Version}' "$hdr")
img="linux-image-$kabi"
key="kernel $img=$kver
guest $(list "$here/guest-packages.txt")
files $(cat "$here/image.sh" "$here/init" "$here/gpio-sim/Kbuild" | sha256sum | cut -c1-16)"
if [ -f "$OUT/root.img" ] && [ -f "$OUT/KEY" ] && [ "$(cat "$OUT/KEY")" = "$key" ]; then
	say "reusing $OUT (same key: $img $kver)"
	exit 0
fi
rm -f "$OUT/KEY" "$OUT/root.img"
root="$OUT/root"
cleanup() {
	for m in dev/pts dev proc sys; do mountpoint -q "$root/$m" 2>/dev/null && umount -l "$root/$m"; done
	return 0
}
trap cleanup EXIT INT TERM
cleanup
rm -rf "$root"

# The mirror and suites: this machine's own apt sources (deb822 or one-line format).
mirror=$(apt-get indextargets --format '$(REPO_URI)' 'Created-By: Packages' 2>/dev/null | grep -v security | grep -m1 debian || true)
[ -n "$mirror" ] || mirror=http://deb.debian.org/debian/
t0=$(date +%s)
say "debootstrap bookworm from $mirror"
debootstrap --variant=minbase --include="$(list "$here/guest-packages.txt" | tr ' ' ',' | sed 's/,$//')" \
	bookworm "$root" "$mirror" >"$OUT/debootstrap.log" 2>&1 || { tail -20 "$OUT/debootstrap.log" >&2; die "debootstrap failed (log: $OUT/debootstrap.log)"; }
say "debootstrap took $(( $(date +%s) - t0 )) s"

# The kernel, from the same sources the host uses (it is often in bookworm-security).
t0=$(date +%s)
mkdir -p "$root/etc/apt/sources.list.d"
rm -f "$root/etc/apt/sources.list"
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
	[ -f "$f" ] || continue
	grep -qi 'debian' "$f" || continue
	cp "$f" "$root/etc/apt/sources.list.d/"
done
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
mount -t proc proc "$root/proc"
mount -t sysfs sys "$root/sys"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
chroot "$root" apt-get update -q >"$OUT/kernel.log" 2>&1 &&
	DEBIAN_FRONTEND=noninteractive chroot "$root" apt-get install -y -q --no-install-recommends \
		"$img=$kver" initramfs-tools >>"$OUT/kernel.log" 2>&1 ||
	{ tail -20 "$OUT/kernel.log" >&2; die "installing $img=$kver in the root failed (log: $OUT/kernel.log)"; }
chroot "$root" apt-get clean
cleanup
cp "$root/boot/vmlinuz-$kabi" "$OUT/vmlinuz"
cp "$root/boot/initrd.img-$kabi" "$OUT/initrd.img"
say "kernel $img $kver and initramfs took $(( $(date +%s) - t0 )) s"

# gpio-sim, out of tree, against this kernel's headers.
t0=$(date +%s)
src=/usr/src/linux-source-6.1.tar.xz
[ -f "$src" ] || die "$src missing (package linux-source-6.1)"
mod="$OUT/gpio-sim"
rm -rf "$mod"
mkdir -p "$mod"
tar -xJf "$src" -C "$mod" --strip-components=3 --wildcards \
	'linux-source-6.1/drivers/gpio/gpio-sim.c' 'linux-source-6.1/drivers/gpio/gpiolib.h' ||
	die "cannot extract gpio-sim.c and gpiolib.h from $src"
tar -xJf "$src" -C "$mod" --strip-components=3 'linux-source-6.1/kernel/irq/irq_sim.c' ||
	die "cannot extract irq_sim.c from $src"
# irq_to_desc() is not exported to modules: generic_handle_irq() does the same here.
sed -i 's/handle_simple_irq(irq_to_desc(irqnum))/generic_handle_irq(irqnum)/' "$mod/irq_sim.c"
grep -q 'generic_handle_irq(irqnum)' "$mod/irq_sim.c" || die "irq_sim.c changed: the irq_to_desc edit no longer applies"
cp "$here/gpio-sim/Kbuild" "$mod/Kbuild"
make -C "/usr/src/$hdr" M="$mod" modules >"$OUT/gpio-sim.log" 2>&1 ||
	{ tail -20 "$OUT/gpio-sim.log" >&2; die "building gpio-sim failed (log: $OUT/gpio-sim.log)"; }
mkdir -p "$root/opt/aalr-vm"
cp "$mod/aalr-gpio-sim.ko" "$root/opt/aalr-vm/"
say "gpio-sim module took $(( $(date +%s) - t0 )) s"

# The guest's init, and the image.
t0=$(date +%s)
install -m 0755 "$here/init" "$root/sbin/aalr-vm-init"
mkdir -p "$root/aalr"
rm -f "$OUT/root.img"
mkfs.ext4 -q -L aalr-root -d "$root" "$OUT/root.img" 2G >"$OUT/mkfs.log" 2>&1 ||
	{ tail -5 "$OUT/mkfs.log" >&2; die "mkfs.ext4 -d failed"; }
rm -rf "$root"
printf '%s\n' "$key" >"$OUT/KEY"
say "root.img took $(( $(date +%s) - t0 )) s; cached under $OUT"

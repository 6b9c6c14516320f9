#!/bin/sh
# The arm64 side of `make deps`:
#
#	deps-arm64.sh [CKDIR]
#
# adds arm64 to dpkg's foreign architectures (once), installs
# tools/debian-packages-arm64.txt through tools/deps.sh (whose apt-get update runs
# only when something is missing: it is needed after the architecture is added), and
# unpacks Concurrency Kit's arm64 packages into CKDIR (default build-arm64/ck-arm64):
# libck0 is not Multi-Arch: same on Debian 12, so installing libck-dev:arm64 would
# remove the host's libck-dev. Idempotent and quiet when everything is present.
set -eu
here=$(dirname "$0")
ckdir=${1:-build-arm64/ck-arm64}

if [ "$(id -u)" -eq 0 ]; then
    sudo=""
elif command -v sudo >/dev/null 2>&1; then
    sudo="sudo"
else
    sudo="false"
fi

if ! dpkg --print-foreign-architectures | grep -qx arm64; then
    echo "deps-arm64: dpkg --add-architecture arm64"
    $sudo dpkg --add-architecture arm64 ||
        { echo "deps-arm64: run 'make deps-arm64' as root (or with sudo)" >&2; exit 1; }
fi

"$here/deps.sh" "$here/debian-packages-arm64.txt"

pc="$ckdir/usr/lib/aarch64-linux-gnu/pkgconfig/ck.pc"
if [ ! -f "$pc" ]; then
    echo "deps-arm64: unpacking libck0:arm64 and libck-dev:arm64 into $ckdir"
    tmp=$(mktemp -d)
    chmod 755 "$tmp" # apt-get download fetches as _apt
    trap 'rm -rf "$tmp"' EXIT INT TERM
    if ! (cd "$tmp" && apt-get download -q libck0:arm64 libck-dev:arm64 >/dev/null); then
        # The arm64 package lists may not be fetched yet (the architecture was added
        # by hand, or the lists were cleaned).
        $sudo apt-get update -q
        (cd "$tmp" && apt-get download -q libck0:arm64 libck-dev:arm64 >/dev/null)
    fi
    mkdir -p "$ckdir"
    abs=$(cd "$ckdir" && pwd)
    for deb in "$tmp"/*.deb; do
        dpkg-deb -x "$deb" "$abs"
    done
    # The .pc file names /usr: point it at the unpacked tree (its ck_md.h is the
    # arm64 one; the host's /usr/include/ck_md.h is amd64's).
    sed -i -e "s#^prefix=.*#prefix=$abs/usr#" -e "s#^\\(includedir\\|libdir\\)=/usr#\\1=$abs/usr#" "$pc"
fi
echo "deps-arm64: Concurrency Kit for arm64 in $ckdir"

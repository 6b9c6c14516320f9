#!/bin/sh
# Install the Debian packages listed in LIST (default tools/debian-packages.txt;
# tools/vm/image.sh passes tools/vm/host-packages.txt) that are not installed yet. Idempotent: when everything is present it changes nothing and
# needs no privileges. As root it runs apt-get directly, otherwise through sudo.
set -eu

list=${1:-"$(dirname "$0")/debian-packages.txt"}
pkgs=$(sed -e 's/#.*//' -e 's/[[:space:]]*$//' "$list" | grep -v '^$')

# A name without :ARCH means the native one (or an Architecture: all package): once
# a foreign architecture has the same package (tools/deps-arm64.sh), dpkg-query
# answers one line per architecture.
native=$(dpkg --print-architecture)
missing=""
for p in $pkgs; do
    case "$p" in
    *:*) want=${p#*:} ;;
    *) want=$native ;;
    esac
    ok=$(dpkg-query -W -f='${Architecture} ${db:Status-Status}\n' "$p" 2>/dev/null |
        awk -v a="$want" '($1 == a || $1 == "all") && $2 == "installed"')
    [ -n "$ok" ] || missing="$missing $p"
done

if [ -z "$missing" ]; then
    echo "deps: all $(echo $pkgs | wc -w) packages present"
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    sudo=""
elif command -v sudo >/dev/null 2>&1; then
    sudo="sudo"
else
    echo "deps: missing:$missing; run 'make deps' as root (sudo not found)" >&2
    exit 1
fi

echo "deps: installing:$missing"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
# shellcheck disable=SC2086
$sudo apt-get install -y -q --no-install-recommends $missing

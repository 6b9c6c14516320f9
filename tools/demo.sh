#!/bin/sh
# make demo's job, for a build tree other than build/: the paper's experiment on the
# simulated robot (aalr sim experiments/paper-quick.lua --relaxed; see the Makefile).
#   tools/demo.sh [BUILD_DIR]
set -eu
exec "${1:-build}/bin/aalr" sim experiments/paper-quick.lua --relaxed

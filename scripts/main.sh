#!/usr/bin/env bash
# The main job of README.md ("Set-up"), from any directory:
#
#   bash scripts/main.sh [--seed N] [--d-pert METRES] [--demos K] [--library FILE]
#                        [--out DIR] [--rtf FACTOR] [--no-build]
#
# Checks for cargo and unshare (saying what to install when one is missing), downloads the
# crates the build needs while the network is there (`cargo fetch`; nothing is downloaded when
# they are already present), then runs launch_scripts/sim_knot.sh with the same arguments.
# sim_knot.sh builds the nodes inside a private network namespace, where crates.io cannot be
# reached, so on a fresh machine it needs the crates fetched first. With --no-build nothing is
# fetched or built (LFD_BIN_DIR names the binaries, default target/release).
# LFD_NETNS=host runs everything in the host's network (then unshare is not needed).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

me=scripts/main.sh
# shellcheck source=scripts/checks.sh
source scripts/checks.sh

build=1
for a in "$@"; do
    [[ $a == --no-build ]] && build=0
done

if [[ ${LFD_NETNS:-private} == private ]]; then
    need_netns "; or run with LFD_NETNS=host"
fi

if [[ $build == 1 ]]; then
    need_cargo
    if ! cargo fetch --offline >/dev/null 2>&1; then
        echo "==> cargo fetch (the crates the build needs)"
        cargo fetch || fail "cargo fetch failed: the first build needs crates.io"
    fi
fi

exec bash launch_scripts/sim_knot.sh "$@"

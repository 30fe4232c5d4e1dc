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

fail() {
    echo "scripts/main.sh: $*" >&2
    exit 1
}

need() {
    command -v "$1" >/dev/null || fail "$1 not found: $2"
}

build=1
for a in "$@"; do
    [[ $a == --no-build ]] && build=0
done

if [[ ${LFD_NETNS:-private} == private ]]; then
    need unshare "install util-linux (Debian/Ubuntu: apt-get install util-linux)"
    unshare -rn true 2>/dev/null ||
        fail "unshare -rn failed: this user may not create user and network namespaces (run as root, or enable unprivileged user namespaces; in a container, allow unshare; or run with LFD_NETNS=host)"
fi

if [[ $build == 1 ]]; then
    need cargo "install a Rust toolchain (stable, 1.85 or newer) with rustup: https://rustup.rs"
    if ! cargo fetch --offline >/dev/null 2>&1; then
        echo "==> cargo fetch (the crates the build needs)"
        cargo fetch || fail "cargo fetch failed: the first build needs crates.io"
    fi
fi

exec bash launch_scripts/sim_knot.sh "$@"

#!/usr/bin/env bash
# The test command of README.md ("Set-up"), from any directory:
#
#   bash scripts/test.sh [ARGS...]
#
# 1. Checks for cargo, python3 (3.10 or newer, with venv), unshare, and Fast DDS with
#    fastddsgen and g++ (the interop peer), and that this user may create a network namespace;
#    says what to install when one is missing. (Loopback is
#    brought up by scripts/lo-up: with `ip` when iproute2 is installed, else with python3.)
# 2. Makes target/pyenv, a Python virtual environment with the pinned packages of
#    scripts/test-requirements.txt (rosbags, cyclonedds and their dependencies; wheels only).
#    Skipped when target/pyenv already has exactly those pins.
# 3. Puts target/pyenv/bin first on PATH: the tests run `python3` (or $LFD_PYTHON if set).
# 4. Builds every test with network access, then runs them in a private network namespace
#    with only loopback up, so DDS discovery never leaves the machine:
#      cargo test --workspace --no-run && unshare -rn bash -c 'scripts/lo-up && cargo test --workspace --offline'
#    ARGS are appended to the second `cargo test` (for example a test-name filter, or
#    `-- --nocapture`).
# 5. Without ARGS: the unit tests of the patched transport (third_party/rustdds, its own
#    Cargo.lock, built into target/), in a namespace of their own. Two of them need a multicast
#    route, which is added on loopback when `ip` is installed; without it they are skipped,
#    by name, and the script says so.
#
#   bash scripts/test.sh --setup-only     steps 1-3 only (CI runs this first)
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
venv=$root/target/pyenv
requirements=$root/scripts/test-requirements.txt
stamp=$venv/lfd-requirements.txt

me=scripts/test.sh
# shellcheck source=scripts/checks.sh
source "$root/scripts/checks.sh"

setup_only=0
if [[ ${1:-} == --setup-only ]]; then
    setup_only=1
    shift
fi

# 1. What the tests need and this script cannot install.
need_cargo
need python3 "install Python 3.10 or newer (Debian/Ubuntu: apt-get install python3 python3-venv)"
python3 -c 'import sys; sys.exit(sys.version_info < (3, 10))' ||
    fail "python3 is $(python3 -c 'import platform; print(platform.python_version())'); the test packages need 3.10 or newer"
need_netns
need fastddsgen "install Fast DDS's code generator for the interop peer (Debian: apt-get install fastddsgen; .ci/run does)"
need g++ "install a C++ compiler for the interop peer (Debian: apt-get install g++)"
[[ -e /usr/include/fastdds/dds/domain/DomainParticipant.hpp ]] ||
    fail "Fast DDS headers not found (Debian: apt-get install libfastrtps-dev; .ci/run does)"

# 2. The Python packages, pinned, in target/pyenv.
if [[ -x $venv/bin/python3 ]] && cmp -s "$requirements" "$stamp" &&
    "$venv/bin/python3" -c 'import rosbags, cyclonedds' 2>/dev/null; then
    echo "==> Python test packages: $venv (already installed)"
else
    echo "==> Python test packages: creating $venv"
    python3 -c 'import venv, ensurepip' 2>/dev/null ||
        fail "python3 has no venv module with ensurepip, so it cannot make a virtual environment (Debian/Ubuntu: apt-get install python3-venv)"
    rm -rf "$venv"
    python3 -m venv "$venv" || fail "python3 -m venv $venv failed (see above)"
    PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python3" -m pip install --quiet \
        --only-binary=:all: -r "$requirements" ||
        fail "pip could not install $requirements into $venv (it needs PyPI the first time, and a wheel of every pinned package for python $("$venv/bin/python3" -c 'import platform; print(platform.python_version())'))"
    "$venv/bin/python3" -c 'import rosbags, cyclonedds' ||
        fail "rosbags or cyclonedds does not import in $venv (see above)"
    cp "$requirements" "$stamp"
fi

# 3. The tests' python3 is the environment's.
export PATH="$venv/bin:$PATH"

if [[ $setup_only == 1 ]]; then
    echo "==> ready: cargo, python3 ($(command -v python3)), unshare, fastddsgen, g++, Fast DDS headers"
    exit 0
fi

# 4. Build with network, run without.
echo "==> cargo test --workspace --no-run"
cargo test --workspace --no-run
echo "==> unshare -rn bash -c 'scripts/lo-up && cargo test --workspace --offline${*:+ $*}'"
unshare -rn bash -c 'bash scripts/lo-up && cargo test --workspace --offline "$@"' bash "$@"

# 5. The patched transport's own unit tests (third_party/rustdds/PATCHES.md).
if [[ $# -eq 0 ]]; then
    rustdds=(cargo test --manifest-path third_party/rustdds/Cargo.toml --lib)
    echo "==> CARGO_TARGET_DIR=target ${rustdds[*]}"
    CARGO_TARGET_DIR=$root/target "${rustdds[@]}" --no-run
    CARGO_TARGET_DIR=$root/target unshare -rn bash -c '
        bash scripts/lo-up
        if command -v ip >/dev/null; then
            ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
            exec "$@" --offline
        fi
        echo "==> no ip (iproute2): no multicast route on loopback, so the two rustdds tests that need one are skipped" >&2
        exec "$@" --offline -- \
            --skip network::udp_listener::tests::udpl_multicast_address \
            --skip discovery::discovery::tests::rediscovery_keeps_pending_sedp_samples_of_other_participants
    ' bash "${rustdds[@]}"
fi

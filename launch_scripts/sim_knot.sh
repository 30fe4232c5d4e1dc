#!/usr/bin/env bash
# The whole loop in simulation (paper §4–5): start the simulated PR2 and every node on
# loopback, record overhand-knot demonstrations if the library is empty, lay the rope out in
# the demonstrations' initial configuration, perturb it by the paper's protocol, run
# ExecuteTask, and print whether the knot was tied, with a PNG of the final rope.
#
#   launch_scripts/sim_knot.sh [--seed N] [--d-pert METRES] [--layout SEED] [--demos K]
#                              [--library FILE] [--out DIR] [--rtf FACTOR] [--no-build]
#
# --layout SEED lays the rope out along that seeded start layout (`lfd layouts` draws them)
# instead of straight; --d-pert then perturbs it.
#
# Prints each step (demo chosen, cost, time per phase) and ends with `verdict: trefoil` or
# `verdict: <what the judge saw>`, the judge's verdict after the tightening test (both rope
# ends pulled apart). Exits 0 when the run completed, whatever the verdict.
# Runs in a private network namespace (only loopback up) unless LFD_NETNS=host.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
in_private_netns "$@"
cd "$here/.."

seed=1 d_pert=0.03 layout=() demos=1 out=out/sim_knot library="" rtf=0 build=1
while [[ $# -gt 0 ]]; do
    case $1 in
        --seed) seed=$2; shift 2 ;;
        --d-pert) d_pert=$2; shift 2 ;;
        --layout) layout=(--layout "$2"); shift 2 ;;
        --demos) demos=$2; shift 2 ;;
        --library) library=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --rtf) rtf=$2; shift 2 ;;
        --no-build) build=0; shift ;;
        -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
        *) echo "sim_knot.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
library=${library:-$out/demos.db}
logs=$out/logs
mkdir -p "$out" "$logs"

if [[ $build == 1 ]]; then
    build_sim_loop
fi

trap stop_all EXIT
start_sim_loop "$library" "$rtf"
ensure_library "$library" "$demos" "$seed"

echo "==> trial: seed $seed, d_pert $d_pert m${layout[1]:+, layout ${layout[1]}}"
"$bin/knot_trial" --seed "$seed" --d-pert "$d_pert" "${layout[@]}" --png "$out/final_rope.png" --ros-args -p loopback_only:=true -p log_level:=warn

#!/usr/bin/env bash
# The whole loop in simulation (paper §4–5): start the simulated PR2 and every node on
# loopback, record overhand-knot demonstrations if the library is empty, lay the rope out in
# the demonstrations' initial configuration, perturb it by the paper's protocol, run
# ExecuteTask, and print whether the knot was tied, with a PNG of the final rope.
#
#   launch_scripts/sim_knot.sh [--seed N] [--d-pert METRES] [--demos K] [--library FILE]
#                              [--out DIR] [--rtf FACTOR] [--no-build]
#
# Prints each step (demo chosen, cost, time per phase) and ends with `verdict: trefoil` or
# `verdict: <what the judge saw>`. Exits 0 when the run completed, whatever the verdict.
# Runs in a private network namespace (only loopback up) unless LFD_NETNS=host.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
in_private_netns "$@"
cd "$here/.."

seed=1 d_pert=0.03 demos=1 out=out/sim_knot library="" rtf=0 build=1
while [[ $# -gt 0 ]]; do
    case $1 in
        --seed) seed=$2; shift 2 ;;
        --d-pert) d_pert=$2; shift 2 ;;
        --demos) demos=$2; shift 2 ;;
        --library) library=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --rtf) rtf=$2; shift 2 ;;
        --no-build) build=0; shift ;;
        -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
        *) echo "sim_knot.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
library=${library:-$out/demos.db}
logs=$out/logs
mkdir -p "$out" "$logs"

if [[ $build == 1 ]]; then
    echo "==> cargo build --release (the nodes)"
    cargo build --release -p lfd_sim -p lfd_perception -p lfd_registration -p lfd_demo_library \
        -p lfd_trajopt -p lfd_executor -p lfd_demonstrator -p lfd_trial -p lfd_cli
fi

trap stop_all EXIT
ros=(--ros-args -p loopback_only:=true -p log_level:=info)
echo "==> starting the simulated PR2 and the pipeline (logs in $logs/)"
start sim sim_node "${ros[@]}" --params-file config/sim.yaml -p loopback_only:=true -p real_time_factor:="$rtf" -p freeze_when_idle:=true
start perception perception_node --ros-args --params-file config/perception.yaml -p loopback_only:=true
start registration registration_node --ros-args --params-file config/registration.yaml -p loopback_only:=true
start demo_library demo_library_node --ros-args --params-file config/demo_library.yaml -p loopback_only:=true -p library:="$library"
start trajopt trajopt_node --ros-args --params-file config/trajopt.yaml -p loopback_only:=true -p self_collision:=false
start executor executor_node --ros-args --params-file config/executor.yaml -p loopback_only:=true

count=0
if [[ -f $library ]]; then
    # First line of `lfd demos list`: "N segments in FILE".
    count=$("$bin/lfd" demos list --library "$library" | awk 'NR == 1 { print $1 }')
fi
if [[ $count -eq 0 ]]; then
    echo "==> the library $library is empty: recording $demos demonstration(s) in simulation"
    "$bin/demonstrator" --demos "$demos" --seed "$seed" --ros-args --params-file config/demonstrator.yaml -p loopback_only:=true -p log_level:=warn
else
    echo "==> the library $library holds $count segment(s)"
fi

echo "==> trial: seed $seed, d_pert $d_pert m"
"$bin/knot_trial" --seed "$seed" --d-pert "$d_pert" --png "$out/final_rope.png" --ros-args -p loopback_only:=true -p log_level:=warn

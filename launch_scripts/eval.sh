#!/usr/bin/env bash
# The Table 1 harness (paper §5): many knot-tying trials per d_pert, judged on the rope as left
# and after the tightening test, written as trials.csv, table.md and success.png.
#
#   launch_scripts/eval.sh [--knot overhand] [--d-pert 0.03,0.10] [--trials N] [--first-seed S]
#                          [--seeds FILE] [--layouts] [--mode dds|in-process] [--library FILE] [--demos K]
#                          [--demo-seed N] [--jobs N] [--done-max-cost C] [--pictures]
#                          [--step-pictures] [--out DIR] [--no-build]
#
# --mode dds (the default) starts the simulated PR2 and every node once, records --demos
# demonstrations into --library if it holds none, and runs every trial against them over DDS
# (the simulator is reset between trials). --mode in-process runs the executor's policy with
# the simulator, perception, ranking, registration and trajopt as libraries, --jobs trials at
# once, on --library if given (else on one demonstration tied in-process).
# --done-max-cost and --recovery-above-cost set the executor's parameters of those names (both
# modes; default config/executor.yaml's).
# --layouts starts each trial from the start layout of its seed (lfd layouts) instead of the
# straight rope. --pictures also draws each trial's final rope into DIR/ropes/; --step-pictures (in-process)
# draws each trial's steps into DIR/steps/ (what each step saw, and where it aimed).
# Progress (with an ETA) goes to stderr; the table is printed at the end.
# Runs in a private network namespace (only loopback up) unless LFD_NETNS=host.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
in_private_netns "$@"
cd "$here/.."

mode=dds out=out/eval library="" demos=1 demo_seed=1 build=1
pass=() executor_args=() policy_args=()
while [[ $# -gt 0 ]]; do
    case $1 in
        --knot|--d-pert|--trials|--first-seed|--seeds|--jobs|--step-limit) pass+=("$1" "$2"); shift 2 ;;
        --pictures|--step-pictures|--layouts) pass+=("$1"); shift ;;
        --mode) mode=$2; shift 2 ;;
        --done-max-cost) executor_args+=(-p "done_max_cost:=$2"); policy_args+=(--done-max-cost "$2"); shift 2 ;;
        --recovery-above-cost) executor_args+=(-p "recovery_above_cost:=$2"); policy_args+=(--recovery-above-cost "$2"); shift 2 ;;
        --library) library=$2; shift 2 ;;
        --demos) demos=$2; shift 2 ;;
        --demo-seed) demo_seed=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --no-build) build=0; shift ;;
        -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
        *) echo "eval.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
logs=$out/logs
mkdir -p "$out" "$logs"

case $mode in
    dds)
        library=${library:-$out/demos.db}
        if [[ $build == 1 ]]; then build_sim_loop; fi
        trap stop_all EXIT
        start_sim_loop "$library" 0
        ensure_library "$library" "$demos" "$demo_seed"
        "$bin/knot_eval" --mode dds --library "$library" --out "$out" "${pass[@]}" --ros-args -p loopback_only:=true -p log_level:=warn
        ;;
    in-process)
        if [[ $build == 1 ]]; then cargo build --release -p lfd_trial --bin knot_eval; fi
        lib=()
        [[ -n $library ]] && lib=(--library "$library")
        "$bin/knot_eval" --mode in-process --demo-seed "$demo_seed" --out "$out" "${lib[@]}" ${policy_args[@]+"${policy_args[@]}"} "${pass[@]}"
        ;;
    *) echo "eval.sh: --mode must be dds or in-process, not $mode" >&2; exit 2 ;;
esac

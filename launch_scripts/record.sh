#!/usr/bin/env bash
# A recording session (paper §5): perception and the demo library, so a demonstrator can call
# /demo_library/record with LOOK / START / STOP while guiding the arms. With --sim the
# simulated PR2 is started too and the simulated demonstrator records --demos K overhand knots.
# With --variation layouts each knot starts from its own start layout (lfd layouts: seeds N,
# N + 1, ...), laid straight first and that recorded as a corrective segment (is_recovery):
# K layouts give 4·K segments. With --recovery one corrective demonstration follows the knots:
# the rope moved, turned and perturbed by 8 cm, laid straight (is_recovery), then one more
# from each failure state of config/demonstrator.yaml's recovery_states (loops laid twisted),
# each laid straight (is_recovery). --recovery-states DIR (repeatable) takes the failure states
# from every .csv file of each DIR (in name order) instead; one the script cannot lay straight
# is left out. --short-ends K (with --recovery) adds K corrective segments for an end too
# short (paper Fig. 4): the knot's loop laid with too little tail, then the end drawn out.
#
#   launch_scripts/record.sh [--library FILE] [--sim [--demos K] [--seed N] [--variation V]
#                            [--recovery [--recovery-states DIR] [--short-ends K]]] [--robot-network] [--no-build]
#
# Runs on loopback in a private network namespace unless --robot-network (a real PR2).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
loopback=true
for a in "$@"; do [[ $a == --robot-network ]] && { loopback=false; export LFD_NETNS=host; }; done
in_private_netns "$@"
cd "$here/.."

library=lfd_demos.db sim=0 demos=1 seed=1 build=1 variation=() recovery=() states=() files=() shorts=()
while [[ $# -gt 0 ]]; do
    case $1 in
        --library) library=$2; shift 2 ;;
        --sim) sim=1; shift ;;
        --demos) demos=$2; shift 2 ;;
        --seed) seed=$2; shift 2 ;;
        --variation) variation=(--variation "$2"); shift 2 ;;
        --recovery) recovery=(--recovery); shift ;;
        --recovery-states)
            [[ -d $2 ]] || { echo "record.sh: --recovery-states $2: not a directory" >&2; exit 2; }
            found=("$2"/*.csv)
            [[ -e ${found[0]} ]] || { echo "record.sh: --recovery-states $2: no .csv file in it" >&2; exit 2; }
            files+=("${found[@]}")
            list=$(IFS=,; echo "${files[*]}")
            states=(-p "recovery_states:=[$list]"); shift 2 ;;
        --short-ends) shorts=(--short-ends "$2"); shift 2 ;;
        --robot-network) shift ;;
        --no-build) build=0; shift ;;
        -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
        *) echo "record.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
if [[ ${#states[@]} -gt 0 && ${#recovery[@]} -eq 0 ]]; then
    echo "record.sh: --recovery-states needs --recovery" >&2; exit 2
fi
if [[ ${#shorts[@]} -gt 0 && ${#recovery[@]} -eq 0 ]]; then
    echo "record.sh: --short-ends needs --recovery" >&2; exit 2
fi
logs=${LFD_LOG_DIR:-out/record/logs}
mkdir -p "$(dirname "$library")"
if [[ $build == 1 ]]; then
    cargo build --release -p lfd_perception -p lfd_demo_library -p lfd_cli $([[ $sim == 1 ]] && echo -p lfd_sim -p lfd_demonstrator)
fi
trap stop_all EXIT
echo "==> starting a recording session (library $library, logs in $logs/)"
if [[ $sim == 1 ]]; then
    start sim sim_node --ros-args --params-file config/sim.yaml -p loopback_only:=true -p real_time_factor:=0.0 -p freeze_when_idle:=true
fi
start perception perception_node --ros-args --params-file config/perception.yaml -p loopback_only:=$loopback
start demo_library demo_library_node --ros-args --params-file config/demo_library.yaml -p loopback_only:=$loopback -p library:="$library"
if [[ $sim == 1 ]]; then
    "$bin/demonstrator" --demos "$demos" --seed "$seed" "${variation[@]}" "${recovery[@]}" ${shorts[@]+"${shorts[@]}"} --ros-args --params-file config/demonstrator.yaml -p loopback_only:=true ${states[@]+"${states[@]}"}
    "$bin/lfd" demos list --library "$library"
else
    echo "==> recording: call /demo_library/record (lfd_msgs/srv/RecordDemo). Ctrl-C stops."
    wait
fi

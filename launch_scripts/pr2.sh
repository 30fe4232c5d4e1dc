#!/usr/bin/env bash
# The pipeline against a real PR2's driver (no simulator): perception, registration,
# demo_library, trajopt and the executor, talking to the driver's standard interfaces
# (/joint_states, /tf, the head Kinect's cloud, /{r,l}_arm_controller/follow_joint_trajectory,
# /{r,l}_gripper_controller/gripper_cmd). Then send ExecuteTask goals to
# /executor/execute_task (see the README's rclpy/Rust examples, or `knot_trial --no-reset
# --d-pert 0`).
#
#   launch_scripts/pr2.sh [--library FILE] [--robot-network] [--no-build]
#
# By default everything runs on loopback in a private network namespace (a dry run beside a
# driver on the same machine, e.g. the simulator). With --robot-network the nodes use the
# host's network and DDS discovery reaches the robot (ROS_DOMAIN_ID from the environment).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source "$here/common.sh"
loopback=true
for a in "$@"; do [[ $a == --robot-network ]] && { loopback=false; export LFD_NETNS=host; }; done
in_private_netns "$@"
cd "$here/.."

library=lfd_demos.db build=1
while [[ $# -gt 0 ]]; do
    case $1 in
        --library) library=$2; shift 2 ;;
        --robot-network) shift ;;
        --no-build) build=0; shift ;;
        -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
        *) echo "pr2.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
logs=${LFD_LOG_DIR:-out/pr2/logs}
if [[ $build == 1 ]]; then
    cargo build --release -p lfd_perception -p lfd_registration -p lfd_demo_library -p lfd_trajopt -p lfd_executor
fi
trap stop_all EXIT
echo "==> starting the pipeline (loopback_only=$loopback, logs in $logs/)"
start perception perception_node --ros-args --params-file config/perception.yaml -p loopback_only:=$loopback
start registration registration_node --ros-args --params-file config/registration.yaml -p loopback_only:=$loopback
start demo_library demo_library_node --ros-args --params-file config/demo_library.yaml -p loopback_only:=$loopback -p library:="$library"
start trajopt trajopt_node --ros-args --params-file config/trajopt.yaml -p loopback_only:=$loopback
start executor executor_node --ros-args --params-file config/executor.yaml -p loopback_only:=$loopback
echo "==> running; ExecuteTask at /executor/execute_task. Ctrl-C stops every node."
wait

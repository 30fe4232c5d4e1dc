"""ROS 2 launch file: the simulated PR2, every lfd node, and one knot-tying trial.

The same as ``sim_knot.sh`` for users who have ROS 2 installed (``ros2 launch`` or
``python3 -m launch``); build the binaries first (``cargo build --release``) and run it from
the repository root::

    ros2 launch launch_scripts/sim_knot.launch.py seed:=1 d_pert:=0.03 demos:=1

Arguments: ``seed``, ``d_pert`` (m), ``demos`` (recorded when the library is empty),
``library`` (default ``out/sim_knot/demos.db``), ``bin_dir`` (default ``target/release``),
``loopback_only`` (default ``true``). The trial's last line is ``verdict: ...``; the launch
ends when the trial does.
"""

import os

from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, ExecuteProcess,
                            OpaqueFunction, RegisterEventHandler)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration


def _nodes(context):
    get = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    bin_dir, library, lo = get('bin_dir'), get('library'), get('loopback_only')
    os.makedirs(os.path.dirname(library) or '.', exist_ok=True)

    def node(exe, config, *extra):
        return ExecuteProcess(
            cmd=[os.path.join(bin_dir, exe), '--ros-args', '--params-file', config,
                 '-p', 'loopback_only:=' + lo, *extra],
            name=exe, output='screen')

    nodes = [
        node('sim_node', 'config/sim.yaml', '-p', 'real_time_factor:=0.0', '-p', 'freeze_when_idle:=true'),
        node('perception_node', 'config/perception.yaml'),
        node('registration_node', 'config/registration.yaml'),
        node('demo_library_node', 'config/demo_library.yaml', '-p', 'library:=' + library),
        node('trajopt_node', 'config/trajopt.yaml', '-p', 'self_collision:=false'),
        node('executor_node', 'config/executor.yaml'),
    ]
    trial = ExecuteProcess(
        cmd=['bash', '-c',
             # Record if the library is empty, then run the trial.
             'n=$([ -f "$0" ] && "$1/lfd" demos list --library "$0" | awk \'NR==1{print $1}\' || echo 0); '
             'if [ "${n:-0}" -eq 0 ]; then "$1/demonstrator" --demos "$2" --seed "$3" --ros-args '
             '--params-file config/demonstrator.yaml -p loopback_only:="$5" || exit 1; fi; '
             'exec "$1/knot_trial" --seed "$3" --d-pert "$4" --png out/sim_knot/final_rope.png '
             '--ros-args -p loopback_only:="$5"',
             library, bin_dir, get('demos'), get('seed'), get('d_pert'), lo],
        name='knot_trial', output='screen')
    done = RegisterEventHandler(OnProcessExit(
        target_action=trial, on_exit=[EmitEvent(event=Shutdown(reason='trial finished'))]))
    return nodes + [trial, done]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('seed', default_value='1'),
        DeclareLaunchArgument('d_pert', default_value='0.03'),
        DeclareLaunchArgument('demos', default_value='1'),
        DeclareLaunchArgument('library', default_value='out/sim_knot/demos.db'),
        DeclareLaunchArgument('bin_dir', default_value='target/release'),
        DeclareLaunchArgument('loopback_only', default_value='true'),
        OpaqueFunction(function=_nodes),
    ])

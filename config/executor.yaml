# Parameters of the executor node (lfd_executor's executor_node): the policy loop of paper §4
# behind the ExecuteTask action at ~/execute_task.
# Run: executor_node --ros-args --params-file config/executor.yaml
executor:
  ros__parameters:
    # Restrict DDS to 127.0.0.1. On in tests and simulated launches.
    loopback_only: true
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment (or 0).
    domain_id: -1
    # Service request/reply mapping: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds), basic.
    service_mapping: enhanced
    log_level: info
    # The services of the other nodes.
    perception_service: /perception/get_rope_cloud
    find_nearest_service: /demo_library/find_nearest
    get_demo_service: /demo_library/get
    transfer_service: /registration/transfer_trajectory
    plan_service: /trajopt/plan_follow_trajectory
    # The arms, in the order the demonstrations record them, with their tool frames, joint-name
    # prefixes and driver actions (a PR2 driver's or the simulator's).
    arms: [right, left]
    tool_frames: [r_gripper_tool_frame, l_gripper_tool_frame]
    joint_prefixes: [r_, l_]
    arm_actions: [/r_arm_controller/follow_joint_trajectory, /l_arm_controller/follow_joint_trajectory]
    gripper_actions: [/r_gripper_controller/gripper_cmd, /l_gripper_controller/gripper_cmd]
    # Most segments per goal when the goal's step_limit is 0.
    step_limit: 8
    # Registration preset of the trajectory transfer (msg/RegistrationParams.msg).
    transfer_setting: transfer
    # Penalty on the transfer map's linear part deviating from the identity (x, y, z); overrides
    # the preset's 1e-4, 1e-4, 0.1, with which a straight rope's cloud (no extent across the
    # rope) shears the map: 178 mm between two looks at the same straight rope. 0, 0, 0 = preset.
    transfer_rot_reg: [0.1, 0.1, 0.1]
    # A segment marked "done" is chosen (and ends the task) only while its registration cost
    # is at most this; nearer "done" segments above it are passed over for the next nearest
    # (0 = no limit). The knot's done state costs 5.7e-5 to 1.23e-4 where a trial from a rope
    # perturbed by 3 cm reaches it (offline_replay --costs, seeds 1-12); the former,
    # pulled-tight knot's cost 1.64e-4 to 2.45e-4 against untied ropes.
    done_max_cost: 1.5e-4
    # Mini-segments: a recorded gripper value below this is closed (m); an arm moves in a
    # mini-segment if one of its joints travels more than moved_threshold (rad).
    gripper_closed_below: 0.04
    moved_threshold: 0.02
    # Most demonstration samples per mini-segment handed to trajopt (it resamples further).
    max_waypoints: 40
    # trajopt's mu and d_safe (0 = the trajopt node's own defaults).
    pose_weight: 0.0
    collision_margin: 0.0
    # GripperCommand: the closed position (m) and the closing effort (N).
    gripper_closed_position: 0.0
    gripper_max_effort: 50.0
    # Timeouts (s): per call; execution_timeout is added to each trajectory's duration.
    perception_timeout: 10.0
    lookup_timeout: 120.0
    get_demo_timeout: 10.0
    transfer_timeout: 30.0
    plan_timeout: 60.0
    execution_timeout: 30.0
    gripper_timeout: 10.0
    server_timeout: 10.0
    # A query without a reply is sent again after this many seconds (DDS discovery is not
    # symmetric: the first reply can be lost).
    resend_interval: 3.0
    # visualization_msgs/MarkerArray of each step (latched; empty = off).
    markers_topic: ~/markers

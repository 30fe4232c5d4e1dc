# Parameters of the trajectory optimization node (lfd_trajopt's trajopt_node).
# Run: trajopt_node --ros-args --params-file config/trajopt.yaml
trajopt:
  ros__parameters:
    # Restrict DDS to 127.0.0.1. On in tests and simulated launches; off beside a real robot.
    loopback_only: false
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment (or 0).
    domain_id: -1
    # Service request/reply mapping: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds), basic.
    service_mapping: enhanced
    # error, warn, info, debug, trace
    log_level: info
    # URDF file of the robot, relative to the working directory.
    robot_description: urdf/pr2.urdf
    # A latched std_msgs/String topic whose URDF replaces the file's model ("" = off).
    robot_description_topic: /robot_description
    # The arm chains run from this link to the tool links (joints above it are not planned).
    arm_base_link: torso_lift_link
    right_tool_link: r_gripper_tool_frame
    left_tool_link: l_gripper_tool_frame
    # The current robot configuration (sensor_msgs/JointState).
    joint_states_topic: /joint_states
    # mu of the L1 pose error and d_safe (m), used when a request gives 0.
    pose_weight: 20.0
    collision_margin: 0.01
    # Contacts up to d_safe + this (m) enter the linearized collision term.
    collision_check_distance: 0.04
    # Most QPs per request when a request gives max_iterations 0.
    max_qp_solves: 100
    # Longest joint-space step of the initial trajectory (rad; 0 = keep its steps): every given
    # point is kept and longer steps are cut. 0.03 (rapprentice: 0.1) follows the demonstration
    # closely enough for the simulated knot's tunnel segment (examples/offline_replay.rs).
    resample_max_step: 0.03
    # Fraction of the URDF velocity limits the retimed trajectory may use.
    velocity_scale: 1.0
    # Keep d_safe between one arm and the other arm or the head too. (The simulated PR2 does
    # not collide its arms and the simulated demonstrator's knot brings a hand within a few mm
    # of the other arm, so the simulated launches turn this off.)
    self_collision: true
    # The table as a box (centre, size; base_footprint frame, m); table_size [] = no table.
    # The simulated PR2's table (config/sim.yaml): x 0.45-1.1, y -0.6-0.6, top at 0.75 m --
    # modelled 5 cm lower (top 0.70 m): picking a rope that lies on the table puts the
    # fingertips at the table surface (the tool frame 12 mm below the rope's axis, the finger
    # boxes 2 cm beyond it), which the margin would forbid; the arms stay well above it.
    table_center: [0.775, 0.0, 0.675]
    table_size: [0.65, 1.2, 0.05]
    # Further boxes: flat centre and size triples.
    obstacle_centers: []
    obstacle_sizes: []
    # Print the resolved parameters as one JSON line at start.
    print_parameters: false

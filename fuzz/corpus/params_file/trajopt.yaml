# Parameters of the trajectory optimization node (lfd_trajopt's trajopt_node).
# Run: trajopt_node --ros-args --params-file config/trajopt.yaml
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
trajopt:
  ros__parameters:
    # restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and
    # simulated launches
    loopback_only: false
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0
    domain_id: -1
    # request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds
    # peers), basic
    service_mapping: enhanced
    # log level of this node: error, warn, info, debug or trace
    log_level: info
    # URDF file of the robot (relative to the working directory)
    robot_description: urdf/pr2.urdf
    # latched std_msgs/String topic with a URDF that replaces the file's model (empty = off)
    robot_description_topic: /robot_description
    # link the arm chains start from (the joints above it are not planned)
    arm_base_link: torso_lift_link
    # tool link of the arm named "right"
    right_tool_link: r_gripper_tool_frame
    # tool link of the arm named "left"
    left_tool_link: l_gripper_tool_frame
    # sensor_msgs/JointState topic with the current robot configuration
    joint_states_topic: /joint_states
    # mu, the weight of the L1 pose error when a request gives 0
    pose_weight: 20.0
    # d_safe in metres when a request gives 0
    collision_margin: 0.01
    # also keep d_safe between one arm and the other arm or the head (the simulated launches turn it
    # off: the simulator does not collide the arms, and the simulated knot brings a hand within a
    # few mm of the other arm)
    self_collision: true
    # contacts up to d_safe + this (m) enter the linearization
    collision_check_distance: 0.04
    # most QPs per request when a request gives max_iterations 0
    max_qp_solves: 100
    # most waypoints a request may plan, given and after resampling; more are refused at once
    # (the knot's segments send 40 and plan at most 166)
    max_waypoints: 2000
    # most QPs a request may ask for in max_iterations; more are refused at once
    max_iterations: 1000
    # requests worked on at once, off the thread that takes requests (more wait in order of
    # arrival, up to 64 per worker; beyond that the reply is busy)
    max_concurrent: 2
    # longest joint-space step of the initial trajectory (rad; every given point is kept, longer
    # steps are cut; 0 = keep its steps); 0.03, finer than rapprentice's 0.1, keeps the plan close
    # to the demonstrated path between waypoints
    resample_max_step: 0.03
    # a plan that cannot keep the collision margin is still executed when no link comes nearer an
    # obstacle than this (m): a grasp of a rope lying on the table brings the fingertips within a
    # centimetre of it; its reply says collision_margin_reached false (negative: never)
    min_clearance: 0.005
    # fraction of the URDF velocity limits the retimed trajectory may use
    velocity_scale: 1.0
    # centre of the table box (x, y, z), robot base frame, metres
    # Here: the simulated PR2's table (config/sim.yaml: x 0.45 to 1.1 m, y -0.6 to 0.6 m, top at
    # 0.75 m), modelled 5 cm lower (top at 0.70 m): picking a rope that lies on the table puts the
    # fingertips at the table surface (the tool frame 12 mm below the rope's axis, the finger boxes
    # 2 cm beyond it), which the margin would forbid; the arms stay well above it.
    table_center: [0.775, 0.0, 0.675]
    # size of the table box (x, y, z), metres; empty = no table
    # Here: the simulated PR2's table, modelled 5 cm lower (see table_center).
    table_size: [0.65, 1.2, 0.05]
    # centres of further boxes, flat [x, y, z, x, y, z, ...], robot base frame, metres
    obstacle_centers: []
    # sizes of those boxes, flat [sx, sy, sz, ...], metres
    obstacle_sizes: []
    # print the resolved parameters as one JSON line on stdout at start
    print_parameters: false

# Parameters of the simulated PR2 stand-in (lfd_sim's sim_node).
# Run: sim_node --ros-args --params-file config/sim.yaml
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
sim:
  ros__parameters:
    # restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and
    # simulated launches
    # Here: on, since the simulator runs in simulated launches only.
    loopback_only: true
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0
    domain_id: -1
    # request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds
    # peers), basic
    service_mapping: enhanced
    # log level of this node: error, warn, info, debug or trace
    log_level: info
    # the robot's URDF file (relative to the working directory), also published latched on
    # /robot_description
    urdf_path: urdf/pr2.urdf
    # seed of the start scenario's rope shape and of the camera noise
    seed: 1
    # start with the rope along this polyline file (x y z per line, metres, base_footprint) instead
    # of a seeded shape; "" = seeded shape
    polyline_file: ""
    # simulated seconds per wall second; 0 = as fast as possible
    real_time_factor: 1.0
    # start paused (advance with ~/step, resume with ~/pause false)
    paused: false
    # lockstep: simulated time stands still while no arm trajectory runs and no gripper moves
    # (topics and the camera keep publishing the frozen scene; ~/step still advances), so the rope
    # does not evolve while clients plan
    freeze_when_idle: false
    # with freeze_when_idle: after a command starts the idle robot, time stays frozen this long (s
    # of wall time) so that commands sent together (both arms' trajectories, both grippers) start at
    # the same simulated time
    lockstep_start_window: 0.1
    # rate of /joint_states, /tf and /clock (Hz of simulated time)
    joint_state_rate: 50.0
    # rate of the camera cloud (Hz of simulated time); 0 = off
    camera_rate: 10.0
    # topic of the organized XYZRGB cloud
    camera_topic: /head_mount_kinect/depth_registered/points
    # image width (px), as the head Kinect's
    camera_width: 640
    # image height (px), as the head Kinect's
    camera_height: 480
    # focal length (px), as the head Kinect's
    camera_focal: 525.0
    # depth noise: standard deviation = depth_noise · z² (m)
    depth_noise: 0.0015
    # head tilt of the start pose (rad, down positive); the default puts the table in the camera's
    # view
    head_tilt: 0.95
    # number of rope segments (nodes = segments + 1)
    rope_segments: 80
    # rope length (m)
    rope_length: 1.0
    # rope radius (m)
    rope_radius: 0.005
    # rope mass per metre (kg/m)
    rope_mass_per_length: 0.05
    # bending stiffness EI (N·m²); at 3e-5 a rope stays where it is laid on the table, as a cotton
    # rope does (stiffer ropes spring away from where they are laid)
    rope_bending_stiffness: 0.00003
    # rope–rope Coulomb friction coefficient
    rope_self_friction: 0.5
    # rope–table and rope–robot Coulomb friction coefficient
    rope_contact_friction: 0.5
    # velocity damping rate (1/s)
    rope_damping: 1.0
    # XPBD physics substep (s)
    substep: 0.001
    # XPBD constraint iterations per substep (inextensibility is one tridiagonal solve per
    # iteration)
    iterations: 8
    # table top x range (m, base_footprint)
    table_x: [0.45, 1.1]
    # table top y range (m, base_footprint)
    table_y: [-0.6, 0.6]
    # table top height (m, base_footprint)
    table_top: 0.75
    # cap on the force a grasp exerts on the rope (N), so that two grippers pulling the rope apart
    # cannot exceed it
    max_grasp_force: 5.0
    # how far a held rope node may be pulled from where the jaws hold it before the rope slides in
    # them (m; 0: never slides)
    grasp_slip_distance: 0.05
    # gripper jaw speed (m/s)
    jaw_speed: 0.2
    # default d_pert of ~/perturb (m)
    perturb_distance: 0.05
    # default settling time of ~/perturb (s)
    perturb_settle_time: 1.0

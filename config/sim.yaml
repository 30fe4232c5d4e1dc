# Parameters of the simulated PR2 stand-in (lfd_sim's sim_node).
# Run: sim_node --ros-args --params-file config/sim.yaml
sim:
  ros__parameters:
    # Restrict DDS to 127.0.0.1. On in tests and simulated launches.
    loopback_only: true
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment (or 0).
    domain_id: -1
    # Service request/reply mapping: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds), basic.
    service_mapping: enhanced
    log_level: info
    # The robot model, also published latched on /robot_description.
    urdf_path: urdf/pr2.urdf
    # Start scenario: a seeded random rope shape, or a polyline file (x y z per line).
    seed: 1
    polyline_file: ""
    # Simulated seconds per wall second (0 = as fast as possible); start paused or not.
    real_time_factor: 1.0
    paused: false
    # Lockstep: time stands still while no arm trajectory runs and no gripper moves (the scene
    # is still published; ~/step advances), so the rope does not evolve while clients plan.
    freeze_when_idle: false
    # With freeze_when_idle: after a command starts the idle robot, time stays frozen this long
    # (s of wall time), so commands sent together (both arms, both grippers) start together.
    lockstep_start_window: 0.1
    # /joint_states, /tf and /clock rate, and the camera cloud rate (Hz of simulated time).
    joint_state_rate: 50.0
    camera_rate: 10.0
    camera_topic: /head_mount_kinect/depth_registered/points
    # Head camera: 640x480, f = 525 px, depth noise sigma = depth_noise * z^2.
    camera_width: 640
    camera_height: 480
    camera_focal: 525.0
    depth_noise: 0.0015
    # Head tilt of the start pose (rad, down positive): the table fills the view.
    head_tilt: 0.95
    # The rope: 80 segments of a 1 m rope of radius 5 mm (the prototype's), EI = 3e-5 N m^2
    # (see lfd_sim::rope::RopeParams: stiffer ropes spring away from where they are laid).
    rope_segments: 80
    rope_length: 1.0
    rope_radius: 0.005
    rope_mass_per_length: 0.05
    rope_bending_stiffness: 0.00003
    rope_self_friction: 0.5
    rope_contact_friction: 0.5
    rope_damping: 1.0
    # XPBD: 1 kHz substeps, 8 iterations (inextensibility: one tridiagonal solve per iteration).
    substep: 0.001
    iterations: 8
    # The table (base_footprint): top at 0.75 m, in front of the robot.
    table_x: [0.45, 1.1]
    table_y: [-0.6, 0.6]
    table_top: 0.75
    # Grippers: grasp force cap (two grippers pulling a rope apart cannot exceed it), jaw speed.
    max_grasp_force: 5.0
    jaw_speed: 0.2
    # Defaults of ~/perturb (paper §5): d_pert and the settling time.
    perturb_distance: 0.05
    perturb_settle_time: 1.0

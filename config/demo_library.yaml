# Parameters of the demo_library node (demo_library_node --help-params lists them all).
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
demo_library:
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
    # the library file (SQLite; raw recordings go to <library>.bags/); created if missing
    library: lfd_demos.db
    # perception's GetRopeCloud service, called at LOOK and after each release
    rope_service: /perception/get_rope_cloud
    # raw camera cloud kept with each look in the bag ("" = do not keep); the first LOOK before any
    # frame waits up to look_timeout for one
    camera_topic: /head_mount_kinect/depth_registered/points
    # frame of the recorded tool poses
    base_frame: base_footprint
    # tool frames recorded, one per arm
    tool_frames: [r_gripper_tool_frame, l_gripper_tool_frame]
    # gripper joints, one per arm (same order)
    gripper_joints: [r_gripper_joint, l_gripper_joint]
    # arm names (same order)
    arms: [right, left]
    # prefix of each arm's joint names (same order)
    arm_prefixes: [r_, l_]
    # a gripper is closed below this opening, metres (rapprentice: 0.04)
    gripper_closed_below: 0.04
    # most joint-state samples per second kept in a segment, Hz (0 = every joint state, at the robot's rate)
    max_record_rate: 0.0
    # how long LOOK (and a look after a release) waits for the rope cloud, seconds
    look_timeout: 5.0
    # at START and STOP, how long to wait for a /joint_states message published after the request
    # arrived (by its source timestamp), so that every state the robot sent before it has been
    # received, seconds (0 = take only those already received)
    state_sync_timeout: 1.0
    # find_nearest: with more segments than this, register only the best this-many by shape
    # descriptor (0 = register all). The descriptor is a coarse filter: leave-one-out over a
    # 226-segment library recorded from start layouts, the nearest segment by registration
    # cost was the descriptor's 203rd at worst
    prefilter: 1000

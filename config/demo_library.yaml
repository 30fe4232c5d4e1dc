# Parameters of the demo_library node (demo_library_node --help-params lists them all).
demo_library:
  ros__parameters:
    # The library file (SQLite); raw recordings go to <library>.bags/.
    library: lfd_demos.db
    rope_service: /perception/get_rope_cloud
    # Raw camera cloud kept with each look in the bag ("" = do not keep). The first LOOK
    # before any frame waits up to look_timeout for one.
    camera_topic: /head_mount_kinect/depth_registered/points
    base_frame: base_footprint
    tool_frames: [r_gripper_tool_frame, l_gripper_tool_frame]
    gripper_joints: [r_gripper_joint, l_gripper_joint]
    arms: [right, left]
    arm_prefixes: [r_, l_]
    gripper_closed_below: 0.04
    # Samples per second kept (Hz). 5 Hz keeps a segment's GetDemo reply under RustDDS's
    # unfragmented datagram size (~64 kB on loopback) for segments up to ~25 s: RustDDS 0.15
    # does not deliver reliable samples that need DATA_FRAG (malformed message, seen as
    # "RTPS deserialize error ... failed to fill whole buffer" at the reader).
    max_record_rate: 5.0
    look_timeout: 5.0
    # At START and STOP, wait up to this long (s) for a /joint_states message published after
    # the request arrived: a reliable publisher's earlier states have then all been received,
    # so the first and last samples are the robot's state at START and STOP however late the
    # last ones came (the source timestamps are wall clock: on another host, clock skew).
    state_sync_timeout: 1.0
    # With more segments than this, register only the best this-many by shape descriptor.
    prefilter: 200

# Parameters of the executor node (lfd_executor's executor_node): the policy loop of paper §4
# behind the ExecuteTask action at ~/execute_task.
# Run: executor_node --ros-args --params-file config/executor.yaml
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
executor:
  ros__parameters:
    # restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and
    # simulated launches
    # Here: on, for the simulated launches; set it false beside a real robot.
    loopback_only: true
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0
    domain_id: -1
    # request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds
    # peers), basic
    service_mapping: enhanced
    # log level of this node: error, warn, info, debug or trace
    log_level: info
    # lfd_msgs/srv/GetRopeCloud: the current rope cloud (robot base frame)
    perception_service: /perception/get_rope_cloud
    # lfd_msgs/srv/FindNearestDemo: segments ranked by registration cost
    find_nearest_service: /demo_library/find_nearest
    # lfd_msgs/srv/GetDemo: one stored segment
    get_demo_service: /demo_library/get
    # lfd_msgs/srv/TransferTrajectory: registration + pose warping
    transfer_service: /registration/transfer_trajectory
    # lfd_msgs/srv/PlanFollowTrajectory: trajectory optimization
    plan_service: /trajopt/plan_follow_trajectory
    # arm names (as trajopt and the demonstrations name them)
    arms: [right, left]
    # tool frame of each arm, as recorded with the demonstrations
    tool_frames: [r_gripper_tool_frame, l_gripper_tool_frame]
    # prefix of each arm's joint names (names containing "gripper" excluded)
    joint_prefixes: [r_, l_]
    # control_msgs/action/FollowJointTrajectory server of each arm
    arm_actions: [/r_arm_controller/follow_joint_trajectory, /l_arm_controller/follow_joint_trajectory]
    # control_msgs/action/GripperCommand server of each arm
    gripper_actions: [/r_gripper_controller/gripper_cmd, /l_gripper_controller/gripper_cmd]
    # most steps (segments chosen, missed grasps included) per goal when the goal gives 0; after
    # the last step the robot looks once more, and a "done" state then ends the goal as
    # succeeded: a knot the last step tied counts
    step_limit: 12
    # registration preset of the transfer (see msg/RegistrationParams.msg): rope_transfer fits the
    # map along the rope when scene and demonstration each lie as one open curve
    transfer_setting: rope_transfer
    # penalty on the transfer map's linear part deviating from the identity, per axis (x, y, z),
    # overriding the preset's (rapprentice: 1e-4, 1e-4, 0.1): with those, a straight rope's cloud,
    # which has no extent across the rope, lets the map shear across it; [0, 0, 0] = the preset's
    transfer_rot_reg: [0.1, 0.1, 0.1]
    # a segment marked "done" is chosen (and ends the task) only while its registration cost
    # (unitless) is at most this; nearer done segments above it are passed over for the next
    # nearest segment (0 = no limit); 1.1e-4 lies above a tied knot's cost against the done
    # state (up to 9.8e-5) and below the untied ropes that looked done (1.25e-4 and up)
    done_max_cost: 1.1e-4
    # a segment marked "done" counts only when the segment executed just before it was chosen at
    # a registration cost (unitless) of at most this; after a step executed on a rope far from
    # its demonstration's start the rope can have the knot's look and no knot (0 = no limit);
    # the threads before tied knots cost up to 1.22e-4 on the tuning seeds, before the false
    # successes 1.25e-4 and up
    done_after_max_cost: 1.2e-4
    # with a knot under way (the last segment executed was a standard one past the first), a
    # nearest corrective segment gives way to a standard segment that retries or follows the
    # last one, if that costs at most this fraction more (0 = never): a thread that did not tie
    # leaves the loop and drape laid, and a corrective segment pulls them into a tangle
    # (select::resumes)
    resume_margin: 0.1
    # a segment marked "done" counts only when the scene's rope cloud shows at least as many
    # crossings (clusters of points one strand above the rest) as the segment's look; one that
    # shows fewer is passed over for the next nearest segment: a loop that was never threaded
    # shows fewer crossings than a knot, at a registration cost that can be as low as a tied knot's
    done_crossings: true
    # height above the rope's usual top (the median height of its cloud) from which a point lies
    # on an upper strand, for done_crossings (m): about the rope's diameter, less its sag
    crossing_rise: 0.006
    # whether a standard segment may be chosen more than one index after the segment executed
    # last; false: it is passed over for the next nearest (a retry, the next step or a step
    # back), since the rope after segment k lacks what segment k + 1 does however near it looks
    # to a later segment's start; "done" states and corrective segments have their own rules
    skip_ahead: false
    # when the nearest segment is a standard one that begins its demonstration (segment 0,
    # neither done nor corrective) and costs more than this (unitless), the nearest corrective
    # segment (is_recovery) is chosen instead, if the library holds one: a rope far from where
    # every demonstration begins is laid out first (0 = never)
    recovery_above_cost: 1.2e-4
    # a recorded gripper value below this (m) is a closed gripper (rapprentice: 0.04)
    gripper_closed_below: 0.04
    # an arm moves in a mini-segment if one of its joints travels more (rad)
    moved_threshold: 0.02
    # most demonstration samples per mini-segment given to trajopt (both ends kept)
    max_waypoints: 40
    # trajopt's mu, the weight of the L1 pose error (0 = the planner's default)
    pose_weight: 0.0
    # trajopt's d_safe in metres (0 = the planner's default)
    collision_margin: 0.0
    # GripperCommand position for a closed gripper (m)
    gripper_closed_position: 0.0
    # a gripper that closed to below this opening (m) holds nothing: the grasp missed, the step
    # lets go and ends, and the segment does not count towards a "done" state (0 = never)
    grasp_min_opening: 0.003
    # after a missed grasp, the arms that approached go back along their approach, reversed, to
    # where the step looked from: an open gripper left over the rope hides it from the next
    # look, and the same transfer misses again
    miss_retreat: true
    # when the step after a missed grasp executes the same standard segment, that grasp moves
    # onto the nearest point of the scene's rope cloud within this distance (m), at the
    # demonstrated grasp's height, its approach with it: the same transfer from the same rope
    # would miss again (0 = never; corrective segments snap every grasp already,
    # recovery_grasp_snap)
    retry_grasp_snap: 0.03
    # each grasp of a standard segment that the transfer put farther than 15 mm (horizontally)
    # from every point of the scene's rope cloud would close on nothing: it moves onto the
    # nearest point within this distance (m), at the demonstrated grasp's height, its approach
    # and carry with it; a rope shaped unlike the demonstration's (a loop laid wider, an end
    # drawn shorter) puts a grasp beside its strand or inside a loop (0 = never)
    off_rope_grasp_snap: 0.12
    # a segment whose grasp missed on this many steps in a row is passed over at the next step,
    # for the next in the ranking: from a rope it leaves as it found it, the same segment misses
    # again (0 = never)
    max_repeated_misses: 2
    # before anything moves in a step, a segment whose planned approach leaves a tool farther
    # than this (m) from the grasp that follows is out of that arm's reach (a rope end across
    # the table) and would close on nothing: it is passed over for the next in the ranking,
    # from the same look (0 = never)
    grasp_reach_tolerance: 0.02
    # at most this many segments are passed over in one step for a grasp out of reach
    # (grasp_reach_tolerance) or a plan refused (pass_over_unplannable); the next one executes
    # as planned, or its planning error ends the goal
    max_reach_passes: 8
    # before anything moves in a step, a segment whose plan the planner refuses (a collision
    # margin it cannot keep on the approach) is passed over for the next in the ranking, from
    # the same look, instead of ending the goal
    pass_over_unplannable: true
    # where the grippers may lay rope down, [x_min, x_max, y_min, y_max] in the segments' frame
    # (m; [] = anywhere): a transferred carry that would release the rope beyond it bends, from
    # its grasp on, to release at the region's nearest point (table::keep_places_in); the
    # default is the simulated PR2's table, 3 cm in from its edges: a drape carried past the
    # table's near edge slid the whole rope to the floor
    place_region: [0.48, 1.07, -0.57, 0.57]
    # whether a "done" state counts after the goal went back to an earlier step of a
    # demonstration (a drape after a thread) since it began or since its last corrective
    # segment; off, it is passed over: the earlier step redone on a rope that its later step
    # changed leaves a state no demonstration shows, where the knot's look need not be a knot
    done_after_step_back: false
    # each grasp of a standard segment takes one strand: where the scene's rope points between
    # the jaws (as wide as demonstrated when they closed) reach farther across than one strand,
    # 8 mm, from the point nearest their centre, the grasp moves onto that point along the
    # closing axis, its approach and carry with it, and the jaws open only grasp_narrow_opening
    # before it: jaws open as wide as demonstrated take the tail's tip or a second strand with
    # the strand meant (strand::one_strand)
    grasp_one_strand: true
    # the jaw opening (m) before a grasp that grasp_one_strand moved, at most as wide as
    # demonstrated
    grasp_narrow_opening: 0.02
    # corrective segments (is_recovery) lay what they carry where the demonstration laid it on
    # the table: between a grasp and its release the transferred poses blend from the warped grasp
    # to the demonstrated place
    recovery_places_on_table: true
    # with recovery_places_on_table, each grasp of a corrective segment moves onto the nearest
    # point of the scene's rope cloud within this distance (m), at the demonstrated grasp's
    # height; its approach moves with it (0 = never)
    recovery_grasp_snap: 0.04
    # with recovery_places_on_table, each grasp of a corrective segment that took the demonstrated
    # rope within this distance (m, along the rope) of one of its ends takes the scene's rope as
    # far in from the matching end, before recovery_grasp_snap: the ends are the rope's ends as
    # each cloud shows them (lfd_registration::rope::rope_path, which tells an end from a leaf
    # that a crossing leaves), and the pairing of ends is the one that moves the transferred
    # grasps least (rope_end::take_ends); a transferred grasp meant for an end of a bunched rope
    # lands beside it (0 = never)
    recovery_grasp_ends: 0.12
    # with recovery_places_on_table, each grasp of a corrective segment approaches the rope
    # along the demonstrated grasp's approach axis, turned by the least rotation from the
    # transferred one (its approach and carry turn with it): the map's Jacobian tilts a
    # transferred gripper, and a tilted gripper pressed onto the table holds its fingertips
    # above the rope
    recovery_level_grasps: true
    # GripperCommand max_effort when closing (N)
    gripper_max_effort: 50.0
    # seconds to wait for a rope cloud
    perception_timeout: 10.0
    # seconds to wait for find_nearest (registration against every segment)
    lookup_timeout: 120.0
    # seconds to wait for a stored segment
    get_demo_timeout: 10.0
    # seconds to wait for the trajectory transfer
    transfer_timeout: 30.0
    # seconds to wait for one trajopt plan
    plan_timeout: 60.0
    # seconds beyond a trajectory's duration to wait for the arm drivers
    execution_timeout: 30.0
    # seconds to wait for a gripper command
    gripper_timeout: 10.0
    # seconds to wait for an action server to be discovered
    server_timeout: 10.0
    # a query without a reply is sent again after this many seconds (DDS discovery is not symmetric)
    resend_interval: 3.0
    # visualization_msgs/MarkerArray of each step: scene, demo look cloud, demo and transferred tool
    # paths (empty = off)
    markers_topic: ~/markers

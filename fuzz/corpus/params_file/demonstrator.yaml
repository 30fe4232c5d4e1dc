# Parameters of the simulated human demonstrator (lfd_demonstrator's `demonstrator` binary).
# Run: demonstrator [--demos K] [--seed N] [--variation V] [--recovery] --ros-args --params-file config/demonstrator.yaml
# (the flags override demos, seed, variation and record_recovery).
# The comment above each key is the parameter's description in the node's specs()
# (tests/params_doc.rs checks that they agree).
demonstrator:
  ros__parameters:
    # restrict DDS to 127.0.0.1 (no multicast or traffic on other interfaces); on in tests and
    # simulated launches
    # Here: on, since the simulated demonstrator runs beside the simulator only.
    loopback_only: true
    # DDS domain; -1 = ROS_DOMAIN_ID from the environment, or 0
    domain_id: -1
    # request/reply mapping of services: enhanced (rmw_fastrtps peers), cyclone (rmw_cyclonedds
    # peers), basic
    service_mapping: enhanced
    # log level of this node: error, warn, info, debug or trace
    log_level: info
    # K, the knot demonstrations to record (--demos)
    demos: 1
    # seed of the start-state variation and the camera (--seed)
    seed: 1
    # start states after the first (standard) one: none, moved (shifted up to 2 cm in x and 3 cm in
    # y and turned up to 8°, drawn from seed), perturbed (the paper's protocol, perturb_distance);
    # or layouts: every demonstration from its own start layout (lfd layouts: seed, seed + 1, ...),
    # laid straight first and that recorded as a corrective segment (--variation)
    variation: moved
    # d_pert (m) of variation perturbed
    perturb_distance: 0.02
    # also record one recovery demonstration, marked is_recovery and not is_done (--recovery)
    record_recovery: false
    # with record_recovery, also one straightening (is_recovery) from each of these failure
    # states: polyline files of the rope (x y z per line, m), as /sim/reset reads them
    # Here: three loops laid twisted, left by failed executions (config/failure_states/)
    recovery_states: [config/failure_states/twisted_loop_182.csv, config/failure_states/twisted_loop_230.csv, config/failure_states/twisted_loop_273.csv]
    # with record_recovery, also K corrective segments for an end too short (paper Fig. 4): the
    # rope moved as variation moved draws it, its loop laid with too little tail (not
    # recorded), then the end drawn out to where the knot's loop lays it (recorded,
    # is_recovery) (--short-ends)
    short_ends: 0
    # attempts per demonstration: a knot the judge does not call a trefoil is cancelled and tried
    # again from a new start state
    max_attempts: 3
    # task name given to LOOK
    task: overhand_knot
    # the robot model (relative to the working directory)
    urdf_path: urdf/pr2.urdf
    # the sim node's services: <ns>/reset, perturb, get_rope, judge_knot
    sim_namespace: /sim
    # the demo library's lfd_msgs/srv/RecordDemo service
    record_service: /demo_library/record
    # the demo library's lfd_msgs/srv/ListDemos service (the first contact with the library)
    list_service: /demo_library/list
    # robot joint states (sensor_msgs/JointState)
    joint_states_topic: /joint_states
    # FollowJointTrajectory servers of the left and right arm, in that order
    arm_actions: [/l_arm_controller/follow_joint_trajectory, /r_arm_controller/follow_joint_trajectory]
    # GripperCommand servers of the left and right gripper, in that order
    gripper_actions: [/l_gripper_controller/gripper_cmd, /r_gripper_controller/gripper_cmd]
    # seconds to wait for each service and action server at start
    discovery_timeout: 30.0
    # seconds for a service reply (reset, perturb, get_rope, judge, record)
    service_timeout: 30.0
    # seconds between resends of idempotent queries
    resend_interval: 1.0
    # seconds for an action server to accept a goal
    goal_timeout: 10.0
    # seconds a trajectory's result may come after its nominal duration (wall clock)
    trajectory_timeout: 30.0
    # seconds for a gripper command's result
    gripper_timeout: 20.0
    # seconds to wait for a fresh /joint_states message
    joint_state_timeout: 10.0
    # simulated seconds the rope settles after a reset or perturbation
    settle_time: 0.5

# Parameters of the simulated human demonstrator (lfd_demonstrator's `demonstrator` binary).
# Run: demonstrator [--demos K] [--seed N] [--variation V] [--recovery] --ros-args --params-file config/demonstrator.yaml
# (the flags override demos, seed, variation and record_recovery).
demonstrator:
  ros__parameters:
    # Restrict DDS to 127.0.0.1. On in tests and simulated launches.
    loopback_only: true
    domain_id: -1
    service_mapping: enhanced
    log_level: info
    # K knot demonstrations; start states after the first (standard straight rope): none,
    # moved (<= 2 cm, 3 cm, 8 deg, drawn from seed), perturbed (paper protocol, perturb_distance).
    demos: 1
    seed: 1
    variation: moved
    perturb_distance: 0.02
    # Also record one recovery demonstration (is_recovery, not is_done).
    record_recovery: false
    # A knot the judge does not call a trefoil is cancelled and tried again from a new start.
    max_attempts: 3
    task: overhand_knot
    urdf_path: urdf/pr2.urdf
    # DDS names.
    sim_namespace: /sim
    record_service: /demo_library/record
    list_service: /demo_library/list
    joint_states_topic: /joint_states
    arm_actions: [/l_arm_controller/follow_joint_trajectory, /r_arm_controller/follow_joint_trajectory]
    gripper_actions: [/l_gripper_controller/gripper_cmd, /r_gripper_controller/gripper_cmd]
    # Timeouts (s, wall clock): discovery of each server, service replies, resends of
    # idempotent queries, goal acceptance, trajectory results beyond their duration, gripper
    # results, a fresh /joint_states message.
    discovery_timeout: 30.0
    service_timeout: 30.0
    resend_interval: 1.0
    goal_timeout: 10.0
    trajectory_timeout: 30.0
    gripper_timeout: 20.0
    joint_state_timeout: 10.0
    # Simulated seconds the rope settles after a reset or perturbation.
    settle_time: 0.5

//! The sim node's logic without DDS: messages it publishes and bad service requests.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_msgs::geometry_msgs::Point;
use lfd_msgs::sim::{SimPerturbRequest, SimResetRequest};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_sim::node;
use lfd_sim::sim::{Sim, SimParams};

fn sim() -> Sim {
    let model =
        RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
            .unwrap();
    Sim::seeded(SimParams::default(), model, 2).unwrap()
}

#[test]
fn joint_states_and_tf_cover_the_robot() {
    let s = sim();
    let js = node::joint_state(&s);
    assert_eq!(js.name.len(), s.robot.model.dof());
    assert!(js.name.iter().any(|n| n == "r_gripper_joint"));
    let (dynamic, fixed) = node::tf_messages(&s);
    let children: Vec<&str> = dynamic
        .transforms
        .iter()
        .chain(&fixed.transforms)
        .map(|t| t.child_frame_id.as_str())
        .collect();
    for link in [
        "r_gripper_tool_frame",
        "l_gripper_tool_frame",
        "head_mount_kinect_rgb_optical_frame",
        "torso_lift_link",
    ] {
        assert!(children.contains(&link), "{link} missing from TF");
    }
    // Every link but the root has exactly one parent transform.
    assert_eq!(children.len(), s.robot.model.link_names().len() - 1);
    assert!(dynamic
        .transforms
        .iter()
        .any(|t| t.child_frame_id == "r_shoulder_pan_link"));
    assert!(fixed
        .transforms
        .iter()
        .any(|t| t.child_frame_id == "head_mount_kinect_rgb_optical_frame"));
}

#[test]
fn the_camera_cloud_is_organized_xyzrgb_with_nan_misses() {
    let mut s = sim();
    let f = s.render();
    let m = node::cloud_message(
        &f,
        "head_mount_kinect_rgb_optical_frame",
        node::sim_time(1.5),
    );
    assert_eq!(
        (m.width, m.height, m.point_step, m.row_step),
        (640, 480, 32, 640 * 32)
    );
    assert!(!m.is_dense);
    assert_eq!(m.data.len(), 640 * 480 * 32);
    assert_eq!(
        m.fields
            .iter()
            .map(|f| (f.name.as_str(), f.offset))
            .collect::<Vec<_>>(),
        vec![("x", 0), ("y", 4), ("z", 8), ("rgb", 16)]
    );
    lfd_ros::cloud2::decode(&m).expect("the perception node's decoder reads it");
    let mut nan = 0;
    let mut red = 0;
    for k in 0..640 * 480 {
        let x = f32::from_le_bytes(m.data[32 * k..32 * k + 4].try_into().unwrap());
        let rgb = u32::from_le_bytes(m.data[32 * k + 16..32 * k + 20].try_into().unwrap());
        if x.is_nan() {
            nan += 1;
        }
        if rgb == (200 << 16 | 30 << 8 | 30) {
            red += 1;
        }
    }
    assert!(nan > 1000 && red > 500, "nan {nan} red {red}");
    assert_eq!(
        (m.header.stamp.sec, m.header.stamp.nanosec),
        (1, 500_000_000)
    );
}

#[test]
fn bad_requests_get_success_false_and_a_message() {
    let mut s = sim();
    let before = s.world.rope.x.clone();
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            polyline_file: "/nonexistent/rope.txt".into(),
            ..SimResetRequest::default()
        },
    );
    assert!(
        !r.success && r.message.contains("/nonexistent/rope.txt"),
        "{}",
        r.message
    );
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            shape: vec![
                Point {
                    x: f64::NAN,
                    y: 0.0,
                    z: 0.0,
                },
                Point::default(),
            ],
            ..SimResetRequest::default()
        },
    );
    assert!(!r.success, "{}", r.message);
    assert_eq!(
        s.world.rope.x, before,
        "a failed reset must not change the rope"
    );
    let r = node::handle_perturb(
        &mut s,
        &SimPerturbRequest {
            distance: -1.0,
            ..SimPerturbRequest::default()
        },
        0.05,
        1.0,
    );
    assert!(
        !r.success && r.message.contains("distance"),
        "{}",
        r.message
    );
    // Good ones work.
    let r = node::handle_reset(
        &mut s,
        &SimResetRequest {
            seed: 9,
            ..SimResetRequest::default()
        },
    );
    assert!(r.success, "{}", r.message);
    assert_ne!(s.world.rope.x, before);
    let j = node::handle_judge(&s);
    assert!(j.success);
    assert_eq!(j.kind, "unknot");
    let rope = node::handle_get_rope(&s);
    assert_eq!(rope.nodes.len(), 81);
    assert!(rope.held_left.is_empty() && rope.held_right.is_empty());
}

/// A goal for arm 0 moving its first joint by `dq` in one second, stamped `stamp` s (0 = now).
fn stamped_goal(
    s: &Sim,
    stamp: f64,
    dq: f64,
) -> (lfd_msgs::control_msgs::FollowJointTrajectoryGoal, f64) {
    use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
    let names = s.robot.arm_joint_names(Arm::Left);
    let q: Vec<f64> = s
        .robot
        .arm_joint_indices(Arm::Left)
        .iter()
        .map(|&i| s.robot.q[i])
        .collect();
    let mut goal_q = q.clone();
    goal_q[0] += dq;
    let goal = lfd_msgs::control_msgs::FollowJointTrajectoryGoal {
        trajectory: JointTrajectory {
            header: lfd_msgs::std_msgs::Header {
                stamp: node::sim_time(stamp),
                frame_id: String::new(),
            },
            joint_names: names,
            points: vec![JointTrajectoryPoint {
                positions: goal_q,
                time_from_start: lfd_msgs::builtin_interfaces::Duration::from_secs_f64(1.0),
                ..Default::default()
            }],
        },
        ..Default::default()
    };
    (goal, q[0])
}

#[test]
fn a_stamped_goal_starts_at_its_stamp_as_on_a_ros_controller() {
    let first = |s: &Sim| s.robot.q[s.robot.arm_joint_indices(Arm::Left)[0]];
    // Stamped 0.5 s ahead: the arm holds still until then, then takes its second.
    let mut s = sim();
    let (goal, q0) = stamped_goal(&s, s.time() + 0.5, 0.2);
    s.robot
        .start(node::trajectory_from_goal(&s, Arm::Left, &goal).unwrap());
    s.step(0.45);
    assert!(
        (first(&s) - q0).abs() < 1e-9,
        "moved before its start: {}",
        first(&s) - q0
    );
    s.step(0.55);
    let half = first(&s) - q0;
    assert!((0.08..0.12).contains(&half), "half way at 1.0 s: {half}");
    s.step(1.0);
    assert!((first(&s) - q0 - 0.2).abs() < 1e-3, "{}", first(&s) - q0);

    // A zero stamp starts now: half way after half a second.
    let mut s = sim();
    let (goal, q0) = stamped_goal(&s, 0.0, 0.2);
    s.robot
        .start(node::trajectory_from_goal(&s, Arm::Left, &goal).unwrap());
    s.step(0.5);
    let half = first(&s) - q0;
    assert!((0.08..0.12).contains(&half), "half way at 0.5 s: {half}");

    // Stamped half a second in the past: started half way in, so the arm hurries (at its
    // velocity limit) where a goal stamped now creeps; ended before now: OLD_HEADER_TIMESTAMP.
    let moved_after = |stamp_back: Option<f64>| {
        let mut s = sim();
        s.step(2.0);
        let stamp = stamp_back.map_or(0.0, |b| s.time() - b);
        let (goal, q0) = stamped_goal(&s, stamp, 0.2);
        s.robot
            .start(node::trajectory_from_goal(&s, Arm::Left, &goal).unwrap());
        s.step(0.02);
        first(&s) - q0
    };
    let (now, late) = (moved_after(None), moved_after(Some(0.5)));
    assert!(
        late > 2.0 * now && now > 0.0,
        "20 ms in: {late} (stamped 0.5 s back) vs {now} (now)"
    );
    let mut s = sim();
    s.step(2.0);
    let (goal, _) = stamped_goal(&s, s.time() - 1.5, 0.2);
    let e = node::trajectory_from_goal(&s, Arm::Left, &goal).unwrap_err();
    assert_eq!(
        e.code,
        lfd_sim::robot::error_code::OLD_HEADER_TIMESTAMP,
        "{}",
        e.message
    );
}

/// Steps `shared`'s simulator by 20 ms until `stop` is set (the node's stepping thread).
fn stepping(
    shared: std::sync::Arc<lfd_sim::driver::Shared>,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        while !stop.load(std::sync::atomic::Ordering::Relaxed) {
            shared.lock().step(0.02);
            std::thread::yield_now();
        }
    })
}

#[test]
fn the_arm_goal_handler_checks_runs_preempts_and_cancels_without_dds() {
    use lfd_msgs::control_msgs::{FollowJointTrajectory, FollowJointTrajectoryResult};
    use lfd_ros::goals::GoalHandler;
    use lfd_ros::ros2_client::action::GoalEndStatus;
    use lfd_sim::driver::{ArmGoals, Shared};
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    let s = sim();
    let (goal, q0) = stamped_goal(&s, 0.0, 0.2);
    let shared = Arc::new(Shared::new(s, false, std::time::Duration::ZERO));
    let arm = ArmGoals {
        shared: shared.clone(),
        arm: Arm::Left,
    };
    // A goal naming the wrong joints is refused with the controller's code.
    let mut bad = goal.clone();
    bad.trajectory.joint_names[0] = "r_shoulder_pan_joint".into();
    let e = GoalHandler::<FollowJointTrajectory>::check(&arm, &bad, false).unwrap_err();
    assert_eq!(e.error_code, FollowJointTrajectoryResult::INVALID_JOINTS);
    GoalHandler::<FollowJointTrajectory>::check(&arm, &goal, false).unwrap();
    let preempted = GoalHandler::<FollowJointTrajectory>::preempted(&arm, &goal);
    assert_eq!(preempted.error_string, "preempted by a new goal");

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let stepper = stepping(shared.clone(), stop.clone());
    // Run to the end: the arm's first joint moves by 0.2 rad.
    let (_cancel_tx, cancel) = tokio::sync::watch::channel(false);
    let (fb, _fb_rx) = tokio::sync::mpsc::unbounded_channel();
    let (status, result) = rt.block_on(arm.run(goal.clone(), cancel, fb.clone()));
    assert_eq!(status, GoalEndStatus::Succeeded, "{result:?}");
    let first = |s: &Sim| s.robot.q[s.robot.arm_joint_indices(Arm::Left)[0]];
    assert!((first(&shared.lock()) - (q0 + 0.2)).abs() < 5e-3);
    // A cancel stops the arm where it is and ends the goal canceled.
    let (back, _) = stamped_goal(&shared.lock(), 0.0, -0.2);
    let (cancel_tx, cancel) = tokio::sync::watch::channel(false);
    cancel_tx.send(true).unwrap();
    let (status, result) = rt.block_on(arm.run(back, cancel, fb));
    assert_eq!(
        (status, result.error_string.as_str()),
        (GoalEndStatus::Canceled, "canceled")
    );
    assert!(matches!(
        shared.lock().robot.status(Arm::Left),
        lfd_sim::robot::ArmStatus::Idle
    ));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    stepper.join().unwrap();
}

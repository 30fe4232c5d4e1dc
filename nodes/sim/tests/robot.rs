//! The simulated robot: trajectories move the joints under velocity limits and finish with
//! joint_trajectory_controller's codes; the grippers follow the tool frames; a gripper closed
//! around the rope holds it while the arm moves (the rope follows); the head camera sees the
//! rope on the table.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::ik::{solve, IkOptions};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_sim::camera::Surface;
use lfd_sim::robot::{error_code, ArmStatus, JointTrajectory, TrajectoryPoint};
use lfd_sim::script::tool_rotation;
use lfd_sim::sim::{Sim, SimParams};
use nalgebra::{Isometry3, Translation3, Vector3};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

fn sim() -> Sim {
    let mut params = SimParams::default();
    params.camera.depth_noise = 0.0;
    let shape = vec![[0.75, -0.45, 0.755], [0.75, 0.55, 0.755]];
    Sim::new(params, model(), &shape, 3).unwrap()
}

fn goal(s: &Sim, arm: Arm, points: &[(f64, Vec<f64>)]) -> JointTrajectory {
    JointTrajectory {
        joint_names: s.robot.arm_joint_names(arm),
        points: points
            .iter()
            .map(|(t, q)| TrajectoryPoint {
                time: *t,
                positions: q.clone(),
                velocities: Vec::new(),
            })
            .collect(),
    }
}

fn arm_q(s: &Sim, arm: Arm) -> Vec<f64> {
    s.robot
        .arm_joint_indices(arm)
        .iter()
        .map(|&i| s.robot.q[i])
        .collect()
}

/// The arm configuration putting the tool at `target` (IK from the current configuration).
fn ik(s: &Sim, arm: Arm, target: &Isometry3<f64>) -> Vec<f64> {
    let tip = arm.tool_frame();
    let vars = s.robot.arm_joint_indices(arm).to_vec();
    let sol = solve(
        &s.robot.model,
        tip,
        target,
        &vars,
        &s.robot.q,
        &IkOptions::default(),
    )
    .unwrap();
    assert!(
        sol.position_error < 3e-3 && sol.rotation_error < 2e-2,
        "IK failed: {sol:?}"
    );
    vars.iter().map(|&i| sol.q[i]).collect()
}

fn run_until_done(s: &mut Sim, arm: Arm, max: f64) -> Result<(), lfd_sim::robot::TrajectoryError> {
    let mut t = 0.0;
    while t < max {
        s.step(0.02);
        t += 0.02;
        if let ArmStatus::Done(r) = s.robot.status(arm) {
            return r;
        }
    }
    panic!("the trajectory did not finish in {max} s");
}

#[test]
fn a_trajectory_moves_the_arm_and_the_tool_frame_and_succeeds() {
    let mut s = sim();
    let start = arm_q(&s, Arm::Right);
    let mut target = start.clone();
    target[0] -= 0.4; // shoulder pan
    target[3] += 0.5; // elbow flex
    let tool0 = s.robot.tool_pose(Arm::Right);
    let traj = s
        .robot
        .validate(
            Arm::Right,
            &goal(
                &s,
                Arm::Right,
                &[(1.0, target.clone()), (2.0, target.clone())],
            ),
        )
        .unwrap();
    s.robot.start(traj);
    // Half way the arm is between start and target.
    s.step(0.5);
    let mid = arm_q(&s, Arm::Right);
    assert!(
        mid[0] < start[0] - 0.1 && mid[0] > target[0] + 0.1,
        "{mid:?}"
    );
    run_until_done(&mut s, Arm::Right, 5.0).unwrap();
    let end = arm_q(&s, Arm::Right);
    for k in 0..7 {
        assert!(
            (end[k] - target[k]).abs() <= 0.02,
            "joint {k}: {} vs {}",
            end[k],
            target[k]
        );
    }
    // The tool frame (and the simulated gripper) moved as FK says.
    let fk = s
        .robot
        .model
        .link_pose(&s.robot.q, "r_gripper_tool_frame")
        .unwrap();
    assert!(
        (s.robot.tool_pose(Arm::Right).translation.vector - fk.translation.vector).norm() < 1e-12
    );
    assert!((tool0.translation.vector - fk.translation.vector).norm() > 0.05);
    assert!((s.world.grippers[1].pose.translation.vector - fk.translation.vector).norm() < 1e-9);
    // The other arm did not move.
    assert_eq!(s.robot.status(Arm::Left), ArmStatus::Idle);
}

#[test]
fn joints_move_no_faster_than_their_velocity_limits() {
    let mut s = sim();
    let start = arm_q(&s, Arm::Right);
    let mut target = start.clone();
    target[0] -= 1.0;
    let traj = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(0.1, target.clone())]))
        .unwrap();
    s.robot.start(traj);
    let i = s.robot.arm_joint_indices(Arm::Right)[0];
    let vmax = s.robot.model.joints()[i].velocity;
    let mut prev = s.robot.q[i];
    let mut code = None;
    for _ in 0..200 {
        s.step(0.01);
        let q = s.robot.q[i];
        assert!(
            (q - prev).abs() <= vmax * 0.01 + 1e-12,
            "moved {} in 10 ms (limit {vmax} rad/s)",
            (q - prev).abs()
        );
        prev = q;
        if let ArmStatus::Done(r) = s.robot.status(Arm::Right) {
            code = Some(r.err().map(|e| e.code));
            break;
        }
    }
    // 1 rad at ~2 rad/s takes ~0.5 s: within 0.1 s + 1 s goal time tolerance it arrives.
    assert_eq!(
        code,
        Some(None),
        "should succeed late but within the goal time tolerance"
    );
    // 3 rad in 0.1 s plus a tolerance of 0.2 s cannot be reached.
    s.robot.controller.goal_time_tolerance = 0.2;
    let mut far = arm_q(&s, Arm::Right);
    far[4] += 3.0; // forearm roll (continuous)
    let traj = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(0.1, far)]))
        .unwrap();
    s.robot.start(traj);
    let r = run_until_done(&mut s, Arm::Right, 5.0);
    assert_eq!(r.unwrap_err().code, error_code::GOAL_TOLERANCE_VIOLATED);
}

#[test]
fn invalid_goals_get_the_controller_error_codes() {
    let s = sim();
    let q = arm_q(&s, Arm::Right);
    let ok = goal(&s, Arm::Right, &[(1.0, q.clone())]);
    assert!(s.robot.validate(Arm::Right, &ok).is_ok());
    // Left-arm names sent to the right arm.
    let wrong = JointTrajectory {
        joint_names: s.robot.arm_joint_names(Arm::Left),
        ..ok.clone()
    };
    assert_eq!(
        s.robot.validate(Arm::Right, &wrong).unwrap_err().code,
        error_code::INVALID_JOINTS
    );
    let mut dup = ok.clone();
    dup.joint_names[1] = dup.joint_names[0].clone();
    assert_eq!(
        s.robot.validate(Arm::Right, &dup).unwrap_err().code,
        error_code::INVALID_JOINTS
    );
    let mut short = ok.clone();
    short.joint_names.pop();
    assert_eq!(
        s.robot.validate(Arm::Right, &short).unwrap_err().code,
        error_code::INVALID_JOINTS
    );
    // Times not strictly increasing.
    let same = goal(&s, Arm::Right, &[(1.0, q.clone()), (1.0, q.clone())]);
    let e = s.robot.validate(Arm::Right, &same).unwrap_err();
    assert_eq!(e.code, error_code::INVALID_GOAL);
    assert!(e.message.contains("increase"), "{}", e.message);
    // Outside a limit (elbow flex ≤ 0 on the PR2).
    let mut bad = q.clone();
    bad[3] = 1.0;
    let e = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(1.0, bad)]))
        .unwrap_err();
    assert_eq!(e.code, error_code::INVALID_GOAL);
    assert!(e.message.contains("r_elbow_flex_joint"), "{}", e.message);
    // Wrong point size, empty trajectory.
    let mut size = ok.clone();
    size.points[0].positions.pop();
    assert_eq!(
        s.robot.validate(Arm::Right, &size).unwrap_err().code,
        error_code::INVALID_GOAL
    );
    let empty = goal(&s, Arm::Right, &[]);
    assert_eq!(
        s.robot.validate(Arm::Right, &empty).unwrap_err().code,
        error_code::INVALID_GOAL
    );
    // Reordered names are fine (matched by name).
    let mut perm = ok.clone();
    perm.joint_names.swap(0, 1);
    perm.points[0].positions.swap(0, 1);
    assert!(s.robot.validate(Arm::Right, &perm).is_ok());
}

#[test]
fn a_gripper_closed_on_the_rope_holds_it_while_the_arm_lifts() {
    let mut s = sim();
    for _ in 0..20 {
        s.step(0.05);
    }
    let node = s.world.rope.x[36]; // y ≈ 0
    let rot = tool_rotation(-Vector3::z(), Vector3::x());
    let above = Isometry3::from_parts(Translation3::from(node + Vector3::new(0.0, 0.0, 0.1)), rot);
    let at = Isometry3::from_parts(
        Translation3::from(node - Vector3::new(0.0, 0.0, 0.012)),
        rot,
    );
    let q_above = ik(&s, Arm::Right, &above);
    let traj = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(3.0, q_above)]))
        .unwrap();
    s.robot.start(traj);
    run_until_done(&mut s, Arm::Right, 6.0).unwrap();
    let q_at = ik(&s, Arm::Right, &at);
    let traj = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(1.5, q_at)]))
        .unwrap();
    s.robot.start(traj);
    run_until_done(&mut s, Arm::Right, 4.0).unwrap();
    let out = s.command_gripper(Arm::Right, 0.0, 0.0);
    let held = out.grasp.unwrap().nodes;
    assert!(held.contains(&36), "held {held:?}");
    s.step(0.6);
    // The gripper joint stopped at the rope's diameter.
    let gj = s.robot.model.joint_index("r_gripper_joint").unwrap();
    assert!(
        (s.robot.q[gj] - 0.01).abs() < 1e-9,
        "gripper joint {}",
        s.robot.q[gj]
    );
    let lift = Isometry3::from_parts(
        Translation3::from(node + Vector3::new(-0.05, 0.0, 0.12)),
        rot,
    );
    let q_lift = ik(&s, Arm::Right, &lift);
    let traj = s
        .robot
        .validate(Arm::Right, &goal(&s, Arm::Right, &[(2.0, q_lift)]))
        .unwrap();
    s.robot.start(traj);
    run_until_done(&mut s, Arm::Right, 5.0).unwrap();
    let p = s.world.rope.x[36];
    assert!(
        p.z > node.z + 0.1,
        "the rope did not follow: node 36 at {p:?}"
    );
    assert!(
        (p - (node + Vector3::new(-0.05, 0.0, 0.12))).norm() < 0.02,
        "node 36 at {p:?}"
    );
    // Closing the other gripper in the air grasps nothing.
    let out = s.command_gripper(Arm::Left, 0.0, 0.0);
    assert!(out.grasp.unwrap().nodes.is_empty());
    assert_eq!(out.final_opening, 0.0);
}

#[test]
fn the_head_camera_sees_the_rope_on_the_table() {
    let mut s = sim();
    let f = s.render();
    let count = |k: Surface| f.surface.iter().filter(|x| **x == k).count();
    assert!(
        count(Surface::Rope) > 1000,
        "{} rope pixels",
        count(Surface::Rope)
    );
    assert!(count(Surface::Table) > 100_000);
    // The optical axis points at the table in front of the robot.
    let p = s.camera_pose();
    let z = p.rotation * Vector3::z();
    let t = (0.75 - p.translation.z) / z.z;
    let hit = p.translation.vector + z * t;
    assert!(
        hit.x > 0.6 && hit.x < 1.0 && hit.y.abs() < 0.2,
        "looks at {hit:?}"
    );
}

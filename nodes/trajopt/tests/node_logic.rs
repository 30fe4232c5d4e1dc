//! The node's request handling without DDS: a valid request from a synthetic sweep, the
//! resampling and retiming, continuous-joint wrap-around, and bad requests.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_msgs::builtin_interfaces::Duration;
use lfd_msgs::geometry_msgs::PoseArray;
use lfd_msgs::lfd::{PlanFollowTrajectoryRequest, PlanFollowTrajectoryResponse};
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::RobotModel;
use lfd_trajopt::node::{
    configuration_from_joint_state, handle_plan, obstacles_from_params, Planner,
};
use lfd_trajopt::{scenario, ScoOptions};

fn planner() -> Planner {
    let model =
        RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
            .unwrap();
    let obstacles =
        obstacles_from_params(&[0.85, 0.0, 0.675], &[0.8, 1.4, 0.05], &[], &[]).unwrap();
    Planner::new(
        model,
        "torso_lift_link",
        "r_gripper_tool_frame",
        "l_gripper_tool_frame",
        obstacles,
        ScoOptions::default(),
    )
    .unwrap()
}

/// A request for `arms` from the synthetic sweep: targets from the ground truth, the
/// initial trajectory offset from it, 0.1 s per point.
fn request(p: &Planner, arms: &[&str], steps: usize, offset: f64) -> PlanFollowTrajectoryRequest {
    let (prob, _) = scenario::sweep(&p.model, arms, steps, offset, vec![]).unwrap();
    let mut names = Vec::new();
    for a in arms {
        names.extend(scenario::pr2_arm(a).unwrap().0);
    }
    names.push("torso_lift_joint".into());
    let torso = p.model.joint_index("torso_lift_joint").unwrap();
    let points = prob
        .init
        .iter()
        .enumerate()
        .map(|(t, row)| {
            let mut positions = row.clone();
            positions.push(prob.base[t][torso]);
            JointTrajectoryPoint {
                positions,
                time_from_start: Duration {
                    sec: (t / 10) as i32,
                    nanosec: (t % 10) as u32 * 100_000_000,
                },
                ..Default::default()
            }
        })
        .collect();
    PlanFollowTrajectoryRequest {
        arms: arms.iter().map(|a| a.to_string()).collect(),
        target_poses: prob
            .arms
            .iter()
            .map(|a| PoseArray {
                header: Header {
                    frame_id: "base_footprint".into(),
                    ..Default::default()
                },
                poses: a
                    .targets
                    .iter()
                    .map(lfd_ros::convert::iso_to_pose)
                    .collect(),
            })
            .collect(),
        initial: JointTrajectory {
            joint_names: names,
            points,
            ..Default::default()
        },
        pose_weight: 0.0,
        collision_margin: 0.0,
        max_iterations: 0,
        use_current_state: false,
    }
}

fn seconds(d: &Duration) -> f64 {
    f64::from(d.sec) + f64::from(d.nanosec) * 1e-9
}

fn check_limits_and_timing(p: &Planner, r: &PlanFollowTrajectoryResponse) {
    let joints: Vec<_> = r
        .trajectory
        .joint_names
        .iter()
        .map(|n| p.model.joint(n).unwrap().clone())
        .collect();
    let pts = &r.trajectory.points;
    for w in pts.windows(2) {
        let dt = seconds(&w[1].time_from_start) - seconds(&w[0].time_from_start);
        assert!(dt > 0.0);
        for (j, joint) in joints.iter().enumerate() {
            let v = (w[1].positions[j] - w[0].positions[j]).abs() / dt;
            assert!(
                v <= joint.velocity * (1.0 + 1e-9),
                "{}: {v} > {}",
                joint.name,
                joint.velocity
            );
        }
    }
    for pt in pts {
        for (j, joint) in joints.iter().enumerate() {
            let x = pt.positions[j];
            assert!(joint.is_continuous() || (x >= joint.lower && x <= joint.upper));
            assert!(pt.velocities[j].abs() <= joint.velocity * (1.0 + 1e-9));
        }
    }
}

#[test]
fn plans_a_reachable_single_arm_request() {
    let p = planner();
    let req = request(&p, &["right"], 30, 0.1);
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    assert!(r.collision_margin_reached);
    assert_eq!(
        r.trajectory.joint_names,
        scenario::pr2_arm("right").unwrap().0
    );
    assert_eq!(r.trajectory.header.frame_id, "base_footprint");
    assert_eq!(r.pose_errors.len(), 1);
    assert!(r.min_distance > 0.01 && r.min_distance.is_finite());
    // Resampled to ≤ 0.1 rad per step: at least as many points as the arc length needs.
    let pts = &r.trajectory.points;
    assert!(pts.len() >= 2);
    check_limits_and_timing(&p, &r);
    // Every resampled target is tracked within 1 mm: the tool at the last point is at the
    // last target.
    let short = right_tool_short_of_last_target(&p, &req, &r);
    assert!(short < 1e-3);
    assert_eq!(r.end_position_errors.len(), 1);
    assert!(
        (r.end_position_errors[0] - short).abs() < 1e-6,
        "{:?} {short}",
        r.end_position_errors
    );
    // The demonstration's timing is a lower bound on the durations.
    let total = seconds(&pts[pts.len() - 1].time_from_start);
    assert!(total >= 2.9 - 1e-6, "{total}");
    assert!(r.message.contains("max position error"), "{}", r.message);
}

#[test]
fn plans_both_arms_together() {
    let p = planner();
    let req = request(&p, &["left", "right"], 12, 0.05);
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    assert_eq!(r.trajectory.joint_names.len(), 14);
    assert!(r.trajectory.joint_names[0].starts_with("l_"));
    assert_eq!(r.pose_errors.len(), 2);
    check_limits_and_timing(&p, &r);
}

#[test]
fn continuous_joints_wrap_around() {
    let p = planner();
    let mut req = request(&p, &["right"], 10, 0.0);
    // Write the wrist roll (continuous) of every other point shifted by ±2π: the same
    // poses, an apparent jump of 2π between neighbours.
    let wr = 6;
    for (t, pt) in req.initial.points.iter_mut().enumerate() {
        if t % 2 == 1 {
            pt.positions[wr] += if pt.positions[wr] > 0.0 {
                -std::f64::consts::TAU
            } else {
                std::f64::consts::TAU
            };
        }
    }
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    for w in r.trajectory.points.windows(2) {
        assert!(
            (w[1].positions[wr] - w[0].positions[wr]).abs() < 0.5,
            "jump in wrist roll"
        );
    }
}

#[test]
fn starts_from_the_current_joint_state() {
    let p = planner();
    let req = request(&p, &["right"], 10, 0.0);
    let names = req.initial.joint_names.clone();
    let js = JointState {
        name: names
            .iter()
            .cloned()
            .chain(["fl_caster_rotation_joint".to_string()])
            .collect(),
        position: req.initial.points[0]
            .positions
            .iter()
            .map(|v| v - 0.01)
            .chain([0.3])
            .collect(),
        ..Default::default()
    };
    let current = configuration_from_joint_state(&p.model, None, &js).unwrap();
    let mut req2 = req.clone();
    req2.use_current_state = true;
    let r = handle_plan(&p, Some(&current), &req2);
    assert!(r.success, "{}", r.message);
    for (j, v) in r.trajectory.points[0].positions.iter().enumerate() {
        assert!((v - js.position[j]).abs() < 1e-12);
    }
    // Without a joint state it says so.
    let r = handle_plan(&p, None, &req2);
    assert!(
        !r.success && r.message.contains("/joint_states"),
        "{}",
        r.message
    );
}

#[test]
fn targets_in_the_table_keep_the_margin_and_report_the_error() {
    let p = planner();
    let mut req = request(&p, &["right"], 20, 0.05);
    req.collision_margin = 0.02;
    let n = req.target_poses[0].poses.len();
    for (t, pose) in req.target_poses[0].poses.iter_mut().enumerate() {
        let s = t as f64 / (n - 1) as f64;
        pose.position.z -= 0.45 * (std::f64::consts::PI * s).sin().powi(2);
    }
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    assert!(r.min_distance >= 0.02 - 1e-4, "{}", r.min_distance);
    assert!(r.pose_errors[0] > 0.1, "{:?}", r.pose_errors);
}

/// How far (m) the right tool ends, at the plan's last point, from the request's last target.
fn right_tool_short_of_last_target(
    p: &Planner,
    req: &PlanFollowTrajectoryRequest,
    r: &lfd_msgs::lfd::PlanFollowTrajectoryResponse,
) -> f64 {
    let pts = &r.trajectory.points;
    let mut q = p.model.zero_configuration();
    q[p.model.joint_index("torso_lift_joint").unwrap()] = 0.15;
    let q = p
        .model
        .configuration_from_names(&q, &r.trajectory.joint_names, &pts[pts.len() - 1].positions)
        .unwrap();
    let tool = p.model.link_pose(&q, "r_gripper_tool_frame").unwrap();
    let goal = lfd_ros::convert::pose_to_iso(req.target_poses[0].poses.last().unwrap()).unwrap();
    (tool.translation.vector - goal.translation.vector).norm()
}

#[test]
fn a_last_target_beyond_reach_is_reported_by_how_far_the_tool_ends_short_of_it() {
    let p = planner();
    let mut req = request(&p, &["right"], 20, 0.05);
    // The last target 0.6 m further out to the robot's left: beyond the right arm's reach.
    let n = req.target_poses[0].poses.len();
    for (t, pose) in req.target_poses[0].poses.iter_mut().enumerate() {
        let s = t as f64 / (n - 1) as f64;
        pose.position.y += 0.6 * s;
    }
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    let short = right_tool_short_of_last_target(&p, &req, &r);
    assert!(short > 0.1, "{short}");
    assert!(
        (r.end_position_errors[0] - short).abs() < 1e-6,
        "{:?} {short}",
        r.end_position_errors
    );
}

fn expect_error(req: &PlanFollowTrajectoryRequest, needle: &str) {
    let r = handle_plan(&planner(), None, req);
    assert!(!r.success, "expected failure containing {needle:?}");
    assert!(
        r.message.contains(needle),
        "{:?} does not contain {needle:?}",
        r.message
    );
    assert!(r.trajectory.points.is_empty());
}

#[test]
fn bad_requests_are_answered_with_reasons() {
    let p = planner();
    let good = request(&p, &["right"], 6, 0.0);

    let mut r = good.clone();
    r.target_poses[0].poses[2].position.x = f64::NAN;
    expect_error(&r, "target pose 2 of arm \"right\" is not finite");

    let mut r = good.clone();
    r.target_poses[0].poses[1].orientation.w += 0.5;
    expect_error(&r, "quaternion norm");

    let mut r = good.clone();
    r.initial.points[3].positions.pop();
    expect_error(&r, "positions of initial point 3: expected 8, got 7");

    let mut r = good.clone();
    r.initial.joint_names[0] = "r_shoulder_pan".into();
    expect_error(&r, "unknown joint \"r_shoulder_pan\"");

    let mut r = good.clone();
    r.initial.joint_names.pop();
    for pt in &mut r.initial.points {
        pt.positions.pop();
    }
    r.initial.joint_names.remove(3);
    for pt in &mut r.initial.points {
        pt.positions.remove(3);
    }
    expect_error(&r, "has no joint \"r_elbow_flex_joint\"");

    let mut r = good.clone();
    r.initial.points.clear();
    for a in &mut r.target_poses {
        a.poses.clear();
    }
    expect_error(&r, "initial trajectory is empty");

    let mut r = good.clone();
    r.arms = vec!["middle".into()];
    expect_error(&r, "unknown arm \"middle\"");

    let mut r = good.clone();
    r.initial.points[4].positions[3] = 0.4;
    expect_error(
        &r,
        "initial trajectory point 4: joint \"r_elbow_flex_joint\" = 0.4 is outside its limits",
    );

    let mut r = good.clone();
    r.target_poses[0].header.frame_id = "odom_combined".into();
    expect_error(&r, "in frame \"odom_combined\"");

    let mut r = good.clone();
    r.target_poses[0].poses.pop();
    expect_error(
        &r,
        "target poses of arm \"right\" (one per initial point): expected 6, got 5",
    );

    let mut r = good.clone();
    r.collision_margin = -0.1;
    expect_error(&r, "collision_margin");

    let mut r = good.clone();
    r.pose_weight = f64::NAN;
    expect_error(&r, "pose_weight");

    let mut r = good.clone();
    r.arms.clear();
    r.target_poses.clear();
    expect_error(&r, "no arms");

    let mut r = good;
    r.initial.joint_names.push("r_shoulder_pan_joint".into());
    expect_error(&r, "appears twice");
}

#[test]
fn obstacle_parameters_are_checked() {
    assert!(obstacles_from_params(&[0.0, 0.0], &[1.0, 1.0, 1.0], &[], &[]).is_err());
    assert!(obstacles_from_params(&[], &[], &[0.0, 0.0, 0.0], &[]).is_err());
    assert!(obstacles_from_params(&[], &[], &[0.0, 0.0, 0.0], &[1.0, -1.0, 1.0]).is_err());
    let o = obstacles_from_params(&[], &[], &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0], &[0.1; 6]).unwrap();
    assert_eq!(o.len(), 2);
    assert_eq!(o[1].name, "box 1");
}

#[test]
fn initial_values_just_past_a_limit_are_clamped() {
    let p = planner();
    let mut req = request(&p, &["right"], 6, 0.0);
    // Elbow flex: upper limit 0; 0.5 mrad past it is accepted (and clamped), 0.1 rad is not.
    req.initial.points[2].positions[3] = 5e-4;
    let r = handle_plan(&p, None, &req);
    assert!(r.success, "{}", r.message);
    assert!(r.trajectory.points.iter().all(|pt| pt.positions[3] <= 0.0));
    req.initial.points[2].positions[3] = 0.1;
    let r = handle_plan(&p, None, &req);
    assert!(
        !r.success && r.message.contains("outside its limits"),
        "{}",
        r.message
    );
}

#[test]
fn a_current_state_past_a_limit_is_an_error_not_clamped() {
    let mut p = planner();
    // Only the limits matter here (a straight elbow would reach into the table).
    p.obstacles.clear();
    let mut req = request(&p, &["right"], 6, 0.0);
    req.use_current_state = true;
    let names = req.initial.joint_names.clone();
    let state = |elbow: f64| {
        let mut position = req.initial.points[0].positions.clone();
        position[3] = elbow; // r_elbow_flex_joint, upper limit 0
        let js = JointState {
            name: names.clone(),
            position,
            ..Default::default()
        };
        configuration_from_joint_state(&p.model, None, &js).unwrap()
    };
    // Within the 1 mrad tolerance: clamped onto the limit.
    let r = handle_plan(&p, Some(&state(5e-4)), &req);
    assert!(r.success, "{}", r.message);
    assert_eq!(r.trajectory.points[0].positions[3], 0.0);
    // 20 mrad past it: refused, naming the joint and the value.
    let r = handle_plan(&p, Some(&state(0.02)), &req);
    assert!(!r.success);
    assert!(
        r.message.contains(
            "current joint state: joint \"r_elbow_flex_joint\" = 0.02 is outside its limits"
        ),
        "{}",
        r.message
    );
    assert!(r.trajectory.points.is_empty());
}

/// Both arms start (fixed, `use_current_state`) with the grippers inside each other, no
/// obstacles: the failure names the self-collision pair and its distance, not an obstacle
/// at `inf`.
#[test]
fn a_self_collision_failure_names_the_links() {
    use lfd_robot::ik;
    let mut p = planner();
    p.obstacles.clear();
    let req0 = request(&p, &["right", "left"], 6, 0.0);
    let mut q = p.model.zero_configuration();
    q[p.model.joint_index("torso_lift_joint").unwrap()] = 0.15;
    for arm in ["right", "left"] {
        let (names, tool) = scenario::pr2_arm(arm).unwrap();
        let vars: Vec<usize> = names
            .iter()
            .map(|n| p.model.joint_index(n).unwrap())
            .collect();
        for (j, &v) in vars.iter().enumerate() {
            q[v] = p.model.joints()[v].clamp(scenario::working_posture(arm)[j]);
        }
        // The gripper on the midline, both at the same place.
        let mut target = p.model.link_pose(&q, &tool).unwrap();
        target.translation.y = 0.0;
        let sol = ik::solve(
            &p.model,
            &tool,
            &target,
            &vars,
            &q,
            &ik::IkOptions::default(),
        )
        .unwrap();
        assert!(sol.converged, "{arm}");
        q = sol.q;
    }
    let mut req = req0;
    req.use_current_state = true;
    let r = handle_plan(&p, Some(&q), &req);
    assert!(!r.success && !r.collision_margin_reached, "{}", r.message);
    assert!(r.min_distance.is_infinite());
    assert!(!r.message.contains("inf"), "{}", r.message);
    assert!(
        r.message.contains("self-collision (right arm–left arm)")
            || r.message.contains("self-collision (left arm–right arm)"),
        "{}",
        r.message
    );
    assert!(
        r.message.contains("link r_gripper") && r.message.contains("link l_gripper"),
        "{}",
        r.message
    );
    assert!(r.message.contains("at trajectory point 0"), "{}", r.message);
    assert!(
        r.message.contains("smallest self-collision distance -"),
        "{}",
        r.message
    );
}

/// Requests over the node's limits are refused at once, naming the limit: more target poses
/// than `max_waypoints`, a `max_iterations` above the node's (4e9 QPs were taken), and an
/// initial trajectory whose resampling would make more samples than `max_waypoints`.
#[test]
fn requests_over_the_limits_are_refused() {
    let mut p = planner();
    p.max_waypoints = 20;
    let r = handle_plan(&p, None, &request(&p, &["right"], 25, 0.05));
    assert!(!r.success);
    assert!(
        r.message
            .contains("target poses of arm \"right\": 25, more than the 20 allowed (the trajopt node's max_waypoints parameter)"),
        "{}",
        r.message
    );
    let p = planner();
    let mut req = request(&p, &["right"], 10, 0.05);
    req.max_iterations = 4_000_000_000;
    let r = handle_plan(&p, None, &req);
    assert!(
        r.message
            .contains("max_iterations: 4000000000, more than the 1000 allowed (the trajopt node's max_iterations parameter)"),
        "{}",
        r.message
    );
    // The forearm roll (a continuous joint) turning 3 rad per point: each step is cut into 30
    // at 0.1 rad (the other joints move a little too): 280 samples in all.
    let mut tight = planner();
    tight.max_waypoints = 100;
    let mut req = request(&tight, &["right"], 10, 0.05);
    let roll = req
        .initial
        .joint_names
        .iter()
        .position(|n| n == "r_forearm_roll_joint")
        .unwrap();
    for (k, pt) in req.initial.points.iter_mut().enumerate() {
        pt.positions[roll] = 3.0 * k as f64;
    }
    let r = handle_plan(&tight, None, &req);
    assert!(!r.success);
    assert!(
        r.message.contains(
            "samples of the initial trajectory resampled at 0.1 rad steps: 280, more than the 100 allowed"
        ),
        "{}",
        r.message
    );
    // Within the limits the same planner serves.
    let r = handle_plan(&p, None, &request(&p, &["right"], 10, 0.05));
    assert!(r.success, "{}", r.message);
}

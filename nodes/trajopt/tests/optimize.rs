//! The optimizer on synthetic PR2 problems: tracking of reachable targets, the collision
//! margin on targets that push into the table, joint limits, the pose-error Jacobian.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::nalgebra::{Isometry3, Matrix6xX, Translation3, Vector3};
use lfd_robot::RobotModel;
use lfd_trajopt::pose_error::{pose_error, pose_error_jacobian};
use lfd_trajopt::{optimize, scenario, ScoOptions, ScoStatus, TrajoptError};

const MM: f64 = 1e-3;
const HALF_DEGREE: f64 = 0.5 * std::f64::consts::PI / 180.0;

fn pr2() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

fn assert_within_limits(model: &RobotModel, p: &lfd_trajopt::Problem, theta: &[Vec<f64>]) {
    let vars = p.variables();
    for (t, row) in theta.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let joint = &model.joints()[vars[j]];
            assert!(
                joint.is_continuous() || (v >= joint.lower && v <= joint.upper),
                "step {t}: {} = {v} outside [{}, {}]",
                joint.name,
                joint.lower,
                joint.upper
            );
        }
    }
}

#[test]
fn tracks_reachable_targets_with_one_arm() {
    let m = pr2();
    let (p, _) =
        scenario::sweep(&m, &["right"], 40, 0.15, vec![scenario::table().unwrap()]).unwrap();
    // The initial trajectory is off by up to 0.15 rad per joint.
    let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
    assert_eq!(r.status, ScoStatus::Converged);
    assert!(r.margin_met && r.min_distance > 0.01, "{}", r.min_distance);
    let a = &r.arms[0];
    assert_eq!(a.position_errors.len(), 40);
    assert!(a.max_position_error < MM, "{}", a.max_position_error);
    assert!(
        a.max_rotation_error < HALF_DEGREE,
        "{}",
        a.max_rotation_error
    );
    assert_within_limits(&m, &p, &r.theta);
    // The velocity cost is no worse than the initial trajectory's.
    let vel = |th: &[Vec<f64>]| -> f64 {
        th.windows(2)
            .map(|w| {
                w[0].iter()
                    .zip(&w[1])
                    .map(|(a, b)| (b - a).powi(2))
                    .sum::<f64>()
            })
            .sum()
    };
    assert!(vel(&r.theta) < vel(&p.init) + 1e-9);
}

#[test]
fn tracks_reachable_targets_long_short_and_far_off() {
    let m = pr2();
    // (arm, steps, initial offset): a long trajectory far off, and a coarse one whose
    // velocity cost dominates the merit (the relative stopping test alone would stop early).
    for (arm, steps, offset) in [("left", 100, 0.3), ("right", 6, 0.2)] {
        let (p, _) =
            scenario::sweep(&m, &[arm], steps, offset, vec![scenario::table().unwrap()]).unwrap();
        let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
        let a = &r.arms[0];
        assert!(
            a.max_position_error < MM,
            "{arm} {steps}: {}",
            a.max_position_error
        );
        assert!(
            a.max_rotation_error < HALF_DEGREE,
            "{arm} {steps}: {}",
            a.max_rotation_error
        );
        assert!(r.margin_met);
        assert_within_limits(&m, &p, &r.theta);
    }
}

#[test]
fn tracks_reachable_targets_with_two_arms() {
    let m = pr2();
    let (p, _) = scenario::sweep(
        &m,
        &["right", "left"],
        20,
        0.1,
        vec![scenario::table().unwrap()],
    )
    .unwrap();
    let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
    assert_eq!(r.arms.len(), 2);
    for a in &r.arms {
        assert!(
            a.max_position_error < MM,
            "{}: {}",
            a.name,
            a.max_position_error
        );
        assert!(
            a.max_rotation_error < HALF_DEGREE,
            "{}: {}",
            a.name,
            a.max_rotation_error
        );
    }
    assert!(r.margin_met);
    assert_eq!(r.theta[0].len(), 14);
    assert_within_limits(&m, &p, &r.theta);
}

#[test]
fn targets_pushing_into_the_table_keep_the_margin() {
    let m = pr2();
    let (mut p, _) =
        scenario::sweep(&m, &["right"], 30, 0.05, vec![scenario::table().unwrap()]).unwrap();
    // The middle targets go 0.45 m down: the tool frame would end ~14 cm inside the table.
    scenario::push_down(&mut p, 0, 0.45);
    for d_safe in [0.01, 0.025] {
        let opts = ScoOptions {
            collision_margin: d_safe,
            ..ScoOptions::default()
        };
        let r = optimize(&m, &p, &opts).unwrap();
        assert!(
            r.min_distance >= d_safe - 1e-4,
            "d_safe {d_safe}: min distance {} (violation {})",
            r.min_distance,
            r.max_violation
        );
        assert!(r.margin_met, "{r:?}");
        // The remaining error is reported: the middle targets cannot be reached.
        let a = &r.arms[0];
        assert!(a.max_position_error > 0.1, "{}", a.max_position_error);
        assert!(a.position_errors[0] < MM && a.position_errors[29] < MM);
        assert!(a.l1 > 0.1);
        assert_within_limits(&m, &p, &r.theta);
    }
}

#[test]
fn unreachable_targets_leave_the_joints_within_limits() {
    let m = pr2();
    let (mut p, _) = scenario::sweep(&m, &["left"], 20, 0.05, vec![]).unwrap();
    // 0.6 m further out: beyond the arm's reach, the elbow runs into its limit (0).
    for t in &mut p.arms[0].targets {
        *t = Isometry3::from_parts(
            Translation3::from(t.translation.vector + Vector3::new(0.6, 0.0, 0.0)),
            t.rotation,
        );
    }
    let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
    assert_within_limits(&m, &p, &r.theta);
    assert!(r.arms[0].max_position_error > 0.2);
    assert!(r.min_distance.is_infinite());
}

#[test]
fn fixed_start_is_kept() {
    let m = pr2();
    let (mut p, truth) = scenario::sweep(&m, &["right"], 15, 0.1, vec![]).unwrap();
    let start: Vec<f64> = truth[0].iter().map(|v| v + 0.02).collect();
    p.start = Some(start.clone());
    let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
    assert_eq!(r.theta[0], start);
    assert!(r.arms[0].position_errors[5..].iter().all(|&e| e < MM));
}

#[test]
fn pose_error_jacobian_matches_finite_differences() {
    let m = pr2();
    let tool = m.link_index("r_gripper_tool_frame").unwrap();
    let (names, _) = scenario::pr2_arm("right").unwrap();
    let vars: Vec<usize> = names.iter().map(|n| m.joint_index(n).unwrap()).collect();
    let mut q = m.zero_configuration();
    for (j, &v) in vars.iter().enumerate() {
        q[v] = m.joints()[v].clamp(scenario::working_posture("right")[j]);
    }
    let target = scenario::pose([0.6, -0.2, 0.9], [0.3, 0.6, -0.1, 0.7]);
    let poses = m.forward_kinematics(&q).unwrap();
    let full = m.frame_jacobian(&poses, tool).unwrap();
    let mut jac = Matrix6xX::zeros(7);
    for (c, &v) in vars.iter().enumerate() {
        jac.set_column(c, &full.column(v));
    }
    let cur = *poses.get(tool).unwrap();
    let je = pose_error_jacobian(&target, &cur, &jac);
    let h = 1e-6;
    for (c, &v) in vars.iter().enumerate() {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[v] += h;
        qm[v] -= h;
        let ep = pose_error(
            &target,
            &m.forward_kinematics(&qp).unwrap().as_slice()[tool],
        );
        let em = pose_error(
            &target,
            &m.forward_kinematics(&qm).unwrap().as_slice()[tool],
        );
        let fd = (ep - em) / (2.0 * h);
        assert!(
            (je.column(c) - fd).amax() < 1e-6,
            "col {c}: {:?} vs {fd:?}",
            je.column(c)
        );
    }
}

#[test]
fn inconsistent_problems_are_errors() {
    let m = pr2();
    let (p, _) = scenario::sweep(&m, &["right"], 5, 0.0, vec![]).unwrap();
    let o = ScoOptions::default();
    let mut bad = p.clone();
    bad.arms[0].targets.pop();
    assert!(matches!(
        optimize(&m, &bad, &o),
        Err(TrajoptError::CountMismatch { .. })
    ));
    let mut bad = p.clone();
    bad.init[2][3] = f64::NAN;
    assert!(matches!(
        optimize(&m, &bad, &o),
        Err(TrajoptError::NonFinite(_))
    ));
    let mut bad = p.clone();
    bad.init[1][3] = 0.5; // elbow flex above its upper limit 0
    assert!(matches!(
        optimize(&m, &bad, &o),
        Err(TrajoptError::OutsideLimits { step: 1, .. })
    ));
    let mut bad = p.clone();
    bad.init.clear();
    assert!(matches!(
        optimize(&m, &bad, &o),
        Err(TrajoptError::EmptyTrajectory)
    ));
    let mut bad = p.clone();
    bad.arms.push(bad.arms[0].clone());
    assert!(matches!(
        optimize(&m, &bad, &o),
        Err(TrajoptError::DuplicateArm(_))
    ));
    let neg = ScoOptions {
        pose_weight: -1.0,
        ..o
    };
    assert!(matches!(
        optimize(&m, &p, &neg),
        Err(TrajoptError::BadOption { .. })
    ));
    let nan = ScoOptions {
        collision_margin: f64::NAN,
        ..o
    };
    assert!(matches!(
        optimize(&m, &p, &nan),
        Err(TrajoptError::BadOption { .. })
    ));
}

/// Two grippers sent through each other: each starts at its working-posture pose (y ≈ ∓0.24)
/// and moves sideways across the midline to y ≈ ±0.1, orientation kept. The initial
/// trajectory is the per-step IK solution, which collides in the middle. The margin is
/// checked along the interpolated path, not only at the waypoints.
#[test]
fn arms_crossing_keep_the_margin_between_them_or_say_so() {
    use lfd_robot::ik;
    let m = pr2();
    let steps = 16;
    let mut q0 = m.zero_configuration();
    q0[m.joint_index("torso_lift_joint").unwrap()] = 0.15;
    let mut arms = Vec::new();
    let mut init = vec![Vec::new(); steps];
    let mut base = vec![q0.clone(); steps];
    for arm in ["right", "left"] {
        let (names, tool) = scenario::pr2_arm(arm).unwrap();
        let vars: Vec<usize> = names.iter().map(|n| m.joint_index(n).unwrap()).collect();
        let posture = scenario::working_posture(arm);
        let mut q = q0.clone();
        for (j, &v) in vars.iter().enumerate() {
            q[v] = m.joints()[v].clamp(posture[j]);
        }
        let start = m.link_pose(&q, &tool).unwrap();
        let y0 = start.translation.y;
        let mut targets = Vec::new();
        for t in 0..steps {
            let s = t as f64 / (steps - 1) as f64;
            let mut target = start;
            target.translation.y = y0 - 1.4 * y0 * s;
            let sol = ik::solve(&m, &tool, &target, &vars, &q, &ik::IkOptions::default()).unwrap();
            assert!(sol.converged, "{arm} step {t}: {sol:?}");
            q = sol.q;
            for &v in &vars {
                init[t].push(q[v]);
                base[t][v] = q[v];
            }
            targets.push(target);
        }
        arms.push(lfd_trajopt::ArmTask {
            name: arm.into(),
            tool_link: m.link_index(&tool).unwrap(),
            variables: vars,
            targets,
        });
    }
    let p = lfd_trajopt::Problem {
        arms,
        base,
        init,
        start: None,
        obstacles: vec![],
    };
    let off = ScoOptions {
        self_collision: false,
        ..ScoOptions::default()
    };
    let free = optimize(&m, &p, &off).unwrap();
    assert!(
        free.arms.iter().all(|a| a.max_position_error < MM),
        "reachable without the other arm"
    );
    let vars = p.variables();
    // The smallest self-collision distance along the straight joint-space path.
    let dense_self = |theta: &[Vec<f64>]| {
        let pairs = m.self_collision_pairs(2);
        let shapes = m.collision_shapes();
        let mut d = f64::INFINITY;
        for (t, w) in theta.windows(2).enumerate() {
            for i in 0..=40 {
                let s = f64::from(i) / 40.0;
                let mut q = p.base[t].clone();
                for (j, &v) in vars.iter().enumerate() {
                    q[v] = (1.0 - s) * w[0][j] + s * w[1][j];
                }
                let poses = m.forward_kinematics(&q).unwrap();
                for &(a, b) in &pairs {
                    let (sa, sb) = (&shapes[a], &shapes[b]);
                    let c = lfd_robot::collision::shape_distance(
                        sa,
                        poses.get(sa.link).unwrap(),
                        sb,
                        poses.get(sb.link).unwrap(),
                        0.1,
                    )
                    .unwrap();
                    if let Some(c) = c {
                        d = d.min(c.distance);
                    }
                }
            }
        }
        d
    };
    // Checking the waypoints alone claimed the margin while the optimizer had swung the
    // left elbow 0.7 rad in one step, the fingers passing through each other in between.
    let waypoints_only = ScoOptions {
        collision_substeps: 0,
        ..ScoOptions::default()
    };
    let old = optimize(&m, &p, &waypoints_only).unwrap();
    assert!(old.margin_met);
    let dense_old = dense_self(&old.theta);
    assert!(dense_old < 0.0, "{dense_old}");
    // With the sub-steps the report is the path's: either the margin holds along it, or
    // the reply says it does not and names the self-collision pair.
    let r = optimize(&m, &p, &ScoOptions::default()).unwrap();
    let dense = dense_self(&r.theta);
    if r.margin_met {
        assert!(dense >= 0.01 - 1e-3, "{dense}");
        assert!(
            r.min_self_distance >= 0.01 - 1e-4 && r.min_self_distance < 0.03,
            "{}",
            r.min_self_distance
        );
        // The grippers cannot both pass: the error is in the middle and reported.
        let worst = r
            .arms
            .iter()
            .map(|a| a.max_position_error)
            .fold(0.0, f64::max);
        assert!(worst > 0.01, "{worst}");
    } else {
        assert_eq!(r.status, ScoStatus::MarginViolated);
        assert!(r.min_self_distance < 0.01 - 2e-5, "{}", r.min_self_distance);
        assert!(
            r.min_self_distance <= dense + 5e-3,
            "{} {dense}",
            r.min_self_distance
        );
        let c = r.closest_contact.as_ref().unwrap();
        assert_eq!(c.kind, lfd_trajopt::ContactKind::SelfCollision);
        assert!(
            c.link.contains("gripper") && c.other.contains("gripper"),
            "{c:?}"
        );
        assert!(r.min_distance.is_infinite());
    }
    assert_within_limits(&m, &p, &r.theta);
}

#[test]
fn the_margin_holds_over_push_depths_margins_and_arms() {
    let m = pr2();
    for arm in ["right", "left"] {
        for depth in [0.2, 0.3, 0.45] {
            for d_safe in [0.005, 0.02] {
                let (mut p, _) =
                    scenario::sweep(&m, &[arm], 20, 0.1, vec![scenario::table().unwrap()]).unwrap();
                scenario::push_down(&mut p, 0, depth);
                let opts = ScoOptions {
                    collision_margin: d_safe,
                    ..ScoOptions::default()
                };
                let r = optimize(&m, &p, &opts).unwrap();
                assert!(
                    r.margin_met && r.min_distance >= d_safe - 1e-4,
                    "{arm} depth {depth} d_safe {d_safe}: {} ({:?})",
                    r.min_distance,
                    r.status
                );
                assert_within_limits(&m, &p, &r.theta);
            }
        }
    }
}

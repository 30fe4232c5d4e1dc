//! The collision margin between waypoints: a controller interpolates linearly in joint
//! space, so the optimizer checks (and constrains) interpolated sub-steps, and the report
//! never claims a margin that the straight joint-space path between two waypoints breaks.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::{collision, Obstacle, RobotModel};
use lfd_trajopt::{optimize, scenario, ArmTask, ContactKind, Problem, ScoOptions};

fn pr2() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

/// The right arm's variables and a base configuration (torso 0.15, both arms in their
/// working posture).
fn setup(m: &RobotModel) -> (Vec<usize>, Vec<f64>, usize) {
    let mut q0 = m.zero_configuration();
    q0[m.joint_index("torso_lift_joint").unwrap()] = 0.15;
    for arm in ["right", "left"] {
        let (names, _) = scenario::pr2_arm(arm).unwrap();
        for (j, n) in names.iter().enumerate() {
            let v = m.joint_index(n).unwrap();
            q0[v] = m.joints()[v].clamp(scenario::working_posture(arm)[j]);
        }
    }
    let (names, tool) = scenario::pr2_arm("right").unwrap();
    let vars = names.iter().map(|n| m.joint_index(n).unwrap()).collect();
    (vars, q0, m.link_index(&tool).unwrap())
}

/// The smallest distance between the links the variables move and the obstacles, at the
/// configuration `(1 − s) a + s b`.
fn distance_at(
    m: &RobotModel,
    vars: &[usize],
    q0: &[f64],
    a: &[f64],
    b: &[f64],
    s: f64,
    obstacles: &[Obstacle],
) -> f64 {
    let mut q = q0.to_vec();
    for (j, &v) in vars.iter().enumerate() {
        q[v] = (1.0 - s) * a[j] + s * b[j];
    }
    let poses = m.forward_kinematics(&q).unwrap();
    let mut d = f64::INFINITY;
    for sh in m.collision_shapes() {
        if !m.link_variables(sh.link).iter().any(|v| vars.contains(v)) {
            continue;
        }
        let pose = poses.get(sh.link).unwrap();
        for o in obstacles {
            if let Some(c) = collision::signed_distance(sh, pose, o, 1.0).unwrap() {
                d = d.min(c.distance);
            }
        }
    }
    d
}

/// The smallest distance along the whole straight joint-space path of a trajectory
/// (`n` samples per segment).
fn dense_min(
    m: &RobotModel,
    vars: &[usize],
    q0: &[f64],
    theta: &[Vec<f64>],
    obstacles: &[Obstacle],
    n: usize,
) -> f64 {
    let mut d = f64::INFINITY;
    for w in theta.windows(2) {
        for i in 0..=n {
            d = d.min(distance_at(
                m,
                vars,
                q0,
                &w[0],
                &w[1],
                i as f64 / n as f64,
                obstacles,
            ));
        }
    }
    d
}

/// A 0.3 rad shoulder-pan sweep of the right arm past the corner of a box behind and below
/// the gripper: both waypoints keep 4.6 mm more than the margin, the straight joint-space
/// path between them goes 7 mm into it (the forearm cuts the corner).
#[test]
fn a_path_cutting_a_box_corner_between_clear_waypoints_is_not_reported_as_clear() {
    let m = pr2();
    let (vars, q0, tool) = setup(&m);
    let a: Vec<f64> = vars.iter().map(|&v| q0[v]).collect();
    let mut b = a.clone();
    b[0] += 0.3;
    let obstacles = vec![Obstacle::aabb("box", [0.353, -0.239, 1.061], [0.2, 0.2, 0.2]).unwrap()];
    let d_safe = 0.012;
    // The premise: clear waypoints, the middle of the segment inside the margin.
    let da = distance_at(&m, &vars, &q0, &a, &b, 0.0, &obstacles);
    let db = distance_at(&m, &vars, &q0, &a, &b, 1.0, &obstacles);
    let dm = distance_at(&m, &vars, &q0, &a, &b, 0.5, &obstacles);
    assert!(da > d_safe + 0.004 && db > d_safe + 0.004, "{da} {db}");
    assert!(dm < d_safe - 0.005, "{dm}");
    let config = |x: &[f64]| {
        let mut q = q0.clone();
        for (j, &v) in vars.iter().enumerate() {
            q[v] = x[j];
        }
        q
    };
    let base = vec![config(&a), config(&b)];
    let targets = base
        .iter()
        .map(|q| *m.forward_kinematics(q).unwrap().get(tool).unwrap())
        .collect();
    let p = Problem {
        arms: vec![ArmTask {
            name: "right".into(),
            tool_link: tool,
            variables: vars.clone(),
            targets,
        }],
        base,
        init: vec![a.clone(), b.clone()],
        start: None,
        obstacles: obstacles.clone(),
    };
    // Waypoints only (the old check): the margin is claimed while the path breaks it.
    let waypoints_only = ScoOptions {
        collision_margin: d_safe,
        collision_substeps: 0,
        ..ScoOptions::default()
    };
    let r0 = optimize(&m, &p, &waypoints_only).unwrap();
    assert!(r0.margin_met && r0.min_distance > d_safe, "{r0:?}");
    let dense0 = dense_min(&m, &vars, &q0, &r0.theta, &obstacles, 60);
    assert!(dense0 < d_safe - 0.004, "{dense0}");
    // With the sub-steps: the optimizer moves the path off the corner, or says it cannot.
    let opts = ScoOptions {
        collision_margin: d_safe,
        ..ScoOptions::default()
    };
    let r = optimize(&m, &p, &opts).unwrap();
    let dense = dense_min(&m, &vars, &q0, &r.theta, &obstacles, 60);
    // The report's smallest distance is the path's (up to the sub-step spacing), not just
    // the waypoints'.
    assert!(r.min_distance >= dense - 1e-9, "{} {dense}", r.min_distance);
    assert!(r.min_distance <= dense + 1e-3, "{} {dense}", r.min_distance);
    if r.margin_met {
        assert!(dense >= d_safe - 5e-4, "claims the margin, path at {dense}");
    } else {
        assert!(r.min_distance < d_safe, "{r:?}");
    }
    // Here the optimizer can keep the margin (at the price of tracking error in between
    // there is none: both targets are the waypoints, the path bends through the joints).
    assert!(r.margin_met, "{r:?}");
    let c = r.closest_contact.as_ref().unwrap();
    assert_eq!(c.kind, ContactKind::Obstacle);
    assert_eq!(c.other, "box");
}

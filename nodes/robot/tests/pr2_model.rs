//! The PR2 URDF against the fact sheet, Jacobians against finite differences, chains, IK,
//! collision queries and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use lfd_robot::{collision, ik, JointKind, Obstacle, RobotError, RobotModel};

fn pr2() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

/// A fixed pseudo-random configuration within the limits (continuous joints in ±π).
fn config(model: &RobotModel, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    model
        .joints()
        .iter()
        .map(|j| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            if j.is_continuous() {
                -3.0 + 6.0 * u
            } else {
                j.lower + (j.upper - j.lower) * u
            }
        })
        .collect()
}

#[test]
fn zero_configuration_matches_the_fact_sheet() {
    let m = pr2();
    assert_eq!(m.root_link(), "base_footprint");
    let mut q = vec![0.0; m.dof()];
    q[m.joint_index("torso_lift_joint").unwrap()] = 0.3;
    let tool = m.link_pose(&q, "r_gripper_tool_frame").unwrap();
    assert!((tool.translation.vector - Vector3::new(0.951, -0.188, 1.090675)).norm() < 1e-12);
    assert!(tool.rotation.angle() < 1e-12);
    let left = m.link_pose(&q, "l_gripper_tool_frame").unwrap();
    assert!((left.translation.vector - Vector3::new(0.951, 0.188, 1.090675)).norm() < 1e-12);
    // Kinect rgb optical frame: (-0.096137, -0.0175, 0.673403) in torso_lift_link, plus
    // (-0.05, 0, 0.790675 + torso) in base_footprint.
    let rgb = m
        .link_pose(&q, "head_mount_kinect_rgb_optical_frame")
        .unwrap();
    let want = Vector3::new(-0.096137 - 0.05, -0.0175, 0.673403 + 0.790675 + 0.3);
    assert!((rgb.translation.vector - want).norm() < 1e-9, "{rgb:?}");
    // Optical frame: z forward (x of the head), x right (−y), y down (−z).
    let z = rgb.rotation * Vector3::z();
    let x = rgb.rotation * Vector3::x();
    assert!((z - Vector3::x()).norm() < 1e-6 && (x + Vector3::y()).norm() < 1e-6);
}

#[test]
fn joints_limits_and_kinds_follow_the_fact_sheet() {
    let m = pr2();
    let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
    for n in [
        "torso_lift_joint",
        "r_shoulder_pan_joint",
        "r_wrist_roll_joint",
        "l_elbow_flex_joint",
        "r_gripper_joint",
        "l_gripper_joint",
        "head_pan_joint",
        "head_tilt_joint",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    assert_eq!(m.dof(), 1 + 7 + 7 + 2 + 2);
    assert_eq!(m.mimic_joint_names().len(), 8);
    let pan = m.joint("r_shoulder_pan_joint").unwrap();
    assert_eq!(
        (pan.lower, pan.upper, pan.velocity),
        (-2.2853981634, 0.714601836603, 2.088)
    );
    let lpan = m.joint("l_shoulder_pan_joint").unwrap();
    assert_eq!((lpan.lower, lpan.upper), (-0.714601836603, 2.2853981634));
    let roll = m.joint("r_forearm_roll_joint").unwrap();
    assert_eq!(roll.kind, JointKind::Continuous);
    assert!(roll.lower.is_infinite() && roll.upper.is_infinite());
    assert_eq!(roll.velocity, 3.6);
    let g = m.joint("r_gripper_joint").unwrap();
    assert_eq!(
        (g.kind, g.lower, g.upper, g.velocity),
        (JointKind::Prismatic, 0.0, 0.09, 0.2)
    );
    let t = m.joint("torso_lift_joint").unwrap();
    assert_eq!((t.lower, t.upper, t.velocity), (0.0, 0.33, 0.013));
    assert_eq!(
        m.chain("torso_lift_link", "r_gripper_tool_frame")
            .unwrap()
            .variables
            .len(),
        7
    );
    assert!(m.skipped_meshes().is_empty());
    // Every arm link from the shoulder to the fingers has collision geometry.
    for l in [
        "base_link",
        "torso_lift_link",
        "r_shoulder_pan_link",
        "r_upper_arm_link",
        "r_forearm_link",
        "r_gripper_palm_link",
        "r_gripper_l_finger_tip_link",
        "head_tilt_link",
    ] {
        let i = m.link_index(l).unwrap();
        assert!(m.link_shapes(i).count() > 0, "{l} has no collision shape");
    }
}

#[test]
fn gripper_fingers_follow_the_gap_joint() {
    let m = pr2();
    let mut q = m.zero_configuration();
    let tips = |q: &[f64]| {
        let p = m.forward_kinematics(q).unwrap();
        let l = p.by_name(&m, "r_gripper_l_finger_tip_link").unwrap();
        let r = p.by_name(&m, "r_gripper_r_finger_tip_link").unwrap();
        (l.translation.vector - r.translation.vector).norm()
    };
    let closed = tips(&q);
    q[m.joint_index("r_gripper_joint").unwrap()] = 0.09;
    let open = tips(&q);
    assert!(open > closed + 0.05, "open {open} closed {closed}");
    // The tips stay parallel to the palm (mimic tip joints turn back).
    let p = m.forward_kinematics(&q).unwrap();
    let palm = p.by_name(&m, "r_gripper_palm_link").unwrap();
    let tip = p.by_name(&m, "r_gripper_l_finger_tip_link").unwrap();
    assert!((palm.rotation.inverse() * tip.rotation).angle() < 1e-12);
}

#[test]
fn jacobians_match_finite_differences() {
    let m = pr2();
    let h = 1e-6;
    for seed in 0..5 {
        let q = config(&m, seed);
        let poses = m.forward_kinematics(&q).unwrap();
        for link in [
            "r_gripper_tool_frame",
            "l_gripper_l_finger_tip_link",
            "head_mount_kinect_rgb_optical_frame",
        ] {
            let li = m.link_index(link).unwrap();
            let jac = m.frame_jacobian(&poses, li).unwrap();
            let p0 = poses.get(li).unwrap().translation.vector;
            let point = Point3::from(p0 + Vector3::new(0.01, -0.02, 0.03));
            let local = poses.get(li).unwrap().inverse() * point;
            let jp = m.point_jacobian(&poses, li, &point).unwrap();
            for v in 0..m.dof() {
                let mut qp = q.clone();
                let mut qm = q.clone();
                qp[v] += h;
                qm[v] -= h;
                let tp = m.forward_kinematics(&qp).unwrap().as_slice()[li];
                let tm = m.forward_kinematics(&qm).unwrap().as_slice()[li];
                let dlin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let dang = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
                let dpt = ((tp * local) - (tm * local)) / (2.0 * h);
                let jl = jac.fixed_view::<3, 1>(0, v).into_owned();
                let ja = jac.fixed_view::<3, 1>(3, v).into_owned();
                let jpt = jp.column(v).into_owned();
                assert!(
                    (jl - dlin).amax() < 1e-6,
                    "{link} lin col {v}: {jl:?} vs {dlin:?}"
                );
                assert!(
                    (ja - dang).amax() < 1e-6,
                    "{link} ang col {v}: {ja:?} vs {dang:?}"
                );
                assert!((jpt - dpt).amax() < 1e-6, "{link} point col {v}");
            }
        }
    }
}

#[test]
fn chain_jacobian_between_two_arms_matches_finite_differences() {
    let m = pr2();
    let chain = m
        .chain("l_gripper_tool_frame", "r_gripper_tool_frame")
        .unwrap();
    assert_eq!(chain.variables.len(), 14, "torso cancels between the arms");
    assert_eq!(chain.links.first(), Some(&chain.base));
    assert_eq!(chain.links.last(), Some(&chain.tip));
    let h = 1e-6;
    let q = config(&m, 11);
    let poses = m.forward_kinematics(&q).unwrap();
    let jac = chain.jacobian(&m, &poses).unwrap();
    for v in 0..m.dof() {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[v] += h;
        qm[v] -= h;
        let tp = chain.pose(&m.forward_kinematics(&qp).unwrap()).unwrap();
        let tm = chain.pose(&m.forward_kinematics(&qm).unwrap()).unwrap();
        let dlin = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        // Angular velocity in the base frame: (R_p R_mᵀ) for rotations expressed in base.
        let dang = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        let jl = jac.fixed_view::<3, 1>(0, v).into_owned();
        let ja = jac.fixed_view::<3, 1>(3, v).into_owned();
        assert!((jl - dlin).amax() < 1e-6, "lin col {v}: {jl:?} vs {dlin:?}");
        assert!((ja - dang).amax() < 1e-6, "ang col {v}: {ja:?} vs {dang:?}");
        if !chain.variables.contains(&v) {
            assert!(jl.norm() + ja.norm() < 1e-12);
        }
    }
}

#[test]
fn ik_reaches_a_reachable_pose_within_limits() {
    let m = pr2();
    let arm = m.chain("torso_lift_link", "l_gripper_tool_frame").unwrap();
    for seed in 20..26 {
        let goal_q = config(&m, seed);
        let goal = m.link_pose(&goal_q, "l_gripper_tool_frame").unwrap();
        // Start from a nearby configuration on the arm joints.
        let mut q0 = goal_q.clone();
        for &v in &arm.variables {
            q0[v] = m.joints()[v].clamp(q0[v] + 0.3);
        }
        let sol = ik::solve(
            &m,
            "l_gripper_tool_frame",
            &goal,
            &arm.variables,
            &q0,
            &Default::default(),
        )
        .unwrap();
        assert!(sol.converged, "seed {seed}: {sol:?}");
        assert!(m.within_limits(&sol.q, 0.0));
        let reached = m.link_pose(&sol.q, "l_gripper_tool_frame").unwrap();
        assert!((reached.translation.vector - goal.translation.vector).norm() < 1e-5);
    }
    // Out of reach: best effort, not converged, limits respected.
    let far = Isometry3::from_parts(Translation3::new(2.5, 0.0, 1.0), UnitQuaternion::identity());
    let q0 = m.zero_configuration();
    let sol = ik::solve(
        &m,
        "l_gripper_tool_frame",
        &far,
        &arm.variables,
        &q0,
        &Default::default(),
    )
    .unwrap();
    assert!(!sol.converged && sol.position_error > 1.0);
    assert!(m.within_limits(&sol.q, 0.0));
}

#[test]
fn signed_distance_to_a_table() {
    let m = pr2();
    let mut q = m.zero_configuration();
    q[m.joint_index("torso_lift_joint").unwrap()] = 0.3;
    let poses = m.forward_kinematics(&q).unwrap();
    let palm = m.link_index("r_gripper_palm_link").unwrap();
    let shape = m.link_shapes(palm).next().unwrap();
    // Palm box: 0.05 tall, centre z 1.090675; table top at z = 1.0.
    let table = Obstacle::aabb("table", [0.8, 0.0, 0.98], [0.6, 1.0, 0.04]).unwrap();
    let c = collision::signed_distance(shape, poses.get(palm).unwrap(), &table, 1.0)
        .unwrap()
        .unwrap();
    assert!(
        (c.distance - (1.090675 - 0.025 - 1.0)).abs() < 1e-9,
        "{c:?}"
    );
    assert!((c.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9);
    // Penetration: table top at 1.1.
    let deep = Obstacle::aabb("table", [0.8, 0.0, 1.08], [0.6, 1.0, 0.04]).unwrap();
    let c = collision::signed_distance(shape, poses.get(palm).unwrap(), &deep, 1.0)
        .unwrap()
        .unwrap();
    assert!(
        (c.distance - (1.090675 - 0.025 - 1.1)).abs() < 1e-6,
        "{c:?}"
    );
    // Beyond max distance: none.
    assert!(
        collision::signed_distance(shape, poses.get(palm).unwrap(), &table, 0.01)
            .unwrap()
            .is_none()
    );
    // Cylinder along z (shoulder pan link): distance to a box beside it along x.
    let pan = m.link_index("r_shoulder_pan_link").unwrap();
    let cyl = m.link_shapes(pan).next().unwrap();
    let p = poses.get(pan).unwrap().translation.vector;
    let wall = Obstacle::aabb(
        "wall",
        [p.x + 0.127 + 0.1 + 0.05, p.y, p.z],
        [0.1, 0.1, 0.1],
    )
    .unwrap();
    let c = collision::signed_distance(cyl, poses.get(pan).unwrap(), &wall, 1.0)
        .unwrap()
        .unwrap();
    assert!((c.distance - 0.1).abs() < 1e-6, "{c:?}");
}

#[test]
fn bad_input_gives_errors() {
    let m = pr2();
    assert!(matches!(
        m.forward_kinematics(&[0.0; 3]),
        Err(RobotError::WrongLength {
            expected: 19,
            got: 3,
            ..
        })
    ));
    let mut q = m.zero_configuration();
    q[2] = f64::NAN;
    assert!(matches!(
        m.forward_kinematics(&q),
        Err(RobotError::NonFinite(_))
    ));
    assert!(matches!(
        m.link_pose(&m.zero_configuration(), "nope"),
        Err(RobotError::UnknownLink(_))
    ));
    assert!(matches!(
        m.chain("base_link", "nope"),
        Err(RobotError::UnknownLink(_))
    ));
    assert!(matches!(
        m.configuration_from_names(&m.zero_configuration(), &["bogus".into()], &[0.0]),
        Err(RobotError::UnknownJoint(_))
    ));
    let q = m
        .configuration_from_names(
            &m.zero_configuration(),
            &["r_gripper_l_finger_joint".into(), "head_pan_joint".into()],
            &[0.3, 0.5],
        )
        .unwrap();
    assert_eq!(q[m.joint_index("head_pan_joint").unwrap()], 0.5);
    assert!(matches!(
        RobotModel::from_urdf_string("<robot><link></robot>"),
        Err(RobotError::Urdf { .. })
    ));
    let two_roots = r#"<robot name="x"><link name="a"/><link name="b"/></robot>"#;
    assert!(matches!(
        RobotModel::from_urdf_string(two_roots),
        Err(RobotError::BadRoot { .. })
    ));
    let bad_mimic = r#"<robot name="x"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="0" upper="1" effort="1" velocity="1"/><mimic joint="zz"/></joint></robot>"#;
    assert!(matches!(
        RobotModel::from_urdf_string(bad_mimic),
        Err(RobotError::BadMimic { .. })
    ));
    let bad_box = r#"<robot name="x"><link name="a"><collision><geometry><box size="-1 1 1"/></geometry></collision></link></robot>"#;
    assert!(matches!(
        RobotModel::from_urdf_string(bad_box),
        Err(RobotError::BadGeometry { .. })
    ));
    assert!(matches!(
        RobotModel::from_urdf_file("/nonexistent/robot.urdf"),
        Err(RobotError::Urdf { .. })
    ));
    assert!(Obstacle::aabb("t", [f64::NAN, 0.0, 0.0], [1.0, 1.0, 1.0]).is_err());
}

#[test]
fn self_collision_pairs_and_distances() {
    let m = pr2();
    let pairs = m.self_collision_pairs(2);
    let shapes = m.collision_shapes();
    let name = |i: usize| m.link_name(shapes[i].link).unwrap().to_string();
    // Arm against arm and head; never an arm against its own chain or the torso.
    assert!(!pairs.is_empty());
    for &(a, b) in &pairs {
        let (na, nb) = (name(a), name(b));
        assert!(na != "torso_lift_link" && nb != "torso_lift_link" && na != "base_link");
        assert!(na[..2] != nb[..2] || na.starts_with("head"), "{na} vs {nb}");
    }
    let palm = |s: &str| {
        let l = m.link_index(&format!("{s}_gripper_palm_link")).unwrap();
        shapes.iter().position(|x| x.link == l).unwrap()
    };
    let (r, l) = (palm("r"), palm("l"));
    assert!(pairs.contains(&(r.min(l), r.max(l))));
    let q = m.zero_configuration();
    let poses = m.forward_kinematics(&q).unwrap();
    let c = collision::shape_distance(
        &shapes[r],
        poses.get(shapes[r].link).unwrap(),
        &shapes[l],
        poses.get(shapes[l].link).unwrap(),
        1.0,
    )
    .unwrap()
    .unwrap();
    // Palm boxes 0.10 wide at y = ∓0.188.
    assert!((c.distance - (0.376 - 0.1)).abs() < 1e-9, "{c:?}");
    assert!((c.normal - Vector3::y()).norm() < 1e-9);
    // Bounding spheres contain the primitives: never farther apart than the true distance.
    let (ca, ra) = shapes[r].bounding_sphere(poses.get(shapes[r].link).unwrap());
    let (cb, rb) = shapes[l].bounding_sphere(poses.get(shapes[l].link).unwrap());
    assert!((ca - cb).norm() - ra - rb <= c.distance);
}

/// TrajOpt's linearization of the signed distance, ∇sd = −nᵀ J_p(contact) for a link against
/// an obstacle and nᵀ(J_p,b − J_p,a) between two links, against central differences.
#[test]
fn signed_distance_gradients_match_finite_differences() {
    let m = pr2();
    let mut q = config(&m, 3);
    q[m.joint_index("torso_lift_joint").unwrap()] = 0.2;
    let shapes = m.collision_shapes();
    let find = |link: &str| {
        let l = m.link_index(link).unwrap();
        shapes.iter().position(|s| s.link == l).unwrap()
    };
    let table = Obstacle::aabb("table", [0.6, -0.3, 0.3], [1.5, 1.5, 0.2]).unwrap();
    // GJK/EPA distances are accurate to ~1e-9 m: a step of 1e-4 keeps the difference noise
    // and the curvature error near 1e-5.
    let h = 1e-4;
    // Link against obstacle: the forearm capsule and the palm box (sd may be negative).
    for link in ["r_forearm_link", "r_gripper_palm_link", "r_elbow_flex_link"] {
        let s = &shapes[find(link)];
        let sd = |q: &[f64]| {
            let p = m.forward_kinematics(q).unwrap();
            collision::signed_distance(s, p.get(s.link).unwrap(), &table, 10.0)
                .unwrap()
                .unwrap()
        };
        let poses = m.forward_kinematics(&q).unwrap();
        let c = sd(&q);
        let jp = m.point_jacobian(&poses, s.link, &c.point_on_link).unwrap();
        for v in 0..m.dof() {
            let g = -c.normal.dot(&jp.column(v));
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[v] += h;
            qm[v] -= h;
            let fd = (sd(&qp).distance - sd(&qm).distance) / (2.0 * h);
            assert!((g - fd).abs() < 1e-4, "{link} var {v}: {g} vs {fd}");
        }
    }
    // Link against link: right palm against left forearm, both moving.
    let (a, b) = (
        &shapes[find("r_gripper_palm_link")],
        &shapes[find("l_forearm_link")],
    );
    let sd = |q: &[f64]| {
        let p = m.forward_kinematics(q).unwrap();
        collision::shape_distance(a, p.get(a.link).unwrap(), b, p.get(b.link).unwrap(), 10.0)
            .unwrap()
            .unwrap()
    };
    let poses = m.forward_kinematics(&q).unwrap();
    let c = sd(&q);
    let ja = m.point_jacobian(&poses, a.link, &c.point_on_link).unwrap();
    let jb = m
        .point_jacobian(&poses, b.link, &c.point_on_obstacle)
        .unwrap();
    for v in 0..m.dof() {
        let g = c.normal.dot(&(jb.column(v) - ja.column(v)));
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[v] += h;
        qm[v] -= h;
        let fd = (sd(&qp).distance - sd(&qm).distance) / (2.0 * h);
        assert!((g - fd).abs() < 1e-4, "self var {v}: {g} vs {fd}");
    }
}

#[test]
fn ik_restarts_escape_a_poor_start() {
    let m = pr2();
    let arm = m.chain("torso_lift_link", "r_gripper_tool_frame").unwrap();
    let mut q0 = m.zero_configuration();
    q0[m.joint_index("torso_lift_joint").unwrap()] = 0.15;
    // Gripper pointing forward, close to the body: from the working posture plain DLS
    // stalls at the joint limits.
    let posture = [-0.6, 0.4, -0.6, -1.4, -0.5, -1.0, 0.3];
    for (j, &v) in arm.variables.iter().enumerate() {
        q0[v] = m.joints()[v].clamp(posture[j]);
    }
    let goal = Isometry3::translation(0.6, -0.25, 0.95);
    let opts = ik::IkOptions::default();
    let sol = ik::solve_with_restarts(
        &m,
        "r_gripper_tool_frame",
        &goal,
        &arm.variables,
        &q0,
        &opts,
        30,
    )
    .unwrap();
    assert!(sol.converged, "{sol:?}");
    assert!(m.within_limits(&sol.q, 0.0));
    let reached = m.link_pose(&sol.q, "r_gripper_tool_frame").unwrap();
    assert!((reached.translation.vector - goal.translation.vector).norm() < 1e-5);
    assert!(reached.rotation.angle() < 1e-5);
}

//! Rope physics: hang stretch, loop persistence, bounded grasp tension, gripper contact,
//! grasping, determinism.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::pr2::Arm;
use lfd_sim::geometry::Capsule;
use lfd_sim::gripper::GripperParams;
use lfd_sim::judge::{gauss_code, judge_knot, KnotKind};
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::scenario::{perturb, seeded_shape, Perturbation, Workspace};
use lfd_sim::script::tool_rotation;
use lfd_sim::world::{MovingCapsule, PhysicsParams, TableParams, World};
use nalgebra::{Isometry3, Translation3, Vector3};

fn world_with(shape: &[[f64; 3]]) -> World {
    let rope = Rope::from_polyline(RopeParams::default(), shape).unwrap();
    World::new(
        rope,
        PhysicsParams::default(),
        TableParams::default(),
        Default::default(),
        World::parked_poses(),
    )
}

fn down_pose(p: Vector3<f64>, jaw: Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(p), tool_rotation(-Vector3::z(), jaw))
}

#[test]
fn rope_hung_from_one_end_stretches_less_than_a_tenth_of_a_percent() {
    // Released horizontal, pinned at one end: it swings down and hangs.
    let mut w = world_with(&[[0.0, 0.0, 2.0], [1.0, 0.0, 2.0]]);
    w.table_enabled = false;
    w.rope.pinned[0] = true;
    let mut worst: f64 = 0.0;
    for _ in 0..300 {
        w.step(0.01);
        worst = worst.max(w.rope.max_stretch());
    }
    assert!(worst < 1e-3, "stretch {worst}");
    // It hangs down: the free end is about a rope length below the pin.
    let drop = w.rope.x[0].z - w.rope.x[80].z;
    assert!(drop > 0.8, "drop {drop}");
    let len = w.rope.current_length();
    assert!((len - 1.0).abs() < 1e-3, "length {len}");
}

#[test]
fn loop_laid_across_the_rope_persists_through_five_seconds() {
    // A rope on the table with one loop; the strand that comes back crosses over the other
    // (lifted by one diameter where it crosses).
    let z = 0.755;
    let pts: Vec<[f64; 3]> = (0..=200)
        .map(|k| {
            let t =
                -std::f64::consts::PI - 1.0 + (2.0 * std::f64::consts::PI + 2.0) * k as f64 / 200.0;
            let x = 0.75 + 0.09 * t.cos();
            let y = 0.04 * t - 0.1 * t.sin();
            // The curve crosses itself at t = ±2.13 (0.4 t = sin t): lift the second pass.
            let lift = if t > 0.0 {
                0.011 * (-(t - 2.13).powi(2) / 0.1).exp()
            } else {
                0.0
            };
            [x, y, z + lift]
        })
        .collect();
    let mut w = world_with(&pts);
    let before = judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!(before.crossings, 1, "{before:?}");
    let code0 = gauss_code(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
    let mut min_d = f64::INFINITY;
    for _ in 0..500 {
        w.step(0.01);
        min_d = min_d.min(w.rope.min_nonneighbour_distance());
    }
    let after = judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!(after.crossings, 1, "the loop opened: {after:?}");
    let code1 = gauss_code(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
    // The same strand is still on top.
    assert_eq!(code0[0].2, code1[0].2, "{code0:?} vs {code1:?}");
    assert!(min_d >= 0.009, "strands came within {min_d}");
    assert!(
        w.rope.kinetic_energy() < 1e-5,
        "still moving: {}",
        w.rope.kinetic_energy()
    );
}

#[test]
fn grasp_tension_stays_bounded_when_two_grippers_pull_apart() {
    let z = 0.755;
    let mut w = world_with(&[[0.75, -0.4, z], [0.75, 0.6, z]]);
    let (a, b) = (w.rope.x[2], w.rope.x[78]);
    let jaw = Vector3::x();
    w.teleport_gripper(Arm::Left, down_pose(a - Vector3::new(0.0, 0.0, 0.012), jaw));
    w.teleport_gripper(
        Arm::Right,
        down_pose(b - Vector3::new(0.0, 0.0, 0.012), jaw),
    );
    let ga = w.close_gripper(Arm::Left, 0.0, 0.0);
    let gb = w.close_gripper(Arm::Right, 0.0, 0.0);
    assert!(!ga.nodes.is_empty() && !gb.nodes.is_empty());
    let cap = w.grippers[0].params.max_grasp_force;
    // Lift and pull the grippers 40 cm further apart than the rope is long.
    let mut worst: f64 = 0.0;
    let mut worst_stretch: f64 = 0.0;
    for k in 1..=300 {
        let t = k as f64 / 300.0;
        let pa = a + Vector3::new(0.0, -0.2 * t, 0.1 * t) - Vector3::new(0.0, 0.0, 0.012);
        let pb = b + Vector3::new(0.0, 0.2 * t, 0.1 * t) - Vector3::new(0.0, 0.0, 0.012);
        w.set_gripper_target(Arm::Left, down_pose(pa, jaw));
        w.set_gripper_target(Arm::Right, down_pose(pb, jaw));
        w.step(0.01);
        worst = worst.max(w.stats.max_tension);
        worst_stretch = worst_stretch.max(w.rope.max_stretch());
    }
    assert!(
        worst <= 1.5 * cap,
        "tension {worst} N with a {cap} N grasp cap"
    );
    assert!(worst > 0.5 * cap, "the rope was not pulled taut: {worst} N");
    // The rope slides in the jaws at the cap (`slip_distance`), and each slide takes the hold
    // where the rope lies: a jerk of up to 0.2 % stretch.
    assert!(worst_stretch < 3e-3, "stretch {worst_stretch}");
}

/// Two grippers take the rope 2 and 78 nodes in and are pulled 40 cm further apart than it
/// is long, then the left lets go; returns the largest distance a held node trailed its jaws
/// during the pull, the nodes the left held at the end of it, and the fastest node speed
/// (m/s) in the half second after the release.
fn pull_apart_then_let_go(slip_distance: f64) -> (f64, Vec<usize>, f64) {
    let z = 0.755;
    let mut w = world_with(&[[0.75, -0.4, z], [0.75, 0.6, z]]);
    for g in w.grippers.iter_mut() {
        g.params.slip_distance = slip_distance;
    }
    let (a, b) = (w.rope.x[2], w.rope.x[78]);
    let jaw = Vector3::x();
    let lift = Vector3::new(0.0, 0.0, 0.012);
    w.teleport_gripper(Arm::Left, down_pose(a - lift, jaw));
    w.teleport_gripper(Arm::Right, down_pose(b - lift, jaw));
    assert!(!w.close_gripper(Arm::Left, 0.0, 0.0).nodes.is_empty());
    assert!(!w.close_gripper(Arm::Right, 0.0, 0.0).nodes.is_empty());
    let mut trail: f64 = 0.0;
    for k in 1..=300 {
        let t = k as f64 / 300.0;
        let pa = a + Vector3::new(0.0, -0.2 * t, 0.1 * t) - lift;
        let pb = b + Vector3::new(0.0, 0.2 * t, 0.1 * t) - lift;
        w.set_gripper_target(Arm::Left, down_pose(pa, jaw));
        w.set_gripper_target(Arm::Right, down_pose(pb, jaw));
        w.step(0.01);
        for g in &w.grippers {
            for h in &g.held {
                let at = (g.pose * nalgebra::Point3::from(h.local)).coords;
                trail = trail.max((w.rope.x[h.node] - at).norm());
            }
        }
    }
    let held: Vec<usize> = w.grippers[Arm::Left].held.iter().map(|h| h.node).collect();
    w.open_gripper(Arm::Left, 0.08);
    let mut fastest: f64 = 0.0;
    for _ in 0..50 {
        w.step(0.01);
        fastest = w.rope.v.iter().map(|v| v.norm()).fold(fastest, f64::max);
    }
    (trail, held, fastest)
}

#[test]
fn a_rope_pulled_harder_than_the_grasp_holds_slides_in_the_jaws_and_is_not_flung_when_let_go() {
    let slip = GripperParams::default().slip_distance;
    let (trail, held, fastest) = pull_apart_then_let_go(slip);
    // A held node never trails its jaws by much more than the slip distance (the last
    // substep's pull).
    assert!(
        trail < slip + 0.005,
        "a held node trailed its jaws by {trail} m"
    );
    // The rope was drawn through the left's jaws towards the middle: they now hold it nearer
    // its end than node 2, where they took it (or nothing, once it was pulled out).
    assert!(held.iter().all(|&n| n < 2), "{held:?}");
    assert!(
        fastest < 1.5,
        "a node moved at {fastest} m/s after the release"
    );
    // Without sliding, the left's node trails by the 40 cm the rope lacks, and the right's
    // capped pull flings the rope when the left lets go.
    let (trail, _, fastest_without) = pull_apart_then_let_go(0.0);
    assert!(trail > 0.1, "{trail}");
    assert!(
        fastest_without > 2.0 * fastest,
        "{fastest_without} against {fastest}"
    );
}

#[test]
fn closing_where_there_is_no_rope_grasps_nothing() {
    let mut w = world_with(&[[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]]);
    w.teleport_gripper(
        Arm::Right,
        down_pose(Vector3::new(0.9, 0.0, 0.743), Vector3::x()),
    );
    let out = w.close_gripper(Arm::Right, 0.0, 0.0);
    assert!(out.nodes.is_empty());
    assert_eq!(out.final_opening, 0.0);
    // Over the rope it grasps the nodes between the jaws and stops at the rope's diameter.
    w.open_gripper(Arm::Right, 0.09);
    w.teleport_gripper(
        Arm::Right,
        down_pose(Vector3::new(0.75, 0.0, 0.743), Vector3::x()),
    );
    let out = w.close_gripper(Arm::Right, 0.0, 0.0);
    assert!(out.nodes.contains(&40), "{:?}", out.nodes);
    assert!((out.final_opening - 0.01).abs() < 1e-12);
    // Lifting carries the rope.
    for k in 1..=50 {
        let p = Vector3::new(0.75, 0.0, 0.743 + 0.1 * k as f64 / 50.0);
        w.set_gripper_target(Arm::Right, down_pose(p, Vector3::x()));
        w.step(0.01);
    }
    assert!(w.rope.x[40].z > 0.83, "node 40 at {}", w.rope.x[40].z);
    // Opening lets it go: below the fingertips (0.843 m) and 3 cm down within 0.5 s. (On the
    // default soft rope it then sinks the rest of the way slowly: 0.815 m after 0.5 s, 0.796 m
    // after 3.5 s.)
    w.open_gripper(Arm::Right, 0.09);
    for _ in 0..50 {
        w.step(0.01);
    }
    assert!(w.grippers[1].held.is_empty());
    assert!(w.rope.x[40].z < 0.825, "node 40 at {}", w.rope.x[40].z);
}

#[test]
fn jaws_that_close_on_nothing_grasp_the_rope_they_meet_and_do_not_fling_it() {
    // The jaws close 7 mm above the rope's centre, out of reach, while the arm still sinks
    // onto the table: the rope comes between the pads on the way.
    let start = [[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]];
    let mut w = world_with(&start);
    let at = |z: f64| down_pose(Vector3::new(0.75, 0.0, z), Vector3::x());
    w.teleport_gripper(Arm::Right, at(0.762));
    let out = w.close_gripper(Arm::Right, 0.0, 0.0);
    assert!(out.nodes.is_empty(), "{:?}", out.nodes);
    for k in 1..=50 {
        w.set_gripper_target(Arm::Right, at(0.762 - 0.017 * (k as f64 / 20.0).min(1.0)));
        w.step(0.01);
    }
    let gr = &w.grippers[Arm::Right];
    assert!(
        gr.held.iter().any(|h| h.node == 40),
        "held {:?}",
        gr.held.iter().map(|h| h.node).collect::<Vec<_>>()
    );
    assert!((gr.opening - 0.01).abs() < 1e-9, "opening {}", gr.opening);
    // Let go, the rope lies where it lay: no node more than 2 cm from the line it started on.
    w.open_gripper(Arm::Right, 0.08);
    for _ in 0..100 {
        w.step(0.01);
    }
    let worst = w
        .rope
        .x
        .iter()
        .map(|p| (p.x - 0.75).hypot(p.z - 0.755))
        .fold(0.0, f64::max);
    assert!(worst < 0.02, "a node {worst} m off the rope's line");
}

#[test]
fn jaws_narrowed_but_wider_than_the_rope_grasp_nothing() {
    let mut w = world_with(&[[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]]);
    w.open_gripper(Arm::Right, 0.08);
    w.teleport_gripper(
        Arm::Right,
        down_pose(Vector3::new(0.75, 0.0, 0.743), Vector3::x()),
    );
    for _ in 0..20 {
        w.step(0.01);
    }
    // From 8 cm to 6 cm the jaws do not reach a 1 cm rope.
    let out = w.close_gripper(Arm::Right, 0.06, 0.0);
    assert!(out.nodes.is_empty(), "{:?}", out.nodes);
    assert_eq!(out.final_opening, 0.06);
    // Closed, they take it.
    let out = w.close_gripper(Arm::Right, 0.0, 0.0);
    assert!(out.nodes.contains(&40), "{:?}", out.nodes);
}

#[test]
fn a_node_pushed_out_of_the_table_is_not_flung() {
    let mut w = world_with(&[[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]]);
    // 1 cm into the table: the contact puts it back on the top within one 1 ms substep. As
    // a velocity that correction would be 10 m/s upward; contacts are inelastic.
    w.rope.x[40].z = 0.745;
    w.step(0.001);
    assert!(w.rope.x[40].z >= 0.754, "node 40 at {}", w.rope.x[40].z);
    assert!(
        w.rope.v[40].z < 0.05,
        "node 40 leaves at {} m/s",
        w.rope.v[40].z
    );
    for _ in 0..100 {
        w.step(0.01);
    }
    let top = w.rope.x.iter().map(|x| x.z).fold(0.0, f64::max);
    assert!(top < 0.757, "the rope rose to {top} m");
}

/// A robot link sweeping across the rope at 0.3 m/s, moved once per 10 ms control period as
/// the simulated robot moves its links: the rope it pushes moves with it, never much faster.
/// (The link's motion over a whole period was once taken as its motion in every 1 ms
/// substep: the rope it touched was dragged ten times as fast as the link moved, at metres
/// per second, and flung off the table.)
#[test]
fn a_link_that_sweeps_across_the_rope_pushes_it_no_faster_than_it_moves() {
    let mut w = world_with(&[[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]]);
    let link = |x: f64| Capsule {
        a: Vector3::new(x, -0.1, 0.785),
        b: Vector3::new(x, 0.1, 0.785),
        radius: 0.032,
    };
    let (speed, period) = (0.3, 0.01);
    let mut before = link(0.68);
    let mut fastest: f64 = 0.0;
    for k in 1..=70 {
        let now = link(0.68 + speed * period * k as f64);
        w.obstacles = vec![MovingCapsule { now, before }];
        w.step(period);
        before = now;
        fastest = w.rope.v.iter().map(|v| v.norm()).fold(fastest, f64::max);
    }
    assert!(
        w.rope.x[50].x > 0.85,
        "the rope was not pushed: node 50 at {:?}",
        w.rope.x[50]
    );
    assert!(
        fastest < 2.0 * speed,
        "the rope moved at up to {fastest} m/s, pushed by a link moving at {speed} m/s"
    );
}

#[test]
fn gripper_body_pushes_the_rope_aside() {
    let mut w = world_with(&[[0.75, -0.5, 0.755], [0.75, 0.5, 0.755]]);
    // A closed gripper pointing down, fingertips on the table, sweeps across the rope.
    let jaw = Vector3::y();
    let start = Vector3::new(0.65, 0.0, 0.752);
    w.teleport_gripper(Arm::Right, down_pose(start, jaw));
    w.close_gripper(Arm::Right, 0.0, 0.0);
    for _ in 0..20 {
        w.step(0.01);
    }
    let mut worst_pen: f64 = 0.0;
    for k in 1..=100 {
        let p = start + Vector3::new(0.2 * k as f64 / 100.0, 0.0, 0.0);
        w.set_gripper_target(Arm::Right, down_pose(p, jaw));
        w.step(0.01);
        let g = &w.grippers[1];
        for c in g.colliders(&g.pose, g.opening) {
            for s in w.rope.x.windows(2) {
                let d = lfd_sim::geometry::segment_distance(&s[0], &s[1], &c.a, &c.b);
                worst_pen = worst_pen.max(c.radius + w.rope.params.radius - d);
            }
        }
    }
    assert!(
        w.rope.x[40].x > 0.8,
        "the rope was not pushed: node 40 at {:?}",
        w.rope.x[40]
    );
    assert!(worst_pen < 1e-3, "penetration {worst_pen}");
}

fn perturbed(seed: u64) -> World {
    let shape = seeded_shape(
        seed,
        &RopeParams::default(),
        &TableParams::default(),
        &Workspace::default(),
    )
    .unwrap();
    let mut w = world_with(&shape);
    perturb(&mut w, &Perturbation::default(), seed + 1).unwrap();
    w
}

#[test]
fn simulation_is_deterministic_for_a_seed() {
    let a = perturbed(11);
    let b = perturbed(11);
    assert_eq!(a.rope.x, b.rope.x);
    let c = perturbed(12);
    assert_ne!(a.rope.x, c.rope.x);
}

#[test]
fn perturbation_drags_five_points_by_d_pert() {
    let shape = seeded_shape(
        3,
        &RopeParams::default(),
        &TableParams::default(),
        &Workspace::default(),
    )
    .unwrap();
    let mut w = world_with(&shape);
    for _ in 0..50 {
        w.step(0.01);
    }
    let before = w.rope.x.clone();
    let pert = Perturbation {
        settle_time: 0.0,
        ..Perturbation::default()
    };
    let picks = perturb(&mut w, &pert, 5).unwrap();
    assert_eq!(picks.len(), 5);
    assert_eq!(
        picks.iter().map(|p| p.node).collect::<Vec<_>>(),
        vec![8, 24, 40, 56, 72]
    );
    for p in &picks {
        let d = p.moved;
        assert!(
            (d.norm() - 0.05).abs() < 1e-6,
            "node {} moved {}",
            p.node,
            d.norm()
        );
        assert!(d.z.abs() < 1e-6);
        let err = (d.y.atan2(d.x) - p.direction).rem_euclid(2.0 * std::f64::consts::PI);
        assert!(
            !(1e-6..=2.0 * std::f64::consts::PI - 1e-6).contains(&err),
            "direction off by {err}"
        );
    }
    // The rope as a whole moved.
    let shift: f64 = w
        .rope
        .x
        .iter()
        .zip(&before)
        .map(|(a, b)| (a - b).norm())
        .sum::<f64>()
        / 81.0;
    assert!(shift > 0.01, "mean shift {shift}");
    // Still on the table, not stretched, not knotted.
    assert!(w.rope.max_stretch() < 1e-3);
    assert_eq!(
        judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0])
            .unwrap()
            .kind,
        KnotKind::Unknot
    );
}

#[test]
fn a_perturbation_keeps_the_rope_on_the_table() {
    // A straight rope 2 cm in from the table's near edge (x = 0.45 m), as near as start
    // layouts lie, dragged by 10 cm.
    let table = TableParams::default();
    let shape = [[0.47, -0.45, 0.756], [0.47, 0.55, 0.756]];
    let fallen = |margin: f64| -> usize {
        (0..20)
            .filter(|&seed| {
                let mut w = world_with(&shape);
                let pert = Perturbation {
                    distance: 0.10,
                    table_margin: margin,
                    ..Perturbation::default()
                };
                let drags = perturb(&mut w, &pert, seed).unwrap();
                assert_eq!(drags.len(), 5);
                w.rope.x.iter().any(|p| p.z < table.top - 0.01)
            })
            .count()
    };
    assert_eq!(fallen(Perturbation::default().table_margin), 0);
    // Drags that may leave the table (the rule off) drop the rope over its edge.
    assert!(fallen(-1.0) >= 5, "{}", fallen(-1.0));
}

#[test]
fn drags_that_stay_on_the_table_are_the_same_with_the_table_rule() {
    // Far from every edge no drag is redrawn: the same seed gives the same rope.
    let shape = [[0.75, -0.45, 0.756], [0.75, 0.55, 0.756]];
    let run = |margin: f64| {
        let mut w = world_with(&shape);
        let pert = Perturbation {
            distance: 0.05,
            table_margin: margin,
            ..Perturbation::default()
        };
        perturb(&mut w, &pert, 7).unwrap();
        w.rope.x
    };
    assert_eq!(run(0.03), run(-1.0));
}

//! A scripted overhand knot from a straight rope with two grippers (gripper poses driven
//! directly, no arms): the judge must call it a trefoil after pulling tight and after release,
//! and no strand may pass through another (non-neighbour segments ≥ 0.9 × diameter apart
//! throughout).
//!
//! It runs on elastic contacts (`PhysicsParams::inelastic_contacts` false), which the script
//! was tuned on: its tunnel relies on the end springing into place. With the default inelastic
//! contacts it ties from the default layout only, its pull reaches 0.27 N instead of 3.4–4 N,
//! and the loop and tunnel alone (the tightening tests' loose knot) leave no knot.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_sim::judge::{judge_knot, KnotKind, KnotReport};
use lfd_sim::overhand::{OverhandKnot, OverhandLayout};
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::world::{TableParams, World};

#[test]
fn overhand_knot_is_tied_pulled_tight_and_holds() {
    // The default layout, and the loop laid a little earlier and later along the rope.
    for pin_node in [32, 30, 35] {
        tie(OverhandLayout {
            pin_node,
            ..OverhandLayout::default()
        });
    }
}

fn tie(lay: OverhandLayout) {
    let p: RopeParams = lfd_sim::overhand::tuned_rope();
    let rope = Rope::from_polyline(p, &lay.straight_rope(p.length, p.radius)).unwrap();
    let mut w = World::new(
        rope,
        lfd_sim::overhand::tuned_physics(),
        TableParams::default(),
        Default::default(),
        World::parked_poses(),
    );
    let diameter = 2.0 * p.radius;
    let mut min_d = f64::INFINITY;
    let mut worst_stretch: f64 = 0.0;
    let mut max_tension: f64 = 0.0;
    let mut tight: Option<KnotReport> = None;
    let mut last_phase = 0;
    let grasps = OverhandKnot::new(lay).run(&mut w, 0.01, |w, phase| {
        min_d = min_d.min(w.rope.min_nonneighbour_distance());
        worst_stretch = worst_stretch.max(w.rope.max_stretch());
        if phase == 2 {
            max_tension = max_tension.max(w.stats.max_tension);
        }
        if phase == 3 && last_phase == 2 {
            // Pulled tight, both grippers still holding.
            tight = Some(judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap());
        }
        last_phase = phase;
    });
    assert!(
        grasps.iter().all(|g| !g.is_empty()),
        "a grasp missed: {grasps:?}"
    );
    let tight = tight.expect("the script has a pull-tight phase");
    assert_eq!(
        tight.kind,
        KnotKind::Trefoil,
        "{lay:?}: after pulling tight: {tight:?}"
    );
    let released = judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
    assert_eq!(
        released.kind,
        KnotKind::Trefoil,
        "{lay:?}: after release: {released:?}"
    );
    assert!(
        min_d >= 0.9 * diameter,
        "strands came within {min_d} m (diameter {diameter})"
    );
    assert!(worst_stretch < 1e-3, "stretch {worst_stretch}");
    println!("{lay:?}: max tension while pulling {max_tension:.2} N, min distance {min_d:.5} m");
    assert!(
        max_tension >= 2.0,
        "the knot was not pulled tight (2 N, as the prototype did): {max_tension} N"
    );
    assert!(w.grippers.iter().all(|g| g.held.is_empty()));
}

//! A scripted overhand knot from a straight rope with two grippers (gripper poses driven
//! directly, no arms): the judge must call it a trefoil after pulling tight, after release and
//! after the judge's tightening test, and no strand may pass through another (non-neighbour
//! segments ≥ 0.9 × diameter apart throughout).
//!
//! The script ties from its default layout only. Until the contacts became inelastic (a node
//! pushed by a surface leaves no faster than the surface moves), it also tied with the loop
//! laid two nodes earlier or three later; its tunnel relied on the end springing into place,
//! and part of that spring was the contact artefact that also flung rope ends off the table
//! (`lfd_sim::world`). Its pull then reached 3.4–4 N; now the knot draws to 0.27 N within the
//! pull, so the test asks for the tightening test instead of a tension.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_sim::judge::{judge_knot, KnotKind, KnotReport};
use lfd_sim::overhand::{OverhandKnot, OverhandLayout};
use lfd_sim::rope::{Rope, RopeParams};
use lfd_sim::tighten::{tightened_verdict, TightenParams};
use lfd_sim::world::{PhysicsParams, TableParams, World};

#[test]
fn overhand_knot_is_tied_pulled_tight_and_holds() {
    tie(OverhandLayout::default());
}

fn tie(lay: OverhandLayout) {
    let p: RopeParams = lfd_sim::overhand::tuned_rope();
    let rope = Rope::from_polyline(p, &lay.straight_rope(p.length, p.radius)).unwrap();
    let mut w = World::new(
        rope,
        PhysicsParams::default(),
        TableParams::default(),
        Default::default(),
        World::parked_poses(),
    );
    let diameter = 2.0 * p.radius;
    let mut min_d = f64::INFINITY;
    let mut worst_stretch: f64 = 0.0;
    let mut tight: Option<KnotReport> = None;
    let mut last_phase = 0;
    let grasps = OverhandKnot::new(lay).run(&mut w, 0.01, |w, phase| {
        min_d = min_d.min(w.rope.min_nonneighbour_distance());
        worst_stretch = worst_stretch.max(w.rope.max_stretch());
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
    // The knot holds when a person pulls both ends (the judge's tightening test).
    let (pulled, _) = tightened_verdict(&w, &TightenParams::default()).unwrap();
    assert_eq!(
        pulled.kind,
        KnotKind::Trefoil,
        "{lay:?}: after the tightening test: {pulled:?}"
    );
    assert!(w.grippers.iter().all(|g| g.held.is_empty()));
}

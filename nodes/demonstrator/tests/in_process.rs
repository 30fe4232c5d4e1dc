//! The demonstrator ties the overhand knot through the simulated PR2's arms (in-process, the
//! simulator stepped in its control period): from the standard straight rope, and from the
//! rope moved and turned a little (the script adapts to the rope as it lies).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use lfd_demonstrator::scenes::{StartLayout, StartState};
use lfd_demonstrator::{
    Demonstrator, KnotParams, OverhandScript, Planner, PlannerParams, RobotBackend, SimBackend,
};
use lfd_robot::RobotModel;
use lfd_sim::sim::{Sim, SimParams};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

fn hands(start: StartState) -> Demonstrator<SimBackend> {
    let params = SimParams::default();
    let shape = start.shape(
        &StartLayout::default(),
        params.rope.length,
        params.rope.radius,
    );
    let mut sim = Sim::new(params, model(), &shape, 1).unwrap();
    if let Some((p, seed)) = start.perturbation() {
        sim.perturb(&p, seed).unwrap();
    }
    sim.step(0.3);
    Demonstrator::new(
        SimBackend::new(sim),
        Planner::new(model(), PlannerParams::default()).unwrap(),
    )
}

fn tie(start: StartState) {
    let mut d = hands(start);
    let t0 = Instant::now();
    let mut script = OverhandScript::new(KnotParams::default());
    let report = d.run(&mut script).unwrap();
    let verdict = d.backend.judge().unwrap();
    println!(
        "{start:?}: {verdict:?}, {} trajectories ({} points), grasps {:?}, {:.1} s simulated in {:.2} s",
        report.trajectories,
        report.points,
        report.grasps,
        d.backend.sim.time(),
        t0.elapsed().as_secs_f64()
    );
    assert!(verdict.is_trefoil(), "{start:?}: {verdict:?}");
    assert_eq!(verdict.crossings, 3);
    assert_eq!(report.phases, 4);
    // Pin, end; end, lifted strand; standing part, end: every close took rope.
    assert_eq!(report.grasps.len(), 6, "{:?}", report.grasps);
    assert!(report.grasps.iter().all(|g| !g.nodes.is_empty()));
    // The end hand (left, the rope's free end is at +y) took the end by node 78.
    assert_eq!(script.arms(), (1, 0));
    assert!(
        report.grasps[1].nodes.contains(&78),
        "{:?}",
        report.grasps[1]
    );
    assert_eq!(report.grasps[1].gripper, 0);
    // The knot was tied by the arms: both hands are open and hold nothing at the end.
    let rope = d.backend.rope().unwrap();
    assert!(rope.held.iter().all(|h| h.is_empty()));
}

#[test]
fn ties_a_trefoil_through_the_arms_from_the_standard_rope() {
    tie(StartState::Standard);
}

#[test]
fn ties_a_trefoil_from_a_moved_and_turned_rope() {
    let start = StartState::series("moved", 4, 7, 0.0).unwrap();
    assert!(matches!(start, StartState::Moved { angle, .. } if angle.abs() > 0.1));
    tie(start);
}

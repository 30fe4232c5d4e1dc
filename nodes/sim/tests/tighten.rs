//! The judge's tightening test (`lfd_sim::tighten`): a loosely tied overhand knot (the
//! two-gripper script's loop and tunnel, not pulled) is a trefoil before and after both ends
//! are pulled apart; a tail draped under the loop's strand but never lifted over the far arc
//! is a trefoil to the judge as it lies (the closure far above the table does the threading),
//! and comes apart when pulled. Both are tied on the script's elastic contacts
//! (`overhand::tuned_physics`), and pulled both on them and on the default inelastic contacts
//! the evaluation's trials use.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::pr2::Arm;
use lfd_sim::judge::{judge_knot, KnotKind};
use lfd_sim::overhand::{OverhandKnot, OverhandLayout};
use lfd_sim::rope::Rope;
use lfd_sim::script::{run_script, PoseSpec, ScriptStep};
use lfd_sim::tighten::{tighten, tightened_verdict, TightenParams};
use lfd_sim::world::{PhysicsParams, TableParams, World};
use lfd_sim::SimError;
use nalgebra::Vector3;

fn straight_world() -> World {
    let lay = OverhandLayout::default();
    let p = lfd_sim::overhand::tuned_rope();
    let rope = Rope::from_polyline(p, &lay.straight_rope(p.length, p.radius)).unwrap();
    World::new(
        rope,
        lfd_sim::overhand::tuned_physics(),
        TableParams::default(),
        Default::default(),
        World::parked_poses(),
    )
}

/// The loop (phase 0) and the tunnel (phase 1) of the script, not pulled tight; with `drape`,
/// phase 1 stops once the strand is laid back over the end, and the end is let go inside the
/// loop instead of being lifted over its far arc.
fn loose(drape: bool) -> World {
    let mut w = straight_world();
    let mut script = OverhandKnot::new(OverhandLayout::default());
    let loop_steps = script.next_phase(&w).unwrap();
    run_script(&mut w, &loop_steps, 0.01, |_| {});
    let mut tunnel = script.next_phase(&w).unwrap();
    if drape {
        // The end's moves to a height: down to the table, up over the far arc, down to
        // place. Cut at the second, and let go.
        let lifts: Vec<usize> = tunnel
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                matches!(
                    s,
                    ScriptStep::MoveToHeight {
                        gripper: Arm::Right,
                        ..
                    }
                )
            })
            .map(|(k, _)| k)
            .collect();
        assert!(lifts.len() >= 2, "{tunnel:?}");
        tunnel.truncate(lifts[1]);
        tunnel.extend([
            ScriptStep::Open {
                gripper: Arm::Right,
                opening: 0.06,
            },
            ScriptStep::Wait { duration: 0.2 },
            ScriptStep::Move {
                gripper: Arm::Right,
                to: PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.12)),
                duration: 0.5,
            },
            ScriptStep::Wait { duration: 0.5 },
        ]);
    }
    run_script(&mut w, &tunnel, 0.01, |_| {});
    assert!(w.grippers.iter().all(|g| g.held.is_empty()));
    w
}

fn as_left(w: &World) -> KnotKind {
    judge_knot(&w.rope.centerline(), [0.0, 0.0, 1.0])
        .unwrap()
        .kind
}

#[test]
fn a_loosely_tied_overhand_knot_survives_the_pull() {
    let w = loose(false);
    assert_eq!(as_left(&w), KnotKind::Trefoil);
    let params = TightenParams::default();
    let (report, pulled) = tightened_verdict(&w, &params).unwrap();
    assert_eq!(report.kind, KnotKind::Trefoil, "{report:?}");
    // The ends were drawn apart: the knot took up the slack.
    let span = |w: &World| {
        let n = w.rope.x.len() - 1;
        (w.rope.x[n] - w.rope.x[0]).xy().norm()
    };
    println!(
        "overhand: span {:.3} m → {:.3} m, {report:?}",
        span(&w),
        span(&pulled)
    );
    assert!(
        span(&pulled) > span(&w) + 0.05,
        "{} {}",
        span(&w),
        span(&pulled)
    );
    // The world judged by the trial is untouched.
    assert_eq!(as_left(&w), KnotKind::Trefoil);
    // The same pull under the harness's physics (inelastic contacts).
    let (report, _) = tightened_verdict(&harness_physics(&w), &params).unwrap();
    assert_eq!(report.kind, KnotKind::Trefoil, "inelastic: {report:?}");
}

/// `w` stepped from now on with the default physics, as the evaluation's trials are (the
/// knots here are tied on the script's elastic contacts).
fn harness_physics(w: &World) -> World {
    let mut w = w.clone();
    w.physics = PhysicsParams::default();
    w
}

#[test]
fn a_draped_but_unthreaded_tail_slides_out() {
    let w = loose(true);
    // As it lies the judge is fooled: the closure at infinity threads the tail for it.
    assert_eq!(as_left(&w), KnotKind::Trefoil);
    let (report, _) = tightened_verdict(&w, &TightenParams::default()).unwrap();
    assert_eq!(report.kind, KnotKind::Unknot, "{report:?}");
    let (report, _) = tightened_verdict(&harness_physics(&w), &TightenParams::default()).unwrap();
    assert_eq!(report.kind, KnotKind::Unknot, "inelastic: {report:?}");
}

#[test]
fn bad_parameters_are_named() {
    let w = straight_world();
    for (params, name) in [
        (
            TightenParams {
                speed: 0.0,
                ..Default::default()
            },
            "tighten.speed",
        ),
        (
            TightenParams {
                pull: f64::NAN,
                ..Default::default()
            },
            "tighten.pull",
        ),
        (
            TightenParams {
                settle_time: -1.0,
                ..Default::default()
            },
            "tighten.settle_time",
        ),
    ] {
        match tighten(&w, &params) {
            Err(SimError::BadParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {:?}", other.map(|_| ())),
        }
    }
}

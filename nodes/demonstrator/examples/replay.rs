//! How faithfully a recorded knot demonstration can be replayed: ties the overhand knot
//! in-process with a trace of the robot's state, then replays the recorded joints from the same
//! start in a fresh simulator — sampled at `--rate` Hz like the demo library's recorder, the
//! grippers switched where the samples show a close or a release, as the executor does — and
//! prints, after every recorded segment, how far the replayed rope lies from the demonstrated
//! one and what the knot judge says.
//!
//! ```text
//! cargo run -p lfd_demonstrator --example replay -- [--rate HZ] [--shift METRES]
//! ```
//! `--shift` moves the replay's start rope along x (how sensitive the replay is to the start).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_demonstrator::backend::ArmTrajectory;
use lfd_demonstrator::scenes::{settled_along, StartLayout, StartState};
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, RobotBackend,
    SimBackend, TraceSample,
};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_sim::robot::{JointTrajectory, TrajectoryPoint};
use lfd_sim::sim::SimParams;

/// Below this jaw opening a gripper counts as closed (m), as in the executor.
const CLOSED_BELOW: f64 = 0.04;

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

/// A simulator with the standard start rope moved by `shift` along x, settled.
fn fresh(shift: f64) -> SimBackend {
    let params = SimParams::default();
    let mut shape = StartState::Standard.shape(
        &StartLayout::default(),
        params.rope.length,
        params.rope.radius,
    );
    for p in &mut shape {
        p[0] += shift;
    }
    SimBackend::new(settled_along(params, model(), &shape, 1).unwrap())
}

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().expect("a number"))
        .unwrap_or(default)
}

fn closed(s: &TraceSample) -> [bool; 2] {
    [s.openings[0] < CLOSED_BELOW, s.openings[1] < CLOSED_BELOW]
}

/// Replays trace samples `ks` (indices): grippers as demonstrated at every change, the moving
/// arms along the sampled joints in between.
fn replay(r: &mut SimBackend, trace: &[TraceSample], ks: &[usize]) {
    let mut cuts = vec![0];
    for i in 1..ks.len() {
        if closed(&trace[ks[i]]) != closed(&trace[ks[cuts[cuts.len() - 1]]]) {
            cuts.push(i);
        }
    }
    cuts.push(ks.len() - 1);
    let arm_joints = Arm::BOTH.map(|a| r.sim.robot.arm_joint_indices(a).to_vec());
    for w in cuts.windows(2) {
        let (i0, i1) = (w[0], w[1]);
        let state = closed(&trace[ks[i0]]);
        for (g, &is_closed) in Arm::BOTH.iter().zip(state.iter()) {
            let g = *g;
            let want = if is_closed {
                0.0
            } else {
                (i0..=i1)
                    .map(|i| trace[ks[i]].openings[g])
                    .fold(CLOSED_BELOW, f64::max)
            };
            if (r.sim.world.grippers[g].target_opening - want).abs() > 1e-4 {
                r.gripper(g, want).unwrap();
            }
        }
        let mut trajs = Vec::new();
        for (arm, joints) in Arm::BOTH.into_iter().zip(&arm_joints) {
            let travel: f64 = (i0..i1)
                .map(|i| {
                    joints
                        .iter()
                        .map(|&j| (trace[ks[i + 1]].q[j] - trace[ks[i]].q[j]).abs())
                        .fold(0.0, f64::max)
                })
                .sum();
            if travel < 0.02 {
                continue;
            }
            let t0 = trace[ks[i0]].time;
            let points = (i0..=i1)
                .map(|i| TrajectoryPoint {
                    time: trace[ks[i]].time - t0,
                    positions: joints.iter().map(|&j| trace[ks[i]].q[j]).collect(),
                    velocities: vec![],
                })
                .collect();
            trajs.push(ArmTrajectory {
                arm,
                trajectory: JointTrajectory {
                    joint_names: r.sim.robot.arm_joint_names(arm),
                    points,
                },
            });
        }
        if !trajs.is_empty() {
            if let Err(e) = r.follow(&trajs) {
                println!("  follow failed: {e}");
            }
        }
    }
}

fn main() {
    let rate = arg("--rate", 5.0);
    let shift = arg("--shift", 0.0);
    let k = KnotParams::default();
    let mut script = OverhandScript::new(KnotParams {
        exit_margin: arg("--exit-margin", k.exit_margin),
        drape_reach: arg("--drape-reach", k.drape_reach),
        loop_scale: arg("--loop-scale", k.loop_scale),
        ..k
    });
    let mut d = Demonstrator::new(
        fresh(0.0),
        MotionPlanner::new(model(), MotionParams::default()).unwrap(),
    );
    let demo = tie_traced(&mut d, &mut script).unwrap();
    let grasps: Vec<_> = demo.grasps.iter().map(|g| (g.gripper, &g.nodes)).collect();
    println!(
        "demonstration: {:?}, grasps (gripper, nodes) {grasps:?}",
        demo.verdict
    );

    for (s, rope) in demo.ropes.iter().enumerate() {
        let n = rope.len() - 1;
        println!(
            "rope at bound {s}: node 0 {:.3?}, node 78 {:.3?}, node {n} {:.3?}",
            rope[0].as_slice(),
            rope[78].as_slice(),
            rope[n].as_slice()
        );
    }
    let mut r = fresh(shift);
    for s in 0..demo.segments() {
        let ks = demo.sampled(s, rate);
        if ks.len() < 2 {
            continue;
        }
        replay(&mut r, &demo.trace, &ks);
        let dev = demo.deviation(s + 1, &r.rope().unwrap().nodes);
        println!(
            "segment {s}: {} samples replayed; rope at most {:.1} mm from the demonstration's; {:?}",
            ks.len(),
            dev * 1e3,
            r.judge().unwrap()
        );
    }
}

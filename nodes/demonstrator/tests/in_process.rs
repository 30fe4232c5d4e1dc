//! The demonstrator ties the overhand knot through the simulated PR2's arms (in-process, the
//! simulator stepped in its control period): from the standard straight rope, and from the
//! rope moved and turned a little (the script adapts to the rope as it lies).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_robot::pr2::Arm;
use std::time::Instant;

use lfd_demonstrator::scenes::{StartLayout, StartState};
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, RobotBackend, SimBackend,
};
use lfd_robot::RobotModel;
use lfd_sim::sim::SimParams;

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

fn hands(start: StartState) -> Demonstrator<SimBackend> {
    let sim = start.sim(SimParams::default(), model(), 1).unwrap();
    Demonstrator::new(
        SimBackend::new(sim),
        MotionPlanner::new(model(), MotionParams::default()).unwrap(),
    )
}

/// Runs the knot script as the recording demonstrator does: the arms parked wherever both
/// hands are empty between phases (where a recorded segment ends and the next look is taken).
fn run_as_recorded(
    d: &mut Demonstrator<SimBackend>,
    script: &mut OverhandScript,
) -> lfd_demonstrator::RunReport {
    d.run_with(script, &mut |h, _phase, rope| {
        if rope.held.iter().all(|held| held.is_empty()) {
            h.park()?;
        }
        Ok(())
    })
    .unwrap()
}

fn tie(start: StartState) {
    let mut d = hands(start);
    let t0 = Instant::now();
    let mut script = OverhandScript::new(KnotParams::default());
    let report = run_as_recorded(&mut d, &mut script);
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
    // Loop, drape, thread (the knot left loose: no pull).
    assert_eq!(report.phases, 3);
    // Pin, end; the draped strand; the tip: every close took rope.
    assert_eq!(report.grasps.len(), 4, "{:?}", report.grasps);
    assert!(report.grasps.iter().all(|g| !g.nodes.is_empty()));
    // The end hand (left, the rope's free end is at +y) took the end by node 78.
    assert_eq!(script.arms(), (Arm::Right, Arm::Left));
    assert!(
        report.grasps[1].nodes.contains(&78),
        "{:?}",
        report.grasps[1]
    );
    assert_eq!(report.grasps[1].gripper, Arm::Left);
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

/// A failure state: the standard rope moved 5 cm to the left and turned −0.12 rad, then
/// bunched by the paper's perturbation with 8 cm drags; the recovery lays it back straight on
/// the standard line (within 3 cm), and the knot script then ties a trefoil from there. (From
/// perturbation seeds 1–9 of this failure state: recovered within 0.1–1.4 cm. The recorder
/// keeps only demonstrations the judge calls a trefoil.)
#[test]
fn recovery_lays_the_rope_back_and_the_knot_is_tied_after_it() {
    use lfd_demonstrator::recovery::RecoveryScript;
    let failed = StartState::Moved {
        dx: 0.0,
        dy: 0.05,
        angle: -0.12,
    };
    let mut d = hands(failed);
    let pert = lfd_sim::scenario::Perturbation {
        distance: 0.08,
        ..Default::default()
    };
    d.backend.sim.perturb(&pert, 2).unwrap();
    let layout = StartLayout::default();
    let off_line = |d: &mut Demonstrator<SimBackend>| {
        let rope = d.backend.rope().unwrap();
        rope.nodes
            .iter()
            .map(|p| (p.x - layout.start[0]).abs())
            .fold(0.0, f64::max)
    };
    let before = off_line(&mut d);
    assert!(
        before > 0.09,
        "the failure state is off the line by {before} m"
    );
    let t0 = Instant::now();
    let report = d.run(&mut RecoveryScript::new(layout)).unwrap();
    let rope = d.backend.rope().unwrap();
    let after = off_line(&mut d);
    let n = rope.nodes.len();
    let span = (rope.nodes[n - 1] - rope.nodes[0]).norm();
    println!(
        "recovery: {} grasps, off the line {before:.3} → {after:.3} m, end to end {span:.3} m, {:.2} s",
        report.grasps.len(),
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(report.grasps.len(), 2);
    assert!(after < 0.03, "still {after} m off the standard line");
    assert!(span > 0.93, "end to end {span} m");
    assert!(rope.held.iter().all(|h| h.is_empty()));
    assert_eq!(d.backend.judge().unwrap().kind, "unknot");
    let mut script = OverhandScript::new(KnotParams::default());
    run_as_recorded(&mut d, &mut script);
    let verdict = d.backend.judge().unwrap();
    assert!(verdict.is_trefoil(), "after recovery: {verdict:?}");
}

#[test]
fn a_backend_keeping_frames_keeps_the_world_after_every_command() {
    let mut d = hands(StartState::Standard);
    d.backend.frames = Some(Vec::new());
    d.backend.wait(0.2).unwrap();
    d.backend.gripper(Arm::Left, 0.03).unwrap();
    let frames = d.backend.frames.take().unwrap();
    assert_eq!(frames.len(), 2);
    // The second frame is the world once the left jaws reached 3 cm; the first is before.
    assert!((frames[1].grippers[0].opening - 0.03).abs() < 1e-6);
    assert!(frames[0].grippers[0].opening > 0.05);
    assert_eq!(
        frames[1].rope.x.len(),
        d.backend.rope().unwrap().nodes.len()
    );
}

/// The failure states the recording session lays straight after the knot
/// (`config/demonstrator.yaml`'s `recovery_states`, gathered with the trial crate's
/// `failure_states` example) are loops laid twisted: two crossings in the top view where an
/// open loop has one. The recovery lays each of them straight.
#[test]
fn each_twisted_loop_of_the_recovery_states_is_laid_straight() {
    use lfd_demonstrator::recovery::RecoveryScript;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let yaml = std::fs::read_to_string(format!("{root}/config/demonstrator.yaml")).unwrap();
    let line = yaml
        .lines()
        .find(|l| l.trim_start().starts_with("recovery_states:"))
        .unwrap();
    let files: Vec<&str> = line
        .split_once('[')
        .unwrap()
        .1
        .trim_end_matches(']')
        .split(',')
        .map(str::trim)
        .collect();
    assert_eq!(files.len(), 3, "{line}");
    let layout = StartLayout::default();
    for f in files {
        let shape = lfd_sim::scenario::read_polyline(format!("{root}/{f}")).unwrap();
        let sim = lfd_demonstrator::scenes::settled_along(SimParams::default(), model(), &shape, 1)
            .unwrap();
        let mut d = Demonstrator::new(
            SimBackend::new(sim),
            MotionPlanner::new(model(), MotionParams::default()).unwrap(),
        );
        let crossings = |d: &mut Demonstrator<SimBackend>| {
            let x: Vec<[f64; 3]> = d
                .backend
                .rope()
                .unwrap()
                .nodes
                .iter()
                .map(|p| [p.x, p.y, p.z])
                .collect();
            lfd_sim::judge::gauss_code(&x, [0.0, 0.0, 1.0])
                .unwrap()
                .len()
                / 2
        };
        assert_eq!(crossings(&mut d), 2, "{f}: not a twisted loop");
        d.run(&mut RecoveryScript::new(layout)).unwrap();
        let rope = d.backend.rope().unwrap();
        let off = rope
            .nodes
            .iter()
            .map(|p| (p.x - layout.start[0]).abs())
            .fold(0.0, f64::max);
        println!("{f}: laid straight, {off:.3} m off the line at most");
        assert!(
            off < lfd_demonstrator::recovery::STRAIGHT_WITHIN,
            "{f}: {off} m off the line"
        );
        assert_eq!(crossings(&mut d), 0, "{f}: crossings left");
    }
}

/// The failure states gathered at 10 cm for the many-demonstrations library
/// (`config/failure_states/loops_10cm/`, `record.sh --recovery-states`) are ropes lying on the
/// table that cross themselves at least twice in the top view: loops the drape cannot use.
#[test]
fn every_gathered_failure_state_lies_on_the_table_and_crosses_itself() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/failure_states/loops_10cm"
    );
    let table = SimParams::default().table;
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    files.sort();
    assert!(files.len() >= 40, "{} files in {dir}", files.len());
    for f in files {
        let x = lfd_sim::scenario::read_polyline(&f).unwrap();
        assert_eq!(x.len(), 81, "{}: one point per rope node", f.display());
        for p in &x {
            assert!(
                p[2] >= table.top - 0.005
                    && (table.x[0]..=table.x[1]).contains(&p[0])
                    && (table.y[0]..=table.y[1]).contains(&p[1]),
                "{}: {p:?} is off the table",
                f.display()
            );
        }
        let crossings = lfd_sim::judge::gauss_code(&x, [0.0, 0.0, 1.0])
            .unwrap()
            .len()
            / 2;
        assert!(crossings >= 2, "{}: {crossings} crossing(s)", f.display());
    }
}

/// The rope as a cloud for the registration cost: its nodes, each segment cut in three.
fn rope_cloud(d: &mut Demonstrator<SimBackend>) -> Vec<[f64; 3]> {
    let nodes = d.backend.rope().unwrap().nodes;
    let mut out = Vec::new();
    for w in nodes.windows(2) {
        for k in 0..3 {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / 3.0);
            out.push([p.x, p.y, p.z]);
        }
    }
    out
}

/// The paper's corrective move (Fig. 4), an end too short: the loop laid with its end 10 cm
/// short of where the knot script lays it leaves 8 nodes of tail past the crossing (14 after
/// the standard loop), and the drape and thread from there leave no knot. Drawing the end out
/// (`ShortEndScript`) leaves a longer tail, and a state nearest, by the registration cost the
/// library ranks with, to the drape's start among the standard knot's segment starts; the
/// drape and thread from there tie a trefoil.
#[test]
fn an_end_too_short_is_drawn_out_and_the_knot_goes_on() {
    use lfd_demonstrator::short_end::{tail_nodes, ShortEndScript, SHORT_TAIL_NODES};
    use lfd_registration::{DemoRanker, RpmParams};
    let short = {
        let mut p = KnotParams::default();
        p.tail[1] = 0.0;
        p
    };
    let short_loop = |d: &mut Demonstrator<SimBackend>| {
        let mut first = OverhandScript::new(short).stopping_after(1);
        run_as_recorded(d, &mut first);
        d.park().unwrap();
        first
    };
    let tail = |d: &mut Demonstrator<SimBackend>, f: lfd_demonstrator::overhand::RopeFrame| {
        tail_nodes(&f.ordered(&d.backend.rope().unwrap().nodes)).unwrap()
    };

    // The standard knot's segment starts: the straight rope, after the loop, after the drape,
    // and the "done" state.
    let mut d = hands(StartState::Standard);
    let mut starts = vec![rope_cloud(&mut d)];
    let mut script = OverhandScript::new(KnotParams::default());
    d.run_with(&mut script, &mut |h, _phase, rope| {
        if rope.held.iter().all(|held| held.is_empty()) {
            h.park()?;
            starts.push(rope_cloud(h));
        }
        Ok(())
    })
    .unwrap();
    // (The last look is taken before the script says it is done.)
    assert_eq!(starts.len(), 4);
    assert!(d.backend.judge().unwrap().is_trefoil());

    // Without the corrective move: no knot.
    let mut d = hands(StartState::Standard);
    let first = short_loop(&mut d);
    let (frame, arms) = (first.frame().unwrap(), first.arms());
    let before = tail(&mut d, frame);
    assert!(before <= SHORT_TAIL_NODES, "a tail of {before} nodes");
    let mut rest = OverhandScript::resumed(KnotParams::default(), frame, arms, 1);
    let run = d.run(&mut rest);
    let v = d.backend.judge().unwrap();
    println!("from the short end: {:?}, {}", run.as_ref().err(), v.kind);
    assert!(!v.is_trefoil(), "tied from the short end: {v:?}");

    // With it.
    let mut d = hands(StartState::Standard);
    let first = short_loop(&mut d);
    let failure = rope_cloud(&mut d);
    let report = d
        .run(&mut ShortEndScript::new(
            frame,
            arms.1,
            KnotParams::default(),
        ))
        .unwrap();
    d.park().unwrap();
    assert_eq!(report.grasps.len(), 1);
    assert_eq!(report.grasps[0].gripper, arms.1);
    assert!(report.grasps[0].nodes.contains(&frame.node(short.end_node)));
    let after = tail(&mut d, first.frame().unwrap());
    println!("short end: tail {before} → {after} nodes");
    assert!(after > SHORT_TAIL_NODES, "a tail of {after} nodes");
    // Of the standard knot's segments, the drape's start is nearest: the knot goes on with
    // the drape. (The failure state itself costs about as much: 7.0e-5 against the drape's
    // 7.1e-5. A robot that repeats the move draws the end out again, to where it now lies.)
    let after_cloud = rope_cloud(&mut d);
    let ranker = DemoRanker::new(&starts, RpmParams::cost()).unwrap();
    let ranked = ranker.rank(&after_cloud).unwrap();
    let with_failure = DemoRanker::new(&[failure], RpmParams::cost())
        .unwrap()
        .rank(&after_cloud)
        .unwrap();
    println!(
        "segment starts by cost: {:?}; the failure state {:.2e}",
        ranked
            .iter()
            .map(|r| (r.index, r.cost.total))
            .collect::<Vec<_>>(),
        with_failure[0].cost.total
    );
    assert_eq!(
        ranked[0].index, 1,
        "the drape's start is nearest: {ranked:?}"
    );
    let mut rest = OverhandScript::resumed(KnotParams::default(), frame, arms, 1);
    run_as_recorded(&mut d, &mut rest);
    let v = d.backend.judge().unwrap();
    assert!(v.is_trefoil(), "after the corrective move: {v:?}");
}

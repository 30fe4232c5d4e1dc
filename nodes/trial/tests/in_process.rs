//! The executor's policy on the in-process robot, without DDS: the simulated demonstrator ties
//! the overhand knot (traced), its segments make the library, the rope is laid out straight
//! again and perturbed by the paper's protocol (d_pert = 3 cm, seed 1), and `Policy::run_goal`
//! (the executor node's step function) runs on [`InProcessRobot`]: it must choose the
//! segments in order by cost, end on the "done" state, and leave a trefoil.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::cell::RefCell;

use lfd_demonstrator::scenes::StartState;
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, RobotBackend, SimBackend,
};
use lfd_executor::PolicyConfig;
use lfd_msgs::lfd::ExecuteTaskResult;
use lfd_perception::PerceptionParams;
use lfd_robot::RobotModel;
use lfd_sim::scenario::Perturbation;
use lfd_sim::sim::SimParams;
use lfd_trial::in_process::{
    sim_planner, InProcessLibrary, InProcessRobot, LookMode, PlanMode, TransferMode,
};

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

fn fresh(seed: u64) -> SimBackend {
    SimBackend::new(
        StartState::Standard
            .sim(SimParams::default(), model(), seed)
            .unwrap(),
    )
}

#[test]
fn the_policy_ties_the_knot_in_process_from_a_perturbed_rope() {
    let model = model();
    let mut hands = Demonstrator::new(
        fresh(1),
        MotionPlanner::new(model.clone(), MotionParams::default()).unwrap(),
    );
    let demo = tie_traced(&mut hands, &mut OverhandScript::new(KnotParams::default())).unwrap();
    assert!(demo.verdict.is_trefoil(), "{:?}", demo.verdict);

    let mut replay = fresh(1);
    let pert = Perturbation {
        distance: 0.03,
        ..Default::default()
    };
    replay.sim.perturb(&pert, 1).unwrap();
    replay.sim.step(0.5);
    let config = PolicyConfig::default();
    let perception = PerceptionParams::default();
    let library = InProcessRobot::library_from_traced(
        &demo,
        &model,
        &replay.sim,
        5.0,
        &config.arms,
        LookMode::Camera,
        &perception,
    )
    .unwrap();
    let segments = library.len();
    assert_eq!(
        library.iter().map(|s| s.is_done).collect::<Vec<_>>(),
        (0..segments).map(|s| s + 1 == segments).collect::<Vec<_>>()
    );
    let robot = InProcessRobot {
        backend: RefCell::new(replay),
        library: InProcessLibrary::Traced(library),
        planner: sim_planner(&model, 20.0).unwrap(),
        perception,
        transfer_setting: ("transfer".into(), [0.1; 3]),
        look_mode: LookMode::Camera,
        transfer_mode: TransferMode::Registration,
        plan_mode: PlanMode::Trajopt,
        frames: RefCell::new(None),
        shown: RefCell::new(None),
        closed_below: config.closed_below,
    };
    let (outcome, feedback) = robot.run(&config, "", 0);
    let steps = lfd_trial::steps(&feedback);
    for s in &steps {
        println!("{s}");
    }
    let outcome = outcome.unwrap_or_else(|f| panic!("{}: {:?}", f.error, steps));
    // The segments in order, then the "done" state without motion.
    let chosen: Vec<u32> = steps.iter().map(|s| s.segment_index).collect();
    let last = segments as u32 - 1;
    assert_eq!(chosen, (0..=last).collect::<Vec<_>>(), "{steps:?}");
    assert_eq!(outcome.steps, last);
    assert_eq!(steps[steps.len() - 1].phase, "done");
    assert!(
        steps.iter().all(|s| s.cost > 0.0 && s.cost <= 1.5e-4),
        "{steps:?}"
    );
    let result = lfd_executor::policy::task_result(&Ok(outcome));
    assert_eq!(result.error_code, ExecuteTaskResult::SUCCESSFUL);
    let verdict = robot.backend.borrow_mut().judge().unwrap();
    assert!(verdict.is_trefoil(), "{verdict:?}");
}

/// The rope laid out in start layout 9 (a U, `u`). The library holds the knot from the straight
/// rope and one corrective segment: the rope laid straight from layout 3, another U. The
/// policy must choose the corrective segment first, by cost; it puts the rope down on the
/// standard line (its places fixed on the table), and from there a standard segment, the
/// knot's first, is nearest.
#[test]
fn a_corrective_segment_is_chosen_from_a_layout_and_leaves_a_state_where_the_knot_begins() {
    use lfd_demonstrator::recovery::RecoveryScript;
    use lfd_demonstrator::scenes::{settled_along, StartLayout};
    use lfd_executor::Robot;
    let model = model();
    let params = SimParams::default();
    let planner = || MotionPlanner::new(model.clone(), MotionParams::default()).unwrap();
    let at_layout = |seed: u64| {
        let l = lfd_trial::eval::start_layout(seed, &params.rope, &params.table).unwrap();
        assert_eq!(l.kind.to_string(), "u");
        SimBackend::new(settled_along(params, model.clone(), &l.shape, seed).unwrap())
    };
    let mut hands = Demonstrator::new(fresh(1), planner());
    let knot = tie_traced(&mut hands, &mut OverhandScript::new(KnotParams::default())).unwrap();
    assert!(knot.verdict.is_trefoil(), "{:?}", knot.verdict);
    let mut hands = Demonstrator::new(at_layout(3), planner());
    let fix = tie_traced(&mut hands, &mut RecoveryScript::new(StartLayout::default())).unwrap();

    let scene = at_layout(9);
    let config = PolicyConfig::default();
    let perception = PerceptionParams::default();
    let traced = |demo, id: &str| {
        let mut l = InProcessRobot::library_from_traced(
            demo,
            &model,
            &scene.sim,
            5.0,
            &config.arms,
            LookMode::Camera,
            &perception,
        )
        .unwrap();
        for s in &mut l {
            s.segment.motion.demo_id = id.into();
        }
        l
    };
    let mut library = traced(&knot, "knot");
    let standard = library.len();
    // The straightening (its first segment; the second is the parked arms).
    let mut straighten = traced(&fix, "straighten").remove(0);
    straighten.is_done = false;
    straighten.segment.is_recovery = true;
    library.push(straighten);
    let robot = InProcessRobot {
        backend: RefCell::new(scene),
        library: InProcessLibrary::Traced(library),
        planner: sim_planner(&model, 20.0).unwrap(),
        perception,
        transfer_setting: ("rope_transfer".into(), [0.1; 3]),
        look_mode: LookMode::Camera,
        transfer_mode: TransferMode::Registration,
        plan_mode: PlanMode::Trajopt,
        frames: RefCell::new(None),
        shown: RefCell::new(None),
        closed_below: config.closed_below,
    };
    let (_, feedback) = robot.run(&config, "", 1);
    let steps = lfd_trial::steps(&feedback);
    println!("{steps:?}");
    assert_eq!(steps.len(), 1, "{steps:?}");
    assert_eq!(
        (steps[0].demo_id.as_str(), steps[0].segment_index),
        ("straighten", standard as u32),
        "{steps:?}"
    );
    assert_eq!(steps[0].phase, "execute", "{steps:?}");
    // Laid straight near the standard line (x = 0.60 m) ... (with the grasps levelled,
    // `recovery_level_grasps`, its farthest node lies 7.4 cm off it; under 5 cm before) ...
    let off = robot
        .backend
        .borrow()
        .sim
        .world
        .rope
        .x
        .iter()
        .map(|p| (p.x - StartLayout::default().start[0]).abs())
        .fold(0.0, f64::max);
    assert!(off < 0.08, "a node {off:.3} m off the line");
    // ... where the knot's first segment is the nearest.
    let look = futures::executor::block_on(robot.look()).unwrap();
    let ranked = futures::executor::block_on(robot.nearest(&look.cloud, "")).unwrap();
    assert_eq!(
        (ranked[0].demo_id.as_str(), ranked[0].segment_index),
        ("knot", 0),
        "{ranked:?}"
    );
}

//! The executor's policy on a demonstration, in-process and without DDS, to see which stage
//! loses what: ties the overhand knot with the simulated demonstrator (traced at the control
//! rate, cut where the recorder cuts), makes a library of its segments and its "done" state
//! (each with its look), then runs the executor's own policy loop
//! ([`lfd_executor::Policy`], the step function of `executor_node`) from the same start, on
//! [`InProcessRobot`]: the simulator, perception, the nearest-segment ranking, registration and
//! trajopt called as libraries through their nodes' request handling. Prints every step
//! (segment chosen, cost, times), how the goal ended and the judge's verdict.
//!
//! ```text
//! cargo run -p lfd_executor --example offline_replay -- [--rate HZ] [--transfer none|rope|camera]
//!     [--resample RAD] [--pose-weight MU] [--max-waypoints N] [--plan trajopt|none]
//!     [--rot-reg R] [--seed N] [--d-pert METRES] [--step-limit N] [--slow FACTOR]
//!     [--damping D] [--friction MU] [--bending EI]
//!     [--end-node K] [--pin-node K] [--pull-node K] [--pull M] [--exit-margin M]
//!     [--loop-scale S] [--carry M] [--pick-open M] [--tail ACROSS,ALONG]
//!     [--drape-window N] [--drape-height M] [--drape-reach M] [--drape-open M] [--tip-back N]
//!     [--thread-height M]
//!     [--png PREFIX] [--demo-png PREFIX] [--view X,Y,HALF] [--demo-gauss] [--demo-nodes K,K,..]
//! ```
//! The knot flags set the [`KnotParams`] of the same names (`--carry`: `carry_height`).
//! `--transfer camera` (the default, as over DDS) looks through the simulated camera and
//! perception and transfers by TPS-RPM; `rope` looks at the rope's nodes themselves; `none`
//! executes the tool poses as demonstrated. `--plan none` executes the demonstration's joints
//! at the waypoints instead of trajopt's plan. `--seed` is the replay's camera-noise and
//! perturbation seed; `--d-pert` perturbs the replay's start rope (paper §5); `--slow` makes
//! every scripted move and wait of the demonstration that many times slower;
//! `--damping`/`--friction`/`--bending` change the rope model of both.
//! `--demo-gauss` prints, after every trajectory, gripper command and wait of the
//! demonstration, the nodes each gripper holds and the rope's Gauss code (`O2@31`: node 31
//! passes over crossing 2); `--demo-nodes` adds those nodes' positions and the grippers'.
//! `--png PREFIX` draws the replay after every executed mini-segment (`PREFIX_NNN.png`) and
//! the demonstration's rope where it failed if it did (`PREFIX_demo_failed.png`), top beside
//! front view; `--demo-png PREFIX` draws the demonstration after every trajectory, gripper
//! command and wait (`PREFIX_NNN.png`); `--view X,Y,HALF` centres the pictures on (X, Y) and
//! shows HALF metres each way (default 0.6,0.0,0.35).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_demonstrator::scenes::StartState;
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::{
    Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript, RobotBackend, SimBackend,
};
use lfd_executor::PolicyConfig;
use lfd_perception::PerceptionParams;
use lfd_robot::RobotModel;
use lfd_sim::script::ScriptStep;
use lfd_sim::sim::SimParams;
use lfd_trial::in_process::{
    sim_planner, InProcessLibrary, InProcessRobot, LookMode, PlanMode, TransferMode,
};
use std::cell::RefCell;

fn model() -> RobotModel {
    RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap()
}

/// The simulator's settings, with `--damping`, `--friction` and `--bending`.
fn sim_params() -> SimParams {
    let mut params = SimParams::default();
    params.rope.damping = parsed("--damping", params.rope.damping);
    params.rope.contact_friction = parsed("--friction", params.rope.contact_friction);
    params.rope.bending_stiffness = parsed("--bending", params.rope.bending_stiffness);
    params
}

/// A settled simulator in the standard start state.
fn fresh(seed: u64) -> SimBackend {
    SimBackend::new(
        StartState::Standard
            .sim(sim_params(), model(), seed)
            .unwrap(),
    )
}

fn arg(name: &str, default: &str) -> String {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .cloned()
        .unwrap_or_else(|| default.to_string())
}

/// The value after `name` parsed, or `default`.
fn parsed<T: std::str::FromStr + ToString>(name: &str, default: T) -> T
where
    T::Err: std::fmt::Debug,
{
    arg(name, &default.to_string()).parse().unwrap()
}

/// The comma-separated numbers after `name`, or those of `default`.
fn numbers(name: &str, default: &str) -> Vec<f64> {
    arg(name, default)
        .split(',')
        .filter(|x| !x.is_empty())
        .map(|x| x.parse().unwrap())
        .collect()
}

/// With `--png PREFIX`, the rope of `world` (top beside front view) into `PREFIX_name.png`.
fn draw(png: &str, world: &lfd_sim::world::World, name: &str) {
    if !png.is_empty() {
        let v = numbers("--view", "0.6,0.0,0.35");
        lfd_sim::render::snapshot_at(world, [v[0], v[1], 0.75], v[2], 300)
            .write_png(format!("{png}_{name}.png"))
            .unwrap();
    }
}

fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}

/// A script with every move and wait `factor` times slower.
struct Slowed {
    inner: OverhandScript,
    factor: f64,
}

impl lfd_demonstrator::Script for Slowed {
    fn next_phase(
        &mut self,
        rope: &lfd_demonstrator::RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, lfd_demonstrator::DemonstratorError> {
        let k = self.factor;
        Ok(self.inner.next_phase(rope)?.map(|steps| {
            steps
                .into_iter()
                .map(|mut st| {
                    match &mut st {
                        ScriptStep::Move { duration, .. }
                        | ScriptStep::MoveBoth { duration, .. }
                        | ScriptStep::MoveToHeight { duration, .. }
                        | ScriptStep::Wait { duration } => *duration *= k,
                        _ => {}
                    }
                    st
                })
                .collect()
        }))
    }
    fn name(&self) -> &str {
        "slowed overhand knot"
    }
}

fn main() {
    let rate: f64 = parsed("--rate", 5.0);
    let transfer_mode = arg("--transfer", "none");
    let rot_reg: f64 = parsed("--rot-reg", 0.1);
    let model = model();
    let seed: u64 = parsed("--seed", 1);
    let mut d = Demonstrator::new(
        fresh(1),
        MotionPlanner::new(model.clone(), MotionParams::default()).unwrap(),
    );
    let k = KnotParams::default();
    let knot = KnotParams {
        end_node: parsed("--end-node", k.end_node),
        pin_node: parsed("--pin-node", k.pin_node),
        pull_node: parsed("--pull-node", k.pull_node),
        pull: parsed("--pull", k.pull),
        exit_margin: parsed("--exit-margin", k.exit_margin),
        loop_scale: parsed("--loop-scale", k.loop_scale),
        carry_height: parsed("--carry", k.carry_height),
        pick_open: parsed("--pick-open", k.pick_open),
        tail: match numbers("--tail", "")[..] {
            [across, along] => [across, along],
            _ => k.tail,
        },
        drape_window: parsed("--drape-window", k.drape_window),
        drape_height: parsed("--drape-height", k.drape_height),
        drape_reach: parsed("--drape-reach", k.drape_reach),
        drape_open: parsed("--drape-open", k.drape_open),
        tip_back: parsed("--tip-back", k.tip_back),
        thread_height: parsed("--thread-height", k.thread_height),
        ..k
    };
    let slow: f64 = parsed("--slow", 1.0);
    let mut script = Slowed {
        inner: OverhandScript::new(knot),
        factor: slow,
    };
    let png = arg("--png", "");
    let demo_png = arg("--demo-png", "");
    if !demo_png.is_empty() || flag("--demo-gauss") {
        d.backend.frames = Some(Vec::new());
    }
    let tied = tie_traced(&mut d, &mut script);
    for (k, w) in d
        .backend
        .frames
        .take()
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        draw(&demo_png, w, &format!("{k:03}"));
        if flag("--demo-gauss") {
            let code = lfd_sim::judge::gauss_code(&w.rope.centerline(), [0.0, 0.0, 1.0]).unwrap();
            let code: Vec<String> = code
                .iter()
                .map(|(t, c, over)| format!("{}{}@{:.0}", if *over { "O" } else { "U" }, c, t))
                .collect();
            let held: Vec<Vec<usize>> = w
                .grippers
                .iter()
                .map(|g| g.held.iter().map(|h| h.node).collect())
                .collect();
            println!(
                "frame {k:03}: held l {:?} r {:?}; {}",
                held[0],
                held[1],
                code.join(" ")
            );
            let list = arg("--demo-nodes", "");
            if !list.is_empty() {
                for n in list.split(',').map(|t| t.parse::<usize>().unwrap()) {
                    let p = w.rope.x[n];
                    println!("    node {n}: {:.3} {:.3} {:.3}", p.x, p.y, p.z);
                }
                for g in &w.grippers {
                    let t = g.pose.translation.vector;
                    println!(
                        "    gripper {}: {:.3} {:.3} {:.3} open {:.3}",
                        g.name, t.x, t.y, t.z, g.opening
                    );
                }
            }
        }
    }
    let demo = match tied {
        Ok(demo) => demo,
        Err(e) => {
            draw(&png, &d.backend.sim.world, "demo_failed");
            panic!("the demonstration failed: {e}");
        }
    };
    println!("demonstration: {:?}", demo.verdict);

    // trajopt as the simulated launches run it (config/trajopt.yaml, self_collision off).
    let mut planner = sim_planner(&model, parsed("--pose-weight", 20.0)).unwrap();
    planner.resample_max_step = parsed("--resample", 0.03);
    let config = PolicyConfig {
        max_waypoints: parsed("--max-waypoints", 40),
        ..PolicyConfig::default()
    };
    let mut replay = fresh(seed);
    let d_pert: f64 = parsed("--d-pert", 0.0);
    if d_pert > 0.0 {
        let pert = lfd_sim::scenario::Perturbation {
            distance: d_pert,
            ..Default::default()
        };
        replay.sim.perturb(&pert, seed).unwrap();
        replay.sim.step(0.5);
    }
    let (look_mode, transfer_mode) = match transfer_mode.as_str() {
        "none" => (LookMode::Camera, TransferMode::AsDemonstrated),
        "rope" => (LookMode::RopeNodes, TransferMode::Registration),
        _ => (LookMode::Camera, TransferMode::Registration),
    };
    let perception = PerceptionParams::default();
    let library = InProcessRobot::library_from_traced(
        &demo,
        &model,
        &replay.sim,
        rate,
        &config.arms,
        look_mode,
        &perception,
    )
    .unwrap();
    let robot = InProcessRobot {
        backend: RefCell::new(replay),
        library: InProcessLibrary::Traced(library),
        planner,
        perception,
        transfer_setting: ("transfer".into(), [rot_reg; 3]),
        look_mode,
        transfer_mode,
        plan_mode: if arg("--plan", "trajopt") == "none" {
            PlanMode::Demonstrated
        } else {
            PlanMode::Trajopt
        },
        frames: RefCell::new((!png.is_empty()).then(Vec::new)),
        shown: RefCell::new(None),
        closed_below: config.closed_below,
    };
    let (outcome, feedback) = robot.run(&config, "", parsed("--step-limit", 0));
    for s in lfd_trial::steps(&feedback) {
        println!("{s}");
    }
    for (k, w) in robot.frames.take().unwrap_or_default().iter().enumerate() {
        draw(&png, w, &format!("{k:03}"));
    }
    match outcome {
        Ok(o) => println!("succeeded after {} steps: {}", o.steps, o.message),
        Err(f) => println!(
            "failed after {} steps (code {}): {}",
            f.steps,
            f.error.code(),
            f.error
        ),
    }
    println!("{:?}", robot.backend.borrow_mut().judge().unwrap());
}

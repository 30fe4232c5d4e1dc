//! The Table 1 harness (paper §5): many trials of one knot at several d_pert, each judged on
//! the rope as left and after the tightening test, written as `trials.csv`, `table.md` and
//! `success.png`.
//!
//! A trial is the paper's protocol: lay the rope out in the demonstration's initial
//! configuration (straight), drag five points uniformly spaced along it by d_pert in random
//! horizontal directions (seeded), run the task, judge. Two runners do it:
//!
//! - [`DdsRunner`]: against running nodes over DDS (the simulator's `reset`, `perturb` and
//!   `judge_knot`, the executor's `ExecuteTask`), started once for the whole run
//!   (`launch_scripts/eval.sh`);
//! - [`InProcessRunner`]: the executor's policy on [`InProcessRobot`] (simulator, perception,
//!   the demo library's ranking, registration and trajopt as libraries, through each node's
//!   own request handling), one fresh simulator per trial, several trials at once.
//!
//! The executor decides only from what the robot perceives; the judge and the rope's state
//! are used by the runner after the goal has ended.

pub mod plot;
pub mod progress;
pub mod record;
pub mod steps;
pub mod table;

use std::cell::RefCell;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lfd_demonstrator::scenes::StartState;
use lfd_demonstrator::traced::tie_traced;
use lfd_demonstrator::SimBackend;
use lfd_demonstrator::{Demonstrator, KnotParams, MotionParams, MotionPlanner, OverhandScript};
use lfd_executor::PolicyConfig;
use lfd_msgs::lfd::{ExecuteTaskGoal, ExecuteTaskResult};
use lfd_msgs::sim::{SimPerturbRequest, SimResetRequest};
use lfd_perception::PerceptionParams;
use lfd_robot::RobotModel;
use lfd_sim::sim::{Sim, SimParams};
use lfd_sim::tighten::TightenParams;

pub use plot::success_png;
pub use progress::Progress;
pub use record::{knot_task, knot_verdict, write_csv, TrialRecord, TrialSpec};
pub use table::{cells, table_markdown, wilson, Cell};

use crate::in_process::{
    sim_planner, InProcessLibrary, InProcessRobot, LookMode, PlanMode, StoreLibrary, TransferMode,
};
use crate::{refused, steps, straight_start, Trial, TrialError};

/// The seconds of the perturbation's settling, as `config/sim.yaml` (`perturb_settle_time`).
pub const PERTURB_SETTLE: f64 = 1.0;

/// The corrective segments of a library (`is_recovery`), as (demonstration id, segment
/// index): what the harness counts as a corrective step.
pub type CorrectiveSegments = HashSet<(String, u32)>;

/// The corrective segments of the library file `path`.
///
/// # Errors
/// The file is missing or not a demo library.
pub fn corrective_segments(path: &Path) -> Result<CorrectiveSegments, String> {
    let lib = lfd_demo_library::Library::open_existing(path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let all = lib
        .list(None)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(all
        .into_iter()
        .filter(|s| s.is_recovery)
        .map(|s| (s.key.demo_id, s.key.index))
        .collect())
}

fn corrective_steps(steps: &[crate::StepReport], corrective: &CorrectiveSegments) -> usize {
    steps
        .iter()
        .filter(|s| corrective.contains(&(s.demo_id.clone(), s.segment_index)))
        .count()
}

/// Start layout `seed` for a rope of `rope` on `table`, within both arms' reach.
///
/// # Errors
/// No layout fits.
pub fn start_layout(
    seed: u64,
    rope: &lfd_sim::rope::RopeParams,
    table: &lfd_sim::world::TableParams,
) -> Result<lfd_sim::layout::Layout, TrialError> {
    lfd_sim::layout::layout(seed, rope, table, &lfd_sim::scenario::Workspace::reach()).map_err(
        |e| TrialError::Refused {
            call: "layout".into(),
            message: e.to_string(),
        },
    )
}

/// Runs trials one at a time.
pub trait TrialRunner {
    /// Runs the trial `spec` to its verdict.
    ///
    /// # Errors
    /// The trial could not be run (not: the knot was not tied).
    fn run(&mut self, spec: &TrialSpec) -> Result<TrialRecord, TrialError>;
}

/// The summed phase times of a goal's feedback.
fn phase_times(steps: &[crate::StepReport]) -> [f64; 5] {
    let mut t = [0.0; 5];
    for s in steps {
        for (k, v) in s.times.iter().enumerate() {
            t[k] += v;
        }
    }
    t
}

/// Trials against running nodes over DDS.
pub struct DdsRunner {
    rt: tokio::runtime::Runtime,
    trial: Trial,
    /// Seconds to wait for a service reply.
    pub wait: Duration,
    /// Seconds a whole goal may take.
    pub goal_timeout: Duration,
    /// Step limit of each goal (0 = the executor's).
    pub step_limit: u32,
    /// Where to draw each trial's final rope (`<d_pert cm>cm_seed<seed>.png`), if anywhere.
    pub pictures: Option<PathBuf>,
    /// The library's corrective segments (counted per trial).
    pub corrective: CorrectiveSegments,
}

/// The picture file of trial `spec` in `dir`.
pub fn picture_path(dir: &Path, spec: &TrialSpec) -> PathBuf {
    let start = spec
        .layout
        .map(|l| format!("layout{l}_"))
        .unwrap_or_default();
    dir.join(format!(
        "{}_{start}{:.0}cm_seed{}.png",
        spec.knot,
        spec.d_pert * 100.0,
        spec.seed
    ))
}

impl DdsRunner {
    /// A runner over `trial`'s clients, on its own async runtime `rt`.
    pub fn new(rt: tokio::runtime::Runtime, trial: Trial) -> Self {
        Self {
            rt,
            trial,
            wait: Duration::from_secs(30),
            goal_timeout: Duration::from_secs(900),
            step_limit: 0,
            pictures: None,
            corrective: CorrectiveSegments::new(),
        }
    }
}

impl TrialRunner for DdsRunner {
    fn run(&mut self, spec: &TrialSpec) -> Result<TrialRecord, TrialError> {
        let t0 = Instant::now();
        let (wait, timeout, limit) = (self.wait, self.goal_timeout, self.step_limit);
        let trial = &self.trial;
        self.rt.block_on(async {
            let layout_kind = match spec.layout {
                Some(l) => trial
                    .reset_layout(l, spec.seed as i64, wait)
                    .await?
                    .to_string(),
                None => {
                    trial.reset_straight(spec.seed as i64, wait).await?;
                    "straight".to_string()
                }
            };
            if spec.d_pert > 0.0 {
                trial
                    .perturb(spec.d_pert, 5, spec.seed as i64, wait)
                    .await?;
            }
            let goal = ExecuteTaskGoal {
                task: knot_task(&spec.knot),
                step_limit: limit,
            };
            let id = trial.send_goal(goal, wait).await?;
            let exec = trial.wait(id, timeout, |_| {}).await?;
            let j = trial.judge(wait).await?;
            if let Some(dir) = &self.pictures {
                let rope = trial.rope(wait).await?;
                crate::write_rope_png(&rope, &picture_path(dir, spec), 400)?;
            }
            let s = steps(&exec.feedback);
            Ok(TrialRecord {
                spec: spec.clone(),
                layout_kind,
                corrective_steps: corrective_steps(&s, &self.corrective),
                phase_times: phase_times(&s),
                steps: s,
                status: format!("{:?}", exec.status),
                error_code: exec.result.error_code,
                message: exec.result.error_string.clone(),
                claimed_success: exec.result.success,
                as_left: j.kind,
                tightened: j.tightened_kind,
                wall_time: t0.elapsed().as_secs_f64(),
            })
        })
    }
}

/// Where an in-process run's segments come from.
#[derive(Debug, Clone, PartialEq)]
pub enum LibrarySource {
    /// A demo library file (as recorded over DDS by `launch_scripts/record.sh`).
    File(PathBuf),
    /// One demonstration tied in-process by the simulated demonstrator from the straight rope
    /// (camera noise seed `seed`), its segments held in memory.
    Traced {
        /// The demonstrator's seed.
        seed: u64,
    },
}

/// The in-process trials' settings: the simulated launches' configuration.
#[derive(Debug, Clone)]
pub struct InProcessSetup {
    /// The robot model.
    pub model: RobotModel,
    /// The executor's policy settings.
    pub policy: PolicyConfig,
    /// Perception's filters.
    pub perception: PerceptionParams,
    /// The simulator's settings.
    pub sim: SimParams,
    /// trajopt's μ (`config/trajopt.yaml`: 20).
    pub pose_weight: f64,
}

impl InProcessSetup {
    /// The simulated launches' settings with the PR2 model of `urdf`.
    ///
    /// # Errors
    /// The URDF cannot be read.
    pub fn new(urdf: &Path) -> Result<Self, String> {
        let model =
            RobotModel::from_urdf_file(urdf).map_err(|e| format!("{}: {e}", urdf.display()))?;
        Ok(Self {
            model,
            policy: PolicyConfig::default(),
            perception: PerceptionParams::default(),
            sim: SimParams::default(),
            pose_weight: 20.0,
        })
    }
}

/// The library of `source` for in-process robots.
///
/// # Errors
/// The file cannot be opened, or the demonstrator did not tie the knot.
pub fn in_process_library(
    setup: &InProcessSetup,
    source: &LibrarySource,
) -> Result<SharedLibrary, String> {
    match source {
        LibrarySource::File(p) => {
            let l = StoreLibrary::open(p)?;
            let n = l.segments()?;
            if n == 0 {
                return Err(format!("{}: the library has no segments", p.display()));
            }
            Ok(SharedLibrary::File(p.clone()))
        }
        LibrarySource::Traced { seed } => {
            let backend = fresh_backend(setup, *seed)?;
            let planner = MotionPlanner::new(setup.model.clone(), MotionParams::default())
                .map_err(|e| e.to_string())?;
            let mut hands = Demonstrator::new(backend, planner);
            let demo = tie_traced(&mut hands, &mut OverhandScript::new(KnotParams::default()))
                .map_err(|e| e.to_string())?;
            if !demo.verdict.is_trefoil() {
                return Err(format!(
                    "the demonstrator did not tie the knot: {:?}",
                    demo.verdict
                ));
            }
            let scene = fresh_backend(setup, *seed)?;
            let segments = InProcessRobot::library_from_traced(
                &demo,
                &setup.model,
                &scene.sim,
                5.0,
                &setup.policy.arms,
                LookMode::Camera,
                &setup.perception,
            )?;
            Ok(SharedLibrary::Traced(segments))
        }
    }
}

/// A library that each in-process runner opens for itself.
#[derive(Clone)]
pub enum SharedLibrary {
    /// A library file.
    File(PathBuf),
    /// Traced segments.
    Traced(Vec<crate::in_process::LibrarySegment>),
}

impl SharedLibrary {
    fn open(&self) -> Result<InProcessLibrary, String> {
        Ok(match self {
            SharedLibrary::File(p) => InProcessLibrary::Store(Box::new(StoreLibrary::open(p)?)),
            SharedLibrary::Traced(s) => InProcessLibrary::Traced(s.clone()),
        })
    }
}

fn fresh_backend(setup: &InProcessSetup, seed: u64) -> Result<SimBackend, String> {
    StartState::Standard
        .sim(setup.sim, setup.model.clone(), seed)
        .map(SimBackend::new)
        .map_err(|e| e.to_string())
}

/// Trials on an in-process robot: a fresh simulator per trial, reset and perturbed through
/// the sim node's own request handling.
pub struct InProcessRunner {
    setup: InProcessSetup,
    robot: InProcessRobot,
    /// Step limit of each goal (0 = the policy's).
    pub step_limit: u32,
    /// Where to draw each trial's final rope, if anywhere.
    pub pictures: Option<PathBuf>,
    /// Where to draw each trial's steps ([`steps::steps_png`]), if anywhere.
    pub step_pictures: Option<PathBuf>,
    /// The library's corrective segments (counted per trial).
    pub corrective: CorrectiveSegments,
}

impl InProcessRunner {
    /// A runner with `library`.
    ///
    /// # Errors
    /// The library cannot be opened, or the planner not made.
    pub fn new(setup: InProcessSetup, library: &SharedLibrary) -> Result<Self, String> {
        let backend = fresh_backend(&setup, 0)?;
        let robot = InProcessRobot {
            backend: RefCell::new(backend),
            library: library.open()?,
            planner: sim_planner(&setup.model, setup.pose_weight)?,
            perception: setup.perception.clone(),
            transfer_setting: ("rope_transfer".into(), [0.1; 3]),
            look_mode: LookMode::Camera,
            transfer_mode: TransferMode::Registration,
            plan_mode: PlanMode::Trajopt,
            frames: RefCell::new(None),
            shown: RefCell::new(None),
            closed_below: setup.policy.closed_below,
        };
        Ok(Self {
            setup,
            robot,
            step_limit: 0,
            pictures: None,
            step_pictures: None,
            corrective: CorrectiveSegments::new(),
        })
    }

    /// The simulator as the last trial left it.
    pub fn sim(&self) -> Sim {
        self.robot.backend.borrow().sim.clone()
    }
}

impl TrialRunner for InProcessRunner {
    fn run(&mut self, spec: &TrialSpec) -> Result<TrialRecord, TrialError> {
        let t0 = Instant::now();
        let mut backend =
            fresh_backend(&self.setup, spec.seed).map_err(|m| TrialError::Refused {
                call: "reset".into(),
                message: m,
            })?;
        let layout_kind;
        {
            let sim = &mut backend.sim;
            let p = sim.params.rope;
            let shape = match spec.layout {
                Some(l) => {
                    let l = start_layout(l, &p, &sim.params.table)?;
                    layout_kind = l.kind.to_string();
                    l.shape
                }
                None => {
                    layout_kind = "straight".to_string();
                    straight_start(p.length, p.radius)
                }
            };
            let r =
                lfd_sim::node::handle_reset(sim, &SimResetRequest::along(&shape, spec.seed as i64));
            refused("reset", r.success, &r.message)?;
            if spec.d_pert > 0.0 {
                let req = SimPerturbRequest {
                    distance: spec.d_pert,
                    points: 5,
                    seed: spec.seed as i64,
                    settle_time: 0.0,
                };
                let r = lfd_sim::node::handle_perturb(sim, &req, spec.d_pert, PERTURB_SETTLE);
                refused("perturb", r.success, &r.message)?;
            }
        }
        *self.robot.backend.borrow_mut() = backend;
        *self.robot.shown.borrow_mut() = self.step_pictures.as_ref().map(|_| Vec::new());
        let (outcome, feedback) =
            self.robot
                .run(&self.setup.policy, &knot_task(&spec.knot), self.step_limit);
        let result: ExecuteTaskResult = lfd_executor::policy::task_result(&outcome);
        let sim = &self.robot.backend.borrow().sim;
        let judge = |r: Result<lfd_sim::KnotReport, lfd_sim::SimError>| {
            r.map(|r| r.kind.name().to_string())
                .map_err(|e| TrialError::Refused {
                    call: "judge_knot".into(),
                    message: e.to_string(),
                })
        };
        if let Some(dir) = &self.pictures {
            let path = picture_path(dir, spec);
            lfd_sim::render::snapshot(&sim.world, 400)
                .write_png(&path)
                .map_err(|e| TrialError::Picture {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
        }
        let as_left = judge(sim.judge())?;
        let tightened = judge(sim.judge_tightened(&TightenParams::default()))?;
        let s = steps(&feedback);
        if let (Some(dir), Some(shown)) = (&self.step_pictures, self.robot.shown.take()) {
            let path = picture_path(dir, spec);
            let rope: Vec<[f64; 3]> = sim.world.rope.x.iter().map(|p| [p.x, p.y, p.z]).collect();
            let picture = |e: String| TrialError::Picture {
                path: path.display().to_string(),
                message: e,
            };
            let bytes = steps::steps_png(&shown, &s, &rope, &format!("{as_left}, {tightened}"))
                .map_err(|e| picture(e.to_string()))?;
            std::fs::write(&path, bytes).map_err(|e| picture(e.to_string()))?;
        }
        Ok(TrialRecord {
            spec: spec.clone(),
            layout_kind,
            corrective_steps: corrective_steps(&s, &self.corrective),
            phase_times: phase_times(&s),
            steps: s,
            status: if result.success {
                "Succeeded"
            } else {
                "Aborted"
            }
            .into(),
            error_code: result.error_code,
            message: result.error_string,
            claimed_success: result.success,
            as_left,
            tightened,
            wall_time: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Seeds `first..first + n`.
pub fn seed_range(first: u64, n: usize) -> Vec<u64> {
    (0..n as u64).map(|k| first + k).collect()
}

/// Reads a seed file: one unsigned integer per line; `#` starts a comment.
///
/// # Errors
/// The file cannot be read, or a line is not a seed (its number is named).
pub fn read_seeds(path: &Path) -> Result<Vec<u64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let l = line.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        out.push(l.parse::<u64>().map_err(|e| {
            format!(
                "{} line {}: {l:?} is not a seed: {e}",
                path.display(),
                k + 1
            )
        })?);
    }
    if out.is_empty() {
        return Err(format!("{}: no seeds", path.display()));
    }
    Ok(out)
}

/// Writes `trials.csv`, `table.md` and `success.png` into `out`.
///
/// # Errors
/// A file cannot be written.
pub fn write_outputs(
    out: &Path,
    records: &[TrialRecord],
    title: &str,
    command: &str,
) -> Result<(), String> {
    let err = |p: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", p.display());
    std::fs::create_dir_all(out).map_err(|e| err(out, &e))?;
    let csv = out.join("trials.csv");
    write_csv(&csv, records).map_err(|e| err(&csv, &e))?;
    let md = out.join("table.md");
    std::fs::write(&md, table_markdown(records, title, command)).map_err(|e| err(&md, &e))?;
    let png = out.join("success.png");
    let bytes = success_png(records, 15.0).map_err(|e| err(&png, &e))?;
    std::fs::write(&png, bytes).map_err(|e| err(&png, &e))?;
    Ok(())
}

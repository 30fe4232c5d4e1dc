//! Runs scripted gripper steps ([`lfd_sim::script::ScriptStep`]) through the arms: every move
//! is resolved against the rope and the tool poses as they are when it starts, planned by the
//! [`MotionPlanner`] and sent to the backend as joint trajectories; opens and closes are gripper
//! commands, and every close must take rope nodes.

use lfd_robot::pr2::Arm;
use lfd_sim::script::{PoseSpec, ScriptStep};
use nalgebra::{Isometry3, Vector3};

use crate::backend::{RobotBackend, RopeState};
use crate::error::DemonstratorError;
use crate::motion::{ArmMove, MotionPlanner};

/// A script made of phases, each computed from the rope as it lies when the phase starts.
pub trait Script {
    /// The steps of the next phase; `None` when the script is done.
    ///
    /// # Errors
    /// [`DemonstratorError::Script`] when the rope is not as the script needs it.
    fn next_phase(
        &mut self,
        rope: &RopeState,
    ) -> Result<Option<Vec<ScriptStep>>, DemonstratorError>;
    /// A short name for messages.
    fn name(&self) -> &str;
}

/// One close of a gripper and what it took.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Grasp {
    /// Phase of the script.
    pub phase: usize,
    /// Which gripper.
    pub gripper: Arm,
    /// Rope nodes held after the close.
    pub nodes: Vec<usize>,
}

/// What running a script did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunReport {
    /// Every close, in order.
    pub grasps: Vec<Grasp>,
    /// Phases run.
    pub phases: usize,
    /// Trajectories sent (one per arm per move).
    pub trajectories: usize,
    /// Trajectory points sent, all together.
    pub points: usize,
    /// Grasps tried again after a miss.
    pub retries: usize,
}

/// The demonstrator's hands: a backend and a planner.
#[derive(Debug)]
pub struct Demonstrator<B> {
    /// The robot.
    pub backend: B,
    /// IK planning of the moves.
    pub planner: MotionPlanner,
    /// Jaw opening of an open gripper (m).
    pub open_width: f64,
    /// How often a missed grasp is tried again.
    pub grasp_retries: usize,
    /// Moves of empty hands between tool heights above this (m) are planned in joint space.
    pub transit_height: f64,
    /// Where the arms rest between scripts (a full configuration; `None`: where they were
    /// when the first script started).
    pub home: Option<Vec<f64>>,
}

fn resolve(
    rope: &RopeState,
    tool: &[Isometry3<f64>; 2],
    g: Arm,
    spec: &PoseSpec,
) -> Result<Isometry3<f64>, DemonstratorError> {
    spec.resolve(&rope.nodes, &tool[g]).ok_or_else(|| {
        DemonstratorError::Script(format!("the rope has {} node(s)", rope.nodes.len()))
    })
}

/// A step in a few words, for messages.
pub fn step_name(step: &ScriptStep) -> String {
    match step {
        ScriptStep::Move { gripper, .. } => format!("move gripper {gripper}"),
        ScriptStep::MoveBoth { .. } => "move both grippers".into(),
        ScriptStep::MoveToHeight { gripper, z, .. } => format!("gripper {gripper} to z = {z:.3}"),
        ScriptStep::Close { gripper } => format!("close gripper {gripper}"),
        ScriptStep::Open { gripper, .. } => format!("open gripper {gripper}"),
        ScriptStep::Wait { duration } => format!("wait {duration} s"),
    }
}

impl<B: RobotBackend> Demonstrator<B> {
    /// Hands for `backend`, planning with `planner`.
    pub fn new(backend: B, planner: MotionPlanner) -> Self {
        Self {
            backend,
            planner,
            open_width: 0.06,
            grasp_retries: 2,
            transit_height: 0.80,
            home: None,
        }
    }

    fn tool_poses(&mut self) -> Result<(Vec<f64>, [Isometry3<f64>; 2]), DemonstratorError> {
        let q = self.backend.joint_positions()?;
        let t = [
            self.planner.tool_pose(&q, Arm::Left)?,
            self.planner.tool_pose(&q, Arm::Right)?,
        ];
        Ok((q, t))
    }

    fn move_arms(
        &mut self,
        specs: &[(Arm, PoseSpec)],
        duration: f64,
        report: &mut RunReport,
    ) -> Result<(), DemonstratorError> {
        let rope = self.backend.rope()?;
        let (q, tool) = self.tool_poses()?;
        let moves = specs
            .iter()
            .map(|(g, s)| {
                Ok(ArmMove {
                    arm: *g,
                    goal: resolve(&rope, &tool, *g, s)?,
                })
            })
            .collect::<Result<Vec<_>, DemonstratorError>>()?;
        // Transit moves (nothing held, high above the table at both ends) go in joint space
        // to the goal's configuration farthest from the joint limits, leaving the arm room for
        // the straight moves that follow.
        let high = |z: f64| z > self.transit_height;
        let transit = moves.iter().all(|m| {
            rope.held[m.arm].is_empty()
                && high(m.goal.translation.z)
                && high(tool[m.arm].translation.z)
        });
        if transit {
            if let Ok(trajs) = self.planner.plan_joint(&q, &moves, duration) {
                report.trajectories += trajs.len();
                report.points += trajs
                    .iter()
                    .map(|t| t.trajectory.points.len())
                    .sum::<usize>();
                return self.backend.follow(&trajs);
            }
        }
        let trajs = match self.planner.plan(&q, &moves, duration) {
            Ok(t) => t,
            // A hand holding nothing may take another way there.
            Err(
                e @ (DemonstratorError::Unreachable { .. }
                | DemonstratorError::Discontinuous { .. }),
            ) => {
                if moves.iter().any(|m| !rope.held[m.arm].is_empty()) {
                    return Err(e);
                }
                self.planner.plan_joint(&q, &moves, duration)?
            }
            Err(e) => return Err(e),
        };
        report.trajectories += trajs.len();
        report.points += trajs
            .iter()
            .map(|t| t.trajectory.points.len())
            .sum::<usize>();
        self.backend.follow(&trajs)
    }

    /// Runs one list of steps (phase `phase` of a script, for the report and messages).
    ///
    /// # Errors
    /// Planning, backend and grasp failures ([`DemonstratorError::MissedGrasp`] for a close on
    /// nothing).
    pub fn run_steps(
        &mut self,
        steps: &[ScriptStep],
        phase: usize,
        report: &mut RunReport,
    ) -> Result<(), DemonstratorError> {
        let mut last_move: [Option<ScriptStep>; 2] = [None, None];
        for (k, step) in steps.iter().enumerate() {
            let mut result = self.run_step(step, phase, k, report);
            // A missed grasp is tried again: open, back up, the approach re-aimed at the
            // rope as it lies now, close.
            if let (ScriptStep::Close { gripper }, Err(DemonstratorError::MissedGrasp { .. })) =
                (step, &result)
            {
                let g = *gripper;
                if let Some(approach) = last_move[g].clone() {
                    for _ in 0..self.grasp_retries {
                        report.retries += 1;
                        result = self.retry_grasp(g, &approach, phase, k, report);
                        if result.is_ok() {
                            break;
                        }
                    }
                }
            }
            match step {
                ScriptStep::Move { gripper, .. } => last_move[*gripper] = Some(step.clone()),
                ScriptStep::MoveToHeight { gripper, .. } => last_move[*gripper] = None,
                ScriptStep::MoveBoth { .. } => last_move = [None, None],
                _ => {}
            }
            result
                .map_err(|e| (k, step_name(step), e))
                .map_err(|(k, what, e)| DemonstratorError::Step {
                    script: String::new(),
                    phase,
                    step: k,
                    what,
                    source: Box::new(e),
                })?;
        }
        Ok(())
    }

    fn retry_grasp(
        &mut self,
        g: Arm,
        approach: &ScriptStep,
        phase: usize,
        k: usize,
        report: &mut RunReport,
    ) -> Result<(), DemonstratorError> {
        self.backend.gripper(g, self.open_width)?;
        self.move_arms(
            &[(g, PoseSpec::Relative(Vector3::new(0.0, 0.0, 0.03)))],
            0.3,
            report,
        )?;
        self.run_step(approach, phase, k, report)?;
        self.run_step(&ScriptStep::Close { gripper: g }, phase, k, report)
    }

    fn run_step(
        &mut self,
        step: &ScriptStep,
        phase: usize,
        k: usize,
        report: &mut RunReport,
    ) -> Result<(), DemonstratorError> {
        {
            match step {
                ScriptStep::Move {
                    gripper,
                    to,
                    duration,
                } => self.move_arms(&[(*gripper, *to)], *duration, report)?,
                ScriptStep::MoveBoth { to, duration } => self.move_arms(
                    &[(Arm::Left, to[0]), (Arm::Right, to[1])],
                    *duration,
                    report,
                )?,
                ScriptStep::MoveToHeight {
                    gripper,
                    z,
                    duration,
                } => {
                    let g = *gripper;
                    let (_, tool) = self.tool_poses()?;
                    let mut p = tool[g];
                    p.translation.vector.z = *z;
                    self.move_arms(&[(g, PoseSpec::Fixed(p))], *duration, report)?;
                }
                ScriptStep::Close { gripper } => {
                    let g = *gripper;
                    self.backend.gripper(g, 0.0)?;
                    let nodes = self.backend.rope()?.held[g].clone();
                    if nodes.is_empty() {
                        return Err(DemonstratorError::MissedGrasp {
                            gripper: g,
                            step: format!("phase {phase}, step {k}"),
                        });
                    }
                    report.grasps.push(Grasp {
                        phase,
                        gripper: g,
                        nodes,
                    });
                }
                ScriptStep::Open { gripper, opening } => {
                    self.backend.gripper(*gripper, *opening)?;
                }
                ScriptStep::Wait { duration } => self.backend.wait(*duration)?,
            }
        }
        Ok(())
    }

    /// Runs every phase of `script`, each computed from the rope as it lies when it starts.
    ///
    /// # Errors
    /// As [`Demonstrator::run_steps`], and the script's own errors.
    pub fn run(&mut self, script: &mut dyn Script) -> Result<RunReport, DemonstratorError> {
        self.run_with(script, &mut |_, _, _| Ok(()))
    }

    /// As [`Demonstrator::run`], calling `before_phase(self, phase, rope)` before every phase
    /// after the first (e.g. to park the arms and start a new recorded segment there).
    ///
    /// # Errors
    /// As [`Demonstrator::run`], or what `before_phase` returned.
    pub fn run_with(
        &mut self,
        script: &mut dyn Script,
        before_phase: &mut dyn FnMut(&mut Self, usize, &RopeState) -> Result<(), DemonstratorError>,
    ) -> Result<RunReport, DemonstratorError> {
        let mut report = RunReport::default();
        if self.home.is_none() {
            self.home = Some(self.backend.joint_positions()?);
        }
        loop {
            let mut rope = self.backend.rope()?;
            if report.phases > 0 {
                before_phase(self, report.phases, &rope)?;
                rope = self.backend.rope()?;
            }
            let Some(steps) = script.next_phase(&rope)? else {
                break;
            };
            let phase = report.phases;
            self.run_steps(&steps, phase, &mut report)
                .map_err(|e| match e {
                    DemonstratorError::Step {
                        phase,
                        step,
                        what,
                        source,
                        ..
                    } => DemonstratorError::Step {
                        script: script.name().to_string(),
                        phase,
                        step,
                        what,
                        source,
                    },
                    other => other,
                })?;
            report.phases += 1;
        }
        self.park()?;
        Ok(report)
    }

    /// Moves both arms back to [`Demonstrator::home`] (the hands should hold nothing), so
    /// that every script starts from the same arm configuration.
    ///
    /// # Errors
    /// The backend failed.
    pub fn park(&mut self) -> Result<(), DemonstratorError> {
        let Some(home) = self.home.clone() else {
            return Ok(());
        };
        let q = self.backend.joint_positions()?;
        if q.len() != home.len() {
            return Err(DemonstratorError::Backend(format!(
                "home has {} joints, the robot {}",
                home.len(),
                q.len()
            )));
        }
        let trajs = self.planner.plan_home(&q, &home, 1.0);
        self.backend.follow(&trajs)
    }
}

//! What the demonstrator needs from a robot: its joint positions, the rope as a person sees
//! it, joint trajectories on one or both arms, gripper commands, time passing, and the knot
//! judge. [`SimBackend`] implements it over an in-process [`lfd_sim::sim::Sim`]; the `node`
//! feature adds one over DDS (`crate::node::DdsBackend`).

use lfd_robot::pr2::Arm;
use lfd_sim::robot::{ArmStatus, JointTrajectory};
use lfd_sim::sim::Sim;
use lfd_sim::KnotKind;
use nalgebra::Vector3;

use crate::error::DemonstratorError;

/// The rope as it lies now.
#[derive(Debug, Clone, PartialEq)]
pub struct RopeState {
    /// Node positions, one end to the other (m, base_footprint).
    pub nodes: Vec<Vector3<f64>>,
    /// Radius (m).
    pub radius: f64,
    /// Nodes held by the left (0) and right (1) gripper.
    pub held: [Vec<usize>; 2],
}

/// The knot judge's verdict.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Verdict {
    /// "unknot", "trefoil", "figure_eight" or "other".
    pub kind: String,
    /// Crossings of the diagram.
    pub crossings: usize,
    /// Knot determinant.
    pub determinant: u64,
    /// The kind after the tightening test (both ends pulled apart in a copy of the world).
    pub tightened_kind: String,
}

impl Verdict {
    /// Whether the judge called it a trefoil (an overhand knot) as it lies and again after the
    /// tightening test.
    pub fn is_trefoil(&self) -> bool {
        self.kind == KnotKind::Trefoil.name() && self.tightened_kind == KnotKind::Trefoil.name()
    }
}

/// A joint trajectory for one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTrajectory {
    /// Which arm.
    pub arm: Arm,
    /// The trajectory (controller joint names, times from the start).
    pub trajectory: JointTrajectory,
}

/// A robot the demonstrator can drive.
pub trait RobotBackend {
    /// The configuration now, one entry per joint of the robot model ([`lfd_robot::RobotModel::joints`]).
    ///
    /// # Errors
    /// The backend failed.
    fn joint_positions(&mut self) -> Result<Vec<f64>, DemonstratorError>;
    /// The rope now.
    ///
    /// # Errors
    /// The backend failed.
    fn rope(&mut self) -> Result<RopeState, DemonstratorError>;
    /// Executes the trajectories (at most one per arm, started together) and waits for all.
    ///
    /// # Errors
    /// A goal failed ([`DemonstratorError::Trajectory`]), timed out, or the backend failed.
    fn follow(&mut self, trajectories: &[ArmTrajectory]) -> Result<(), DemonstratorError>;
    /// Moves gripper `gripper` (0 = l, 1 = r) to jaw opening `position` (m; narrower than now
    /// closes on whatever lies between the jaws) and waits until the jaws stop.
    ///
    /// # Errors
    /// The command failed or timed out.
    fn gripper(&mut self, gripper: Arm, position: f64) -> Result<(), DemonstratorError>;
    /// Lets `seconds` of (simulated) time pass.
    ///
    /// # Errors
    /// The backend failed.
    fn wait(&mut self, seconds: f64) -> Result<(), DemonstratorError>;
    /// Judges the rope's knot.
    ///
    /// # Errors
    /// The backend failed.
    fn judge(&mut self) -> Result<Verdict, DemonstratorError>;
}

/// [`RobotBackend`] over an in-process simulator, stepping it in its control period.
#[derive(Debug, Clone)]
pub struct SimBackend {
    /// The simulator.
    pub sim: Sim,
    /// Longest a trajectory may run past its end before it counts as failed (s of sim time).
    pub timeout: f64,
    /// Simulated seconds that pass before every trajectory and gripper command (0: none), as
    /// over DDS where the simulator runs on while the demonstrator plans and calls.
    pub latency: f64,
    /// When `Some`, every control period appends the robot's state to it (a recording of
    /// the demonstration at the control rate, as a joint-state recorder would see it).
    pub trace: Option<Vec<TraceSample>>,
    /// When `Some`, the world after every trajectory, gripper command and wait (to draw what
    /// a demonstration did, step by step).
    pub frames: Option<Vec<lfd_sim::world::World>>,
}

/// The robot's state after one control period of a [`SimBackend`] with a trace.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceSample {
    /// Simulated time (s).
    pub time: f64,
    /// Every joint of the robot model.
    pub q: Vec<f64>,
    /// Jaw openings of the grippers, indexed by arm (m).
    pub openings: [f64; 2],
}

impl SimBackend {
    /// A backend over `sim`.
    pub fn new(sim: Sim) -> Self {
        Self {
            sim,
            timeout: 5.0,
            latency: 0.0,
            trace: None,
            frames: None,
        }
    }

    /// Steps the simulator by `dt`, appending to the trace when there is one.
    fn tick(&mut self, dt: f64) {
        self.sim.step(dt);
        if let Some(trace) = &mut self.trace {
            let w = &self.sim.world;
            trace.push(TraceSample {
                time: self.sim.time(),
                q: self.sim.robot.q.clone(),
                openings: Arm::BOTH.map(|a| w.grippers[a].opening),
            });
        }
    }

    /// Keeps the world as it is now when keeping frames.
    fn keep_frame(&mut self) {
        if let Some(frames) = &mut self.frames {
            frames.push(self.sim.world.clone());
        }
    }

    /// Lets `seconds` pass, in control periods when tracing.
    fn pass(&mut self, seconds: f64) {
        if seconds <= 0.0 {
            return;
        }
        if self.trace.is_none() {
            self.sim.step(seconds);
            return;
        }
        let period = self.sim.params.control_period;
        let mut left = seconds;
        while left > 1e-12 {
            let dt = left.min(period);
            self.tick(dt);
            left -= dt;
        }
    }
}

impl RobotBackend for SimBackend {
    fn joint_positions(&mut self) -> Result<Vec<f64>, DemonstratorError> {
        Ok(self.sim.robot.q.clone())
    }

    fn rope(&mut self) -> Result<RopeState, DemonstratorError> {
        let w = &self.sim.world;
        let held = |g: Arm| {
            let mut v: Vec<usize> = w.grippers[g].held.iter().map(|h| h.node).collect();
            v.sort_unstable();
            v
        };
        Ok(RopeState {
            nodes: w.rope.x.clone(),
            radius: w.rope.params.radius,
            held: Arm::BOTH.map(held),
        })
    }

    fn follow(&mut self, trajectories: &[ArmTrajectory]) -> Result<(), DemonstratorError> {
        self.pass(self.latency);
        let mut arms = Vec::new();
        let mut longest: f64 = 0.0;
        for t in trajectories {
            let prepared = self.sim.robot.validate(t.arm, &t.trajectory).map_err(|e| {
                DemonstratorError::Trajectory {
                    arm: t.arm,
                    code: e.code,
                    message: e.message,
                }
            })?;
            longest = longest.max(t.trajectory.points.last().map_or(0.0, |p| p.time));
            self.sim.robot.start(prepared);
            arms.push(t.arm);
        }
        let period = self.sim.params.control_period;
        let limit = longest + self.timeout;
        let mut t = 0.0;
        let mut pending = arms.clone();
        while !pending.is_empty() {
            if t > limit {
                return Err(DemonstratorError::Timeout {
                    what: format!("trajectories of arms {pending:?}"),
                    seconds: limit,
                });
            }
            self.tick(period);
            t += period;
            let mut still = Vec::new();
            for &arm in &pending {
                match self.sim.robot.status(arm) {
                    ArmStatus::Running { .. } => still.push(arm),
                    ArmStatus::Done(r) => {
                        self.sim.robot.take_result(arm);
                        r.map_err(|e| DemonstratorError::Trajectory {
                            arm,
                            code: e.code,
                            message: e.message,
                        })?;
                    }
                    ArmStatus::Idle => {}
                }
            }
            pending = still;
        }
        self.keep_frame();
        Ok(())
    }

    fn gripper(&mut self, gripper: Arm, position: f64) -> Result<(), DemonstratorError> {
        let g = gripper;
        self.pass(self.latency);
        self.sim.command_gripper(g, position, 0.0);
        let period = self.sim.params.control_period;
        let mut t = 0.0;
        loop {
            let gr = &self.sim.world.grippers[g];
            if (gr.opening - gr.target_opening).abs() < 1e-6 {
                self.keep_frame();
                return Ok(());
            }
            if t > self.timeout {
                return Err(DemonstratorError::Timeout {
                    what: format!("gripper {g} to {position} m"),
                    seconds: self.timeout,
                });
            }
            self.tick(period);
            t += period;
        }
    }

    fn wait(&mut self, seconds: f64) -> Result<(), DemonstratorError> {
        self.pass(seconds);
        self.keep_frame();
        Ok(())
    }

    fn judge(&mut self) -> Result<Verdict, DemonstratorError> {
        let err = |e: lfd_sim::SimError| DemonstratorError::Backend(e.to_string());
        let r = self.sim.judge().map_err(err)?;
        let t = self
            .sim
            .judge_tightened(&lfd_sim::tighten::TightenParams::default())
            .map_err(err)?;
        Ok(Verdict {
            kind: r.kind.name().to_string(),
            crossings: r.crossings,
            determinant: r.determinant,
            tightened_kind: t.kind.name().to_string(),
        })
    }
}

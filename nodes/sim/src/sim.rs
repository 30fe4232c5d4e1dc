//! The whole simulated robot stand-in in one object: the world (rope, table, grippers), the
//! robot (arms driven by trajectories, grippers at the tool frames, links as obstacles) and the
//! head camera, stepped together in simulated time.

use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::camera::{Camera, CameraFrame, CameraParams};
use crate::error::SimError;
use crate::gripper::{GraspOutcome, GripperParams};
use crate::judge::{judge_knot, KnotReport};
use crate::robot::{ControllerParams, RobotSim};
use crate::rope::{Rope, RopeParams};
use crate::scenario::{perturb, seeded_shape, Drag, Perturbation, Workspace};
use crate::tighten::{tightened_verdict, TightenParams};
use crate::world::{PhysicsParams, TableParams, World};

/// Everything configurable (`config/sim.yaml`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// The rope.
    pub rope: RopeParams,
    /// The solver.
    pub physics: PhysicsParams,
    /// The table.
    pub table: TableParams,
    /// The grippers.
    pub gripper: GripperParams,
    /// The camera.
    pub camera: CameraParams,
    /// Head tilt of the default pose (rad, down positive).
    pub head_tilt: f64,
    /// Control period of the robot (s): trajectories are sampled and the grippers follow the
    /// tool frames at this rate.
    pub control_period: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            rope: RopeParams::default(),
            physics: PhysicsParams::default(),
            table: TableParams::default(),
            gripper: GripperParams::default(),
            camera: CameraParams::default(),
            head_tilt: 0.95,
            control_period: 0.01,
        }
    }
}

/// What a gripper command did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperResult {
    /// The grasp (for a close) — empty `nodes` when nothing was between the jaws.
    pub grasp: Option<GraspOutcome>,
    /// The opening the jaws go to (m).
    pub final_opening: f64,
}

/// The simulator.
#[derive(Debug, Clone)]
pub struct Sim {
    /// Parameters.
    pub params: SimParams,
    /// Rope, table, grippers.
    pub world: World,
    /// The robot.
    pub robot: RobotSim,
    /// The head camera.
    pub camera: Camera,
    frames: u64,
}

impl Sim {
    /// A simulator for `model` with the rope laid along `shape`.
    ///
    /// # Errors
    /// Invalid parameters, rope shape or robot model.
    pub fn new(
        params: SimParams,
        model: RobotModel,
        shape: &[[f64; 3]],
        seed: u64,
    ) -> Result<Self, SimError> {
        if !(params.control_period.is_finite() && params.control_period >= params.physics.substep) {
            return Err(SimError::BadParameter {
                name: "control_period".into(),
                value: params.control_period,
                reason: "must be finite and at least one physics substep".into(),
            });
        }
        let rope = Rope::from_polyline(params.rope, shape)?;
        let q0 = RobotSim::default_configuration(&model, params.head_tilt);
        let robot = RobotSim::new(model, q0, ControllerParams::default())?;
        let parked = Arm::BOTH.map(|a| robot.tool_pose(a));
        let world = World::new(rope, params.physics, params.table, params.gripper, parked);
        let camera = Camera::new(params.camera, seed)?;
        let mut sim = Self {
            params,
            world,
            robot,
            camera,
            frames: 0,
        };
        sim.sync_grippers();
        Ok(sim)
    }

    /// A simulator with a seeded random rope shape.
    ///
    /// # Errors
    /// As [`Sim::new`] and [`seeded_shape`].
    pub fn seeded(params: SimParams, model: RobotModel, seed: u64) -> Result<Self, SimError> {
        let shape = seeded_shape(seed, &params.rope, &params.table, &Workspace::default())?;
        Self::new(params, model, &shape, seed)
    }

    fn sync_grippers(&mut self) {
        for g in Arm::BOTH {
            let pose = self.robot.tool_pose(g);
            self.world.teleport_gripper(g, pose);
            let opening = self.world.grippers[g].opening;
            self.robot.set_gripper_opening(g, opening);
        }
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.world.time
    }

    /// True while no arm trajectory runs and every gripper has reached its commanded opening.
    pub fn is_idle(&self) -> bool {
        Arm::BOTH.iter().all(|&a| {
            !matches!(
                self.robot.status(a),
                crate::robot::ArmStatus::Running { .. }
            )
        }) && self
            .world
            .grippers
            .iter()
            .all(|g| (g.opening - g.target_opening).abs() < 1e-9)
    }

    /// Advances by `duration` seconds in control periods: the robot's controllers, then the
    /// grippers moved to the new tool frames, the arm links as obstacles, then the physics.
    pub fn step(&mut self, duration: f64) {
        let period = self.params.control_period;
        let n = ((duration / period).round() as usize).max(1);
        for _ in 0..n {
            self.robot.step(period);
            for g in Arm::BOTH {
                let pose = self.robot.tool_pose(g);
                self.world.set_gripper_target(g, pose);
            }
            self.world.obstacles = self.robot.obstacles();
            self.world.step(period);
            for g in Arm::BOTH {
                let opening = self.world.grippers[g].opening;
                self.robot.set_gripper_opening(g, opening);
            }
        }
    }

    /// Commands gripper `g` to `position` (jaw opening, m) with at most `max_effort` newtons
    /// (≤ 0: the configured cap): narrower than now closes and grasps the rope between the
    /// jaws, if any; wider opens and releases.
    pub fn command_gripper(&mut self, g: Arm, position: f64, max_effort: f64) -> GripperResult {
        if position < self.world.grippers[g].opening - 1e-9 {
            let out = self.world.close_gripper(g, position, max_effort);
            GripperResult {
                final_opening: out.final_opening,
                grasp: Some(out),
            }
        } else {
            self.world.open_gripper(g, position);
            GripperResult {
                grasp: None,
                final_opening: self.world.grippers[g].target_opening,
            }
        }
    }

    /// Renders the head camera now.
    pub fn render(&mut self) -> CameraFrame {
        self.frames += 1;
        let pose = self.camera_pose();
        self.camera.render(&self.world, &pose)
    }

    /// The head camera's optical-frame pose.
    pub fn camera_pose(&self) -> Isometry3<f64> {
        self.robot.camera_pose()
    }

    /// Judges the rope's knot (seen from above).
    ///
    /// # Errors
    /// Not for a valid rope; see [`judge_knot`].
    pub fn judge(&self) -> Result<KnotReport, SimError> {
        judge_knot(&self.world.rope.centerline(), [0.0, 0.0, 1.0])
    }

    /// Judges the rope's knot after the tightening test ([`crate::tighten`]: both ends pulled
    /// apart in a copy of the world; this simulation is not changed).
    ///
    /// # Errors
    /// Invalid `params`; see [`crate::tighten::tighten`].
    pub fn judge_tightened(&self, params: &TightenParams) -> Result<KnotReport, SimError> {
        tightened_verdict(&self.world, params).map(|(r, _)| r)
    }

    /// Puts a new rope down along `shape` (at rest), releasing both grippers.
    ///
    /// # Errors
    /// An invalid shape.
    pub fn reset_rope(&mut self, shape: &[[f64; 3]]) -> Result<(), SimError> {
        let rope = Rope::from_polyline(self.params.rope, shape)?;
        self.world.rope = rope;
        for g in 0..2 {
            self.world.grippers[g].held.clear();
            self.world.grippers[g].releasing.clear();
        }
        Ok(())
    }

    /// Puts the robot back in its start pose at once (trajectories stopped, grippers at the
    /// new tool frames).
    pub fn reset_robot(&mut self) {
        for arm in Arm::BOTH {
            self.robot.cancel(arm);
        }
        let q0 = RobotSim::default_configuration(&self.robot.model, self.params.head_tilt);
        let names: Vec<String> = self
            .robot
            .model
            .joints()
            .iter()
            .map(|j| j.name.clone())
            .collect();
        if self.robot.set_joints(&names, &q0).is_ok() {
            self.robot.obstacles();
            self.robot.obstacles();
        }
        self.sync_grippers();
    }

    /// The paper's perturbation (§5) of the rope as it lies now.
    ///
    /// # Errors
    /// See [`perturb`].
    pub fn perturb(&mut self, pert: &Perturbation, seed: u64) -> Result<Vec<Drag>, SimError> {
        perturb(&mut self.world, pert, seed)
    }
}

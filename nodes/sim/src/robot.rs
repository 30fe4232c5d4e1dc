//! The simulated robot: joint states integrated from commanded joint trajectories under the
//! URDF's velocity limits, forward kinematics through [`lfd_robot`], the tool frames that drive
//! the grippers, the head camera's pose, and the arm links as capsule obstacles for the rope.
//!
//! Trajectory goals are checked the way ros2_controllers' `joint_trajectory_controller` checks
//! them (joint names, point sizes, strictly increasing times, position limits) and finish with
//! its `control_msgs/FollowJointTrajectory` error codes.

use lfd_robot::{LinkPoses, Primitive, RobotModel};
use nalgebra::{Isometry3, Point3, Vector3};

use crate::error::SimError;
use crate::geometry::Capsule;
use crate::world::MovingCapsule;

pub use lfd_robot::pr2::ARM_JOINTS;
use lfd_robot::pr2::{Arm, CAMERA_FRAME};

/// `control_msgs/action/FollowJointTrajectory` result codes.
pub mod error_code {
    /// The trajectory was executed.
    pub const SUCCESSFUL: i32 = 0;
    /// The goal is malformed (sizes, times, limits, empty).
    pub const INVALID_GOAL: i32 = -1;
    /// The joint names do not match the controller's joints.
    pub const INVALID_JOINTS: i32 = -2;
    /// The goal's header stamp is so old the trajectory is over.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// The path left its tolerance.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// The end position was not reached within the goal time tolerance.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

/// One point of a joint trajectory (controller joint order after [`RobotSim::validate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Time from the trajectory's start (s).
    pub time: f64,
    /// Positions (rad or m).
    pub positions: Vec<f64>,
    /// Velocities (empty: positions are interpolated linearly).
    pub velocities: Vec<f64>,
}

/// A joint trajectory as a goal gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    /// Joint names, in the order of the points' entries.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<TrajectoryPoint>,
}

/// Why a trajectory goal failed: the FollowJointTrajectory error code and a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrajectoryError {
    /// One of [`error_code`].
    pub code: i32,
    /// What was wrong.
    pub message: String,
}

/// A validated trajectory, reordered to the controller's joints.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedTrajectory {
    arm: Arm,
    points: Vec<TrajectoryPoint>,
    delay: f64,
}

impl PreparedTrajectory {
    /// The trajectory started `delay` seconds after [`RobotSim::start`]: the arm holds still
    /// until then. A negative delay starts it that far in (its start was in the past), as a
    /// ROS joint trajectory controller does with a goal's header stamp.
    pub fn delayed(mut self, delay: f64) -> Self {
        self.delay = if delay.is_finite() { delay } else { 0.0 };
        self
    }
}

/// What an arm controller is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmStatus {
    /// No goal.
    Idle,
    /// Executing; `elapsed` seconds since the start, `duration` the trajectory's length.
    Running {
        /// Seconds since start (negative while a stamped start is still to come).
        elapsed: f64,
        /// Length of the trajectory (s).
        duration: f64,
    },
    /// Finished (successfully or not).
    Done(Result<(), TrajectoryError>),
}

#[derive(Debug, Clone)]
struct Active {
    traj: PreparedTrajectory,
    start_q: Vec<f64>,
    elapsed: f64,
}

/// Arm controller settings (`config/sim.yaml`, `controllers.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams {
    /// Largest |q − q_goal| at the end for success (rad or m).
    pub goal_tolerance: f64,
    /// Seconds after the trajectory's end allowed to reach the goal.
    pub goal_time_tolerance: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            goal_tolerance: 0.02,
            goal_time_tolerance: 1.0,
        }
    }
}

/// The simulated robot.
#[derive(Debug, Clone)]
pub struct RobotSim {
    /// The robot model.
    pub model: RobotModel,
    /// The configuration now (one entry per joint of [`RobotModel::joints`]).
    pub q: Vec<f64>,
    /// Controller settings.
    pub controller: ControllerParams,
    arm_joints: [Vec<usize>; 2],
    active: [Option<Active>; 2],
    done: [Option<Result<(), TrajectoryError>>; 2],
    tool_links: [usize; 2],
    camera_link: usize,
    gripper_joints: [usize; 2],
    /// (link, capsule in the link frame) for the arm links.
    shapes: Vec<(usize, Capsule)>,
    poses: LinkPoses,
    prev_obstacles: Vec<Capsule>,
}

fn robot_err(e: impl std::fmt::Display) -> SimError {
    SimError::Robot(e.to_string())
}

/// The capsule of a collision primitive (its longest axis; boxes get the larger of their two
/// other half extents as radius), in the link frame.
fn capsule_of(origin: &Isometry3<f64>, p: &Primitive) -> Option<Capsule> {
    let (half, r) = match *p {
        Primitive::Capsule { radius, length } | Primitive::Cylinder { radius, length } => {
            (Vector3::new(0.0, 0.0, 0.5 * length), radius)
        }
        Primitive::Sphere { radius } => (Vector3::zeros(), radius),
        Primitive::Box { half_extents: h } => {
            let k = if h.x >= h.y && h.x >= h.z {
                0
            } else if h.y >= h.z {
                1
            } else {
                2
            };
            let r = (0..3).filter(|&i| i != k).map(|i| h[i]).fold(0.0, f64::max);
            let mut half = Vector3::zeros();
            half[k] = (h[k] - r).max(0.0);
            (half, r)
        }
        _ => return None,
    };
    let a = (origin * Point3::from(-half)).coords;
    let b = (origin * Point3::from(half)).coords;
    Some(Capsule::new(a, b, r))
}

impl RobotSim {
    /// A robot from its model, at configuration `q0`.
    ///
    /// # Errors
    /// [`SimError::Robot`] if the model lacks the PR2's arm joints, gripper joints, tool frames
    /// or head camera frame, or `q0` is not a configuration of it.
    pub fn new(
        model: RobotModel,
        q0: Vec<f64>,
        controller: ControllerParams,
    ) -> Result<Self, SimError> {
        model
            .check_configuration(&q0, "initial configuration")
            .map_err(robot_err)?;
        let mut arm_joints = [Vec::new(), Vec::new()];
        let mut tool_links = [0; 2];
        let mut gripper_joints = [0; 2];
        for arm in Arm::BOTH {
            for j in arm.joints() {
                arm_joints[arm.index()].push(model.joint_index(&j).map_err(robot_err)?);
            }
            tool_links[arm.index()] = model.link_index(arm.tool_frame()).map_err(robot_err)?;
            gripper_joints[arm.index()] =
                model.joint_index(arm.gripper_joint()).map_err(robot_err)?;
        }
        let camera_link = model.link_index(CAMERA_FRAME).map_err(robot_err)?;
        let shapes: Vec<(usize, Capsule)> = model
            .collision_shapes()
            .iter()
            .filter(|s| {
                model.link_name(s.link).is_some_and(|n| {
                    (n.starts_with("r_") || n.starts_with("l_")) && !n.contains("gripper")
                })
            })
            .filter_map(|s| capsule_of(&s.origin, &s.primitive).map(|c| (s.link, c)))
            .collect();
        let poses = model.forward_kinematics(&q0).map_err(robot_err)?;
        let mut sim = Self {
            model,
            q: q0,
            controller,
            arm_joints,
            active: [None, None],
            done: [None, None],
            tool_links,
            camera_link,
            gripper_joints,
            shapes,
            poses,
            prev_obstacles: Vec::new(),
        };
        sim.prev_obstacles = sim.obstacle_capsules();
        Ok(sim)
    }

    /// The PR2's default configuration here: torso up 0.2 m, arms folded up and out to the
    /// sides (grippers clear of the camera's view of the table), head tilted down at the table.
    pub fn default_configuration(model: &RobotModel, head_tilt: f64) -> Vec<f64> {
        let mut q = model.zero_configuration();
        let mut set = |name: &str, v: f64| {
            if let Ok(i) = model.joint_index(name) {
                q[i] = model.joints()[i].clamp(v);
            }
        };
        set("torso_lift_joint", 0.2);
        set("head_tilt_joint", head_tilt);
        for (side, s) in [("l", 1.0), ("r", -1.0)] {
            set(&format!("{side}_shoulder_pan_joint"), s * 1.2);
            set(&format!("{side}_shoulder_lift_joint"), 0.2);
            set(&format!("{side}_upper_arm_roll_joint"), s * 1.0);
            set(&format!("{side}_elbow_flex_joint"), -1.9);
            set(&format!("{side}_forearm_roll_joint"), 0.0);
            set(&format!("{side}_wrist_flex_joint"), -0.6);
            set(&format!("{side}_wrist_roll_joint"), 0.0);
            set(&format!("{side}_gripper_joint"), 0.09);
        }
        q
    }

    /// The configuration indices of arm `arm`'s seven joints.
    pub fn arm_joint_indices(&self, arm: Arm) -> &[usize] {
        &self.arm_joints[arm.index()]
    }

    /// The controller joint names of arm `arm`.
    pub fn arm_joint_names(&self, arm: Arm) -> Vec<String> {
        self.arm_joints[arm.index()]
            .iter()
            .map(|&i| self.model.joints()[i].name.clone())
            .collect()
    }

    /// Checks a goal for arm `arm` as `joint_trajectory_controller` does and reorders it to
    /// the controller's joints.
    ///
    /// # Errors
    /// [`error_code::INVALID_JOINTS`] for names that are not exactly the arm's joints (missing,
    /// unknown or repeated); [`error_code::INVALID_GOAL`] for no points, a point of the wrong
    /// size, non-finite values, times that are negative or not strictly increasing, or
    /// positions outside the joint limits.
    pub fn validate(
        &self,
        arm: Arm,
        traj: &JointTrajectory,
    ) -> Result<PreparedTrajectory, TrajectoryError> {
        let joints = &self.arm_joints[arm.index()];
        let names = self.arm_joint_names(arm);
        let invalid = |code: i32, message: String| TrajectoryError { code, message };
        if traj.joint_names.len() != joints.len() {
            return Err(invalid(
                error_code::INVALID_JOINTS,
                format!(
                    "the goal names {} joint(s) {:?}; the controller has {} ({})",
                    traj.joint_names.len(),
                    traj.joint_names,
                    joints.len(),
                    names.join(", ")
                ),
            ));
        }
        // order[k] = index into the goal's entries of controller joint k.
        let mut order = Vec::with_capacity(joints.len());
        for n in &names {
            let hits: Vec<usize> = traj
                .joint_names
                .iter()
                .enumerate()
                .filter(|(_, g)| *g == n)
                .map(|(i, _)| i)
                .collect();
            match hits.as_slice() {
                [i] => order.push(*i),
                [] => {
                    let unknown: Vec<&String> = traj
                        .joint_names
                        .iter()
                        .filter(|g| !names.contains(g))
                        .collect();
                    return Err(invalid(
                        error_code::INVALID_JOINTS,
                        format!(
                            "joint {n:?} is missing from the goal (unknown names: {unknown:?})"
                        ),
                    ));
                }
                _ => {
                    return Err(invalid(
                        error_code::INVALID_JOINTS,
                        format!("joint {n:?} appears {} times in the goal", hits.len()),
                    ))
                }
            }
        }
        if traj.points.is_empty() {
            return Err(invalid(
                error_code::INVALID_GOAL,
                "the trajectory has no points".into(),
            ));
        }
        let mut last = f64::NEG_INFINITY;
        let mut points = Vec::with_capacity(traj.points.len());
        for (p_i, p) in traj.points.iter().enumerate() {
            if p.positions.len() != joints.len() {
                return Err(invalid(
                    error_code::INVALID_GOAL,
                    format!(
                        "point {p_i} has {} positions for {} joints",
                        p.positions.len(),
                        joints.len()
                    ),
                ));
            }
            if !p.velocities.is_empty() && p.velocities.len() != joints.len() {
                return Err(invalid(
                    error_code::INVALID_GOAL,
                    format!(
                        "point {p_i} has {} velocities for {} joints",
                        p.velocities.len(),
                        joints.len()
                    ),
                ));
            }
            if !p.time.is_finite() || p.time < 0.0 {
                return Err(invalid(
                    error_code::INVALID_GOAL,
                    format!(
                        "point {p_i}: time_from_start {} s is negative or not finite",
                        p.time
                    ),
                ));
            }
            if p.time <= last {
                return Err(invalid(
                    error_code::INVALID_GOAL,
                    format!(
                        "time_from_start must increase strictly: point {p_i} at {} s follows {} s",
                        p.time, last
                    ),
                ));
            }
            last = p.time;
            let mut pos = Vec::with_capacity(joints.len());
            let mut vel = Vec::new();
            for (k, &ji) in joints.iter().enumerate() {
                let v = p.positions[order[k]];
                let j = &self.model.joints()[ji];
                if !v.is_finite() {
                    return Err(invalid(
                        error_code::INVALID_GOAL,
                        format!("point {p_i}: position of {} is not finite", j.name),
                    ));
                }
                if !j.is_continuous() && (v < j.lower - 1e-9 || v > j.upper + 1e-9) {
                    return Err(invalid(
                        error_code::INVALID_GOAL,
                        format!(
                            "point {p_i}: {} = {v} is outside its limits [{}, {}]",
                            j.name, j.lower, j.upper
                        ),
                    ));
                }
                pos.push(v);
                if !p.velocities.is_empty() {
                    let w = p.velocities[order[k]];
                    if !w.is_finite() {
                        return Err(invalid(
                            error_code::INVALID_GOAL,
                            format!("point {p_i}: velocity of {} is not finite", j.name),
                        ));
                    }
                    vel.push(w);
                }
            }
            points.push(TrajectoryPoint {
                time: p.time,
                positions: pos,
                velocities: vel,
            });
        }
        Ok(PreparedTrajectory {
            arm,
            points,
            delay: 0.0,
        })
    }

    /// Starts a validated trajectory, replacing the arm's current one (whose result becomes
    /// "preempted" for the caller to report); a [`PreparedTrajectory::delayed`] one holds the
    /// arm where it is until its start.
    pub fn start(&mut self, traj: PreparedTrajectory) {
        let arm = traj.arm.index();
        let start_q = self.arm_joints[arm].iter().map(|&i| self.q[i]).collect();
        self.done[arm] = None;
        let elapsed = -traj.delay;
        self.active[arm] = Some(Active {
            traj,
            start_q,
            elapsed,
        });
    }

    /// Stops arm `arm` where it is.
    pub fn cancel(&mut self, arm: Arm) {
        let arm = arm.index();
        self.active[arm] = None;
        self.done[arm] = None;
    }

    /// What arm `arm`'s controller is doing.
    pub fn status(&self, arm: Arm) -> ArmStatus {
        let arm = arm.index();
        if let Some(a) = &self.active[arm] {
            let duration = a.traj.points.last().map_or(0.0, |p| p.time);
            return ArmStatus::Running {
                elapsed: a.elapsed,
                duration,
            };
        }
        match &self.done[arm] {
            Some(r) => ArmStatus::Done(r.clone()),
            None => ArmStatus::Idle,
        }
    }

    /// Takes the result of a finished trajectory (once).
    pub fn take_result(&mut self, arm: Arm) -> Option<Result<(), TrajectoryError>> {
        self.done[arm.index()].take()
    }

    /// The desired positions of an active trajectory at `t` seconds from its start: from the
    /// start configuration to the first point, then between points (linear, or cubic Hermite
    /// where the points give velocities).
    fn sample(a: &Active, t: f64) -> Vec<f64> {
        let pts = &a.traj.points;
        let n = a.start_q.len();
        let (t0, q0, v0, p1) = match pts.iter().position(|p| p.time > t) {
            Some(0) => (0.0, a.start_q.clone(), vec![0.0; n], &pts[0]),
            Some(k) => (
                pts[k - 1].time,
                pts[k - 1].positions.clone(),
                if pts[k - 1].velocities.is_empty() {
                    Vec::new()
                } else {
                    pts[k - 1].velocities.clone()
                },
                &pts[k],
            ),
            None => return pts[pts.len() - 1].positions.clone(),
        };
        let h = p1.time - t0;
        let s = if h > 0.0 {
            ((t - t0) / h).clamp(0.0, 1.0)
        } else {
            1.0
        };
        if p1.velocities.is_empty() || v0.is_empty() {
            return (0..n)
                .map(|k| q0[k] + s * (p1.positions[k] - q0[k]))
                .collect();
        }
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        (0..n)
            .map(|k| {
                h00 * q0[k] + h10 * h * v0[k] + h01 * p1.positions[k] + h11 * h * p1.velocities[k]
            })
            .collect()
    }

    /// Advances the controllers by `dt`: each joint moves toward its trajectory's desired
    /// position at no more than its URDF velocity limit; finished trajectories are judged
    /// against the goal tolerance.
    pub fn step(&mut self, dt: f64) {
        for arm in 0..2 {
            let Some(a) = self.active[arm].as_mut() else {
                continue;
            };
            a.elapsed += dt;
            let desired = Self::sample(a, a.elapsed);
            for (k, &ji) in self.arm_joints[arm].iter().enumerate() {
                let j = &self.model.joints()[ji];
                let vmax = if j.velocity.is_finite() {
                    j.velocity
                } else {
                    10.0
                };
                let dq = (desired[k] - self.q[ji]).clamp(-vmax * dt, vmax * dt);
                self.q[ji] = j.clamp(self.q[ji] + dq);
            }
            let duration = a.traj.points.last().map_or(0.0, |p| p.time);
            if a.elapsed >= duration {
                let goal = &a.traj.points[a.traj.points.len() - 1].positions;
                let worst = self.arm_joints[arm]
                    .iter()
                    .zip(goal)
                    .map(|(&ji, g)| (self.q[ji] - g).abs())
                    .fold(0.0, f64::max);
                if worst <= self.controller.goal_tolerance {
                    self.done[arm] = Some(Ok(()));
                    self.active[arm] = None;
                } else if a.elapsed >= duration + self.controller.goal_time_tolerance {
                    self.done[arm] = Some(Err(TrajectoryError {
                        code: error_code::GOAL_TOLERANCE_VIOLATED,
                        message: format!(
                            "{:.3} s after the trajectory's end a joint is still {worst:.4} from its goal (tolerance {})",
                            self.controller.goal_time_tolerance, self.controller.goal_tolerance
                        ),
                    }));
                    self.active[arm] = None;
                }
            }
        }
        if let Ok(p) = self.model.forward_kinematics(&self.q) {
            self.poses = p;
        }
    }

    /// Sets the gripper joint of arm `arm` (the jaw opening, m).
    pub fn set_gripper_opening(&mut self, arm: Arm, opening: f64) {
        let ji = self.gripper_joints[arm.index()];
        self.q[ji] = self.model.joints()[ji].clamp(opening);
    }

    /// Sets joint positions by name (e.g. the head) at once.
    ///
    /// # Errors
    /// [`SimError::Robot`] for an unknown joint or a non-finite value.
    pub fn set_joints(&mut self, names: &[String], positions: &[f64]) -> Result<(), SimError> {
        let q = self
            .model
            .configuration_from_names(&self.q, names, positions)
            .map_err(robot_err)?;
        self.q = q
            .iter()
            .zip(self.model.joints())
            .map(|(v, j)| j.clamp(*v))
            .collect();
        self.poses = self.model.forward_kinematics(&self.q).map_err(robot_err)?;
        Ok(())
    }

    /// Link poses now.
    pub fn link_poses(&self) -> &LinkPoses {
        &self.poses
    }

    /// The tool-frame pose of arm `arm` now.
    pub fn tool_pose(&self, arm: Arm) -> Isometry3<f64> {
        self.poses
            .get(self.tool_links[arm.index()])
            .copied()
            .unwrap_or_else(Isometry3::identity)
    }

    /// The pose of `head_mount_kinect_rgb_optical_frame` now.
    pub fn camera_pose(&self) -> Isometry3<f64> {
        self.poses
            .get(self.camera_link)
            .copied()
            .unwrap_or_else(Isometry3::identity)
    }

    fn obstacle_capsules(&self) -> Vec<Capsule> {
        self.shapes
            .iter()
            .filter_map(|(link, c)| self.poses.get(*link).map(|p| c.transformed(p)))
            .collect()
    }

    /// The arm links as obstacles for the rope (now and at the previous call, for friction
    /// against a moving link).
    pub fn obstacles(&mut self) -> Vec<MovingCapsule> {
        let now = self.obstacle_capsules();
        let before = if self.prev_obstacles.len() == now.len() {
            &self.prev_obstacles
        } else {
            &now
        };
        let out = now
            .iter()
            .zip(before)
            .map(|(n, b)| MovingCapsule {
                now: *n,
                before: *b,
            })
            .collect();
        self.prev_obstacles = now;
        out
    }
}

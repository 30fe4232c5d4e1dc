//! Gripper moves as joint trajectories: a move's tool poses are sampled densely along the
//! straight line (slerp for the orientation, eased start and stop), each solved by IK from the
//! previous solution, checked for accuracy, continuity and joint limits, and timed so that no
//! joint exceeds a fraction of its URDF velocity limit.

use lfd_robot::ik::{solve, IkOptions};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_sim::robot::{JointTrajectory, TrajectoryPoint};
use nalgebra::{Isometry3, Translation3};

use crate::backend::ArmTrajectory;
use crate::error::DemonstratorError;

/// Settings of the [`MotionPlanner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionParams {
    /// Largest tool translation between samples (m).
    pub max_step: f64,
    /// Largest tool rotation between samples (rad).
    pub max_rotation_step: f64,
    /// Largest time between samples (s).
    pub max_dt: f64,
    /// Largest accepted IK position error (m).
    pub position_tolerance: f64,
    /// Largest accepted IK rotation error (rad).
    pub rotation_tolerance: f64,
    /// Largest joint change between consecutive samples (rad or m): more is a flip.
    pub max_joint_jump: f64,
    /// Fraction of the URDF velocity limits the timing may use.
    pub velocity_fraction: f64,
}

impl Default for MotionParams {
    fn default() -> Self {
        Self {
            max_step: 0.02,
            max_rotation_step: 0.1,
            max_dt: 0.1,
            position_tolerance: 4e-3,
            rotation_tolerance: 3e-2,
            max_joint_jump: 0.35,
            velocity_fraction: 0.8,
        }
    }
}

/// Turns tool-pose moves into arm joint trajectories for a PR2 model.
#[derive(Debug, Clone)]
pub struct MotionPlanner {
    /// The robot model.
    pub model: RobotModel,
    /// Settings.
    pub params: MotionParams,
    tips: [String; 2],
    vars: [Vec<usize>; 2],
    names: [Vec<String>; 2],
}

/// The move of one arm: from where the tool is to `goal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmMove {
    /// Which arm.
    pub arm: Arm,
    /// The tool pose at the end.
    pub goal: Isometry3<f64>,
}

fn err(e: impl std::fmt::Display) -> DemonstratorError {
    DemonstratorError::Backend(e.to_string())
}

impl MotionPlanner {
    /// A planner for the PR2 `model` (joints `{l,r}_` + [`lfd_robot::pr2::ARM_JOINTS`], tips
    /// `{l,r}_gripper_tool_frame`).
    ///
    /// # Errors
    /// [`DemonstratorError::Backend`] if the model lacks those joints or links.
    pub fn new(model: RobotModel, params: MotionParams) -> Result<Self, DemonstratorError> {
        let mut vars = [Vec::new(), Vec::new()];
        let mut names = [Vec::new(), Vec::new()];
        for arm in Arm::BOTH {
            for n in arm.joints() {
                vars[arm].push(model.joint_index(&n).map_err(err)?);
                names[arm].push(n);
            }
        }
        let tips = Arm::BOTH.map(|a| a.tool_frame().to_string());
        for t in &tips {
            model.link_index(t).map_err(err)?;
        }
        Ok(Self {
            model,
            params,
            tips,
            vars,
            names,
        })
    }

    /// The tool pose of arm `arm` at configuration `q`.
    ///
    /// # Errors
    /// A configuration of the wrong size.
    pub fn tool_pose(&self, q: &[f64], arm: Arm) -> Result<Isometry3<f64>, DemonstratorError> {
        self.model.link_pose(q, &self.tips[arm]).map_err(err)
    }

    /// The controller joint names of arm `arm`.
    pub fn joint_names(&self, arm: Arm) -> &[String] {
        &self.names[arm]
    }

    /// Joint trajectories moving each arm of `moves` from its tool pose at `q` to its goal
    /// together, in about `duration` seconds (longer where the velocity limits need it; all
    /// arms share the timing).
    ///
    /// # Errors
    /// [`DemonstratorError::Unreachable`] or [`DemonstratorError::Discontinuous`] naming the arm and pose.
    pub fn plan(
        &self,
        q: &[f64],
        moves: &[ArmMove],
        duration: f64,
    ) -> Result<Vec<ArmTrajectory>, DemonstratorError> {
        let p = &self.params;
        let starts: Vec<Isometry3<f64>> = moves
            .iter()
            .map(|m| self.tool_pose(q, m.arm))
            .collect::<Result<_, _>>()?;
        let mut n = (duration / p.max_dt).ceil().max(1.0) as usize;
        for (m, a) in moves.iter().zip(&starts) {
            let d = (m.goal.translation.vector - a.translation.vector).norm();
            let r = a.rotation.angle_to(&m.goal.rotation);
            n = n
                .max((d / p.max_step).ceil() as usize)
                .max((r / p.max_rotation_step).ceil() as usize);
        }
        let opts = IkOptions {
            position_tolerance: 1e-5,
            rotation_tolerance: 1e-4,
            max_iterations: 100,
            ..IkOptions::default()
        };
        // samples[k][m]: arm positions of move m at sample k (k = 0 is the start).
        let mut cur = q.to_vec();
        let mut samples: Vec<Vec<Vec<f64>>> = vec![moves
            .iter()
            .map(|m| self.vars[m.arm].iter().map(|&i| q[i]).collect())
            .collect()];
        for k in 1..=n {
            let t = k as f64 / n as f64;
            let t = t * t * (3.0 - 2.0 * t);
            let mut row = Vec::with_capacity(moves.len());
            for (mi, (m, a)) in moves.iter().zip(&starts).enumerate() {
                let arm = m.arm;
                let tr = a.translation.vector.lerp(&m.goal.translation.vector, t);
                let rot = a.rotation.slerp(&m.goal.rotation, t);
                let target = Isometry3::from_parts(Translation3::from(tr), rot);
                let sol = solve(
                    &self.model,
                    &self.tips[arm],
                    &target,
                    &self.vars[arm],
                    &cur,
                    &opts,
                )
                .map_err(err)?;
                if sol.position_error > p.position_tolerance
                    || sol.rotation_error > p.rotation_tolerance
                {
                    return Err(DemonstratorError::Unreachable {
                        arm,
                        position: [tr.x, tr.y, tr.z],
                        position_error: sol.position_error,
                        rotation_error: sol.rotation_error,
                    });
                }
                let qa: Vec<f64> = self.vars[arm].iter().map(|&i| sol.q[i]).collect();
                let prev = &samples[k - 1][mi];
                for (j, (x, y)) in qa.iter().zip(prev).enumerate() {
                    if (x - y).abs() > p.max_joint_jump {
                        return Err(DemonstratorError::Discontinuous {
                            arm,
                            joint: self.names[arm][j].clone(),
                            sample: k - 1,
                            jump: (x - y).abs(),
                        });
                    }
                }
                for (&i, v) in self.vars[arm].iter().zip(&qa) {
                    cur[i] = *v;
                }
                row.push(qa);
            }
            samples.push(row);
        }
        Ok(self.timed(moves, &samples, duration))
    }

    /// Joint trajectories moving each arm of `moves` to its goal in joint space: IK of the
    /// goal alone (from `q`, then from restarts), the joints interpolated with eased start and
    /// stop. For transit moves (nothing held) whose straight tool line the arm cannot follow.
    ///
    /// # Errors
    /// [`DemonstratorError::Unreachable`] if IK finds no configuration for a goal.
    pub fn plan_joint(
        &self,
        q: &[f64],
        moves: &[ArmMove],
        duration: f64,
    ) -> Result<Vec<ArmTrajectory>, DemonstratorError> {
        let p = &self.params;
        let opts = IkOptions {
            position_tolerance: 1e-5,
            rotation_tolerance: 1e-4,
            ..IkOptions::default()
        };
        let mut ends = Vec::with_capacity(moves.len());
        let mut n = (duration / p.max_dt).ceil().max(1.0) as usize;
        for m in moves {
            let arm = m.arm;
            let sol = self.comfortable_ik(arm, &m.goal, q, &opts)?;
            if sol.position_error > p.position_tolerance
                || sol.rotation_error > p.rotation_tolerance
            {
                let t = m.goal.translation.vector;
                return Err(DemonstratorError::Unreachable {
                    arm,
                    position: [t.x, t.y, t.z],
                    position_error: sol.position_error,
                    rotation_error: sol.rotation_error,
                });
            }
            let a: Vec<f64> = self.vars[arm].iter().map(|&i| q[i]).collect();
            let b: Vec<f64> = self.vars[arm].iter().map(|&i| sol.q[i]).collect();
            let big = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            n = n.max((big / (0.5 * p.max_joint_jump)).ceil() as usize);
            ends.push((a, b));
        }
        let samples: Vec<Vec<Vec<f64>>> = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                let t = t * t * (3.0 - 2.0 * t);
                ends.iter()
                    .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect())
                    .collect()
            })
            .collect();
        Ok(self.timed(moves, &samples, duration))
    }

    /// Joint trajectories taking both arms from `q` to their configuration in `home` (eased,
    /// timed to the velocity limits, about `duration` seconds at least).
    pub fn plan_home(&self, q: &[f64], home: &[f64], duration: f64) -> Vec<ArmTrajectory> {
        let moves = Arm::BOTH.map(|arm| ArmMove {
            arm,
            goal: Isometry3::identity(),
        });
        let ends: Vec<(Vec<f64>, Vec<f64>)> = [0, 1]
            .iter()
            .map(|&arm| {
                (
                    self.vars[arm].iter().map(|&i| q[i]).collect(),
                    self.vars[arm].iter().map(|&i| home[i]).collect(),
                )
            })
            .collect();
        let big = ends
            .iter()
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f64::max);
        let n = ((duration / self.params.max_dt).ceil() as usize)
            .max((big / (0.5 * self.params.max_joint_jump)).ceil() as usize)
            .max(1);
        let samples: Vec<Vec<Vec<f64>>> = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                let t = t * t * (3.0 - 2.0 * t);
                ends.iter()
                    .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect())
                    .collect()
            })
            .collect();
        self.timed(&moves, &samples, duration)
    }

    /// How close configuration `q` of arm `arm` is to its joint limits (lower is better):
    /// Σ 1 / (margin + 0.05) over the limited joints, margins as fractions of the range.
    pub fn limit_penalty(&self, arm: Arm, q: &[f64]) -> f64 {
        self.vars[arm]
            .iter()
            .map(|&i| {
                let j = &self.model.joints()[i];
                if j.is_continuous()
                    || j.upper.partial_cmp(&j.lower) != Some(std::cmp::Ordering::Greater)
                {
                    return 0.0;
                }
                let m = ((q[i] - j.lower).min(j.upper - q[i]) / (j.upper - j.lower)).max(0.0);
                1.0 / (m + 0.05)
            })
            .sum()
    }

    /// IK of `goal` for arm `arm` from `q`, from a nominal reaching pose and from
    /// deterministic restarts; of the solutions within tolerance, the one farthest from the
    /// joint limits ([`MotionPlanner::limit_penalty`]), so that the moves that follow have room.
    fn comfortable_ik(
        &self,
        arm: Arm,
        goal: &Isometry3<f64>,
        q: &[f64],
        opts: &IkOptions,
    ) -> Result<lfd_robot::ik::IkSolution, DemonstratorError> {
        let p = &self.params;
        let s = if arm == Arm::Left { 1.0 } else { -1.0 };
        let nominal = [s * 0.3, 0.4, s * 0.3, -1.6, s * 0.5, -1.0, 0.0];
        let mut seeds = vec![q.to_vec()];
        let mut seed = q.to_vec();
        for (&i, v) in self.vars[arm].iter().zip(nominal) {
            seed[i] = self.model.joints()[i].clamp(v);
        }
        seeds.push(seed);
        let mut state: u64 = 0x2545_F491_4F6C_DD1D ^ arm.index() as u64;
        for _ in 0..24 {
            let mut r = q.to_vec();
            for &i in &self.vars[arm] {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                let j = &self.model.joints()[i];
                r[i] = if j.is_continuous() {
                    std::f64::consts::PI * (2.0 * u - 1.0)
                } else {
                    j.lower + (j.upper - j.lower) * u
                };
            }
            seeds.push(r);
        }
        let mut best: Option<(f64, lfd_robot::ik::IkSolution)> = None;
        let mut closest: Option<lfd_robot::ik::IkSolution> = None;
        for sd in &seeds {
            let sol = solve(
                &self.model,
                &self.tips[arm],
                goal,
                &self.vars[arm],
                sd,
                opts,
            )
            .map_err(err)?;
            if sol.position_error <= p.position_tolerance * 0.25
                && sol.rotation_error <= p.rotation_tolerance * 0.25
            {
                let cost = self.limit_penalty(arm, &sol.q);
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, sol));
                }
            } else if closest
                .as_ref()
                .is_none_or(|c| sol.position_error < c.position_error)
            {
                closest = Some(sol);
            }
        }
        match (best, closest) {
            (Some((_, b)), _) => Ok(b),
            (None, Some(c)) => Ok(c),
            (None, None) => Err(DemonstratorError::Backend("IK: no seeds".into())),
        }
    }

    /// Times `samples` (`samples[k][m]`, k = 0 the start) over about `duration`.
    fn timed(
        &self,
        moves: &[ArmMove],
        samples: &[Vec<Vec<f64>>],
        duration: f64,
    ) -> Vec<ArmTrajectory> {
        let p = &self.params;
        let n = samples.len() - 1;
        // Timing: the nominal spacing, stretched where a joint would be too fast.
        let dt0 = duration.max(1e-3) / n as f64;
        let mut times = Vec::with_capacity(n);
        let mut time = 0.0;
        for k in 1..=n {
            let mut dt: f64 = dt0;
            for (mi, m) in moves.iter().enumerate() {
                for (j, &vi) in self.vars[m.arm].iter().enumerate() {
                    let v = self.model.joints()[vi].velocity;
                    let vmax = if v.is_finite() && v > 0.0 { v } else { 1.0 } * p.velocity_fraction;
                    let dq = (samples[k][mi][j] - samples[k - 1][mi][j]).abs();
                    dt = dt.max(dq / vmax);
                }
            }
            time += dt;
            times.push(time);
        }
        moves
            .iter()
            .enumerate()
            .map(|(mi, m)| ArmTrajectory {
                arm: m.arm,
                trajectory: JointTrajectory {
                    joint_names: self.names[m.arm].clone(),
                    points: (1..=n)
                        .map(|k| TrajectoryPoint {
                            time: times[k - 1],
                            positions: samples[k][mi].clone(),
                            velocities: Vec::new(),
                        })
                        .collect(),
                },
            })
            .collect()
    }
}

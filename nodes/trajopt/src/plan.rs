//! Planning from a demonstration: check the request, unwrap continuous joints, resample by
//! arc length, optimize ([`crate::sco::optimize`]) and retime to the velocity limits.

use std::collections::HashSet;

use lfd_robot::nalgebra::Isometry3;
use lfd_robot::{Obstacle, RobotModel};

use crate::problem::{ArmTask, Problem, ScoOptions, ScoResult, LIMIT_TOLERANCE};
use crate::resample::{
    arc_length_samples, interp_pose, interp_row, interp_scalar, unwrap_continuous,
};
use crate::retime::{retime, velocities};
use crate::TrajoptError;

/// Which joints and tool link make up an arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// `left` or `right`.
    pub name: String,
    /// The tool link (`l_gripper_tool_frame`, `r_gripper_tool_frame`).
    pub tool_link: String,
    /// The arm's joints, in the order of the output trajectory.
    pub joints: Vec<String>,
}

impl ArmSpec {
    /// The arm of `model` from `base_link` to `tool_link` (its movable joints, in chain
    /// order).
    ///
    /// # Errors
    /// [`TrajoptError::Robot`] for unknown links.
    pub fn from_chain(
        model: &RobotModel,
        name: &str,
        base_link: &str,
        tool_link: &str,
    ) -> Result<Self, TrajoptError> {
        let chain = model.chain(base_link, tool_link)?;
        Ok(Self {
            name: name.to_string(),
            tool_link: tool_link.to_string(),
            joints: chain
                .variables
                .iter()
                .map(|&v| model.joints()[v].name.clone())
                .collect(),
        })
    }
}

/// A planning request in robot terms (the node fills it from `PlanFollowTrajectory`).
#[derive(Debug, Clone)]
pub struct PlanInput {
    /// The arms to plan for.
    pub arms: Vec<ArmSpec>,
    /// Target tool poses per arm, one per initial point, root frame.
    pub targets: Vec<Vec<Isometry3<f64>>>,
    /// Joint names of the initial trajectory.
    pub joint_names: Vec<String>,
    /// Initial trajectory points (one value per name).
    pub points: Vec<Vec<f64>>,
    /// `time_from_start` of the initial points in seconds (empty: no timing).
    pub times: Vec<f64>,
    /// The current configuration of the whole robot, if known.
    pub current: Option<Vec<f64>>,
    /// Fix the first step to the current configuration.
    pub use_current_state: bool,
    /// The environment.
    pub obstacles: Vec<Obstacle>,
    /// Optimizer options.
    pub options: ScoOptions,
    /// Largest joint-space step when resampling (rad; 0 = keep the given steps).
    pub resample_max_step: f64,
    /// The most waypoints the optimization takes, given and resampled
    /// ([`TrajoptError::TooLarge`] beyond).
    pub max_waypoints: usize,
    /// Fraction of the URDF velocity limits the retimed trajectory may use.
    pub velocity_scale: f64,
}

/// A planned trajectory.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The arm joints, arms in request order.
    pub joint_names: Vec<String>,
    /// Positions at every point.
    pub positions: Vec<Vec<f64>>,
    /// Velocities at every point.
    pub velocities: Vec<Vec<f64>>,
    /// `time_from_start`, seconds.
    pub times: Vec<f64>,
    /// The optimizer's result (errors, distances, status).
    pub result: ScoResult,
}

/// Plans a trajectory.
///
/// # Arguments
/// * `model` - the robot.
/// * `input` - the request.
///
/// # Returns
/// The retimed trajectory and the optimizer's report.
///
/// # Errors
/// [`TrajoptError`] for every inconsistency of the request: no arms, duplicate arms,
/// unknown or duplicate joint names, missing arm joints, wrong point lengths, empty
/// trajectory, wrong target counts, non-finite values, an initial trajectory outside the
/// limits, no current state when `use_current_state` is set, a current state more than
/// [`LIMIT_TOLERANCE`] outside the limits of an arm joint when `use_current_state` is set
/// ([`TrajoptError::StartOutsideLimits`]), bad options.
pub fn plan(model: &RobotModel, input: &PlanInput) -> Result<Plan, TrajoptError> {
    if input.arms.is_empty() {
        return Err(TrajoptError::NoArms);
    }
    if input.targets.len() != input.arms.len() {
        return Err(TrajoptError::CountMismatch {
            what: "target pose arrays (one per arm)".into(),
            expected: input.arms.len(),
            got: input.targets.len(),
        });
    }
    let n_points = input.points.len();
    if n_points == 0 {
        return Err(TrajoptError::EmptyTrajectory);
    }
    if n_points > input.max_waypoints {
        return Err(TrajoptError::TooLarge {
            what: "points of the initial trajectory".into(),
            got: n_points,
            limit: input.max_waypoints,
            param: "max_waypoints",
        });
    }
    let mut seen = HashSet::new();
    for n in &input.joint_names {
        if !seen.insert(n.as_str()) {
            return Err(TrajoptError::DuplicateJoint(n.clone()));
        }
        if model.joint_index(n).is_err() && !model.mimic_joint_names().contains(n) {
            return Err(lfd_robot::RobotError::UnknownJoint(n.clone()).into());
        }
    }
    let mut arm_seen = HashSet::new();
    for a in &input.arms {
        if !arm_seen.insert(a.name.as_str()) {
            return Err(TrajoptError::DuplicateArm(a.name.clone()));
        }
        for j in &a.joints {
            if !seen.contains(j.as_str()) {
                return Err(TrajoptError::MissingJoint(j.clone()));
            }
        }
    }
    for (a, t) in input.arms.iter().zip(&input.targets) {
        if t.len() != n_points {
            return Err(TrajoptError::CountMismatch {
                what: format!("target poses of arm {:?} (one per initial point)", a.name),
                expected: n_points,
                got: t.len(),
            });
        }
    }
    if !input.times.is_empty() && input.times.len() != n_points {
        return Err(TrajoptError::CountMismatch {
            what: "initial point times".into(),
            expected: n_points,
            got: input.times.len(),
        });
    }
    if let Some(c) = &input.current {
        model.check_configuration(c, "current joint state")?;
    }
    let base0 = input
        .current
        .clone()
        .unwrap_or_else(|| model.zero_configuration());
    let mut base = Vec::with_capacity(n_points);
    for (i, p) in input.points.iter().enumerate() {
        if p.len() != input.joint_names.len() {
            return Err(TrajoptError::CountMismatch {
                what: format!("positions of initial point {i}"),
                expected: input.joint_names.len(),
                got: p.len(),
            });
        }
        let q = model
            .configuration_from_names(&base0, &input.joint_names, p)
            .map_err(|e| match e {
                lfd_robot::RobotError::NonFinite(m) => {
                    TrajoptError::NonFinite(format!("initial point {i}: {m}"))
                }
                e => e.into(),
            })?;
        for (n, &v) in input.joint_names.iter().zip(p) {
            if let Ok(j) = model.joint(n) {
                if !j.is_continuous()
                    && (v < j.lower - LIMIT_TOLERANCE || v > j.upper + LIMIT_TOLERANCE)
                {
                    return Err(TrajoptError::OutsideLimits {
                        step: i,
                        joint: n.clone(),
                        value: v,
                        lower: j.lower,
                        upper: j.upper,
                    });
                }
            }
        }
        base.push(q);
    }
    // The optimized variables.
    let mut arm_vars = Vec::new();
    for a in &input.arms {
        let vars = a
            .joints
            .iter()
            .map(|j| model.joint_index(j))
            .collect::<Result<Vec<_>, _>>()?;
        arm_vars.push(vars);
    }
    let vars: Vec<usize> = arm_vars.iter().flatten().copied().collect();
    let continuous: Vec<bool> = vars
        .iter()
        .map(|&v| model.joints()[v].is_continuous())
        .collect();
    let mut x: Vec<Vec<f64>> = base
        .iter()
        .map(|q| vars.iter().map(|&v| q[v]).collect())
        .collect();
    let start = if input.use_current_state {
        let c = input.current.as_ref().ok_or(TrajoptError::NoJointState)?;
        // Encoder overshoot at a hard stop (within LIMIT_TOLERANCE) is clamped; a reading
        // further out is a bad state (calibration, wrong model), not something to hide.
        let mut s = Vec::with_capacity(vars.len());
        for &v in &vars {
            let j = &model.joints()[v];
            let value = c[v];
            if !j.is_continuous()
                && (value < j.lower - LIMIT_TOLERANCE || value > j.upper + LIMIT_TOLERANCE)
            {
                return Err(TrajoptError::StartOutsideLimits {
                    joint: j.name.clone(),
                    value,
                    lower: j.lower,
                    upper: j.upper,
                });
            }
            s.push(j.clamp(value));
        }
        Some(s)
    } else {
        None
    };
    unwrap_continuous(&mut x, &continuous, start.as_deref());
    // Resample by arc length.
    let samples: Vec<f64> = if input.resample_max_step > 0.0 && n_points > 1 {
        arc_length_samples(&x, input.resample_max_step, input.max_waypoints)?
    } else {
        (0..n_points).map(|i| i as f64).collect()
    };
    let init: Vec<Vec<f64>> = samples.iter().map(|&s| interp_row(&x, s)).collect();
    let base_r: Vec<Vec<f64>> = samples.iter().map(|&s| interp_row(&base, s)).collect();
    let arms: Vec<ArmTask> = input
        .arms
        .iter()
        .zip(&input.targets)
        .zip(arm_vars)
        .map(|((a, t), variables)| {
            Ok(ArmTask {
                name: a.name.clone(),
                tool_link: model.link_index(&a.tool_link)?,
                variables,
                targets: samples.iter().map(|&s| interp_pose(t, s)).collect(),
            })
        })
        .collect::<Result<_, TrajoptError>>()?;
    let problem = Problem {
        arms,
        base: base_r,
        init,
        start,
        obstacles: input.obstacles.clone(),
    };
    let result = crate::sco::optimize(model, &problem, &input.options)?;
    let min_dt: Vec<f64> = if input.times.len() == n_points {
        samples
            .windows(2)
            .map(|w| {
                (interp_scalar(&input.times, w[1]) - interp_scalar(&input.times, w[0])).max(0.0)
            })
            .collect()
    } else {
        Vec::new()
    };
    let v_max: Vec<f64> = vars.iter().map(|&v| model.joints()[v].velocity).collect();
    let times = retime(&result.theta, &v_max, &min_dt, input.velocity_scale)?;
    let vel = velocities(&result.theta, &times);
    Ok(Plan {
        joint_names: vars
            .iter()
            .map(|&v| model.joints()[v].name.clone())
            .collect(),
        positions: result.theta.clone(),
        velocities: vel,
        times,
        result,
    })
}

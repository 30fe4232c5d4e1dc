//! Inverse kinematics for a tool pose: damped least squares (Levenberg–Marquardt) on the
//! geometric Jacobian, with joint limits enforced by clamping every step.
//!
//! Each iteration solves `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e` over the chosen variables, where `e`
//! stacks the position error and the rotation error `log(R_target R(q)ᵀ)` (root frame), and
//! adapts `λ` (halved after a step that reduces the error, doubled otherwise).

use nalgebra::{DMatrix, DVector, Isometry3, Vector6};

use crate::model::RobotModel;
use crate::RobotError;

/// Options of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Maximum iterations.
    pub max_iterations: usize,
    /// Convergence: position error below this (m)...
    pub position_tolerance: f64,
    /// ... and rotation error below this (rad).
    pub rotation_tolerance: f64,
    /// Initial damping λ.
    pub damping: f64,
    /// Weight of the rotation error relative to the position error (m per rad).
    pub rotation_weight: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            position_tolerance: 1e-6,
            rotation_tolerance: 1e-6,
            damping: 1e-2,
            rotation_weight: 0.2,
            max_step: 0.3,
        }
    }
}

/// The result of [`solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The configuration (full length; only the chosen variables changed).
    pub q: Vec<f64>,
    /// Remaining position error, metres.
    pub position_error: f64,
    /// Remaining rotation error, radians.
    pub rotation_error: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether both tolerances were met.
    pub converged: bool,
}

fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// Solves for a configuration that puts link `tip` at `target` (root frame), moving only
/// `variables` and starting from `q0`.
///
/// # Arguments
/// * `model` - the robot.
/// * `tip` - the link name (e.g. `r_gripper_tool_frame`).
/// * `target` - the wanted pose of `tip`, root frame.
/// * `variables` - the configuration variables to move (e.g. the 7 arm joints).
/// * `q0` - the start configuration (within limits after clamping).
/// * `options` - tolerances and damping.
///
/// # Returns
/// The best configuration found and its remaining error; `converged` says whether the
/// tolerances were met (an unreachable target gives the closest reachable pose the descent
/// found, not an error).
///
/// # Errors
/// [`RobotError::UnknownLink`], [`RobotError::WrongLength`]/[`RobotError::NonFinite`] for a
/// bad `q0`, [`RobotError::NonFinite`] for a bad target, [`RobotError::UnknownJoint`] for a
/// variable index out of range, [`RobotError::BadOption`] for invalid options.
///
/// # Example
/// ```
/// # let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
/// use lfd_robot::{ik, RobotModel};
/// let pr2 = RobotModel::from_urdf_string(&urdf).unwrap();
/// let arm = pr2.chain("torso_lift_link", "r_gripper_tool_frame").unwrap();
/// let mut q = pr2.zero_configuration();
/// q[pr2.joint_index("r_elbow_flex_joint").unwrap()] = -1.0;
/// let goal = pr2.link_pose(&q, "r_gripper_tool_frame").unwrap();
/// let q0 = pr2.zero_configuration();
/// let sol = ik::solve(&pr2, "r_gripper_tool_frame", &goal, &arm.variables, &q0, &ik::IkOptions::default()).unwrap();
/// assert!(sol.converged && sol.position_error < 1e-5);
/// ```
pub fn solve(
    model: &RobotModel,
    tip: &str,
    target: &Isometry3<f64>,
    variables: &[usize],
    q0: &[f64],
    options: &IkOptions,
) -> Result<IkSolution, RobotError> {
    let tip_i = model.link_index(tip)?;
    model.check_configuration(q0, "IK start configuration")?;
    if !target.translation.vector.iter().all(|v| v.is_finite())
        || !target.rotation.coords.iter().all(|v| v.is_finite())
    {
        return Err(RobotError::NonFinite("IK target pose".into()));
    }
    if let Some(&v) = variables.iter().find(|&&v| v >= model.dof()) {
        return Err(RobotError::UnknownJoint(format!("variable #{v}")));
    }
    if !(options.damping > 0.0 && options.rotation_weight > 0.0 && options.max_step > 0.0) {
        return Err(RobotError::BadOption(
            "IK damping, rotation_weight and max_step must be > 0".into(),
        ));
    }
    let joints = model.joints();
    let mut q: Vec<f64> = q0.iter().zip(joints).map(|(&v, j)| j.clamp(v)).collect();
    let weights = Vector6::new(
        1.0,
        1.0,
        1.0,
        options.rotation_weight,
        options.rotation_weight,
        options.rotation_weight,
    );
    let cost = |e: &Vector6<f64>| e.component_mul(&weights).norm_squared();
    let mut poses = model.forward_kinematics(&q)?;
    let mut err = pose_error(target, &poses.as_slice()[tip_i]);
    let mut lambda = options.damping;
    let n = variables.len();
    let mut iterations = 0;
    let done = |e: &Vector6<f64>| {
        e.fixed_rows::<3>(0).norm() < options.position_tolerance
            && e.fixed_rows::<3>(3).norm() < options.rotation_tolerance
    };
    while iterations < options.max_iterations && !done(&err) && n > 0 {
        iterations += 1;
        let jac = model.frame_jacobian(&poses, tip_i)?;
        let mut j = DMatrix::<f64>::zeros(6, n);
        for (c, &v) in variables.iter().enumerate() {
            for r in 0..6 {
                j[(r, c)] = jac[(r, v)] * weights[r];
            }
        }
        let e = DVector::from_iterator(6, err.component_mul(&weights).iter().copied());
        let jjt = &j * j.transpose() + DMatrix::identity(6, 6) * (lambda * lambda);
        let Some(y) = jjt.cholesky().map(|c| c.solve(&e)) else {
            lambda *= 2.0;
            continue;
        };
        let mut dq = j.transpose() * y;
        let big = dq.amax();
        if big > options.max_step {
            dq *= options.max_step / big;
        }
        let mut trial = q.clone();
        for (c, &v) in variables.iter().enumerate() {
            trial[v] = joints[v].clamp(trial[v] + dq[c]);
        }
        let trial_poses = model.forward_kinematics(&trial)?;
        let trial_err = pose_error(target, &trial_poses.as_slice()[tip_i]);
        if cost(&trial_err) < cost(&err) {
            q = trial;
            poses = trial_poses;
            err = trial_err;
            lambda = (lambda * 0.5).max(1e-6);
        } else {
            lambda *= 4.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    Ok(IkSolution {
        position_error: err.fixed_rows::<3>(0).norm(),
        rotation_error: err.fixed_rows::<3>(3).norm(),
        converged: done(&err),
        q,
        iterations,
    })
}

/// [`solve`] from `q0`, then, while not converged, from up to `restarts` deterministic
/// pseudo-random configurations of `variables` within their limits (continuous joints in
/// ±π); returns the first converged solution, or the one with the smallest error.
///
/// # Errors
/// As [`solve`].
///
/// # Example
/// ```
/// # let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
/// use lfd_robot::{ik, RobotModel};
/// let pr2 = RobotModel::from_urdf_string(&urdf).unwrap();
/// let arm = pr2.chain("torso_lift_link", "r_gripper_tool_frame").unwrap();
/// let goal = lfd_robot::nalgebra::Isometry3::translation(0.6, -0.25, 0.8);
/// let q0 = pr2.zero_configuration();
/// let sol = ik::solve_with_restarts(&pr2, "r_gripper_tool_frame", &goal, &arm.variables, &q0, &ik::IkOptions::default(), 20).unwrap();
/// assert!(sol.converged);
/// ```
pub fn solve_with_restarts(
    model: &RobotModel,
    tip: &str,
    target: &Isometry3<f64>,
    variables: &[usize],
    q0: &[f64],
    options: &IkOptions,
    restarts: usize,
) -> Result<IkSolution, RobotError> {
    let mut best = solve(model, tip, target, variables, q0, options)?;
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let err = |s: &IkSolution| s.position_error + options.rotation_weight * s.rotation_error;
    for _ in 0..restarts {
        if best.converged {
            break;
        }
        let mut q = q0.to_vec();
        for &v in variables {
            let j = &model.joints()[v];
            let u = uniform();
            q[v] = if j.is_continuous() {
                std::f64::consts::PI * (2.0 * u - 1.0)
            } else {
                j.lower + (j.upper - j.lower) * u
            };
        }
        let sol = solve(model, tip, target, variables, &q, options)?;
        if sol.converged || err(&sol) < err(&best) {
            best = sol;
        }
    }
    Ok(best)
}

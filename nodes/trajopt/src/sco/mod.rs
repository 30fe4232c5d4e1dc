//! Sequential convex optimization of a joint trajectory (TrajOpt, Schulman et al. 2013,
//! Algorithm 1: penalty method around a trust-region SQP).
//!
//! At the current trajectory θ⁰ every nonconvex term is linearized:
//! - the pose error `err_t(θ) ≈ err_t(θ⁰) + J_err (θ_t − θ⁰_t)` (`J_err` from the geometric
//!   Jacobian, [`crate::pose_error::pose_error_jacobian`]), its L1 norm through slack
//!   variables `s ≥ ±err` (cost `μ Σ s`);
//! - the signed distance of every link–obstacle pair closer than `d_safe + check distance`,
//!   `sd ≈ sd⁰ + ∇sdᵀ(θ_t − θ⁰_t)` with `∇sd = −nᵀ J_p(contact point)`, its hinge
//!   `|d_safe − sd|⁺` through slacks `h ≥ 0, h ≥ d_safe − sd` (cost `ρ Σ h`).
//!
//! The QP minimizes `Σ‖θ_{t+1} − θ_t‖² + μ Σ s + ρ Σ h` inside the trust box
//! `|θ − θ⁰| ≤ Δ` intersected with the joint limits. A step is accepted when the true merit
//! improvement is at least `improve_ratio_threshold` of the model's; Δ grows on acceptance
//! and shrinks on rejection; the convexification loop ends when the model improvement is
//! below `min_approx_improve` (or Δ below its minimum). While the margin is violated the
//! penalty ρ is raised ×10 (the paper's own code used a fixed soft cost of 10, which let
//! the gripper sink 24 mm into the table).
//!
//! Between the waypoints (a controller interpolates linearly in joint space) every segment
//! is checked at interior sub-steps `θ(s) = (1 − s) θ_t + s θ_{t+1}`; per pair the closest
//! sub-step is linearized with the interpolated Jacobian (`(1 − s)∇sd` for θ_t, `s∇sd` for
//! θ_{t+1}) and enters the hinge, the merit and the final report.
//!
//! The Hessian of the velocity cost is block tridiagonal (per joint, `2·[1 −1; −1 2 −1; …]`)
//! and every constraint row touches one step or two consecutive ones, so the KKT system
//! Clarabel factorizes is banded up to its ordering.
//!
//! The module's files: `context` checks the problem and options and sets up the
//! optimization's state; `evaluate` evaluates a trajectory (pose errors, signed distances,
//! merit); `contacts` finds and linearizes the link–obstacle and self-collision contacts;
//! `subproblem` builds and solves the convex subproblem (QP) of one iteration; this file
//! holds the SQP loop itself.

mod contacts;
mod context;
mod evaluate;
mod subproblem;

use lfd_robot::nalgebra::{Isometry3, Matrix6xX, Point3, Vector6};
use lfd_robot::{collision, Obstacle, Primitive, RobotModel};
use rayon::prelude::*;

use crate::error::TrajoptError;
use crate::pose_error::{pose_error, pose_error_jacobian};
use crate::problem::{
    ArmErrors, ClosestContact, ContactKind, Problem, ScoOptions, ScoResult, ScoStatus,
    LIMIT_TOLERANCE,
};
use crate::qp::{QpBuilder, QpCache};

use context::*;
use evaluate::*;

/// Optimizes the trajectory of `problem` (see the module documentation).
///
/// # Arguments
/// * `model` - the robot.
/// * `problem` - arms with targets, initial trajectory, obstacles.
/// * `options` - weights, margin and the SCO parameters.
///
/// # Returns
/// The optimized trajectory with its tracking errors, smallest obstacle distance and the
/// margin check. A trajectory that cannot meet the margin is returned with
/// `margin_met == false` and status [`ScoStatus::MarginViolated`], not as an error.
///
/// # Errors
/// [`TrajoptError`] for inconsistent input (counts, NaN, limits, options) or when every QP
/// fails.
pub fn optimize(
    model: &RobotModel,
    problem: &Problem,
    options: &ScoOptions,
) -> Result<ScoResult, TrajoptError> {
    let ctx = Ctx::new(model, problem, options)?;
    let (k, steps) = (ctx.k, ctx.steps);
    let max_dist = options.collision_margin + options.collision_check_distance;
    let mut x: Vec<f64> = Vec::with_capacity(steps * k);
    for (t, row) in problem.init.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let v = v.clamp(ctx.lower[j], ctx.upper[j]);
            x.push(if t == 0 {
                problem.start.as_ref().map_or(v, |s| s[j])
            } else {
                v
            });
        }
    }
    let mut rho = options.initial_merit_coeff;
    let mut delta = options.trust_box_size;
    let mut qp_solves = 0;
    let mut lin = ctx.eval(&x, true, max_dist, max_dist)?;
    let mut status = ScoStatus::Converged;
    let mut last_error: Option<String> = None;
    let mut qp_ok = 0usize;
    let mut cache = QpCache::default();
    'penalty: for increase in 0..=options.max_merit_coeff_increases {
        'convexify: loop {
            let merit = ctx.merit(&x, &lin, rho);
            // The relative stopping test scales with the objective, not with the penalty
            // term (which dwarfs it while the margin is violated at a large ρ).
            let objective = (merit - rho * ctx.violation_sum(&lin)).abs();
            loop {
                if qp_solves >= options.max_qp_solves {
                    status = ScoStatus::IterationLimit;
                    break 'penalty;
                }
                qp_solves += 1;
                let (x_new, model_merit) = match ctx.solve_qp(&x, &lin, delta, rho, &mut cache) {
                    Ok(r) => {
                        qp_ok += 1;
                        r
                    }
                    Err(e) => {
                        last_error = Some(e);
                        delta *= options.trust_shrink_ratio;
                        if delta < options.min_trust_box_size {
                            break 'convexify;
                        }
                        continue;
                    }
                };
                let approx_improve = merit - model_merit;
                if approx_improve < options.min_approx_improve
                    || approx_improve < options.min_approx_improve_frac * objective
                {
                    break 'convexify;
                }
                let new_lin = ctx.eval(&x_new, true, max_dist, max_dist)?;
                let new_merit = ctx.merit(&x_new, &new_lin, rho);
                let ratio = (merit - new_merit) / approx_improve;
                if ratio > options.improve_ratio_threshold {
                    x = x_new;
                    lin = new_lin;
                    delta = (delta * options.trust_expand_ratio).min(options.max_trust_box_size);
                    continue 'convexify;
                }
                // Rejected: try the second-order correction before shrinking.
                let x_soc = ctx.second_order_correction(&x_new, &new_lin);
                let soc_lin = ctx.eval(&x_soc, true, max_dist, max_dist)?;
                let soc_merit = ctx.merit(&x_soc, &soc_lin, rho);
                if (merit - soc_merit) / approx_improve > options.improve_ratio_threshold {
                    x = x_soc;
                    lin = soc_lin;
                    delta = (delta * options.trust_expand_ratio).min(options.max_trust_box_size);
                    continue 'convexify;
                }
                delta *= options.trust_shrink_ratio;
                if delta < options.min_trust_box_size {
                    break 'convexify;
                }
            }
        }
        if ctx.max_violation(&lin) <= options.constraint_tolerance {
            break;
        }
        if increase == options.max_merit_coeff_increases {
            status = ScoStatus::MarginViolated;
            break;
        }
        rho *= options.merit_coeff_increase_ratio;
        // A larger penalty changes the problem: start again from the initial trust box so
        // that deep penetrations can be undone in a few steps.
        delta = delta.max(options.trust_box_size);
    }
    if status != ScoStatus::IterationLimit {
        ctx.polish(&mut x, &mut lin, rho, max_dist)?;
    }
    if qp_ok == 0 {
        if let Some(e) = last_error {
            return Err(TrajoptError::Solver(e));
        }
    }
    // Final report: distances to every obstacle however far; self distances near the margin;
    // the interpolated sub-steps between the waypoints (what a controller interpolating in
    // joint space passes through) for every pair that comes within range at a waypoint or
    // may come within the margin in between (`lin.segs`, kept current by the SCO and the
    // polish).
    let report = Evals {
        steps: ctx.eval_steps(&x, false, 1e3, max_dist)?,
        segs: std::mem::take(&mut lin.segs),
    };
    let max_violation = ctx.max_violation(&report);
    let min_of = |is_self: bool| {
        report
            .dists()
            .filter(|c| c.is_self == is_self)
            .map(|c| c.sd)
            .fold(f64::INFINITY, f64::min)
    };
    let min_distance = min_of(false);
    let min_self_distance = min_of(true);
    let closest_contact = ctx.closest_contact(&report);
    let margin_met = max_violation <= options.constraint_tolerance;
    if !margin_met && status == ScoStatus::Converged {
        status = ScoStatus::MarginViolated;
    }
    let arms = problem
        .arms
        .iter()
        .enumerate()
        .map(|(a, arm)| {
            let position_errors: Vec<f64> = report
                .steps
                .iter()
                .enumerate()
                .map(|(t, e)| {
                    (e.tool[a].translation.vector - arm.targets[t].translation.vector).norm()
                })
                .collect();
            let rotation_errors: Vec<f64> = report
                .steps
                .iter()
                .enumerate()
                .map(|(t, e)| e.tool[a].rotation.angle_to(&arm.targets[t].rotation))
                .collect();
            ArmErrors {
                name: arm.name.clone(),
                l1: report.steps.iter().map(|e| e.err[a].abs().sum()).sum(),
                max_position_error: position_errors.iter().copied().fold(0.0, f64::max),
                max_rotation_error: rotation_errors.iter().copied().fold(0.0, f64::max),
                position_errors,
                rotation_errors,
            }
        })
        .collect();
    let cost = ctx.velocity_cost(&x) + options.pose_weight * Ctx::pose_l1(&report.steps);
    Ok(ScoResult {
        theta: x.chunks(k.max(1)).map(<[f64]>::to_vec).collect(),
        arms,
        min_distance,
        min_self_distance,
        closest_contact,
        max_violation,
        margin_met,
        cost,
        qp_solves,
        merit_coeff: rho,
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The deviation bound behind [`Ctx::candidate_pairs`]: on a straight joint-space
    /// segment a shape's bounding-sphere centre stays within `1.5 s(1 − s) L² R` of the
    /// straight line between its end positions (pseudo-random segments, fixed seed).
    #[test]
    fn sphere_centres_stay_within_the_deviation_bound() {
        let m =
            RobotModel::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf"))
                .unwrap();
        let (names, _) = crate::scenario::pr2_arm("right").unwrap();
        let vars: Vec<usize> = names.iter().map(|n| m.joint_index(n).unwrap()).collect();
        let reach = shape_reach(&m, &vars).unwrap();
        let moved: Vec<usize> = (0..m.collision_shapes().len())
            .filter(|&i| {
                m.link_variables(m.collision_shapes()[i].link)
                    .iter()
                    .any(|v| vars.contains(v))
            })
            .collect();
        assert!(moved.len() > 5);
        assert!(moved.iter().all(|&i| reach[i] > 0.0 && reach[i] < 2.0));
        let mut seed = 12345u64;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut q0 = m.zero_configuration();
        q0[m.joint_index("torso_lift_joint").unwrap()] = 0.15;
        let posture = crate::scenario::working_posture("right");
        let mut worst_ratio: f64 = 0.0;
        for _ in 0..200 {
            let xa: Vec<f64> = (0..7)
                .map(|j| m.joints()[vars[j]].clamp(posture[j] + (rnd() - 0.5)))
                .collect();
            let xb: Vec<f64> = xa.iter().map(|x| x + 0.6 * (rnd() - 0.5)).collect();
            let l: f64 = xa.iter().zip(&xb).map(|(a, b)| (b - a).abs()).sum();
            let at = |s: f64| {
                let mut q = q0.clone();
                for (j, &v) in vars.iter().enumerate() {
                    q[v] = (1.0 - s) * xa[j] + s * xb[j];
                }
                m.forward_kinematics(&q).unwrap()
            };
            let (pa, pb) = (at(0.0), at(1.0));
            for s in [0.25, 0.5, 0.75] {
                let ps = at(s);
                for &i in &moved {
                    let sh = &m.collision_shapes()[i];
                    let (ca, _) = sh.bounding_sphere(pa.get(sh.link).unwrap());
                    let (cb, _) = sh.bounding_sphere(pb.get(sh.link).unwrap());
                    let (cs, _) = sh.bounding_sphere(ps.get(sh.link).unwrap());
                    let dev = (cs - (ca + (cb - ca) * s)).norm();
                    let bound = 1.5 * s * (1.0 - s) * l * l * reach[i];
                    assert!(dev <= bound + 1e-12, "{dev} > {bound}");
                    worst_ratio = worst_ratio.max(dev / bound);
                }
            }
        }
        // Conservative, not absurdly so.
        assert!(worst_ratio > 0.01, "{worst_ratio}");
    }
}

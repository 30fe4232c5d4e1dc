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
//! The Hessian of the velocity cost is block tridiagonal (per joint, `2·[1 −1; −1 2 −1; …]`)
//! and every constraint row touches one step only, so the KKT system Clarabel factorizes is
//! banded up to its ordering.

use lfd_robot::nalgebra::{Isometry3, Matrix6xX, Vector6};
use lfd_robot::{collision, RobotModel};
use rayon::prelude::*;

use crate::error::TrajoptError;
use crate::pose_error::{pose_error, pose_error_jacobian};
use crate::problem::{ArmErrors, Problem, ScoOptions, ScoResult, ScoStatus, LIMIT_TOLERANCE};
use crate::qp::{QpBuilder, QpCache};

/// A linearized signed distance at one step.
#[derive(Debug, Clone)]
struct DistLin {
    sd: f64,
    /// Between two links of the robot (not link–obstacle).
    is_self: bool,
    /// Gradient over the step's optimized variables.
    grad: Vec<f64>,
}

/// The evaluation of one step.
#[derive(Debug, Clone)]
struct StepEval {
    /// Pose error per arm.
    err: Vec<Vector6<f64>>,
    /// Pose-error Jacobian per arm (6 × the arm's variables), when linearized.
    jerr: Vec<Matrix6xX<f64>>,
    /// Signed distances (with gradients when linearized).
    dists: Vec<DistLin>,
    /// Tool poses per arm.
    tool: Vec<Isometry3<f64>>,
}

struct Ctx<'a> {
    model: &'a RobotModel,
    problem: &'a Problem,
    options: &'a ScoOptions,
    vars: Vec<usize>,
    /// Column offset of each arm's variables within a step.
    arm_offset: Vec<usize>,
    /// Indices into `model.collision_shapes()` of the shapes the variables move.
    shapes: Vec<usize>,
    /// Self-collision pairs (shape indices) with at least one shape the variables move.
    self_pairs: Vec<(usize, usize)>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    k: usize,
    steps: usize,
}

fn check_positive(name: &str, v: f64, allow_zero: bool) -> Result<(), TrajoptError> {
    let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
    if ok {
        Ok(())
    } else {
        Err(TrajoptError::BadOption {
            name: name.into(),
            message: format!(
                "{v} must be finite and {}",
                if allow_zero { "≥ 0" } else { "> 0" }
            ),
        })
    }
}

impl<'a> Ctx<'a> {
    fn new(
        model: &'a RobotModel,
        problem: &'a Problem,
        options: &'a ScoOptions,
    ) -> Result<Self, TrajoptError> {
        let o = options;
        check_positive("pose_weight", o.pose_weight, false)?;
        check_positive("collision_margin", o.collision_margin, true)?;
        check_positive("collision_check_distance", o.collision_check_distance, true)?;
        check_positive("trust_box_size", o.trust_box_size, false)?;
        check_positive("min_trust_box_size", o.min_trust_box_size, false)?;
        check_positive("max_trust_box_size", o.max_trust_box_size, false)?;
        check_positive("initial_merit_coeff", o.initial_merit_coeff, false)?;
        check_positive("constraint_tolerance", o.constraint_tolerance, false)?;
        check_positive("min_approx_improve", o.min_approx_improve, true)?;
        check_positive("min_approx_improve_frac", o.min_approx_improve_frac, true)?;
        if !(o.trust_shrink_ratio > 0.0 && o.trust_shrink_ratio < 1.0) {
            return Err(TrajoptError::BadOption {
                name: "trust_shrink_ratio".into(),
                message: format!("{} must be in (0, 1)", o.trust_shrink_ratio),
            });
        }
        let ratios_ok = o.trust_expand_ratio >= 1.0
            && o.merit_coeff_increase_ratio > 1.0
            && o.trust_expand_ratio.is_finite()
            && o.merit_coeff_increase_ratio.is_finite();
        if !ratios_ok {
            return Err(TrajoptError::BadOption {
                name: "trust_expand_ratio / merit_coeff_increase_ratio".into(),
                message: "must be finite, ≥ 1 and > 1".into(),
            });
        }
        if !(o.improve_ratio_threshold > 0.0 && o.improve_ratio_threshold < 1.0) {
            return Err(TrajoptError::BadOption {
                name: "improve_ratio_threshold".into(),
                message: format!("{} must be in (0, 1)", o.improve_ratio_threshold),
            });
        }
        if problem.arms.is_empty() {
            return Err(TrajoptError::NoArms);
        }
        let steps = problem.init.len();
        if steps == 0 {
            return Err(TrajoptError::EmptyTrajectory);
        }
        let vars = problem.variables();
        let k = vars.len();
        let mut seen = vec![false; model.dof()];
        let mut arm_offset = Vec::new();
        let mut off = 0;
        for a in &problem.arms {
            arm_offset.push(off);
            off += a.variables.len();
            if a.tool_link >= model.link_names().len() {
                return Err(lfd_robot::RobotError::UnknownLink(format!("#{}", a.tool_link)).into());
            }
            for &v in &a.variables {
                if v >= model.dof() {
                    return Err(lfd_robot::RobotError::UnknownJoint(format!("#{v}")).into());
                }
                if seen[v] {
                    return Err(TrajoptError::DuplicateArm(a.name.clone()));
                }
                seen[v] = true;
            }
            if a.targets.len() != steps {
                return Err(TrajoptError::CountMismatch {
                    what: format!("target poses of arm {:?}", a.name),
                    expected: steps,
                    got: a.targets.len(),
                });
            }
            for (t, p) in a.targets.iter().enumerate() {
                let finite = p.translation.vector.iter().all(|v| v.is_finite())
                    && p.rotation.coords.iter().all(|v| v.is_finite());
                if !finite {
                    return Err(TrajoptError::NonFinite(format!(
                        "target pose {t} of arm {:?}",
                        a.name
                    )));
                }
            }
        }
        if problem.base.len() != steps {
            return Err(TrajoptError::CountMismatch {
                what: "base configurations (one per step)".into(),
                expected: steps,
                got: problem.base.len(),
            });
        }
        for (t, q) in problem.base.iter().enumerate() {
            model.check_configuration(q, &format!("base configuration {t}"))?;
        }
        let joints = model.joints();
        let lower: Vec<f64> = vars.iter().map(|&v| joints[v].lower).collect();
        let upper: Vec<f64> = vars.iter().map(|&v| joints[v].upper).collect();
        for (t, x) in problem.init.iter().enumerate() {
            if x.len() != k {
                return Err(TrajoptError::CountMismatch {
                    what: format!("initial values at step {t}"),
                    expected: k,
                    got: x.len(),
                });
            }
            for (j, &v) in x.iter().enumerate() {
                if !v.is_finite() {
                    return Err(TrajoptError::NonFinite(format!(
                        "initial value of {:?} at step {t}",
                        joints[vars[j]].name
                    )));
                }
                if v < lower[j] - LIMIT_TOLERANCE || v > upper[j] + LIMIT_TOLERANCE {
                    return Err(TrajoptError::OutsideLimits {
                        step: t,
                        joint: joints[vars[j]].name.clone(),
                        value: v,
                        lower: lower[j],
                        upper: upper[j],
                    });
                }
            }
        }
        if let Some(s) = &problem.start {
            if s.len() != k {
                return Err(TrajoptError::CountMismatch {
                    what: "start values".into(),
                    expected: k,
                    got: s.len(),
                });
            }
            if s.iter().any(|v| !v.is_finite()) {
                return Err(TrajoptError::NonFinite("start configuration".into()));
            }
        }
        let moved: Vec<bool> = model
            .collision_shapes()
            .iter()
            .map(|s| model.link_variables(s.link).iter().any(|v| seen[*v]))
            .collect();
        let shapes = (0..moved.len()).filter(|&i| moved[i]).collect();
        let self_pairs = if options.self_collision {
            model
                .self_collision_pairs(2)
                .into_iter()
                .filter(|&(a, b)| moved[a] || moved[b])
                .collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            model,
            problem,
            options,
            vars,
            arm_offset,
            shapes,
            self_pairs,
            lower,
            upper,
            k,
            steps,
        })
    }

    fn eval_step(
        &self,
        t: usize,
        theta: &[f64],
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<StepEval, TrajoptError> {
        let mut q = self.problem.base[t].clone();
        for (j, &v) in self.vars.iter().enumerate() {
            q[v] = theta[j];
        }
        let poses = self.model.forward_kinematics(&q)?;
        let mut err = Vec::with_capacity(self.problem.arms.len());
        let mut jerr = Vec::new();
        let mut tool = Vec::new();
        for arm in &self.problem.arms {
            let cur = *poses
                .get(arm.tool_link)
                .ok_or_else(|| lfd_robot::RobotError::UnknownLink(format!("#{}", arm.tool_link)))?;
            let target = &arm.targets[t];
            err.push(pose_error(target, &cur));
            tool.push(cur);
            if linearize {
                let full = self.model.frame_jacobian(&poses, arm.tool_link)?;
                let mut jac = Matrix6xX::zeros(arm.variables.len());
                for (c, &v) in arm.variables.iter().enumerate() {
                    jac.set_column(c, &full.column(v));
                }
                jerr.push(pose_error_jacobian(target, &cur, &jac));
            }
        }
        let mut dists = Vec::new();
        let shapes = self.model.collision_shapes();
        for &si in &self.shapes {
            let s = &shapes[si];
            let Some(pose) = poses.get(s.link) else {
                continue;
            };
            let (cs, rs) = s.bounding_sphere(pose);
            for o in &self.problem.obstacles {
                let (co, ro) = o.bounding_sphere();
                if (cs - co).norm() - rs - ro > max_dist {
                    continue;
                }
                if let Some(c) = collision::signed_distance(s, pose, o, max_dist)? {
                    let grad = if linearize {
                        let jp = self
                            .model
                            .point_jacobian(&poses, s.link, &c.point_on_link)?;
                        self.vars
                            .iter()
                            .map(|&v| -c.normal.dot(&jp.column(v)))
                            .collect()
                    } else {
                        Vec::new()
                    };
                    dists.push(DistLin {
                        sd: c.distance,
                        is_self: false,
                        grad,
                    });
                }
            }
        }
        for &(ia, ib) in &self.self_pairs {
            let (a, b) = (&shapes[ia], &shapes[ib]);
            let (Some(pa), Some(pb)) = (poses.get(a.link), poses.get(b.link)) else {
                continue;
            };
            let (ca, ra) = a.bounding_sphere(pa);
            let (cb, rb) = b.bounding_sphere(pb);
            if (ca - cb).norm() - ra - rb > self_max_dist {
                continue;
            }
            if let Some(c) = collision::shape_distance(a, pa, b, pb, self_max_dist)? {
                // sd changes by nᵀ(δp_b − δp_a), n from a toward b.
                let grad = if linearize {
                    let ja = self
                        .model
                        .point_jacobian(&poses, a.link, &c.point_on_link)?;
                    let jb = self
                        .model
                        .point_jacobian(&poses, b.link, &c.point_on_obstacle)?;
                    self.vars
                        .iter()
                        .map(|&v| c.normal.dot(&(jb.column(v) - ja.column(v))))
                        .collect()
                } else {
                    Vec::new()
                };
                dists.push(DistLin {
                    sd: c.distance,
                    is_self: true,
                    grad,
                });
            }
        }
        Ok(StepEval {
            err,
            jerr,
            dists,
            tool,
        })
    }

    fn eval(
        &self,
        x: &[f64],
        linearize: bool,
        max_dist: f64,
        self_max_dist: f64,
    ) -> Result<Vec<StepEval>, TrajoptError> {
        let k = self.k;
        (0..self.steps)
            .into_par_iter()
            .map(|t| {
                self.eval_step(
                    t,
                    &x[t * k..(t + 1) * k],
                    linearize,
                    max_dist,
                    self_max_dist,
                )
            })
            .collect()
    }

    fn velocity_cost(&self, x: &[f64]) -> f64 {
        let k = self.k;
        (1..self.steps)
            .map(|t| {
                (0..k)
                    .map(|j| (x[t * k + j] - x[(t - 1) * k + j]).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    fn pose_l1(evals: &[StepEval]) -> f64 {
        evals
            .iter()
            .flat_map(|e| e.err.iter())
            .map(|e| e.abs().sum())
            .sum()
    }

    fn violation_sum(&self, evals: &[StepEval]) -> f64 {
        let d = self.options.collision_margin;
        evals
            .iter()
            .flat_map(|e| e.dists.iter())
            .map(|c| (d - c.sd).max(0.0))
            .sum()
    }

    fn max_violation(&self, evals: &[StepEval]) -> f64 {
        let d = self.options.collision_margin;
        evals
            .iter()
            .flat_map(|e| e.dists.iter())
            .map(|c| (d - c.sd).max(0.0))
            .fold(0.0, f64::max)
    }

    fn merit(&self, x: &[f64], evals: &[StepEval], rho: f64) -> f64 {
        self.velocity_cost(x)
            + self.options.pose_weight * Self::pose_l1(evals)
            + rho * self.violation_sum(evals)
    }

    /// Second-order correction (Nocedal & Wright §15.6) of a step the merit test rejected:
    /// the minimum-norm joint change per step and arm that cancels the pose error at the
    /// trial point to first order, `d = −Jᵀ(J Jᵀ + λI)⁻¹ err`, clamped to the limits. It
    /// removes the curvature error of the pose term that makes long steps along the
    /// tracking manifold fail (the Maratos effect of exact penalties).
    fn second_order_correction(&self, x: &[f64], lin: &[StepEval]) -> Vec<f64> {
        let k = self.k;
        let mut out = x.to_vec();
        for (t, e) in lin.iter().enumerate() {
            if t == 0 && self.problem.start.is_some() {
                continue;
            }
            self.correct_step(&mut out[t * k..(t + 1) * k], e);
        }
        out
    }

    /// The final tightening: Gauss–Seidel sweeps over the steps, each replacing θ_t by its
    /// pose-error correction `θ_t − J⁺ err_t` when that lowers the step's share of the merit
    /// (`μ‖err_t‖₁ + ρ Σ hinge_t` plus the velocity terms of its two segments) and does not
    /// push the step's worst margin violation past the tolerance. Reachable
    /// steps end up tracked to Newton accuracy however loosely the SCO's relative stopping
    /// test was met; steps blocked by an obstacle or a limit keep their SCO values.
    fn polish(
        &self,
        x: &mut [f64],
        lin: &mut [StepEval],
        rho: f64,
        max_dist: f64,
    ) -> Result<(), TrajoptError> {
        let k = self.k;
        let mu = self.options.pose_weight;
        let d_safe = self.options.collision_margin;
        let share = |x: &[f64], t: usize, row: &[f64], e: &StepEval| -> f64 {
            let mut v = 0.0;
            if t > 0 {
                v += (0..k)
                    .map(|j| (row[j] - x[(t - 1) * k + j]).powi(2))
                    .sum::<f64>();
            }
            if t + 1 < self.steps {
                v += (0..k)
                    .map(|j| (x[(t + 1) * k + j] - row[j]).powi(2))
                    .sum::<f64>();
            }
            v + mu * e.err.iter().map(|r| r.abs().sum()).sum::<f64>()
                + rho
                    * e.dists
                        .iter()
                        .map(|c| (d_safe - c.sd).max(0.0))
                        .sum::<f64>()
        };
        for _sweep in 0..3 {
            let mut changed = false;
            for t in 0..self.steps {
                if t == 0 && self.problem.start.is_some() {
                    continue;
                }
                if lin[t].err.iter().all(|r| r.amax() < 1e-10) {
                    continue;
                }
                let row: Vec<f64> = x[t * k..(t + 1) * k].to_vec();
                let mut trial = row.clone();
                self.correct_step(&mut trial, &lin[t]);
                let e = self.eval_step(t, &trial, true, max_dist, max_dist)?;
                // Never trade margin for tracking: the step's worst violation may not grow
                // past the tolerance.
                let worst =
                    |e: &StepEval| e.dists.iter().map(|c| d_safe - c.sd).fold(0.0, f64::max);
                let allowed = worst(&lin[t]).max(self.options.constraint_tolerance);
                if worst(&e) <= allowed
                    && share(x, t, &trial, &e) < share(x, t, &row, &lin[t]) - 1e-12
                {
                    x[t * k..(t + 1) * k].copy_from_slice(&trial);
                    lin[t] = e;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        Ok(())
    }

    /// `row −= J⁺ err` per arm (minimum norm, `J⁺ = Jᵀ(J Jᵀ + λI)⁻¹`), clamped to limits.
    fn correct_step(&self, row: &mut [f64], e: &StepEval) {
        for (a, arm) in self.problem.arms.iter().enumerate() {
            let (Some(jac), Some(err)) = (e.jerr.get(a), e.err.get(a)) else {
                continue;
            };
            let jjt = jac * jac.transpose() + lfd_robot::nalgebra::Matrix6::identity() * 1e-9;
            let Some(chol) = jjt.cholesky() else {
                continue;
            };
            let d = jac.transpose() * chol.solve(err);
            let off = self.arm_offset[a];
            for c in 0..arm.variables.len() {
                let j = off + c;
                row[j] = (row[j] - d[c]).clamp(self.lower[j], self.upper[j]);
            }
        }
    }

    /// Builds and solves the QP around `x0`; returns the new point (clamped to the limits)
    /// and the model merit there.
    fn solve_qp(
        &self,
        x0: &[f64],
        lin: &[StepEval],
        delta: f64,
        rho: f64,
        cache: &mut QpCache,
    ) -> Result<(Vec<f64>, f64), String> {
        let (k, steps) = (self.k, self.steps);
        let n_arms = self.problem.arms.len();
        let n_theta = steps * k;
        let n_slack = steps * n_arms * 6;
        let n_dist: usize = lin.iter().map(|e| e.dists.len()).sum();
        let n = n_theta + n_slack + n_dist;
        let mu = self.options.pose_weight;
        let d_safe = self.options.collision_margin;
        let mut q = vec![0.0; n];
        for v in &mut q[n_theta..n_theta + n_slack] {
            *v = mu;
        }
        for v in &mut q[n_theta + n_slack..] {
            *v = rho;
        }
        let mut qp = QpBuilder::new(n, q);
        // Velocity cost Σ (θ_{t+1} − θ_t)², P = 2 DᵀD.
        for t in 0..steps {
            for j in 0..k {
                let i = t * k + j;
                let deg = usize::from(t > 0) + usize::from(t + 1 < steps);
                if deg > 0 {
                    qp.add_p(i, i, 2.0 * deg as f64);
                }
                if t + 1 < steps {
                    qp.add_p(i, i + k, -2.0);
                }
            }
        }
        let fixed_start = self.problem.start.as_ref();
        if let Some(s) = fixed_start {
            for (j, &v) in s.iter().enumerate() {
                qp.eq([(j, 1.0)], v);
            }
        }
        for t in 0..steps {
            if t == 0 && fixed_start.is_some() {
                continue;
            }
            for j in 0..k {
                let i = t * k + j;
                let ub = self.upper[j].min(x0[i] + delta);
                let lb = self.lower[j].max(x0[i] - delta);
                qp.le([(i, 1.0)], ub);
                qp.le([(i, -1.0)], -lb);
            }
        }
        let mut hinge = n_theta + n_slack;
        for (t, e) in lin.iter().enumerate() {
            let x0t = &x0[t * k..(t + 1) * k];
            for (a, arm) in self.problem.arms.iter().enumerate() {
                let off = self.arm_offset[a];
                let na = arm.variables.len();
                let jac = &e.jerr[a];
                for i in 0..6 {
                    let s = n_theta + (t * n_arms + a) * 6 + i;
                    let jx0: f64 = (0..na).map(|c| jac[(i, c)] * x0t[off + c]).sum();
                    let rhs = jx0 - e.err[a][i];
                    let cols = |sign: f64| {
                        (0..na)
                            .map(move |c| (t * k + off + c, sign * jac[(i, c)]))
                            .chain(std::iter::once((s, -1.0)))
                    };
                    qp.le(cols(1.0), rhs);
                    qp.le(cols(-1.0), -rhs);
                }
            }
            for c in &e.dists {
                let gx0: f64 = c.grad.iter().zip(x0t).map(|(g, x)| g * x).sum();
                qp.le([(hinge, -1.0)], 0.0);
                let row = (0..k)
                    .map(|j| (t * k + j, -c.grad[j]))
                    .chain(std::iter::once((hinge, -1.0)));
                qp.le(row, c.sd - gx0 - d_safe);
                hinge += 1;
            }
        }
        let sol = qp.solve(cache)?;
        let mut x: Vec<f64> = sol[..n_theta].to_vec();
        for t in 0..steps {
            for j in 0..k {
                let v = &mut x[t * k + j];
                *v = v.clamp(self.lower[j], self.upper[j]);
            }
        }
        if let Some(s) = fixed_start {
            x[..k].copy_from_slice(s);
        }
        // The model merit at x.
        let mut model = self.velocity_cost(&x);
        for (t, e) in lin.iter().enumerate() {
            let dx: Vec<f64> = (0..k).map(|j| x[t * k + j] - x0[t * k + j]).collect();
            for (a, arm) in self.problem.arms.iter().enumerate() {
                let off = self.arm_offset[a];
                let jac = &e.jerr[a];
                for i in 0..6 {
                    let lin_e: f64 = e.err[a][i]
                        + (0..arm.variables.len())
                            .map(|c| jac[(i, c)] * dx[off + c])
                            .sum::<f64>();
                    model += mu * lin_e.abs();
                }
            }
            for c in &e.dists {
                let sd: f64 = c.sd + c.grad.iter().zip(&dx).map(|(g, d)| g * d).sum::<f64>();
                model += rho * (d_safe - sd).max(0.0);
            }
        }
        Ok((x, model))
    }
}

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
    // Final report: distances to every obstacle however far; self distances near the margin.
    let report = ctx.eval(&x, false, 1e3, max_dist)?;
    let max_violation = ctx.max_violation(&report);
    let min_of = |is_self: bool| {
        report
            .iter()
            .flat_map(|e| e.dists.iter())
            .filter(|c| c.is_self == is_self)
            .map(|c| c.sd)
            .fold(f64::INFINITY, f64::min)
    };
    let min_distance = min_of(false);
    let min_self_distance = min_of(true);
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
                .iter()
                .enumerate()
                .map(|(t, e)| {
                    (e.tool[a].translation.vector - arm.targets[t].translation.vector).norm()
                })
                .collect();
            let rotation_errors: Vec<f64> = report
                .iter()
                .enumerate()
                .map(|(t, e)| e.tool[a].rotation.angle_to(&arm.targets[t].rotation))
                .collect();
            ArmErrors {
                name: arm.name.clone(),
                l1: report.iter().map(|e| e.err[a].abs().sum()).sum(),
                max_position_error: position_errors.iter().copied().fold(0.0, f64::max),
                max_rotation_error: rotation_errors.iter().copied().fold(0.0, f64::max),
                position_errors,
                rotation_errors,
            }
        })
        .collect();
    let cost = ctx.velocity_cost(&x) + options.pose_weight * Ctx::pose_l1(&report);
    Ok(ScoResult {
        theta: x.chunks(k.max(1)).map(<[f64]>::to_vec).collect(),
        arms,
        min_distance,
        min_self_distance,
        max_violation,
        margin_met,
        cost,
        qp_solves,
        merit_coeff: rho,
        status,
    })
}

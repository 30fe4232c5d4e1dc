//! The convex subproblem of one iteration: the QP, its solution, the second-order correction
//! and the final polish.

#[allow(unused_imports)]
use super::*;

impl Ctx<'_> {
    /// Second-order correction (Nocedal & Wright §15.6) of a step the merit test rejected:
    /// the minimum-norm joint change per step and arm that cancels the pose error at the
    /// trial point to first order, `d = −Jᵀ(J Jᵀ + λI)⁻¹ err`, clamped to the limits. It
    /// removes the curvature error of the pose term that makes long steps along the
    /// tracking manifold fail (the Maratos effect of exact penalties).
    pub(super) fn second_order_correction(&self, x: &[f64], lin: &Evals) -> Vec<f64> {
        let k = self.k;
        let mut out = x.to_vec();
        for (t, e) in lin.steps.iter().enumerate() {
            if t == 0 && self.problem.start.is_some() {
                continue;
            }
            self.correct_step(&mut out[t * k..(t + 1) * k], e);
        }
        out
    }

    /// The final tightening: Gauss–Seidel sweeps over the steps, each replacing θ_t by its
    /// pose-error correction `θ_t − J⁺ err_t` when that lowers the step's share of the merit
    /// (`μ‖err_t‖₁ + ρ Σ hinge` over the step and its two adjacent segments, plus the
    /// velocity terms of those segments) and does not push the worst margin violation of the
    /// step or of an adjacent segment's sub-steps past the tolerance. Reachable
    /// steps end up tracked to Newton accuracy however loosely the SCO's relative stopping
    /// test was met; steps blocked by an obstacle or a limit keep their SCO values.
    pub(super) fn polish(
        &self,
        x: &mut [f64],
        lin: &mut Evals,
        rho: f64,
        max_dist: f64,
    ) -> Result<(), TrajoptError> {
        let k = self.k;
        let mu = self.options.pose_weight;
        let d_safe = self.options.collision_margin;
        let hinge = |d: &[&DistLin]| d.iter().map(|c| (d_safe - c.sd).max(0.0)).sum::<f64>();
        let worst = |d: &[&DistLin]| d.iter().map(|c| d_safe - c.sd).fold(0.0, f64::max);
        let share = |x: &[f64], t: usize, row: &[f64], e: &StepEval, d: &[&DistLin]| -> f64 {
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
            v + mu * e.err.iter().map(|r| r.abs().sum()).sum::<f64>() + rho * hinge(d)
        };
        let subs = self.substeps > 0;
        for _sweep in 0..3 {
            let mut changed = false;
            for t in 0..self.steps {
                if t == 0 && self.problem.start.is_some() {
                    continue;
                }
                if lin.steps[t].err.iter().all(|r| r.amax() < 1e-10) {
                    continue;
                }
                let row: Vec<f64> = x[t * k..(t + 1) * k].to_vec();
                let mut trial = row.clone();
                self.correct_step(&mut trial, &lin.steps[t]);
                let e = self.eval_step(t, &trial, true, max_dist, max_dist)?;
                // The adjacent segments with the trial values.
                let before = if subs && t > 0 {
                    let xp = &x[(t - 1) * k..t * k];
                    let keys = self.candidate_pairs(t - 1, &lin.steps[t - 1], &e, xp, &trial);
                    Some(self.eval_segment(
                        t - 1,
                        xp,
                        &trial,
                        keys.as_deref(),
                        false,
                        max_dist,
                        max_dist,
                    )?)
                } else {
                    None
                };
                let after = if subs && t + 1 < self.steps {
                    let xn = &x[(t + 1) * k..(t + 2) * k];
                    let keys = self.candidate_pairs(t, &e, &lin.steps[t + 1], &trial, xn);
                    Some(self.eval_segment(
                        t,
                        &trial,
                        xn,
                        keys.as_deref(),
                        false,
                        max_dist,
                        max_dist,
                    )?)
                } else {
                    None
                };
                let old_d: Vec<&DistLin> = lin.steps[t]
                    .dists
                    .iter()
                    .chain(
                        (subs && t > 0)
                            .then(|| lin.segs[t - 1].iter().map(|c| &c.d))
                            .into_iter()
                            .flatten(),
                    )
                    .chain(
                        (subs && t + 1 < self.steps)
                            .then(|| lin.segs[t].iter().map(|c| &c.d))
                            .into_iter()
                            .flatten(),
                    )
                    .collect();
                let new_d: Vec<&DistLin> = e
                    .dists
                    .iter()
                    .chain(before.iter().flatten().map(|c| &c.d))
                    .chain(after.iter().flatten().map(|c| &c.d))
                    .collect();
                // Never trade margin for tracking: the worst violation of the step and its
                // segments may not grow past the tolerance.
                let allowed = worst(&old_d).max(self.options.constraint_tolerance);
                let accept = worst(&new_d) <= allowed
                    && share(x, t, &trial, &e, &new_d)
                        < share(x, t, &row, &lin.steps[t], &old_d) - 1e-12;
                if accept {
                    x[t * k..(t + 1) * k].copy_from_slice(&trial);
                    lin.steps[t] = e;
                    if let Some(b) = before {
                        lin.segs[t - 1] = b;
                    }
                    if let Some(a) = after {
                        lin.segs[t] = a;
                    }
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
    pub(super) fn correct_step(&self, row: &mut [f64], e: &StepEval) {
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
    pub(super) fn solve_qp(
        &self,
        x0: &[f64],
        lin: &Evals,
        delta: f64,
        rho: f64,
        cache: &mut QpCache,
    ) -> Result<(Vec<f64>, f64), String> {
        let (k, steps) = (self.k, self.steps);
        let n_arms = self.problem.arms.len();
        let n_theta = steps * k;
        let n_slack = steps * n_arms * 6;
        let n_dist: usize = lin.dists().count();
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
        for (t, e) in lin.steps.iter().enumerate() {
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
        // Sub-step contacts: sd(θ(s)) with θ(s) = (1 − s) θ_t + s θ_{t+1}.
        for (t, seg) in lin.segs.iter().enumerate() {
            for c in seg {
                let (wa, wb) = (1.0 - c.frac, c.frac);
                let g = &c.d.grad;
                let gx0: f64 = (0..k)
                    .map(|j| g[j] * (wa * x0[t * k + j] + wb * x0[(t + 1) * k + j]))
                    .sum();
                qp.le([(hinge, -1.0)], 0.0);
                let row = (0..k)
                    .map(|j| (t * k + j, -wa * g[j]))
                    .chain((0..k).map(|j| ((t + 1) * k + j, -wb * g[j])))
                    .chain(std::iter::once((hinge, -1.0)));
                qp.le(row, c.d.sd - gx0 - d_safe);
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
        for (t, seg) in lin.segs.iter().enumerate() {
            for c in seg {
                let sd: f64 = c.d.sd
                    + (0..k)
                        .map(|j| {
                            c.d.grad[j]
                                * ((1.0 - c.frac) * (x[t * k + j] - x0[t * k + j])
                                    + c.frac * (x[(t + 1) * k + j] - x0[(t + 1) * k + j]))
                        })
                        .sum::<f64>();
                model += rho * (d_safe - sd).max(0.0);
            }
        }
        for (t, e) in lin.steps.iter().enumerate() {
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

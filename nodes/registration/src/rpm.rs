//! Bidirectional TPS-RPM (paper §9.2, eq. 18–20) and the registration cost (§4, eq. 12).
//!
//! Each iteration i: soft correspondences from both warps at radius σᵢ (eq. 19–20), virtual
//! targets ŷ_n = Σ_m C_nm y_m / w_n with weights w_n = Σ_m C_nm, then the forward map f and the
//! inverse map g are refitted at λᵢ; σ and λ decrease geometrically (the paper's annealing).
//!
//! The weighted fit of each iteration is done by majorization: with L = max w_n,
//! Σ w_n‖ŷ_n − f(x_n)‖² ≤ L Σ‖y'_n − f(x_n)‖² + const for y'_n = (w_n/L) ŷ_n + (1 − w_n/L) f_prev(x_n),
//! with equality at f_prev, so the equal-weight fit to y' (O(n²) in a precomputed
//! [`TpsBasis`]) never increases the weighted objective and, repeated over the iterations,
//! tracks its minimizer. The last iteration is by default an exact weighted fit.

use serde::{Deserialize, Serialize};

use crate::correspondence::{soft_correspondence, CorrKernel, CorrParams, Correspondence};
use crate::error::{RegistrationError, Result};
use crate::fit::{check_cloud, fit_exact, to_mat, BasisCoeffs, FitParams, TpsBasis};
use crate::scaling::{Frame, Scaling, ScalingMode};
use crate::tps::Tps;

/// The finest voxel grid a registration takes (m): 0.1 mm, far below a depth camera's noise.
/// Finer grids keep every point, and at 1e-20 m the cells' integer indices overflowed (half the
/// points were merged into one cell).
pub const MIN_VOXEL: f64 = 1e-4;

/// Parameters of a bidirectional TPS-RPM registration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RpmParams {
    /// Number of annealing iterations.
    pub n_iter: usize,
    /// λ at the first iteration.
    pub reg_init: f64,
    /// λ at the last iteration.
    pub reg_final: f64,
    /// σ (correspondence radius) at the first iteration, in the scaled frame.
    pub rad_init: f64,
    /// σ at the last iteration.
    pub rad_final: f64,
    /// Diagonal D of the affine regularizer tr((B−I)ᵀ D (B−I)), per input axis.
    pub rot_reg: [f64; 3],
    /// Weight of the outlier row and column before balancing.
    pub outlier_prior: f64,
    /// Mass of the outlier row and column, as a fraction of the number of points.
    pub outlier_frac: f64,
    /// Sinkhorn iterations per correspondence update.
    pub sinkhorn_iters: usize,
    /// Scaling of the clouds before fitting.
    pub scaling: ScalingMode,
    /// Distance kernel of the correspondences.
    pub kernel: CorrKernel,
    /// Make the last iteration an exact weighted fit (O(n³)) instead of a majorization step.
    pub exact_final_fit: bool,
    /// Voxel-grid downsample both clouds to this edge length (metres) before registering;
    /// 0 = use the clouds as given. (The paper's code downsampled at 0.025 m.)
    pub voxel: f64,
}

impl Default for RpmParams {
    fn default() -> Self {
        Self::cost()
    }
}

impl RpmParams {
    /// The paper's code's defaults (rapprentice `tps_rpm_bij`): 20 iterations, λ 0.1 → 0.001,
    /// σ 0.1 → 0.005 m, rot_reg 1e-3, no scaling, the Laplacian distance kernel it used.
    pub fn rapprentice() -> Self {
        Self {
            n_iter: 20,
            reg_init: 0.1,
            reg_final: 0.001,
            rad_init: 0.1,
            rad_final: 0.005,
            rot_reg: [1e-3; 3],
            outlier_prior: 0.1,
            outlier_frac: 0.2,
            sinkhorn_iters: 10,
            scaling: ScalingMode::None,
            kernel: CorrKernel::Laplacian,
            exact_final_fit: true,
            voxel: 0.0,
        }
    }

    /// The setting lfd ranks demonstrations with ([`crate::registration_cost`]): 20
    /// iterations in metres (no scaling), σ 0.1 → 0.005 m, λ 10 → 1, rot_reg 1e-3, the
    /// Gaussian kernel of eq. 19, clouds voxel-downsampled at 0.015 m first, and the
    /// bidirectional fitting cost as the cost.
    ///
    /// λ ends at 1 because at λ ≤ 0.003 the splines fit the 2 mm sensor noise, and the cost
    /// then ranks noise rather than shape (`docs/results.md`, registration ranking).
    ///
    /// The paper's code ranked differently: do_task's `registration_cost` registers with
    /// unit-box scaling, 30 iterations, λ 0.1 → 0.001, rot_reg 1e-3, the exp(−d/2r) kernel,
    /// no downsampling, and takes the bending energy alone as the cost.
    pub fn cost() -> Self {
        Self {
            reg_init: 10.0,
            reg_final: 1.0,
            kernel: CorrKernel::Gaussian,
            exact_final_fit: false,
            voxel: 0.015,
            ..Self::rapprentice()
        }
    }

    /// The setting the paper's code used for trajectory transfer: unit-box scaling, 50
    /// iterations, λ 10 → 0.1, rot_reg (1e-4, 1e-4, 0.1), σ 0.1 → 0.005 (unit box); with the
    /// paper's Gaussian kernel (eq. 19), which measured more accurate than the Laplacian one
    /// (median 4.5 mm vs 6.4 mm on the bench pairs at N = 200).
    pub fn transfer() -> Self {
        Self {
            n_iter: 50,
            reg_init: 10.0,
            reg_final: 0.1,
            rot_reg: [1e-4, 1e-4, 0.1],
            scaling: ScalingMode::UnitBox,
            kernel: CorrKernel::Gaussian,
            exact_final_fit: false,
            ..Self::rapprentice()
        }
    }

    /// Checks every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, value: String, reason| {
            Err(RegistrationError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if self.n_iter == 0 || self.n_iter > 10_000 {
            return bad("n_iter", self.n_iter.to_string(), "must be in 1..=10000");
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.reg_init) || self.reg_init > 1e9 {
            return bad(
                "reg_init",
                self.reg_init.to_string(),
                "must be finite, > 0 and <= 1e9",
            );
        }
        if !pos(self.reg_final) || self.reg_final > 1e9 {
            return bad(
                "reg_final",
                self.reg_final.to_string(),
                "must be finite, > 0 and <= 1e9",
            );
        }
        if !pos(self.rad_init) || self.rad_init > 1e6 {
            return bad(
                "rad_init",
                self.rad_init.to_string(),
                "must be finite, > 0 and <= 1e6",
            );
        }
        if !pos(self.rad_final) || self.rad_final > 1e6 {
            return bad(
                "rad_final",
                self.rad_final.to_string(),
                "must be finite, > 0 and <= 1e6",
            );
        }
        if self
            .rot_reg
            .iter()
            .any(|r| !(r.is_finite() && *r >= 0.0 && *r <= 1e9))
        {
            return bad(
                "rot_reg",
                format!("{:?}", self.rot_reg),
                "every entry must be in [0, 1e9]",
            );
        }
        if !pos(self.outlier_prior) {
            return bad(
                "outlier_prior",
                self.outlier_prior.to_string(),
                "must be finite and > 0",
            );
        }
        if !(self.outlier_frac.is_finite() && self.outlier_frac > 0.0 && self.outlier_frac <= 10.0)
        {
            return bad(
                "outlier_frac",
                self.outlier_frac.to_string(),
                "must be in (0, 10]",
            );
        }
        if !(self.voxel == 0.0 || (MIN_VOXEL..=1.0).contains(&self.voxel)) {
            return bad(
                "voxel",
                self.voxel.to_string(),
                "must be 0 (off) or in [1e-4, 1] metres",
            );
        }
        if self.sinkhorn_iters == 0 || self.sinkhorn_iters > 10_000 {
            return bad(
                "sinkhorn_iters",
                self.sinkhorn_iters.to_string(),
                "must be in 1..=10000",
            );
        }
        Ok(())
    }

    /// λᵢ and σᵢ of iteration `i` (geometric schedules, rapprentice `loglinspace`).
    pub fn schedule(&self, i: usize) -> (f64, f64) {
        let t = if self.n_iter > 1 {
            i as f64 / (self.n_iter - 1) as f64
        } else {
            1.0
        };
        let geo = |a: f64, b: f64| a * (b / a).powf(t);
        (
            geo(self.reg_init, self.reg_final),
            geo(self.rad_init, self.rad_final),
        )
    }
}

/// A cloud prepared for registration: validated, scaled, and with its [`TpsBasis`]
/// precomputed. Prepare a demonstration once and register it against many scenes.
#[derive(Debug, Clone)]
pub struct PreparedCloud {
    points: Vec<[f64; 3]>,
    frame: Frame,
    scaled: Vec<[f64; 3]>,
    basis: TpsBasis,
}

impl PreparedCloud {
    /// Validates and prepares a cloud.
    ///
    /// # Arguments
    /// * `what` — name used in error messages ("source cloud", "demo 12", …).
    /// * `points` — the cloud, metres; at least 5 finite points, not all identical.
    /// * `scaling` — the scaling the registration parameters expect.
    pub fn new(what: &'static str, points: &[[f64; 3]], scaling: ScalingMode) -> Result<Self> {
        check_cloud(what, points, 5, None)?;
        let frame = Frame::of(points, scaling);
        let scaled = frame.apply(points);
        let basis = TpsBasis::new(&scaled).map_err(|e| match e {
            RegistrationError::TooFewPoints { got, need, .. } => {
                RegistrationError::TooFewPoints { what, got, need }
            }
            RegistrationError::TooManyPoints {
                got,
                limit,
                after,
                limit_name,
                ..
            } => RegistrationError::TooManyPoints {
                what,
                got,
                limit,
                after,
                limit_name,
            },
            other => other,
        })?;
        Ok(Self {
            points: points.to_vec(),
            frame,
            scaled,
            basis,
        })
    }

    /// Prepares a cloud for `params`: voxel-downsampled first when `params.voxel` > 0.
    ///
    /// # Errors
    /// As [`PreparedCloud::new`], counted after downsampling.
    pub fn for_params(what: &'static str, points: &[[f64; 3]], params: &RpmParams) -> Result<Self> {
        if params.voxel > 0.0 {
            check_cloud(what, points, 5, None)?;
            Self::new(what, &downsample(points, params.voxel)?, params.scaling)
        } else {
            Self::new(what, points, params.scaling)
        }
    }

    /// The points the cloud was prepared from (metres; downsampled if a voxel was set).
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false (a prepared cloud has at least 5 points).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    fn check_mode(&self, mode: ScalingMode) -> Result<()> {
        let expect = Frame::of(&self.points, mode);
        if expect != self.frame {
            return Err(RegistrationError::InvalidParameter {
                name: "scaling",
                value: format!("{mode:?}"),
                reason: "the cloud was prepared with a different scaling mode",
            });
        }
        Ok(())
    }
}

/// The terms of the registration cost (paper §4), computed at the end of a registration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegistrationCost {
    /// The ranking cost: see [`crate::registration_cost`] for its definition.
    pub total: f64,
    /// Σ_n w_n ‖f(x_n) − ŷ_n‖² / Σ_n w_n, metres².
    pub forward_residual: f64,
    /// Σ_m w_m ‖g(y_m) − x̂_m‖² / Σ_m w_m, metres².
    pub inverse_residual: f64,
    /// Bending energy of f (scaled frame).
    pub forward_bending: f64,
    /// Bending energy of g (scaled frame).
    pub inverse_bending: f64,
    /// Fraction of the source mass matched to the outlier column (1 − mean w_n).
    pub source_unmatched: f64,
    /// Fraction of the target mass matched to the outlier row.
    pub target_unmatched: f64,
}

/// The result of a bidirectional registration.
#[derive(Debug, Clone)]
pub struct Registration {
    /// f: source → target.
    pub forward: Tps,
    /// g: target → source.
    pub inverse: Tps,
    /// Cost terms.
    pub cost: RegistrationCost,
}

/// Registers `source` onto `target` with bidirectional TPS-RPM.
///
/// # Arguments
/// * `source`, `target` — clouds in metres (≥ 5 finite points each, not all identical).
/// * `params` — see [`RpmParams::transfer`] and [`RpmParams::cost`].
///
/// # Returns
/// The forward and inverse maps and the cost terms.
///
/// # Example
/// ```
/// use lfd_registration::{register, RpmParams};
/// let src: Vec<[f64; 3]> = (0..40).map(|i| {
///     let t = i as f64 / 40.0;
///     [t, (6.0 * t).sin() * 0.1, 0.01 * (i % 3) as f64]
/// }).collect();
/// let tgt: Vec<[f64; 3]> = src.iter().map(|p| [p[0] + 0.02, p[1] - 0.01, p[2]]).collect();
/// let reg = register(&src, &tgt, &RpmParams::transfer()).unwrap();
/// let q = reg.forward.apply(&src[20]);
/// assert!((q[0] - tgt[20][0]).abs() < 0.01 && (q[1] - tgt[20][1]).abs() < 0.01);
/// ```
pub fn register(
    source: &[[f64; 3]],
    target: &[[f64; 3]],
    params: &RpmParams,
) -> Result<Registration> {
    params.validate()?;
    let src = PreparedCloud::for_params("source cloud", source, params)?;
    let tgt = PreparedCloud::for_params("target cloud", target, params)?;
    register_prepared(&src, &tgt, params)
}

/// Refuses, before any heavy work, a cloud that keeps more than `max_points` points for a
/// registration with `params` (counted after its voxel grid when `params.voxel` > 0). The
/// transfer setting's time grows as n³ and its memory as n² (`docs/results.md`), so a
/// service states the largest cloud it takes and refuses the others at once.
///
/// # Arguments
/// * `what` — the cloud's name in the message ("source cloud").
/// * `limit_name` — what sets the limit, for the message ("the node's max_points parameter").
///
/// # Returns
/// The number of points the registration will use.
///
/// # Example
/// ```
/// use lfd_registration::{rpm::check_point_limit, RpmParams};
/// let line: Vec<[f64; 3]> = (0..3000).map(|i| [i as f64 * 1e-3, 0.0, 0.0]).collect();
/// let e = check_point_limit("source cloud", &line, &RpmParams::transfer(), 2000, "max_points");
/// assert!(e.unwrap_err().to_string().contains("3000 points, more than the 2000 allowed"));
/// // The cost setting's 0.015 m voxel grid keeps 200 of them.
/// assert_eq!(check_point_limit("source cloud", &line, &RpmParams::cost(), 2000, "max_points"), Ok(200));
/// ```
pub fn check_point_limit(
    what: &'static str,
    points: &[[f64; 3]],
    params: &RpmParams,
    max_points: usize,
    limit_name: &'static str,
) -> Result<usize> {
    check_cloud(what, points, 5, None)?;
    let (got, after) = if params.voxel > 0.0 {
        (
            downsample(points, params.voxel)?.len(),
            " after the voxel grid",
        )
    } else {
        (points.len(), "")
    };
    if got > max_points {
        return Err(RegistrationError::TooManyPoints {
            what,
            got,
            limit: max_points,
            after,
            limit_name,
        });
    }
    Ok(got)
}

/// The voxel-grid centroids of `points` (already checked), the grid's own refusal named.
fn downsample(points: &[[f64; 3]], voxel: f64) -> Result<Vec<[f64; 3]>> {
    lfd_cloud::voxel_downsample(points, voxel).map_err(|e| {
        let reason = match e {
            lfd_cloud::CloudError::Parameter { reason, .. } => reason,
            _ => "the voxel grid failed",
        };
        RegistrationError::InvalidParameter {
            name: "voxel",
            value: voxel.to_string(),
            reason,
        }
    })
}

fn median(points: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut v: Vec<f64> = points.iter().map(|p| p[k]).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        *o = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
    }
    out
}

fn rows(m: &faer::Mat<f64>) -> Vec<[f64; 3]> {
    (0..m.nrows())
        .map(|i| [m[(i, 0)], m[(i, 1)], m[(i, 2)]])
        .collect()
}

/// MM targets y' = (w/L) ŷ + (1 − w/L) f_prev, returned with L.
fn surrogate(targets: &[[f64; 3]], w: &[f64], prev: &[[f64; 3]]) -> (faer::Mat<f64>, f64) {
    let l = w.iter().cloned().fold(0.0, f64::max).max(1e-12);
    let y = faer::Mat::from_fn(targets.len(), 3, |i, k| {
        let a = w[i] / l;
        a * targets[i][k] + (1.0 - a) * prev[i][k]
    });
    (y, l)
}

/// What the last annealing step leaves for the final fit: the correspondence, the forward and
/// inverse targets, and the bending weight.
type FinalStep = (Correspondence, Vec<[f64; 3]>, Vec<[f64; 3]>, f64);

/// Registration of two prepared clouds (see [`register`]).
pub fn register_prepared(
    src: &PreparedCloud,
    tgt: &PreparedCloud,
    params: &RpmParams,
) -> Result<Registration> {
    params.validate()?;
    src.check_mode(params.scaling)?;
    tgt.check_mode(params.scaling)?;
    let x = &src.scaled;
    let y = &tgt.scaled;
    let (mx, my) = (median(x), median(y));
    let t = [my[0] - mx[0], my[1] - mx[1], my[2] - mx[2]];
    let mut f = BasisCoeffs::translation(&src.basis, t);
    let mut g = BasisCoeffs::translation(&tgt.basis, [-t[0], -t[1], -t[2]]);
    let mut fx = rows(&src.basis.eval_at_centres(&f));
    let mut gy = rows(&tgt.basis.eval_at_centres(&g));
    let mut last: Option<FinalStep> = None;
    for i in 0..params.n_iter {
        let (bend, radius) = params.schedule(i);
        let mut corr = soft_correspondence(
            x,
            &fx,
            y,
            &gy,
            &CorrParams {
                radius,
                kernel: params.kernel,
                outlier_prior: params.outlier_prior,
                outlier_frac: params.outlier_frac,
                sinkhorn_iters: params.sinkhorn_iters,
            },
        );
        let xtarg = std::mem::take(&mut corr.xtarg_nd);
        let ytarg = std::mem::take(&mut corr.ytarg_md);
        let fp = FitParams {
            bend,
            rot_reg: params.rot_reg,
        };
        let final_iter = i + 1 == params.n_iter;
        if final_iter && params.exact_final_fit {
            last = Some((corr, xtarg, ytarg, bend));
            break;
        }
        let (yf, lf) = surrogate(&xtarg, &corr.wt_n, &fx);
        f = src.basis.fit_uniform(&yf, lf, &fp)?;
        let (yg, lg) = surrogate(&ytarg, &corr.wt_m, &gy);
        g = tgt.basis.fit_uniform(&yg, lg, &fp)?;
        fx = rows(&src.basis.eval_at_centres(&f));
        gy = rows(&tgt.basis.eval_at_centres(&g));
        if final_iter {
            last = Some((corr, xtarg, ytarg, bend));
        }
    }
    let (corr, xtarg, ytarg, bend) = last.ok_or_else(|| RegistrationError::InvalidParameter {
        name: "n_iter",
        value: params.n_iter.to_string(),
        reason: "must be >= 1",
    })?;
    let f_scaling = Scaling::between(&src.frame, &tgt.frame);
    let g_scaling = f_scaling.inverted();
    let fp = FitParams {
        bend,
        rot_reg: params.rot_reg,
    };
    let (forward, inverse, fb, gb) = if params.exact_final_fit {
        let f = fit_exact(x, &to_mat(&xtarg), &corr.wt_n, &fp, f_scaling)?;
        let g = fit_exact(y, &to_mat(&ytarg), &corr.wt_m, &fp, g_scaling)?;
        fx = x.iter().map(|p| f.apply_scaled(p)).collect();
        gy = y.iter().map(|p| g.apply_scaled(p)).collect();
        let (fb, gb) = (f.bending_energy(), g.bending_energy());
        (f, g, fb, gb)
    } else {
        (
            src.basis.to_tps(&f, f_scaling),
            tgt.basis.to_tps(&g, g_scaling),
            src.basis.bending(&f),
            tgt.basis.bending(&g),
        )
    };
    let cost = cost_terms(
        &corr, &fx, &xtarg, &gy, &ytarg, fb, gb, src, tgt, bend, params,
    );
    Ok(Registration {
        forward,
        inverse,
        cost,
    })
}

/// τ² with exp(−τ²/2σ²) = outlier_prior at the final radius (scaled frame units²).
fn outlier_tau2(params: &RpmParams) -> f64 {
    let r = params.rad_final;
    match params.kernel {
        CorrKernel::Gaussian => 2.0 * r * r * (1.0 / params.outlier_prior).ln().max(1.0),
        CorrKernel::Laplacian => {
            let t = 2.0 * r * (1.0 / params.outlier_prior).ln().max(1.0);
            t * t
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn cost_terms(
    corr: &Correspondence,
    fx: &[[f64; 3]],
    xtarg: &[[f64; 3]],
    gy: &[[f64; 3]],
    ytarg: &[[f64; 3]],
    forward_bending: f64,
    inverse_bending: f64,
    src: &PreparedCloud,
    tgt: &PreparedCloud,
    bend: f64,
    params: &RpmParams,
) -> RegistrationCost {
    let wres = |a: &[[f64; 3]], b: &[[f64; 3]], w: &[f64]| {
        let mut s = 0.0;
        let mut ws = 0.0;
        for ((p, q), wi) in a.iter().zip(b).zip(w) {
            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
            s += wi * d;
            ws += wi;
        }
        s / ws.max(1e-300)
    };
    let st = tgt.frame.scale;
    let ss = src.frame.scale;
    let forward_residual = wres(fx, xtarg, &corr.wt_n) / (st * st);
    let inverse_residual = wres(gy, ytarg, &corr.wt_m) / (ss * ss);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let source_unmatched = (1.0 - mean(&corr.wt_n)).max(0.0);
    let target_unmatched = (1.0 - mean(&corr.wt_m)).max(0.0);
    let n = corr.n as f64;
    let m = corr.m as f64;
    // Unmatched mass pays the squared distance at which the soft assignment gives a point up
    // as an outlier (exp(−τ²/2σ²) = p), so a demo cannot look cheap by declaring its mismatched
    // parts outliers (a truncated quadratic, in soft form).
    let tau2 = outlier_tau2(params) / (st * st);
    let total = forward_residual * (1.0 - source_unmatched)
        + source_unmatched * tau2
        + inverse_residual * (1.0 - target_unmatched)
        + target_unmatched * tau2
        + bend * (forward_bending / n + inverse_bending / m);
    RegistrationCost {
        total,
        forward_residual,
        inverse_residual,
        forward_bending,
        inverse_bending,
        source_unmatched,
        target_unmatched,
    }
}

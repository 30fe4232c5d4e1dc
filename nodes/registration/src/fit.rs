//! Fitting a TPS to corresponding points (paper §9.1, eq. 17).
//!
//! Problem (17) with point weights wᵢ and the affine regularizer r(B) = tr((B−I)ᵀ D (B−I)):
//!
//! min_{A,B,c} Σᵢ wᵢ ‖yᵢ − f̃(xᵢ)‖² + λ tr(AᵀKA) + tr((B−I)ᵀ D (B−I))  s.t. 1ᵀA = 0, XᵀA = 0.
//!
//! The side conditions are eliminated exactly with A = N z, where the columns of N are an
//! orthonormal basis of the null space of X̃ᵀ = [1 X]ᵀ (the last n−4 columns of the Householder
//! Q of X̃ = Q₁R). Two solvers share that parametrization:
//!
//! * [`fit_tps`]: the exact weighted fit, one dense Cholesky solve of the (n × n) normal
//!   equations. Used for known correspondences and for the final fit of a registration.
//! * `TpsBasis::fit_uniform`: for equal weights the normal equations become diagonal in the
//!   eigenbasis of M = NᵀKN up to a rank-4 term from r(B), so with M = VΛVᵀ computed once per
//!   cloud a fit for any λ costs O(n²) (Woodbury on the rank-4 term). Registration iterations use
//!   it, with unequal weights handled by majorization (see [`crate::rpm`]).

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use nalgebra::{Matrix3, Matrix4};

use crate::error::{RegistrationError, Result};
use crate::scaling::Scaling;
use crate::tps::{dist, kernel, Tps};

/// Regularization of a TPS fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitParams {
    /// Bending regularization λ (≥ 0).
    pub bend: f64,
    /// Diagonal D of the affine regularizer r(B) = tr((B−I)ᵀ D (B−I)), one entry per input
    /// axis (≥ 0). rapprentice: 1e-3 for costs, (1e-4, 1e-4, 0.1) for transfer.
    pub rot_reg: [f64; 3],
}

impl FitParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.bend.is_finite() && self.bend >= 0.0) {
            return Err(RegistrationError::InvalidParameter {
                name: "bend (lambda)",
                value: format!("{}", self.bend),
                reason: "must be finite and >= 0",
            });
        }
        if self.rot_reg.iter().any(|r| !(r.is_finite() && *r >= 0.0)) {
            return Err(RegistrationError::InvalidParameter {
                name: "rot_reg",
                value: format!("{:?}", self.rot_reg),
                reason: "every entry must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// The largest coordinate magnitude a cloud may have (m). A robot's clouds span metres; far
/// beyond this the squared distances of the kernels and costs overflow to infinity (at
/// ±3e38, a registration came out with an infinite cost).
pub const MAX_COORDINATE: f64 = 1e6;

/// The most points a dense fit takes ([`TpsBasis::new`], the exact weighted fit). Its
/// matrices grow as n² (at 10,000 points each n × n matrix is 800 MB, and a fit holds a few:
/// several GB) and its solves as n³; at 50,000 points one allocation asked for 20 GB, and a
/// failed allocation aborts the process. Services set lower limits of their own (the
/// registration node's `max_points`).
pub const MAX_DENSE_POINTS: usize = 10_000;

/// Refuses a fit of more than [`MAX_DENSE_POINTS`] points, before anything is allocated.
pub(crate) fn check_dense(what: &'static str, n: usize) -> Result<()> {
    if n > MAX_DENSE_POINTS {
        return Err(RegistrationError::TooManyPoints {
            what,
            got: n,
            limit: MAX_DENSE_POINTS,
            after: "",
            limit_name: "lfd_registration::fit::MAX_DENSE_POINTS, the most a dense fit takes",
        });
    }
    Ok(())
}

/// Checks that a cloud is usable for fitting: enough points, all finite and within
/// ±[`MAX_COORDINATE`], not all identical, and of full affine rank unless the affine
/// regularizer is on in every axis.
pub(crate) fn check_cloud(
    what: &'static str,
    x: &[[f64; 3]],
    need: usize,
    rot_reg: Option<&[f64; 3]>,
) -> Result<()> {
    if x.len() < need {
        return Err(RegistrationError::TooFewPoints {
            what,
            got: x.len(),
            need,
        });
    }
    // One pass for both: NaN, infinities and far-out values are not within the range.
    if let Some(index) = x.iter().position(|p| {
        p.iter()
            .any(|c| !(-MAX_COORDINATE..=MAX_COORDINATE).contains(c))
    }) {
        let value = x[index];
        return Err(if value.iter().all(|c| c.is_finite()) {
            RegistrationError::OutOfRange {
                what,
                index,
                value,
                limit: MAX_COORDINATE,
            }
        } else {
            RegistrationError::NonFinite { what, index, value }
        });
    }
    let rank = affine_rank(x);
    if rank == 0 {
        return Err(RegistrationError::Degenerate { what, n: x.len() });
    }
    if rank < 3 && rot_reg.is_some_and(|r| r.iter().any(|v| *v <= 0.0)) {
        return Err(RegistrationError::RankDeficient {
            what,
            rank,
            rank_name: if rank == 1 { "collinear" } else { "coplanar" },
        });
    }
    Ok(())
}

/// Affine rank (0–3) of a set of points, with a tolerance relative to their spread.
pub(crate) fn affine_rank(x: &[[f64; 3]]) -> usize {
    let n = x.len() as f64;
    let mut mean = [0.0; 3];
    for p in x {
        for k in 0..3 {
            mean[k] += p[k] / n;
        }
    }
    let mut cov = Matrix3::zeros();
    for p in x {
        let d = nalgebra::Vector3::new(p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]);
        cov += d * d.transpose();
    }
    let ev = cov.symmetric_eigenvalues();
    let scale = mean.iter().map(|m| m * m).sum::<f64>() * n + cov.trace();
    let tol = 1e-20 * scale.max(f64::MIN_POSITIVE);
    ev.iter()
        .filter(|e| **e > tol && **e > 1e-14 * ev.max())
        .count()
}

/// Kernel matrix Kᵢⱼ = K(‖xᵢ − xⱼ‖).
pub(crate) fn kernel_matrix(x: &[[f64; 3]]) -> Mat<f64> {
    let n = x.len();
    let mut k = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..j {
            let v = kernel(dist(&x[i], &x[j]));
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
    }
    k
}

/// The affine design matrix X̃ = [1 X] (n × 4).
pub(crate) fn affine_design(x: &[[f64; 3]]) -> Mat<f64> {
    Mat::from_fn(x.len(), 4, |i, j| if j == 0 { 1.0 } else { x[i][j - 1] })
}

/// Q₁ (n×4), N (n×(n−4)) and R (4×4) of the Householder QR of X̃.
pub(crate) fn null_space(xt: &Mat<f64>) -> (Mat<f64>, Mat<f64>, Matrix4<f64>) {
    let n = xt.nrows();
    let qr = xt.qr();
    let q = qr.compute_Q();
    let r = qr.thin_R();
    let mut r4 = Matrix4::zeros();
    for i in 0..4 {
        for j in i..4 {
            r4[(i, j)] = r[(i, j)];
        }
    }
    let q1 = q.subcols(0, 4).to_owned();
    let nn = q.subcols(4, n - 4).to_owned();
    (q1, nn, r4)
}

/// A·B for a tall A (column-major, n × p) and a B of 3 columns: one pass over each of A's
/// contiguous columns updating the 3 outputs. (A general GEMM repacks A on every call, which
/// costs as much as the product at these shapes.)
pub(crate) fn mul_thin(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    debug_assert_eq!(b.ncols(), 3);
    let n = a.nrows();
    let mut o = [vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]];
    let cols: Vec<&[f64]> = (0..a.ncols()).map(|k| a.col_as_slice(k)).collect();
    let bk: Vec<[f64; 3]> = (0..a.ncols())
        .map(|k| [b[(k, 0)], b[(k, 1)], b[(k, 2)]])
        .collect();
    crate::simd::dispatch!(axpy3(&cols, &bk, &mut o));
    Mat::from_fn(n, 3, |i, c| o[c][i])
}

/// Aᵀ·Y for a tall A (column-major, n × p) and a Y of 3 columns: three dot products per
/// contiguous column of A, in one pass.
pub(crate) fn mul_t_thin(a: &Mat<f64>, y: &Mat<f64>) -> Mat<f64> {
    debug_assert_eq!(y.ncols(), 3);
    let cols: Vec<&[f64]> = (0..a.ncols()).map(|k| a.col_as_slice(k)).collect();
    let ys = [y.col_as_slice(0), y.col_as_slice(1), y.col_as_slice(2)];
    let mut out = vec![[0.0f64; 3]; a.ncols()];
    crate::simd::dispatch!(dot3(&cols, &ys, &mut out));
    Mat::from_fn(a.ncols(), 3, |k, c| out[k][c])
}

#[inline(always)]
pub(crate) fn axpy3(cols: &[&[f64]], bk: &[[f64; 3]], o: &mut [Vec<f64>; 3]) {
    let [o0, o1, o2] = o;
    for (ak, b) in cols.iter().zip(bk) {
        for (((x0, x1), x2), v) in o0
            .iter_mut()
            .zip(o1.iter_mut())
            .zip(o2.iter_mut())
            .zip(ak.iter())
        {
            *x0 += v * b[0];
            *x1 += v * b[1];
            *x2 += v * b[2];
        }
    }
}

#[inline(always)]
pub(crate) fn dot3(cols: &[&[f64]], ys: &[&[f64]; 3], out: &mut [[f64; 3]]) {
    const L: usize = 8;
    for (ak, o) in cols.iter().zip(out.iter_mut()) {
        let mut acc = [[0.0f64; L]; 3];
        let chunks = ak
            .chunks_exact(L)
            .zip(ys[0].chunks_exact(L))
            .zip(ys[1].chunks_exact(L))
            .zip(ys[2].chunks_exact(L));
        for (((a, y0), y1), y2) in chunks {
            for l in 0..L {
                acc[0][l] += a[l] * y0[l];
                acc[1][l] += a[l] * y1[l];
                acc[2][l] += a[l] * y2[l];
            }
        }
        let n = ak.len() / L * L;
        for c in 0..3 {
            let tail: f64 = ak[n..].iter().zip(&ys[c][n..]).map(|(a, y)| a * y).sum();
            o[c] = acc[c].iter().sum::<f64>() + tail;
        }
    }
}

/// The Householder QR of X̃ (n × 4) kept as its four reflectors, Q = H₀H₁H₂H₃ with
/// Hⱼ = I − τⱼ vⱼ vⱼᵀ. Applying Q or Qᵀ costs O(n) per column, so QᵀKQ costs O(n²) instead of
/// the O(n³) of multiplying by an explicit null-space basis.
#[derive(Debug, Clone)]
pub(crate) struct Householder {
    pub(crate) v: [Vec<f64>; 4],
    pub(crate) tau: [f64; 4],
    pub(crate) r: Matrix4<f64>,
}

impl Householder {
    pub(crate) fn new(xt: &Mat<f64>) -> Self {
        let n = xt.nrows();
        let mut a: Vec<[f64; 4]> = (0..n)
            .map(|i| [xt[(i, 0)], xt[(i, 1)], xt[(i, 2)], xt[(i, 3)]])
            .collect();
        let mut v: [Vec<f64>; 4] = Default::default();
        let mut tau = [0.0; 4];
        for j in 0..4 {
            let norm = (j..n).map(|i| a[i][j] * a[i][j]).sum::<f64>().sqrt();
            let mut vj = vec![0.0; n];
            if norm > 0.0 {
                let alpha = if a[j][j] >= 0.0 { -norm } else { norm };
                for i in j..n {
                    vj[i] = a[i][j];
                }
                vj[j] -= alpha;
                let vtv: f64 = vj[j..].iter().map(|x| x * x).sum();
                if vtv > 0.0 {
                    tau[j] = 2.0 / vtv;
                    // `col` indexes the columns of every row `a[i]`; an iterator would hide it.
                    #[allow(clippy::needless_range_loop)]
                    for col in j..4 {
                        let d: f64 = (j..n).map(|i| vj[i] * a[i][col]).sum();
                        for i in j..n {
                            a[i][col] -= tau[j] * vj[i] * d;
                        }
                    }
                }
            }
            v[j] = vj;
        }
        let mut r = Matrix4::zeros();
        for i in 0..4 {
            for j in i..4 {
                r[(i, j)] = a[i][j];
            }
        }
        Self { v, tau, r }
    }

    /// x ← Hⱼ x for every column of `m`.
    pub(crate) fn reflect_cols(&self, j: usize, m: &mut Mat<f64>) {
        let (v, tau) = (&self.v[j], self.tau[j]);
        if tau == 0.0 {
            return;
        }
        for col in 0..m.ncols() {
            let c = m.col_mut(col);
            let d: f64 = (j..v.len()).map(|i| v[i] * c[i]).sum();
            let s = tau * d;
            let mut c = m.col_mut(col);
            for i in j..v.len() {
                c[i] -= s * v[i];
            }
        }
    }

    /// Qᵀ m (m has n rows).
    pub(crate) fn qt_mul(&self, m: &mut Mat<f64>) {
        for j in 0..4 {
            self.reflect_cols(j, m);
        }
    }

    /// Q m (m has n rows).
    pub(crate) fn q_mul(&self, m: &mut Mat<f64>) {
        for j in (0..4).rev() {
            self.reflect_cols(j, m);
        }
    }
}

/// D̃ = diag(0, D): no penalty on the translation row of β = [cᵀ; Bᵀ].
pub(crate) fn d_tilde(rot_reg: &[f64; 3]) -> Matrix4<f64> {
    Matrix4::from_diagonal(&nalgebra::Vector4::new(
        0.0, rot_reg[0], rot_reg[1], rot_reg[2],
    ))
}

/// Ĩ = [0; I₃] (4×3): β of the identity map.
pub(crate) fn i_tilde() -> Mat<f64> {
    Mat::from_fn(4, 3, |i, j| if i == j + 1 { 1.0 } else { 0.0 })
}

/// Assembles a [`Tps`] from A (n×3) and β (4×3) = [cᵀ; Bᵀ].
pub(crate) fn make_tps(x: &[[f64; 3]], a: &Mat<f64>, beta: &Mat<f64>, scaling: Scaling) -> Tps {
    let mut linear = [[0.0; 3]; 3];
    for (i, row) in linear.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = beta[(1 + k, i)];
        }
    }
    Tps {
        centres: x.to_vec(),
        weights: (0..x.len())
            .map(|i| [a[(i, 0)], a[(i, 1)], a[(i, 2)]])
            .collect(),
        linear,
        translation: [beta[(0, 0)], beta[(0, 1)], beta[(0, 2)]],
        scaling,
    }
}

pub(crate) fn to_mat(y: &[[f64; 3]]) -> Mat<f64> {
    Mat::from_fn(y.len(), 3, |i, j| y[i][j])
}

/// Exact weighted TPS fit of `x` onto `y` (paper eq. 17).
///
/// # Arguments
/// * `x` — source points (centres of the spline), n ≥ 1, finite, not all identical.
/// * `y` — target points, same length.
/// * `weights` — per-point weights wᵢ ≥ 0 (not all zero), or `None` for all ones.
/// * `params` — λ and the affine regularizer D.
///
/// # Returns
/// The fitted map (no scaling). With λ = 0 and D = 0 it interpolates (for n ≥ 4 points in
/// general position); an affine motion of the points is reproduced exactly.
///
/// # Example
/// ```
/// use lfd_registration::{fit_tps, FitParams};
/// let x = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]];
/// let y: Vec<[f64; 3]> = x.iter().map(|p| [p[0] + 0.5, p[1], 2.0 * p[2]]).collect();
/// let f = fit_tps(&x, &y, None, &FitParams { bend: 0.0, rot_reg: [0.0; 3] }).unwrap();
/// let q = f.apply(&[0.3, 0.2, 0.1]);
/// assert!((q[0] - 0.8).abs() < 1e-9 && (q[2] - 0.2).abs() < 1e-9);
/// ```
pub fn fit_tps(
    x: &[[f64; 3]],
    y: &[[f64; 3]],
    weights: Option<&[f64]>,
    params: &FitParams,
) -> Result<Tps> {
    params.validate()?;
    check_cloud("source points", x, 1, Some(&params.rot_reg))?;
    if y.len() != x.len() {
        return Err(RegistrationError::LengthMismatch {
            what: "target points",
            got: y.len(),
            expected: x.len(),
        });
    }
    check_cloud("target points", y, 1, None)?;
    let w = check_weights(weights, x.len())?;
    fit_exact(x, &to_mat(y), &w, params, Scaling::identity())
}

pub(crate) fn check_weights(weights: Option<&[f64]>, n: usize) -> Result<Vec<f64>> {
    match weights {
        None => Ok(vec![1.0; n]),
        Some(w) => {
            if w.len() != n {
                return Err(RegistrationError::LengthMismatch {
                    what: "weights",
                    got: w.len(),
                    expected: n,
                });
            }
            if let Some(i) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(RegistrationError::InvalidWeights(format!(
                    "weight {i} is {} (must be finite and >= 0)",
                    w[i]
                )));
            }
            if w.iter().all(|v| *v == 0.0) {
                return Err(RegistrationError::InvalidWeights(
                    "all weights are zero".into(),
                ));
            }
            Ok(w.to_vec())
        }
    }
}

/// The exact weighted solve, in whatever frame `x` and `y` are given.
pub(crate) fn fit_exact(
    x: &[[f64; 3]],
    y: &Mat<f64>,
    w: &[f64],
    params: &FitParams,
    scaling: Scaling,
) -> Result<Tps> {
    let n = x.len();
    check_dense("source points", n)?;
    let dt = d_tilde(&params.rot_reg);
    if n < 5 {
        // No kernel freedom is left by the 4 side conditions: a weighted affine fit.
        let xt = affine_design(x);
        let mut h = Mat::<f64>::zeros(4, 4);
        let mut rhs = Mat::<f64>::zeros(4, 3);
        for i in 0..n {
            for a in 0..4 {
                for b in 0..4 {
                    h[(a, b)] += w[i] * xt[(i, a)] * xt[(i, b)];
                }
                for c in 0..3 {
                    rhs[(a, c)] += w[i] * xt[(i, a)] * y[(i, c)];
                }
            }
        }
        let it = i_tilde();
        for a in 0..4 {
            h[(a, a)] += dt[(a, a)] + 1e-14 * (1.0 + h[(a, a)]);
            for c in 0..3 {
                rhs[(a, c)] += dt[(a, a)] * it[(a, c)];
            }
        }
        let beta = solve_spd(&h, &rhs, "affine normal equations")?;
        return Ok(make_tps(x, &Mat::zeros(n, 3), &beta, scaling));
    }
    let k = kernel_matrix(x);
    let xt = affine_design(x);
    let (_, nn, _) = null_space(&xt);
    let kn = &k * &nn;
    let m = nn.transpose() * &kn;
    // Φ = [X̃ | KN]; H = ΦᵀWΦ + diag(D̃, λM); rhs = ΦᵀWY + [D̃Ĩ; 0].
    let phi = Mat::from_fn(n, n, |i, j| if j < 4 { xt[(i, j)] } else { kn[(i, j - 4)] });
    let wphi = Mat::from_fn(n, n, |i, j| w[i] * phi[(i, j)]);
    let mut h = phi.transpose() * &wphi;
    let mut rhs = wphi.transpose() * y;
    let it = i_tilde();
    for a in 0..4 {
        h[(a, a)] += dt[(a, a)];
        for c in 0..3 {
            rhs[(a, c)] += dt[(a, a)] * it[(a, c)];
        }
    }
    for i in 0..n - 4 {
        for j in 0..n - 4 {
            h[(4 + i, 4 + j)] += params.bend * m[(i, j)];
        }
    }
    let ridge = 1e-13 * (0..n).map(|i| h[(i, i)].abs()).fold(0.0, f64::max);
    for i in 0..n {
        h[(i, i)] += ridge;
    }
    let theta = solve_spd(&h, &rhs, "TPS normal equations")?;
    let beta = theta.subrows(0, 4).to_owned();
    let a = &nn * theta.subrows(4, n - 4);
    Ok(make_tps(x, &a, &beta, scaling))
}

pub(crate) fn solve_spd(h: &Mat<f64>, rhs: &Mat<f64>, what: &str) -> Result<Mat<f64>> {
    let sol = match h.llt(Side::Lower) {
        Ok(llt) => llt.solve(rhs),
        Err(_) => h.partial_piv_lu().solve(rhs),
    };
    if sol.col_iter().all(|c| c.iter().all(|v| v.is_finite())) {
        Ok(sol)
    } else {
        Err(RegistrationError::Singular(format!(
            "{what} have no finite solution (duplicate or degenerate points with zero regularization?)"
        )))
    }
}

pub use crate::basis::{BasisCoeffs, TpsBasis};

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [t, (7.0 * t).sin() * 0.3, 0.05 * (23.0 * t).cos()]
            })
            .collect()
    }

    /// The O(n²) eigenbasis solve equals the dense exact solve for equal weights.
    #[test]
    fn uniform_basis_fit_equals_exact_fit() {
        let x = cloud(60);
        let y: Vec<[f64; 3]> = x
            .iter()
            .map(|p| {
                [
                    p[0] + 0.1 * p[1],
                    p[1] + 0.05 * (4.0 * p[0]).sin(),
                    p[2] + 0.02,
                ]
            })
            .collect();
        let basis = TpsBasis::new(&x).unwrap();
        for (weight, bend, rot) in [
            (1.0, 0.1, [1e-4, 1e-4, 0.1]),
            (0.7, 1e-3, [1e-3; 3]),
            (2.0, 10.0, [0.0; 3]),
        ] {
            let p = FitParams { bend, rot_reg: rot };
            let c = basis.fit_uniform(&to_mat(&y), weight, &p).unwrap();
            let fast = basis.to_tps(&c, Scaling::identity());
            let exact = fit_exact(
                &x,
                &to_mat(&y),
                &vec![weight; x.len()],
                &p,
                Scaling::identity(),
            )
            .unwrap();
            for q in x.iter().chain(&y) {
                let (a, b) = (fast.apply(q), exact.apply(q));
                for k in 0..3 {
                    assert!(
                        (a[k] - b[k]).abs() < 1e-9,
                        "{a:?} vs {b:?} ({weight}, {bend})"
                    );
                }
            }
            let at = basis.eval_at_centres(&c);
            for (i, xi) in x.iter().enumerate() {
                let e = exact.apply(xi);
                for k in 0..3 {
                    assert!((at[(i, k)] - e[k]).abs() < 1e-9);
                }
            }
            assert!(
                (basis.bending(&c) - exact.bending_energy()).abs()
                    < 1e-9 * (1.0 + exact.bending_energy())
            );
        }
    }
}

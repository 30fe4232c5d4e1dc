//! Soft correspondences between two clouds (paper §9.2, eq. 19–20).
//!
//! C_nm ∝ exp(−(‖y_m − f(x_n)‖² + ‖x_n − g(y_m)‖²) / 2σ²), with an extra outlier row and column
//! (rapprentice `balance_matrix3`), balanced by Sinkhorn iterations so that every source row sums
//! to 1 and every target column to N/M, the outlier row and column absorbing the mass of points
//! that have no partner (occlusion, clutter).

use serde::{Deserialize, Serialize};

/// How the distance between a warped point and its partner enters the correspondence weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum CorrKernel {
    /// exp(−(d_f² + d_g²) / 2σ²): the paper's eq. 19.
    #[default]
    Gaussian,
    /// exp(−(d_f + d_g) / 2σ): what the paper's code (rapprentice `tps_rpm_bij`) computed;
    /// heavier tails.
    Laplacian,
}

/// Settings of the soft assignment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrParams {
    /// σ of eq. 19 (scaled frame units).
    pub radius: f64,
    /// Distance kernel.
    pub kernel: CorrKernel,
    /// Unnormalized weight of the outlier row and column (rapprentice p = 0.1).
    pub outlier_prior: f64,
    /// Mass of the outlier row/column as a fraction of N (rapprentice 0.2).
    pub outlier_frac: f64,
    /// Sinkhorn iterations (rapprentice 10).
    pub sinkhorn_iters: usize,
}

/// The result of the balanced soft assignment: per-point match weights and virtual targets.
/// (The N × M matrix itself is not kept.)
#[derive(Debug, Clone)]
pub struct Correspondence {
    /// Number of source points N.
    pub n: usize,
    /// Number of target points M.
    pub m: usize,
    /// Row sums w_n = Σ_m C_nm (≤ 1): how much of source point n is matched.
    pub wt_n: Vec<f64>,
    /// Column sums Σ_n C_nm scaled by M/N (≤ 1): how much of target point m is matched.
    pub wt_m: Vec<f64>,
    /// Virtual targets of the source points: ŷ_n = Σ_m C_nm y_m / Σ_m C_nm.
    pub xtarg_nd: Vec<[f64; 3]>,
    /// Virtual targets of the target points: x̂_m = Σ_n C_nm x_n / Σ_n C_nm.
    pub ytarg_md: Vec<[f64; 3]>,
}

/// exp(a) for a ≤ 0 in f32, flushed to 0 below e⁻⁶⁰ (≈1e-26, negligible next to the outlier
/// prior), relative error < 3e-6. Branch-free (Cody–Waite reduction a = k ln2 + r, degree-6
/// Taylor polynomial, 2ᵏ from the exponent bits) so that loops over rows vectorize; the flush
/// keeps the Sinkhorn products out of subnormal numbers, which are far slower.
#[inline(always)]
pub(crate) fn exp_flush_f32(a: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    const SHIFT: f32 = 12_582_912.0; // 1.5·2²³
    let x = a.clamp(-60.0, 0.0);
    let kf = x * LOG2E + SHIFT;
    let bits = kf.to_bits();
    let k = kf - SHIFT;
    let r = x - k * LN2_HI - k * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let two_k = f32::from_bits(bits.wrapping_add(127) << 23);
    if a < -60.0 {
        0.0
    } else {
        p * two_k
    }
}

/// Structure-of-arrays copy of a point list, padded to a multiple of [`LANES`].
struct Soa {
    c: [Vec<f32>; 3],
}

const LANES: usize = 16;

impl Soa {
    fn new(p: &[[f64; 3]], padded: usize) -> Self {
        let col = |k: usize| {
            let mut v: Vec<f32> = p.iter().map(|q| q[k] as f32).collect();
            v.resize(padded, 0.0);
            v
        };
        Self {
            c: [col(0), col(1), col(2)],
        }
    }
}

#[inline(always)]
fn dot32(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    for (ca, cb) in a.chunks_exact(LANES).zip(b.chunks_exact(LANES)) {
        for l in 0..LANES {
            acc[l] += ca[l] * cb[l];
        }
    }
    acc.iter().sum()
}

/// Computes the balanced soft correspondence (eq. 19–20 with outlier row and column).
///
/// # Arguments
/// * `x_nd`, `xw_nd` — source points and their images f(x_n).
/// * `y_md`, `yw_md` — target points and their images g(y_m).
/// * `p` — radius, kernel, outlier handling, Sinkhorn iterations.
pub fn soft_correspondence(
    x_nd: &[[f64; 3]],
    xw_nd: &[[f64; 3]],
    y_md: &[[f64; 3]],
    yw_md: &[[f64; 3]],
    p: &CorrParams,
) -> Correspondence {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports the features the function is compiled for.
            return unsafe { soft_correspondence_avx512(x_nd, xw_nd, y_md, yw_md, p) };
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: as above.
            return unsafe { soft_correspondence_avx2(x_nd, xw_nd, y_md, yw_md, p) };
        }
    }
    soft_correspondence_impl(x_nd, xw_nd, y_md, yw_md, p)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
unsafe fn soft_correspondence_avx512(
    x_nd: &[[f64; 3]],
    xw_nd: &[[f64; 3]],
    y_md: &[[f64; 3]],
    yw_md: &[[f64; 3]],
    p: &CorrParams,
) -> Correspondence {
    soft_correspondence_impl(x_nd, xw_nd, y_md, yw_md, p)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn soft_correspondence_avx2(
    x_nd: &[[f64; 3]],
    xw_nd: &[[f64; 3]],
    y_md: &[[f64; 3]],
    yw_md: &[[f64; 3]],
    p: &CorrParams,
) -> Correspondence {
    soft_correspondence_impl(x_nd, xw_nd, y_md, yw_md, p)
}

#[inline(always)]
fn soft_correspondence_impl(
    x_nd: &[[f64; 3]],
    xw_nd: &[[f64; 3]],
    y_md: &[[f64; 3]],
    yw_md: &[[f64; 3]],
    p: &CorrParams,
) -> Correspondence {
    // The matrix is kept in f32 (as the paper's code did): half the memory traffic and twice
    // the SIMD lanes of f64; weights need ~1e-6 relative precision, not 1e-16.
    let n = x_nd.len();
    let m = y_md.len();
    // Row layout: m target columns, zero padding, then the outlier column at index `w - 1`.
    let w = (m + 1).div_ceil(LANES) * LANES;
    let oc = w - 1;
    let y = Soa::new(y_md, w);
    let yw = Soa::new(yw_md, w);
    let mut prob = vec![0.0f32; (n + 1) * w];
    let gaussian = p.kernel == CorrKernel::Gaussian;
    let cg = (-0.5 / (p.radius * p.radius)) as f32;
    let cl = (-0.5 / p.radius) as f32;
    let prior = p.outlier_prior as f32;
    for i in 0..n {
        let row = &mut prob[i * w..(i + 1) * w];
        let fx = xw_nd[i].map(|v| v as f32);
        let x = x_nd[i].map(|v| v as f32);
        let args = &mut row[..m];
        let (y0, y1, y2) = (&y.c[0][..m], &y.c[1][..m], &y.c[2][..m]);
        let (g0, g1, g2) = (&yw.c[0][..m], &yw.c[1][..m], &yw.c[2][..m]);
        if gaussian {
            for j in 0..m {
                let (a0, a1, a2) = (y0[j] - fx[0], y1[j] - fx[1], y2[j] - fx[2]);
                let (b0, b1, b2) = (x[0] - g0[j], x[1] - g1[j], x[2] - g2[j]);
                args[j] = cg * (a0 * a0 + a1 * a1 + a2 * a2 + b0 * b0 + b1 * b1 + b2 * b2);
            }
        } else {
            for j in 0..m {
                let (a0, a1, a2) = (y0[j] - fx[0], y1[j] - fx[1], y2[j] - fx[2]);
                let (b0, b1, b2) = (x[0] - g0[j], x[1] - g1[j], x[2] - g2[j]);
                let df = (a0 * a0 + a1 * a1 + a2 * a2).sqrt();
                let dg = (b0 * b0 + b1 * b1 + b2 * b2).sqrt();
                args[j] = cl * (df + dg);
            }
        }
        for v in args.iter_mut() {
            *v = exp_flush_f32(*v);
        }
        row[oc] = prior;
    }
    {
        let orow = &mut prob[n * w..(n + 1) * w];
        orow[..m].iter_mut().for_each(|v| *v = prior);
        orow[oc] = prior * ((n * m) as f32).sqrt();
    }

    // Marginals: rows 1, columns N/M, outlier row and column outlier_frac·N each (balanced).
    let col_target = (n as f64 / m as f64) as f32;
    let out_mass = (p.outlier_frac * n as f64) as f32;
    let mut r = vec![1.0f32; n + 1];
    let mut c = vec![0.0f32; w];
    let mut colsum = vec![0.0f32; w];
    for i in 0..=n {
        let row = &prob[i * w..(i + 1) * w];
        for (cs, pv) in colsum.iter_mut().zip(row) {
            *cs += pv;
        }
    }
    // Each iteration: c from the column sums, then r row by row, accumulating the next column
    // sums in the same pass (one sweep of the matrix per iteration).
    for _ in 0..p.sinkhorn_iters.max(1) {
        for j in 0..w {
            let target = if j < m {
                col_target
            } else if j == oc {
                out_mass
            } else {
                0.0
            };
            c[j] = target / colsum[j].max(1e-30);
        }
        colsum.iter_mut().for_each(|v| *v = 0.0);
        for (i, ri) in r.iter_mut().enumerate() {
            let row = &prob[i * w..(i + 1) * w];
            let target = if i < n { 1.0 } else { out_mass };
            *ri = target / dot32(row, &c).max(1e-30);
            let rv = *ri;
            for (cs, pv) in colsum.iter_mut().zip(row) {
                *cs += rv * pv;
            }
        }
    }
    // C_nm = r_n P_nm c_m (+1e-9 as rapprentice, so no weight is exactly 0), row sums, column
    // sums and both sets of virtual targets in one pass.
    let mut wt_n = vec![0.0f64; n];
    let mut colw = vec![0.0f32; w];
    let mut yt = [vec![0.0f32; w], vec![0.0f32; w], vec![0.0f32; w]];
    let mut xtarg_nd = vec![[0.0f64; 3]; n];
    let mut crow = vec![0.0f32; w];
    let ones = vec![1.0f32; w];
    for i in 0..n {
        let row = &prob[i * w..(i + 1) * w];
        let rv = r[i];
        for ((cv, pv), cj) in crow[..m].iter_mut().zip(&row[..m]).zip(&c[..m]) {
            *cv = rv * pv * cj + 1e-9;
        }
        let s = dot32(&crow, &ones) as f64;
        wt_n[i] = s;
        let inv = 1.0 / s;
        xtarg_nd[i] = [
            dot32(&crow, &y.c[0]) as f64 * inv,
            dot32(&crow, &y.c[1]) as f64 * inv,
            dot32(&crow, &y.c[2]) as f64 * inv,
        ];
        let x = x_nd[i].map(|v| v as f32);
        let [yt0, yt1, yt2] = &mut yt;
        for ((((cw, t0), t1), t2), cv) in colw
            .iter_mut()
            .zip(yt0.iter_mut())
            .zip(yt1.iter_mut())
            .zip(yt2.iter_mut())
            .zip(&crow)
        {
            *cw += cv;
            *t0 += cv * x[0];
            *t1 += cv * x[1];
            *t2 += cv * x[2];
        }
    }
    let ytarg_md = (0..m)
        .map(|j| {
            let inv = 1.0 / colw[j] as f64;
            [
                yt[0][j] as f64 * inv,
                yt[1][j] as f64 * inv,
                yt[2][j] as f64 * inv,
            ]
        })
        .collect();
    let scale = m as f64 / n as f64;
    let wt_m = colw[..m].iter().map(|v| *v as f64 * scale).collect();
    Correspondence {
        n,
        m,
        wt_n,
        wt_m,
        xtarg_nd,
        ytarg_md,
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn fast_exp_f32_matches_std() {
        let mut worst = 0.0f64;
        for i in 0..=600_000 {
            let a = -(i as f64) * 1e-4;
            let rel = (super::exp_flush_f32(a as f32) as f64 - a.exp()).abs() / a.exp();
            worst = worst.max(rel);
        }
        assert!(worst < 3e-6, "worst relative error {worst}");
        assert_eq!(super::exp_flush_f32(-61.0), 0.0);
    }
}

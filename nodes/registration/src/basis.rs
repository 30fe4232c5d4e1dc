//! The per-cloud TPS basis: for a fixed set of centres, the precomputation that makes every
//! later fit with equal weights a few matrix products (see [`crate::fit`]'s module docs).

#[allow(unused_imports)]
use crate::fit::*;
use faer::{Mat, Side};
use nalgebra::{Matrix4, SymmetricEigen};

use crate::error::{RegistrationError, Result};
use crate::scaling::Scaling;
use crate::tps::Tps;

/// Per-cloud precomputation for fast fits with equal weights (see the module docs).
///
/// Holds, for centres x̃ (n ≥ 5): M = NᵀKN = VΛVᵀ, NV, KNV, P̃ = Q₁ᵀKNV and R. Memory 2n² + O(n)
/// numbers. Building it costs one symmetric eigendecomposition of size n−4.
#[derive(Debug, Clone)]
pub struct TpsBasis {
    pub(crate) centres: Vec<[f64; 3]>,
    xt: Mat<f64>,
    qr: Householder,
    r: Matrix4<f64>,
    lambda: Vec<f64>,
    nv: Mat<f64>,
    knv: Mat<f64>,
    p: Mat<f64>,
}

/// Coefficients of a fit in a [`TpsBasis`]: z̃ = Vᵀz ((n−4)×3) and β = [cᵀ; Bᵀ] (4×3).
#[derive(Debug, Clone)]
pub struct BasisCoeffs {
    z: Mat<f64>,
    beta: Mat<f64>,
}

impl BasisCoeffs {
    /// The coefficients of the map x ↦ x + t.
    pub(crate) fn translation(basis: &TpsBasis, t: [f64; 3]) -> Self {
        let mut beta = i_tilde();
        for c in 0..3 {
            beta[(0, c)] = t[c];
        }
        Self {
            z: Mat::zeros(basis.lambda.len(), 3),
            beta,
        }
    }
}

impl TpsBasis {
    /// Precomputes the basis for the given centres (already in the frame the fit works in).
    ///
    /// # Errors
    /// Fewer than 5 points, more than [`MAX_DENSE_POINTS`], non-finite or all-identical points.
    pub fn new(centres: &[[f64; 3]]) -> Result<Self> {
        check_cloud("cloud", centres, 5, None)?;
        check_dense("cloud", centres.len())?;
        let n = centres.len();
        let np = n - 4;
        let k = kernel_matrix(centres);
        let xt = affine_design(centres);
        let qr = Householder::new(&xt);
        // C = QᵀKQ: M = NᵀKN is its trailing block, Q₁ᵀKN its top-right block.
        let mut c = k.clone();
        qr.qt_mul(&mut c);
        let mut ct = c.transpose().to_owned();
        qr.qt_mul(&mut ct);
        let m = ct.submatrix(4, 4, np, np).to_owned();
        let evd = m.self_adjoint_eigen(Side::Lower).map_err(|e| {
            RegistrationError::Singular(format!("eigendecomposition failed: {e:?}"))
        })?;
        let v = evd.U();
        let lambda: Vec<f64> = (0..np).map(|i| evd.S()[i].max(0.0)).collect();
        let mut nv = Mat::<f64>::zeros(n, np);
        nv.submatrix_mut(4, 0, np, np).copy_from(v);
        qr.q_mul(&mut nv);
        let knv = &k * &nv;
        let p = ct.submatrix(0, 4, 4, np) * v;
        let r = qr.r;
        Ok(Self {
            centres: centres.to_vec(),
            xt,
            qr,
            r,
            lambda,
            nv,
            knv,
            p,
        })
    }

    /// Number of centres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a basis has at least 5 centres.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Fit with every point weighted `weight` to targets `y` (n×3): the exact minimizer of (17)
    /// with wᵢ = `weight`, in O(n²).
    pub(crate) fn fit_uniform(
        &self,
        y: &Mat<f64>,
        weight: f64,
        params: &FitParams,
    ) -> Result<BasisCoeffs> {
        let l = weight;
        let np = self.lambda.len();
        let it = i_tilde();
        let dt = d_tilde(&params.rot_reg);
        let r = &self.r;
        // H₄ = L RᵀR + D̃ and S = L I − L² R H₄⁻¹ Rᵀ (the affine part eliminated).
        let h4 = r.transpose() * r * l + dt;
        let h4_inv = h4.try_inverse().ok_or_else(|| {
            RegistrationError::Singular("affine block is singular (degenerate points)".into())
        })?;
        let s = Matrix4::identity() * l - r * h4_inv * r.transpose() * (l * l);
        let s = (s + s.transpose()) * 0.5;
        let es = SymmetricEigen::new(s);
        // G = U sqrt(Σ), S = G Gᵀ; U' = Gᵀ P̃ (4 × n').
        let mut gt = Matrix4::zeros();
        for a in 0..4 {
            let sv = es.eigenvalues[a].max(0.0).sqrt();
            for b in 0..4 {
                gt[(a, b)] = es.eigenvectors[(b, a)] * sv;
            }
        }
        let y_n = mul_t_thin(&self.nv, y); // n' × 3
        let mut qty = y.clone();
        self.qr.qt_mul(&mut qty);
        let y_1 = qty.subrows(0, 4).to_owned(); // Q₁ᵀY, 4 × 3
        let mut c = Mat::<f64>::zeros(4, 3);
        for a in 0..4 {
            for col in 0..3 {
                let mut ri = 0.0;
                for b in 0..4 {
                    ri += r[(a, b)] * it[(b, col)];
                }
                c[(a, col)] = y_1[(a, col)] - ri;
            }
        }
        // S c (4×3) then P̃ᵀ S c.
        let mut sc = Mat::<f64>::zeros(4, 3);
        for a in 0..4 {
            for col in 0..3 {
                sc[(a, col)] = (0..4).map(|b| s[(a, b)] * c[(b, col)]).sum();
            }
        }
        let ptsc = self.p.transpose() * &sc; // n' × 3
        let lmax = self.lambda.iter().cloned().fold(0.0, f64::max);
        let eps = 1e-13 * (l * lmax * lmax + params.bend * lmax) + 1e-300;
        let dinv: Vec<f64> = self
            .lambda
            .iter()
            .map(|&lk| 1.0 / (l * lk * lk + params.bend * lk + eps))
            .collect();
        // U' rows.
        let mut u = Mat::<f64>::zeros(4, np);
        for a in 0..4 {
            for k in 0..np {
                let mut v = 0.0;
                for b in 0..4 {
                    v += gt[(a, b)] * self.p[(b, k)];
                }
                u[(a, k)] = v;
            }
        }
        // small = I + U' D⁻¹ U'ᵀ
        let mut small = Matrix4::<f64>::identity();
        for a in 0..4 {
            for b in 0..=a {
                let v: f64 = (0..np).map(|k| u[(a, k)] * dinv[k] * u[(b, k)]).sum();
                small[(a, b)] += v;
                if a != b {
                    small[(b, a)] += v;
                }
            }
        }
        let small_inv = small
            .try_inverse()
            .ok_or_else(|| RegistrationError::Singular("Woodbury system is singular".into()))?;
        let mut z = Mat::<f64>::zeros(np, 3);
        for col in 0..3 {
            let t: Vec<f64> = (0..np)
                .map(|k| (l * self.lambda[k] * y_n[(k, col)] + ptsc[(k, col)]) * dinv[k])
                .collect();
            let mut ut = nalgebra::Vector4::<f64>::zeros();
            for a in 0..4 {
                ut[a] = (0..np).map(|k| u[(a, k)] * t[k]).sum::<f64>();
            }
            let q = small_inv * ut;
            for k in 0..np {
                let corr: f64 = (0..4).map(|a| u[(a, k)] * q[a]).sum();
                z[(k, col)] = t[k] - dinv[k] * corr;
            }
        }
        // β = H₄⁻¹ (L Rᵀ (Ỹ₁ − P̃ z̃) + D̃ Ĩ)
        let pz = &self.p * &z;
        let mut beta = Mat::<f64>::zeros(4, 3);
        for col in 0..3 {
            let mut v = nalgebra::Vector4::zeros();
            for a in 0..4 {
                let mut acc = 0.0;
                for b in 0..4 {
                    acc += r[(b, a)] * (y_1[(b, col)] - pz[(b, col)]);
                }
                v[a] = l * acc + dt[(a, a)] * it[(a, col)];
            }
            let bcol = h4_inv * v;
            for a in 0..4 {
                beta[(a, col)] = bcol[a];
            }
        }
        Ok(BasisCoeffs { z, beta })
    }

    /// f̃ at the centres: KNV z̃ + X̃ β (n×3).
    pub(crate) fn eval_at_centres(&self, c: &BasisCoeffs) -> Mat<f64> {
        let mut out = mul_thin(&self.knv, &c.z);
        let aff = mul_thin(&self.xt, &c.beta);
        for col in 0..out.ncols() {
            for (o, a) in out
                .col_as_slice_mut(col)
                .iter_mut()
                .zip(aff.col_as_slice(col))
            {
                *o += a;
            }
        }
        out
    }

    /// Bending energy tr(AᵀKA) = Σ_k Λ_k ‖z̃_k‖².
    pub(crate) fn bending(&self, c: &BasisCoeffs) -> f64 {
        let mut e = 0.0;
        for k in 0..self.lambda.len() {
            for col in 0..3 {
                e += self.lambda[k] * c.z[(k, col)] * c.z[(k, col)];
            }
        }
        e
    }

    /// The map of the coefficients.
    pub(crate) fn to_tps(&self, c: &BasisCoeffs, scaling: Scaling) -> Tps {
        let a = mul_thin(&self.nv, &c.z);
        make_tps(&self.centres, &a, &c.beta, scaling)
    }
}

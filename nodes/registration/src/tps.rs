//! The thin-plate-spline map (paper eq. 15–16) and the operations on a fitted map:
//! evaluation, analytic Jacobian (eq. 5) and bending energy.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{RegistrationError, Result};
use crate::scaling::Scaling;

/// The 3-D TPS kernel K(r) = −r (paper §9.1, after eq. 15).
#[inline]
pub fn kernel(r: f64) -> f64 {
    -r
}

/// Euclidean distance between two points.
#[inline]
pub(crate) fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d0 = a[0] - b[0];
    let d1 = a[1] - b[1];
    let d2 = a[2] - b[2];
    (d0 * d0 + d1 * d1 + d2 * d2).sqrt()
}

/// A fitted thin-plate-spline map f: ℝ³ → ℝ³ (paper eq. 16),
///
/// f̃(x̃) = Σᵢ aᵢ K(‖x̃ − x̃ᵢ‖) + B x̃ + c,
///
/// evaluated in the scaled frames of [`Scaling`]: f(x) = scaling.unscale_output(f̃(scaling.scale_input(x))).
/// `weights` satisfy the side conditions Σ aᵢ = 0 and Σ aᵢ x̃ᵢᵀ = 0 (eq. 17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tps {
    /// Kernel centres x̃ᵢ (scaled input frame), usually the source points.
    pub centres: Vec<[f64; 3]>,
    /// Kernel weights aᵢ, one per centre.
    pub weights: Vec<[f64; 3]>,
    /// Linear part B (row-major 3×3, f̃(x̃) = B x̃ + …).
    pub linear: [[f64; 3]; 3],
    /// Translation c.
    pub translation: [f64; 3],
    /// The scaling between world coordinates and the frames the spline lives in.
    pub scaling: Scaling,
}

impl Tps {
    /// The identity map (no centres, B = I, c = 0, no scaling).
    ///
    /// # Example
    /// ```
    /// let f = lfd_registration::Tps::identity();
    /// assert_eq!(f.apply(&[1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    /// ```
    pub fn identity() -> Self {
        Self {
            centres: Vec::new(),
            weights: Vec::new(),
            linear: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
            scaling: Scaling::identity(),
        }
    }

    /// An affine map x ↦ B x + c (no kernel part).
    ///
    /// # Example
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// let f = lfd_registration::Tps::affine(Matrix3::identity() * 2.0, Vector3::new(1.0, 0.0, 0.0));
    /// assert_eq!(f.apply(&[1.0, 1.0, 1.0]), [3.0, 2.0, 2.0]);
    /// ```
    pub fn affine(b: Matrix3<f64>, c: Vector3<f64>) -> Self {
        let mut f = Self::identity();
        f.linear = mat_to_rows(&b);
        f.translation = [c.x, c.y, c.z];
        f
    }

    /// Number of kernel centres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// True if the map has no kernel part (it is affine).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Linear part B as a matrix.
    pub fn linear_matrix(&self) -> Matrix3<f64> {
        rows_to_mat(&self.linear)
    }

    /// Checks that the map is well formed (matching lengths, finite numbers, positive scales).
    ///
    /// # Returns
    /// `Err(InvalidMap)` naming the first problem found.
    pub fn validate(&self) -> Result<()> {
        if self.centres.len() != self.weights.len() {
            return Err(RegistrationError::InvalidMap(format!(
                "{} centres but {} weights",
                self.centres.len(),
                self.weights.len()
            )));
        }
        let finite3 = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
        if let Some(i) = self.centres.iter().position(|c| !finite3(c)) {
            return Err(RegistrationError::InvalidMap(format!(
                "centre {i} is not finite"
            )));
        }
        if let Some(i) = self.weights.iter().position(|c| !finite3(c)) {
            return Err(RegistrationError::InvalidMap(format!(
                "weight {i} is not finite"
            )));
        }
        if !self.linear.iter().all(finite3) || !finite3(&self.translation) {
            return Err(RegistrationError::InvalidMap(
                "linear part or translation is not finite".into(),
            ));
        }
        self.scaling.validate()
    }

    /// f̃ in the scaled frames.
    #[inline]
    pub(crate) fn apply_scaled(&self, x: &[f64; 3]) -> [f64; 3] {
        let b = &self.linear;
        let c = &self.translation;
        let mut out = [
            b[0][0] * x[0] + b[0][1] * x[1] + b[0][2] * x[2] + c[0],
            b[1][0] * x[0] + b[1][1] * x[1] + b[1][2] * x[2] + c[1],
            b[2][0] * x[0] + b[2][1] * x[1] + b[2][2] * x[2] + c[2],
        ];
        for (ci, a) in self.centres.iter().zip(&self.weights) {
            let k = kernel(dist(x, ci));
            out[0] += a[0] * k;
            out[1] += a[1] * k;
            out[2] += a[2] * k;
        }
        out
    }

    /// Jacobian of f̃ in the scaled frames (eq. 5): B + Σᵢ aᵢ ∇K, with
    /// ∇ₓ K(‖x − xᵢ‖) = −(x − xᵢ)/‖x − xᵢ‖ (zero at a centre, where −r has a cone).
    pub(crate) fn jacobian_scaled(&self, x: &[f64; 3]) -> Matrix3<f64> {
        let mut j = self.linear_matrix();
        for (ci, a) in self.centres.iter().zip(&self.weights) {
            let d = Vector3::new(x[0] - ci[0], x[1] - ci[1], x[2] - ci[2]);
            let r = d.norm();
            if r > 1e-12 {
                let g = -d / r;
                j += Vector3::new(a[0], a[1], a[2]) * g.transpose();
            }
        }
        j
    }

    /// Applies the map to one point (world frames).
    ///
    /// # Arguments
    /// * `x` — a point in the source (world) frame, metres.
    ///
    /// # Returns
    /// f(x) in the target (world) frame.
    pub fn apply(&self, x: &[f64; 3]) -> [f64; 3] {
        let xs = self.scaling.scale_input(x);
        self.scaling.unscale_output(&self.apply_scaled(&xs))
    }

    /// Applies the map to many points.
    ///
    /// # Example
    /// ```
    /// let f = lfd_registration::Tps::identity();
    /// assert_eq!(f.apply_all(&[[0.0, 1.0, 2.0]]), vec![[0.0, 1.0, 2.0]]);
    /// ```
    pub fn apply_all(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        x.iter().map(|p| self.apply(p)).collect()
    }

    /// The 3×3 Jacobian J_f(x) of the world-frame map (paper eq. 5), analytic.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// let b = Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 3.0);
    /// let f = lfd_registration::Tps::affine(b, Vector3::zeros());
    /// assert!((f.jacobian(&[0.3, 0.1, 0.2]) - b).norm() < 1e-15);
    /// ```
    pub fn jacobian(&self, x: &[f64; 3]) -> Matrix3<f64> {
        let xs = self.scaling.scale_input(x);
        self.jacobian_scaled(&xs) * (self.scaling.input_scale / self.scaling.output_scale)
    }

    /// Bending energy tr(Aᵀ K A) = Σᵢⱼ K(‖x̃ᵢ − x̃ⱼ‖) aᵢ·aⱼ (the TPS functional of eq. 14, in the
    /// scaled frames), ≥ 0 when the side conditions hold.
    ///
    /// # Example
    /// ```
    /// assert_eq!(lfd_registration::Tps::identity().bending_energy(), 0.0);
    /// ```
    pub fn bending_energy(&self) -> f64 {
        let mut e = 0.0;
        for (i, (ci, ai)) in self.centres.iter().zip(&self.weights).enumerate() {
            for (cj, aj) in self.centres[..i].iter().zip(&self.weights[..i]) {
                let k = kernel(dist(ci, cj));
                e += 2.0 * k * (ai[0] * aj[0] + ai[1] * aj[1] + ai[2] * aj[2]);
            }
        }
        e.max(0.0)
    }
}

pub(crate) fn mat_to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

pub(crate) fn rows_to_mat(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

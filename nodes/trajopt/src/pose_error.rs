//! The pose error term `err(T̃⁻¹ · fk(θ)) = (p_x, p_y, p_z, q_x, q_y, q_z)` of the paper's
//! §3.2 objective, and its Jacobian through the geometric Jacobian.

use lfd_robot::nalgebra::{Isometry3, Matrix3, Matrix6xX, UnitQuaternion, Vector6};

/// The pose error of `current` relative to `target`: the translation of `T̃⁻¹ T` (target
/// frame) and the vector part of its quaternion, the sign chosen so that `w ≥ 0`.
///
/// # Example
/// ```
/// use lfd_robot::nalgebra::{Isometry3, Vector3};
/// let t = Isometry3::translation(1.0, 0.0, 0.0);
/// let e = lfd_trajopt::pose_error::pose_error(&t, &(t * Isometry3::translation(0.0, 0.002, 0.0)));
/// assert!((e[1] - 0.002).abs() < 1e-12 && e[0].abs() < 1e-12);
/// ```
pub fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let rel = target.inverse() * current;
    let q = rel.rotation.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    let p = rel.translation.vector;
    Vector6::new(p.x, p.y, p.z, s * q.i, s * q.j, s * q.k)
}

/// The rotation angle (rad) between two orientations.
pub fn rotation_angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    a.angle_to(b)
}

/// The 6×n Jacobian of [`pose_error`] with respect to the joints, from the geometric
/// Jacobian `jac` of the current frame (rows: linear velocity of its origin, angular
/// velocity, root frame).
///
/// With `a = R̃ᵀ ω`: `ṗ_rel = R̃ᵀ v` and, for `q_rel = (w, v)`,
/// `v̇ = ½ (w I − [v]×) a` (from `q̇_rel = ½ (0, a) ⊗ q_rel`).
pub fn pose_error_jacobian(
    target: &Isometry3<f64>,
    current: &Isometry3<f64>,
    jac: &Matrix6xX<f64>,
) -> Matrix6xX<f64> {
    let rt = target.rotation.inverse().to_rotation_matrix();
    let rel = target.rotation.inverse() * current.rotation;
    let q = rel.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    let (w, v) = (
        s * q.w,
        lfd_robot::nalgebra::Vector3::new(s * q.i, s * q.j, s * q.k),
    );
    let vx = Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0);
    let m = (Matrix3::identity() * w - vx) * 0.5 * rt.matrix();
    let mut out = Matrix6xX::zeros(jac.ncols());
    let r = rt.matrix();
    for c in 0..jac.ncols() {
        let lin = r * jac.fixed_view::<3, 1>(0, c);
        let ang = m * jac.fixed_view::<3, 1>(3, c);
        out.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
        out.fixed_view_mut::<3, 1>(3, c).copy_from(&ang);
    }
    out
}

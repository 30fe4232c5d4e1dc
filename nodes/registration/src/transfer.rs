//! Trajectory transfer through a fitted map (paper §3.2 step 2, eq. 3–4 and 6).

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::error::{RegistrationError, Result};
use crate::tps::Tps;

/// orth(M): the proper rotation nearest to M (SVD, with the direction of the smallest
/// singular value flipped when det(UVᵀ) < 0) — shared with `lfd_cloud`'s ground-truth warps.
pub use lfd_cloud::poses::orthonormalize;

/// Transfers one pose: p → f(p) (eq. 3), R → orth(J_f(p) R) (eq. 4).
///
/// # Errors
/// A non-finite pose, or a map whose Jacobian at p is not finite or is singular.
pub fn transfer_pose(f: &Tps, pose: &Isometry3<f64>, index: usize) -> Result<Isometry3<f64>> {
    let p = pose.translation.vector;
    let q = pose.rotation;
    if !p.iter().all(|v| v.is_finite()) || !q.coords.iter().all(|v| v.is_finite()) {
        return Err(RegistrationError::InvalidPose {
            index,
            reason: "position or orientation is not finite".into(),
        });
    }
    let x = [p.x, p.y, p.z];
    let fp = f.apply(&x);
    let j = f.jacobian(&x);
    let m = j * q.to_rotation_matrix().matrix();
    if !m.iter().all(|v| v.is_finite()) || m.determinant().abs() < 1e-300 {
        return Err(RegistrationError::InvalidPose {
            index,
            reason: "the map's Jacobian at this position is singular or not finite".into(),
        });
    }
    let rot = UnitQuaternion::from_rotation_matrix(&orthonormalize(&m));
    Ok(Isometry3::from_parts(
        Translation3::new(fp[0], fp[1], fp[2]),
        rot,
    ))
}

/// Transfers a whole trajectory of poses through `f` in one call.
///
/// If `f` is a rigid transform T_f this is exactly left-multiplication T_t → T_f T_t (eq. 6).
///
/// # Example
/// ```
/// use nalgebra::{Isometry3, Matrix3, Vector3};
/// let f = lfd_registration::Tps::affine(Matrix3::identity(), Vector3::new(0.1, 0.0, 0.0));
/// let out = lfd_registration::transfer_poses(&f, &[Isometry3::identity()]).unwrap();
/// assert!((out[0].translation.vector.x - 0.1).abs() < 1e-15);
/// ```
pub fn transfer_poses(f: &Tps, poses: &[Isometry3<f64>]) -> Result<Vec<Isometry3<f64>>> {
    f.validate()?;
    poses
        .iter()
        .enumerate()
        .map(|(i, p)| transfer_pose(f, p, i))
        .collect()
}

//! geometry_msgs poses and transforms ⇄ nalgebra isometries, with the checks incoming
//! messages need (finite numbers, unit quaternions).

use lfd_msgs::geometry_msgs::{Point, Pose, Quaternion, Transform, Vector3};
use nalgebra::{Isometry3, Quaternion as NQuat, Translation3, UnitQuaternion};

/// How far from 1 a quaternion's norm may be before it is rejected.
pub const UNIT_TOLERANCE: f64 = 1e-3;

fn iso(t: [f64; 3], q: &Quaternion) -> Result<Isometry3<f64>, String> {
    if !t.iter().all(|v| v.is_finite()) {
        return Err(format!("position {t:?} is not finite"));
    }
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !n.is_finite() || (n - 1.0).abs() > UNIT_TOLERANCE {
        return Err(format!("orientation is not a unit quaternion (norm {n})"));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(NQuat::new(q.w, q.x, q.y, q.z)),
    ))
}

/// A pose message as an isometry.
///
/// # Errors
/// A non-finite position, or a quaternion whose norm is not 1 (± [`UNIT_TOLERANCE`]).
///
/// # Example
/// ```
/// use lfd_msgs::geometry_msgs::Pose;
/// let mut p = Pose::default();
/// p.orientation.w = 1.0;
/// assert!(lfd_ros::convert::pose_to_iso(&p).is_ok());
/// p.orientation.w = 2.0;
/// assert!(lfd_ros::convert::pose_to_iso(&p).unwrap_err().contains("unit quaternion"));
/// ```
pub fn pose_to_iso(p: &Pose) -> Result<Isometry3<f64>, String> {
    iso([p.position.x, p.position.y, p.position.z], &p.orientation)
}

/// A transform message as an isometry.
///
/// # Errors
/// As [`pose_to_iso`].
pub fn transform_to_iso(t: &Transform) -> Result<Isometry3<f64>, String> {
    iso(
        [t.translation.x, t.translation.y, t.translation.z],
        &t.rotation,
    )
}

fn quat(t: &Isometry3<f64>) -> Quaternion {
    let q = t.rotation.quaternion();
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// An isometry as a pose message.
pub fn iso_to_pose(t: &Isometry3<f64>) -> Pose {
    Pose {
        position: Point {
            x: t.translation.x,
            y: t.translation.y,
            z: t.translation.z,
        },
        orientation: quat(t),
    }
}

/// An isometry as a transform message.
pub fn iso_to_transform(t: &Isometry3<f64>) -> Transform {
    Transform {
        translation: Vector3 {
            x: t.translation.x,
            y: t.translation.y,
            z: t.translation.z,
        },
        rotation: quat(t),
    }
}

//! Gripper pose trajectories as CSV files, and moving poses through a warp (paper eq. 3–4).
//!
//! The file has the header line `x,y,z,qx,qy,qz,qw` and one pose per line: the position in
//! metres and the orientation as a unit quaternion (vector part first, scalar last, as ROS
//! writes `geometry_msgs/Quaternion`). Reading rejects a wrong header, a wrong column count,
//! unparsable or non-finite numbers and quaternions whose norm differs from 1 by more than
//! [`QUATERNION_NORM_TOLERANCE`]; other quaternions are normalized. Empty lines at the end
//! are allowed, empty lines between poses are not. Writing is atomic, with 9 decimals.
//!
//! ```
//! use lfd_cloud::poses::{read_poses_csv_from, write_poses_csv_to};
//! use nalgebra::{Isometry3, Vector3};
//!
//! let pose = Isometry3::new(Vector3::new(0.6, -0.1, 0.8), Vector3::new(0.0, 0.0, 0.5));
//! let mut text = Vec::new();
//! write_poses_csv_to(&mut text, &[pose])?;
//! assert!(text.starts_with(b"x,y,z,qx,qy,qz,qw\n0.600000000,-0.100000000,0.800000000,"));
//! let back = read_poses_csv_from(text.as_slice())?;
//! assert!((back[0].rotation.angle() - 0.5).abs() < 1e-8);
//! # Ok::<(), lfd_cloud::CloudError>(())
//! ```

use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion};

use crate::atomic::{write_all, write_atomically};
use crate::CloudError;

/// The exact header line of a pose CSV file.
pub const POSE_CSV_HEADER: &str = "x,y,z,qx,qy,qz,qw";

/// Largest accepted `|‖q‖ − 1|` of a quaternion read from a file.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

const COLUMNS: [&str; 7] = ["x", "y", "z", "qx", "qy", "qz", "qw"];

fn csv_err(line: usize, message: impl Into<String>) -> CloudError {
    CloudError::PoseCsv {
        path: None,
        line,
        message: message.into(),
    }
}

/// Reads a pose CSV file.
///
/// # Errors
///
/// [`CloudError::Io`] if the file cannot be read; [`CloudError::PoseCsv`] naming the path and
/// line for any malformed content (see the [module documentation](self)).
pub fn read_poses_csv(path: impl AsRef<Path>) -> Result<Vec<Isometry3<f64>>, CloudError> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| CloudError::io(Some(path), e))?;
    read_poses_csv_from(file).map_err(|e| e.with_path(path))
}

/// Reads pose CSV text from `reader`.
///
/// # Errors
///
/// As for [`read_poses_csv`], with no path in the errors.
pub fn read_poses_csv_from<R: Read>(mut reader: R) -> Result<Vec<Isometry3<f64>>, CloudError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| CloudError::io(None, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        csv_err(line, "the line is not valid UTF-8 text")
    })?;
    parse(&text)
}

fn parse(text: &str) -> Result<Vec<Isometry3<f64>>, CloudError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    let header = lines.next().map_or("", |(_, l)| l);
    let header = header.strip_prefix('\u{feff}').unwrap_or(header);
    if header != POSE_CSV_HEADER {
        return Err(csv_err(
            1,
            format!("expected the header '{POSE_CSV_HEADER}', found '{header}'"),
        ));
    }
    let mut poses = Vec::new();
    let mut blank_at = None;
    for (line, row) in lines {
        if row.is_empty() {
            blank_at.get_or_insert(line);
            continue;
        }
        if let Some(blank) = blank_at {
            return Err(csv_err(
                blank,
                "empty line between poses (only trailing empty lines are allowed)",
            ));
        }
        poses.push(parse_row(line, row)?);
    }
    Ok(poses)
}

fn parse_row(line: usize, row: &str) -> Result<Isometry3<f64>, CloudError> {
    let cells: Vec<&str> = row.split(',').map(str::trim).collect();
    if cells.len() != COLUMNS.len() {
        return Err(csv_err(
            line,
            format!(
                "expected {} columns ({POSE_CSV_HEADER}), found {}",
                COLUMNS.len(),
                cells.len()
            ),
        ));
    }
    let mut v = [0.0; 7];
    for ((slot, cell), name) in v.iter_mut().zip(&cells).zip(COLUMNS) {
        let value: f64 = cell.parse().map_err(|_| {
            csv_err(
                line,
                format!("column {name}: cannot parse '{cell}' as a number"),
            )
        })?;
        if !value.is_finite() {
            return Err(csv_err(
                line,
                format!("column {name}: value '{cell}' is not finite"),
            ));
        }
        *slot = value;
    }
    let [x, y, z, qx, qy, qz, qw] = v;
    let q = Quaternion::new(qw, qx, qy, qz);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(csv_err(
            line,
            format!(
                "quaternion (qx, qy, qz, qw) = ({qx}, {qy}, {qz}, {qw}) has norm {norm}, not 1 \
                 (tolerance {QUATERNION_NORM_TOLERANCE})"
            ),
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::new_normalize(q),
    ))
}

/// Writes `poses` to `path` atomically (temporary file, sync, rename).
///
/// # Errors
///
/// [`CloudError::PoseCsv`] if a pose has a non-finite value (it could not be read back);
/// [`CloudError::Io`] naming `path` if writing fails, in which case `path` is unchanged.
pub fn write_poses_csv(path: impl AsRef<Path>, poses: &[Isometry3<f64>]) -> Result<(), CloudError> {
    write_atomically(path.as_ref(), |w| write_poses_csv_to(w, poses))
}

/// Writes `poses` as pose CSV text to `writer`, 9 decimals per value.
///
/// # Errors
///
/// As for [`write_poses_csv`], with no path in the errors.
pub fn write_poses_csv_to<W: Write>(
    mut writer: W,
    poses: &[Isometry3<f64>],
) -> Result<(), CloudError> {
    let mut text = String::with_capacity(16 + poses.len() * 96);
    text.push_str(POSE_CSV_HEADER);
    text.push('\n');
    for (i, pose) in poses.iter().enumerate() {
        let t = &pose.translation.vector;
        let q = &pose.rotation;
        let values = [t.x, t.y, t.z, q.i, q.j, q.k, q.w];
        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
            return Err(csv_err(
                i + 2,
                format!(
                    "pose {i} has a non-finite {} ({}); refusing to write it",
                    COLUMNS[bad], values[bad]
                ),
            ));
        }
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                text.push(',');
            }
            let _ = write!(text, "{v:.9}");
        }
        text.push('\n');
    }
    write_all(&mut writer, text.as_bytes())?;
    writer.flush().map_err(|e| CloudError::io(None, e))
}

/// The rotation nearest to `m` (in the Frobenius norm): `U·Vᵀ` from the SVD `m = U·Σ·Vᵀ`, with
/// the sign of the least significant direction flipped when needed so the result is a proper
/// rotation (det +1). This is `orth(·)` of the paper's eq. 4.
///
/// A degenerate `m` (rank below 2, or non-finite) gives an arbitrary but valid rotation.
///
/// ```
/// use lfd_cloud::poses::orthonormalize;
/// use nalgebra::Matrix3;
///
/// let r = orthonormalize(&Matrix3::new(2.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.5));
/// assert!((r.matrix() - Matrix3::identity()).norm() < 1e-12);
/// ```
pub fn orthonormalize(m: &Matrix3<f64>) -> Rotation3<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return Rotation3::identity();
    }
    let svd = m.svd(true, true);
    let (Some(mut u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Rotation3::from_matrix(m);
    };
    if (u * v_t).determinant() < 0.0 {
        // Flip the direction of the smallest singular value.
        let smallest = svd.singular_values.imin();
        u.column_mut(smallest).neg_mut();
    }
    Rotation3::from_matrix_unchecked(u * v_t)
}

/// Moves one pose through a map `f` (paper eq. 3–4): the position becomes `f(p)` (given as
/// `position`), the orientation `orth(J_f(p)·R)` (with `jacobian` = `J_f(p)`).
pub fn transfer_pose(
    pose: &Isometry3<f64>,
    position: [f64; 3],
    jacobian: &Matrix3<f64>,
) -> Isometry3<f64> {
    let r = pose.rotation.to_rotation_matrix();
    let rotation = orthonormalize(&(jacobian * r.matrix()));
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn orthonormalize_gives_proper_rotations() {
        // A reflection is turned into the nearest proper rotation.
        let reflect = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
        let r = orthonormalize(&reflect);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        let r0 = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.7);
        let r = orthonormalize(&(r0.matrix() * 1.5));
        assert!((r.matrix() - r0.matrix()).norm() < 1e-12);
        let r = orthonormalize(&Matrix3::zeros());
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-9);
        let r = orthonormalize(&Matrix3::from_element(f64::NAN));
        assert_eq!(r, Rotation3::identity());
    }

    #[test]
    fn transfer_through_a_rigid_map_is_left_multiplication() {
        let rigid = Isometry3::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.1, -0.2, 0.3));
        let pose = Isometry3::new(Vector3::new(0.5, 0.0, 0.8), Vector3::new(0.0, 1.0, 0.0));
        let p = rigid * nalgebra::Point3::from(pose.translation.vector);
        let moved = transfer_pose(
            &pose,
            [p.x, p.y, p.z],
            rigid.rotation.to_rotation_matrix().matrix(),
        );
        let expected = rigid * pose;
        assert!((moved.to_homogeneous() - expected.to_homogeneous()).norm() < 1e-12);
    }
}

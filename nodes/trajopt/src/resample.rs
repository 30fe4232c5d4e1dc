//! Resampling of a joint trajectory to joint-space steps of at most 0.1 rad (every given
//! point kept, unlike rapprentice's `unif_resample`), interpolation of configurations and poses at
//! fractional indices, and unwrapping of continuous joints.

use lfd_robot::nalgebra::{Isometry3, Translation3};

use crate::TrajoptError;

/// Fractional indices into `traj` at most `max_step` apart in joint-space arc length
/// (Euclidean norm over the joints): every given point is kept, and a step longer than
/// `max_step` is cut into equal parts.
///
/// Keeping the given points keeps the demonstration's corners and pauses: where one arm stops
/// and the other starts (a corner in the joint space of both arms) or everything stands
/// still while a gripper closes, samples placed uniformly along the path (rapprentice's
/// `unif_resample`) would cut the corner — both arms moving at once — and spread the pause
/// over the motion around it, which on the simulated knot was enough to drag the rope's end
/// into the strand it should pass under.
///
/// # Arguments
/// * `traj` - the trajectory, one row per step (all rows the same length).
/// * `max_step` - the largest joint-space distance between consecutive samples (> 0).
/// * `max_samples` - the most samples allowed: a step of 1e9 rad (a continuous joint far
///   out) would otherwise be cut into more samples than memory holds.
///
/// # Returns
/// The sample positions (`0.0` … `traj.len() − 1`, every integer among them); `[0.0]` for a
/// single point.
///
/// # Errors
/// [`TrajoptError::EmptyTrajectory`], [`TrajoptError::BadOption`] for `max_step ≤ 0`,
/// [`TrajoptError::TooLarge`] for more than `max_samples` samples (counted before any is made).
///
/// # Example
/// ```
/// let traj = vec![vec![0.0], vec![1.0], vec![1.1]];
/// let s = lfd_trajopt::resample::arc_length_samples(&traj, 0.25, 100).unwrap();
/// assert_eq!(s, vec![0.0, 0.25, 0.5, 0.75, 1.0, 2.0]);
/// assert!(lfd_trajopt::resample::arc_length_samples(&traj, 0.25, 5).is_err());
/// ```
pub fn arc_length_samples(
    traj: &[Vec<f64>],
    max_step: f64,
    max_samples: usize,
) -> Result<Vec<f64>, TrajoptError> {
    if traj.is_empty() {
        return Err(TrajoptError::EmptyTrajectory);
    }
    if !(max_step.is_finite() && max_step > 0.0) {
        return Err(TrajoptError::BadOption {
            name: "resample_max_step".into(),
            message: format!("{max_step} must be > 0"),
        });
    }
    let parts_w: Vec<f64> = traj
        .windows(2)
        .map(|w| {
            let d: f64 = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| (b - a).powi(2))
                .sum::<f64>()
                .sqrt();
            ((d / max_step) - 1e-9).ceil().max(1.0)
        })
        .collect();
    // Counted in f64 first: an astronomically long step is refused, not cast. (A NaN step
    // counts as one part; `plan` refuses non-finite joint values before resampling.)
    let total = 1.0 + parts_w.iter().sum::<f64>();
    if total.is_nan() || total > max_samples as f64 {
        return Err(TrajoptError::TooLarge {
            what: format!("samples of the initial trajectory resampled at {max_step} rad steps"),
            got: if total.is_finite() {
                total as usize
            } else {
                usize::MAX
            },
            limit: max_samples,
            param: "max_waypoints",
        });
    }
    let mut out = Vec::with_capacity(total as usize);
    out.push(0.0);
    for (i, parts) in parts_w.iter().enumerate() {
        let parts = *parts as usize;
        for k in 1..parts {
            out.push(i as f64 + k as f64 / parts as f64);
        }
        out.push((i + 1) as f64);
    }
    Ok(out)
}

fn split(index: f64, len: usize) -> (usize, usize, f64) {
    let i = index.floor().clamp(0.0, (len - 1) as f64) as usize;
    let j = (i + 1).min(len - 1);
    (i, j, (index - i as f64).clamp(0.0, 1.0))
}

/// Linear interpolation of rows at a fractional index.
pub fn interp_row(rows: &[Vec<f64>], index: f64) -> Vec<f64> {
    if rows.is_empty() {
        return Vec::new();
    }
    let (i, j, f) = split(index, rows.len());
    rows[i]
        .iter()
        .zip(&rows[j])
        .map(|(a, b)| a + (b - a) * f)
        .collect()
}

/// Linear interpolation of a scalar sequence at a fractional index.
pub fn interp_scalar(values: &[f64], index: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let (i, j, f) = split(index, values.len());
    values[i] + (values[j] - values[i]) * f
}

/// Pose interpolation at a fractional index: translations linearly, rotations by slerp.
pub fn interp_pose(poses: &[Isometry3<f64>], index: f64) -> Isometry3<f64> {
    if poses.is_empty() {
        return Isometry3::identity();
    }
    let (i, j, f) = split(index, poses.len());
    let (a, b) = (&poses[i], &poses[j]);
    let t = a.translation.vector.lerp(&b.translation.vector, f);
    let r = a
        .rotation
        .try_slerp(&b.rotation, f, 1e-12)
        .unwrap_or(a.rotation);
    Isometry3::from_parts(Translation3::from(t), r)
}

/// Unwraps the columns flagged `continuous` so that consecutive values differ by at most π
/// (and the first value is within π of `reference`, when given).
///
/// # Example
/// ```
/// let mut rows = vec![vec![3.0], vec![-3.0]];
/// lfd_trajopt::resample::unwrap_continuous(&mut rows, &[true], None);
/// assert!((rows[1][0] - (2.0 * std::f64::consts::PI - 3.0)).abs() < 1e-12);
/// ```
pub fn unwrap_continuous(rows: &mut [Vec<f64>], continuous: &[bool], reference: Option<&[f64]>) {
    use std::f64::consts::{PI, TAU};
    let wrap_near = |v: f64, near: f64| v - TAU * ((v - near + PI) / TAU).floor();
    for (j, &c) in continuous.iter().enumerate() {
        if !c {
            continue;
        }
        let mut prev = reference.and_then(|r| r.get(j).copied());
        for row in rows.iter_mut() {
            if let Some(v) = row.get_mut(j) {
                if let Some(p) = prev {
                    *v = wrap_near(*v, p);
                }
                prev = Some(*v);
            }
        }
    }
}

//! Retiming of an optimized trajectory so that no joint exceeds its URDF velocity limit.

use crate::TrajoptError;

/// Times for the points of `theta`: each segment lasts at least `min_dt[i]` (e.g. the
/// demonstration's timing) and at least `max_j |Δθ_j| / (scale · v_max_j)`.
///
/// # Arguments
/// * `theta` - the trajectory, one row per point.
/// * `v_max` - the velocity limit of every column (rad/s, m/s; `inf` for none).
/// * `min_dt` - the shortest duration of each segment (`theta.len() − 1` entries, or empty).
/// * `scale` - the fraction of the limits to use, in (0, 1].
///
/// # Returns
/// `time_from_start` of every point, starting at 0.
///
/// # Errors
/// [`TrajoptError::BadOption`] for a scale outside (0, 1] or a non-positive limit;
/// [`TrajoptError::CountMismatch`] for inconsistent lengths.
///
/// # Example
/// ```
/// let t = lfd_trajopt::retime::retime(&[vec![0.0], vec![1.0]], &[2.0], &[], 1.0).unwrap();
/// assert_eq!(t, vec![0.0, 0.5]);
/// ```
pub fn retime(
    theta: &[Vec<f64>],
    v_max: &[f64],
    min_dt: &[f64],
    scale: f64,
) -> Result<Vec<f64>, TrajoptError> {
    if !(scale > 0.0 && scale <= 1.0) {
        return Err(TrajoptError::BadOption {
            name: "velocity_scale".into(),
            message: format!("{scale} must be in (0, 1]"),
        });
    }
    if let Some(v) = v_max.iter().find(|v| v.is_nan() || **v <= 0.0) {
        return Err(TrajoptError::BadOption {
            name: "velocity limit".into(),
            message: format!("{v} must be > 0"),
        });
    }
    if !min_dt.is_empty() && min_dt.len() + 1 != theta.len() {
        return Err(TrajoptError::CountMismatch {
            what: "segment durations".into(),
            expected: theta.len().saturating_sub(1),
            got: min_dt.len(),
        });
    }
    let mut times = Vec::with_capacity(theta.len());
    let mut t = 0.0;
    for (i, row) in theta.iter().enumerate() {
        if i > 0 {
            let prev = &theta[i - 1];
            if row.len() != v_max.len() || prev.len() != v_max.len() {
                return Err(TrajoptError::CountMismatch {
                    what: format!("values of point {i}"),
                    expected: v_max.len(),
                    got: row.len(),
                });
            }
            let need = row
                .iter()
                .zip(prev)
                .zip(v_max)
                .map(|((a, b), v)| (a - b).abs() / (scale * v))
                .fold(0.0, f64::max);
            let floor = min_dt
                .get(i - 1)
                .copied()
                .filter(|d| d.is_finite())
                .unwrap_or(0.0);
            t += need.max(floor);
        }
        times.push(t);
    }
    Ok(times)
}

/// Joint velocities at the points by finite differences (central inside, zero at the
/// ends); with times from [`retime`] they respect the limits, being averages of segment
/// velocities that do.
pub fn velocities(theta: &[Vec<f64>], times: &[f64]) -> Vec<Vec<f64>> {
    let n = theta.len();
    (0..n)
        .map(|i| {
            if i == 0 || i + 1 >= n {
                return vec![0.0; theta[i].len()];
            }
            let dt = times[i + 1] - times[i - 1];
            theta[i]
                .iter()
                .enumerate()
                .map(|(j, _)| {
                    if dt > 0.0 {
                        (theta[i + 1][j] - theta[i - 1][j]) / dt
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect()
}

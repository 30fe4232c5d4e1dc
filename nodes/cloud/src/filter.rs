//! Point cloud filters shared by the nodes.

use std::collections::HashMap;

use crate::error::CloudError;

/// Voxel-grid downsampling: the centroid of the points in each occupied cube of side `voxel`
/// (PCL's `VoxelGrid`). Output order is deterministic (voxels sorted by their integer index).
///
/// # Arguments
/// * `points` — finite points (non-finite ones are skipped).
/// * `voxel` — edge length in metres, finite and > 0.
///
/// # Example
/// ```
/// let pts = [[0.001, 0.0, 0.0], [0.003, 0.0, 0.0], [0.5, 0.0, 0.0]];
/// let out = lfd_cloud::voxel_downsample(&pts, 0.01).unwrap();
/// assert_eq!(out.len(), 2);
/// assert!((out[0][0] - 0.002).abs() < 1e-12);
/// ```
pub fn voxel_downsample(points: &[[f64; 3]], voxel: f64) -> Result<Vec<[f64; 3]>, CloudError> {
    if !(voxel.is_finite() && voxel > 0.0) {
        return Err(CloudError::Parameter {
            name: "voxel",
            value: voxel.to_string(),
            reason: "must be finite and > 0",
        });
    }
    // Cell indices must fit an i64 exactly, or distinct cells saturate into one (at a voxel
    // of 1e-20 m, half of a cloud's points were merged).
    const MAX_INDEX: f64 = (1u64 << 52) as f64;
    if points
        .iter()
        .flatten()
        .any(|c| c.is_finite() && (c / voxel).abs() >= MAX_INDEX)
    {
        return Err(CloudError::Parameter {
            name: "voxel",
            value: voxel.to_string(),
            reason: "is too fine for the cloud's coordinates: a cell index would exceed 2^52",
        });
    }
    let mut cells: HashMap<[i64; 3], ([f64; 3], usize)> = HashMap::new();
    for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
        let key = p.map(|c| (c / voxel).floor() as i64);
        let e = cells.entry(key).or_insert(([0.0; 3], 0));
        for (acc, c) in e.0.iter_mut().zip(p) {
            *acc += c;
        }
        e.1 += 1;
    }
    let mut cells: Vec<_> = cells.into_iter().collect();
    cells.sort_unstable_by_key(|(k, _)| *k);
    Ok(cells
        .into_iter()
        .map(|(_, (s, n))| s.map(|v| v / n as f64))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxel_centroids_and_errors() {
        let pts: Vec<[f64; 3]> = (0..100).map(|i| [i as f64 * 0.001, 0.0, 0.0]).collect();
        let out = voxel_downsample(&pts, 0.01).unwrap();
        assert_eq!(out.len(), 10);
        assert!((out[3][0] - 0.0345).abs() < 1e-12, "{:?}", out[3]);
        let with_nan = [[f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0]];
        assert_eq!(voxel_downsample(&with_nan, 0.1).unwrap().len(), 1);
        let e = voxel_downsample(&pts, 0.0).unwrap_err().to_string();
        assert!(e.contains("invalid parameter voxel = 0"), "{e}");
        assert!(voxel_downsample(&pts, f64::NAN).is_err());
        // A grid so fine that the cell indices overflow is refused, not merged into one cell.
        let e = voxel_downsample(&pts, 1e-20).unwrap_err().to_string();
        assert!(
            e.contains("voxel = 0.00000000000000000001") && e.contains("too fine"),
            "{e}"
        );
        assert_eq!(voxel_downsample(&pts, 1e-9).unwrap().len(), 100);
    }
}

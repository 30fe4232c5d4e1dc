//! The rope extraction pipeline: base frame → workspace crop → colour filter → voxel grid →
//! isolated points → clusters.

use std::fmt;

use lfd_msgs::point_cloud2::Layout;
use lfd_msgs::sensor_msgs::PointCloud2;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::clusters::euclidean_clusters;
use crate::error::{PerceptionError, Result};
use crate::outliers::remove_isolated;
use crate::params::PerceptionParams;

/// How many points survived each stage (so "no rope" can say where they were lost).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FilterStats {
    /// Points in the input cloud, NaN ones included.
    pub input: usize,
    /// Points with finite coordinates.
    pub finite: usize,
    /// Finite points inside the workspace box.
    pub in_workspace: usize,
    /// Of those, the points of rope colour.
    pub colour: usize,
    /// Points after the voxel grid.
    pub downsampled: usize,
    /// Points after the isolated-point filter.
    pub not_isolated: usize,
    /// Clusters found.
    pub clusters: usize,
    /// Clusters kept.
    pub clusters_kept: usize,
    /// Points in the output.
    pub output: usize,
}

impl fmt::Display for FilterStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "of {} points, {} finite, {} in the workspace box, {} of rope colour, {} after the voxel grid, {} not isolated, {} in {} of {} clusters kept",
            self.input,
            self.finite,
            self.in_workspace,
            self.colour,
            self.downsampled,
            self.not_isolated,
            self.output,
            self.clusters_kept,
            self.clusters
        )
    }
}

/// The rope seen in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RopeCloud {
    /// Rope points in the robot base frame (the frame of `base_from_sensor`'s output), metres.
    pub points: Vec<[f64; 3]>,
    /// What each stage kept.
    pub stats: FilterStats,
}

/// Extracts the rope from an RGB-D cloud (paper §5: colour filtering of a red or white rope
/// on a green table).
///
/// # Arguments
/// * `cloud` — XYZRGB, organized or not, NaN points allowed, any float layout.
/// * `base_from_sensor` — T_base_sensor: maps the cloud's frame into the robot base frame.
/// * `params` — the filters.
///
/// # Returns
/// The rope points in the base frame and the per-stage counts.
///
/// # Errors
/// Invalid parameters, an unreadable layout, a cloud without colour, or
/// [`PerceptionError::NoRope`] when no point survives (the counts say which stage lost them).
pub fn extract_rope(
    cloud: &PointCloud2,
    base_from_sensor: &Isometry3<f64>,
    params: &PerceptionParams,
) -> Result<RopeCloud> {
    params.validate()?;
    let layout = Layout::of(cloud).map_err(|e| PerceptionError::BadCloud(e.0))?;
    if !layout.has_rgb() {
        let names: Vec<&str> = cloud.fields.iter().map(|f| f.name.as_str()).collect();
        return Err(PerceptionError::NoColour(names.join(", ")));
    }
    let r = base_from_sensor.rotation.to_rotation_matrix();
    let m = r.matrix();
    let t = base_from_sensor.translation.vector;
    let (lo, hi) = (params.workspace_min, params.workspace_max);
    let mut stats = FilterStats {
        input: layout.len(),
        ..Default::default()
    };
    let mut kept = Vec::new();
    layout.for_each(&cloud.data, |p, rgb| {
        if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
            return;
        }
        stats.finite += 1;
        let q = [
            m[(0, 0)] * p[0] + m[(0, 1)] * p[1] + m[(0, 2)] * p[2] + t[0],
            m[(1, 0)] * p[0] + m[(1, 1)] * p[1] + m[(1, 2)] * p[2] + t[1],
            m[(2, 0)] * p[0] + m[(2, 1)] * p[1] + m[(2, 2)] * p[2] + t[2],
        ];
        if q[0] < lo[0]
            || q[0] > hi[0]
            || q[1] < lo[1]
            || q[1] > hi[1]
            || q[2] < lo[2]
            || q[2] > hi[2]
        {
            return;
        }
        stats.in_workspace += 1;
        if params.colours.iter().any(|c| c.contains(rgb)) {
            kept.push(q);
        }
    });
    stats.colour = kept.len();
    let down = if params.voxel > 0.0 {
        lfd_cloud::voxel_downsample(&kept, params.voxel).map_err(|e| {
            PerceptionError::Parameter {
                name: "voxel",
                value: params.voxel.to_string(),
                reason: e.to_string(),
            }
        })?
    } else {
        kept
    };
    stats.downsampled = down.len();
    let alone = remove_isolated(&down, params.outlier_radius, params.outlier_min_neighbors);
    stats.not_isolated = alone.len();
    let clusters = euclidean_clusters(&alone, params.cluster_tolerance);
    stats.clusters = clusters.len();
    let mut keep: Vec<&Vec<usize>> = clusters
        .iter()
        .filter(|c| c.len() >= params.min_cluster_points)
        .collect();
    if params.max_clusters > 0 {
        keep.truncate(params.max_clusters);
    }
    stats.clusters_kept = keep.len();
    let mut idx: Vec<usize> = keep.into_iter().flatten().copied().collect();
    idx.sort_unstable();
    let points: Vec<[f64; 3]> = idx.into_iter().map(|i| alone[i]).collect();
    stats.output = points.len();
    if points.is_empty() {
        return Err(PerceptionError::NoRope(stats));
    }
    Ok(RopeCloud { points, stats })
}

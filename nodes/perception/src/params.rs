//! What perception keeps and drops: the workspace box, the colour filter and the clean-up
//! filters, with the defaults a PR2 at a table needs.

use serde::{Deserialize, Serialize};

use crate::colour::HsvRange;
use crate::error::{PerceptionError, Result};

/// The filter settings of [`crate::extract_rope`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PerceptionParams {
    /// Lower corner of the workspace box (the table top), robot base frame, metres.
    pub workspace_min: [f64; 3],
    /// Upper corner of the workspace box, robot base frame, metres.
    pub workspace_max: [f64; 3],
    /// The colours that are rope. A point is rope if it falls in any of the ranges.
    pub colours: Vec<HsvRange>,
    /// Voxel-grid edge length, metres (0 = no downsampling).
    pub voxel: f64,
    /// Radius of the isolated-point filter, metres (0 = off).
    pub outlier_radius: f64,
    /// A point is kept only if at least this many other points lie within `outlier_radius`.
    pub outlier_min_neighbors: usize,
    /// Points closer than this belong to the same cluster, metres.
    pub cluster_tolerance: f64,
    /// Clusters with fewer points than this are dropped (1 = keep all).
    pub min_cluster_points: usize,
    /// Keep only the largest this-many clusters (0 = keep every cluster).
    pub max_clusters: usize,
}

impl Default for PerceptionParams {
    fn default() -> Self {
        Self::red_rope()
    }
}

impl PerceptionParams {
    /// A red rope on a green table (paper §5), in front of a PR2: the box x 0.2–1.3 m,
    /// y ±0.8 m, z 0.5–1.2 m of `base_footprint`.
    ///
    /// Voxel 0.015 m, the cost setting's own grid: a 1 m rope of 12 mm diameter gives about
    /// 150–250 points, where the transfer setting is accurate (median 4.5 mm at N = 200) and
    /// fast (≈ 20 ms). The paper's code used 0.025 m.
    pub fn red_rope() -> Self {
        Self {
            workspace_min: [0.2, -0.8, 0.5],
            workspace_max: [1.3, 0.8, 1.2],
            colours: vec![HsvRange::red()],
            voxel: 0.015,
            outlier_radius: 0.025,
            outlier_min_neighbors: 2,
            cluster_tolerance: 0.04,
            min_cluster_points: 4,
            max_clusters: 0,
        }
    }

    /// A white rope on a green table: as [`Self::red_rope`] with the white colour range.
    pub fn white_rope() -> Self {
        Self {
            colours: vec![HsvRange::white()],
            ..Self::red_rope()
        }
    }

    /// The preset called `name`: `"red"` or `"white"`.
    ///
    /// # Errors
    /// Any other name.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "red" => Ok(Self::red_rope()),
            "white" => Ok(Self::white_rope()),
            _ => Err(PerceptionError::Parameter {
                name: "colour_preset",
                value: name.to_string(),
                reason: "must be \"red\" or \"white\" (or \"custom\" with explicit HSV ranges)"
                    .into(),
            }),
        }
    }

    /// Checks every setting; the error names the first bad one.
    ///
    /// # Errors
    /// A non-finite or inverted box, no colour ranges, a bad range, a negative or
    /// non-finite length.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, value: String, reason: &str| {
            Err(PerceptionError::Parameter {
                name,
                value,
                reason: reason.to_string(),
            })
        };
        for k in 0..3 {
            let (lo, hi) = (self.workspace_min[k], self.workspace_max[k]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(
                    "workspace_min/workspace_max",
                    format!("{:?}/{:?}", self.workspace_min, self.workspace_max),
                    "each lower bound must be finite and below its upper bound",
                );
            }
        }
        if self.colours.is_empty() {
            return bad("colours", "[]".into(), "at least one HSV range is needed");
        }
        for c in &self.colours {
            c.validate()?;
        }
        for (name, v) in [
            ("voxel", self.voxel),
            ("outlier_radius", self.outlier_radius),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v.to_string(), "must be finite and >= 0");
            }
        }
        if !(self.cluster_tolerance.is_finite() && self.cluster_tolerance > 0.0) {
            return bad(
                "cluster_tolerance",
                self.cluster_tolerance.to_string(),
                "must be finite and > 0",
            );
        }
        if self.min_cluster_points == 0 {
            return bad("min_cluster_points", "0".into(), "must be >= 1");
        }
        Ok(())
    }
}

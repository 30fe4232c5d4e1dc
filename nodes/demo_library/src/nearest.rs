//! The nearest stored segment for a scene (paper §4, eq. 12): the registration cost of the
//! scene against every segment's look cloud, each segment prepared once (its TPS basis) and
//! cached until it is deleted, all segments in parallel.
//!
//! For large libraries a cheap prefilter ranks the segments first by a shape descriptor (the
//! look cloud normalized for translation, rotation and scale, [`descriptor`], compared by a
//! truncated chamfer distance, [`chamfer`]) and registers only the best `prefilter` of them.

use std::collections::HashMap;
use std::sync::Arc;

use lfd_registration::rope::{rope_shape, shapes_disagree, RopeShape};
use lfd_registration::{register_prepared, PreparedCloud, RegistrationCost, RpmParams};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::error::{DemoError, Result};
use crate::segment::SegmentKey;
use crate::store::{IndexRow, Library};

/// Version of [`descriptor`]: libraries store descriptors; one written with another version
/// has them recomputed when it is opened.
pub const DESCRIPTOR_VERSION: i64 = 2;

/// Edge of the descriptor's voxel grid, in whitened units (the rope's longest principal
/// axis has standard deviation 1).
pub const DESCRIPTOR_VOXEL: f64 = 0.4;

/// Squared distances above this count as this (whitened units²): occluded stretches and
/// outliers do not dominate.
pub const CHAMFER_CAP: f64 = 0.5;

/// Most prepared segments kept in memory (each holds an n×n basis).
pub const PREPARED_CACHE: usize = 4096;

/// The shape descriptor of a look cloud: the points centred on their coordinate-wise median
/// (the registration's initial translation), rotated onto their principal axes and scaled by
/// each axis's standard deviation (floored at 5 % of the largest, for flat ropes) — the
/// registration's affine part is barely regularized, so the cost is nearly affine-invariant,
/// and so is this — then voxelized at [`DESCRIPTOR_VOXEL`].
///
/// # Example
/// ```
/// let line: Vec<[f64; 3]> = (0..100).map(|i| [i as f64 * 0.01, 5.0, 0.0]).collect();
/// let d = lfd_demo_library::nearest::descriptor(&line);
/// // Along its one axis the line spans about ±1.7 standard deviations: ~9 voxels.
/// assert!(d.len() >= 7 && d.len() <= 10, "{}", d.len());
/// ```
pub fn descriptor(cloud: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let finite: Vec<[f64; 3]> = cloud
        .iter()
        .filter(|p| p.iter().all(|v| v.is_finite()))
        .copied()
        .collect();
    if finite.is_empty() {
        return Vec::new();
    }
    let mut m = [0.0; 3];
    for (k, mk) in m.iter_mut().enumerate() {
        let mut v: Vec<f64> = finite.iter().map(|p| p[k]).collect();
        v.sort_by(f64::total_cmp);
        *mk = v[v.len() / 2];
    }
    let d = |p: &[f64; 3]| Vector3::new(p[0] - m[0], p[1] - m[1], p[2] - m[2]);
    let mut cov = Matrix3::zeros();
    for p in &finite {
        let x = d(p);
        cov += x * x.transpose();
    }
    cov /= finite.len() as f64;
    let e = cov.symmetric_eigen();
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let s_max = e.eigenvalues[axes[0]].max(1e-18).sqrt();
    let white: Vec<[f64; 3]> = finite
        .iter()
        .map(|p| {
            let x = d(p);
            let mut o = [0.0; 3];
            for (j, &k) in axes.iter().enumerate() {
                let s = e.eigenvalues[k].max(0.0).sqrt().max(0.05 * s_max);
                o[j] = e.eigenvectors.column(k).dot(&x) / s;
            }
            o
        })
        .collect();
    lfd_cloud::voxel_downsample(&white, DESCRIPTOR_VOXEL).unwrap_or(white)
}

fn mean_nearest(a: &[[f64; 3]], b: &[[f64; 3]], flip: [f64; 3]) -> f64 {
    let mut s = 0.0;
    for p in a {
        let mut best = f64::INFINITY;
        for q in b {
            let d = (p[0] - flip[0] * q[0]).powi(2)
                + (p[1] - flip[1] * q[1]).powi(2)
                + (p[2] - flip[2] * q[2]).powi(2);
            best = best.min(d);
        }
        s += best.min(CHAMFER_CAP);
    }
    s / a.len().max(1) as f64
}

/// Truncated symmetric chamfer distance between two descriptors, the smallest over the sign
/// ambiguities of the principal axes (the four proper flips): mean squared nearest distance,
/// capped at [`CHAMFER_CAP`], both ways.
pub fn chamfer(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    [
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [1.0, -1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ]
    .into_iter()
    .map(|f| {
        let back = f; // the flips are their own inverses
        mean_nearest(a, b, f) + mean_nearest(b, a, back)
    })
    .fold(f64::INFINITY, f64::min)
}

/// One result of a lookup.
#[derive(Debug, Clone, PartialEq)]
pub struct Nearest {
    /// The segment.
    pub key: SegmentKey,
    /// Its registration cost against the scene (`total` ranks).
    pub cost: RegistrationCost,
    /// Whether it is a done state.
    pub is_done: bool,
    /// Whether it is a corrective segment (`is_recovery`).
    pub is_recovery: bool,
}

/// How a lookup went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LookupStats {
    /// Segments of the task in the library.
    pub candidates: usize,
    /// Segments registered against the scene (after the prefilter).
    pub registered: usize,
    /// Segments prepared for this lookup (not in the cache yet).
    pub prepared: usize,
}

/// The in-memory index of a library for nearest-segment lookups.
pub struct NearestIndex {
    params: RpmParams,
    rows: Vec<IndexRow>,
    prepared: HashMap<SegmentKey, Arc<PreparedCloud>>,
    loaded_version: Option<i64>,
    /// Each prepared segment's look's shape (one open curve, branched, or too sparse to
    /// tell), found from the same cloud as its preparation.
    shapes: HashMap<SegmentKey, RopeShape>,
    /// Rank segments whose look disagrees with the scene on being one open curve last.
    pub shape_gate: bool,
}

impl std::fmt::Debug for NearestIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NearestIndex")
            .field("segments", &self.rows.len())
            .field("prepared", &self.prepared.len())
            .finish()
    }
}

impl NearestIndex {
    /// An empty index that registers with `params` (usually [`RpmParams::cost`]).
    pub fn new(params: RpmParams) -> Self {
        Self {
            params,
            rows: Vec::new(),
            prepared: HashMap::new(),
            loaded_version: None,
            shapes: HashMap::new(),
            shape_gate: true,
        }
    }

    /// Forgets the segment list (call after this process added or deleted segments); the
    /// next lookup reloads it and drops prepared segments that are gone.
    pub fn invalidate(&mut self) {
        self.loaded_version = None;
    }

    /// Number of prepared segments cached.
    pub fn cached(&self) -> usize {
        self.prepared.len()
    }

    fn refresh(&mut self, lib: &Library) -> Result<()> {
        let v = lib.data_version()?;
        if self.loaded_version == Some(v) {
            return Ok(());
        }
        self.rows = lib.index_rows()?;
        let keys: std::collections::HashSet<&SegmentKey> =
            self.rows.iter().map(|r| &r.key).collect();
        self.prepared.retain(|k, _| keys.contains(k));
        self.shapes.retain(|k, _| keys.contains(k));
        self.loaded_version = Some(v);
        Ok(())
    }

    /// The `top_k` segments nearest to `scene` (0 = all), cheapest first (ties by key); with
    /// [`NearestIndex::shape_gate`] (the default) the segments whose look disagrees with the
    /// scene for sure on lying as one open curve (no crossing) come after the others
    /// ([`lfd_registration::rope::shapes_disagree`]).
    ///
    /// # Arguments
    /// * `lib` — the library (the index reloads itself when it changed).
    /// * `scene` — the scene cloud, robot base frame (non-finite points are dropped).
    /// * `task` — only segments of this task (`None`: all).
    /// * `prefilter` — register only the best this-many segments by descriptor (0 = all).
    ///
    /// # Errors
    /// An empty scene, a library without (matching) segments, or a registration error.
    pub fn find(
        &mut self,
        lib: &Library,
        scene: &[[f64; 3]],
        top_k: usize,
        task: Option<&str>,
        prefilter: usize,
    ) -> Result<(Vec<Nearest>, LookupStats)> {
        let scene: Vec<[f64; 3]> = scene
            .iter()
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .copied()
            .collect();
        if scene.is_empty() {
            return Err(DemoError::Invalid(
                "the scene cloud has no finite points".into(),
            ));
        }
        self.refresh(lib)?;
        let mut cand: Vec<&IndexRow> = self
            .rows
            .iter()
            .filter(|r| task.is_none_or(|t| r.task == t))
            .collect();
        let mut stats = LookupStats {
            candidates: cand.len(),
            ..Default::default()
        };
        if cand.is_empty() {
            return Err(DemoError::Invalid(match task {
                Some(t) => format!("the library has no segments of task '{t}'"),
                None => "the library has no segments".into(),
            }));
        }
        if prefilter > 0 && cand.len() > prefilter {
            let d = descriptor(&scene);
            let mut scored: Vec<(f64, &IndexRow)> = cand
                .par_iter()
                .map(|r| (chamfer(&d, &r.descriptor), *r))
                .collect();
            scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.key.cmp(&b.1.key)));
            cand = scored.into_iter().take(prefilter).map(|(_, r)| r).collect();
        }
        stats.registered = cand.len();
        let missing: Vec<SegmentKey> = cand
            .iter()
            .filter(|r| !self.prepared.contains_key(&r.key))
            .map(|r| r.key.clone())
            .collect();
        stats.prepared = missing.len();
        if !missing.is_empty() {
            let clouds = missing
                .iter()
                .map(|k| lib.look_cloud(k))
                .collect::<Result<Vec<_>>>()?;
            let params = self.params;
            let fresh = clouds
                .par_iter()
                .map(|c| PreparedCloud::for_params("demo look cloud", c, &params).map(Arc::new))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            let shapes: Vec<RopeShape> = clouds.par_iter().map(|c| rope_shape(c)).collect();
            self.shapes.extend(missing.iter().cloned().zip(shapes));
            if self.prepared.len() + fresh.len() > PREPARED_CACHE {
                let keep: std::collections::HashSet<&SegmentKey> =
                    cand.iter().map(|r| &r.key).collect();
                self.prepared.retain(|k, _| keep.contains(k));
            }
            self.prepared.extend(missing.into_iter().zip(fresh));
        }
        let s = PreparedCloud::for_params("scene cloud", &scene, &self.params)?;
        let jobs: Vec<(&IndexRow, Arc<PreparedCloud>)> = cand
            .iter()
            .filter_map(|r| self.prepared.get(&r.key).map(|p| (*r, p.clone())))
            .collect();
        let params = self.params;
        let mut out = jobs
            .par_iter()
            .map(|(r, d)| {
                register_prepared(d, &s, &params).map(|reg| Nearest {
                    key: r.key.clone(),
                    cost: reg.cost,
                    is_done: r.is_done,
                    is_recovery: r.is_recovery,
                })
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        // The cache holds at most PREPARED_CACHE segments (a full scan of a larger library
        // keeps the first ones by key).
        if self.prepared.len() > PREPARED_CACHE {
            let mut keys: Vec<SegmentKey> = self.prepared.keys().cloned().collect();
            keys.sort();
            for k in keys.into_iter().skip(PREPARED_CACHE) {
                self.prepared.remove(&k);
            }
        }
        // The shape gate: a rope with a crossing is not a smooth warp of one without, however
        // near the costs. Measured with `knot_eval --mode in-process` (tuning seeds 1–20,
        // d_pert 10 cm): without it the first step chose the loop's or the drape's segment
        // on the perturbed straight rope in 9 of 20 trials.
        let gate: HashMap<SegmentKey, bool> = if self.shape_gate {
            let scene_shape = rope_shape(&scene);
            out.iter()
                .map(|n| {
                    let shape = self.shapes.get(&n.key).copied();
                    let off = shape.is_some_and(|s| shapes_disagree(s, scene_shape));
                    (n.key.clone(), off)
                })
                .collect()
        } else {
            HashMap::new()
        };
        let off = |n: &Nearest| gate.get(&n.key).copied().unwrap_or(false);
        out.sort_by(|a, b| {
            off(a)
                .cmp(&off(b))
                .then(a.cost.total.total_cmp(&b.cost.total))
                .then(a.key.cmp(&b.key))
        });
        if top_k > 0 {
            out.truncate(top_k);
        }
        Ok((out, stats))
    }
}

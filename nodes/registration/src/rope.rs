//! Rope-aware correspondence: a rope cloud that lies as one open curve (no crossing) is
//! traced along the rope, and two such clouds correspond point for point by arc length.
//!
//! A rope is inextensible, so the point a fraction u along the demonstrated rope is the point
//! the same fraction along the scene's rope, however the rope was dragged. TPS-RPM's
//! nearest-point correspondences do not know this: after a perturbation of 10 cm along a 1 m
//! rope (paper §5), its map puts demonstrated grasps 2–7 cm from the rope they were meant for
//! (`../shared/eval-notes.md`). [`trace_rope`] orders a cloud along the rope (voxel centroids,
//! their minimum spanning tree, the tree's longest path); [`fit_along_rope`] fits the TPS of
//! eq. 17 to correspondences equally spaced in arc length on both curves, with the end-to-end
//! orientation that puts corresponding points nearer. A cloud whose tree branches (a crossing,
//! a stray blob) is not traced, and the caller falls back to TPS-RPM.
//!
//! # Example
//! ```
//! use lfd_registration::rope::{fit_along_rope, trace_rope, RopeTraceParams};
//! use lfd_registration::FitParams;
//! // A straight rope, and the same rope bent into an arc (same length).
//! let line: Vec<[f64; 3]> = (0..200).map(|i| [0.6, -0.5 + i as f64 * 0.005, 0.76]).collect();
//! let arc: Vec<[f64; 3]> = (0..200)
//!     .map(|i| {
//!         let a = -0.5 + i as f64 / 199.0;
//!         [0.3 + 0.6 * a.cos(), 0.6 * a.sin(), 0.76]
//!     })
//!     .collect();
//! let p = RopeTraceParams::default();
//! let (src, tgt) = (trace_rope(&line, &p).unwrap(), trace_rope(&arc, &p).unwrap());
//! assert!((src.length() - 0.995).abs() < 0.02);
//! let f = fit_along_rope(&src, &tgt, 40, &FitParams { bend: 1e-4, rot_reg: [1e-4, 1e-4, 0.1] }).unwrap();
//! // The middle of the line lands on the middle of the arc.
//! let q = f.apply(&[0.6, 0.0, 0.76]);
//! assert!((q[0] - 0.9).abs() < 0.01 && q[1].abs() < 0.01, "{q:?}");
//! ```

use nalgebra::Vector3;

use crate::error::Result;
use crate::fit::{fit_tps, FitParams};
use crate::tps::Tps;

/// Settings of [`trace_rope`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeTraceParams {
    /// Voxel edge of the downsampling (m).
    pub voxel: f64,
    /// Longest link between two voxel centroids of the rope (m).
    pub link: f64,
    /// A centroid farther than this from the traced path is off it (m).
    pub max_off_path: f64,
    /// Fewest fraction of the centroids on the path for the cloud to count as one open curve.
    pub min_on_path: f64,
}

impl Default for RopeTraceParams {
    fn default() -> Self {
        Self {
            voxel: 0.01,
            link: 0.03,
            max_off_path: 0.012,
            min_on_path: 0.97,
        }
    }
}

/// A rope cloud traced along the rope: points in order from one end to the other, with their
/// arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct RopeCurve {
    points: Vec<Vector3<f64>>,
    arc: Vec<f64>,
}

impl RopeCurve {
    /// Its length (m).
    pub fn length(&self) -> f64 {
        self.arc.last().copied().unwrap_or(0.0)
    }

    /// The points, in order.
    pub fn points(&self) -> Vec<[f64; 3]> {
        self.points.iter().map(|p| [p.x, p.y, p.z]).collect()
    }

    /// The arc length of the point of the curve nearest (`x`, `y`) seen from above, and how
    /// far (m) that point lies from it.
    ///
    /// # Example
    /// ```
    /// use lfd_registration::rope::{trace_rope, RopeTraceParams};
    /// let line: Vec<[f64; 3]> = (0..200).map(|i| [0.6, -0.5 + i as f64 * 0.005, 0.76]).collect();
    /// let curve = trace_rope(&line, &RopeTraceParams::default()).unwrap();
    /// let (s, d) = curve.nearest_xy(0.62, -0.4);
    /// let from_end = s.min(curve.length() - s); // 0.1 m in from the end at y = -0.5
    /// assert!((from_end - 0.1).abs() < 0.01 && (d - 0.02).abs() < 1e-3, "{s} {d}");
    /// ```
    pub fn nearest_xy(&self, x: f64, y: f64) -> (f64, f64) {
        let q = Vector3::new(x, y, 0.0);
        let flat = |p: &Vector3<f64>| Vector3::new(p.x, p.y, 0.0);
        if self.points.len() == 1 {
            return (0.0, (flat(&self.points[0]) - q).norm());
        }
        let mut best = (0.0, f64::INFINITY);
        for (k, w) in self.points.windows(2).enumerate() {
            let (t, dist) = onto_segment(&q, &flat(&w[0]), &flat(&w[1]));
            if dist < best.1 {
                best = (self.arc[k] + t * (self.arc[k + 1] - self.arc[k]), dist);
            }
        }
        best
    }

    /// The point at arc length `s` (clamped to the curve).
    pub fn at(&self, s: f64) -> Vector3<f64> {
        let n = self.points.len();
        if n == 1 {
            return self.points[0];
        }
        let s = s.clamp(0.0, self.length());
        let k = self.arc.partition_point(|&a| a <= s).clamp(1, n - 1);
        let (a0, a1) = (self.arc[k - 1], self.arc[k]);
        let t = if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 };
        self.points[k - 1] + (self.points[k] - self.points[k - 1]) * t
    }
}

/// Traces `cloud` along the rope (see the module doc).
///
/// # Returns
/// `None` when the cloud is not one open curve: fewer than 3 voxels, a second piece of more
/// than 3 % of them, or fewer than [`RopeTraceParams::min_on_path`] on the longest path (a
/// crossing branches the tree).
pub fn trace_rope(cloud: &[[f64; 3]], params: &RopeTraceParams) -> Option<RopeCurve> {
    trace(cloud, params).ok()
}

/// What [`rope_shape`] can tell of a cloud.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RopeShape {
    /// One open curve: a rope without a crossing.
    OpenCurve,
    /// One piece whose tree branches: a rope with a crossing (or a blob beside it).
    Branched,
    /// Too few voxels, or in pieces (too sparse to tell).
    Unknown,
}

/// The shape of `cloud` as [`trace_rope`] sees it (default settings).
pub fn rope_shape(cloud: &[[f64; 3]]) -> RopeShape {
    match trace(cloud, &RopeTraceParams::default()) {
        Ok(_) => RopeShape::OpenCurve,
        Err(s) => s,
    }
}

/// The path through `cloud` from one end of the rope to the other, whether or not the rope
/// crosses itself.
///
/// A crossing closes a cycle among the voxel centroids, which the spanning tree breaks
/// somewhere in the loop: the break leaves two leaves that are not ends of the rope, and the
/// tree's longest path may end at one. So an end is a leaf of the tree with no centroid
/// within two voxels of it that lies farther along the tree than three times
/// [`RopeTraceParams::link`] (a leaf at a break has the other side of the break that near),
/// and the path is the tree's path between the two ends farthest apart along it.
/// Near its ends it follows the rope; in between it may cut across at a crossing.
///
/// # Returns
/// `None` when the cloud has fewer than 3 voxels, lies in pieces (a second piece of more
/// than 3 % of them), or shows fewer than two ends (a rope whose end lies on another strand).
///
/// # Example
/// ```
/// use lfd_registration::rope::{rope_path, trace_rope, RopeTraceParams};
/// // A rope laid as a loop that crosses itself: in along -x, once round a circle of 8 cm
/// // radius, and out along +y across the circle.
/// let mut rope: Vec<[f64; 3]> = (0..=30).map(|i| [0.75 - i as f64 * 0.005, -0.25, 0.76]).collect();
/// rope.extend((1..=250).map(|i| {
///     let a = -std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::TAU / 250.0;
///     [0.6 + 0.08 * a.cos(), -0.17 + 0.08 * a.sin(), 0.76]
/// }));
/// rope.extend((1..=10).map(|i| [0.6 - i as f64 * 0.005, -0.25, 0.76]));
/// rope.extend((1..=70).map(|i| [0.55, -0.25 + i as f64 * 0.005, 0.76]));
/// let p = RopeTraceParams::default();
/// assert!(trace_rope(&rope, &p).is_none()); // it crosses itself
/// let path = rope_path(&rope, &p).unwrap();
/// let ends = [path.at(0.0), path.at(path.length())];
/// let near = |e: &nalgebra::Vector3<f64>, x: f64, y: f64| (e.x - x).hypot(e.y - y) < 0.015;
/// assert!(
///     near(&ends[0], 0.75, -0.25) && near(&ends[1], 0.55, 0.10)
///         || near(&ends[1], 0.75, -0.25) && near(&ends[0], 0.55, 0.10),
///     "{ends:?}"
/// );
/// ```
pub fn rope_path(cloud: &[[f64; 3]], params: &RopeTraceParams) -> Option<RopeCurve> {
    let tree = Tree::new(cloud, params).ok()?;
    let ends: Vec<usize> = tree
        .leaves()
        .filter(|&u| tree.is_end(u, 2.0 * params.voxel, 3.0 * params.link))
        .collect();
    let mut best: Option<(f64, usize, usize)> = None;
    for (i, &a) in ends.iter().enumerate() {
        let (dist, _) = tree.distances(a);
        for &b in &ends[i + 1..] {
            if best.is_none_or(|(d, _, _)| dist[b] > d) {
                best = Some((dist[b], a, b));
            }
        }
    }
    let (_, a, b) = best?;
    Some(tree.curve(a, b))
}

fn trace(
    cloud: &[[f64; 3]],
    params: &RopeTraceParams,
) -> std::result::Result<RopeCurve, RopeShape> {
    let tree = Tree::new(cloud, params)?;
    // The tree's longest path: farthest from any node, then farthest from that.
    let a = tree.farthest(0);
    let b = tree.farthest(a);
    let curve = tree.curve(a, b);
    let n = tree.nodes.len();
    let on = tree
        .nodes
        .iter()
        .filter(|p| distance_to_polyline(p, &curve.points) <= params.max_off_path)
        .count();
    if (on as f64) < params.min_on_path * n as f64 {
        return Err(RopeShape::Branched);
    }
    Ok(curve)
}

/// A cloud's voxel centroids and their minimum spanning tree over links shorter than
/// [`RopeTraceParams::link`].
struct Tree {
    nodes: Vec<Vector3<f64>>,
    adj: Vec<Vec<(usize, f64)>>,
}

impl Tree {
    /// Prim's tree; `Unknown` for fewer than 3 voxels or a cloud in pieces.
    fn new(cloud: &[[f64; 3]], params: &RopeTraceParams) -> std::result::Result<Self, RopeShape> {
        let nodes = voxel_centroids(cloud, params.voxel);
        let n = nodes.len();
        if n < 3 {
            return Err(RopeShape::Unknown);
        }
        let mut in_tree = vec![false; n];
        let mut best = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        best[0] = 0.0;
        let mut reached = 0;
        for _ in 0..n {
            let Some(u) = (0..n)
                .filter(|&i| !in_tree[i] && best[i].is_finite())
                .min_by(|&a, &b| best[a].total_cmp(&best[b]))
            else {
                break;
            };
            in_tree[u] = true;
            reached += 1;
            if parent[u] != usize::MAX {
                let d = best[u];
                adj[u].push((parent[u], d));
                adj[parent[u]].push((u, d));
            }
            for v in 0..n {
                if in_tree[v] {
                    continue;
                }
                let d = (nodes[u] - nodes[v]).norm();
                if d < params.link && d < best[v] {
                    best[v] = d;
                    parent[v] = u;
                }
            }
        }
        if (reached as f64) < 0.97 * n as f64 {
            return Err(RopeShape::Unknown);
        }
        Ok(Self { nodes, adj })
    }

    /// Distances along the tree from `from` (infinite off its piece), and each node's
    /// predecessor on the way.
    fn distances(&self, from: usize) -> (Vec<f64>, Vec<usize>) {
        let n = self.nodes.len();
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![usize::MAX; n];
        dist[from] = 0.0;
        let mut stack = vec![from];
        while let Some(u) = stack.pop() {
            for &(v, d) in &self.adj[u] {
                if dist[v].is_infinite() {
                    dist[v] = dist[u] + d;
                    prev[v] = u;
                    stack.push(v);
                }
            }
        }
        (dist, prev)
    }

    /// The node farthest along the tree from `from`.
    fn farthest(&self, from: usize) -> usize {
        let (dist, _) = self.distances(from);
        (0..dist.len())
            .filter(|&i| dist[i].is_finite())
            .max_by(|&a, &b| dist[a].total_cmp(&dist[b]))
            .unwrap_or(from)
    }

    fn leaves(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.nodes.len()).filter(|&u| self.adj[u].len() == 1)
    }

    /// Whether leaf `u` is an end of the rope: no node within `near` of it lies farther than
    /// `along` from it along the tree.
    fn is_end(&self, u: usize, near: f64, along: f64) -> bool {
        let (dist, _) = self.distances(u);
        self.nodes
            .iter()
            .zip(&dist)
            .all(|(p, d)| (p - self.nodes[u]).norm() >= near || *d <= along)
    }

    /// The tree's path from `a` to `b`, smoothed, with its arc length.
    fn curve(&self, a: usize, b: usize) -> RopeCurve {
        let (_, prev) = self.distances(a);
        let mut path = vec![b];
        while let Some(&last) = path.last() {
            let p = prev[last];
            if p == usize::MAX {
                break;
            }
            path.push(p);
        }
        let raw: Vec<Vector3<f64>> = path.iter().map(|&i| self.nodes[i]).collect();
        // Voxel centroids zigzag across the rope; a moving average over ±2 along the path
        // keeps the arc length from counting the zigzag (the ends stay where they are).
        let m = raw.len();
        let points: Vec<Vector3<f64>> = (0..m)
            .map(|i| {
                let (lo, hi) = (i.saturating_sub(2), (i + 2).min(m - 1));
                let w = (i - lo).min(hi - i);
                let (lo, hi) = (i - w, i + w);
                raw[lo..=hi].iter().sum::<Vector3<f64>>() / (hi - lo + 1) as f64
            })
            .collect();
        let mut arc = vec![0.0];
        for w in points.windows(2) {
            let last = arc[arc.len() - 1];
            arc.push(last + (w[1] - w[0]).norm());
        }
        RopeCurve { points, arc }
    }
}

/// The TPS (eq. 17) of correspondences `samples` points equally spaced in arc length along
/// `src` and `tgt` (at least 4), in the orientation that puts them nearer.
///
/// # Errors
/// From [`fit_tps`] (invalid parameters, degenerate points).
pub fn fit_along_rope(
    src: &RopeCurve,
    tgt: &RopeCurve,
    samples: usize,
    params: &FitParams,
) -> Result<Tps> {
    let k = samples.max(4);
    let u: Vec<f64> = (0..k).map(|i| i as f64 / (k - 1) as f64).collect();
    let x_k: Vec<Vector3<f64>> = u.iter().map(|&u| src.at(u * src.length())).collect();
    let forward: Vec<Vector3<f64>> = u.iter().map(|&u| tgt.at(u * tgt.length())).collect();
    let backward: Vec<Vector3<f64>> = u
        .iter()
        .map(|&u| tgt.at((1.0 - u) * tgt.length()))
        .collect();
    let sq = |y: &[Vector3<f64>]| -> f64 {
        x_k.iter().zip(y).map(|(a, b)| (a - b).norm_squared()).sum()
    };
    let y_k = if sq(&forward) <= sq(&backward) {
        forward
    } else {
        backward
    };
    let arr = |v: &[Vector3<f64>]| -> Vec<[f64; 3]> { v.iter().map(|p| [p.x, p.y, p.z]).collect() };
    fit_tps(&arr(&x_k), &arr(&y_k), None, params)
}

fn voxel_centroids(cloud: &[[f64; 3]], voxel: f64) -> Vec<Vector3<f64>> {
    use std::collections::HashMap;
    let mut cells: HashMap<(i64, i64, i64), (Vector3<f64>, usize)> = HashMap::new();
    for p in cloud {
        if !p.iter().all(|c| c.is_finite()) {
            continue;
        }
        let key = (
            (p[0] / voxel).floor() as i64,
            (p[1] / voxel).floor() as i64,
            (p[2] / voxel).floor() as i64,
        );
        let e = cells.entry(key).or_insert((Vector3::zeros(), 0));
        e.0 += Vector3::from(*p);
        e.1 += 1;
    }
    let mut out: Vec<((i64, i64, i64), Vector3<f64>)> = cells
        .into_iter()
        .map(|(k, (s, c))| (k, s / c as f64))
        .collect();
    // Deterministic order.
    out.sort_by_key(|(k, _)| *k);
    out.into_iter().map(|(_, p)| p).collect()
}

fn distance_to_polyline(p: &Vector3<f64>, line: &[Vector3<f64>]) -> f64 {
    if line.len() == 1 {
        return (p - line[0]).norm();
    }
    line.windows(2)
        .map(|w| onto_segment(p, &w[0], &w[1]).1)
        .fold(f64::INFINITY, f64::min)
}

/// The fraction along segment `a`–`b` of the point nearest `p`, and its distance from `p`.
fn onto_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64) {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (t, (p - (a + d * t)).norm())
}

/// TPS-RPM with `params`, its forward map replaced by the rope-aware fit
/// ([`fit_along_rope`]: 60 correspondences, λ 1e-2, `params.rot_reg`) when both clouds trace
/// as one open curve. The inverse map and the cost stay TPS-RPM's.
///
/// Measured on the start state perturbed by 10 cm (camera clouds, seeds 1–10, the
/// demonstrated rope's nodes against where the same nodes lie in the scene): TPS-RPM
/// (`RpmParams::transfer`) mean 8–56 mm, worst node 17–151 mm; the rope-aware fit mean
/// 3–11 mm, worst 8–21 mm (`cargo run --release -p lfd_trial --example transfer_diag`).
///
/// # Returns
/// The registration, and whether the rope-aware fit was used.
///
/// # Errors
/// As [`crate::register`].
pub fn register_rope_aware(
    src: &[[f64; 3]],
    tgt: &[[f64; 3]],
    params: &crate::RpmParams,
    trace: &RopeTraceParams,
) -> Result<(crate::Registration, bool)> {
    let mut reg = crate::register(src, tgt, params)?;
    let (Some(s), Some(t)) = (trace_rope(src, trace), trace_rope(tgt, trace)) else {
        return Ok((reg, false));
    };
    // λ 1e-2 rather than 1e-4: as near on the rope (worst node 8–21 mm against 8–21 mm,
    // seeds 1–10 at 10 cm), and a smoother map off it, where the loop carries the end.
    let fit = FitParams {
        bend: 1e-2,
        rot_reg: params.rot_reg,
    };
    match fit_along_rope(&s, &t, 60, &fit) {
        Ok(f) => {
            reg.forward = f;
            Ok((reg, true))
        }
        Err(_) => Ok((reg, false)),
    }
}

/// Whether two clouds' shapes disagree for sure: one is an open curve and the other branched
/// (an [`RopeShape::Unknown`] agrees with anything). The ranking puts segments whose look
/// disagrees with the scene after the others (`lfd_demo_library::NearestIndex`).
///
/// # Example
/// ```
/// use lfd_registration::rope::{shapes_disagree, RopeShape::*};
/// assert!(shapes_disagree(OpenCurve, Branched));
/// assert!(!shapes_disagree(OpenCurve, Unknown));
/// assert!(!shapes_disagree(Branched, Branched));
/// ```
pub fn shapes_disagree(a: RopeShape, b: RopeShape) -> bool {
    matches!(
        (a, b),
        (RopeShape::OpenCurve, RopeShape::Branched) | (RopeShape::Branched, RopeShape::OpenCurve)
    )
}

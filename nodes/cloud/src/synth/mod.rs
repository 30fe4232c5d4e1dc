//! Deterministic synthetic ropes for registration and transfer benchmarks.
//!
//! A port of the reference generator `bench/gen_rope.py` (numpy). The semantics are the same;
//! the random streams are not numpy's, so the numbers differ from its files. Every function
//! here is a pure function of its seed (or of the [`Rng`] state it is handed).
//!
//! **Rope.** A planar curve of length [`ROPE_LENGTH`] (1 m) on a table, built by integrating a
//! curvature profile made of 2–4 Gaussian bends (each turns 45–150°, width 3–8 cm, left or
//! right), centred at (0.6, 0) m in front of the robot, at `z` = [`TABLE_Z`] + 5 mm (the rope's
//! axis). Where the curve passes over itself (within 1.2 cm in xy of a point more than 5 cm
//! earlier in arc length) the later strand is lifted by one rope diameter (1 cm), and the
//! heights are smoothed into bumps. It is sampled to `n` points equally spaced in arc length,
//! each moved across the rope by U(−5, 5) mm and up onto the rope's top surface (the *clean*
//! cloud), then given 2 mm isotropic Gaussian sensor noise (the *noisy* cloud).
//!
//! **Warp.** [`RopeWarp`] is `T = rigid ∘ deform`: `deform(p) = p + Σₖ aₖ·exp(−|p − cₖ|² /
//! (2σₖ²))` with 3–6 Gaussian RBFs (σₖ ∈ [0.12, 0.25] m, centres in the rope's bounding box
//! grown by 5 cm at the rope's mean height, amplitudes Gaussian with the z component scaled by
//! 0.1) rescaled so the largest displacement over the rope is U(3, 10) cm; `rigid(q) =
//! Rz(θ)·(q − centroid) + centroid + t` with |θ| ≤ 30° and `t = (tx, ty, 0)`, |t| ≤ 10 cm.
//!
//! **Target.** `T(clean source)` plus fresh 2 mm noise; a contiguous 5 % of the points (one
//! arc-length segment) removed as occlusion; 5 % outliers added, uniform in the xy bounding
//! box of the remaining points grown by 10 cm, at `z = TABLE_Z + U(0, 2 cm)`; then shuffled.
//! With equal dropout and outlier fractions the target has as many points as the source.
//!
//! ```
//! use lfd_cloud::synth::make_pair;
//!
//! let pair = make_pair(7, 200);
//! assert_eq!(pair.src.len(), 200);
//! assert_eq!(pair.tgt.len(), 200);
//! assert_eq!(pair.tgt_src_index.iter().filter(|&&i| i < 0).count(), 10);
//! // gt_src_warped is T applied to the (noisy) source points.
//! assert_eq!(pair.gt_src_warped[3], pair.warp.apply(&pair.src.points[3]));
//! // Same seed, same pair.
//! assert_eq!(make_pair(7, 200).tgt, pair.tgt);
//! ```

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::cloud::Aabb;
use crate::poses::transfer_pose;
use crate::rng::Rng;
use crate::PointCloud;

mod rope;

use rope::*;

/// Height of the table top, metres.
pub const TABLE_Z: f64 = 0.77;
/// Length of a synthetic rope, metres.
pub const ROPE_LENGTH: f64 = 1.0;
/// Radius of the rope's cross-section, metres.
pub const ROPE_RADIUS: f64 = 0.005;
/// Default standard deviation of the sensor noise, metres.
pub const DEFAULT_NOISE: f64 = 0.002;
/// Range of gripper heights above the rope drawn by [`sample_poses`], metres.
pub const GRIPPER_HEIGHT_RANGE: (f64, f64) = (0.01, 0.08);

/// Number of centre-line samples the rope is integrated on.
const N_DENSE: usize = 4000;

/// How [`make_pair_with`] and [`make_target`] warp and corrupt a rope.
#[derive(Debug, Clone, PartialEq)]
pub struct PairOptions {
    /// Standard deviation of the Gaussian noise added to each point, metres (default 2 mm).
    pub noise: f64,
    /// Fraction of the points removed as one contiguous segment (default 0.05).
    pub dropout: f64,
    /// Number of outliers added, as a fraction of the source's points (default 0.05).
    pub outliers: f64,
    /// Range `(lo, hi)` of the warp's largest RBF displacement over the rope, drawn uniformly,
    /// metres (default 3–10 cm).
    pub max_displacement_range: (f64, f64),
    /// Largest rotation about the vertical axis, radians (default 30°).
    pub max_rotation: f64,
    /// Largest horizontal translation, metres (default 10 cm).
    pub max_translation: f64,
}

impl Default for PairOptions {
    fn default() -> Self {
        Self {
            noise: DEFAULT_NOISE,
            dropout: 0.05,
            outliers: 0.05,
            max_displacement_range: (0.03, 0.10),
            max_rotation: 30f64.to_radians(),
            max_translation: 0.10,
        }
    }
}

/// The ground-truth warp `T = rigid ∘ deform` of a synthetic pair (see the
/// [module documentation](self)).
///
/// ```
/// use lfd_cloud::rng::Rng;
/// use lfd_cloud::synth::{make_rope, PairOptions, RopeWarp};
///
/// let mut rng = Rng::seed_from_u64(1);
/// let (clean, _noisy) = make_rope(&mut rng, 100);
/// let warp = RopeWarp::random(&mut rng, &clean, &PairOptions::default());
/// let largest = clean
///     .iter()
///     .map(|p| {
///         let d = warp.displacement(p);
///         (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
///     })
///     .fold(0.0, f64::max);
/// assert!((largest - warp.max_displacement).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RopeWarp {
    /// RBF centres cₖ, metres.
    pub centers: Vec<[f64; 3]>,
    /// RBF widths σₖ, metres.
    pub sigmas: Vec<f64>,
    /// RBF amplitudes aₖ, metres.
    pub amplitudes: Vec<[f64; 3]>,
    /// The largest displacement of the deformation over the points it was drawn for, metres.
    pub max_displacement: f64,
    /// Rotation about the vertical axis, radians.
    pub rotation_angle: f64,
    /// Translation applied after the rotation, metres.
    pub translation: [f64; 3],
    /// The point the rotation is about (the centroid of the points the warp was drawn for).
    pub rotation_center: [f64; 3],
}

impl RopeWarp {
    /// Draws a warp for `points` (gen_rope's `Warp(rng, pts)`), with the displacement,
    /// rotation and translation ranges of `opts`. For no points the deformation is zero.
    pub fn random(rng: &mut Rng, points: &[[f64; 3]], opts: &PairOptions) -> Self {
        let k = rng.int_range(3, 7) as usize;
        let bb = Aabb::of_points(points).map_or(
            Aabb {
                min: [0.0; 3],
                max: [0.0; 3],
            },
            |b| b.grown(0.05),
        );
        let center = mean(points);
        let centers = (0..k)
            .map(|_| {
                let x = rng.uniform_range(bb.min[0], bb.max[0]);
                let y = rng.uniform_range(bb.min[1], bb.max[1]);
                [x, y, center[2]]
            })
            .collect();
        let sigmas = (0..k).map(|_| rng.uniform_range(0.12, 0.25)).collect();
        let amplitudes = (0..k)
            .map(|_| [rng.normal(), rng.normal(), 0.1 * rng.normal()])
            .collect();
        let mut warp = Self {
            centers,
            sigmas,
            amplitudes,
            max_displacement: 0.0,
            rotation_angle: 0.0,
            translation: [0.0; 3],
            rotation_center: center,
        };
        let magnitude = points
            .iter()
            .map(|p| norm(&warp.displacement(p)))
            .fold(0.0, f64::max);
        let (lo, hi) = opts.max_displacement_range;
        let target = rng.uniform_range(lo, hi);
        if magnitude > 0.0 && magnitude.is_finite() {
            let scale = target / magnitude;
            for a in &mut warp.amplitudes {
                *a = a.map(|v| v * scale);
            }
            warp.max_displacement = target;
        } else {
            warp.amplitudes.iter_mut().for_each(|a| *a = [0.0; 3]);
        }
        warp.rotation_angle = rng.uniform_range(-opts.max_rotation, opts.max_rotation);
        let direction = rng.uniform_range(0.0, TAU);
        let distance = rng.uniform_range(0.0, opts.max_translation);
        warp.translation = [distance * direction.cos(), distance * direction.sin(), 0.0];
        warp
    }

    /// The identity warp (no deformation, no motion).
    pub fn identity() -> Self {
        Self {
            centers: Vec::new(),
            sigmas: Vec::new(),
            amplitudes: Vec::new(),
            max_displacement: 0.0,
            rotation_angle: 0.0,
            translation: [0.0; 3],
            rotation_center: [0.0; 3],
        }
    }

    /// The deformation's displacement at `p`: `deform(p) − p`.
    pub fn displacement(&self, p: &[f64; 3]) -> [f64; 3] {
        let mut d = [0.0; 3];
        for ((c, s), a) in self.centers.iter().zip(&self.sigmas).zip(&self.amplitudes) {
            let w = (-dist2(p, c) / (2.0 * s * s)).exp();
            for (dk, ak) in d.iter_mut().zip(a) {
                *dk += w * ak;
            }
        }
        d
    }

    /// The rotation part, `Rz(rotation_angle)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Vector3::z_axis(), self.rotation_angle).matrix()
    }

    /// `T(p)`.
    pub fn apply(&self, p: &[f64; 3]) -> [f64; 3] {
        let d = self.displacement(p);
        let c = &self.rotation_center;
        let q = Vector3::new(p[0] + d[0] - c[0], p[1] + d[1] - c[1], p[2] + d[2] - c[2]);
        let r = self.rotation() * q;
        std::array::from_fn(|k| r[k] + c[k] + self.translation[k])
    }

    /// `T` applied to every point.
    pub fn apply_all(&self, points: &[[f64; 3]]) -> Vec<[f64; 3]> {
        points.iter().map(|p| self.apply(p)).collect()
    }

    /// The Jacobian `J_T(p) = Rz·(I + Σₖ aₖ·∇φₖ(p)ᵀ)` with `∇φₖ = −φₖ·(p − cₖ)/σₖ²`,
    /// analytically.
    pub fn jacobian(&self, p: &[f64; 3]) -> Matrix3<f64> {
        let mut j = Matrix3::identity();
        for ((c, s), a) in self.centers.iter().zip(&self.sigmas).zip(&self.amplitudes) {
            let s2 = s * s;
            let w = (-dist2(p, c) / (2.0 * s2)).exp();
            let grad = Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]) * (-w / s2);
            j += Vector3::from(*a) * grad.transpose();
        }
        self.rotation() * j
    }
}

/// A synthetic source/target pair with its ground truth (gen_rope's `make_pair`).
#[derive(Debug, Clone, PartialEq)]
pub struct RopePair {
    /// The source cloud: the clean rope plus noise.
    pub src: PointCloud,
    /// The source rope before noise (what [`sample_poses`] puts grippers above).
    pub src_clean: Vec<[f64; 3]>,
    /// The target cloud: warped, noisy, occluded, with outliers, shuffled.
    pub tgt: PointCloud,
    /// The ground-truth warp.
    pub warp: RopeWarp,
    /// `T(src_i)` for every (noisy) source point: the accuracy reference.
    pub gt_src_warped: Vec<[f64; 3]>,
    /// For each target point, the index of the source point it came from; −1 for outliers.
    pub tgt_src_index: Vec<i64>,
}

/// A warped, corrupted copy of a rope (gen_rope's `make_target`).
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The target points, shuffled.
    pub points: Vec<[f64; 3]>,
    /// For each target point, the index of the source point it came from; −1 for outliers.
    pub src_index: Vec<i64>,
    /// The warp used.
    pub warp: RopeWarp,
}

/// A demonstration library with a scene made from one of its demos.
#[derive(Debug, Clone, PartialEq)]
pub struct RopeLibrary {
    /// The demos' clouds (with noise).
    pub demos: Vec<PointCloud>,
    /// The demos' ropes before noise.
    pub clean_demos: Vec<Vec<[f64; 3]>>,
    /// The scene: demo `true_index` warped, noisy, occluded, with outliers, shuffled.
    pub scene: PointCloud,
    /// For each scene point, the index of the point of demo `true_index` it came from; −1 for
    /// outliers.
    pub scene_src_index: Vec<i64>,
    /// The warp from demo `true_index` to the scene.
    pub warp: RopeWarp,
    /// The index of the demo the scene was made from.
    pub true_index: usize,
}

/// How [`make_near_duplicate_library`] builds its demos and scene.
#[derive(Debug, Clone, PartialEq)]
pub struct NearDuplicateOptions {
    /// Range `(lo, hi)` of the largest displacement of each demo's own deformation of the
    /// base rope, metres (default 1–3 cm).
    pub demo_displacement_range: (f64, f64),
    /// Number of points along the rope that are dragged (the paper's §5 perturbation drags
    /// five points uniformly spaced along the rope; default 5).
    pub drag_points: usize,
    /// Range `(lo, hi)` of the width of each drag's Gaussian influence, metres (default
    /// 4–8 cm): a drag moves a stretch of rope, not the whole rope.
    pub drag_width_range: (f64, f64),
    /// Standard deviation of each demo's sensor noise, metres (default 2 mm).
    pub demo_noise: f64,
    /// How the scene is made from the true demo. Default: the default [`PairOptions`] except a
    /// largest RBF displacement of 2–6 mm, rotation up to 5° and translation up to 2 cm.
    pub scene: PairOptions,
}

impl Default for NearDuplicateOptions {
    fn default() -> Self {
        Self {
            demo_displacement_range: (0.01, 0.03),
            drag_points: 5,
            drag_width_range: (0.04, 0.08),
            demo_noise: DEFAULT_NOISE,
            scene: PairOptions {
                max_displacement_range: (0.002, 0.006),
                max_rotation: 5f64.to_radians(),
                max_translation: 0.02,
                ..PairOptions::default()
            },
        }
    }
}

/// A synthetic rope of `n` points with the default 2 mm noise: `(clean, noisy)`
/// (gen_rope's `make_rope_cloud`).
pub fn make_rope(rng: &mut Rng, n: usize) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    make_rope_with_noise(rng, n, DEFAULT_NOISE)
}

fn make_rope_with_noise(rng: &mut Rng, n: usize, noise: f64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let centerline = rope_centerline(rng, N_DENSE, ROPE_LENGTH);
    let clean = sample_rope(rng, &centerline, n, ROPE_RADIUS);
    let noisy = add_noise(rng, &clean, noise);
    (clean, noisy)
}

/// Warps `clean_src` by a freshly drawn [`RopeWarp`] and corrupts it (gen_rope's
/// `make_target`).
pub fn make_target(rng: &mut Rng, clean_src: &[[f64; 3]], opts: &PairOptions) -> Target {
    let warp = RopeWarp::random(rng, clean_src, opts);
    make_target_with_warp(rng, clean_src, warp, opts)
}

/// Warps `clean_src` by `warp` and corrupts it: noise, one contiguous dropout segment,
/// outliers, shuffle (the displacement, rotation and translation fields of `opts` are not
/// used).
pub fn make_target_with_warp(
    rng: &mut Rng,
    clean_src: &[[f64; 3]],
    warp: RopeWarp,
    opts: &PairOptions,
) -> Target {
    let n = clean_src.len();
    let warped = add_noise(rng, &warp.apply_all(clean_src), opts.noise);
    let dropped = fraction_of(opts.dropout, n).min(n);
    let start = rng.int_range(0, (n - dropped + 1) as i64) as usize;
    let keep: Vec<usize> = (0..start).chain(start + dropped..n).collect();
    let mut points: Vec<[f64; 3]> = keep.iter().map(|&i| warped[i]).collect();
    let mut src_index: Vec<i64> = keep.iter().map(|&i| i as i64).collect();

    let outliers = fraction_of(opts.outliers, n);
    let region = Aabb::of_points(&points).or_else(|| Aabb::of_points(&warped));
    if let Some(bb) = region.map(|b| b.grown(0.10)) {
        let xy: Vec<[f64; 2]> = (0..outliers)
            .map(|_| {
                [
                    rng.uniform_range(bb.min[0], bb.max[0]),
                    rng.uniform_range(bb.min[1], bb.max[1]),
                ]
            })
            .collect();
        for [x, y] in xy {
            points.push([x, y, TABLE_Z + rng.uniform_range(0.0, 0.02)]);
            src_index.push(-1);
        }
    }

    let perm = rng.permutation(points.len());
    Target {
        points: perm.iter().map(|&i| points[i]).collect(),
        src_index: perm.iter().map(|&i| src_index[i]).collect(),
        warp,
    }
}

/// A pair with the default options (gen_rope's `make_pair(seed, n)`).
pub fn make_pair(seed: u64, n: usize) -> RopePair {
    make_pair_with(seed, n, &PairOptions::default())
}

/// A pair of `n`-point ropes drawn from `seed`, warped and corrupted as `opts` says.
pub fn make_pair_with(seed: u64, n: usize, opts: &PairOptions) -> RopePair {
    let mut rng = Rng::seed_from_u64(seed);
    let (src_clean, src) = make_rope_with_noise(&mut rng, n, opts.noise);
    let target = make_target(&mut rng, &src_clean, opts);
    RopePair {
        gt_src_warped: target.warp.apply_all(&src),
        src: PointCloud::new(src),
        src_clean,
        tgt: PointCloud::new(target.points),
        warp: target.warp,
        tgt_src_index: target.src_index,
    }
}

/// A library of `n_demos` independent `n`-point ropes and a scene made from demo `true_index`
/// with the default [`PairOptions`] (gen_rope's `main`).
///
/// # Panics
///
/// Panics if `true_index >= n_demos`.
pub fn make_library(seed: u64, n_demos: usize, n: usize, true_index: usize) -> RopeLibrary {
    assert!(
        true_index < n_demos,
        "make_library: true_index {true_index} is not below n_demos {n_demos}"
    );
    let mut rng = Rng::seed_from_u64(seed);
    let (clean_demos, demos): (Vec<_>, Vec<_>) =
        (0..n_demos).map(|_| make_rope(&mut rng, n)).unzip();
    let target = make_target(&mut rng, &clean_demos[true_index], &PairOptions::default());
    library(demos, clean_demos, target, true_index)
}

/// The §5 perturbation as a [`RopeWarp`]: `drag_points` points uniformly spaced along `rope`
/// (in index order) each dragged horizontally by a distance in `demo_displacement_range`.
fn drag_warp(rng: &mut Rng, rope: &[[f64; 3]], opts: &NearDuplicateOptions) -> RopeWarp {
    let k = opts.drag_points.max(1);
    let n = rope.len();
    let mut warp = RopeWarp::identity();
    if n == 0 {
        return warp;
    }
    for i in 0..k {
        let idx = ((i as f64 + 0.5) / k as f64 * n as f64) as usize;
        let c = rope[idx.min(n - 1)];
        let d = rng.uniform_range(
            opts.demo_displacement_range.0,
            opts.demo_displacement_range.1,
        );
        let ang = rng.uniform_range(0.0, std::f64::consts::TAU);
        warp.centers.push(c);
        warp.sigmas
            .push(rng.uniform_range(opts.drag_width_range.0, opts.drag_width_range.1));
        warp.amplitudes.push([d * ang.cos(), d * ang.sin(), 0.0]);
    }
    warp.max_displacement = rope
        .iter()
        .map(|p| {
            let d = warp.displacement(p);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .fold(0.0, f64::max);
    warp
}

/// A library of near-duplicate demos, so that finding the scene's demo needs a ranking that
/// tells small differences apart.
///
/// Built as follows, all from `seed`:
/// 1. one base rope of `n` points is drawn ([`make_rope`]; its clean cloud is used);
/// 2. each demo `i` is the base rope perturbed the way the paper's §5 perturbs a rope: each of
///    `opts.drag_points` points uniformly spaced along the rope is dragged horizontally by a
///    distance drawn from `opts.demo_displacement_range` (default 1–3 cm) in a random
///    direction, carrying the rope around it with a Gaussian falloff of width drawn from
///    `opts.drag_width_range` (default 4–8 cm) — a [`RopeWarp`] with one RBF per drag and no
///    rotation or translation — plus `opts.demo_noise` Gaussian noise; so all demos lie in the
///    same place and differ from one another by local deformations of a few centimetres;
/// 3. the scene is demo `true_index`'s clean rope through [`make_target`] with `opts.scene`
///    (default: largest RBF displacement 2–6 mm, rotation up to 5°, translation up to 2 cm,
///    2 mm noise, 5 % occlusion, 5 % outliers), a deformation smaller than the one separating
///    two demos.
///
/// # Panics
///
/// Panics if `true_index >= n_demos`.
pub fn make_near_duplicate_library(
    seed: u64,
    n_demos: usize,
    n: usize,
    true_index: usize,
    opts: &NearDuplicateOptions,
) -> RopeLibrary {
    assert!(
        true_index < n_demos,
        "make_near_duplicate_library: true_index {true_index} is not below n_demos {n_demos}"
    );
    let mut rng = Rng::seed_from_u64(seed);
    let (base, _) = make_rope(&mut rng, n);
    let (clean_demos, demos): (Vec<_>, Vec<_>) = (0..n_demos)
        .map(|_| {
            let warp = drag_warp(&mut rng, &base, opts);
            let clean = warp.apply_all(&base);
            let noisy = add_noise(&mut rng, &clean, opts.demo_noise);
            (clean, noisy)
        })
        .unzip();
    let target = make_target(&mut rng, &clean_demos[true_index], &opts.scene);
    library(demos, clean_demos, target, true_index)
}

fn library(
    demos: Vec<Vec<[f64; 3]>>,
    clean_demos: Vec<Vec<[f64; 3]>>,
    target: Target,
    true_index: usize,
) -> RopeLibrary {
    RopeLibrary {
        demos: demos.into_iter().map(PointCloud::new).collect(),
        clean_demos,
        scene: PointCloud::new(target.points),
        scene_src_index: target.src_index,
        warp: target.warp,
        true_index,
    }
}

/// `k` gripper poses above random points of `src_clean`: each `U(1, 8 cm)` straight above a
/// uniformly chosen point, pointing down with a uniformly random yaw.
///
/// "Pointing down" follows the PR2's tool frame (`r_gripper_tool_frame`), whose x axis is the
/// approach direction: the pose's x axis is world −z, its y axis is `(cos ψ, sin ψ, 0)` for the
/// yaw ψ, and its z axis is `x × y = (sin ψ, −cos ψ, 0)`. For an empty rope, no poses.
pub fn sample_poses(rng: &mut Rng, src_clean: &[[f64; 3]], k: usize) -> Vec<Isometry3<f64>> {
    if src_clean.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = GRIPPER_HEIGHT_RANGE;
    (0..k)
        .map(|_| {
            let p = src_clean[rng.index(src_clean.len())];
            let height = rng.uniform_range(lo, hi);
            let yaw = rng.uniform_range(-PI, PI);
            let (s, c) = yaw.sin_cos();
            let axes = Matrix3::from_columns(&[
                Vector3::new(0.0, 0.0, -1.0),
                Vector3::new(c, s, 0.0),
                Vector3::new(s, -c, 0.0),
            ]);
            Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2] + height),
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes)),
            )
        })
        .collect()
}

/// The poses moved through `warp` (paper eq. 3–4): position `T(p)`, orientation
/// `orth(J_T(p)·R)`.
pub fn warp_poses(warp: &RopeWarp, poses: &[Isometry3<f64>]) -> Vec<Isometry3<f64>> {
    poses
        .iter()
        .map(|pose| {
            let t = &pose.translation.vector;
            let p = [t.x, t.y, t.z];
            transfer_pose(pose, warp.apply(&p), &warp.jacobian(&p))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn polyline_length(points: &[[f64; 3]]) -> f64 {
        points.windows(2).map(|w| dist2(&w[0], &w[1]).sqrt()).sum()
    }

    #[test]
    fn centerline_is_one_metre_on_the_table() {
        for seed in 0..10 {
            let mut rng = Rng::seed_from_u64(seed);
            let cl = rope_centerline(&mut rng, N_DENSE, ROPE_LENGTH);
            assert_eq!(cl.len(), N_DENSE);
            let len = polyline_length(&cl);
            assert!((len - 1.0).abs() < 0.01, "seed {seed}: length {len}");
            let centroid = mean(&cl);
            assert!((centroid[0] - 0.6).abs() < 1e-9 && centroid[1].abs() < 1e-9);
            assert!(cl.iter().all(|p| p[2] >= TABLE_Z + ROPE_RADIUS - 1e-12));
        }
    }

    #[test]
    fn sampling_follows_numpy_linspace_and_gradient() {
        let cl: Vec<[f64; 3]> = (0..11).map(|i| [i as f64 * 0.1, 0.0, 0.0]).collect();
        let mut rng = Rng::seed_from_u64(0);
        let pts = sample_rope(&mut rng, &cl, 3, 0.0);
        assert_eq!(pts.len(), 3);
        // Indices round(linspace(0, 10, 3)) = 0, 5, 10; with radius 0 there is no jitter.
        for (p, x) in pts.iter().zip([0.0, 0.5, 1.0]) {
            assert!((p[0] - x).abs() < 1e-12 && p[1].abs() < 1e-12 && p[2].abs() < 1e-12);
        }
        let pts = sample_rope(&mut rng, &cl, 200, 0.005);
        // Jitter is across the rope (y here), the height on the top surface.
        assert!(pts.iter().all(|p| p[1].abs() <= 0.005 + 1e-12));
        assert!(pts
            .iter()
            .all(|p| (p[1] * p[1] + p[2] * p[2]).sqrt() - 0.005 < 1e-12));
        assert!(sample_rope(&mut rng, &[], 5, 0.005).is_empty());
        assert_eq!(sample_rope(&mut rng, &cl, 1, 0.0).len(), 1);
    }

    #[test]
    fn fractions_round_like_python() {
        assert_eq!(fraction_of(0.05, 200), 10);
        assert_eq!(fraction_of(0.05, 10), 0); // round(0.5) == 0
        assert_eq!(fraction_of(0.05, 30), 2); // round(1.5) == 2
        assert_eq!(fraction_of(-1.0, 10), 0);
        assert_eq!(fraction_of(f64::NAN, 10), 0);
    }
}

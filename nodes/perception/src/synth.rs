//! Synthetic RGB-D frames of a rope on a green table, for tests and benchmarks: an organized
//! 640×480 XYZRGB cloud in the camera's optical frame (z forward, x right, y down) with the
//! camera pose that maps it into the robot base frame, like a PR2 head Kinect sees the table.
//!
//! Every pixel's ray is intersected with the table top, the floor, a blue block on the table, a
//! red ball above the workspace and the rope (a tube of radius `rope_radius` lying on the table
//! along `rope`). Rays that hit nothing, and a fraction of dropouts, are NaN. A few isolated
//! rope-coloured specks lie on the table.

use lfd_cloud::rng::Rng;
use lfd_msgs::sensor_msgs::{PointCloud2, PointField};
use lfd_msgs::std_msgs::Header;
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// What to render.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Focal length, pixels (Kinect: 525).
    pub focal: f64,
    /// Camera position in the base frame.
    pub camera: [f64; 3],
    /// The point the camera looks at, base frame.
    pub look_at: [f64; 3],
    /// Height of the table top, metres.
    pub table_z: f64,
    /// Table extent in x and y: `[x_min, x_max, y_min, y_max]`.
    pub table: [f64; 4],
    /// The ropes' centrelines on the table, (x, y) in the base frame (usually one rope).
    pub ropes: Vec<Vec<[f64; 2]>>,
    /// Rope radius, metres.
    pub rope_radius: f64,
    /// Rope colour.
    pub rope_rgb: [u8; 3],
    /// Depth noise (standard deviation along the ray), metres.
    pub depth_noise: f64,
    /// Fraction of pixels dropped to NaN.
    pub dropout: f64,
    /// Add the distractors (blue block on the table, red ball above the workspace, red box on
    /// the floor beside the table, isolated red specks on the table).
    pub distractors: bool,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SceneSpec {
    fn default() -> Self {
        // An S-shaped rope of about 0.9 m in front of the robot.
        let rope = (0..=180)
            .map(|i| {
                let s = i as f64 / 180.0;
                [
                    0.62 + 0.12 * (std::f64::consts::TAU * s).sin(),
                    -0.40 + 0.80 * s,
                ]
            })
            .collect();
        Self {
            width: 640,
            height: 480,
            focal: 525.0,
            camera: [-0.146, -0.0175, 1.764],
            look_at: [0.7, 0.0, 0.75],
            table_z: 0.75,
            table: [0.40, 1.10, -0.65, 0.65],
            ropes: vec![rope],
            rope_radius: 0.006,
            rope_rgb: [200, 25, 30],
            depth_noise: 0.001,
            dropout: 0.01,
            distractors: true,
            seed: 7,
        }
    }
}

/// A rendered frame.
#[derive(Debug, Clone)]
pub struct SyntheticFrame {
    /// The organized XYZRGB cloud (frame `head_mount_kinect_rgb_optical_frame`).
    pub cloud: PointCloud2,
    /// T_base_camera.
    pub base_from_camera: Isometry3<f64>,
    /// The ropes' centrelines in the base frame (z = table top + radius).
    pub centrelines: Vec<Vec<[f64; 3]>>,
}

/// The optical-frame pose of a camera at `eye` looking at `target` (z forward, y down).
pub fn look_at(eye: [f64; 3], target: [f64; 3]) -> Isometry3<f64> {
    let e = Vector3::from(eye);
    let z = (Vector3::from(target) - e).normalize();
    let mut x = z.cross(&Vector3::z());
    if x.norm() < 1e-9 {
        x = Vector3::x();
    }
    let x = x.normalize();
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Isometry3::from_parts(
        Translation3::from(e),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

struct Hit {
    t: f64,
    rgb: [u8; 3],
    point: Option<Vector3<f64>>,
}

fn closer(best: &mut Option<Hit>, h: Hit) {
    if h.t > 0.0 && best.as_ref().is_none_or(|b| h.t < b.t) {
        *best = Some(h);
    }
}

fn plane(o: &Vector3<f64>, d: &Vector3<f64>, z: f64) -> Option<f64> {
    (d.z.abs() > 1e-12).then(|| (z - o.z) / d.z)
}

fn aabb(o: &Vector3<f64>, d: &Vector3<f64>, lo: [f64; 3], hi: [f64; 3]) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 <= t1).then_some(t0)
}

fn sphere(o: &Vector3<f64>, d: &Vector3<f64>, c: [f64; 3], r: f64) -> Option<f64> {
    let oc = o - Vector3::from(c);
    let b = oc.dot(d);
    let disc = b * b - (oc.norm_squared() - r * r);
    (disc >= 0.0).then(|| -b - disc.sqrt())
}

fn jitter(rng: &mut Rng, c: [u8; 3], amount: f64) -> [u8; 3] {
    c.map(|v| (v as f64 + rng.uniform_range(-amount, amount)).clamp(0.0, 255.0) as u8)
}

/// Renders the scene.
///
/// # Example
/// ```
/// let f = lfd_perception::synth::render_frame(&Default::default());
/// assert_eq!((f.cloud.width, f.cloud.height), (640, 480));
/// ```
pub fn render_frame(spec: &SceneSpec) -> SyntheticFrame {
    let mut rng = Rng::seed_from_u64(spec.seed);
    let pose = look_at(spec.camera, spec.look_at);
    let rot = pose.rotation.to_rotation_matrix();
    let o = pose.translation.vector;
    let h = spec.table_z;
    let r = spec.rope_radius;
    let centrelines: Vec<Vec<[f64; 3]>> = spec
        .ropes
        .iter()
        .map(|rope| rope.iter().map(|p| [p[0], p[1], h + r]).collect())
        .collect();
    let [tx0, tx1, ty0, ty1] = spec.table;
    let block = ([0.90, 0.30, h], [1.00, 0.38, h + 0.06]);
    let floor_box = ([0.55, -1.0, 0.0], [0.75, -0.85, 0.10]);
    let ball = ([0.95, 0.35, 1.30], 0.05);
    let specks: Vec<[f64; 2]> = if spec.distractors {
        vec![[0.95, -0.45], [0.48, 0.55], [1.0, 0.1]]
    } else {
        vec![]
    };
    let (cx, cy) = (
        (spec.width as f64 - 1.0) / 2.0,
        (spec.height as f64 - 1.0) / 2.0,
    );
    let step = 32usize;
    let mut data = vec![0u8; spec.width * spec.height * step];
    for v in 0..spec.height {
        for u in 0..spec.width {
            let ray_c = Vector3::new(
                (u as f64 - cx) / spec.focal,
                (v as f64 - cy) / spec.focal,
                1.0,
            )
            .normalize();
            let d = rot * ray_c;
            let mut best: Option<Hit> = None;
            if let Some(t) = plane(&o, &d, h) {
                let p = o + d * t;
                if p.x >= tx0 && p.x <= tx1 && p.y >= ty0 && p.y <= ty1 {
                    let speck = specks
                        .iter()
                        .any(|s| (p.x - s[0]).abs() < 0.0015 && (p.y - s[1]).abs() < 0.0015);
                    let rgb = if speck { [210, 30, 30] } else { [40, 150, 50] };
                    closer(
                        &mut best,
                        Hit {
                            t,
                            rgb: jitter(&mut rng, rgb, 12.0),
                            point: None,
                        },
                    );
                }
            }
            if let Some(t) = plane(&o, &d, 0.0) {
                let p = o + d * t;
                if p.x.hypot(p.y) < 3.0 {
                    closer(
                        &mut best,
                        Hit {
                            t,
                            rgb: [110, 100, 90],
                            point: None,
                        },
                    );
                }
            }
            if spec.distractors {
                if let Some(t) = aabb(&o, &d, block.0, block.1) {
                    closer(
                        &mut best,
                        Hit {
                            t,
                            rgb: jitter(&mut rng, [30, 40, 200], 10.0),
                            point: None,
                        },
                    );
                }
                if let Some(t) = aabb(&o, &d, floor_box.0, floor_box.1) {
                    closer(
                        &mut best,
                        Hit {
                            t,
                            rgb: [210, 30, 30],
                            point: None,
                        },
                    );
                }
                if let Some(t) = sphere(&o, &d, ball.0, ball.1) {
                    closer(
                        &mut best,
                        Hit {
                            t,
                            rgb: [210, 30, 30],
                            point: None,
                        },
                    );
                }
            }
            // The rope: where the ray crosses the plane of the rope's axis, the horizontal
            // distance d to the centreline; inside the tube the surface point above it.
            if let Some(t) = plane(&o, &d, h + r) {
                let a = o + d * t;
                let mut d2 = f64::INFINITY;
                for w in centrelines.iter().flat_map(|c| c.windows(2)) {
                    let (p0, p1) = (w[0], w[1]);
                    let (ex, ey) = (p1[0] - p0[0], p1[1] - p0[1]);
                    let l2 = ex * ex + ey * ey;
                    let s = if l2 > 0.0 {
                        (((a.x - p0[0]) * ex + (a.y - p0[1]) * ey) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let (qx, qy) = (p0[0] + s * ex - a.x, p0[1] + s * ey - a.y);
                    d2 = d2.min(qx * qx + qy * qy);
                }
                if d2 < r * r {
                    let z = h + r + (r * r - d2).sqrt();
                    let p = Vector3::new(a.x, a.y, z);
                    let t_surf = (p - o).norm();
                    closer(
                        &mut best,
                        Hit {
                            t: t_surf,
                            rgb: jitter(&mut rng, spec.rope_rgb, 15.0),
                            point: Some(p),
                        },
                    );
                }
            }
            let px = &mut data[(v * spec.width + u) * step..][..step];
            let dropped = rng.uniform() < spec.dropout;
            let (xyz, rgb) = match (best, dropped) {
                (Some(hit), false) => {
                    let noise = rng.normal() * spec.depth_noise;
                    let p_base = match hit.point {
                        Some(p) => p + d * noise,
                        None => o + d * (hit.t + noise),
                    };
                    let p_cam = pose.inverse_transform_point(&Point3::from(p_base));
                    ([p_cam.x as f32, p_cam.y as f32, p_cam.z as f32], hit.rgb)
                }
                _ => ([f32::NAN; 3], [0, 0, 0]),
            };
            for k in 0..3 {
                px[4 * k..4 * k + 4].copy_from_slice(&xyz[k].to_le_bytes());
            }
            let packed = ((rgb[0] as u32) << 16) | ((rgb[1] as u32) << 8) | rgb[2] as u32;
            px[16..20].copy_from_slice(&packed.to_le_bytes());
        }
    }
    let field = |name: &str, offset: u32| PointField {
        name: name.to_string(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    let cloud = PointCloud2 {
        header: Header {
            stamp: Default::default(),
            frame_id: "head_mount_kinect_rgb_optical_frame".into(),
        },
        height: spec.height as u32,
        width: spec.width as u32,
        fields: vec![
            field("x", 0),
            field("y", 4),
            field("z", 8),
            field("rgb", 16),
        ],
        is_bigendian: false,
        point_step: step as u32,
        row_step: (step * spec.width) as u32,
        data,
        is_dense: false,
    };
    SyntheticFrame {
        cloud,
        base_from_camera: pose,
        centrelines,
    }
}

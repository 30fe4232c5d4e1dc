//! The RGB-D camera: a pinhole (640×480, f = 525 px by default, like the PR2's head Kinect)
//! that ray-casts the table, the rope capsules, the grippers and the robot's links. Pixels that
//! see nothing are NaN. Depth noise grows with the square of the depth, as a structured-light
//! sensor's does.
//!
//! The image is made object by object rather than ray by ray: each capsule's bounding box is
//! projected into the image and only the pixels inside it are tested against it, with a depth
//! buffer; the table is one ray–box test per pixel.
//!
//! The noise of a frame is drawn from the camera's seed and the world's simulated time, not
//! from a running stream: a scene rendered twice at the same simulated time (a frozen,
//! lockstep simulation publishing at wall-clock rates) gives the same frame, so what a client
//! sees does not depend on how many frames were rendered before it looked.

use lfd_cloud::rng::splitmix64;
use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::geometry::{Aabb, Capsule};
use crate::world::World;

/// Intrinsics and noise (`config/sim.yaml`, `camera.*`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraParams {
    /// Image width (px).
    pub width: usize,
    /// Image height (px).
    pub height: usize,
    /// Focal length (px), the same along both axes.
    pub focal: f64,
    /// Depth noise: standard deviation = `depth_noise` · z² (m, with z in m); 0 = none.
    pub depth_noise: f64,
    /// Farthest depth reported (m).
    pub max_range: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            focal: 525.0,
            depth_noise: 0.0015,
            max_range: 4.0,
        }
    }
}

impl CameraParams {
    /// Checks the values.
    ///
    /// # Errors
    /// [`SimError::BadParameter`] naming the first bad value.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |name: &str, value: f64, reason: &str| {
            Err(SimError::BadParameter {
                name: format!("camera.{name}"),
                value,
                reason: reason.into(),
            })
        };
        if !(1..=8192).contains(&self.width) {
            return bad("width", self.width as f64, "must be in 1..=8192");
        }
        if !(1..=8192).contains(&self.height) {
            return bad("height", self.height as f64, "must be in 1..=8192");
        }
        if !(self.focal.is_finite() && self.focal > 0.0) {
            return bad("focal", self.focal, "must be finite and > 0");
        }
        if !(self.depth_noise.is_finite() && self.depth_noise >= 0.0) {
            return bad("depth_noise", self.depth_noise, "must be finite and ≥ 0");
        }
        if !(self.max_range.is_finite() && self.max_range > 0.0) {
            return bad("max_range", self.max_range, "must be finite and > 0");
        }
        Ok(())
    }
}

/// What a pixel sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Surface {
    /// Nothing (NaN point).
    Nothing,
    /// The table top or its sides.
    Table,
    /// The rope.
    Rope,
    /// A gripper or an arm link.
    Robot,
}

impl Surface {
    /// The colour of the surface: green table, red rope, grey robot, black for nothing.
    pub fn colour(self) -> [u8; 3] {
        match self {
            Surface::Nothing => [0, 0, 0],
            Surface::Table => [40, 140, 60],
            Surface::Rope => [200, 30, 30],
            Surface::Robot => [128, 128, 128],
        }
    }
}

/// One organized frame, row-major, in the camera's optical frame (z forward, x right, y down).
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFrame {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Points (m), NaN where nothing was hit.
    pub points: Vec<[f32; 3]>,
    /// Colours.
    pub rgb: Vec<[u8; 3]>,
    /// What each pixel sees.
    pub surface: Vec<Surface>,
}

/// The camera: intrinsics, precomputed unit ray directions and the noise seed.
#[derive(Debug, Clone)]
pub struct Camera {
    /// Parameters.
    pub params: CameraParams,
    rays: Vec<Vector3<f64>>,
    seed: u64,
    depth: Vec<f64>,
    hit: Vec<Surface>,
}

fn ray_box(o: &Vector3<f64>, inv: &Vector3<f64>, b: &Aabb) -> Option<f64> {
    let mut t0 = 0.0f64;
    let mut t1 = f64::INFINITY;
    for k in 0..3 {
        let ta = (b.min[k] - o[k]) * inv[k];
        let tb = (b.max[k] - o[k]) * inv[k];
        let (lo, hi) = if ta < tb { (ta, tb) } else { (tb, ta) };
        t0 = t0.max(lo);
        t1 = t1.min(hi);
        if t0 > t1 {
            return None;
        }
    }
    (t0 > 0.0).then_some(t0)
}

/// First intersection of the ray o + t·d (|d| = 1) with a capsule (Quílez's closed form).
fn ray_capsule(o: &Vector3<f64>, d: &Vector3<f64>, c: &Capsule) -> Option<f64> {
    let ba = c.b - c.a;
    let oa = o - c.a;
    let baba = ba.dot(&ba);
    let bard = ba.dot(d);
    let baoa = ba.dot(&oa);
    let rdoa = d.dot(&oa);
    let oaoa = oa.dot(&oa);
    let r2 = c.radius * c.radius;
    let a = baba - bard * bard;
    let b = baba * rdoa - baoa * bard;
    let cc = baba * oaoa - baoa * baoa - r2 * baba;
    let h = b * b - a * cc;
    if h >= 0.0 && a > 1e-18 {
        let t = (-b - h.sqrt()) / a;
        let y = baoa + t * bard;
        if y > 0.0 && y < baba {
            return (t > 0.0).then_some(t);
        }
    }
    // The end spheres.
    let mut best: Option<f64> = None;
    for centre in [c.a, c.b] {
        let oc = o - centre;
        let b = d.dot(&oc);
        let cc = oc.dot(&oc) - r2;
        let h = b * b - cc;
        if h > 0.0 {
            let t = -b - h.sqrt();
            if t > 0.0 && best.is_none_or(|bt| t < bt) {
                best = Some(t);
            }
        }
    }
    best
}

impl Camera {
    /// A camera with these parameters; `seed` seeds the depth noise.
    ///
    /// # Errors
    /// Invalid parameters.
    pub fn new(params: CameraParams, seed: u64) -> Result<Self, SimError> {
        params.validate()?;
        let (w, h) = (params.width, params.height);
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let mut rays = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                rays.push(
                    Vector3::new(
                        (u as f64 - cx) / params.focal,
                        (v as f64 - cy) / params.focal,
                        1.0,
                    )
                    .normalize(),
                );
            }
        }
        Ok(Self {
            params,
            rays,
            seed,
            depth: vec![f64::INFINITY; w * h],
            hit: vec![Surface::Nothing; w * h],
        })
    }

    /// Projects a camera-frame point to pixel coordinates (None behind the camera).
    fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        if p.z <= 1e-6 {
            return None;
        }
        let (cx, cy) = (
            (self.params.width as f64 - 1.0) / 2.0,
            (self.params.height as f64 - 1.0) / 2.0,
        );
        Some((
            self.params.focal * p.x / p.z + cx,
            self.params.focal * p.y / p.z + cy,
        ))
    }

    /// Renders the world seen from `camera_pose` (the optical frame's pose in the world).
    ///
    /// # Returns
    /// The organized frame in the optical frame.
    pub fn render(&mut self, world: &World, camera_pose: &Isometry3<f64>) -> CameraFrame {
        let (w, h) = (self.params.width, self.params.height);
        let to_cam = camera_pose.inverse();
        let o_w = camera_pose.translation.vector;
        let rot = camera_pose.rotation;
        self.depth.iter_mut().for_each(|d| *d = f64::INFINITY);
        self.hit.iter_mut().for_each(|s| *s = Surface::Nothing);
        // The table: the top plane for every pixel looking down, the full slab test only
        // for rays that miss the top (they may still hit a side).
        if world.table_enabled {
            let table = world.table.aabb();
            let m = rot.to_rotation_matrix();
            let m = m.matrix();
            let (x0, x1, y0, y1) = (table.min.x, table.max.x, table.min.y, table.max.y);
            let above = o_w.z > table.max.z;
            for (k, ray) in self.rays.iter().enumerate() {
                let dz = m[(2, 0)] * ray.x + m[(2, 1)] * ray.y + m[(2, 2)] * ray.z;
                if above && dz < 0.0 {
                    let t = (table.max.z - o_w.z) / dz;
                    let dx = m[(0, 0)] * ray.x + m[(0, 1)] * ray.y + m[(0, 2)] * ray.z;
                    let dy = m[(1, 0)] * ray.x + m[(1, 1)] * ray.y + m[(1, 2)] * ray.z;
                    let (px, py) = (o_w.x + t * dx, o_w.y + t * dy);
                    if px >= x0 && px <= x1 && py >= y0 && py <= y1 {
                        self.depth[k] = t;
                        self.hit[k] = Surface::Table;
                        continue;
                    }
                    if t > self.params.max_range * 2.0 {
                        continue;
                    }
                }
                let d_w = rot * ray;
                let inv = Vector3::new(1.0 / d_w.x, 1.0 / d_w.y, 1.0 / d_w.z);
                if let Some(t) = ray_box(&o_w, &inv, &table) {
                    self.depth[k] = t;
                    self.hit[k] = Surface::Table;
                }
            }
        }
        // Capsules, each over the pixels of its projected bounding box.
        let mut caps: Vec<(Capsule, Surface)> = Vec::with_capacity(world.rope.x.len() + 32);
        for s in world.rope.x.windows(2) {
            caps.push((
                Capsule::new(s[0], s[1], world.rope.params.radius),
                Surface::Rope,
            ));
        }
        for g in &world.grippers {
            for c in g.colliders(&g.pose, g.opening) {
                caps.push((c, Surface::Robot));
            }
        }
        for ob in &world.obstacles {
            caps.push((ob.now, Surface::Robot));
        }
        for (cap, surface) in &caps {
            let a = (to_cam * Point3::from(cap.a)).coords;
            let b = (to_cam * Point3::from(cap.b)).coords;
            let c_cam = Capsule::new(a, b, cap.radius);
            let r = cap.radius;
            let (lo, hi) = (
                a.inf(&b) - Vector3::repeat(r),
                a.sup(&b) + Vector3::repeat(r),
            );
            if hi.z <= 1e-3 {
                continue; // wholly behind the camera
            }
            let (u0, u1, v0, v1) = if lo.z <= 1e-3 {
                (0, w - 1, 0, h - 1) // reaches behind the image plane: test every pixel
            } else {
                let mut us = (f64::INFINITY, f64::NEG_INFINITY);
                let mut vs = (f64::INFINITY, f64::NEG_INFINITY);
                for corner in 0..8 {
                    let p = Vector3::new(
                        if corner & 1 == 0 { lo.x } else { hi.x },
                        if corner & 2 == 0 { lo.y } else { hi.y },
                        if corner & 4 == 0 { lo.z } else { hi.z },
                    );
                    if let Some((u, v)) = self.project(&p) {
                        us = (us.0.min(u), us.1.max(u));
                        vs = (vs.0.min(v), vs.1.max(v));
                    }
                }
                if us.1 < 0.0 || vs.1 < 0.0 || us.0 > (w - 1) as f64 || vs.0 > (h - 1) as f64 {
                    continue;
                }
                (
                    us.0.floor().max(0.0) as usize,
                    (us.1.ceil() as usize).min(w - 1),
                    vs.0.floor().max(0.0) as usize,
                    (vs.1.ceil() as usize).min(h - 1),
                )
            };
            let origin = Vector3::zeros();
            for v in v0..=v1 {
                for u in u0..=u1 {
                    let k = v * w + u;
                    if let Some(t) = ray_capsule(&origin, &self.rays[k], &c_cam) {
                        if t < self.depth[k] {
                            self.depth[k] = t;
                            self.hit[k] = *surface;
                        }
                    }
                }
            }
        }
        // Points in the optical frame, with noise on the depth.
        let mut points = Vec::with_capacity(w * h);
        let mut rgb = Vec::with_capacity(w * h);
        let noise = self.params.depth_noise;
        // A fast normal deviate per pixel: the Irwin–Hall sum of four 16-bit uniforms from a
        // xorshift stream seeded from the camera's seed and the simulated time in
        // microseconds (variance matched to 1).
        let mut micros = (world.time * 1e6).round() as u64;
        let mut key = self.seed ^ splitmix64(&mut micros);
        let mut state = splitmix64(&mut key) | 1;
        let mut normal = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let s = (state & 0xffff)
                + ((state >> 16) & 0xffff)
                + ((state >> 32) & 0xffff)
                + (state >> 48);
            (s as f64 / 65535.0 - 2.0) * 3f64.sqrt()
        };
        for k in 0..w * h {
            let ray = &self.rays[k];
            let t = self.depth[k];
            let z = t * ray.z;
            if self.hit[k] == Surface::Nothing || z > self.params.max_range {
                self.hit[k] = Surface::Nothing;
                points.push([f32::NAN; 3]);
                rgb.push(Surface::Nothing.colour());
                continue;
            }
            let z_noisy = if noise > 0.0 {
                z + noise * z * z * normal()
            } else {
                z
            };
            let p = ray * (z_noisy / ray.z);
            points.push([p.x as f32, p.y as f32, p.z as f32]);
            rgb.push(self.hit[k].colour());
        }
        CameraFrame {
            width: w,
            height: h,
            points,
            rgb,
            surface: self.hit.clone(),
        }
    }
}

/// The optical-frame pose of a camera at `eye` looking at `target` with image-up closest to
/// world +z (x right, y down, z forward).
pub fn look_at(eye: Vector3<f64>, target: Vector3<f64>) -> Isometry3<f64> {
    let z = (target - eye).normalize();
    let x0 = z.cross(&Vector3::z());
    let x = if x0.norm() < 1e-9 {
        Vector3::x()
    } else {
        x0.normalize()
    };
    let y = z.cross(&x);
    let rot =
        nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        nalgebra::Translation3::from(eye),
        nalgebra::UnitQuaternion::from_rotation_matrix(&rot),
    )
}

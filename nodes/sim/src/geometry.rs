//! Small geometric primitives the physics and the camera share: closest points of two
//! segments, capsules, axis-aligned boxes.

use nalgebra::{Point3, Vector3};

/// Closest points of segments `p0 p1` and `q0 q1`: parameters (s, t) in [0, 1] with
/// `p0 + s (p1 − p0)` and `q0 + t (q1 − q0)` closest (Ericson, *Real-Time Collision
/// Detection*, §5.1.9).
///
/// # Example
/// ```
/// use lfd_sim::geometry::closest_segment_params;
/// use nalgebra::Vector3;
/// let (s, t) = closest_segment_params(
///     &Vector3::new(-1.0, 0.0, 0.0), &Vector3::new(1.0, 0.0, 0.0),
///     &Vector3::new(0.5, -1.0, 1.0), &Vector3::new(0.5, 1.0, 1.0),
/// );
/// assert!((s - 0.75).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
/// ```
pub fn closest_segment_params(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> (f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    const EPS: f64 = 1e-18;
    if a <= EPS && e <= EPS {
        return (0.0, 0.0);
    }
    if a <= EPS {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= EPS {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > EPS * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Distance between segments `p0 p1` and `q0 q1`.
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let (s, t) = closest_segment_params(p0, p1, q0, q1);
    ((p0 + (p1 - p0) * s) - (q0 + (q1 - q0) * t)).norm()
}

/// A capsule: the points within `radius` of the segment `a b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// One end of the axis.
    pub a: Vector3<f64>,
    /// The other end of the axis.
    pub b: Vector3<f64>,
    /// Radius.
    pub radius: f64,
}

impl Capsule {
    /// The capsule a fraction `t` of the way from `self` to `other` (each end moved along a
    /// straight line; `self`'s radius).
    ///
    /// ```
    /// use lfd_sim::geometry::Capsule;
    /// use nalgebra::Vector3;
    /// let c = Capsule::new(Vector3::zeros(), Vector3::x(), 0.1);
    /// let d = Capsule::new(Vector3::z(), Vector3::x() + Vector3::z(), 0.1);
    /// assert_eq!(c.lerp(&d, 0.25).a, Vector3::new(0.0, 0.0, 0.25));
    /// ```
    pub fn lerp(&self, other: &Capsule, t: f64) -> Capsule {
        Capsule {
            a: self.a + (other.a - self.a) * t,
            b: self.b + (other.b - self.b) * t,
            radius: self.radius,
        }
    }

    /// A capsule from two points and a radius.
    pub fn new(a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Self {
        Self { a, b, radius }
    }

    /// The capsule transformed by a rigid motion.
    pub fn transformed(&self, t: &nalgebra::Isometry3<f64>) -> Self {
        Self {
            a: (t * Point3::from(self.a)).coords,
            b: (t * Point3::from(self.b)).coords,
            radius: self.radius,
        }
    }

    /// A bounding sphere (centre, radius).
    pub fn bounding_sphere(&self) -> (Vector3<f64>, f64) {
        (
            (self.a + self.b) * 0.5,
            (self.b - self.a).norm() * 0.5 + self.radius,
        )
    }
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vector3<f64>,
    /// Maximum corner.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The point of the box closest to `p` (p itself when inside).
    pub fn closest_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            p.x.clamp(self.min.x, self.max.x),
            p.y.clamp(self.min.y, self.max.y),
            p.z.clamp(self.min.z, self.max.z),
        )
    }

    /// Whether `p` is inside (or on) the box.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|k| p[k] >= self.min[k] && p[k] <= self.max[k])
    }
}

/// A rigid obstacle capsule with its pose at the start of the step (for friction against a
/// moving link). [`World::step`](crate::world::World::step) moves it from `before` to `now` over the step, a part in each
/// substep, as it moves the grippers: the rope a link touches moves no faster than the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingCapsule {
    /// Where the capsule is at the end of the step.
    pub now: Capsule,
    /// Where it was at the start of the step.
    pub before: Capsule,
}

impl MovingCapsule {
    /// The part of its motion from fraction `t0` to fraction `t1` of the step (0: `before`,
    /// 1: `now`), as a motion of its own.
    ///
    /// ```
    /// use lfd_sim::geometry::{Capsule, MovingCapsule};
    /// use nalgebra::Vector3;
    /// let c = |x: f64| Capsule::new(Vector3::new(x, 0.0, 0.0), Vector3::new(x, 1.0, 0.0), 0.1);
    /// let m = MovingCapsule { before: c(0.0), now: c(1.0) };
    /// let p = m.part(0.25, 0.5);
    /// assert_eq!((p.before.a.x, p.now.a.x), (0.25, 0.5));
    /// ```
    pub fn part(&self, t0: f64, t1: f64) -> MovingCapsule {
        MovingCapsule {
            before: self.before.lerp(&self.now, t0),
            now: self.before.lerp(&self.now, t1),
        }
    }
}

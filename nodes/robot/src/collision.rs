//! Collision geometry: link primitives, environment obstacles and signed-distance queries
//! (parry3d-f64 GJK/EPA).
//!
//! TrajOpt (Schulman et al. 2013, §IV) linearizes the signed distance `sd` between a link
//! and an obstacle at the closest points: `sd(θ) ≈ sd(θ₀) + n̂ᵀ J_p(θ₀) (θ − θ₀)` with `n̂`
//! the unit normal from the obstacle toward the link and `J_p` the Jacobian of the contact
//! point on the link. [`Contact::normal`] points from the link toward the obstacle, so the
//! gradient is `−normalᵀ J_p`.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose as PPose, Rotation as PRot, Vector as PVec};
use parry3d_f64::shape::SharedShape;

use crate::RobotError;

/// A convex collision primitive in its own frame. Cylinders and capsules have their axis
/// along z (as in URDF); `length` of a capsule is the length of its cylindrical part.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Primitive {
    /// Axis-aligned box centred at the origin.
    Box {
        /// Half the side lengths.
        half_extents: Vector3<f64>,
    },
    /// Sphere centred at the origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// Cylinder along z, centred at the origin.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length along z.
        length: f64,
    },
    /// Capsule along z, centred at the origin.
    Capsule {
        /// Radius.
        radius: f64,
        /// Distance between the centres of the end spheres.
        length: f64,
    },
}

impl Primitive {
    /// Checks the dimensions and builds the parry shape with the extra rotation that maps
    /// parry's y-axis primitives onto z.
    fn to_parry(self) -> Result<(SharedShape, Isometry3<f64>), String> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        match self {
            Primitive::Box { half_extents: h } => {
                if !(ok(h.x) && ok(h.y) && ok(h.z)) {
                    return Err(format!("box half extents {h:?} must be finite and ≥ 0"));
                }
                Ok((SharedShape::cuboid(h.x, h.y, h.z), Isometry3::identity()))
            }
            Primitive::Sphere { radius } => {
                if !(ok(radius) && radius > 0.0) {
                    return Err(format!("sphere radius {radius} must be finite and > 0"));
                }
                Ok((SharedShape::ball(radius), Isometry3::identity()))
            }
            Primitive::Cylinder { radius, length } => {
                if !(ok(radius) && radius > 0.0 && ok(length)) {
                    return Err(format!(
                        "cylinder radius {radius} / length {length} invalid"
                    ));
                }
                // parry's cylinder runs along y: rotate it by +90° about x (y → z).
                let fix = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                Ok((SharedShape::cylinder(length * 0.5, radius), fix))
            }
            Primitive::Capsule { radius, length } => {
                if !(ok(radius) && radius > 0.0 && ok(length)) {
                    return Err(format!("capsule radius {radius} / length {length} invalid"));
                }
                Ok((
                    SharedShape::capsule_z(length * 0.5, radius),
                    Isometry3::identity(),
                ))
            }
        }
    }

    /// The radius of a sphere about the primitive's origin that contains it.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Primitive::Box { half_extents } => half_extents.norm(),
            Primitive::Sphere { radius } => radius,
            Primitive::Cylinder { radius, length } => radius.hypot(0.5 * length),
            Primitive::Capsule { radius, length } => radius + 0.5 * length,
        }
    }

    /// A short name for messages (`box`, `sphere`, `cylinder`, `capsule`).
    pub fn kind(&self) -> &'static str {
        match self {
            Primitive::Box { .. } => "box",
            Primitive::Sphere { .. } => "sphere",
            Primitive::Cylinder { .. } => "cylinder",
            Primitive::Capsule { .. } => "capsule",
        }
    }
}

/// A collision primitive rigidly attached to a link.
#[derive(Clone)]
pub struct LinkShape {
    /// The link index.
    pub link: usize,
    /// The primitive's pose in the link frame.
    pub origin: Isometry3<f64>,
    /// The primitive.
    pub primitive: Primitive,
    shape: SharedShape,
    fix: Isometry3<f64>,
}

impl std::fmt::Debug for LinkShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkShape")
            .field("link", &self.link)
            .field("origin", &self.origin)
            .field("primitive", &self.primitive)
            .finish()
    }
}

impl LinkShape {
    /// A primitive attached to link `link` at `origin` (link frame).
    ///
    /// # Errors
    /// A message if the primitive's dimensions are invalid.
    pub fn new(link: usize, origin: Isometry3<f64>, primitive: Primitive) -> Result<Self, String> {
        let (shape, fix) = primitive.to_parry()?;
        Ok(Self {
            link,
            origin,
            primitive,
            shape,
            fix,
        })
    }
}

impl LinkShape {
    /// The centre (root frame) and radius of a sphere containing the primitive, for a cheap
    /// broad phase before [`signed_distance`] / [`shape_distance`].
    pub fn bounding_sphere(&self, link_pose: &Isometry3<f64>) -> (Point3<f64>, f64) {
        let c = link_pose * self.origin * Point3::origin();
        (c, self.primitive.bounding_radius())
    }
}

/// An environment object (table, obstacle) in the robot's root frame.
#[derive(Clone)]
pub struct Obstacle {
    /// A name for messages (e.g. `table`).
    pub name: String,
    /// The primitive's pose in the root frame.
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub primitive: Primitive,
    shape: SharedShape,
    fix: Isometry3<f64>,
}

impl std::fmt::Debug for Obstacle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Obstacle")
            .field("name", &self.name)
            .field("pose", &self.pose)
            .field("primitive", &self.primitive)
            .finish()
    }
}

impl Obstacle {
    /// An obstacle.
    ///
    /// # Errors
    /// [`RobotError::BadGeometry`] if the primitive's dimensions or the pose are invalid.
    pub fn new(
        name: impl Into<String>,
        pose: Isometry3<f64>,
        primitive: Primitive,
    ) -> Result<Self, RobotError> {
        let name = name.into();
        let finite = pose.translation.vector.iter().all(|v| v.is_finite())
            && pose.rotation.coords.iter().all(|v| v.is_finite());
        if !finite {
            return Err(RobotError::BadGeometry {
                link: name,
                message: "non-finite obstacle pose".into(),
            });
        }
        let (shape, fix) = primitive.to_parry().map_err(|m| RobotError::BadGeometry {
            link: name.clone(),
            message: m,
        })?;
        Ok(Self {
            name,
            pose,
            primitive,
            shape,
            fix,
        })
    }

    /// An axis-aligned box obstacle from its centre and full size (root frame).
    ///
    /// # Errors
    /// [`RobotError::BadGeometry`] for non-finite or negative values.
    ///
    /// # Example
    /// ```
    /// let table = lfd_robot::Obstacle::aabb("table", [0.75, 0.0, 0.7], [0.8, 1.2, 0.04]).unwrap();
    /// assert_eq!(table.primitive.kind(), "box");
    /// ```
    pub fn aabb(
        name: impl Into<String>,
        center: [f64; 3],
        size: [f64; 3],
    ) -> Result<Self, RobotError> {
        Self::new(
            name,
            Isometry3::translation(center[0], center[1], center[2]),
            Primitive::Box {
                half_extents: Vector3::from(size) * 0.5,
            },
        )
    }
}

impl Obstacle {
    /// The centre and radius of a sphere containing the obstacle.
    pub fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        (
            self.pose * Point3::origin(),
            self.primitive.bounding_radius(),
        )
    }
}

/// The closest points between a link primitive and an obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Signed distance, metres: positive when separated, negative when penetrating.
    pub distance: f64,
    /// The point on the link primitive, root frame.
    pub point_on_link: Point3<f64>,
    /// The point on the obstacle, root frame.
    pub point_on_obstacle: Point3<f64>,
    /// Unit normal from the link toward the obstacle, root frame (moving the link along
    /// `−normal` increases the distance).
    pub normal: Vector3<f64>,
}

fn to_parry(iso: &Isometry3<f64>) -> PPose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    PPose::from_parts(
        PVec::new(t.x, t.y, t.z),
        PRot::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// The signed distance between a link primitive and an obstacle, if it is below
/// `max_distance`.
///
/// # Arguments
/// * `shape` - the link primitive.
/// * `link_pose` - the pose of `shape.link` in the root frame.
/// * `obstacle` - the obstacle.
/// * `max_distance` - contacts farther apart are not reported.
///
/// # Returns
/// The contact, or `None` when the distance exceeds `max_distance`.
///
/// # Errors
/// [`RobotError::UnsupportedQuery`] if parry cannot compute the pair.
pub fn signed_distance(
    shape: &LinkShape,
    link_pose: &Isometry3<f64>,
    obstacle: &Obstacle,
    max_distance: f64,
) -> Result<Option<Contact>, RobotError> {
    let p1 = to_parry(&(link_pose * shape.origin * shape.fix));
    let p2 = to_parry(&(obstacle.pose * obstacle.fix));
    let c = parry3d_f64::query::contact(
        &p1,
        shape.shape.as_ref(),
        &p2,
        obstacle.shape.as_ref(),
        max_distance.max(0.0),
    )
    .map_err(|_| RobotError::UnsupportedQuery {
        a: shape.primitive.kind().to_string(),
        b: obstacle.primitive.kind().to_string(),
    })?;
    Ok(c.and_then(|c| {
        let n = Vector3::new(c.normal1.x, c.normal1.y, c.normal1.z);
        (c.dist <= max_distance).then(|| Contact {
            distance: c.dist,
            point_on_link: Point3::new(c.point1.x, c.point1.y, c.point1.z),
            point_on_obstacle: Point3::new(c.point2.x, c.point2.y, c.point2.z),
            normal: n,
        })
    }))
}

/// The signed distance between two link primitives (self-collision), if it is below
/// `max_distance`. In the returned [`Contact`], `point_on_link` lies on `a`,
/// `point_on_obstacle` on `b`, and `normal` points from `a` toward `b`.
///
/// # Arguments
/// * `a`, `pose_a` - the first primitive and the pose of its link (root frame).
/// * `b`, `pose_b` - the second primitive and the pose of its link.
/// * `max_distance` - contacts farther apart are not reported.
///
/// # Errors
/// [`RobotError::UnsupportedQuery`] if parry cannot compute the pair.
pub fn shape_distance(
    a: &LinkShape,
    pose_a: &Isometry3<f64>,
    b: &LinkShape,
    pose_b: &Isometry3<f64>,
    max_distance: f64,
) -> Result<Option<Contact>, RobotError> {
    let p1 = to_parry(&(pose_a * a.origin * a.fix));
    let p2 = to_parry(&(pose_b * b.origin * b.fix));
    let c = parry3d_f64::query::contact(
        &p1,
        a.shape.as_ref(),
        &p2,
        b.shape.as_ref(),
        max_distance.max(0.0),
    )
    .map_err(|_| RobotError::UnsupportedQuery {
        a: a.primitive.kind().to_string(),
        b: b.primitive.kind().to_string(),
    })?;
    Ok(c.and_then(|c| {
        (c.dist <= max_distance).then(|| Contact {
            distance: c.dist,
            point_on_link: Point3::new(c.point1.x, c.point1.y, c.point1.z),
            point_on_obstacle: Point3::new(c.point2.x, c.point2.y, c.point2.z),
            normal: Vector3::new(c.normal1.x, c.normal1.y, c.normal1.z),
        })
    }))
}

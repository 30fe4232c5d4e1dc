//! The robot model data: links, joints, limits and collision primitives, loaded from a URDF.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::collision::{LinkShape, Primitive};
use crate::RobotError;

/// The kind of a movable joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum JointKind {
    /// Rotation about the axis within `[lower, upper]`.
    Revolute,
    /// Rotation about the axis without position limits (angles wrap around).
    Continuous,
    /// Translation along the axis within `[lower, upper]`.
    Prismatic,
}

/// A movable (revolute, continuous or prismatic), non-mimic joint: one entry of a
/// configuration vector.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The URDF joint name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// Lower position limit (rad or m); `-inf` for continuous joints.
    pub lower: f64,
    /// Upper position limit (rad or m); `+inf` for continuous joints.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s); `+inf` if the URDF gives none (0 or missing).
    pub velocity: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
    /// The joint's parent link index.
    pub parent_link: usize,
    /// The joint's child link index.
    pub child_link: usize,
}

impl JointInfo {
    /// Whether the joint has no position limits (continuous).
    pub fn is_continuous(&self) -> bool {
        self.kind == JointKind::Continuous
    }

    /// Clamps a position into the limits (continuous joints are returned unchanged).
    pub fn clamp(&self, q: f64) -> f64 {
        if self.is_continuous() {
            q
        } else {
            q.clamp(self.lower, self.upper)
        }
    }
}

/// How a tree joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Motion {
    /// Rigid.
    Fixed,
    /// Rotation by `multiplier * q[var] + offset` about the axis.
    Revolute {
        var: usize,
        multiplier: f64,
        offset: f64,
    },
    /// Translation by `multiplier * q[var] + offset` along the axis.
    Prismatic {
        var: usize,
        multiplier: f64,
        offset: f64,
    },
}

/// One URDF joint, as the kinematic tree uses it.
#[derive(Debug, Clone)]
pub(crate) struct TreeJoint {
    pub(crate) name: String,
    pub(crate) parent: usize,
    pub(crate) origin: Isometry3<f64>,
    pub(crate) axis: Unit<Vector3<f64>>,
    pub(crate) motion: Motion,
}

/// A robot model loaded from a URDF: the link tree, the movable joints and the collision
/// primitives.
///
/// Links are indexed in topological order (every parent before its children; index 0 is the
/// root). A *configuration* is a slice with one value per movable non-mimic joint, in the
/// order of [`RobotModel::joints`]; mimic joints follow their leader
/// (`q = multiplier * q_leader + offset`).
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub(crate) name: String,
    pub(crate) link_names: Vec<String>,
    pub(crate) link_index: HashMap<String, usize>,
    /// For each link, the joint that moves it (None for the root).
    pub(crate) parent_joint: Vec<Option<TreeJoint>>,
    pub(crate) joints: Vec<JointInfo>,
    pub(crate) joint_index: HashMap<String, usize>,
    pub(crate) mimic_names: Vec<String>,
    pub(crate) shapes: Vec<LinkShape>,
    pub(crate) skipped_meshes: Vec<String>,
}

fn finite3(v: [f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn pose_to_iso(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

impl RobotModel {
    /// Loads a URDF file.
    ///
    /// # Arguments
    /// * `path` - the URDF file (plain URDF, not xacro).
    ///
    /// # Returns
    /// The model.
    ///
    /// # Errors
    /// [`RobotError::Urdf`] if the file cannot be read or parsed, or any error of
    /// [`RobotModel::from_urdf_string`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Urdf {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Loads a URDF document from a string (e.g. the `robot_description` parameter).
    ///
    /// # Arguments
    /// * `urdf` - the URDF XML text.
    ///
    /// # Returns
    /// The model.
    ///
    /// # Errors
    /// [`RobotError::Urdf`] for unparsable XML; [`RobotError::BadRoot`],
    /// [`RobotError::MultipleParents`], [`RobotError::NotATree`], [`RobotError::DuplicateName`]
    /// for a malformed tree; [`RobotError::UnsupportedJoint`], [`RobotError::BadAxis`],
    /// [`RobotError::BadJoint`], [`RobotError::BadMimic`] for bad joints;
    /// [`RobotError::BadGeometry`] for invalid collision primitives.
    ///
    /// # Example
    /// ```
    /// let urdf = r#"<robot name="r">
    ///   <link name="base"/><link name="tip"/>
    ///   <joint name="j" type="revolute"><parent link="base"/><child link="tip"/>
    ///     <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="2"/></joint>
    /// </robot>"#;
    /// let model = lfd_robot::RobotModel::from_urdf_string(urdf).unwrap();
    /// assert_eq!(model.joints().len(), 1);
    /// assert_eq!(model.joints()[0].velocity, 2.0);
    /// ```
    pub fn from_urdf_string(urdf: &str) -> Result<Self, RobotError> {
        Self::parse(urdf, "<string>")
    }

    fn parse(text: &str, source_name: &str) -> Result<Self, RobotError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| RobotError::Urdf {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf(&robot)
    }

    /// Builds the model from a parsed urdf-rs robot.
    ///
    /// # Arguments
    /// * `robot` - the parsed URDF.
    ///
    /// # Returns
    /// The model.
    ///
    /// # Errors
    /// As [`RobotModel::from_urdf_string`], except [`RobotError::Urdf`].
    pub fn from_urdf(robot: &urdf_rs::Robot) -> Result<Self, RobotError> {
        if robot.links.is_empty() {
            return Err(RobotError::NoLinks);
        }
        let mut urdf_link: HashMap<&str, usize> = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if urdf_link.insert(l.name.as_str(), i).is_some() {
                return Err(RobotError::DuplicateName {
                    what: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut seen_joint: HashMap<&str, usize> = HashMap::new();
        let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()]; // urdf joint idx
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()]; // urdf joint idxs
        for (ji, j) in robot.joints.iter().enumerate() {
            if seen_joint.insert(j.name.as_str(), ji).is_some() {
                return Err(RobotError::DuplicateName {
                    what: "joint",
                    name: j.name.clone(),
                });
            }
            let p = *urdf_link
                .get(j.parent.link.as_str())
                .ok_or_else(|| RobotError::UnknownLink(j.parent.link.clone()))?;
            let c = *urdf_link
                .get(j.child.link.as_str())
                .ok_or_else(|| RobotError::UnknownLink(j.child.link.clone()))?;
            if parent_of[c].is_some() {
                return Err(RobotError::MultipleParents {
                    link: j.child.link.clone(),
                });
            }
            parent_of[c] = Some(ji);
            children[p].push(ji);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&i| parent_of[i].is_none())
            .collect();
        if roots.len() != 1 {
            return Err(RobotError::BadRoot {
                roots: roots.iter().map(|&i| robot.links[i].name.clone()).collect(),
            });
        }
        // Topological order (depth first from the root, children in URDF order).
        let mut order: Vec<usize> = Vec::with_capacity(robot.links.len());
        let mut stack = vec![roots[0]];
        while let Some(l) = stack.pop() {
            order.push(l);
            for &ji in children[l].iter().rev() {
                if let Some(&c) = urdf_link.get(robot.joints[ji].child.link.as_str()) {
                    stack.push(c);
                }
            }
            if order.len() > robot.links.len() {
                break;
            }
        }
        if order.len() != robot.links.len() {
            let mut reached = vec![false; robot.links.len()];
            for &l in &order {
                reached[l] = true;
            }
            return Err(RobotError::NotATree {
                links: (0..robot.links.len())
                    .filter(|&i| !reached[i])
                    .map(|i| robot.links[i].name.clone())
                    .collect(),
            });
        }
        let mut new_index = vec![0usize; robot.links.len()];
        for (k, &l) in order.iter().enumerate() {
            new_index[l] = k;
        }
        let link_names: Vec<String> = order.iter().map(|&l| robot.links[l].name.clone()).collect();
        let link_index: HashMap<String, usize> = link_names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();

        // Movable, non-mimic joints in URDF order.
        let mut joints: Vec<JointInfo> = Vec::new();
        let mut joint_index: HashMap<String, usize> = HashMap::new();
        for j in &robot.joints {
            check_joint_numbers(j)?;
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => continue,
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                ref other => {
                    return Err(RobotError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            };
            if j.mimic.is_some() {
                continue;
            }
            let (lower, upper) = if kind == JointKind::Continuous {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (j.limit.lower, j.limit.upper)
            };
            if kind != JointKind::Continuous && (lower > upper || lower.is_nan() || upper.is_nan())
            {
                return Err(RobotError::BadJoint {
                    joint: j.name.clone(),
                    message: format!("lower limit {lower} above upper limit {upper}"),
                });
            }
            let velocity = if j.limit.velocity > 0.0 {
                j.limit.velocity
            } else {
                f64::INFINITY
            };
            joint_index.insert(j.name.clone(), joints.len());
            joints.push(JointInfo {
                name: j.name.clone(),
                kind,
                lower,
                upper,
                velocity,
                effort: j.limit.effort,
                parent_link: urdf_link
                    .get(j.parent.link.as_str())
                    .map_or(0, |&l| new_index[l]),
                child_link: urdf_link
                    .get(j.child.link.as_str())
                    .map_or(0, |&l| new_index[l]),
            });
        }

        let mut parent_joint: Vec<Option<TreeJoint>> = vec![None; link_names.len()];
        let mut mimic_names = Vec::new();
        for j in &robot.joints {
            let c = urdf_link
                .get(j.child.link.as_str())
                .map_or(0, |&l| new_index[l]);
            let p = urdf_link
                .get(j.parent.link.as_str())
                .map_or(0, |&l| new_index[l]);
            let axis_raw = Vector3::from(j.axis.xyz.0);
            let axis = if j.joint_type == urdf_rs::JointType::Fixed {
                Vector3::x_axis()
            } else {
                let n = axis_raw.norm();
                if n <= 1e-9 || !n.is_finite() {
                    return Err(RobotError::BadAxis {
                        joint: j.name.clone(),
                        axis: j.axis.xyz.0,
                    });
                }
                Unit::new_normalize(axis_raw)
            };
            let (var, multiplier, offset) =
                match &j.mimic {
                    None => (joint_index.get(&j.name).copied(), 1.0, 0.0),
                    Some(m) => {
                        mimic_names.push(j.name.clone());
                        let var = joint_index.get(&m.joint).copied().ok_or_else(|| {
                            RobotError::BadMimic {
                                joint: j.name.clone(),
                                target: m.joint.clone(),
                            }
                        })?;
                        let mult = m.multiplier.unwrap_or(1.0);
                        let off = m.offset.unwrap_or(0.0);
                        if !mult.is_finite() || !off.is_finite() {
                            return Err(RobotError::BadJoint {
                                joint: j.name.clone(),
                                message: "non-finite mimic multiplier or offset".into(),
                            });
                        }
                        (Some(var), mult, off)
                    }
                };
            let motion = match (&j.joint_type, var) {
                (urdf_rs::JointType::Fixed, _) => Motion::Fixed,
                (urdf_rs::JointType::Prismatic, Some(var)) => Motion::Prismatic {
                    var,
                    multiplier,
                    offset,
                },
                (_, Some(var)) => Motion::Revolute {
                    var,
                    multiplier,
                    offset,
                },
                (_, None) => Motion::Fixed,
            };
            parent_joint[c] = Some(TreeJoint {
                name: j.name.clone(),
                parent: p,
                origin: pose_to_iso(&j.origin),
                axis,
                motion,
            });
        }

        let mut shapes = Vec::new();
        let mut skipped_meshes = Vec::new();
        for (k, &l) in order.iter().enumerate() {
            let link = &robot.links[l];
            for col in &link.collision {
                let what = || format!("{} collision", link.name);
                let prim = match &col.geometry {
                    urdf_rs::Geometry::Box { size } => Primitive::Box {
                        half_extents: Vector3::from(size.0) * 0.5,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Primitive::Sphere { radius: *radius },
                    urdf_rs::Geometry::Cylinder { radius, length } => Primitive::Cylinder {
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Primitive::Capsule {
                        radius: *radius,
                        length: *length,
                    },
                    urdf_rs::Geometry::Mesh { filename, .. } => {
                        skipped_meshes.push(format!("{}: {filename}", link.name));
                        continue;
                    }
                };
                if !finite3(col.origin.xyz.0) || !finite3(col.origin.rpy.0) {
                    return Err(RobotError::BadGeometry {
                        link: link.name.clone(),
                        message: format!("{}: non-finite origin", what()),
                    });
                }
                let shape = LinkShape::new(k, pose_to_iso(&col.origin), prim).map_err(|m| {
                    RobotError::BadGeometry {
                        link: link.name.clone(),
                        message: m,
                    }
                })?;
                shapes.push(shape);
            }
        }

        Ok(Self {
            name: robot.name.clone(),
            link_names,
            link_index,
            parent_joint,
            joints,
            joint_index,
            mimic_names,
            shapes,
            skipped_meshes,
        })
    }

    /// The robot's name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The movable, non-mimic joints: the entries of a configuration vector, in URDF order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// The number of configuration variables (movable, non-mimic joints).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The names of the mimic joints (they follow other joints and are not configuration
    /// variables).
    pub fn mimic_joint_names(&self) -> &[String] {
        &self.mimic_names
    }

    /// The index of a movable, non-mimic joint in a configuration vector.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`] if there is no such joint.
    pub fn joint_index(&self, name: &str) -> Result<usize, RobotError> {
        self.joint_index
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::UnknownJoint(name.to_string()))
    }

    /// The joint named `name`.
    ///
    /// # Errors
    /// [`RobotError::UnknownJoint`] if there is no such movable, non-mimic joint.
    pub fn joint(&self, name: &str) -> Result<&JointInfo, RobotError> {
        Ok(&self.joints[self.joint_index(name)?])
    }

    /// All link names, in topological order (index 0 is the root).
    pub fn link_names(&self) -> &[String] {
        &self.link_names
    }

    /// The name of link `index`, if it exists.
    pub fn link_name(&self, index: usize) -> Option<&str> {
        self.link_names.get(index).map(String::as_str)
    }

    /// The root link's name (e.g. `base_footprint`).
    pub fn root_link(&self) -> &str {
        self.link_names.first().map_or("", String::as_str)
    }

    /// The index of a link.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] if there is no such link.
    pub fn link_index(&self, name: &str) -> Result<usize, RobotError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink(name.to_string()))
    }

    /// The parent link of link `index` (None for the root or an index out of range).
    pub fn parent_link(&self, index: usize) -> Option<usize> {
        self.parent_joint
            .get(index)
            .and_then(|j| j.as_ref())
            .map(|j| j.parent)
    }

    /// The name of the URDF joint whose child is link `index` (None for the root).
    pub fn parent_joint_name(&self, index: usize) -> Option<&str> {
        self.parent_joint
            .get(index)
            .and_then(|j| j.as_ref())
            .map(|j| j.name.as_str())
    }

    /// The configuration variables that move link `index` relative to the root (the movable
    /// joints on the path root → link, mimic joints mapped to their leaders), root first,
    /// without repeats.
    pub fn link_variables(&self, index: usize) -> Vec<usize> {
        let mut vars = Vec::new();
        let mut l = index;
        while let Some(Some(j)) = self.parent_joint.get(l) {
            match j.motion {
                Motion::Revolute { var, .. } | Motion::Prismatic { var, .. } => {
                    if !vars.contains(&var) {
                        vars.push(var);
                    }
                }
                Motion::Fixed => {}
            }
            l = j.parent;
        }
        vars.reverse();
        vars
    }

    /// The collision primitives of all links.
    pub fn collision_shapes(&self) -> &[LinkShape] {
        &self.shapes
    }

    /// The collision primitives of one link.
    pub fn link_shapes(&self, link: usize) -> impl Iterator<Item = &LinkShape> + '_ {
        self.shapes.iter().filter(move |s| s.link == link)
    }

    /// The pairs of collision primitives (indices into [`RobotModel::collision_shapes`]) worth
    /// checking for self-collision: those whose links are connected, through their common
    /// ancestor, by at least `min_joints` distinct configuration variables on *each* side
    /// (mimic joints count as their leader), e.g. a link of one arm against a link of the
    /// other arm or of the head with `min_joints = 2`. Pairs on one chain (forearm against
    /// upper arm), an arm against the body it hangs from and the fingers of one gripper
    /// (one variable) are left out: their primitives overlap or touch by construction.
    ///
    /// # Example
    /// ```
    /// # let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    /// let pr2 = lfd_robot::RobotModel::from_urdf_string(&urdf).unwrap();
    /// let pairs = pr2.self_collision_pairs(2);
    /// let palm = |side: &str| pr2.link_index(&format!("{side}_gripper_palm_link")).unwrap();
    /// let shapes = pr2.collision_shapes();
    /// assert!(pairs.iter().any(|&(a, b)| shapes[a].link == palm("r") && shapes[b].link == palm("l")
    ///     || shapes[a].link == palm("l") && shapes[b].link == palm("r")));
    /// ```
    pub fn self_collision_pairs(&self, min_joints: usize) -> Vec<(usize, usize)> {
        // Ancestor chains: each ancestor with the distinct configuration variables (mimic
        // joints counted as their leaders) between it and the link.
        let chain = |mut l: usize| {
            let mut out = vec![(l, Vec::new())];
            let mut vars: Vec<usize> = Vec::new();
            while let Some(Some(j)) = self.parent_joint.get(l) {
                if let Motion::Revolute { var, .. } | Motion::Prismatic { var, .. } = j.motion {
                    if !vars.contains(&var) {
                        vars.push(var);
                    }
                }
                l = j.parent;
                out.push((l, vars.clone()));
            }
            out
        };
        let chains: Vec<Vec<(usize, Vec<usize>)>> = (0..self.link_names.len()).map(chain).collect();
        let mut pairs = Vec::new();
        for (i, a) in self.shapes.iter().enumerate() {
            for (j, b) in self.shapes.iter().enumerate().skip(i + 1) {
                if a.link == b.link {
                    continue;
                }
                let ca = &chains[a.link];
                let cb = &chains[b.link];
                let Some((common, va)) = ca.iter().find(|(l, _)| cb.iter().any(|(m, _)| m == l))
                else {
                    continue;
                };
                let nb = cb
                    .iter()
                    .find(|(l, _)| l == common)
                    .map_or(0, |(_, v)| v.len());
                if va.len() >= min_joints && nb >= min_joints {
                    pairs.push((i, j));
                }
            }
        }
        pairs
    }

    /// Collision meshes the loader skipped (`link: filename`); only primitives are used.
    pub fn skipped_meshes(&self) -> &[String] {
        &self.skipped_meshes
    }

    /// A configuration of zeros, clamped into the joint limits.
    pub fn zero_configuration(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.clamp(0.0)).collect()
    }

    /// A configuration from joint names and positions (e.g. a `sensor_msgs/JointState`), the
    /// joints not named taken from `base`. Names of mimic joints are ignored.
    ///
    /// # Arguments
    /// * `base` - the values of joints not named (length [`RobotModel::dof`]).
    /// * `names`, `positions` - parallel slices.
    ///
    /// # Returns
    /// The configuration.
    ///
    /// # Errors
    /// [`RobotError::WrongLength`] if the slices differ in length or `base` has the wrong
    /// length; [`RobotError::UnknownJoint`] for a name that is neither a movable nor a mimic
    /// joint; [`RobotError::NonFinite`] for a NaN or infinite position.
    pub fn configuration_from_names(
        &self,
        base: &[f64],
        names: &[String],
        positions: &[f64],
    ) -> Result<Vec<f64>, RobotError> {
        self.check_configuration(base, "base configuration")?;
        if names.len() != positions.len() {
            return Err(RobotError::WrongLength {
                what: "joint positions (one per joint name)".into(),
                expected: names.len(),
                got: positions.len(),
            });
        }
        let mut q = base.to_vec();
        for (n, &p) in names.iter().zip(positions) {
            match self.joint_index.get(n) {
                Some(&i) => {
                    if !p.is_finite() {
                        return Err(RobotError::NonFinite(format!("position of joint {n:?}")));
                    }
                    q[i] = p;
                }
                None if self.mimic_names.contains(n) => {}
                None => return Err(RobotError::UnknownJoint(n.clone())),
            }
        }
        Ok(q)
    }

    /// Checks a configuration's length and values.
    ///
    /// # Errors
    /// [`RobotError::WrongLength`] or [`RobotError::NonFinite`].
    pub fn check_configuration(&self, q: &[f64], what: &str) -> Result<(), RobotError> {
        if q.len() != self.joints.len() {
            return Err(RobotError::WrongLength {
                what: what.to_string(),
                expected: self.joints.len(),
                got: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(RobotError::NonFinite(format!(
                "{what}: joint {:?}",
                self.joints[i].name
            )));
        }
        Ok(())
    }

    /// Whether `q` is within the joint limits (up to `tolerance`; continuous joints always are).
    pub fn within_limits(&self, q: &[f64], tolerance: f64) -> bool {
        q.len() == self.joints.len()
            && self.joints.iter().zip(q).all(|(j, &v)| {
                j.is_continuous() || (v >= j.lower - tolerance && v <= j.upper + tolerance)
            })
    }
}

fn check_joint_numbers(j: &urdf_rs::Joint) -> Result<(), RobotError> {
    let bad = |m: &str| RobotError::BadJoint {
        joint: j.name.clone(),
        message: m.to_string(),
    };
    if !finite3(j.origin.xyz.0) || !finite3(j.origin.rpy.0) {
        return Err(bad("non-finite origin"));
    }
    let moving = matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
    );
    if moving && (j.limit.lower.is_nan() || j.limit.upper.is_nan()) {
        return Err(bad("NaN position limit"));
    }
    if j.limit.velocity.is_nan() {
        return Err(bad("NaN velocity limit"));
    }
    Ok(())
}

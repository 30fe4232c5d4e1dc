//! Forward kinematics of all links and analytic geometric Jacobians.
//!
//! URDF convention: a joint's frame is `parent * origin`, and the child link is that frame
//! rotated about (revolute, continuous) or translated along (prismatic) the joint axis by the
//! joint value. The geometric Jacobian column of a revolute joint with world axis `a` through
//! the point `o`, for a point `p` moving with the link, is `[a × (p − o); a]`; of a prismatic
//! joint `[a; 0]` (linear rows first, world frame).

use nalgebra::{Isometry3, Matrix3xX, Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};

use crate::model::{Motion, RobotModel};
use crate::RobotError;

/// The world (root-frame) poses of all links for one configuration, indexed by link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkPoses {
    poses: Vec<Isometry3<f64>>,
}

impl LinkPoses {
    /// The pose of link `index` in the root frame, if it exists.
    pub fn get(&self, index: usize) -> Option<&Isometry3<f64>> {
        self.poses.get(index)
    }

    /// All poses, indexed by link.
    pub fn as_slice(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// The pose of the named link.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] if the model has no such link.
    pub fn by_name(&self, model: &RobotModel, link: &str) -> Result<Isometry3<f64>, RobotError> {
        let i = model.link_index(link)?;
        self.poses
            .get(i)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink(link.to_string()))
    }
}

impl RobotModel {
    /// Forward kinematics: the root-frame pose of every link.
    ///
    /// # Arguments
    /// * `q` - the configuration (one value per entry of [`RobotModel::joints`]).
    ///
    /// # Returns
    /// The link poses, indexed by link.
    ///
    /// # Errors
    /// [`RobotError::WrongLength`] or [`RobotError::NonFinite`] for a bad configuration.
    pub fn forward_kinematics(&self, q: &[f64]) -> Result<LinkPoses, RobotError> {
        self.check_configuration(q, "configuration")?;
        let mut poses = Vec::with_capacity(self.link_names.len());
        self.fk_into(q, &mut poses);
        Ok(LinkPoses { poses })
    }

    /// Forward kinematics into a reused buffer; `q` must have [`RobotModel::dof`] entries
    /// (checked by the caller; missing entries count as 0).
    pub(crate) fn fk_into(&self, q: &[f64], poses: &mut Vec<Isometry3<f64>>) {
        poses.clear();
        for j in &self.parent_joint {
            let pose = match j {
                None => Isometry3::identity(),
                Some(j) => {
                    let parent = poses
                        .get(j.parent)
                        .copied()
                        .unwrap_or_else(Isometry3::identity);
                    let frame = parent * j.origin;
                    match j.motion {
                        Motion::Fixed => frame,
                        Motion::Revolute {
                            var,
                            multiplier,
                            offset,
                        } => {
                            let v = multiplier * q.get(var).copied().unwrap_or(0.0) + offset;
                            frame * UnitQuaternion::from_axis_angle(&j.axis, v)
                        }
                        Motion::Prismatic {
                            var,
                            multiplier,
                            offset,
                        } => {
                            let v = multiplier * q.get(var).copied().unwrap_or(0.0) + offset;
                            frame * Translation3::from(j.axis.into_inner() * v)
                        }
                    }
                }
            };
            poses.push(pose);
        }
    }

    /// The root-frame pose of one link.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`], or a bad configuration as in
    /// [`RobotModel::forward_kinematics`].
    ///
    /// # Example
    /// ```
    /// # let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    /// let pr2 = lfd_robot::RobotModel::from_urdf_string(&urdf).unwrap();
    /// let mut q = pr2.zero_configuration();
    /// q[pr2.joint_index("torso_lift_joint").unwrap()] = 0.3;
    /// let tool = pr2.link_pose(&q, "r_gripper_tool_frame").unwrap();
    /// assert!((tool.translation.vector - nalgebra::Vector3::new(0.951, -0.188, 1.090675)).norm() < 1e-9);
    /// ```
    pub fn link_pose(&self, q: &[f64], link: &str) -> Result<Isometry3<f64>, RobotError> {
        let i = self.link_index(link)?;
        self.forward_kinematics(q)?
            .get(i)
            .copied()
            .ok_or_else(|| RobotError::UnknownLink(link.to_string()))
    }

    /// Calls `f(var, multiplier, is_revolute, axis_world, origin_world)` for every movable joint
    /// on the path root → `link`.
    fn for_each_joint_above(
        &self,
        poses: &LinkPoses,
        link: usize,
        mut f: impl FnMut(usize, f64, bool, Vector3<f64>, Vector3<f64>),
    ) {
        let mut l = link;
        while let Some(Some(j)) = self.parent_joint.get(l) {
            // The joint's child-link pose carries the joint frame rotated about its own axis,
            // so the axis in the world is R_child * axis and the axis passes through the
            // joint-frame origin, the child's origin for a revolute joint.
            if let Some(child) = poses.get(l) {
                let a = child.rotation * j.axis.into_inner();
                match j.motion {
                    Motion::Revolute {
                        var, multiplier, ..
                    } => f(var, multiplier, true, a, child.translation.vector),
                    Motion::Prismatic {
                        var, multiplier, ..
                    } => f(var, multiplier, false, a, child.translation.vector),
                    Motion::Fixed => {}
                }
            }
            l = j.parent;
        }
    }

    /// The 3×n linear-velocity Jacobian of a point moving with `link` (columns: all
    /// configuration variables, so n = [`RobotModel::dof`]; zero for joints not above the
    /// link): `ṗ = J q̇`, in the root frame.
    ///
    /// # Arguments
    /// * `poses` - the forward kinematics of the configuration.
    /// * `link` - the link index.
    /// * `point` - the point, root frame.
    ///
    /// # Returns
    /// The Jacobian.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] for an index out of range.
    pub fn point_jacobian(
        &self,
        poses: &LinkPoses,
        link: usize,
        point: &Point3<f64>,
    ) -> Result<Matrix3xX<f64>, RobotError> {
        if link >= self.link_names.len() {
            return Err(RobotError::UnknownLink(format!("#{link}")));
        }
        let mut jac = Matrix3xX::zeros(self.dof());
        self.for_each_joint_above(poses, link, |var, m, revolute, a, o| {
            let col = if revolute {
                a.cross(&(point.coords - o))
            } else {
                a
            };
            let mut c = jac.column_mut(var);
            c += col * m;
        });
        Ok(jac)
    }

    /// The 6×n geometric Jacobian of link `link`'s frame: rows 0–2 the linear velocity of
    /// the link origin, rows 3–5 the angular velocity, both in the root frame; columns all
    /// configuration variables.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] for an index out of range.
    pub fn frame_jacobian(
        &self,
        poses: &LinkPoses,
        link: usize,
    ) -> Result<Matrix6xX<f64>, RobotError> {
        let p = poses
            .get(link)
            .map(|t| t.translation.vector)
            .ok_or_else(|| RobotError::UnknownLink(format!("#{link}")))?;
        let mut jac = Matrix6xX::zeros(self.dof());
        self.for_each_joint_above(poses, link, |var, m, revolute, a, o| {
            let (lin, ang) = if revolute {
                (a.cross(&(p - o)), a)
            } else {
                (a, Vector3::zeros())
            };
            let mut c = jac.column_mut(var);
            c.fixed_rows_mut::<3>(0).axpy(m, &lin, 1.0);
            c.fixed_rows_mut::<3>(3).axpy(m, &ang, 1.0);
        });
        Ok(jac)
    }
}

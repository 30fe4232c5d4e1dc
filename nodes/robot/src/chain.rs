//! Kinematic chains between any two links: the pose of a tip link in a base link's frame and
//! its geometric Jacobian.

use nalgebra::{Isometry3, Matrix6xX};

use crate::kinematics::LinkPoses;
use crate::model::RobotModel;
use crate::RobotError;

/// The kinematic chain from a base link to a tip link (the path through their common
/// ancestor).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chain {
    /// The base link index.
    pub base: usize,
    /// The tip link index.
    pub tip: usize,
    /// The links of the path base → common ancestor → tip, both ends included.
    pub links: Vec<usize>,
    /// The configuration variables that change the tip's pose relative to the base (the
    /// movable joints on the path, mimic joints mapped to their leaders), sorted.
    pub variables: Vec<usize>,
}

impl RobotModel {
    /// The chain from `base` to `tip`.
    ///
    /// # Arguments
    /// * `base`, `tip` - link names (e.g. `torso_lift_link`, `r_gripper_tool_frame`).
    ///
    /// # Returns
    /// The chain.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] if either link does not exist.
    ///
    /// # Example
    /// ```
    /// # let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf")).unwrap();
    /// let pr2 = lfd_robot::RobotModel::from_urdf_string(&urdf).unwrap();
    /// let arm = pr2.chain("torso_lift_link", "r_gripper_tool_frame").unwrap();
    /// assert_eq!(arm.variables.len(), 7);
    /// ```
    pub fn chain(&self, base: &str, tip: &str) -> Result<Chain, RobotError> {
        let b = self.link_index(base)?;
        let t = self.link_index(tip)?;
        let up = |mut l: usize| {
            let mut path = vec![l];
            while let Some(p) = self.parent_link(l) {
                path.push(p);
                l = p;
            }
            path
        };
        let from_base = up(b);
        let from_tip = up(t);
        // Common ancestor: the first link of the base's path that is on the tip's path.
        let (ib, common) = from_base
            .iter()
            .enumerate()
            .find(|(_, l)| from_tip.contains(l))
            .map(|(i, &l)| (i, l))
            .unwrap_or((from_base.len().saturating_sub(1), 0));
        let it = from_tip.iter().position(|&l| l == common).unwrap_or(0);
        let mut links: Vec<usize> = from_base[..=ib].to_vec();
        links.extend(from_tip[..it].iter().rev());
        let mut variables = Vec::new();
        for side in [&from_base[..ib], &from_tip[..it]] {
            for &l in side {
                if let Some(v) = self.joint_variable(l) {
                    if !variables.contains(&v) {
                        variables.push(v);
                    }
                }
            }
        }
        variables.sort_unstable();
        Ok(Chain {
            base: b,
            tip: t,
            links,
            variables,
        })
    }

    /// The configuration variable of the joint whose child is `link`, if it is movable.
    fn joint_variable(&self, link: usize) -> Option<usize> {
        use crate::model::Motion;
        match self.parent_joint.get(link)?.as_ref()?.motion {
            Motion::Revolute { var, .. } | Motion::Prismatic { var, .. } => Some(var),
            Motion::Fixed => None,
        }
    }
}

impl Chain {
    /// The tip's pose in the base frame.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] if the poses do not belong to the chain's model.
    pub fn pose(&self, poses: &LinkPoses) -> Result<Isometry3<f64>, RobotError> {
        let b = poses
            .get(self.base)
            .ok_or_else(|| RobotError::UnknownLink(format!("#{}", self.base)))?;
        let t = poses
            .get(self.tip)
            .ok_or_else(|| RobotError::UnknownLink(format!("#{}", self.tip)))?;
        Ok(b.inverse() * t)
    }

    /// The 6×n geometric Jacobian of the tip frame relative to the base frame, expressed in
    /// the base frame (rows: linear velocity of the tip origin, then angular velocity;
    /// columns: all configuration variables of the model).
    ///
    /// `v_rel = R_bᵀ (v_t − v_b − ω_b × (p_t − p_b))`, `ω_rel = R_bᵀ (ω_t − ω_b)`.
    ///
    /// # Errors
    /// [`RobotError::UnknownLink`] if the poses do not belong to the chain's model.
    pub fn jacobian(
        &self,
        model: &RobotModel,
        poses: &LinkPoses,
    ) -> Result<Matrix6xX<f64>, RobotError> {
        let jt = model.frame_jacobian(poses, self.tip)?;
        let jb = model.frame_jacobian(poses, self.base)?;
        let (tb, tt) = match (poses.get(self.base), poses.get(self.tip)) {
            (Some(b), Some(t)) => (b, t),
            _ => return Err(RobotError::UnknownLink(format!("#{}", self.tip))),
        };
        let d = tt.translation.vector - tb.translation.vector;
        let rt = tb.rotation.inverse();
        let mut out = Matrix6xX::zeros(model.dof());
        for c in 0..model.dof() {
            let wb = jb.fixed_view::<3, 1>(3, c).into_owned();
            let lin = jt.fixed_view::<3, 1>(0, c) - jb.fixed_view::<3, 1>(0, c) - wb.cross(&d);
            let ang = jt.fixed_view::<3, 1>(3, c) - wb;
            out.fixed_view_mut::<3, 1>(0, c).copy_from(&(rt * lin));
            out.fixed_view_mut::<3, 1>(3, c).copy_from(&(rt * ang));
        }
        Ok(out)
    }
}

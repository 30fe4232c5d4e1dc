//! The PR2 as lfd drives it: its two arms and, for each, the names of its joints, tool frame,
//! gripper joint and ROS 2 controllers (the `pr2_controller_manager` names, which the simulated
//! PR2 serves too). One place for these names: every crate takes them from here.
//!
//! ```
//! use lfd_robot::pr2::Arm;
//! assert_eq!(Arm::Right.tool_frame(), "r_gripper_tool_frame");
//! assert_eq!(Arm::Left.arm_controller(), "/l_arm_controller/follow_joint_trajectory");
//! assert_eq!("right".parse::<Arm>(), Ok(Arm::Right));
//! assert_eq!(Arm::Left.index(), 0);
//! ```

/// The robot's base frame: clouds, tool poses and plans are in it.
pub const BASE_FRAME: &str = "base_footprint";
/// The link the arm chains start at (the torso moves both arms).
pub const ARM_BASE_LINK: &str = "torso_lift_link";
/// The head camera's optical frame.
pub const CAMERA_FRAME: &str = "head_mount_kinect_rgb_optical_frame";
/// The seven joints of an arm, without the side prefix (`r_`, `l_`), from the shoulder out.
pub const ARM_JOINTS: [&str; 7] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "upper_arm_roll_joint",
    "elbow_flex_joint",
    "forearm_roll_joint",
    "wrist_flex_joint",
    "wrist_roll_joint",
];

/// One of the PR2's two arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Arm {
    /// The left arm (`l_…`).
    Left,
    /// The right arm (`r_…`).
    Right,
}

/// A name that is not `left` or `right`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0:?} is not an arm (left or right)")]
pub struct NotAnArm(pub String);

impl Arm {
    /// Both arms, left first (the order of [`Arm::index`]).
    pub const BOTH: [Arm; 2] = [Arm::Left, Arm::Right];

    /// The position of this arm in per-arm arrays (`[T; 2]`): left 0, right 1.
    pub fn index(self) -> usize {
        match self {
            Arm::Left => 0,
            Arm::Right => 1,
        }
    }

    /// `left` or `right`, as configs, trajopt requests and demonstrations name it.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Left => "left",
            Arm::Right => "right",
        }
    }

    /// The prefix of its joints' and links' names: `l_` or `r_`.
    pub fn prefix(self) -> &'static str {
        match self {
            Arm::Left => "l_",
            Arm::Right => "r_",
        }
    }

    /// The other arm.
    pub fn other(self) -> Arm {
        match self {
            Arm::Left => Arm::Right,
            Arm::Right => Arm::Left,
        }
    }

    /// Its tool frame (between the fingertips): `r_gripper_tool_frame`.
    pub fn tool_frame(self) -> &'static str {
        match self {
            Arm::Left => "l_gripper_tool_frame",
            Arm::Right => "r_gripper_tool_frame",
        }
    }

    /// Its gripper joint (the jaw opening, m): `r_gripper_joint`.
    pub fn gripper_joint(self) -> &'static str {
        match self {
            Arm::Left => "l_gripper_joint",
            Arm::Right => "r_gripper_joint",
        }
    }

    /// Its seven joints' names, from the shoulder out.
    pub fn joints(self) -> [String; 7] {
        ARM_JOINTS.map(|j| format!("{}{j}", self.prefix()))
    }

    /// Its `control_msgs/action/FollowJointTrajectory` server.
    pub fn arm_controller(self) -> &'static str {
        match self {
            Arm::Left => "/l_arm_controller/follow_joint_trajectory",
            Arm::Right => "/r_arm_controller/follow_joint_trajectory",
        }
    }

    /// Its `control_msgs/action/GripperCommand` server.
    pub fn gripper_controller(self) -> &'static str {
        match self {
            Arm::Left => "/l_gripper_controller/gripper_cmd",
            Arm::Right => "/r_gripper_controller/gripper_cmd",
        }
    }
}

/// Per-arm arrays are indexed by arm: `grippers[Arm::Left]` (left first, see [`Arm::index`]).
impl<T> std::ops::Index<Arm> for [T; 2] {
    type Output = T;

    fn index(&self, arm: Arm) -> &T {
        &self[arm.index()]
    }
}

impl<T> std::ops::IndexMut<Arm> for [T; 2] {
    fn index_mut(&mut self, arm: Arm) -> &mut T {
        &mut self[arm.index()]
    }
}

/// One name per arm of `order`, from `name` (e.g. [`Arm::tool_frame`]): the per-arm lists of
/// the nodes' parameters.
///
/// # Example
/// ```
/// use lfd_robot::pr2::{names, Arm};
/// assert_eq!(names(&[Arm::Right, Arm::Left], Arm::prefix), ["r_", "l_"]);
/// ```
pub fn names(order: &[Arm], name: fn(Arm) -> &'static str) -> Vec<String> {
    order.iter().map(|&a| name(a).to_string()).collect()
}

/// Right, then left: the order in which the demonstrations record the arms.
pub const RIGHT_LEFT: [Arm; 2] = [Arm::Right, Arm::Left];

impl std::fmt::Display for Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Arm {
    type Err = NotAnArm;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "left" => Ok(Arm::Left),
            "right" => Ok(Arm::Right),
            other => Err(NotAnArm(other.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_side() {
        for arm in Arm::BOTH {
            let p = arm.prefix();
            assert!(arm.tool_frame().starts_with(p));
            assert!(arm.gripper_joint().starts_with(p));
            assert!(arm.arm_controller().starts_with(&format!("/{p}")));
            assert!(arm.gripper_controller().starts_with(&format!("/{p}")));
            assert_eq!(arm.name().parse::<Arm>(), Ok(arm));
            assert_eq!(Arm::BOTH[arm.index()], arm);
            assert_ne!(arm.other(), arm);
        }
        assert_eq!(Arm::Right.joints()[3], "r_elbow_flex_joint");
        let mut per_arm = ["l", "r"];
        assert_eq!(per_arm[Arm::Right], "r");
        per_arm[Arm::Left] = "left";
        assert_eq!(per_arm, ["left", "r"]);
        assert_eq!("up".parse::<Arm>(), Err(NotAnArm("up".into())));
    }
}

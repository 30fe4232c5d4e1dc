//! `control_msgs` (Jazzy, control_msgs 5.x): the `FollowJointTrajectory` and `GripperCommand`
//! actions of ros2_control's joint-trajectory and gripper controllers, with the messages they
//! use.
//!
//! The feedback of `FollowJointTrajectory` is the Jazzy one (`header, joint_names, desired,
//! actual, error, multi_dof_joint_names, multi_dof_desired, multi_dof_actual,
//! multi_dof_error`); other branches differ, and a different layout is a different wire format.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::std_msgs::Header;
use crate::trajectory_msgs::{
    JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint,
};

/// `control_msgs/msg/JointTolerance`: tolerances of one joint. 0 = unspecified (the
/// controller's default), −1 = no tolerance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTolerance {
    /// Joint name.
    pub name: String,
    /// Position tolerance (rad or m).
    pub position: f64,
    /// Velocity tolerance (rad/s or m/s).
    pub velocity: f64,
    /// Acceleration tolerance (rad/s² or m/s²).
    pub acceleration: f64,
}
ros_message!(JointTolerance, "control_msgs", "msg", "JointTolerance");

/// `control_msgs/msg/JointComponentTolerance`: a tolerance of one component of a multi-DOF
/// joint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    /// Joint name.
    pub joint_name: String,
    /// One of [`JointComponentTolerance::X_AXIS`] .. [`JointComponentTolerance::ROTATION`].
    pub component: u16,
    /// Position tolerance.
    pub position: f64,
    /// Velocity tolerance.
    pub velocity: f64,
    /// Acceleration tolerance.
    pub acceleration: f64,
}
ros_message!(
    JointComponentTolerance,
    "control_msgs",
    "msg",
    "JointComponentTolerance"
);

impl JointComponentTolerance {
    /// The x component.
    pub const X_AXIS: u16 = 1;
    /// The y component.
    pub const Y_AXIS: u16 = 2;
    /// The z component.
    pub const Z_AXIS: u16 = 3;
    /// The translation (Euclidean distance).
    pub const TRANSLATION: u16 = 4;
    /// The rotation (angle).
    pub const ROTATION: u16 = 5;
}

/// `control_msgs/msg/GripperCommand`: a gripper set point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GripperCommand {
    /// Gap size, metres.
    pub position: f64,
    /// Maximum effort, newtons (≤ 0: no limit).
    pub max_effort: f64,
}
ros_message!(GripperCommand, "control_msgs", "msg", "GripperCommand");

/// `control_msgs/action/FollowJointTrajectory` goal.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    /// The trajectory of revolute and prismatic joints.
    pub trajectory: JointTrajectory,
    /// The trajectory of planar and floating joints.
    pub multi_dof_trajectory: MultiDOFJointTrajectory,
    /// Tolerances along the trajectory (violation: `PATH_TOLERANCE_VIOLATED`).
    pub path_tolerance: Vec<JointTolerance>,
    /// Component tolerances of multi-DOF joints along the trajectory.
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// Tolerances at the end (violation: `GOAL_TOLERANCE_VIOLATED`).
    pub goal_tolerance: Vec<JointTolerance>,
    /// Component tolerances of multi-DOF joints at the end.
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// Time allowed after the trajectory's end to reach the goal tolerance.
    pub goal_time_tolerance: Duration,
}

/// `control_msgs/action/FollowJointTrajectory` result.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    /// One of the constants of this type.
    pub error_code: i32,
    /// Human-readable description of the error.
    pub error_string: String,
}

impl FollowJointTrajectoryResult {
    /// Success.
    pub const SUCCESSFUL: i32 = 0;
    /// The goal was invalid.
    pub const INVALID_GOAL: i32 = -1;
    /// The joints do not match the controller's.
    pub const INVALID_JOINTS: i32 = -2;
    /// The trajectory's start time was in the past.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// A path tolerance was violated.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// A goal tolerance was violated.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;
}

/// `control_msgs/action/FollowJointTrajectory` feedback (Jazzy layout).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    /// Stamp of the state.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Desired state.
    pub desired: JointTrajectoryPoint,
    /// Measured state.
    pub actual: JointTrajectoryPoint,
    /// desired − actual.
    pub error: JointTrajectoryPoint,
    /// Multi-DOF joint names.
    pub multi_dof_joint_names: Vec<String>,
    /// Desired multi-DOF state.
    pub multi_dof_desired: MultiDOFJointTrajectoryPoint,
    /// Measured multi-DOF state.
    pub multi_dof_actual: MultiDOFJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDOFJointTrajectoryPoint,
}

ros_action!(
    /// `control_msgs/action/FollowJointTrajectory`: execute a joint trajectory.
    FollowJointTrajectory,
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
    "control_msgs",
    "FollowJointTrajectory"
);

/// `control_msgs/action/GripperCommand` goal.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GripperCommandGoal {
    /// The set point.
    pub command: GripperCommand,
}

/// `control_msgs/action/GripperCommand` result.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GripperCommandResult {
    /// Gap size, metres.
    pub position: f64,
    /// Current effort, newtons.
    pub effort: f64,
    /// True if the gripper exerts max effort and does not move.
    pub stalled: bool,
    /// True if the gripper reached the commanded position.
    pub reached_goal: bool,
}

/// `control_msgs/action/GripperCommand` feedback (same fields as the result).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct GripperCommandFeedback {
    /// Gap size, metres.
    pub position: f64,
    /// Current effort, newtons.
    pub effort: f64,
    /// True if the gripper exerts max effort and does not move.
    pub stalled: bool,
    /// True if the gripper reached the commanded position.
    pub reached_goal: bool,
}

ros_action!(
    /// `control_msgs/action/GripperCommand`: move a gripper.
    GripperCommandAction,
    GripperCommandGoal,
    GripperCommandResult,
    GripperCommandFeedback,
    "control_msgs",
    "GripperCommand"
);

//! `trajectory_msgs`: joint-space and multi-DOF trajectories.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Duration;
use crate::geometry_msgs::{Transform, Twist};
use crate::std_msgs::Header;

/// `trajectory_msgs/msg/JointTrajectory`: waypoints of named joints.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Start time (stamp 0 = now) and frame.
    pub header: Header,
    /// Joint names, in the order of the points' arrays.
    pub joint_names: Vec<String>,
    /// The waypoints.
    pub points: Vec<JointTrajectoryPoint>,
}
ros_message!(JointTrajectory, "trajectory_msgs", "msg", "JointTrajectory");

/// `trajectory_msgs/msg/JointTrajectoryPoint`: one waypoint (each array empty or one entry per
/// joint).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Positions.
    pub positions: Vec<f64>,
    /// Velocities.
    pub velocities: Vec<f64>,
    /// Accelerations.
    pub accelerations: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
    /// Time of the waypoint after the trajectory's start.
    pub time_from_start: Duration,
}
ros_message!(
    JointTrajectoryPoint,
    "trajectory_msgs",
    "msg",
    "JointTrajectoryPoint"
);

/// `trajectory_msgs/msg/MultiDOFJointTrajectory`: waypoints of multi-DOF (planar, floating)
/// joints.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectory {
    /// Start time and frame.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// The waypoints.
    pub points: Vec<MultiDOFJointTrajectoryPoint>,
}
ros_message!(
    MultiDOFJointTrajectory,
    "trajectory_msgs",
    "msg",
    "MultiDOFJointTrajectory"
);

/// `trajectory_msgs/msg/MultiDOFJointTrajectoryPoint`: one multi-DOF waypoint.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MultiDOFJointTrajectoryPoint {
    /// Joint poses.
    pub transforms: Vec<Transform>,
    /// Joint velocities.
    pub velocities: Vec<Twist>,
    /// Joint accelerations.
    pub accelerations: Vec<Twist>,
    /// Time of the waypoint after the trajectory's start.
    pub time_from_start: Duration,
}
ros_message!(
    MultiDOFJointTrajectoryPoint,
    "trajectory_msgs",
    "msg",
    "MultiDOFJointTrajectoryPoint"
);

//! The error type of trajectory optimization.

use lfd_robot::RobotError;
use thiserror::Error;

/// Everything that can go wrong when setting up or solving a trajectory optimization.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrajoptError {
    /// An error of the robot model (unknown link or joint, bad configuration, ...).
    #[error(transparent)]
    Robot(#[from] RobotError),
    /// No arms requested.
    #[error("no arms requested")]
    NoArms,
    /// An arm name the planner does not know.
    #[error("unknown arm {0:?} (expected \"left\" or \"right\")")]
    UnknownArm(String),
    /// The same arm twice, or two arms sharing joints.
    #[error("arm {0:?} requested twice or shares joints with another arm")]
    DuplicateArm(String),
    /// A request asks for more work than the node takes (its `max_waypoints` or
    /// `max_iterations` limit).
    #[error("{what}: {got}, more than the {limit} allowed (the trajopt node's {param} parameter)")]
    TooLarge {
        /// What was counted.
        what: String,
        /// The count asked for.
        got: usize,
        /// The most allowed.
        limit: usize,
        /// The parameter that sets the limit.
        param: &'static str,
    },
    /// The trajectory has no points.
    #[error("the initial trajectory is empty")]
    EmptyTrajectory,
    /// Counts that must agree do not.
    #[error("{what}: expected {expected}, got {got}")]
    CountMismatch {
        /// What was counted.
        what: String,
        /// The expected count.
        expected: usize,
        /// The count given.
        got: usize,
    },
    /// The initial trajectory lacks a joint of a requested arm.
    #[error("the initial trajectory has no joint {0:?}")]
    MissingJoint(String),
    /// A joint name appears twice.
    #[error("joint {0:?} appears twice in the initial trajectory")]
    DuplicateJoint(String),
    /// A NaN or infinite value.
    #[error("{0} is not finite")]
    NonFinite(String),
    /// A quaternion that is not of unit length.
    #[error("{what}: quaternion norm {norm:.6} is not 1")]
    NonUnitQuaternion {
        /// Which pose.
        what: String,
        /// Its norm.
        norm: f64,
    },
    /// The initial trajectory leaves the joint limits.
    #[error("initial trajectory point {step}: joint {joint:?} = {value} is outside its limits [{lower}, {upper}]")]
    OutsideLimits {
        /// The point index.
        step: usize,
        /// The joint.
        joint: String,
        /// Its value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The current joint state (the fixed start) is past a joint limit by more than
    /// [`crate::problem::LIMIT_TOLERANCE`].
    #[error("current joint state: joint {joint:?} = {value} is outside its limits [{lower}, {upper}] (by more than the 1 mrad tolerance)")]
    StartOutsideLimits {
        /// The joint.
        joint: String,
        /// Its value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// An invalid option or weight.
    #[error("invalid option {name}: {message}")]
    BadOption {
        /// The option.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A pose in a frame the planner cannot use.
    #[error(
        "target poses of arm {arm:?} are in frame {frame:?}, expected {expected:?} (or empty)"
    )]
    WrongFrame {
        /// The arm.
        arm: String,
        /// The frame given.
        frame: String,
        /// The robot's root frame.
        expected: String,
    },
    /// The QP solver failed on every trust-region size.
    #[error("the QP solver failed: {0}")]
    Solver(String),
    /// No joint state received when the request asks to start from it.
    #[error("no /joint_states message received yet (use_current_state is set)")]
    NoJointState,
}

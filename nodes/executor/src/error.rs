//! The executor's error type: every way a step can fail, each mapped to an `ExecuteTask`
//! result code.

use lfd_msgs::lfd::ExecuteTaskResult;

/// Why a goal ended without success.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExecutorError {
    /// The goal itself is invalid.
    #[error("invalid goal: {0}")]
    InvalidGoal(String),
    /// The rope cloud could not be obtained.
    #[error("perception failed: {0}")]
    Perception(String),
    /// No demonstration segment could be chosen.
    #[error("no demonstration: {0}")]
    NoDemo(String),
    /// A stored segment is not usable for execution.
    #[error("demonstration {demo} segment {segment} is unusable: {message}")]
    BadSegment {
        /// Demonstration id.
        demo: String,
        /// Segment index.
        segment: u32,
        /// What is wrong with it.
        message: String,
    },
    /// Trajectory transfer failed.
    #[error("trajectory transfer failed: {0}")]
    Transfer(String),
    /// Trajectory optimization failed.
    #[error("planning failed: {0}")]
    Planning(String),
    /// The robot did not execute a trajectory or gripper command.
    #[error("execution failed: {0}")]
    Execution(String),
    /// The step limit was reached before a "done" segment.
    #[error("step limit reached: {0} segments executed without reaching a \"done\" segment")]
    StepLimit(u32),
    /// The goal was canceled.
    #[error("canceled")]
    Canceled,
}

impl ExecutorError {
    /// The `ExecuteTask` result code of this error.
    ///
    /// # Example
    /// ```
    /// use lfd_executor::ExecutorError;
    /// use lfd_msgs::lfd::ExecuteTaskResult;
    /// assert_eq!(
    ///     ExecutorError::Planning("x".into()).code(),
    ///     ExecuteTaskResult::PLANNING_FAILED
    /// );
    /// ```
    pub fn code(&self) -> i32 {
        match self {
            Self::InvalidGoal(_) => ExecuteTaskResult::INVALID_GOAL,
            Self::Perception(_) => ExecuteTaskResult::PERCEPTION_FAILED,
            Self::NoDemo(_) | Self::BadSegment { .. } => ExecuteTaskResult::NO_DEMO,
            Self::Transfer(_) | Self::Planning(_) => ExecuteTaskResult::PLANNING_FAILED,
            Self::Execution(_) => ExecuteTaskResult::EXECUTION_FAILED,
            Self::StepLimit(_) => ExecuteTaskResult::STEP_LIMIT,
            Self::Canceled => ExecuteTaskResult::CANCELED,
        }
    }
}

/// Results of this crate.
pub type Result<T> = std::result::Result<T, ExecutorError>;

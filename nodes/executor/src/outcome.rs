//! How a goal ends: its [`Outcome`] or [`Failure`], the `ExecuteTask` result of either
//! ([`task_result`]), and the check a goal passes before it runs ([`check_goal`]).

use lfd_msgs::lfd::{ExecuteTaskGoal, ExecuteTaskResult};

use crate::error::ExecutorError;

/// How a goal ended well.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Segments executed.
    pub steps: u32,
    /// What the last step did.
    pub message: String,
}

/// A failed goal: the error and how many segments had been executed.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Why.
    pub error: ExecutorError,
    /// Segments executed before.
    pub steps: u32,
}

/// The `ExecuteTask` result of a goal that ended as `r`: success with the steps and the last
/// step's message, or the error's result code and message.
///
/// # Example
/// ```
/// use lfd_executor::policy::{task_result, Failure, Outcome};
/// use lfd_executor::ExecutorError;
/// use lfd_msgs::lfd::ExecuteTaskResult;
/// let ok = task_result(&Ok(Outcome { steps: 3, message: "done".into() }));
/// assert_eq!((ok.success, ok.error_code, ok.steps), (true, ExecuteTaskResult::SUCCESSFUL, 3));
/// let failed = task_result(&Err(Failure { error: ExecutorError::StepLimit(8), steps: 8 }));
/// assert_eq!(failed.error_code, ExecuteTaskResult::STEP_LIMIT);
/// assert!(!failed.success);
/// ```
pub fn task_result(r: &std::result::Result<Outcome, Failure>) -> ExecuteTaskResult {
    match r {
        Ok(o) => ExecuteTaskResult {
            success: true,
            error_code: ExecuteTaskResult::SUCCESSFUL,
            steps: o.steps,
            error_string: o.message.clone(),
        },
        Err(f) => ExecuteTaskResult {
            success: false,
            error_code: f.error.code(),
            steps: f.steps,
            error_string: f.error.to_string(),
        },
    }
}

/// Checks a goal before it runs.
///
/// # Errors
/// A message saying what is wrong.
///
/// # Example
/// ```
/// use lfd_msgs::lfd::ExecuteTaskGoal;
/// let bad = ExecuteTaskGoal { task: "knot\n".into(), ..Default::default() };
/// assert!(lfd_executor::policy::check_goal(&bad).is_err());
/// ```
pub fn check_goal(goal: &ExecuteTaskGoal) -> std::result::Result<(), String> {
    if goal.task.chars().any(char::is_control) {
        return Err(format!("task {:?} contains control characters", goal.task));
    }
    Ok(())
}

//! The `executor` node: serves `lfd_msgs/action/ExecuteTask` at `~/execute_task` — the
//! learning-from-demonstrations policy loop of paper §4 (see `lfd_executor::policy`).
//!
//! One goal runs at a time; a goal sent while another runs is aborted with `INVALID_GOAL`.
//! Cancel stops the arms (the driver goals are canceled) and ends the goal `CANCELED`; any
//! failing call aborts it with the code of its phase and a message naming the call.
//!
//! ```text
//! executor_node [--help-params] [--ros-args --params-file config/executor.yaml -p name:=value]
//! ```

use std::process::ExitCode;

use futures::future::LocalBoxFuture;
use lfd_executor::config::{specs, ExecutorConfig};
use lfd_executor::dds::DdsRobot;
use lfd_executor::policy::{check_goal, task_result, Policy};
use lfd_msgs::lfd::{ExecuteTask, ExecuteTaskFeedback, ExecuteTaskGoal, ExecuteTaskResult};
use lfd_ros::goals::{serve_goals, GoalHandler};
use lfd_ros::ros2_client::action::GoalEndStatus;
use lfd_ros::{NodeRuntime, RosArgs, RuntimeError};
use tokio::sync::{mpsc, watch};

fn main() -> ExitCode {
    lfd_ros::run_node(
        "executor",
        "the policy loop: look, nearest demonstration, transfer, plan, execute (ExecuteTask)",
        &specs(),
        run,
    )
}

/// `ExecuteTask` goals, one at a time, run by the policy.
struct ExecuteTaskGoals<'p> {
    policy: Policy<'p, DdsRobot>,
}

fn invalid(message: String) -> ExecuteTaskResult {
    ExecuteTaskResult {
        success: false,
        error_code: ExecuteTaskResult::INVALID_GOAL,
        steps: 0,
        error_string: message,
    }
}

impl GoalHandler<ExecuteTask> for ExecuteTaskGoals<'_> {
    type Run<'a>
        = LocalBoxFuture<'a, (GoalEndStatus, ExecuteTaskResult)>
    where
        Self: 'a;

    fn check(&self, goal: &ExecuteTaskGoal, running: bool) -> Result<(), ExecuteTaskResult> {
        let refused = if running {
            Some("another ExecuteTask goal is executing; cancel it first".to_string())
        } else {
            check_goal(goal).err()
        };
        match refused {
            Some(message) => {
                log::warn!("ExecuteTask goal aborted: {message}");
                Err(invalid(message))
            }
            None => Ok(()),
        }
    }

    fn preempted(&self, _goal: &ExecuteTaskGoal) -> ExecuteTaskResult {
        // Never called: a goal sent while another runs is refused by `check`.
        invalid("preempted by a new goal".into())
    }

    fn panicked(&self, _goal: &ExecuteTaskGoal, message: &str) -> ExecuteTaskResult {
        ExecuteTaskResult {
            success: false,
            error_code: ExecuteTaskResult::INTERNAL_ERROR,
            steps: 0,
            error_string: lfd_ros::workers::panicked("the goal", message),
        }
    }

    fn run<'a>(
        &'a self,
        goal: ExecuteTaskGoal,
        cancel: watch::Receiver<bool>,
        feedback: mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> Self::Run<'a> {
        Box::pin(async move {
            log::info!(
                "ExecuteTask goal: task {:?}, step limit {}",
                goal.task,
                goal.step_limit
            );
            let r = self.policy.run_goal(&goal, cancel, feedback).await;
            match &r {
                Ok(o) => log::info!(
                    "ExecuteTask succeeded after {} steps: {}",
                    o.steps,
                    o.message
                ),
                Err(f) => log::warn!("ExecuteTask ended after {} steps: {}", f.steps, f.error),
            }
            let result = task_result(&r);
            let status = match &r {
                Ok(_) => GoalEndStatus::Succeeded,
                Err(_) if result.error_code == ExecuteTaskResult::CANCELED => {
                    GoalEndStatus::Canceled
                }
                Err(_) => GoalEndStatus::Aborted,
            };
            (status, result)
        })
    }
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("executor", &specs(), &args)?;
    let config = ExecutorConfig::from_params(&rt.params)?;
    let server = rt.action_server::<ExecuteTask>("~/execute_task")?;
    let robot = DdsRobot::new(rt, config)?;
    let goals = ExecuteTaskGoals {
        policy: Policy::new(&robot, &robot.config().policy),
    };
    log::info!(
        "serving ExecuteTask (default step limit {})",
        robot.config().policy.step_limit
    );
    serve_goals::<ExecuteTask, _>(&server, &goals, lfd_ros::shutdown::signal()).await;
    robot.stop_arms().await;
    log::info!("executor stopped");
    Ok(())
}

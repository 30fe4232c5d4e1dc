//! `serve_goals` over real DDS with a handler whose run panics on one goal: that goal is
//! aborted with the handler's `panicked` result (the panic's message in it), and the server
//! goes on to run the next goal. Before, the panic ended the node, and the client waited for a
//! result that never came.
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use futures::future::LocalBoxFuture;
use lfd_msgs::lfd::{ExecuteTask, ExecuteTaskFeedback, ExecuteTaskGoal, ExecuteTaskResult};
use lfd_ros::action::{send_goal_and_wait, wait_for_server};
use lfd_ros::goals::{serve_goals, GoalHandler};
use lfd_ros::ros2_client::action::{GoalEndStatus, GoalStatusEnum};
use lfd_ros::testing::{domain_id, runtime, test_node};
use lfd_ros::workers::panicked;
use tokio::sync::{mpsc, watch};

/// Runs goal "steps:N" to `N` steps; panics on any other task.
struct Counting;

impl GoalHandler<ExecuteTask> for Counting {
    type Run<'a> = LocalBoxFuture<'a, (GoalEndStatus, ExecuteTaskResult)>;

    fn check(&self, _goal: &ExecuteTaskGoal, _running: bool) -> Result<(), ExecuteTaskResult> {
        Ok(())
    }

    fn preempted(&self, _goal: &ExecuteTaskGoal) -> ExecuteTaskResult {
        ExecuteTaskResult::default()
    }

    fn panicked(&self, _goal: &ExecuteTaskGoal, message: &str) -> ExecuteTaskResult {
        ExecuteTaskResult {
            success: false,
            error_code: ExecuteTaskResult::INTERNAL_ERROR,
            steps: 0,
            error_string: panicked("the goal", message),
        }
    }

    fn run<'a>(
        &'a self,
        goal: ExecuteTaskGoal,
        _cancel: watch::Receiver<bool>,
        _feedback: mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> Self::Run<'a> {
        Box::pin(async move {
            tokio::task::yield_now().await;
            let steps: u32 = match goal.task.strip_prefix("steps:") {
                Some(n) => n.parse().unwrap(),
                None => panic!("no steps in task {:?}", goal.task),
            };
            let result = ExecuteTaskResult {
                success: true,
                steps,
                ..Default::default()
            };
            (GoalEndStatus::Succeeded, result)
        })
    }
}

#[test]
fn a_goal_that_panics_is_aborted_and_the_next_one_runs() {
    let domain = domain_id().unwrap();
    let mut server_rt = test_node("panicky_server", domain).unwrap();
    let server = server_rt
        .action_server::<ExecuteTask>("/panicky/execute_task")
        .unwrap();
    let mut client_rt = test_node("goal_client", domain).unwrap();
    let client = client_rt
        .action_client::<ExecuteTask>("/panicky/execute_task")
        .unwrap();
    let rt = runtime().unwrap();
    let wait = Duration::from_secs(30);
    let goal = |task: &str| ExecuteTaskGoal {
        task: task.into(),
        step_limit: 0,
    };
    let (first, second) = rt.block_on(async {
        let serving = serve_goals(&server, &Counting, std::future::pending());
        tokio::pin!(serving);
        let calls = async {
            wait_for_server(&client, &client_rt.node, wait)
                .await
                .unwrap();
            let first = send_goal_and_wait(&client, goal("tie"), wait, wait).await;
            let second = send_goal_and_wait(&client, goal("steps:3"), wait, wait).await;
            (first.unwrap(), second.unwrap())
        };
        tokio::select! {
            _ = &mut serving => panic!("the goal loop ended"),
            both = calls => both,
        }
    });
    let (_, status, result) = first;
    assert_eq!(status, GoalStatusEnum::Aborted);
    assert_eq!(result.error_code, ExecuteTaskResult::INTERNAL_ERROR);
    assert!(!result.success);
    assert!(
        result
            .error_string
            .starts_with("internal error: the goal panicked (no steps in task \"tie\")"),
        "{}",
        result.error_string
    );
    let (_, status, result) = second;
    assert_eq!(status, GoalStatusEnum::Succeeded);
    assert!(result.success);
    assert_eq!(result.steps, 3);
}

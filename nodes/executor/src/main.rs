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

use futures::stream::{FuturesUnordered, StreamExt};
use std::future::Future;
use std::pin::Pin;
use std::process::ExitCode;
use std::time::Duration;

use lfd_executor::config::{specs, ExecutorConfig};
use lfd_executor::dds::DdsRobot;
use lfd_executor::policy::{check_goal, task_result, Failure, Outcome, Policy};
use lfd_msgs::lfd::{ExecuteTask, ExecuteTaskFeedback, ExecuteTaskGoal, ExecuteTaskResult};
use lfd_ros::ros2_client::action::{ExecutingGoalHandle, GoalEndStatus};
use lfd_ros::{ActionServerOf, NodeRuntime, RosArgs, RuntimeError};
use tokio::sync::{mpsc, watch};

fn main() -> ExitCode {
    lfd_ros::run_node(
        "executor",
        "the policy loop: look, nearest demonstration, transfer, plan, execute (ExecuteTask)",
        &specs(),
        run,
    )
}

type Server = ActionServerOf<ExecuteTask>;
type Running<'a> = Pin<Box<dyn Future<Output = Result<Outcome, Failure>> + 'a>>;

/// Sends a goal's result, waiting at most 30 s for the client to ask for it.
async fn finish(
    server: &Server,
    handle: ExecutingGoalHandle<ExecuteTaskGoal>,
    status: GoalEndStatus,
    result: ExecuteTaskResult,
) {
    if let Err(e) =
        lfd_ros::action::send_result(server, handle, status, result, Duration::from_secs(30)).await
    {
        log::warn!("ExecuteTask result: {e}");
    }
}

fn result_of(r: &Result<Outcome, Failure>) -> (GoalEndStatus, ExecuteTaskResult) {
    let result = task_result(r);
    let status = match r {
        Ok(_) => GoalEndStatus::Succeeded,
        Err(_) if result.error_code == ExecuteTaskResult::CANCELED => GoalEndStatus::Canceled,
        Err(_) => GoalEndStatus::Aborted,
    };
    (status, result)
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("executor", &specs(), &args)?;
    let config = ExecutorConfig::from_params(&rt.params)?;
    let server = rt.action_server::<ExecuteTask>("~/execute_task")?;
    let robot = DdsRobot::new(rt, config)?;
    let policy = Policy::new(&robot, &robot.config().policy);
    log::info!(
        "serving ExecuteTask (default step limit {})",
        robot.config().policy.step_limit
    );

    let (fb_tx, mut fb_rx) = mpsc::unbounded_channel::<ExecuteTaskFeedback>();
    let mut running: Option<(
        Running<'_>,
        ExecutingGoalHandle<ExecuteTaskGoal>,
        watch::Sender<bool>,
    )> = None;
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    let mut stopping = false;
    // Results being handed over: each waits until its client asks (up to 30 s), which must not
    // hold up the next goal or a cancel, so they run beside the loop.
    let mut finishing = FuturesUnordered::new();
    loop {
        tokio::select! {
            Some(()) = finishing.next(), if !finishing.is_empty() => {}
            _ = &mut shutdown, if !stopping => {
                stopping = true;
                match &running {
                    Some((_, _, cancel)) => { let _ = cancel.send(true); }
                    None => break,
                }
            }
            new = server.receive_new_goal(), if !stopping => {
                let Ok(handle) = new else { continue };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                let Ok(accepted) = server.accept_goal(handle).await else { continue };
                let Ok(exec) = server.start_executing_goal(accepted).await else { continue };
                let invalid = if running.is_some() {
                    Some("another ExecuteTask goal is executing; cancel it first".to_string())
                } else {
                    check_goal(&goal).err()
                };
                if let Some(message) = invalid {
                    log::warn!("ExecuteTask goal aborted: {message}");
                    finishing.push(finish(&server, exec, GoalEndStatus::Aborted, ExecuteTaskResult {
                        success: false,
                        error_code: ExecuteTaskResult::INVALID_GOAL,
                        steps: 0,
                        error_string: message,
                    }));
                    continue;
                }
                log::info!("ExecuteTask goal: task {:?}, step limit {}", goal.task, goal.step_limit);
                let (cancel_tx, cancel_rx) = watch::channel(false);
                let fb = fb_tx.clone();
                let p = &policy;
                let fut: Running<'_> = Box::pin(async move { p.run_goal(&goal, cancel_rx, fb).await });
                running = Some((fut, exec, cancel_tx));
            }
            cancel = server.receive_cancel_request() => {
                let Ok(cancel) = cancel else { continue };
                let ours: Vec<_> = running
                    .iter()
                    .map(|(_, h, _)| h.goal_id())
                    .filter(|id| cancel.contains_goal(id))
                    .collect();
                let _ = server.respond_to_cancel_requests(&cancel, ours.clone().into_iter()).await;
                if !ours.is_empty() {
                    log::info!("ExecuteTask goal canceled");
                    if let Some((_, _, c)) = &running {
                        let _ = c.send(true);
                    }
                }
            }
            Some(f) = fb_rx.recv() => {
                if let Some((_, h, _)) = &running {
                    let _ = server.publish_feedback(h.clone(), f).await;
                }
            }
            r = async { match running.as_mut() { Some((fut, _, _)) => fut.await, None => futures::future::pending().await } } => {
                let Some((_, handle, _)) = running.take() else { continue };
                // Feedback queued before the end still goes out first.
                while let Ok(f) = fb_rx.try_recv() {
                    let _ = server.publish_feedback(handle.clone(), f).await;
                }
                let (status, result) = result_of(&r);
                match &r {
                    Ok(o) => log::info!("ExecuteTask succeeded after {} steps: {}", o.steps, o.message),
                    Err(f) => log::warn!("ExecuteTask ended after {} steps: {}", f.steps, f.error),
                }
                finishing.push(finish(&server, handle, status, result));
                if stopping {
                    break;
                }
            }
        }
    }
    // Results still waiting for their clients (at most 30 s each, all at once).
    while finishing.next().await.is_some() {}
    robot.stop_arms().await;
    log::info!("executor stopped");
    Ok(())
}

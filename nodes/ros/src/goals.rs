//! One goal loop for every action server: new goals are checked, accepted and run one at a
//! time (a new goal either preempts the running one or is refused by its check), cancel
//! requests raise the running goal's cancel flag, feedback is published as the goal sends it,
//! and every result is handed over beside the loop (a client that is slow to ask for it does
//! not hold up the next goal). What a goal does is the server's [`GoalHandler`]. A goal whose
//! run panics is aborted with the handler's [`GoalHandler::panicked`] result, and the server
//! goes on serving.

use std::future::Future;
use std::panic::AssertUnwindSafe;
use std::pin::Pin;
use std::time::Duration;

use futures::stream::{FuturesUnordered, StreamExt};
use futures::FutureExt;
use lfd_msgs::RosAction;
use ros2_client::action::{ExecutingGoalHandle, GoalEndStatus};
use tokio::sync::{mpsc, watch};

use crate::entities::{ActionServerOf, Msg};

/// How long a result waits for its client to ask for it.
const RESULT_WAIT: Duration = Duration::from_secs(30);

/// What an action server does with its goals.
pub trait GoalHandler<A: RosAction> {
    /// A running goal: resolves to its end status and result.
    type Run<'a>: Future<Output = (GoalEndStatus, A::Result)> + 'a
    where
        Self: 'a;

    /// Checks a new goal before it runs (`running`: whether another goal runs now).
    ///
    /// # Errors
    /// The result the goal is aborted with at once; a running goal then goes on.
    fn check(&self, goal: &A::Goal, running: bool) -> Result<(), A::Result>;

    /// The result of a running goal that a new, accepted one preempts (it ends `Aborted`).
    fn preempted(&self, goal: &A::Goal) -> A::Result;

    /// The result of a goal whose run panicked with `message` (it ends `Aborted`): a bug,
    /// reported to the client instead of leaving it waiting.
    fn panicked(&self, goal: &A::Goal, message: &str) -> A::Result;

    /// Whether cancel requests are answered (and raise the running goal's cancel flag).
    fn cancelable(&self) -> bool {
        true
    }

    /// Runs `goal`: until it ends, or `cancel` goes up (then it should stop and end
    /// `Canceled`). Feedback sent on `feedback` is published for the goal.
    fn run<'a>(
        &'a self,
        goal: A::Goal,
        cancel: watch::Receiver<bool>,
        feedback: mpsc::UnboundedSender<A::Feedback>,
    ) -> Self::Run<'a>;
}

/// Returns once the cancel flag is up (never, once nobody can raise it): for a goal's
/// [`GoalHandler::run`] to select on.
pub async fn canceled(cancel: &mut watch::Receiver<bool>) {
    loop {
        if *cancel.borrow_and_update() {
            return;
        }
        if cancel.changed().await.is_err() {
            // The sender is gone: nobody can cancel any more.
            futures::future::pending::<()>().await;
        }
    }
}

/// Sends a result, waiting at most [`RESULT_WAIT`] for the client to ask for it.
async fn finish<A>(
    server: &ActionServerOf<A>,
    handle: ExecutingGoalHandle<A::Goal>,
    status: GoalEndStatus,
    result: A::Result,
) where
    A: RosAction,
    A::Goal: Msg,
    A::Result: Msg,
    A::Feedback: Msg,
{
    if let Err(e) = crate::action::send_result(server, handle, status, result, RESULT_WAIT).await {
        log::warn!("{}: the result was not delivered: {e}", A::TYPE_NAME);
    }
}

/// The running goal: its future, handle, goal and cancel flag.
struct Running<A: RosAction, R> {
    run: Pin<Box<R>>,
    handle: ExecutingGoalHandle<A::Goal>,
    goal: A::Goal,
    cancel: watch::Sender<bool>,
}

/// Serves the goals of `server` with `handler` until `shutdown` resolves; then a running goal
/// is canceled and waited for, and the results still being handed over are waited for (at
/// most 30 s each, all at once).
pub async fn serve_goals<A, H>(
    server: &ActionServerOf<A>,
    handler: &H,
    shutdown: impl Future<Output = ()>,
) where
    A: RosAction,
    A::Goal: Msg,
    A::Result: Msg,
    A::Feedback: Msg,
    H: GoalHandler<A>,
{
    let (fb_tx, mut fb_rx) = mpsc::unbounded_channel::<A::Feedback>();
    let mut running: Option<Running<A, H::Run<'_>>> = None;
    let mut finishing = FuturesUnordered::new();
    let mut stopping = false;
    let cancelable = handler.cancelable();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            Some(()) = finishing.next(), if !finishing.is_empty() => {}
            _ = &mut shutdown, if !stopping => {
                stopping = true;
                match &running {
                    Some(r) => {
                        let _ = r.cancel.send(true);
                    }
                    None => break,
                }
            }
            new = server.receive_new_goal(), if !stopping => {
                let Ok(handle) = new else { continue };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                let checked = handler.check(&goal, running.is_some());
                let Ok(accepted) = server.accept_goal(handle).await else { continue };
                let Ok(exec) = server.start_executing_goal(accepted).await else { continue };
                match checked {
                    Err(result) => {
                        finishing.push(finish::<A>(server, exec, GoalEndStatus::Aborted, result));
                    }
                    Ok(()) => {
                        if let Some(old) = running.take() {
                            let result = handler.preempted(&old.goal);
                            finishing.push(finish::<A>(server, old.handle, GoalEndStatus::Aborted, result));
                        }
                        let (cancel, cancel_rx) = watch::channel(false);
                        running = Some(Running {
                            run: Box::pin(handler.run(goal.clone(), cancel_rx, fb_tx.clone())),
                            handle: exec,
                            goal,
                            cancel,
                        });
                    }
                }
            }
            cancel = server.receive_cancel_request(), if cancelable => {
                let Ok(cancel) = cancel else { continue };
                let ours: Vec<_> = running
                    .iter()
                    .map(|r| r.handle.goal_id())
                    .filter(|id| cancel.contains_goal(id))
                    .collect();
                let _ = server.respond_to_cancel_requests(&cancel, ours.clone().into_iter()).await;
                if !ours.is_empty() {
                    if let Some(r) = &running {
                        log::info!("{} goal canceled", A::TYPE_NAME);
                        let _ = r.cancel.send(true);
                    }
                }
            }
            Some(f) = fb_rx.recv() => {
                if let Some(r) = &running {
                    let _ = server.publish_feedback(r.handle.clone(), f).await;
                }
            }
            (status, result) = async {
                match running.as_mut() {
                    // The future is dropped after it panicked, never polled again.
                    Some(r) => match AssertUnwindSafe(r.run.as_mut()).catch_unwind().await {
                        Ok(ended) => ended,
                        Err(p) => {
                            let message = crate::workers::panic_message(&*p);
                            log::error!("{} goal panicked: {message}", A::TYPE_NAME);
                            (GoalEndStatus::Aborted, handler.panicked(&r.goal, &message))
                        }
                    },
                    None => futures::future::pending().await,
                }
            } => {
                let Some(r) = running.take() else { continue };
                // Feedback queued before the end still goes out first.
                while let Ok(f) = fb_rx.try_recv() {
                    let _ = server.publish_feedback(r.handle.clone(), f).await;
                }
                finishing.push(finish::<A>(server, r.handle, status, result));
                if stopping {
                    break;
                }
            }
        }
    }
    while finishing.next().await.is_some() {}
}

//! ROS 2 actions on top of ros2-client's action client and server, generic over the action's
//! goal, result and feedback types: QoS profiles matching rclcpp's action defaults, waiting
//! for an action server, sending a goal and waiting for its result with bounded waits, and
//! sending a server's result without blocking forever on a client that never asks for it.

use std::time::Duration;

use ros2_client::action::{
    ActionClient, ActionClientQosPolicies, ActionServerQosPolicies, AsyncActionServer,
    ExecutingGoalHandle, GoalEndStatus, GoalId, GoalStatusEnum,
};
use ros2_client::{Message, Node};

use crate::error::RuntimeError;
use crate::qos;

/// QoS of an action server: reliable services and feedback, latched status (rclcpp's
/// `rcl_action` defaults).
pub fn server_qos() -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: qos::services(),
        result_service: qos::services(),
        cancel_service: qos::services(),
        feedback_publisher: qos::reliable(),
        status_publisher: qos::latched(),
    }
}

/// QoS of an action client, matching [`server_qos`].
pub fn client_qos() -> ActionClientQosPolicies {
    ActionClientQosPolicies {
        goal_service: qos::services(),
        result_service: qos::services(),
        cancel_service: qos::services(),
        feedback_subscription: qos::reliable(),
        status_subscription: qos::latched(),
    }
}

/// Waits until the action server's goal and result services are matched.
///
/// # Errors
/// [`RuntimeError::Timeout`] if they are not within `timeout`.
pub async fn wait_for_server<G, R, F>(
    client: &ActionClient<G, R, F>,
    node: &Node,
    timeout: Duration,
) -> Result<(), RuntimeError>
where
    G: Message + Clone + 'static,
    R: Message + Clone + 'static,
    F: Message + 'static,
{
    // ros2-client's wait can miss a match that happens while it starts waiting (seen as a
    // server that is never found although it is up), so wait in short rounds, each of which
    // first checks the matches already made.
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let both = async {
            client.goal_client().wait_for_service(node).await;
            client.result_client().wait_for_service(node).await;
        };
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        if left.is_zero() {
            return Err(RuntimeError::Timeout(timeout.as_secs_f64()));
        }
        if tokio::time::timeout(left.min(Duration::from_secs(1)), both)
            .await
            .is_ok()
        {
            return Ok(());
        }
    }
}

/// Sends a goal and waits for its result: at most `accept_timeout` for the server's answer
/// to the goal and `result_timeout` for the result.
///
/// # Returns
/// The goal's id, its final status and the result.
///
/// # Errors
/// [`RuntimeError::Ros`] if the goal was rejected or a call failed, [`RuntimeError::Timeout`]
/// if a wait ran out.
pub async fn send_goal_and_wait<G, R, F>(
    client: &ActionClient<G, R, F>,
    goal: G,
    accept_timeout: Duration,
    result_timeout: Duration,
) -> Result<(GoalId, GoalStatusEnum, R), RuntimeError>
where
    G: Message + Clone + 'static,
    R: Message + Clone + 'static,
    F: Message + 'static,
{
    let (id, resp) = tokio::time::timeout(accept_timeout, client.async_send_goal(goal))
        .await
        .map_err(|_| RuntimeError::Timeout(accept_timeout.as_secs_f64()))?
        .map_err(|e| RuntimeError::Ros(format!("cannot send the goal: {e:?}")))?;
    if !resp.accepted {
        return Err(RuntimeError::Ros(
            "the action server rejected the goal".into(),
        ));
    }
    let (status, result) = tokio::time::timeout(result_timeout, client.async_request_result(id))
        .await
        .map_err(|_| RuntimeError::Timeout(result_timeout.as_secs_f64()))?
        .map_err(|e| RuntimeError::Ros(format!("cannot get the result: {e:?}")))?;
    Ok((id, status, result))
}

/// Sends the result of an executing goal, waiting at most `timeout` for the client's result
/// request (ros2-client answers a result request, so a client that never asks would block the
/// server forever).
///
/// # Errors
/// [`RuntimeError::Timeout`] if no client asked in time, [`RuntimeError::Ros`] if sending
/// failed.
pub async fn send_result<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    handle: ExecutingGoalHandle<G>,
    status: GoalEndStatus,
    result: R,
    timeout: Duration,
) -> Result<(), RuntimeError>
where
    G: Message + Clone + 'static,
    R: Message + Clone + 'static,
    F: Message + 'static,
{
    tokio::time::timeout(timeout, server.send_result_response(handle, status, result))
        .await
        .map_err(|_| RuntimeError::Timeout(timeout.as_secs_f64()))?
        .map_err(|e| RuntimeError::Ros(format!("cannot send the action result: {e:?}")))
}

//! Calling services with a deadline.
//!
//! DDS discovery is not symmetric: a client can see the server's endpoints before the server
//! sees the client's, so the reply to a first request can be lost. [`call_resending`] sends an
//! idempotent request again until a reply arrives; [`call`] sends once (for requests that must
//! not run twice, after an idempotent call has shown that replies get through).

use std::time::Duration;

use ros2_client::{Client, Message};

use crate::error::RuntimeError;

async fn attempt<Req, Resp>(
    client: &Client<Req, Resp>,
    req: Req,
    wait: Duration,
) -> Result<Option<Resp>, RuntimeError>
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    let id = client
        .async_send_request(req)
        .await
        .map_err(|e| RuntimeError::Ros(format!("cannot send the request: {e:?}")))?;
    match tokio::time::timeout(wait, client.async_receive_response(id)).await {
        Ok(Ok(resp)) => Ok(Some(resp)),
        Ok(Err(e)) => Err(RuntimeError::Ros(format!(
            "cannot read the response: {e:?}"
        ))),
        Err(_) => Ok(None),
    }
}

/// Sends `req` once and waits up to `timeout` for the reply.
///
/// # Errors
/// [`RuntimeError::Timeout`] if no reply came in time; [`RuntimeError::Ros`] if sending or
/// reading failed.
pub async fn call<Req, Resp>(
    client: &Client<Req, Resp>,
    req: Req,
    timeout: Duration,
) -> Result<Resp, RuntimeError>
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    attempt(client, req, timeout)
        .await?
        .ok_or(RuntimeError::Timeout(timeout.as_secs_f64()))
}

/// Sends `req` every `resend` until a reply arrives or `timeout` has passed. Only for requests
/// that may run more than once (queries).
///
/// # Errors
/// As [`call`].
pub async fn call_resending<Req, Resp>(
    client: &Client<Req, Resp>,
    req: Req,
    timeout: Duration,
    resend: Duration,
) -> Result<Resp, RuntimeError>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        if left.is_zero() {
            return Err(RuntimeError::Timeout(timeout.as_secs_f64()));
        }
        if let Some(resp) = attempt(client, req.clone(), resend.min(left)).await? {
            return Ok(resp);
        }
    }
}

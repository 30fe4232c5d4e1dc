//! Calling services with a deadline.
//!
//! DDS discovery is not symmetric: a client can see the server's endpoints before the server
//! sees the client's, so the reply to a first request can be lost. [`call_resending`] sends an
//! idempotent request again until a reply arrives; [`call`] sends once (for requests that must
//! not run twice, after an idempotent call has shown that replies get through).
//!
//! A resending call takes the reply to *any* of the requests it sent. A server that takes
//! longer than the resend interval to answer (a plan on a loaded machine) would otherwise
//! never be heard: each reply would answer a request the caller had stopped waiting for,
//! while the resends queue up behind it.

use std::time::Duration;

use ros2_client::{Client, Message, RmwRequestId};

use crate::error::RuntimeError;

/// How often a waiting call looks for a reply. ros2-client's only asynchronous receive waits
/// for one request id and drops replies to the others, so the reply queue is polled instead.
const POLL: Duration = Duration::from_millis(2);

async fn send<Req, Resp>(client: &Client<Req, Resp>, req: Req) -> Result<RmwRequestId, RuntimeError>
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    client
        .async_send_request(req)
        .await
        .map_err(|e| RuntimeError::Ros(format!("cannot send the request: {e:?}")))
}

/// Waits until `until` for a reply to one of `sent`; replies to other requests (late answers
/// to an earlier call) are dropped.
async fn receive_any<Req, Resp>(
    client: &Client<Req, Resp>,
    sent: &[RmwRequestId],
    until: tokio::time::Instant,
) -> Result<Option<Resp>, RuntimeError>
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    loop {
        while let Some((id, resp)) = client
            .receive_response()
            .map_err(|e| RuntimeError::Ros(format!("cannot read the response: {e:?}")))?
        {
            if sent.contains(&id) {
                return Ok(Some(resp));
            }
        }
        let now = tokio::time::Instant::now();
        if now >= until {
            return Ok(None);
        }
        tokio::time::sleep(POLL.min(until - now)).await;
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
    let until = tokio::time::Instant::now() + timeout;
    let id = send(client, req).await?;
    receive_any(client, &[id], until)
        .await?
        .ok_or(RuntimeError::Timeout(timeout.as_secs_f64()))
}

/// Sends `req` every `resend` until a reply to any of the copies sent arrives or `timeout`
/// has passed. Only for requests that may run more than once (queries).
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
    let mut sent = Vec::new();
    loop {
        let now = tokio::time::Instant::now();
        if now >= deadline {
            return Err(RuntimeError::Timeout(timeout.as_secs_f64()));
        }
        sent.push(send(client, req.clone()).await?);
        let until = (now + resend.max(POLL)).min(deadline);
        if let Some(resp) = receive_any(client, &sent, until).await? {
            return Ok(resp);
        }
    }
}

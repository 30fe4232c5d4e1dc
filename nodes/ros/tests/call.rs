//! `call_resending` over real DDS against a server slower than the resend interval: the server
//! answers each request only once the next copy has arrived, so every reply answers a request
//! the caller has already sent again. The call must take it (before, it waited for the reply
//! to its newest copy only and timed out).
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lfd_msgs::std_srvs::{Trigger, TriggerRequest, TriggerResponse};
use lfd_ros::call::call_resending;
use lfd_ros::testing::{domain_id, runtime, test_node};

#[test]
fn a_resending_call_takes_the_reply_to_an_earlier_copy() {
    let domain = domain_id().unwrap();
    let mut server_rt = test_node("slow_server", domain).unwrap();
    let server = server_rt.server::<Trigger>("/slow_trigger").unwrap();
    let mut client_rt = test_node("impatient_client", domain).unwrap();
    let cl = client_rt.client::<Trigger>("/slow_trigger").unwrap();
    let rt = runtime().unwrap();
    // Always one request behind: request k is answered when request k + 1 arrives.
    rt.spawn(async move {
        let mut previous = None;
        let mut received = 0u32;
        loop {
            let Ok((id, _)) = server.async_receive_request().await else {
                continue;
            };
            received += 1;
            if let Some(p) = previous.replace(id) {
                let resp = TriggerResponse {
                    success: true,
                    message: format!("answered after copy {received} arrived"),
                };
                let _ = server.async_send_response(p, resp).await;
            }
        }
    });
    let resp = rt
        .block_on(call_resending(
            &cl,
            TriggerRequest::default(),
            Duration::from_secs(30),
            Duration::from_millis(200),
        ))
        .unwrap();
    assert!(resp.success);
    assert!(
        resp.message.starts_with("answered after copy "),
        "{}",
        resp.message
    );
    let copy: u32 = resp.message["answered after copy ".len()..]
        .trim_end_matches(" arrived")
        .parse()
        .unwrap();
    assert!(copy >= 2, "the first copy cannot be answered alone: {copy}");
}

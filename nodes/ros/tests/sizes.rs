//! Large messages over real DDS (the patched RustDDS, `third_party/rustdds/PATCHES.md`):
//! service replies of 100 kB, 1 MB and 10 MB under the Enhanced (rmw_fastrtps) and Cyclone
//! (rmw_cyclonedds) mappings, and a reliable topic of 10 MB clouds at 10 Hz for 10 s with none
//! lost. (The Basic mapping is left out: between two ros2-client nodes not even a small
//! request is answered under it.)
//!
//! Before patch 1, a reply of more than one datagram (about 64 kB) never arrived: every
//! DATA_FRAG of a reply carries the related sample identity as inline QoS, and was written one
//! byte longer than its header said.
//!
//! Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::{Duration, Instant};

use lfd_msgs::lfd::{GetDemo, GetDemoRequest, GetDemoResponse};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_ros::call::{call, call_resending};
use lfd_ros::testing::{domain_id, runtime, test_node_with, AckedPublisher};
use lfd_ros::{qos, NodeRuntime};
use ros2_client::qos::History;

/// A cloud message of `bytes` data bytes, each byte `(k * 31 + seq) % 251`.
fn cloud(bytes: usize, seq: u32) -> PointCloud2 {
    PointCloud2 {
        height: 1,
        width: (bytes / 16) as u32,
        point_step: 16,
        row_step: bytes as u32,
        data: (0..bytes)
            .map(|k| ((k as u64 * 31 + u64::from(seq)) % 251) as u8)
            .collect(),
        is_dense: true,
        ..Default::default()
    }
}

fn node(name: &str, domain: u32, mapping: &str) -> NodeRuntime {
    let m = format!("service_mapping:={mapping}");
    test_node_with(name, domain, &["-p", &m]).unwrap()
}

/// A server answers each `GetDemo` whose `segment_index` is `n` with a look cloud of `n`
/// bytes; the client asks for 100 kB, 1 MB and 10 MB and checks every byte.
fn replies_arrive(mapping: &str) {
    let domain = domain_id().unwrap();
    let mut server_rt = node("big_reply_server", domain, mapping);
    let server = server_rt.server::<GetDemo>("/big_reply").unwrap();
    let mut client_rt = node("big_reply_client", domain, mapping);
    let client = client_rt.client::<GetDemo>("/big_reply").unwrap();
    let rt = runtime().unwrap();
    rt.spawn(async move {
        loop {
            let Ok((id, req)) = server.async_receive_request().await else {
                continue;
            };
            let resp = GetDemoResponse {
                success: true,
                message: req.demo_id.clone(),
                look_cloud: cloud(req.segment_index as usize, req.segment_index),
                ..Default::default()
            };
            let _ = server.async_send_response(id, resp).await;
        }
    });
    // Discovery first, with a small idempotent call sent until it is answered; then each
    // large reply must arrive to a request sent once.
    rt.block_on(call_resending(
        &client,
        GetDemoRequest::default(),
        Duration::from_secs(60),
        Duration::from_millis(500),
    ))
    .unwrap_or_else(|e| panic!("{mapping}: the first, small call: {e}"));
    for bytes in [100_000usize, 1_000_000, 10_000_000] {
        let start = Instant::now();
        let resp: GetDemoResponse = rt
            .block_on(call(
                &client,
                GetDemoRequest {
                    demo_id: format!("{bytes} bytes"),
                    segment_index: bytes as u32,
                },
                Duration::from_secs(60),
            ))
            .unwrap_or_else(|e| panic!("{mapping}: a reply of {bytes} bytes: {e}"));
        assert_eq!(resp.message, format!("{bytes} bytes"));
        assert!(
            resp.look_cloud == cloud(bytes, bytes as u32),
            "{mapping}: the reply of {bytes} bytes arrived changed"
        );
        println!(
            "{mapping}: a reply of {bytes} bytes in {:.3} s",
            start.elapsed().as_secs_f64()
        );
    }
}

#[test]
fn replies_of_10_mb_arrive_under_the_enhanced_mapping() {
    replies_arrive("enhanced");
}

#[test]
fn replies_of_10_mb_arrive_under_the_cyclone_mapping() {
    replies_arrive("cyclone");
}

/// 100 clouds of 10 MB, one every 100 ms, on a reliable topic (the writer keeps the last 10,
/// one second of clouds; the reader keeps all 100, so that a test process that falls behind on
/// two busy cores loses nothing to its own history): every one arrives, in order and intact.
#[test]
fn a_reliable_topic_carries_10_mb_clouds_at_10_hz() {
    const N: u32 = 100;
    const BYTES: usize = 10_000_000;
    let domain = domain_id().unwrap();
    let qos = qos::reliable().history(History::KeepLast { depth: 10 });
    let mut sub_rt = node("cloud_listener", domain, "enhanced");
    let sub = sub_rt
        .subscription_as::<PointCloud2>(
            "/big_clouds",
            &qos,
            &qos.clone().history(History::KeepLast { depth: N as usize }),
        )
        .unwrap();
    let mut pub_rt = node("cloud_talker", domain, "enhanced");
    let publisher = AckedPublisher::<PointCloud2>::new(&mut pub_rt, "/big_clouds", &qos).unwrap();
    let rt = runtime().unwrap();
    // The listener checks each cloud as it comes and keeps only the sequence numbers.
    let received = rt.spawn(async move {
        use futures::StreamExt;
        let stream = sub.async_stream();
        futures::pin_mut!(stream);
        let mut got = Vec::new();
        // Until the last cloud, or 10 s without one.
        while let Ok(next) = tokio::time::timeout(Duration::from_secs(10), stream.next()).await {
            match next {
                Some(Ok((m, _))) => {
                    let k = u32::from(m.data.first().copied().unwrap_or(255));
                    assert!(m == cloud(BYTES, k), "cloud {k} arrived changed");
                    got.push(k);
                    if k + 1 == N {
                        break;
                    }
                }
                Some(Err(e)) => panic!("the subscription failed: {e:?}"),
                None => break,
            }
        }
        got
    });
    let start = Instant::now();
    rt.block_on(async {
        publisher.wait_for_subscriptions(1).await;
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        for k in 0..N {
            let m = cloud(BYTES, k);
            tick.tick().await;
            publisher.publish(m).await.unwrap();
        }
        tokio::time::timeout(
            Duration::from_secs(60),
            publisher.wait_for_acknowledgments(),
        )
        .await
        .expect("every cloud acknowledged within 60 s")
        .unwrap();
    });
    let got = rt
        .block_on(async { tokio::time::timeout(Duration::from_secs(60), received).await })
        .expect("every cloud received within 60 s")
        .unwrap();
    assert_eq!(
        got,
        (0..N).collect::<Vec<u32>>(),
        "clouds lost or out of order"
    );
    println!(
        "{N} clouds of {BYTES} bytes at 10 Hz, all delivered, in {:.1} s",
        start.elapsed().as_secs_f64()
    );
}

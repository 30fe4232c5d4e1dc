//! The registration node over real DDS under requests too large to serve: a cloud over
//! `max_points` is refused at once with a message naming the limit, and a long registration
//! does not keep the node from answering another client meanwhile (requests are served off the
//! thread that takes them). Before this, 50,000 points under the transfer setting aborted the
//! node on a failed 20 GB allocation, and 5,000 points kept it deaf for 69 s (issue 22).
//!
//! Runs inside the private network namespace of the README's test command.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::time::Duration;

use common::{data_dir, read_pcd};
use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::lfd::{RegisterClouds, RegisterCloudsRequest, RegistrationParams};
use lfd_msgs::std_msgs::Header;
use lfd_ros::call::{call, call_resending};
use lfd_ros::cloud2::{encode, EncodeOptions};
use lfd_ros::testing;

const T: Duration = Duration::from_secs(120);

fn cloud(points: &[[f64; 3]]) -> lfd_msgs::sensor_msgs::PointCloud2 {
    let h = Header {
        stamp: Time::default(),
        frame_id: "base_footprint".into(),
    };
    encode(h, points, None, EncodeOptions::default()).unwrap()
}

/// `k` copies of `c`, 4 mm apart in z.
fn copies(c: &[[f64; 3]], k: usize) -> Vec<[f64; 3]> {
    (0..k)
        .flat_map(|j| c.iter().map(move |p| [p[0], p[1], p[2] + 0.004 * j as f64]))
        .collect()
}

fn request(source: &[[f64; 3]], target: &[[f64; 3]]) -> RegisterCloudsRequest {
    RegisterCloudsRequest {
        source: cloud(source),
        target: cloud(target),
        params: RegistrationParams::transfer(),
    }
}

#[test]
fn large_requests_are_refused_at_once_and_a_long_one_leaves_the_node_serving() {
    let dir = data_dir().join("pairs");
    let src = read_pcd(&dir.join("h200000_N200_src.pcd"));
    let tgt = read_pcd(&dir.join("h200000_N200_tgt.pcd"));
    let domain = testing::domain_id().unwrap();
    // 1,600 points are allowed and take seconds (the transfer setting is O(n³)).
    let extra = ["-p".to_string(), "max_points:=1600".to_string()];
    let _node = testing::spawn_node(
        Path::new(env!("CARGO_BIN_EXE_registration_node")),
        domain,
        &extra,
    )
    .unwrap();
    let mut good_rt = testing::test_node("serving_good_client", domain).unwrap();
    let good = good_rt
        .client::<RegisterClouds>("/registration/register_clouds")
        .unwrap();
    let mut long_rt = testing::test_node("serving_long_client", domain).unwrap();
    let long = long_rt
        .client::<RegisterClouds>("/registration/register_clouds")
        .unwrap();
    let rt = testing::runtime().unwrap();
    let good_req = request(&src, &tgt);

    // Both clients hear the node (a registration may run twice here: it is a query).
    for c in [&good, &long] {
        let r = rt
            .block_on(call_resending(
                c,
                good_req.clone(),
                T,
                Duration::from_secs(2),
            ))
            .unwrap();
        assert!(r.success, "{}", r.message);
    }

    // 50,000 and 5,000 points: refused at once, naming the limit.
    for (k, points) in [(250, 50_000), (25, 5_000)] {
        let r = rt
            .block_on(call(&good, request(&src, &copies(&tgt, k)), T))
            .unwrap();
        assert!(!r.success);
        assert!(
            r.message.contains(&format!(
                "target cloud has {points} points, more than the 1600 allowed (the registration node's max_points parameter)"
            )),
            "{}",
            r.message
        );
    }

    // A long registration (1,600 points a side) from one client; meanwhile the other client's
    // request is answered, and the long one then gets its own answer.
    let long_req = request(&copies(&src, 8), &copies(&tgt, 8));
    let (sent_tx, sent_rx) = tokio::sync::oneshot::channel();
    let long_call = rt.spawn(async move {
        let id = long.async_send_request(long_req).await.unwrap();
        sent_tx.send(()).unwrap();
        let until = tokio::time::Instant::now() + T;
        while tokio::time::Instant::now() < until {
            if let Some((rid, resp)) = long.receive_response().unwrap() {
                if rid == id {
                    return Some(resp);
                }
            }
            tokio::time::sleep(Duration::from_millis(2)).await;
        }
        None
    });
    // The long request is sent first.
    rt.block_on(sent_rx).unwrap();
    let r = rt.block_on(call(&good, good_req.clone(), T)).unwrap();
    assert!(r.success, "{}", r.message);
    assert!(
        !long_call.is_finished(),
        "the long registration ended before the short one was answered"
    );
    let r = rt
        .block_on(long_call)
        .unwrap()
        .expect("no reply to the long registration");
    assert!(r.success, "{}", r.message);
    assert_eq!(r.forward.centres.len(), 1600);
    let r = rt.block_on(call(&good, good_req, T)).unwrap();
    assert!(r.success, "{}", r.message);
}

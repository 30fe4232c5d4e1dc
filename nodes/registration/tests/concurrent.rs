//! Many clients at once: each of `LFD_CLIENTS` (default 20) RustDDS clients, in a participant
//! of its own, sends one `RegisterClouds` per round, all at once, for 5 rounds; every request
//! must be answered. (`LFD_NODE_LOG` sets the node's log level for a diagnosis.) With 100
//! clients on 2 cores it fails today: the rounds got 0–100 of 100 (docs/results.md). The
//! Cyclone DDS clients' test is `interop_service.rs`.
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

fn cloud(points: &[[f64; 3]]) -> lfd_msgs::sensor_msgs::PointCloud2 {
    let h = Header {
        stamp: Time::default(),
        frame_id: "base_footprint".into(),
    };
    encode(h, points, None, EncodeOptions::default()).unwrap()
}

#[test]
fn every_request_of_many_concurrent_clients_is_answered() {
    let clients: usize = std::env::var("LFD_CLIENTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let dir = data_dir().join("pairs");
    let src = read_pcd(&dir.join("h200000_N200_src.pcd"));
    let tgt = read_pcd(&dir.join("h200000_N200_tgt.pcd"));
    let domain = testing::domain_id().unwrap();
    let log = std::env::var("LFD_NODE_LOG").unwrap_or_else(|_| "warn".into());
    let node = testing::spawn_node(
        Path::new(env!("CARGO_BIN_EXE_registration_node")),
        domain,
        &["-p".into(), format!("log_level:={log}")],
    )
    .unwrap();
    let t0 = std::time::Instant::now();
    let req = RegisterCloudsRequest {
        source: cloud(&src),
        target: cloud(&tgt),
        params: RegistrationParams::cost(),
    };
    let rt = testing::runtime().unwrap();
    let mut nodes = Vec::new();
    let mut handles = Vec::new();
    for k in 0..clients {
        let mut n = testing::test_node(&format!("concurrent_client_{k}"), domain).unwrap();
        let c = n
            .client::<RegisterClouds>("/registration/register_clouds")
            .unwrap();
        nodes.push(n);
        handles.push(std::sync::Arc::new(c));
    }
    // Every client hears the node first (a query may run twice).
    let warm: Vec<_> = handles
        .iter()
        .map(|c| {
            let (c, req) = (c.clone(), req.clone());
            rt.spawn(async move {
                call_resending(
                    c.as_ref(),
                    req,
                    Duration::from_secs(300),
                    Duration::from_secs(2),
                )
                .await
            })
        })
        .collect();
    for h in warm {
        let r = rt.block_on(h).unwrap().unwrap();
        assert!(r.success, "{}", r.message);
    }
    println!(
        "{:.1} s: every client heard the node",
        t0.elapsed().as_secs_f64()
    );
    let mut answered = Vec::new();
    for _round in 0..5 {
        let calls: Vec<_> = handles
            .iter()
            .map(|c| {
                let (c, req) = (c.clone(), req.clone());
                rt.spawn(async move { call(c.as_ref(), req, Duration::from_secs(60)).await })
            })
            .collect();
        let ok = calls
            .into_iter()
            .map(|h| rt.block_on(h).unwrap())
            .filter(|r| r.as_ref().is_ok_and(|r| r.success))
            .count();
        answered.push(ok);
        println!("{:.1} s: round answered {ok}", t0.elapsed().as_secs_f64());
    }
    println!(
        "answered per round of {clients}: {answered:?}; node pid {:?} alive: {}",
        node.id(),
        node.signal(0).is_ok()
    );
    assert_eq!(answered, vec![clients; 5]);
}

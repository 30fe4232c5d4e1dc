//! The perception node over real DDS: this test process publishes a synthetic Kinect frame and
//! the camera's transform, and calls `~/get_rope_cloud` of a `perception_node` process.
//! Runs inside the private network namespace of the README's test command (loopback only).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::geometry_msgs::TransformStamped;
use lfd_msgs::lfd::{GetRopeCloud, GetRopeCloudRequest};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_perception::synth::{render_frame, SceneSpec};
use lfd_ros::call::call_resending;
use lfd_ros::{qos, testing};

fn dist_to(p: &[f64; 3], lines: &[Vec<[f64; 3]>]) -> f64 {
    lines
        .iter()
        .flatten()
        .map(|q| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt())
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rope_cloud_over_dds() {
    let domain = lfd_ros::testing::domain_id().unwrap();
    let _node = testing::spawn_node(
        Path::new(env!("CARGO_BIN_EXE_perception_node")),
        domain,
        &[],
    )
    .unwrap();
    let mut rt = testing::test_node("perception_test_client", domain).unwrap();
    let frame = render_frame(&SceneSpec::default());
    let stamp = Time {
        sec: 1000,
        nanosec: 0,
    };

    // The camera's pose, latched on /tf_static.
    let tf_pub = rt
        .publisher::<TFMessage>("/tf_static", &qos::tf_static())
        .unwrap();
    tf_pub
        .async_publish(TFMessage {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp,
                    frame_id: "base_footprint".into(),
                },
                child_frame_id: "head_mount_kinect_rgb_optical_frame".into(),
                transform: lfd_ros::convert::iso_to_transform(&frame.base_from_camera),
            }],
        })
        .await
        .unwrap();

    // The camera: publishes `current` every 50 ms.
    let mut good = frame.cloud.clone();
    good.header.stamp = stamp;
    let current = Arc::new(Mutex::new(Some(good.clone())));
    let cam_pub = rt
        .publisher::<PointCloud2>(
            "/head_mount_kinect/depth_registered/points",
            &qos::sensor_data(),
        )
        .unwrap();
    let cur = current.clone();
    let camera = tokio::spawn(async move {
        loop {
            let msg = cur.lock().unwrap().clone();
            if let Some(m) = msg {
                let _ = cam_pub.async_publish(m).await;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });

    let client = rt
        .client::<GetRopeCloud>("/perception/get_rope_cloud")
        .unwrap();
    // Requests wait up to 10 s for a fresh frame: large best-effort frames are lost under load
    // (9.8 MB every 50 ms), and the node's default 2 s was sometimes not enough here.
    let ask = |timeout: f64| {
        call_resending(
            &client,
            GetRopeCloudRequest { timeout },
            Duration::from_secs(60),
            Duration::from_secs(3),
        )
    };

    // 1. The rope, in the base frame, with the camera frame's stamp.
    let resp = ask(10.0).await.unwrap();
    assert!(resp.success, "{}", resp.message);
    assert_eq!(resp.cloud.header.frame_id, "base_footprint");
    assert_eq!(resp.cloud.header.stamp, stamp);
    let pts = lfd_ros::cloud2::decode(&resp.cloud).unwrap().points;
    assert_eq!(pts.len() as u32, resp.num_points);
    assert!(pts.len() > 80, "{}", resp.message);
    let worst = pts
        .iter()
        .map(|p| dist_to(p, &frame.centrelines))
        .fold(0.0, f64::max);
    assert!(worst < 0.015, "a rope point is {worst} m from the rope");

    // 2. A frame in a frame TF does not know: the reply says so.
    let mut unknown = good.clone();
    unknown.header.frame_id = "mystery_camera".into();
    *current.lock().unwrap() = Some(unknown);
    let mut msg = String::new();
    for _ in 0..20 {
        let r = ask(10.0).await.unwrap();
        if !r.success {
            msg = r.message;
            break;
        }
    }
    assert!(
        msg.contains("no transform from 'mystery_camera' to 'base_footprint'"),
        "{msg}"
    );

    // 3. No rope in view: a clear failure, not an empty cloud.
    let empty = render_frame(&SceneSpec {
        ropes: vec![],
        ..SceneSpec::default()
    });
    let mut empty_cloud = empty.cloud;
    empty_cloud.header.stamp = stamp;
    *current.lock().unwrap() = Some(empty_cloud);
    let mut msg = String::new();
    for _ in 0..20 {
        let r = ask(10.0).await.unwrap();
        if !r.success && r.message.starts_with("no rope in view") {
            msg = r.message;
            break;
        }
    }
    assert!(
        msg.starts_with("no rope in view: of 307200 points"),
        "{msg}"
    );

    // 4. The camera stops: the request times out with a reason, and the node keeps serving.
    *current.lock().unwrap() = None;
    camera.abort();
    let mut r = ask(0.3).await.unwrap();
    for _ in 0..5 {
        if r.message.starts_with("no camera frame") {
            break;
        }
        r = ask(0.3).await.unwrap(); // a frame still in flight when the camera stopped
    }
    assert!(!r.success);
    assert!(
        r.message.contains(
            "no camera frame on /head_mount_kinect/depth_registered/points within 0.30 s"
        ),
        "{}",
        r.message
    );
}

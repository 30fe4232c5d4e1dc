//! Interop with Eclipse Cyclone DDS, the DDS under rmw_cyclonedds, in the directions the
//! other Cyclone tests do not cover: a full 640 × 480 camera frame from the Python peer
//! (`tests/interop/cyclone_peer.py`, PyPI `cyclonedds`) that perception turns into a rope
//! cloud, and a `GetDemo` reply of 1.4 MB (a 60 s segment at 100 Hz) under the Enhanced and
//! the Cyclone service mappings. Run inside a private network namespace (the README's test
//! command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::Command;

use lfd_e2e::interop::{camera_frame, check, long_segment_library, spawn};
use lfd_e2e::{root, rope_cloud_from_peer, runtime, scratch, serial};
use lfd_msgs::cdr::to_cdr;
use lfd_msgs::lfd::GetRopeCloud;
use lfd_ros::testing;

fn peer() -> PathBuf {
    root().join("tests/interop/cyclone_peer.py")
}

fn python() -> String {
    std::env::var("LFD_PYTHON").unwrap_or_else(|_| "python3".into())
}

#[test]
fn a_cyclone_peer_sends_a_camera_frame_and_takes_a_large_reply() {
    let _g = serial();
    let dir = scratch("cyclone_interop");
    let domain = testing::domain_id().unwrap();

    let lib_path = dir.join("demos.db");
    let long = long_segment_library(&lib_path);
    let _perception = spawn(
        "perception_node",
        "lfd_perception",
        domain,
        &["-p".into(), "input_topic:=/cyclone/points".into()],
    );
    let _enhanced = spawn(
        "demo_library_node",
        "lfd_demo_library",
        domain,
        &["-p".into(), format!("library:={}", lib_path.display())],
    );
    let _cyclone = spawn(
        "demo_library_node",
        "lfd_demo_library",
        domain,
        &[
            "-p".into(),
            format!("library:={}", lib_path.display()),
            "-p".into(),
            "service_mapping:=cyclone".into(),
            "-r".into(),
            "__node:=cyclone_library".into(),
        ],
    );
    let mut rt_node = testing::test_node("cyclone_test", domain).unwrap();
    let rt = runtime();

    // 1. A frame from Cyclone, turned into a rope cloud by perception.
    let (frame, _camera_pose) = camera_frame(&mut rt_node, &rt);
    let frame_path = dir.join("camera_out.cdr");
    std::fs::write(&frame_path, to_cdr(&frame)).unwrap();
    let mut publisher = Command::new(python())
        .arg(peer())
        .args(["cloud-out", "/cyclone/points"])
        .arg(&frame_path)
        .arg("120")
        .env("ROS_DOMAIN_ID", domain.to_string())
        .spawn()
        .unwrap();
    let rope_client = rt_node
        .client::<GetRopeCloud>("/perception/get_rope_cloud")
        .unwrap();
    let (rope, asked) = rope_cloud_from_peer(&rt, &rope_client);
    let _ = publisher.kill();
    let _ = publisher.wait();
    assert!(rope.success, "after {asked} requests: {}", rope.message);
    assert!(rope.num_points > 80, "{} points", rope.num_points);
    println!(
        "perception: {} rope points from Cyclone's frame (request {asked})",
        rope.num_points
    );

    // 2. GetDemo of the 60 s segment under both mappings.
    for (service, mapping) in [
        ("/demo_library/get", "enhanced"),
        ("/cyclone_library/get", "cyclone"),
    ] {
        let out = check(
            Command::new(python())
                .arg(peer())
                .args(["get-demo", service, mapping, &long, "0"])
                .env("ROS_DOMAIN_ID", domain.to_string())
                .output()
                .unwrap(),
            mapping,
        );
        let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap_or("")).unwrap();
        assert_eq!(v["success"], true, "{mapping}: {v}");
        assert_eq!(v["points"], 6000, "{mapping}");
        assert_eq!(v["stamps"], 6000, "{mapping}");
        assert_eq!(
            v["last_stamp"],
            serde_json::json!([60, 990_000_000]),
            "{mapping}"
        );
        assert!(v["bytes"].as_u64().unwrap() > 1_000_000, "{mapping}: {v}");
        println!(
            "{mapping}: GetDemo from Cyclone, a reply of {} bytes",
            v["bytes"]
        );
    }
}

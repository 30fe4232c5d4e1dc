//! Interop with Eclipse Cyclone DDS, the DDS under rmw_cyclonedds, in the directions the
//! other Cyclone tests do not cover: a full 640 × 480 camera frame from the Python peer
//! (`tests/interop/cyclone_peer.py`, PyPI `cyclonedds`) that perception turns into a rope
//! cloud, and a `GetDemo` reply of 1.4 MB (a 60 s segment at 100 Hz) under the Enhanced and
//! the Cyclone service mappings. Run inside a private network namespace (the README's test
//! command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Output};
use std::time::Duration;

use lfd_e2e::{root, runtime, scratch, serial};
use lfd_msgs::cdr::to_cdr;
use lfd_msgs::lfd::{GetRopeCloud, GetRopeCloudRequest};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_ros::call::call_resending;
use lfd_ros::process::{sibling_binary, NodeProcess};
use lfd_ros::{qos, testing};

fn peer() -> PathBuf {
    root().join("tests/interop/cyclone_peer.py")
}

fn python() -> String {
    std::env::var("LFD_PYTHON").unwrap_or_else(|_| "python3".into())
}

fn check(o: Output, what: &str) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{what}: {:?}\nstdout: {stdout}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

fn spawn(bin: &str, package: &str, domain: u32, extra: &[String]) -> NodeProcess {
    testing::spawn_node(&sibling_binary(bin, package).unwrap(), domain, extra).unwrap()
}

#[test]
fn a_cyclone_peer_sends_a_camera_frame_and_takes_a_large_reply() {
    let _g = serial();
    let dir = scratch("cyclone_interop");
    let domain = testing::domain_id().unwrap();

    // A library with one 60 s segment recorded at 100 Hz.
    let lib_path = dir.join("demos.db");
    let long = {
        let mut lib = lfd_demo_library::Library::open(&lib_path).unwrap();
        let id = lib.next_demo_id().unwrap();
        let mut rec =
            lfd_demo_library::synth::recording(&id, "long", 0, vec![[0.0; 3]; 50], 6000, true);
        for (k, t) in rec.segments[0].data.stamps_ns.iter_mut().enumerate() {
            *t = 1_000_000_000 + k as i64 * 10_000_000;
        }
        rec.segments[0].info.duration = rec.segments[0].data.duration();
        lib.commit(&rec).unwrap();
        id
    };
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
    let frame = lfd_perception::synth::render_frame(&Default::default());
    assert_eq!((frame.cloud.width, frame.cloud.height), (640, 480));
    let tf = rt_node
        .publisher::<TFMessage>("/tf_static", &qos::tf_static())
        .unwrap();
    rt.block_on(tf.async_publish(TFMessage {
        transforms: vec![lfd_msgs::geometry_msgs::TransformStamped {
            header: Header {
                stamp: lfd_msgs::builtin_interfaces::Time { sec: 1, nanosec: 0 },
                frame_id: "base_footprint".into(),
            },
            child_frame_id: "head_mount_kinect_rgb_optical_frame".into(),
            transform: lfd_ros::convert::iso_to_transform(&frame.base_from_camera),
        }],
    }))
    .unwrap();
    let frame_path = dir.join("camera_out.cdr");
    std::fs::write(&frame_path, to_cdr(&frame.cloud)).unwrap();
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
    let rope = rt.block_on(call_resending(
        &rope_client,
        GetRopeCloudRequest { timeout: 5.0 },
        Duration::from_secs(120),
        Duration::from_secs(10),
    ));
    let _ = publisher.kill();
    let _ = publisher.wait();
    let rope = rope.unwrap();
    assert!(rope.success, "{}", rope.message);
    assert!(rope.num_points > 80, "{} points", rope.num_points);
    println!(
        "perception: {} rope points from Cyclone's frame",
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

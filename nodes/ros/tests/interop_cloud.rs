//! Interop over real DDS with an independent implementation: a Python peer on Eclipse Cyclone
//! DDS (PyPI `cyclonedds`) receives the PointCloud2 our `pcd_publisher` node publishes.
//! Everything runs in a private network namespace (only loopback up).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use lfd_cloud::{write_pcd, PcdEncoding, PointCloud};

fn peer() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/interop/cyclone_peer.py")
}

#[test]
fn cyclone_peer_receives_our_pointcloud2() {
    let dir = std::env::temp_dir().join(format!("lfd_interop_cloud_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pcd = dir.join("cloud.pcd");
    let points: Vec<[f64; 3]> = (0..300)
        .map(|i| {
            [
                0.5 + i as f64 * 1e-3,
                -0.2 + (i % 7) as f64 * 0.01,
                0.77 + (i % 3) as f64 * 1e-3,
            ]
        })
        .collect();
    let rgb: Vec<[u8; 3]> = (0..300).map(|i| [200, (i % 256) as u8, 10]).collect();
    write_pcd(
        &pcd,
        &PointCloud::with_rgb(points.clone(), rgb).unwrap(),
        PcdEncoding::Binary,
    )
    .unwrap();
    let script = format!(
        "export ROS_DOMAIN_ID=41\n{bin} --ros-args -p file:={pcd} -p topic:=/lfd_test/cloud -p frame_id:=head_mount_kinect_rgb_optical_frame -p loopback_only:=true -p log_level:=warn &\nP=$!\ntrap 'kill -9 $P 2>/dev/null || true' EXIT\ntimeout 60 python3 {peer} cloud /lfd_test/cloud 300\nkill -TERM $P\ntimeout 20 tail --pid=$P -f /dev/null || {{ echo \"the node did not stop on SIGTERM\" >&2; kill -9 $P; exit 1; }}\nwait $P",
        bin = env!("CARGO_BIN_EXE_pcd_publisher"),
        pcd = pcd.display(),
        peer = peer().display(),
    );
    let out = lfd_ros::netns::run_in_private_netns(&script).expect("unshare -n must be available");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "status {:?}\nstdout: {stdout}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap_or("")).unwrap();
    assert_eq!(v["frame_id"], "head_mount_kinect_rgb_optical_frame");
    assert_eq!(v["width"], 300);
    assert_eq!(v["point_step"], 32);
    assert_eq!(v["fields"][3], serde_json::json!(["rgb", 16, 7, 1]));
    let got = v["points"].as_array().unwrap();
    assert_eq!(got.len(), 300);
    for (g, p) in got.iter().zip(&points) {
        for k in 0..3 {
            assert_eq!(g[k].as_f64().unwrap(), p[k] as f32 as f64);
        }
    }
}

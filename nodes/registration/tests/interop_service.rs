//! The registration node over real DDS, called by an independent client: a Python peer on
//! Eclipse Cyclone DDS (PyPI `cyclonedds`), once with each service mapping. Each test runs the
//! node and the peer in a private network namespace (only loopback up).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::PathBuf;

use common::{data_dir, mean_dist, read_pcd, read_xyz_txt};
use lfd_msgs::lfd::TpsTransform;

fn peer() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/interop/cyclone_peer.py")
}

/// Runs `script` in a private network namespace; its stdout, once it has exited with 0.
fn run_script(script: &str) -> String {
    let out = lfd_ros::netns::run_in_private_netns(script).expect("unshare -n must be available");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "status {:?}\nstdout: {stdout}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn call(
    mapping: &str,
    domain: u32,
    requests: &[(&str, serde_json::Value)],
) -> Vec<serde_json::Value> {
    let dir = std::env::temp_dir().join(format!("lfd_interop_{mapping}_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut calls = String::new();
    for (name, req) in requests {
        let p = dir.join(format!("{name}.json"));
        std::fs::write(&p, req.to_string()).unwrap();
        calls += &format!(
            "timeout 90 python3 {peer} register /registration/register_clouds {mapping} {req}\n",
            peer = peer().display(),
            req = p.display()
        );
    }
    let script = format!(
        "export ROS_DOMAIN_ID={domain}\n{bin} --ros-args -p loopback_only:=true -p service_mapping:={mapping} -p log_level:=warn &\nP=$!\ntrap 'kill -9 $P 2>/dev/null || true' EXIT\n{calls}kill -TERM $P\ntimeout 20 tail --pid=$P -f /dev/null || {{ echo \"the node did not stop on SIGTERM\" >&2; kill -9 $P; exit 1; }}\nwait $P",
        bin = env!("CARGO_BIN_EXE_registration_node"),
    );
    let stdout = run_script(&script);
    stdout
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn check(mapping: &str, domain: u32) {
    let dir = data_dir().join("pairs");
    let src = read_pcd(&dir.join("h200000_N200_src.pcd"));
    let tgt = read_pcd(&dir.join("h200000_N200_tgt.pcd"));
    let gt = read_xyz_txt(&dir.join("h200000_N200_gt.txt"));
    let good = serde_json::json!({"source": src, "target": tgt, "setting": "transfer", "frame_id": "base_footprint"});
    let bad =
        serde_json::json!({"source": [[0.0, 0.0, 0.0]], "target": tgt, "setting": "transfer"});
    let unknown = serde_json::json!({"source": src, "target": tgt, "setting": "fast"});
    // Five copies of each rope, 4 mm apart in z: 1,000 points a side, a reply of more than one
    // datagram (it was never delivered before the transport's patch 1).
    let five = |c: &[[f64; 3]]| -> Vec<[f64; 3]> {
        (0..5)
            .flat_map(|k| c.iter().map(move |p| [p[0], p[1], p[2] + 0.004 * k as f64]))
            .collect()
    };
    let large = serde_json::json!({"source": five(&src), "target": five(&tgt), "setting": "transfer", "frame_id": "base_footprint"});
    let r = call(
        mapping,
        domain,
        &[
            ("good", good),
            ("bad", bad),
            ("unknown", unknown),
            ("large", large),
        ],
    );
    assert_eq!(r.len(), 4, "{r:?}");
    assert_eq!(r[3]["success"], true, "{mapping}: {}", r[3]["message"]);
    let large_forward: TpsTransform = serde_json::from_value(r[3]["forward"].clone()).unwrap();
    let reply_bytes = r[3].to_string().len();
    println!(
        "{mapping}: RegisterClouds of 1,000 points a side: {} centres, {reply_bytes} bytes of JSON",
        large_forward.centres.len()
    );
    assert!(
        large_forward.centres.len() >= 1000,
        "{mapping}: {} centres",
        large_forward.centres.len()
    );
    // A real answer: the returned map moves the source onto the ground truth.
    assert_eq!(r[0]["success"], true, "{}", r[0]);
    let f: TpsTransform = serde_json::from_value(r[0]["forward"].clone()).unwrap();
    assert_eq!(f.frame_id, "base_footprint");
    let warped: Vec<[f64; 3]> = src.iter().map(|p| f.apply(*p)).collect();
    let err = mean_dist(&warped, &gt);
    assert!(err < 0.005, "{mapping}: mean error {err} m");
    assert!(r[0]["cost"]["total"].as_f64().unwrap() > 0.0);
    // Bad requests get success: false and a message; the node keeps serving.
    assert_eq!(r[1]["success"], false);
    assert_eq!(
        r[1]["message"],
        "source cloud has 1 point(s); at least 5 are needed"
    );
    assert_eq!(r[2]["success"], false);
    assert!(
        r[2]["message"]
            .as_str()
            .unwrap()
            .contains("params.setting \"fast\""),
        "{}",
        r[2]
    );
    if mapping == "cyclone" {
        // rmw_cyclonedds correlation: the request header comes back unchanged.
        assert_eq!(
            r[0]["header"]["guid"],
            serde_json::json!([1, 2, 3, 4, 5, 6, 7, 8])
        );
        assert_eq!(r[0]["header"]["seq_low"], 7);
    }
}

#[test]
fn cyclone_client_calls_register_clouds_with_the_enhanced_mapping() {
    check("enhanced", 42);
}

#[test]
fn cyclone_client_calls_register_clouds_with_the_cyclone_mapping() {
    check("cyclone", 43);
}

/// Twenty Cyclone DDS clients in one process (a participant each, the cyclone mapping) call at
/// once, twice, and then one at a time for 12 s, past a participant's 10 s lease: every client
/// is still answered. Before `third_party/rustdds` patch 3, the burst filled the 8-note channel
/// that renews remote participants' leases, 12 of the 20 leases ran out, and those clients
/// were never answered again (8 of 20 in every later call). The burst itself still loses
/// replies: each reply goes to all 20 readers (docs/results.md).
#[test]
fn twenty_cyclone_clients_are_all_still_served_after_a_burst() {
    let dir = data_dir().join("pairs");
    let src = read_pcd(&dir.join("h200000_N200_src.pcd"));
    let tgt = read_pcd(&dir.join("h200000_N200_tgt.pcd"));
    let tmp = std::env::temp_dir().join(format!("lfd_clients_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let req = tmp.join("req.json");
    let spec = serde_json::json!({"source": src, "target": tgt, "setting": "cost", "frame_id": "base_footprint"});
    std::fs::write(&req, spec.to_string()).unwrap();
    let script = format!(
        "export ROS_DOMAIN_ID=44\n{bin} --ros-args -p loopback_only:=true -p service_mapping:=cyclone -p log_level:=warn &\nP=$!\ntrap 'kill -9 $P 2>/dev/null || true' EXIT\ntimeout 300 python3 {peer} clients /registration/register_clouds 20 2 {req} 12\n",
        bin = env!("CARGO_BIN_EXE_registration_node"),
        peer = peer().display(),
        req = req.display(),
    );
    let stdout = run_script(&script);
    let line = stdout
        .lines()
        .find(|l| l.starts_with('{'))
        .unwrap_or_else(|| panic!("no result: {stdout}"));
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    let burst: Vec<u64> = v["rounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["answered"].as_u64().unwrap())
        .collect();
    let turns = v["in_turn"].as_array().unwrap();
    println!("20 clients at once: {burst:?} answered; then in turn: {turns:?}");
    assert!(!turns.is_empty());
    assert!(turns.last().unwrap()["at_s"].as_f64().unwrap() >= 12.0);
    for t in turns {
        assert_eq!(t["answered"], 20, "{t}");
    }
}

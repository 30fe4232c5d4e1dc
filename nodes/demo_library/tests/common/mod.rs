//! Shared helpers of the demo library tests.
#![allow(dead_code)]

use std::path::PathBuf;

use lfd_demo_library::Segment;

/// A fresh directory under the system temp dir.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lfd_demo_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bench data the registration tests keep (library148, pairs).
pub fn registration_data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../registration/tests/data")
}

pub fn read_pcd(path: &std::path::Path) -> Vec<[f64; 3]> {
    lfd_cloud::read_pcd(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .points
}

/// A list of points.
pub type Cloud = Vec<[f64; 3]>;

/// `n` points uniform in the unit cube, from `seed`.
pub fn random_cloud(n: usize, seed: u64) -> Cloud {
    let mut rng = lfd_cloud::rng::Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| [rng.uniform(), rng.uniform(), rng.uniform()])
        .collect()
}

/// The 148-demo bench library: the demos' clouds, the scene, and the index of the demo the
/// scene was made from.
pub fn library148() -> (Vec<Cloud>, Cloud, u32) {
    let dir = registration_data().join("library148");
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let want: u32 = truth["true"]
        .as_str()
        .unwrap()
        .trim_start_matches("demo")
        .parse()
        .unwrap();
    let clouds = (0..148)
        .map(|i| read_pcd(&dir.join(format!("demos/demo{i:03}.pcd"))))
        .collect();
    (clouds, read_pcd(&dir.join("scene.pcd")), want)
}

/// FNV-1a over every bit of a segment (numbers by their bit patterns).
pub fn segment_hash(s: &Segment) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |b: &[u8]| {
        for x in b {
            h ^= *x as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    let i = &s.info;
    eat(i.key.demo_id.as_bytes());
    eat(&i.key.index.to_le_bytes());
    eat(i.task.as_bytes());
    eat(i.arms_used.join(",").as_bytes());
    eat(&[i.is_done as u8, i.is_recovery as u8]);
    eat(i.note.as_bytes());
    eat(&i.created_ns.to_le_bytes());
    eat(&i.duration.to_bits().to_le_bytes());
    let d = &s.data;
    for p in &d.look_cloud {
        for v in p {
            eat(&v.to_bits().to_le_bytes());
        }
    }
    for n in d
        .joint_names
        .iter()
        .chain(&d.tool_frames)
        .chain(&d.gripper_joints)
    {
        eat(n.as_bytes());
    }
    for t in &d.stamps_ns {
        eat(&t.to_le_bytes());
    }
    for v in d
        .positions
        .iter()
        .flatten()
        .chain(d.gripper_values.iter().flatten())
    {
        eat(&v.to_bits().to_le_bytes());
    }
    for v in d.tool_poses.iter().flatten().flatten() {
        eat(&v.to_bits().to_le_bytes());
    }
    h
}

/// Reads a bag with the PyPI `rosbags` package: `{topic: [type, count]}` and the first
/// `/joint_states` message's positions.
pub fn read_bag_with_rosbags(bag: &std::path::Path) -> serde_json::Value {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/read_bag.py");
    let out = std::process::Command::new("python3")
        .arg(script)
        .arg(bag)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "rosbags could not read {}: {}",
        bag.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

//! Pose CSV files: round trips and every kind of bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fs;
use std::path::{Path, PathBuf};

use lfd_cloud::poses::{read_poses_csv_from, write_poses_csv_to, POSE_CSV_HEADER};
use lfd_cloud::rng::Rng;
use lfd_cloud::{read_pcd, read_poses_csv, write_poses_csv, CloudError};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lfd_cloud_poses_{name}_{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn random_poses(seed: u64, k: usize) -> Vec<Isometry3<f64>> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..k)
        .map(|_| {
            let q = Quaternion::new(rng.normal(), rng.normal(), rng.normal(), rng.normal());
            Isometry3::from_parts(
                Translation3::new(
                    rng.uniform_range(-1.0, 1.0),
                    rng.uniform_range(-1.0, 1.0),
                    rng.uniform_range(0.0, 1.5),
                ),
                UnitQuaternion::new_normalize(q),
            )
        })
        .collect()
}

fn parse_err(text: &str) -> String {
    match read_poses_csv_from(text.as_bytes()) {
        Ok(p) => panic!("expected an error, read {} poses from {text:?}", p.len()),
        Err(e) => e.to_string(),
    }
}

fn assert_contains(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message {msg:?} lacks {w:?}");
    }
}

fn assert_close(a: &Isometry3<f64>, b: &Isometry3<f64>) {
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
    assert!(a.rotation.angle_to(&b.rotation) < 1e-8);
}

#[test]
fn round_trips_through_a_file() {
    let dir = scratch_dir("roundtrip");
    let path = dir.join("poses.csv");
    let poses = random_poses(1, 50);
    write_poses_csv(&path, &poses).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("x,y,z,qx,qy,qz,qw\n"));
    assert_eq!(text.lines().count(), 51);
    let back = read_poses_csv(&path).unwrap();
    assert_eq!(back.len(), poses.len());
    for (a, b) in poses.iter().zip(&back) {
        assert_close(a, b);
    }
    // Rewriting replaces the file and leaves no temporary behind.
    write_poses_csv(&path, &poses[..3]).unwrap();
    assert_eq!(read_poses_csv(&path).unwrap().len(), 3);
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    // An empty trajectory is a header alone.
    write_poses_csv(&path, &[]).unwrap();
    assert_eq!(
        fs::read_to_string(&path).unwrap(),
        format!("{POSE_CSV_HEADER}\n")
    );
    assert!(read_poses_csv(&path).unwrap().is_empty());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn accepts_trailing_blank_lines_crlf_spaces_and_near_unit_quaternions() {
    let text = "\u{feff}x,y,z,qx,qy,qz,qw\r\n\
                0.1, 0.2 ,0.3,0,0,0,1\r\n\
                1,2,3,0,0,0.7071068,0.7071068\r\n\
                1,2,3,0.0005,0,0,1.0004\n\
                \n  \n";
    let poses = read_poses_csv_from(text.as_bytes()).unwrap();
    assert_eq!(poses.len(), 3);
    assert_eq!(poses[0].translation.vector, Vector3::new(0.1, 0.2, 0.3));
    assert!((poses[1].rotation.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    // Normalized on read.
    assert!((poses[2].rotation.quaternion().norm() - 1.0).abs() < 1e-15);
}

#[test]
fn bad_input_gives_errors_naming_the_line() {
    let h = POSE_CSV_HEADER;
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            String::new(),
            vec![
                "line 1",
                "expected the header 'x,y,z,qx,qy,qz,qw', found ''",
            ],
        ),
        (
            "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n".into(),
            vec!["line 1", "found 'x,y,z,qw,qx,qy,qz'"],
        ),
        (
            "0,0,0,0,0,0,1\n".into(),
            vec!["line 1", "expected the header"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,1\n0,0,0,0,0,1\n"),
            vec!["line 3", "expected 7 columns", "found 6"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,1,5\n"),
            vec!["line 2", "expected 7 columns", "found 8"],
        ),
        (
            format!("{h}\n0,0,0,abc,0,0,1\n"),
            vec!["line 2", "column qx", "cannot parse 'abc' as a number"],
        ),
        (
            format!("{h}\n0,0,,0,0,0,1\n"),
            vec!["line 2", "column z", "cannot parse ''"],
        ),
        (
            format!("{h}\n0,NaN,0,0,0,0,1\n"),
            vec!["line 2", "column y", "'NaN' is not finite"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,1\ninf,0,0,0,0,0,1\n"),
            vec!["line 3", "column x", "not finite"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,0.9\n"),
            vec!["line 2", "has norm 0.9", "not 1", "tolerance 0.001"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,1.0011\n"),
            vec!["line 2", "has norm"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,0\n"),
            vec!["line 2", "has norm 0"],
        ),
        (
            format!("{h}\n0,0,0,0,0,0,1\n\n0,0,0,0,0,0,1\n"),
            vec!["line 3", "empty line between poses"],
        ),
    ];
    for (text, words) in cases {
        let msg = parse_err(&text);
        assert!(msg.starts_with("pose CSV, line"), "{msg}");
        assert_contains(&msg, &words);
    }
    let mut bytes = format!("{h}\n0,0,0,0,0,0,1\n0,0,").into_bytes();
    bytes.extend_from_slice(b"\xff,0,0,0,1\n");
    let msg = read_poses_csv_from(bytes.as_slice())
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["line 3", "not valid UTF-8"]);
}

#[test]
fn file_errors_name_the_path() {
    let dir = scratch_dir("errors");
    let path = dir.join("bad.csv");
    fs::write(&path, format!("{POSE_CSV_HEADER}\n1,2,3\n")).unwrap();
    let err = read_poses_csv(&path).unwrap_err();
    assert!(matches!(err, CloudError::PoseCsv { line: 2, .. }));
    assert_contains(&err.to_string(), &[&path.display().to_string(), "line 2"]);

    let err = read_poses_csv(dir.join("absent.csv")).unwrap_err();
    assert!(matches!(err, CloudError::Io { .. }));
    assert_contains(&err.to_string(), &["absent.csv"]);

    // A pose that could not be read back is refused; the old file stays.
    let good = dir.join("good.csv");
    write_poses_csv(&good, &random_poses(2, 2)).unwrap();
    let before = fs::read(&good).unwrap();
    let mut poses = random_poses(3, 3);
    poses[1].translation.vector.y = f64::NAN;
    let err = write_poses_csv(&good, &poses).unwrap_err();
    assert_contains(
        &err.to_string(),
        &[
            &good.display().to_string(),
            "line 3",
            "pose 1 has a non-finite y",
        ],
    );
    assert_eq!(fs::read(&good).unwrap(), before);
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 2);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn writes_nine_decimals() {
    let pose = Isometry3::from_parts(
        Translation3::new(0.123_456_789_4, -1.0, 0.0),
        UnitQuaternion::identity(),
    );
    let mut out = Vec::new();
    write_poses_csv_to(&mut out, &[pose]).unwrap();
    assert_eq!(
        String::from_utf8(out).unwrap(),
        "x,y,z,qx,qy,qz,qw\n0.123456789,-1.000000000,0.000000000,0.000000000,0.000000000,\
         0.000000000,1.000000000\n"
    );
}

/// A file under `tests/data/`: copies of three files of the benchmark's case `h200000_N200`.
fn data_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The benchmark's poses point the gripper's x axis down (the PR2 tool frame convention that
/// `synth::sample_poses` follows) and sit 1–8 cm above the rope.
#[test]
fn reads_the_benchmark_poses() {
    let poses = read_poses_csv(data_file("h200000_N200_poses.csv")).unwrap();
    let gt = read_poses_csv(data_file("h200000_N200_poses_gt.csv")).unwrap();
    let src = read_pcd(data_file("h200000_N200_src.pcd")).unwrap();
    assert_eq!(poses.len(), 12);
    assert_eq!(gt.len(), 12);
    // First line of each file, exactly as written (the quaternions are unit to 6 decimals).
    let first = Isometry3::from_parts(
        Translation3::new(0.444_941, 0.134_807, 0.856_264),
        UnitQuaternion::new_normalize(Quaternion::new(0.690_345, -0.153_048, 0.690_345, 0.153_048)),
    );
    assert_close(&poses[0], &first);
    let first_gt = Isometry3::from_parts(
        Translation3::new(0.426_018, 0.153_788, 0.849_102),
        UnitQuaternion::new_normalize(Quaternion::new(0.683_117, -0.098_552, 0.717_354, 0.095_089)),
    );
    assert_close(&gt[0], &first_gt);
    assert_eq!(
        poses[11].translation.vector,
        Vector3::new(0.906_059, -0.024_797, 0.839_048)
    );
    for pose in &poses {
        let x_axis = pose.rotation * Vector3::x();
        assert!(
            (x_axis - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-5,
            "{x_axis}"
        );
        let p = pose.translation.vector;
        let nearest = src
            .points
            .iter()
            .min_by(|a, b| {
                let da = (a[0] - p.x).hypot(a[1] - p.y);
                let db = (b[0] - p.x).hypot(b[1] - p.y);
                da.total_cmp(&db)
            })
            .unwrap();
        let height = p.z - nearest[2];
        assert!((0.01..0.08).contains(&height), "height {height}");
    }
}

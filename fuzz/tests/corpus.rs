//! The fuzz targets in CI, without libFuzzer: each runs on every file of its committed seed
//! corpus (`fuzz/corpus/<target>/`) and on 3,000 deterministic mutations of it (bit flips,
//! interesting bytes and length words, cuts, inserted and repeated runs, splices of two
//! seeds). A panic fails the test, naming the target and writing the input to
//! `target/fuzz-failures/`. Long runs with coverage guidance are `fuzz/run.sh` (a benchmark).
//!
//! `cargo test -p lfd_fuzz -- --ignored write_seed_corpus` rewrites the seed corpus.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use lfd_cloud::rng::Rng;
use lfd_fuzz::{default_encodings, DECODERS, TARGETS};

const MUTATIONS: usize = 3000;

fn fuzz_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = fuzz_dir().join("corpus").join(target);
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// One mutation of `a` (`b`: another seed, for splices).
fn mutate(rng: &mut Rng, a: &[u8], b: &[u8]) -> Vec<u8> {
    let mut v = a.to_vec();
    let at = |rng: &mut Rng, n: usize| rng.below(n.max(1) as u64) as usize;
    for _ in 0..1 + rng.below(4) {
        match rng.below(8) {
            0 if !v.is_empty() => {
                let i = at(rng, v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = at(rng, v.len());
                v[i] = [0, 1, 0x7f, 0x80, 0xff, b'0', b'-', b'\n'][rng.below(8) as usize];
            }
            2 if v.len() >= 4 => {
                // A length word: huge, zero, or just past the end.
                let i = at(rng, v.len() - 3);
                let w: u32 = [u32::MAX, 0, 0x8000_0000, v.len() as u32 + 1][rng.below(4) as usize];
                v[i..i + 4].copy_from_slice(&w.to_le_bytes());
            }
            3 => {
                let n = at(rng, v.len() + 1);
                v.truncate(n);
            }
            4 => {
                let i = at(rng, v.len() + 1);
                let run: Vec<u8> = (0..1 + rng.below(16))
                    .map(|_| rng.below(256) as u8)
                    .collect();
                v.splice(i..i, run);
            }
            5 if !v.is_empty() => {
                // A run repeated (deep nesting in text formats).
                let i = at(rng, v.len());
                let n = (1 + at(rng, 8)).min(v.len() - i);
                let run = v[i..i + n].to_vec();
                for _ in 0..1 + rng.below(64) {
                    v.splice(i..i, run.iter().copied());
                }
            }
            6 if !b.is_empty() => {
                let cut = at(rng, v.len() + 1);
                let from = at(rng, b.len());
                v.truncate(cut);
                v.extend_from_slice(&b[from..]);
            }
            _ => {
                let i = at(rng, v.len() + 1);
                v.insert(i, rng.below(256) as u8);
            }
        }
    }
    v
}

fn run_one(name: &str, target: lfd_fuzz::Target, input: &[u8], what: &str) {
    if std::panic::catch_unwind(|| target(input)).is_err() {
        let dir = fuzz_dir().join("../target/fuzz-failures").join(name);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join(what.replace('/', "_"));
        std::fs::write(&file, input).unwrap();
        panic!(
            "fuzz target {name} panicked on {what} (input in {}; replay: cargo +nightly fuzz run {name} --features libfuzzer {})",
            file.display(),
            file.display()
        );
    }
}

#[test]
fn the_targets_survive_their_corpus_and_its_mutations() {
    for (name, target) in TARGETS {
        let seeds = seeds(name);
        for (file, bytes) in &seeds {
            run_one(name, *target, bytes, file);
        }
        let mut rng = Rng::seed_from_u64(22);
        for m in 0..MUTATIONS {
            let a = &seeds[m % seeds.len()].1;
            let b = &seeds[rng.below(seeds.len() as u64) as usize].1;
            let input = mutate(&mut rng, a, b);
            run_one(name, *target, &input, &format!("mutation-{m}"));
        }
    }
}

#[test]
fn every_target_has_an_entry_point_and_a_seed_corpus() {
    let mut entries: Vec<String> = std::fs::read_dir(fuzz_dir().join("fuzz_targets"))
        .unwrap()
        .map(|e| {
            e.unwrap()
                .path()
                .file_stem()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    entries.sort();
    let mut names: Vec<String> = TARGETS.iter().map(|(n, _)| n.to_string()).collect();
    names.sort();
    assert_eq!(entries, names, "fuzz_targets/*.rs and lfd_fuzz::TARGETS");
    for n in &names {
        assert!(!seeds(n).is_empty(), "corpus/{n} is empty");
    }
}

/// [`DECODERS`] holds every type `lfd_msgs` declares: a new message cannot go unfuzzed.
#[test]
fn every_message_type_is_a_cdr_target() {
    let src = fuzz_dir().join("../msgs/src");
    let (mut messages, mut services, mut actions) = (0, 0, 0);
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap() == "macros.rs" {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        messages += text.matches("ros_message!(").count();
        services += text.matches("ros_service!(").count();
        actions += text.matches("ros_action!(").count();
    }
    assert!(messages > 30 && services > 10 && actions > 2);
    assert_eq!(
        DECODERS.len(),
        messages + 2 * services + 3 * actions,
        "{messages} messages, {services} services, {actions} actions in {}",
        src.display()
    );
    let mut names: Vec<&str> = DECODERS.iter().map(|(n, _)| *n).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), DECODERS.len(), "a type is listed twice");
}

fn write(dir: &Path, name: &str, bytes: &[u8]) {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// Rewrites `corpus/`: small valid inputs of every target (the defaults of every message type,
/// clouds and files written by lfd's own writers, the parameter files of `config/`, the PR2
/// URDF).
#[test]
#[ignore = "rewrites fuzz/corpus; run by hand"]
fn write_seed_corpus() {
    use lfd_msgs::point_cloud2::{encode, EncodeOptions};
    let corpus = fuzz_dir().join("corpus");
    let _ = std::fs::remove_dir_all(&corpus);
    let root = fuzz_dir().join("..");
    // cdr: the type's index, then its default value.
    for (k, (bytes, (name, _))) in default_encodings().iter().zip(DECODERS).enumerate() {
        let mut v = vec![k as u8];
        v.extend_from_slice(bytes);
        write(
            &corpus.join("cdr"),
            &format!("{k:03}-{}", name.replace('/', "_")),
            &v,
        );
    }
    let points: Vec<[f64; 3]> = (0..5)
        .map(|i| [0.6 + 0.01 * i as f64, -0.1, 0.76])
        .collect();
    let rgb = [[200u8, 25, 30]; 5];
    for (name, colours, big_endian) in [
        ("xyz", None, false),
        ("xyzrgb", Some(&rgb[..]), false),
        ("xyzrgb_big_endian", Some(&rgb[..]), true),
    ] {
        let opts = EncodeOptions { big_endian };
        let c = encode(Default::default(), &points, colours, opts).unwrap();
        write(&corpus.join("point_cloud2"), name, &lfd_msgs::to_cdr(&c));
    }
    let cloud = lfd_cloud::PointCloud::new(points.clone());
    for (name, enc) in [
        ("ascii.pcd", lfd_cloud::PcdEncoding::Ascii),
        ("binary.pcd", lfd_cloud::PcdEncoding::Binary),
    ] {
        let mut v = Vec::new();
        lfd_cloud::write_pcd_to(&mut v, &cloud, enc).unwrap();
        write(&corpus.join("pcd"), name, &v);
    }
    let poses: Vec<_> = points
        .iter()
        .map(|p| {
            lfd_robot::nalgebra::Isometry3::translation(p[0], p[1], p[2])
                * lfd_robot::nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3)
        })
        .collect();
    let mut v = Vec::new();
    lfd_cloud::poses::write_poses_csv_to(&mut v, &poses).unwrap();
    write(&corpus.join("poses_csv"), "three.csv", &v);
    // params_file: the node's index in lfd_fuzz's list, then the file.
    for (k, node) in lfd_fuzz::NODES.iter().enumerate() {
        let text = std::fs::read(root.join("config").join(format!("{node}.yaml"))).unwrap();
        let mut v = vec![k as u8];
        v.extend_from_slice(&text);
        write(&corpus.join("params_file"), &format!("{node}.yaml"), &v);
    }
    write(
        &corpus.join("params_file"),
        "every_kind.yaml",
        b"\x00/**:\n  ros__parameters:\n    flag: true\n    count: 7\n    gain: 0.25\n    mode: b\n    name: x\n    flags: [true, false]\n    ids: [3, 4]\n    pose: [0.1, 0.2, 0.3]\n    frames: [a, b]\n",
    );
    for (name, line) in [
        (
            "plain",
            &["--ros-args", "-p", "gain:=0.5", "-p", "mode:=b"][..],
        ),
        (
            "everything",
            &[
                "prog-arg",
                "--ros-args",
                "--params-file",
                "x.yaml",
                "-r",
                "__node:=cam",
                "-r",
                "__ns:=/robot",
                "--log-level",
                "debug",
                "-p",
                "ids:=[1, 2]",
                "-p",
                "pose:=[0.0, 1.5, -2e3]",
                "-p",
                "frames:=[a, 'b c']",
                "-p",
                "flag:=true",
                "--",
                "rest",
            ],
        ),
    ] {
        write(&corpus.join("ros_args"), name, line.join("\0").as_bytes());
    }
    write(
        &corpus.join("urdf"),
        "pr2.urdf",
        &std::fs::read(root.join("urdf/pr2.urdf")).unwrap(),
    );
    write(
        &corpus.join("urdf"),
        "two_links.urdf",
        br#"<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
    );
}

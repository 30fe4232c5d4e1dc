//! Durability: a process committing recordings is killed with SIGKILL at random moments
//! (while recording and while committing) and at each step of a commit; the library always
//! opens, passes SQLite's integrity check, has no half-written recording, and every
//! demonstration stored before reads back bit-identical.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use common::{random_cloud as cloud, segment_hash, temp_dir};
use lfd_cloud::rng::Rng;
use lfd_demo_library::synth::recording;
use lfd_demo_library::Library;

const CHILD_ENV: &str = "LFD_DURABILITY_CHILD_LIBRARY";

/// The writer: commits demonstrations forever, printing `committed <id> <hash>` after each.
/// It is not a test of its own: `sigkill_at_random_moments_and_at_every_commit_step` runs it
/// in a child process (`--ignored --exact child_writer`), with the environment variable naming
/// its library. Run any other way, it fails rather than passing without checking anything.
#[test]
#[ignore = "the child process of sigkill_at_random_moments_and_at_every_commit_step, which runs it"]
fn child_writer() {
    let path = std::env::var(CHILD_ENV).unwrap_or_else(|_| {
        panic!(
            "child_writer is the child of sigkill_at_random_moments_and_at_every_commit_step \
             and needs {CHILD_ENV}; run that test instead"
        )
    });
    let mut lib = Library::open(&path).unwrap();
    let mut k = 0u64;
    loop {
        let id = lib.next_demo_id().unwrap();
        // "Recording": build a large segment (3000 points, 400 samples, 400 bag messages).
        let rec = recording(&id, "overhand_knot", 0, cloud(3000, k), 400, false);
        println!("recording {id}");
        lib.commit(&rec).unwrap();
        println!("committed {id} {}", segment_hash(&rec.segments[0]));
        k += 1;
    }
}

fn spawn_child(path: &Path, crash_at: Option<&str>) -> std::process::Child {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "--ignored",
        "--exact",
        "child_writer",
        "--nocapture",
        "--test-threads",
        "1",
    ])
    .env(CHILD_ENV, path)
    .stdout(Stdio::piped())
    .stderr(Stdio::null());
    if let Some(c) = crash_at {
        cmd.env("LFD_TEST_CRASH_AT", c);
    }
    cmd.spawn().unwrap()
}

/// Opens the library and checks it against what must be in it.
fn verify(path: &Path, must: &BTreeMap<String, u64>) -> usize {
    let lib = Library::open(path).unwrap();
    assert_eq!(lib.integrity_check().unwrap(), "ok");
    let listed = lib.list(None).unwrap();
    for (id, hash) in must {
        let s = lib.get(id, 0).unwrap_or_else(|e| panic!("{id} lost: {e}"));
        assert_eq!(segment_hash(&s), *hash, "{id} changed");
    }
    // Every listed demo reads back whole and has its bag; no other bag directory exists.
    let mut bags: Vec<PathBuf> = Vec::new();
    for info in &listed {
        lib.get(&info.key.demo_id, info.key.index).unwrap();
        for b in lib.bags_of(&info.key.demo_id).unwrap() {
            assert!(
                b.join("metadata.yaml").is_file(),
                "{} has no metadata",
                b.display()
            );
            bags.push(b);
        }
    }
    let on_disk = std::fs::read_dir(lib.bags_dir()).unwrap().count();
    assert_eq!(
        on_disk,
        bags.len(),
        "an unfinished recording was left behind"
    );
    listed.len()
}

#[test]
fn sigkill_at_random_moments_and_at_every_commit_step() {
    let dir = temp_dir("durability");
    let path = dir.join("demos.db");
    // Demonstrations stored before any crash.
    let mut must = BTreeMap::new();
    {
        let mut lib = Library::open(&path).unwrap();
        for k in 0..3 {
            let id = lib.next_demo_id().unwrap();
            let rec = recording(&id, "overhand_knot", 0, cloud(500, 100 + k), 100, false);
            lib.commit(&rec).unwrap();
            must.insert(id, segment_hash(&rec.segments[0]));
        }
    }
    // Each step of a commit, deterministically: the process aborts there.
    for point in ["bag-written", "bag-renamed", "in-transaction"] {
        let before = verify(&path, &must);
        let mut child = spawn_child(&path, Some(point));
        let status = child.wait().unwrap();
        assert!(!status.success(), "{point}: the child should have aborted");
        let after = verify(&path, &must);
        assert_eq!(
            after, before,
            "{point}: the aborted recording must not be stored"
        );
    }
    // SIGKILL at random moments: right after "recording" (mid-recording / mid-commit) or
    // after some commits.
    let mut rng = Rng::seed_from_u64(2026);
    let mut kills_mid_commit = 0;
    for round in 0..16 {
        let mut child = spawn_child(&path, None);
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let commits_first = rng.below(3);
        let mut seen_commits = 0;
        let mut new_ok: Vec<(String, u64)> = Vec::new();
        loop {
            let line = lines.next().unwrap().unwrap();
            if let Some(rest) = line.strip_prefix("committed ") {
                let (id, h) = rest.split_once(' ').unwrap();
                new_ok.push((id.to_string(), h.parse().unwrap()));
                seen_commits += 1;
            } else if line.starts_with("recording ") && seen_commits >= commits_first {
                break;
            }
        }
        // The child is now building or committing a recording: kill it within 0–40 ms.
        std::thread::sleep(Duration::from_micros(rng.below(40_000)));
        Command::new("kill")
            .arg("-9")
            .arg(child.id().to_string())
            .status()
            .unwrap();
        child.wait().unwrap();
        for rest in lines.map_while(Result::ok) {
            if let Some(rest) = rest.strip_prefix("committed ") {
                let (id, h) = rest.split_once(' ').unwrap();
                new_ok.push((id.to_string(), h.parse().unwrap()));
            }
        }
        let count_before = must.len();
        for (id, h) in new_ok {
            must.insert(id, h);
        }
        let n = verify(&path, &must);
        // The killed recording is either wholly there or wholly absent.
        assert!(
            n == must.len() || n == must.len() + 1,
            "round {round}: {n} stored, {} known",
            must.len()
        );
        if n == must.len() + 1 {
            // Committed, but killed before it could say so: from now on it must stay.
            kills_mid_commit += 1;
            let lib = Library::open(&path).unwrap();
            for info in lib.list(None).unwrap() {
                if !must.contains_key(&info.key.demo_id) {
                    let s = lib.get(&info.key.demo_id, 0).unwrap();
                    must.insert(info.key.demo_id.clone(), segment_hash(&s));
                }
            }
        }
        assert!(must.len() >= count_before);
    }
    println!(
        "{} demos stored; {kills_mid_commit} kills landed after a commit's transaction",
        must.len()
    );
}

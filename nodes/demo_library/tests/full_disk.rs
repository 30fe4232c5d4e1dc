//! A library on a full disk: commits until the file system is full. The commit that does not
//! fit fails with an error that says the disk is full, leaves nothing of itself behind (no
//! rows, no bag, no temporary directory), and every demonstration stored before reads back
//! bit-identical. Once space is freed, the same library takes the next recording.
//!
//! The disk is a 3 MiB tmpfs mounted in a mount namespace of a child process (`unshare -rm`,
//! which the README's test command allows: it already runs in a user namespace).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use common::{random_cloud as cloud, segment_hash, temp_dir};
use lfd_demo_library::synth::recording;
use lfd_demo_library::Library;

const CHILD_ENV: &str = "LFD_FULL_DISK_CHILD_DIR";

/// Every stored demonstration reads back as it was committed; the bags directory holds exactly
/// the bags of the stored recordings.
fn verify(lib: &Library, must: &BTreeMap<String, u64>) {
    assert_eq!(lib.integrity_check().unwrap(), "ok");
    let listed = lib.list(None).unwrap();
    assert_eq!(
        listed.len(),
        must.len(),
        "stored: {:?}",
        listed.iter().map(|i| &i.key.demo_id).collect::<Vec<_>>()
    );
    let mut bags = 0;
    for (id, hash) in must {
        let s = lib.get(id, 0).unwrap_or_else(|e| panic!("{id} lost: {e}"));
        assert_eq!(segment_hash(&s), *hash, "{id} changed");
        bags += lib.bags_of(id).unwrap().len();
    }
    let on_disk: Vec<String> = std::fs::read_dir(lib.bags_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(
        on_disk.len(),
        bags,
        "left in the bags directory: {on_disk:?}"
    );
}

/// The child, in its own mount namespace with a small tmpfs at `$LFD_FULL_DISK_CHILD_DIR`.
/// Run any other way, it fails rather than passing without checking anything.
#[test]
#[ignore = "the child process of a_full_disk_fails_the_commit_and_loses_nothing, which runs it"]
fn full_disk_child() {
    let dir = std::env::var(CHILD_ENV).unwrap_or_else(|_| {
        panic!("full_disk_child is run by a_full_disk_fails_the_commit_and_loses_nothing")
    });
    let dir = Path::new(&dir);
    // Space to give back later: 512 kB of the disk.
    let ballast = dir.join("ballast");
    std::fs::write(&ballast, vec![7u8; 512 * 1024]).unwrap();
    let path = dir.join("demos.db");
    let mut lib = Library::open(&path).unwrap();
    let mut must = BTreeMap::new();
    let mut failure = None;
    for k in 0..100 {
        let id = lib.next_demo_id().unwrap();
        // About 250 kB each: 6000 points and 400 samples with their bag.
        let rec = recording(&id, "overhand_knot", 0, cloud(6000, k), 400, false);
        match lib.commit(&rec) {
            Ok(_) => {
                must.insert(id, segment_hash(&rec.segments[0]));
            }
            Err(e) => {
                failure = Some(e.to_string());
                break;
            }
        }
    }
    let failure = failure.expect("3 MiB cannot hold 100 recordings of 250 kB");
    assert!(
        must.len() >= 2,
        "{} stored before the disk was full",
        must.len()
    );
    assert!(
        failure.contains("disk is full") || failure.contains("No space left on device"),
        "the error says the disk is full: {failure}"
    );
    println!("{} recordings stored; then: {failure}", must.len());
    // The failed commit left nothing; what was stored is whole, in this connection and a new one.
    verify(&lib, &must);
    drop(lib);
    let mut lib = Library::open_existing(&path).unwrap();
    verify(&lib, &must);
    // A disk with no byte left: the bag, written before the rows, is what fails now.
    let filler = dir.join("filler");
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&filler).unwrap();
        let chunk = vec![1u8; 4096];
        while f.write_all(&chunk).is_ok() {}
        let _ = f.sync_all();
    }
    let id = lib.next_demo_id().unwrap();
    let rec = recording(&id, "overhand_knot", 0, cloud(6000, 500), 400, false);
    let e = lib.commit(&rec).unwrap_err().to_string();
    assert!(
        e.contains("disk is full") || e.contains("No space left on device"),
        "the error says the disk is full: {e}"
    );
    println!("with no space at all: {e}");
    verify(&lib, &must);
    // Space freed: the next recording is taken.
    std::fs::remove_file(&filler).unwrap();
    std::fs::remove_file(&ballast).unwrap();
    let id = lib.next_demo_id().unwrap();
    let rec = recording(&id, "overhand_knot", 0, cloud(3000, 999), 100, true);
    lib.commit(&rec).unwrap();
    must.insert(id, segment_hash(&rec.segments[0]));
    verify(&lib, &must);
}

#[test]
fn a_full_disk_fails_the_commit_and_loses_nothing() {
    let dir = temp_dir("full_disk");
    let exe = std::env::current_exe().unwrap();
    let script = format!(
        "mount -t tmpfs -o size=3m lfd_full_disk '{d}' && exec '{exe}' --ignored --exact full_disk_child --nocapture --test-threads 1",
        d = dir.display(),
        exe = exe.display()
    );
    let out = Command::new("unshare")
        .args(["-rm", "sh", "-c", &script])
        .env(CHILD_ENV, &dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run unshare (util-linux): {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "the child on a 3 MiB tmpfs failed (unshare -rm needs user namespaces; \
         scripts/test.sh checks for them):\n{text}"
    );
    assert!(
        text.contains("recordings stored; then:") && text.contains("1 passed"),
        "the child ran its checks:\n{text}"
    );
    // The tmpfs was the child's alone: nothing was written here.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

//! The library on disk: bit-exact round trips, bags that `rosbags` reads, clear errors for
//! files that are not libraries.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{read_bag_with_rosbags, segment_hash, temp_dir};
use lfd_demo_library::synth::recording;
use lfd_demo_library::{DemoError, Library};

fn cloud(n: usize, seed: f64) -> Vec<[f64; 3]> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.01 + seed;
            [
                0.6 + 0.1 * t.sin(),
                -0.3 + 0.6 * i as f64 / n as f64,
                0.76 + 1e-9 * t.cos(),
            ]
        })
        .collect()
}

#[test]
fn commit_get_list_delete_round_trip() {
    let dir = temp_dir("roundtrip");
    let path = dir.join("demos.db");
    let mut lib = Library::open(&path).unwrap();
    assert_eq!(lib.next_demo_id().unwrap(), "demo-000001");
    let rec = recording(
        "demo-000001",
        "overhand_knot",
        0,
        cloud(180, 0.3),
        120,
        false,
    );
    let stored = lib.commit(&rec).unwrap();
    assert_eq!(stored.len(), 1);
    assert_eq!(stored[0].num_points, 180);
    assert_eq!(lib.next_demo_id().unwrap(), "demo-000002");
    let rec2 = recording("demo-000002", "other_task", 0, cloud(90, 1.0), 50, true);
    lib.commit(&rec2).unwrap();
    drop(lib);

    let lib = Library::open_existing(&path).unwrap();
    let got = lib.get("demo-000001", 0).unwrap();
    assert_eq!(
        segment_hash(&got),
        segment_hash(&rec.segments[0]),
        "bit-identical read back"
    );
    assert_eq!(got, rec.segments[0]);
    assert_eq!(lib.list(None).unwrap().len(), 2);
    let only = lib.list(Some("other_task")).unwrap();
    assert_eq!(only.len(), 1);
    assert!(only[0].is_done);
    assert!((only[0].duration - 49.0 / 50.0).abs() < 1e-12);

    // The bag, read by an independent reader.
    let bags = lib.bags_of("demo-000001").unwrap();
    assert_eq!(bags.len(), 1);
    let info = read_bag_with_rosbags(&bags[0]);
    assert_eq!(info["topics"]["/lfd/events"][0], "std_msgs/msg/String");
    assert_eq!(info["topics"]["/lfd/events"][1], 120);
    assert_eq!(lib.integrity_check().unwrap(), "ok");

    // Delete.
    let mut lib = lib;
    assert_eq!(lib.delete("demo-000001").unwrap(), 1);
    assert!(!bags[0].exists(), "the bag goes with the demo");
    let e = lib.get("demo-000001", 0).unwrap_err().to_string();
    assert_eq!(e, "no demonstration 'demo-000001' in the library");
    let e = lib.get("demo-000002", 3).unwrap_err().to_string();
    assert_eq!(e, "demonstration 'demo-000002' has no segment 3 (it has 1)");
    assert!(matches!(
        lib.delete("demo-000001"),
        Err(DemoError::UnknownDemo(_))
    ));
    // Ids are never reused.
    assert_eq!(lib.next_demo_id().unwrap(), "demo-000003");
}

#[test]
fn commits_check_their_segments() {
    let dir = temp_dir("checks");
    let mut lib = Library::open(dir.join("d.db")).unwrap();
    let mut bad = recording("demo-000001", "t", 1, cloud(10, 0.0), 10, false);
    let e = lib.commit(&bad).unwrap_err().to_string();
    assert!(e.contains("expected demo-000001/0"), "{e}");
    bad.segments[0].info.key.index = 0;
    bad.segments[0].data.positions[3][2] = f64::NAN;
    let e = lib.commit(&bad).unwrap_err().to_string();
    assert!(e.contains("NaN"), "{e}");
    bad.segments.clear();
    assert!(lib.commit(&bad).is_err());
    lib.commit(&recording("demo-000001", "t", 0, cloud(10, 0.0), 10, false))
        .unwrap();
    let e = lib
        .commit(&recording("demo-000001", "u", 1, cloud(10, 0.0), 10, false))
        .unwrap_err()
        .to_string();
    assert!(e.contains("is of task 't', not 'u'"), "{e}");
    // Nothing of the failed commits is left.
    assert_eq!(lib.list(None).unwrap().len(), 1);
    assert_eq!(std::fs::read_dir(lib.bags_dir()).unwrap().count(), 1);
}

#[test]
fn files_that_are_not_libraries_are_named() {
    let dir = temp_dir("bad_files");
    let garbage = dir.join("garbage.db");
    std::fs::write(&garbage, vec![0x42u8; 8192]).unwrap();
    let e = Library::open(&garbage).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "cannot open the demo library {}",
            garbage.display()
        )),
        "{e}"
    );
    assert!(e.contains("not a database"), "{e}");

    let e = Library::open(&dir).unwrap_err().to_string();
    assert!(e.ends_with("it is a directory"), "{e}");

    let nowhere = dir.join("no_such_dir").join("demos.db");
    let e = Library::open(&nowhere).unwrap_err().to_string();
    assert!(
        e.ends_with(&format!(
            "cannot create the library: its directory {} does not exist (or is not a directory): create it first",
            dir.join("no_such_dir").display()
        )),
        "{e}"
    );
    assert!(!dir.join("no_such_dir").exists());

    let e = Library::open_existing(dir.join("missing.db"))
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("no such file"), "{e}");

    let other = dir.join("other.db");
    {
        let c = rusqlite::Connection::open(&other).unwrap();
        c.execute_batch("CREATE TABLE t(x)").unwrap();
    }
    let before = std::fs::read(&other).unwrap();
    let e = Library::open(&other).unwrap_err().to_string();
    assert!(e.contains("not an lfd demo library"), "{e}");
    // Refused as it was found: not a byte changed (bytes 18-19 are the journal mode), and no
    // recordings directory beside it.
    assert_eq!(std::fs::read(&other).unwrap(), before);
    assert_eq!(before[18..20], [1, 1]);
    assert!(!dir.join("other.db.bags").exists());

    let empty = dir.join("empty.db");
    std::fs::write(&empty, b"").unwrap();
    for open in [Library::open, Library::open_existing] {
        let e = open(&empty).unwrap_err().to_string();
        assert!(e.contains("the file is empty (0 bytes)"), "{e}");
    }
    assert_eq!(std::fs::metadata(&empty).unwrap().len(), 0);
    assert!(!dir.join("empty.db.bags").exists());

    let newer = dir.join("newer.db");
    drop(Library::open(&newer).unwrap());
    {
        let c = rusqlite::Connection::open(&newer).unwrap();
        c.execute("UPDATE meta SET value='99' WHERE key='schema_version'", [])
            .unwrap();
    }
    match Library::open(&newer) {
        Err(DemoError::SchemaVersion {
            found: 99,
            expected: 1,
            ..
        }) => {}
        other => panic!("expected a schema version error, got {other:?}"),
    }
}

/// A new library that cannot be finished leaves no file behind: its first open failed (here
/// the WAL file's name is taken by a directory), and once the obstacle is gone the library
/// opens. Before, SQLite created the file empty first, and the failed (or killed) first write
/// left a 0-byte file that every later open refused as "not a demo library".
#[test]
fn a_new_library_is_never_left_empty() {
    let dir = temp_dir("never_empty");
    let path = dir.join("demos.db");
    let wal = dir.join("demos.db-wal");
    std::fs::create_dir(&wal).unwrap();
    assert!(Library::open(&path).is_err());
    if path.exists() {
        assert!(std::fs::metadata(&path).unwrap().len() > 0);
    }
    std::fs::remove_dir(&wal).unwrap();
    let lib = Library::open(&path).unwrap();
    assert_eq!(lib.next_demo_id().unwrap(), "demo-000001");
    // Nothing but the library, its WAL files and its recordings directory is left beside it.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with("-wal") && !n.ends_with("-shm"))
        .collect();
    names.sort();
    assert_eq!(names, ["demos.db", "demos.db.bags"]);
}

#[test]
fn unfinished_recordings_are_removed_at_open() {
    let dir = temp_dir("orphans");
    let path = dir.join("d.db");
    let mut lib = Library::open(&path).unwrap();
    lib.commit(&recording("demo-000001", "t", 0, cloud(10, 0.0), 10, false))
        .unwrap();
    let bags = lib.bags_dir().to_path_buf();
    drop(lib);
    std::fs::create_dir(bags.join(".tmp-demo-000002-s0")).unwrap();
    std::fs::create_dir(bags.join("demo-000002-s0")).unwrap();
    std::fs::write(bags.join("demo-000002-s0/metadata.yaml"), "x").unwrap();
    let lib = Library::open(&path).unwrap();
    let names: Vec<String> = std::fs::read_dir(&bags)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(names, vec!["demo-000001-s0".to_string()]);
    assert_eq!(lib.list(None).unwrap().len(), 1);
}

#[test]
fn export_and_import_round_trip_exactly() {
    use lfd_demo_library::exchange::{export_segment, import_segment};
    use lfd_demo_library::SegmentKey;
    let dir = temp_dir("exchange");
    // Look-cloud values exactly representable in float32 (the PCD stores float32).
    let look: Vec<[f64; 3]> = (0..50)
        .map(|i| [0.5 + i as f64 / 64.0, 0.25, 0.75])
        .collect();
    let rec = recording("demo-000001", "overhand_knot", 0, look, 40, true);
    let files = export_segment(&rec.segments[0], &dir.join("seg0")).unwrap();
    assert_eq!(files.len(), 6, "{files:?}");
    let key = SegmentKey {
        demo_id: "demo-000009".into(),
        index: 0,
    };
    let back = import_segment(&dir.join("seg0"), key.clone()).unwrap();
    assert_eq!(
        back.data, rec.segments[0].data,
        "CSV numbers round-trip exactly"
    );
    assert_eq!(back.info.key, key);
    assert!(back.info.is_done);
    // A broken file is named.
    std::fs::write(dir.join("seg0/joints.csv"), "stamp_ns,a\n1,2,3\n").unwrap();
    let e = import_segment(&dir.join("seg0"), key)
        .unwrap_err()
        .to_string();
    assert!(e.contains("joints.csv:2: 2 values, expected 9"), "{e}");
}

#[test]
fn two_writers_get_distinct_ids_and_both_commits_stay() {
    let dir = temp_dir("two_writers");
    let path = dir.join("d.db");
    let mut a = Library::open(&path).unwrap();
    let mut b = Library::open(&path).unwrap();
    let ia = a.reserve_demo_id().unwrap();
    let ib = b.reserve_demo_id().unwrap();
    assert_ne!(ia, ib);
    b.commit(&recording(&ib, "t", 0, cloud(10, 0.0), 10, false))
        .unwrap();
    // Opening the library (which removes unreferenced bags) does not touch b's recording.
    drop(Library::open(&path).unwrap());
    a.commit(&recording(&ia, "t", 0, cloud(10, 1.0), 10, false))
        .unwrap();
    let c = Library::open(&path).unwrap();
    assert_eq!(c.list(None).unwrap().len(), 2);
    assert_eq!(c.bags_of(&ib).unwrap().len(), 1);
    assert!(c.bags_of(&ib).unwrap()[0].join("metadata.yaml").is_file());
    assert_eq!(c.next_demo_id().unwrap(), "demo-000003");
}

/// A library whose file was damaged (a disk error, a copy cut short, another program writing
/// into it) is refused at open with a message that says so, and the file is left as it was
/// found: not a byte changed, no journal beside it.
#[test]
fn a_corrupt_library_is_refused_and_left_untouched() {
    let dir = temp_dir("corrupt");
    let good = dir.join("good.db");
    {
        let mut lib = Library::open(&good).unwrap();
        for k in 0..6 {
            let id = lib.next_demo_id().unwrap();
            let rec = recording(&id, "overhand_knot", 0, cloud(2000, k as f64), 200, k == 5);
            lib.commit(&rec).unwrap();
        }
    }
    let bytes = std::fs::read(&good).unwrap();
    let page = u16::from_be_bytes([bytes[16], bytes[17]]) as usize;
    let pages = bytes.len() / page;
    assert!(pages > 20, "{pages} pages");
    // Three kinds of damage: a b-tree page overwritten, the file cut short, the schema page
    // overwritten past its header.
    let damaged: Vec<(&str, Vec<u8>)> = vec![
        ("a page overwritten", {
            let mut b = bytes.clone();
            b[page..2 * page].fill(0xA5);
            b
        }),
        ("cut short", bytes[..bytes.len() / 2].to_vec()),
        ("the schema page overwritten", {
            let mut b = bytes.clone();
            b[100..page].fill(0x5A);
            b
        }),
        ("a page in the middle overwritten", {
            let mut b = bytes.clone();
            let k = pages / 2;
            b[k * page..(k + 1) * page].fill(0);
            b
        }),
    ];
    for (what, b) in damaged {
        let path = dir.join("lib.db");
        std::fs::write(&path, &b).unwrap();
        for open in [Library::open, Library::open_existing] {
            let e = open(&path).map(|_| ()).unwrap_err().to_string();
            assert!(
                e.starts_with(&format!("cannot open the demo library {}", path.display()))
                    && e.contains(": the file is damaged ("),
                "{what}: {e}"
            );
            assert_eq!(std::fs::read(&path).unwrap(), b, "{what}: the file changed");
            for side in ["-wal", "-shm", "-journal"] {
                let mut p = path.clone().into_os_string();
                p.push(side);
                assert!(!std::path::Path::new(&p).exists(), "{what}: {side} left");
            }
        }
        std::fs::remove_file(&path).unwrap();
    }
}

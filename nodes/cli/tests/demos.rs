//! `lfd demos …` end to end: the real `lfd` binary's `list`, `show`, `export`, `import`,
//! `delete` and `bench` against a library file built here with `lfd_demo_library`'s store and
//! synthetic recordings.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Scratch;
use std::fs;
use std::path::Path;

use lfd_cloud::rng::Rng;
use lfd_demo_library::synth::{multi_segment_recording, recording, scripted_samples, JOINTS};
use lfd_demo_library::Library;
use serde_json::{json, Value};

impl Scratch {
    /// Runs `lfd ARGS`, asserts success and nothing on stderr, returns stdout.
    fn text(&self, args: &[&str]) -> String {
        let out = self.lfd(args);
        assert!(
            out.status.success(),
            "lfd {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    }

    /// Runs `lfd ARGS --json` and returns the report's `details`.
    fn details(&self, args: &[&str]) -> Value {
        let mut all = args.to_vec();
        all.push("--json");
        let text = self.text(&all);
        assert_eq!(text.trim().lines().count(), 1, "one line of JSON: {text}");
        let mut v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(
            v.as_object().unwrap().keys().collect::<Vec<_>>(),
            ["details"]
        );
        v["details"].take()
    }

    /// Runs `lfd ARGS`, asserts failure with exactly `error: MESSAGE` on stderr.
    fn fails(&self, args: &[&str], message: &str) {
        let out = self.lfd(args);
        assert!(!out.status.success(), "lfd {args:?} should fail");
        assert!(out.stdout.is_empty(), "nothing on stdout on failure");
        assert_eq!(
            String::from_utf8_lossy(&out.stderr),
            format!("error: {message}\n")
        );
    }
}

fn cloud(seed: u64, n: usize) -> Vec<[f64; 3]> {
    let mut rng = Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.uniform_range(0.3, 0.9),
                rng.uniform_range(-0.3, 0.3),
                rng.uniform_range(0.76, 0.8),
            ]
        })
        .collect()
}

fn f32_rounded(points: &[[f64; 3]]) -> Vec<[f64; 3]> {
    points
        .iter()
        .map(|p| p.map(|v| f64::from(v as f32)))
        .collect()
}

/// The clouds of the library built by [`build_library`].
struct Built {
    /// `demo-000001`: one `overhand_knot` segment, 20 samples, with a bag.
    knot: Vec<[f64; 3]>,
    /// `demo-000002`: two `figure_eight` segments (the second is done), 10 samples each.
    eight: [Vec<[f64; 3]>; 2],
}

fn build_library(path: &Path) -> Built {
    let mut lib = Library::open(path).unwrap();
    let knot = cloud(1, 30);
    let id = lib.next_demo_id().unwrap();
    assert_eq!(id, "demo-000001");
    lib.commit(&recording(&id, "overhand_knot", 0, knot.clone(), 20, false))
        .unwrap();
    let eight = [cloud(2, 40), cloud(3, 25)];
    let id = lib.next_demo_id().unwrap();
    assert_eq!(id, "demo-000002");
    lib.commit(&multi_segment_recording(&id, "figure_eight", &eight, 10))
        .unwrap();
    Built { knot, eight }
}

/// `SegmentInfo` as `lfd demos … --json` prints it.
fn info(demo: &str, index: u32, task: &str, points: u32, samples: u32, done: bool) -> Value {
    json!({
        "key": {"demo_id": demo, "index": index},
        "task": task,
        "arms_used": ["right"],
        "is_done": done,
        "is_recovery": false,
        "note": "",
        "created_ns": 1_700_000_000_000_000_000i64,
        "num_points": points,
        // 50 Hz samples: (samples − 1) · 20 ms.
        "duration": f64::from(samples - 1) * 20_000_000.0 * 1e-9,
    })
}

#[test]
fn list_and_show_report_the_stored_segments() {
    let s = Scratch::new("list");
    build_library(&s.path("demos.db"));

    let knot = info("demo-000001", 0, "overhand_knot", 30, 20, false);
    let eight0 = info("demo-000002", 0, "figure_eight", 40, 10, false);
    let eight1 = info("demo-000002", 1, "figure_eight", 25, 10, true);
    assert_eq!(
        s.details(&["demos", "list", "--library", "demos.db"]),
        json!([knot, eight0, eight1])
    );
    assert_eq!(
        s.details(&[
            "demos",
            "list",
            "--library",
            "demos.db",
            "--task",
            "figure_eight"
        ]),
        json!([eight0, eight1])
    );
    assert_eq!(
        s.details(&[
            "demos",
            "list",
            "--library",
            "demos.db",
            "--task",
            "bowline"
        ]),
        json!([])
    );
    assert_eq!(
        s.text(&["demos", "list", "--library", "demos.db"]),
        "3 segments in demos.db\n\
         demo-000001/0  overhand_knot  30 points  0.38 s  arms [right]\n\
         demo-000002/0  figure_eight  40 points  0.18 s  arms [right]\n\
         demo-000002/1  figure_eight  25 points  0.18 s  arms [right]  done\n"
    );

    // Each commit stores one recording, named after the demo and its first segment (the
    // figure-eight's has no messages). Paths are as the library was named: relative here.
    let bag = "demos.db.bags/demo-000001-s0";
    assert!(s.path(bag).join("metadata.yaml").is_file(), "{bag}");
    let joints: Vec<&str> = JOINTS.to_vec();
    let tools = ["r_gripper_tool_frame", "l_gripper_tool_frame"];
    let grippers = ["r_gripper_joint", "l_gripper_joint"];
    assert_eq!(
        s.details(&[
            "demos",
            "show",
            "--library",
            "demos.db",
            "--demo",
            "demo-000001"
        ]),
        json!({
            "segment": knot,
            "samples": 20,
            "joint_names": joints,
            "tool_frames": tools,
            "gripper_joints": grippers,
            "recordings": [bag],
        })
    );
    let shown = s.details(&[
        "demos",
        "show",
        "--library",
        "demos.db",
        "--demo",
        "demo-000002",
        "--segment",
        "1",
    ]);
    assert_eq!(shown["segment"], eight1);
    assert_eq!(shown["samples"], 10);
    assert_eq!(shown["recordings"], json!(["demos.db.bags/demo-000002-s0"]));
    assert_eq!(
        s.text(&[
            "demos",
            "show",
            "--library",
            "demos.db",
            "--demo",
            "demo-000001"
        ]),
        format!(
            "demo-000001/0  overhand_knot  30 points  0.38 s  arms [right]\n\
             20 samples of 9 joints, tool frames [r_gripper_tool_frame, l_gripper_tool_frame], \
             gripper joints [r_gripper_joint, l_gripper_joint]\n\
             recordings: {bag}\n"
        )
    );
}

#[test]
fn export_writes_each_segment_and_import_reads_it_back() {
    let s = Scratch::new("export");
    let built = build_library(&s.path("demos.db"));

    // Every segment of demo-000002, each into its own directory.
    let files = s.details(&[
        "demos",
        "export",
        "--library",
        "demos.db",
        "--demo",
        "demo-000002",
        "--out",
        "out",
    ]);
    let names = [
        "segment.json",
        "look.pcd",
        "joints.csv",
        "grippers.csv",
        "r_gripper_tool_frame.csv",
        "l_gripper_tool_frame.csv",
    ];
    let expected: Vec<String> = (0..2)
        .flat_map(|k| names.map(|n| format!("out/segment_{k}/{n}")))
        .collect();
    assert_eq!(files, json!({ "files": expected }));
    for (k, look) in built.eight.iter().enumerate() {
        let dir = s.path(&format!("out/segment_{k}"));
        let back = lfd_cloud::read_pcd(dir.join("look.pcd")).unwrap();
        assert_eq!(back.points, f32_rounded(look), "segment {k}");
        let meta: Value =
            serde_json::from_str(&fs::read_to_string(dir.join("segment.json")).unwrap()).unwrap();
        assert_eq!(meta["demo_id"], "demo-000002");
        assert_eq!(meta["index"], k);
        assert_eq!(meta["task"], "figure_eight");
        assert_eq!(meta["is_done"], k == 1);
    }
    // The joint table is the scripted motion, sample for sample.
    let samples = scripted_samples(10, 0, 1_000_000_000);
    let table = fs::read_to_string(s.path("out/segment_0/joints.csv")).unwrap();
    let mut lines = table.lines();
    assert_eq!(
        lines.next().unwrap(),
        format!("stamp_ns,{}", JOINTS.join(","))
    );
    for sample in &samples {
        let values: Vec<String> = sample.positions.iter().map(f64::to_string).collect();
        assert_eq!(
            lines.next().unwrap(),
            format!("{},{}", sample.stamp_ns, values.join(","))
        );
    }
    assert_eq!(lines.next(), None);
    assert_eq!(samples[1].stamp_ns, 1_020_000_000);

    // One segment only: straight into --out.
    let files = s.details(&[
        "demos",
        "export",
        "--library",
        "demos.db",
        "--demo",
        "demo-000001",
        "--segment",
        "0",
        "--out",
        "knot",
    ]);
    assert_eq!(
        files,
        json!({ "files": names.map(|n| format!("knot/{n}")) })
    );
    assert_eq!(
        lfd_cloud::read_pcd(s.path("knot/look.pcd")).unwrap().points,
        f32_rounded(&built.knot)
    );
    assert_eq!(
        s.text(&[
            "demos",
            "export",
            "--library",
            "demos.db",
            "--demo",
            "demo-000002",
            "--out",
            "again",
        ]),
        "exported 2 segment(s) of demo-000002 to again (12 files)\n"
    );

    // Importing the two exported segments makes a new demonstration with the same data.
    let stored = s.details(&[
        "demos",
        "import",
        "--library",
        "demos.db",
        "out/segment_0",
        "out/segment_1",
    ]);
    let stored = stored.as_array().unwrap();
    assert_eq!(stored.len(), 2);
    for (k, (info, look)) in stored.iter().zip(&built.eight).enumerate() {
        assert_eq!(info["key"], json!({"demo_id": "demo-000003", "index": k}));
        assert_eq!(info["task"], "figure_eight");
        assert_eq!(info["num_points"], look.len());
        assert_eq!(info["is_done"], k == 1);
    }
    let lib = Library::open_existing(s.path("demos.db")).unwrap();
    for k in 0..2 {
        let original = lib.get("demo-000002", k).unwrap();
        let imported = lib.get("demo-000003", k).unwrap();
        assert_eq!(
            imported.data.look_cloud,
            f32_rounded(&original.data.look_cloud)
        );
        assert_eq!(imported.data.positions, original.data.positions);
        assert_eq!(imported.data.stamps_ns, original.data.stamps_ns);
        assert_eq!(imported.data.tool_poses, original.data.tool_poses);
        assert_eq!(imported.data.gripper_values, original.data.gripper_values);
    }
    // Segments of different tasks are not one demonstration.
    s.fails(
        &[
            "demos",
            "import",
            "--library",
            "demos.db",
            "out/segment_0",
            "knot",
        ],
        "the segments are of different tasks ('figure_eight' and 'overhand_knot')",
    );
}

#[test]
fn the_whole_library_round_trips_through_export_and_import() {
    let s = Scratch::new("export_all");
    let mut lib = Library::open(s.path("demos.db")).unwrap();
    // A corrective segment (is_recovery), then a two-segment knot ending "done".
    let mut fix = recording("demo-000001", "overhand_knot", 0, cloud(7, 35), 12, false);
    fix.segments[0].info.is_recovery = true;
    fix.segments[0].info.note = "laid straight".into();
    lib.commit(&fix).unwrap();
    let looks = [cloud(8, 40), cloud(9, 30)];
    lib.commit(&multi_segment_recording(
        "demo-000002",
        "overhand_knot",
        &looks,
        10,
    ))
    .unwrap();
    drop(lib);

    assert_eq!(
        s.text(&["demos", "export", "--library", "demos.db", "--out", "all"]),
        "exported 2 demonstration(s), 3 segment(s), to all (18 files)\n"
    );
    for d in [
        "demo-000001/segment_0",
        "demo-000002/segment_0",
        "demo-000002/segment_1",
    ] {
        assert!(s.path("all").join(d).join("segment.json").is_file(), "{d}");
    }
    assert_eq!(
        s.text(&["demos", "import", "--library", "copy.db", "all"]),
        format!(
            "imported 2 demonstration(s), 3 segment(s), into {}\n",
            "copy.db"
        )
    );
    let (a, b) = (
        Library::open_existing(s.path("demos.db")).unwrap(),
        Library::open_existing(s.path("copy.db")).unwrap(),
    );
    let (la, lb) = (a.list(None).unwrap(), b.list(None).unwrap());
    assert_eq!(la.len(), 3);
    assert_eq!(lb.len(), 3);
    for (x, y) in la.iter().zip(&lb) {
        // New ids in a new library, in the same order: here the same ones.
        assert_eq!(x.key, y.key);
        assert_eq!(
            (&x.task, x.is_done, x.is_recovery, &x.note, x.num_points),
            (&y.task, y.is_done, y.is_recovery, &y.note, y.num_points)
        );
        let (sx, sy) = (
            a.get(&x.key.demo_id, x.key.index).unwrap(),
            b.get(&y.key.demo_id, y.key.index).unwrap(),
        );
        assert_eq!(sy.data.look_cloud, f32_rounded(&sx.data.look_cloud));
        assert_eq!(sy.data.positions, sx.data.positions);
        assert_eq!(sy.data.tool_poses, sx.data.tool_poses);
        assert_eq!(sy.data.gripper_values, sx.data.gripper_values);
    }
    assert!(lb[0].is_recovery && !lb[1].is_recovery && lb[2].is_done);
    // Importing it again adds the demonstrations under new ids.
    let again = s.details(&["demos", "import", "--library", "copy.db", "all/demo-000002"]);
    assert_eq!(again.as_array().unwrap().len(), 2);
    assert_eq!(
        again[0]["key"],
        json!({"demo_id": "demo-000003", "index": 0})
    );
    // A directory that holds nothing exported is named, and nothing is stored.
    fs::create_dir_all(s.path("empty/sub")).unwrap();
    s.fails(
        &["demos", "import", "--library", "copy.db", "empty"],
        "empty: no exported segment, demonstration or library (segment.json, segment_<k>/ or <demo>/segment_<k>/)",
    );
    assert_eq!(
        Library::open_existing(s.path("copy.db"))
            .unwrap()
            .list(None)
            .unwrap()
            .len(),
        5
    );
}

#[test]
fn delete_removes_a_demonstration_and_its_recordings() {
    let s = Scratch::new("delete");
    build_library(&s.path("demos.db"));
    let bag = s.path("demos.db.bags/demo-000001-s0");
    assert!(bag.is_dir());
    assert_eq!(
        s.details(&[
            "demos",
            "delete",
            "--library",
            "demos.db",
            "--demo",
            "demo-000001"
        ]),
        json!({"demo_id": "demo-000001", "segments_deleted": 1})
    );
    assert!(!bag.exists(), "the bag directory is removed");
    assert_eq!(
        s.text(&["demos", "list", "--library", "demos.db"]),
        "2 segments in demos.db\n\
         demo-000002/0  figure_eight  40 points  0.18 s  arms [right]\n\
         demo-000002/1  figure_eight  25 points  0.18 s  arms [right]  done\n"
    );
    assert_eq!(
        s.text(&[
            "demos",
            "delete",
            "--library",
            "demos.db",
            "--demo",
            "demo-000002"
        ]),
        "deleted demo-000002 (2 segments)\n"
    );
    assert!(!s.path("demos.db.bags/demo-000002-s0").exists());
    assert_eq!(
        s.details(&["demos", "list", "--library", "demos.db"]),
        json!([])
    );
    s.fails(
        &[
            "demos",
            "delete",
            "--library",
            "demos.db",
            "--demo",
            "demo-000002",
        ],
        "no demonstration 'demo-000002' in the library",
    );
}

#[test]
fn errors_name_the_library_demonstration_or_segment() {
    let s = Scratch::new("errors");
    build_library(&s.path("demos.db"));
    s.fails(
        &["demos", "list", "--library", "missing.db"],
        "cannot open the demo library missing.db: no such file",
    );
    assert!(!s.path("missing.db").exists(), "list creates no library");
    s.fails(
        &[
            "demos",
            "show",
            "--library",
            "demos.db",
            "--demo",
            "demo-000009",
        ],
        "no demonstration 'demo-000009' in the library",
    );
    s.fails(
        &[
            "demos",
            "show",
            "--library",
            "demos.db",
            "--demo",
            "demo-000002",
            "--segment",
            "2",
        ],
        "demonstration 'demo-000002' has no segment 2 (it has 2)",
    );
    s.fails(
        &[
            "demos",
            "export",
            "--library",
            "demos.db",
            "--demo",
            "demo-000009",
            "--out",
            "out",
        ],
        "no demonstration 'demo-000009' in the library",
    );
    assert!(!s.path("out").exists(), "nothing exported");
    s.fails(
        &["demos", "bench", "--segments", "0"],
        "--segments must be at least 1",
    );
}

#[test]
fn bench_finds_the_true_segment_with_and_without_the_prefilter() {
    let s = Scratch::new("bench");
    let v = s.details(&[
        "demos",
        "bench",
        "--segments",
        "6",
        "--points",
        "60",
        "--prefilter",
        "3",
        "--full",
        "--dir",
        "bench",
    ]);
    assert_eq!(v["segments"], 6);
    assert_eq!(v["points"], 60);
    let runs = v["runs"].as_array().unwrap();
    let got: Vec<Value> = runs
        .iter()
        .map(|r| {
            json!([
                r["run"],
                r["prefilter"],
                r["registered"],
                r["prepared"],
                r["correct"]
            ])
        })
        .collect();
    // The first lookup of each kind prepares the segments it registers; the repeat is cached.
    assert_eq!(
        got,
        [
            json!(["prefilter, first (prepares)", 3, 3, 3, true]),
            json!(["prefilter, cached", 3, 3, 0, true]),
            json!(["full scan, first (prepares)", 0, 6, 3, true]),
            json!(["full scan, cached", 0, 6, 0, true]),
        ]
    );
    assert!(runs.iter().all(|r| r["ms"].as_f64().unwrap() > 0.0));
    // --dir keeps the library it made.
    let lib = Library::open_existing(s.path("bench/bench_6.db")).unwrap();
    assert_eq!(lib.list(None).unwrap().len(), 6);
}

//! End-to-end tests of the `lfd` binary: each runs the real executable in a scratch directory.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::Scratch;
use std::fs;
use std::path::Path;

use lfd_cli::plot::{GRID_COLOR, SOURCE_COLOR, TARGET_COLOR, WARPED_COLOR};
use lfd_registration::Tps;
use serde_json::Value;

/// The synthetic pair used for accuracy checks (seed 1 registers to ~3 mm at n = 200).
const SEED: &str = "1";
const N: &str = "200";

impl Scratch {
    /// Runs `lfd ARGS`, asserts success and parses stdout as one JSON object.
    fn json(&self, args: &[&str]) -> Value {
        let out = self.lfd(args);
        assert!(
            out.status.success(),
            "lfd {args:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert_eq!(text.trim().lines().count(), 1, "one line of JSON: {text}");
        let v: Value = serde_json::from_str(&text).unwrap();
        assert!(v.is_object(), "{v}");
        v
    }

    /// Runs `lfd ARGS`, asserts failure with an `error: ` message containing every needle.
    fn fails(&self, args: &[&str], needles: &[&str]) -> String {
        let out = self.lfd(args);
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(
            !out.status.success(),
            "lfd {args:?} should fail; stderr: {err}"
        );
        assert!(err.starts_with("error: "), "stderr: {err}");
        for n in needles {
            assert!(err.contains(n), "stderr of lfd {args:?} lacks {n:?}: {err}");
        }
        assert!(out.stdout.is_empty(), "nothing on stdout on failure");
        err
    }

    /// `lfd synth pair` into `pair/`.
    fn pair(&self) {
        let v = self.json(&[
            "synth", "pair", "--seed", SEED, "--n", N, "--out", "pair", "--json",
        ]);
        assert_eq!(v["poses"], 8);
    }

    fn write(&self, rel: &str, text: &str) {
        fs::write(self.path(rel), text).unwrap();
    }
}

fn read_points(path: &Path) -> Vec<[f64; 3]> {
    lfd_cloud::read_pcd(path).unwrap().points
}

fn read_xyz(path: &Path) -> Vec<[f64; 3]> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Rows of a pose CSV file as 7 numbers, checking the header.
fn read_pose_rows(path: &Path) -> Vec<[f64; 7]> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z,qx,qy,qz,qw"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|t| t.parse().unwrap()).collect();
            assert_eq!(v.len(), 7);
            std::array::from_fn(|k| v[k])
        })
        .collect()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

const PCD_HEADER: &str = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

fn pcd_text(rows: &[&str]) -> String {
    format!(
        "{PCD_HEADER}WIDTH {n}\nHEIGHT 1\nPOINTS {n}\nDATA ascii\n{}\n",
        rows.join("\n"),
        n = rows.len()
    )
}

#[test]
fn register_reports_costs_and_writes_map_and_plot() {
    let s = Scratch::new("register");
    s.pair();
    let v = s.json(&[
        "register",
        "pair/source.pcd",
        "pair/target.pcd",
        "--json",
        "--out",
        "map.json",
        "--inverse-out",
        "inv.json",
        "--plot",
        "p.png",
    ]);
    assert!(v["elapsed_ms"].as_f64().unwrap() > 0.0, "{v}");
    assert_eq!(v["setting"], "transfer");
    assert_eq!(v["source_points"], 200);
    let cost = v["cost"].as_object().unwrap();
    for key in [
        "total",
        "forward_residual",
        "inverse_residual",
        "forward_bending",
        "inverse_bending",
        "source_unmatched",
        "target_unmatched",
    ] {
        let x = cost[key].as_f64().unwrap_or(f64::NAN);
        assert!(x.is_finite() && x >= 0.0, "{key} = {x}");
    }

    for map in ["map.json", "inv.json"] {
        let f: Tps = serde_json::from_str(&fs::read_to_string(s.path(map)).unwrap()).unwrap();
        f.validate().unwrap();
        assert_eq!(f.len(), 200);
    }
    // No temporary files are left behind.
    let names: Vec<String> = fs::read_dir(&s.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp-")), "{names:?}");

    let bytes = fs::read(s.path("p.png")).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (900, 900));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let count = |color: [u8; 3]| pixels.iter().filter(|p| **p == color).count();
    for (name, color) in [
        ("red (target)", TARGET_COLOR),
        ("blue (source)", SOURCE_COLOR),
        ("green (warped source)", WARPED_COLOR),
        ("gray (grid)", GRID_COLOR),
    ] {
        assert!(count(color) > 100, "{name}: {} pixels", count(color));
    }
    assert!(
        count([255, 255, 255]) > pixels.len() / 2,
        "mostly white background"
    );
    // The margin is empty.
    assert!(pixels[..900 * 20].iter().all(|p| *p == [255, 255, 255]));
}

#[test]
fn warp_moves_the_source_onto_its_ground_truth() {
    let s = Scratch::new("warp");
    s.pair();
    s.json(&[
        "register",
        "pair/source.pcd",
        "pair/target.pcd",
        "--out",
        "map.json",
        "--json",
    ]);
    let v = s.json(&[
        "warp",
        "map.json",
        "pair/source.pcd",
        "--out",
        "w.pcd",
        "--json",
    ]);
    assert_eq!(v["points"], 200);
    let warped = read_points(&s.path("w.pcd"));
    let gt = read_xyz(&s.path("pair/source_gt.txt"));
    assert_eq!(warped.len(), read_points(&s.path("pair/source.pcd")).len());
    assert_eq!(warped.len(), gt.len());
    let mean = warped.iter().zip(&gt).map(|(a, b)| dist(a, b)).sum::<f64>() / gt.len() as f64;
    assert!(mean < 0.01, "mean distance to the ground truth {mean} m");

    // Binary output reads back the same.
    s.json(&[
        "warp",
        "map.json",
        "pair/source.pcd",
        "--out",
        "wb.pcd",
        "--binary",
        "--json",
    ]);
    assert_eq!(read_points(&s.path("wb.pcd")), warped);
}

#[test]
fn transfer_moves_poses_onto_their_ground_truth() {
    let s = Scratch::new("transfer");
    s.pair();
    let v = s.json(&[
        "transfer",
        "pair/source.pcd",
        "pair/target.pcd",
        "pair/poses.csv",
        "--out",
        "t.csv",
        "--map-out",
        "m.json",
        "--plot",
        "t.png",
        "--json",
    ]);
    assert_eq!(v["poses"], 8);
    assert!(v["elapsed_ms"].as_f64().unwrap() > 0.0);
    assert!(v["cost"]["total"].as_f64().unwrap().is_finite());
    let out = read_pose_rows(&s.path("t.csv"));
    let gt = read_pose_rows(&s.path("pair/poses_gt.csv"));
    assert_eq!(out.len(), 8);
    assert_eq!(gt.len(), 8);
    let mean = out
        .iter()
        .zip(&gt)
        .map(|(a, b)| dist(&a[..3], &b[..3]))
        .sum::<f64>()
        / 8.0;
    assert!(mean < 0.015, "mean position error {mean} m");
    for row in &out {
        let norm = dist(&row[3..], &[0.0; 4]);
        assert!((norm - 1.0).abs() < 1e-6, "quaternion norm {norm}");
    }
    let f: Tps = serde_json::from_str(&fs::read_to_string(s.path("m.json")).unwrap()).unwrap();
    f.validate().unwrap();
    assert_eq!(
        &fs::read(s.path("t.png")).unwrap()[..8],
        b"\x89PNG\r\n\x1a\n"
    );
}

#[test]
fn nearest_ranks_the_true_demo_first() {
    let s = Scratch::new("nearest");
    let v = s.json(&[
        "synth",
        "library",
        "--seed",
        "3",
        "--demos",
        "12",
        "--n",
        "150",
        "--true-index",
        "5",
        "--out",
        "lib",
        "--json",
    ]);
    assert_eq!(v["true"], "demo005");
    let truth: Value =
        serde_json::from_str(&fs::read_to_string(s.path("lib/truth.json")).unwrap()).unwrap();
    assert_eq!(truth, serde_json::json!({"true": "demo005", "seed": 3}));
    assert_eq!(fs::read_dir(s.path("lib/demos")).unwrap().count(), 12);
    assert!(s.path("lib/demos/demo011.pcd").is_file());

    let v = s.json(&[
        "nearest",
        "lib/scene.pcd",
        "lib/demos",
        "--top",
        "3",
        "--json",
    ]);
    let keys: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["elapsed_ms", "prepare_ms", "rank_ms", "ranking"]);
    let (total, prep, rank) = (
        v["elapsed_ms"].as_f64().unwrap(),
        v["prepare_ms"].as_f64().unwrap(),
        v["rank_ms"].as_f64().unwrap(),
    );
    assert!(prep > 0.0 && rank > 0.0 && (total - prep - rank).abs() < 1e-6 * total.max(1.0));
    let ranking = v["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 3);
    assert_eq!(ranking[0]["name"], "demo005");
    let costs: Vec<f64> = ranking
        .iter()
        .map(|r| r["cost"].as_f64().unwrap())
        .collect();
    assert!(costs.windows(2).all(|w| w[0] <= w[1]), "{costs:?}");
    assert_eq!(
        ranking[0].as_object().unwrap().len(),
        2,
        "name and cost only"
    );

    // Without --top, every demo; non-PCD files and subdirectories are ignored.
    s.write("lib/demos/notes.txt", "not a cloud");
    fs::create_dir(s.path("lib/demos/sub.pcd")).unwrap();
    let v = s.json(&["nearest", "lib/scene.pcd", "lib/demos", "--json"]);
    assert_eq!(v["ranking"].as_array().unwrap().len(), 12);
}

#[test]
fn summaries_without_json_are_short_text() {
    let s = Scratch::new("human");
    let out = s.lfd(&["synth", "pair", "--seed", "2", "--n", "100", "--out", "p"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("wrote a synthetic pair"), "{text}");
    let out = s.lfd(&[
        "register",
        "p/source.pcd",
        "p/target.pcd",
        "--setting",
        "cost",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("registered p/source.pcd (100 points)"),
        "{text}"
    );
    assert!(
        text.contains("setting cost") && text.contains("cost total"),
        "{text}"
    );
    assert!(serde_json::from_str::<Value>(&text).is_err());
}

#[test]
fn synth_is_deterministic() {
    let s = Scratch::new("determinism");
    for dir in ["a", "b"] {
        s.json(&[
            "synth", "pair", "--seed", "9", "--n", "50", "--out", dir, "--json",
        ]);
    }
    for f in [
        "source.pcd",
        "target.pcd",
        "poses.csv",
        "poses_gt.csv",
        "source_gt.txt",
    ] {
        let a = fs::read(s.path("a").join(f)).unwrap();
        assert!(!a.is_empty());
        assert_eq!(a, fs::read(s.path("b").join(f)).unwrap(), "{f}");
    }
    let gt = read_xyz(&s.path("a/source_gt.txt"));
    assert_eq!(gt.len(), 50);
}

#[test]
fn help_works_for_every_command() {
    let s = Scratch::new("help");
    for args in [
        &["--help"][..],
        &["register", "--help"],
        &["warp", "--help"],
        &["transfer", "--help"],
        &["nearest", "--help"],
        &["synth", "pair", "--help"],
        &["synth", "library", "--help"],
    ] {
        let out = s.lfd(args);
        assert!(out.status.success(), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage: lfd"),
            "{args:?}"
        );
    }
}

#[test]
fn missing_input_file_is_named() {
    let s = Scratch::new("missing");
    s.pair();
    s.fails(&["register", "nope.pcd", "pair/target.pcd"], &["nope.pcd"]);
    s.fails(
        &["warp", "nope.json", "pair/source.pcd", "--out", "w.pcd"],
        &["nope.json"],
    );
    s.fails(
        &[
            "transfer",
            "pair/source.pcd",
            "pair/target.pcd",
            "nope.csv",
            "--out",
            "t.csv",
        ],
        &["nope.csv"],
    );
    s.fails(&["nearest", "pair/source.pcd", "nodir"], &["nodir"]);
    // An unwritable output is named too, and the input is untouched.
    s.fails(
        &[
            "register",
            "pair/source.pcd",
            "pair/target.pcd",
            "--out",
            "no/such/dir/m.json",
        ],
        &["no/such/dir/m.json"],
    );
}

#[test]
fn malformed_pcd_is_rejected_with_its_place() {
    let s = Scratch::new("badpcd");
    s.pair();
    s.write("bad.pcd", "this is not a point cloud\n");
    s.fails(
        &["register", "bad.pcd", "pair/target.pcd"],
        &["bad.pcd", "line 1"],
    );
    s.write(
        "short.pcd",
        &format!("{PCD_HEADER}WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n"),
    );
    s.fails(
        &["register", "pair/source.pcd", "short.pcd"],
        &["short.pcd", "PCD data"],
    );
}

#[test]
fn a_one_point_cloud_is_too_few() {
    let s = Scratch::new("onepoint");
    s.pair();
    s.write("one.pcd", &pcd_text(&["0.5 0.1 0.8"]));
    s.fails(
        &["register", "one.pcd", "pair/target.pcd"],
        &["one.pcd", "source cloud has 1 point(s)", "at least 5"],
    );
    s.fails(
        &[
            "transfer",
            "pair/source.pcd",
            "one.pcd",
            "pair/poses.csv",
            "--out",
            "t.csv",
        ],
        &["one.pcd", "target cloud has 1 point(s)"],
    );
    assert!(!s.path("t.csv").exists(), "nothing written on failure");
}

#[test]
fn nan_points_are_dropped_and_then_counted() {
    let s = Scratch::new("nan");
    s.pair();
    s.write(
        "nan.pcd",
        &pcd_text(&[
            "0.5 0.1 0.8",
            "0.6 0.1 0.8",
            "nan 0.2 0.8",
            "0.5 0.3 0.81",
            "0.7 0.0 0.79",
        ]),
    );
    s.fails(
        &["register", "pair/source.pcd", "nan.pcd"],
        &[
            "nan.pcd",
            "target cloud has 4 point(s)",
            "1 point(s) with a NaN",
        ],
    );
}

#[test]
fn wrong_pose_csv_header_is_rejected() {
    let s = Scratch::new("poseheader");
    s.pair();
    s.write("p.csv", "px,py,pz,qx,qy,qz,qw\n0,0,0,0,0,0,1\n");
    s.fails(
        &[
            "transfer",
            "pair/source.pcd",
            "pair/target.pcd",
            "p.csv",
            "--out",
            "t.csv",
        ],
        &["p.csv", "line 1", "x,y,z,qx,qy,qz,qw"],
    );
    s.write("empty.csv", "x,y,z,qx,qy,qz,qw\n");
    s.fails(
        &[
            "transfer",
            "pair/source.pcd",
            "pair/target.pcd",
            "empty.csv",
            "--out",
            "t.csv",
        ],
        &["empty.csv", "no poses"],
    );
}

#[test]
fn unknown_setting_is_rejected() {
    let s = Scratch::new("setting");
    s.pair();
    s.fails(
        &[
            "register",
            "pair/source.pcd",
            "pair/target.pcd",
            "--setting",
            "fast",
        ],
        &["fast", "--setting", "transfer", "cost"],
    );
}

#[test]
fn params_file_overrides_are_checked() {
    let s = Scratch::new("params");
    s.pair();
    fn reg(p: &str) -> [&str; 6] {
        [
            "register",
            "pair/source.pcd",
            "pair/target.pcd",
            "--params",
            p,
            "--json",
        ]
    }
    s.write("unknown.json", "{\n  \"n_iter\": 5,\n  \"n_iters\": 5\n}\n");
    s.fails(
        &reg("unknown.json"),
        &["unknown.json", "unknown field `n_iters`", "line 3"],
    );
    s.write("zero.json", "{\"n_iter\": 0}");
    s.fails(&reg("zero.json"), &["zero.json", "n_iter = 0"]);
    s.write("type.json", "{\"rad_init\": \"big\"}");
    s.fails(&reg("type.json"), &["type.json", "line 1 column"]);
    s.write("array.json", "[1, 2]");
    s.fails(&reg("array.json"), &["array.json"]);
    // A valid override is applied on top of the preset.
    s.write("ok.json", "{\"n_iter\": 5, \"kernel\": \"laplacian\"}");
    let fast = s.json(&reg("ok.json"));
    let full = s.json(&["register", "pair/source.pcd", "pair/target.pcd", "--json"]);
    assert_ne!(fast["cost"]["total"], full["cost"]["total"]);
}

#[test]
fn empty_or_broken_demo_directories_are_rejected() {
    let s = Scratch::new("demodir");
    s.pair();
    fs::create_dir(s.path("empty")).unwrap();
    s.write("empty/readme.txt", "no clouds here");
    s.fails(
        &["nearest", "pair/target.pcd", "empty"],
        &["empty", "no demonstration clouds"],
    );
    fs::create_dir(s.path("demos")).unwrap();
    fs::copy(s.path("pair/source.pcd"), s.path("demos/a.pcd")).unwrap();
    s.write("demos/b.pcd", &pcd_text(&["0 0 0", "1 1 1"]));
    s.fails(
        &["nearest", "pair/target.pcd", "demos"],
        &["b.pcd", "demo cloud has 2 point(s)"],
    );
    s.write("demos/b.pcd", "garbage");
    s.fails(
        &["nearest", "pair/target.pcd", "demos"],
        &["b.pcd", "PCD header"],
    );
    s.fails(
        &["nearest", "pair/target.pcd", "demos", "--top", "0"],
        &["--top"],
    );
}

#[test]
fn malformed_or_invalid_map_json_is_rejected() {
    let s = Scratch::new("badmap");
    s.pair();
    s.write(
        "broken.json",
        "{\n  \"centres\": [[0, 0, 0]],\n  \"weights\": [[0, 0\n",
    );
    s.fails(
        &["warp", "broken.json", "pair/source.pcd", "--out", "w.pcd"],
        &["broken.json", "line 4 column"],
    );
    let mut map = serde_json::to_value(Tps::identity()).unwrap();
    map["centres"] = serde_json::json!([[0.0, 0.0, 0.0]]);
    s.write("mismatch.json", &map.to_string());
    s.fails(
        &["warp", "mismatch.json", "pair/source.pcd", "--out", "w.pcd"],
        &["mismatch.json", "1 centres but 0 weights"],
    );
    assert!(!s.path("w.pcd").exists());
}

#[test]
fn synth_arguments_are_checked() {
    let s = Scratch::new("synthargs");
    s.fails(
        &[
            "synth",
            "library",
            "--seed",
            "1",
            "--demos",
            "12",
            "--true-index",
            "12",
            "--out",
            "l",
        ],
        &["--true-index 12", "--demos 12"],
    );
    assert!(!s.path("l").exists(), "nothing written");
    s.fails(
        &["synth", "pair", "--seed", "1", "--n", "3", "--out", "p"],
        &["--n", "3"],
    );
    s.fails(
        &[
            "synth", "library", "--seed", "1", "--demos", "0", "--out", "l",
        ],
        &["--demos"],
    );
    // A library is not mixed into a directory holding other demos.
    let args = [
        "synth",
        "library",
        "--seed",
        "1",
        "--demos",
        "2",
        "--n",
        "20",
        "--true-index",
        "1",
    ];
    let v = s.json(&[&args[..], &["--out", "lib", "--json"]].concat());
    assert_eq!(v["true"], "demo001");
    s.json(&[&args[..], &["--out", "lib", "--json"]].concat());
    s.write("lib/demos/other.pcd", "x");
    s.fails(&[&args[..], &["--out", "lib"]].concat(), &["other.pcd"]);
}

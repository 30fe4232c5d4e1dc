//! `lfd sim` logic: a knot run writes pictures and reports a trefoil; bad arguments are errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use clap::Parser;
use lfd_cli::sim::{run, Args};

#[test]
fn knot_scenario_writes_pngs_and_reports_a_trefoil() {
    let dir = std::env::temp_dir().join(format!("lfd_sim_cli_{}", std::process::id()));
    let out = dir.join("knot.png");
    let frames = dir.join("frames");
    let args = Args::parse_from([
        "sim",
        "--knot",
        "--out",
        out.to_str().unwrap(),
        "--frames",
        frames.to_str().unwrap(),
        "--every",
        "5",
        "--size",
        "64",
    ]);
    let s = run(&args).unwrap();
    assert_eq!(s.knot, "trefoil", "{s:?}");
    let bytes = std::fs::read(&out).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    assert!(s.pictures.len() >= 5, "{:?}", s.pictures);
    assert!(frames.join("frame_0000.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_rejected() {
    let args = Args::parse_from(["sim", "--settle=-1"]);
    assert!(run(&args).is_err());
    let args = Args::parse_from(["sim", "--polyline", "/nonexistent/rope.txt"]);
    let e = run(&args).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/rope.txt"), "{e}");
}

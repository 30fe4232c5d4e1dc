//! `lfd layouts`: one panel per seed, six a row, each layout listed with its kind; bad
//! arguments name themselves.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use clap::Parser;
use lfd_cli::layouts::{run, Args};

#[test]
fn layouts_are_drawn_and_listed_by_kind() {
    let dir = std::env::temp_dir().join(format!("lfd_layouts_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("layouts.png");
    let args = Args::parse_from([
        "layouts",
        "--first",
        "4",
        "--count",
        "8",
        "--columns",
        "3",
        "--size",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s = run(&args).unwrap();
    let kinds: Vec<&str> = s.layouts.iter().map(|l| l.kind.as_str()).collect();
    assert_eq!(
        kinds,
        ["loop", "random", "straight", "arc", "s", "u", "loop", "random"]
    );
    assert_eq!(s.layouts[0].seed, 4);
    assert!(s.layouts[2].turn.abs() < 1e-9);
    let f = std::fs::File::open(&out).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap();
    // Three panels a row, three rows.
    assert_eq!(reader.info().width, 300);
    assert!(reader.info().height > 3 * 18, "{}", reader.info().height);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_named() {
    let e = run(&Args::parse_from(["layouts", "--count", "0"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--count 0"), "{e}");
    let e = run(&Args::parse_from(["layouts", "--size", "5"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--size 5"), "{e}");
}

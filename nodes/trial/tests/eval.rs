//! The Table 1 harness's short form (CI runs it so that the harness cannot rot): `knot_eval
//! --mode in-process` ties one demonstration in-process and runs two trials of the paper's
//! protocol at d_pert 3 cm (tuning seeds 1 and 2, which tie), then writes `trials.csv`,
//! `table.md` and `success.png`; every file must hold what the trials measured.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

#[test]
fn knot_eval_in_process_writes_the_table_the_trials_measured() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let out = std::env::temp_dir().join(format!("lfd_knot_eval_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_knot_eval"))
        .current_dir(root)
        .args(["--mode", "in-process", "--d-pert", "0.03", "--trials", "2"])
        .args([
            "--first-seed",
            "1",
            "--jobs",
            "2",
            "--pictures",
            "--step-pictures",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stderr}\n{stdout}");
    // Progress, one line per trial, the last one full.
    assert!(
        stderr.contains("[####################] 2/2 tied 2"),
        "{stderr}"
    );

    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{csv}");
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    for (row, seed) in rows[1..].iter().zip(["1", "2"]) {
        assert_eq!(row[col("seed")], seed, "{csv}");
        assert_eq!(row[col("d_pert")], "0.03", "{csv}");
        assert_eq!(row[col("tied")], "true", "{csv}");
        assert_eq!(row[col("as_left")], "trefoil", "{csv}");
        assert_eq!(row[col("tightened")], "trefoil", "{csv}");
        assert_eq!(row[col("false_success")], "false", "{csv}");
        // The demonstration's segments in order, then its "done" state.
        assert_eq!(
            row[col("segments")],
            "traced/0;traced/1;traced/2;traced/3",
            "{csv}"
        );
        let wall: f64 = row[col("wall_s")].parse().unwrap();
        assert!(wall > 0.0, "{csv}");
    }

    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(
        table.contains("| overhand | 3 cm | 2/2 | 100 % (34 %–100 %) | 0 | 2 | 0 | 0 (0) | 5/5 |"),
        "{table}"
    );
    assert!(
        stdout.contains(&table),
        "the table is printed too: {stdout}"
    );

    let png = std::fs::File::open(out.join("success.png")).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(png))
        .read_info()
        .unwrap();
    assert_eq!((reader.info().width, reader.info().height), (900, 600));
    for seed in [1, 2] {
        let p = out.join(format!("ropes/overhand_3cm_seed{seed}.png"));
        assert!(
            std::fs::metadata(&p).unwrap().len() > 1000,
            "{}",
            p.display()
        );
    }
    // Each trial's steps: the three segments and the end, three panels a row.
    for seed in [1, 2] {
        let p = out.join(format!("steps/overhand_3cm_seed{seed}.png"));
        let f = std::fs::File::open(&p).unwrap();
        let reader = png::Decoder::new(std::io::BufReader::new(f))
            .read_info()
            .unwrap();
        assert_eq!(
            (reader.info().width, reader.info().height),
            (1200, 800),
            "{}",
            p.display()
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn knot_eval_names_bad_arguments() {
    for (args, want) in [
        (vec!["--knot", "bowline"], "unknown knot \"bowline\""),
        (
            vec!["--d-pert", "0.9"],
            "--d-pert 0.9: must be in 0..=0.5 m",
        ),
        (
            vec!["--seeds", "/nonexistent/seeds.txt"],
            "/nonexistent/seeds.txt",
        ),
        // In-process, the executor's parameters are checked as the node checks them.
        (
            vec!["--ros-args", "-p", "recovery_grasp_ends:=-0.5"],
            "recovery_grasp_ends",
        ),
        (
            vec!["--ros-args", "-p", "no_such_parameter:=1"],
            "no_such_parameter",
        ),
    ] {
        let run = Command::new(env!("CARGO_BIN_EXE_knot_eval"))
            .args(["--mode", "in-process"])
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: {stderr}");
    }
    // Step pictures need the in-process robot (refused before any node starts).
    let run = Command::new(env!("CARGO_BIN_EXE_knot_eval"))
        .args(["--mode", "dds", "--step-pictures", "--out"])
        .arg(std::env::temp_dir().join(format!("lfd_knot_eval_dds_{}", std::process::id())))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--step-pictures needs --mode in-process"),
        "{stderr}"
    );
}

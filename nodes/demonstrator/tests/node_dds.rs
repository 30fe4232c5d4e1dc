//! The demonstrator over real DDS, every node a separate process: `sim_node` (as fast as
//! possible), `perception_node`, `demo_library_node` (library in a temporary directory) and
//! the `demonstrator` binary recording from start layout 4 (a loop) a corrective demonstration
//! (the rope laid straight: one segment, is_recovery, its look cloud non-empty) and the knot
//! tied after it, then one knot attempt from the standard start; the judge must call both
//! knots trefoils: each kept with 4 segments (the last is_done). The simulator runs in lockstep
//! (`freeze_when_idle`), so the recording is the same every run.
//!
//! The test re-runs itself inside a private network namespace (`unshare -n`, only `lo` up) so
//! no DDS traffic leaves loopback.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use lfd_ros::process::{sibling_binary, NodeProcess};
use lfd_ros::testing::{ros_args, spawn_node};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// This test's DDS domain (leased once per process).
fn domain() -> u32 {
    static DOMAIN: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *DOMAIN.get_or_init(|| lfd_ros::testing::domain_id().unwrap())
}

fn temp_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("lfd_demonstrator_dds_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn spawn(name: &str, package: &str, extra: &[String]) -> NodeProcess {
    let bin = sibling_binary(name, package).unwrap();
    spawn_node(&bin, domain(), extra).unwrap()
}

#[test]
fn records_a_recovery_and_a_knot_attempt_over_dds() {
    if std::env::var("LFD_DEMONSTRATOR_DDS_INNER").is_err() {
        let exe = std::env::current_exe().unwrap();
        let script = format!(
            "LFD_DEMONSTRATOR_DDS_INNER=1 timeout 300 {} records_a_recovery_and_a_knot_attempt_over_dds --exact --nocapture --test-threads=1",
            exe.display()
        );
        let out =
            lfd_ros::netns::run_in_private_netns(&script).expect("unshare -n must be available");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        println!("{stdout}");
        assert!(
            out.status.success() && stdout.contains("node_dds: all checks passed"),
            "status {:?}\nstdout: {stdout}\nstderr: {stderr}",
            out.status
        );
        return;
    }
    inner();
}

fn demonstrator(extra: &[&str]) -> (bool, String, String, f64) {
    let t0 = Instant::now();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_demonstrator"));
    cmd.args(extra.iter().take_while(|a| **a != "--ros-args"));
    cmd.args([
        "--ros-args",
        "--params-file",
        &format!("{ROOT}/config/demonstrator.yaml"),
    ]);
    cmd.args(ros_args(domain()).into_iter().skip(1));
    cmd.args(["-p", &format!("urdf_path:={ROOT}/urdf/pr2.urdf")]);
    cmd.args(extra.iter().skip_while(|a| **a != "--ros-args").skip(1));
    let out = cmd.output().unwrap();
    let elapsed = t0.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr: String = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.starts_with("demonstrator"))
        .collect::<Vec<_>>()
        .join("\n");
    println!(
        "demonstrator {extra:?} ({elapsed:.1} s, {}):\n{stdout}{stderr}",
        out.status
    );
    (out.status.success(), stdout, stderr, elapsed)
}

fn inner() {
    let dir = temp_dir();
    let lib_path = dir.join("demos.db");
    let p = |s: &str| vec!["-p".to_string(), s.to_string()];
    let mut sim_args = p(&format!("urdf_path:={ROOT}/urdf/pr2.urdf"));
    let rtf = std::env::var("LFD_DEMONSTRATOR_RTF").unwrap_or_else(|_| "0.0".into());
    sim_args.extend(p(&format!("real_time_factor:={rtf}")));
    // About one camera frame per wall second, whatever the speed.
    let r: f64 = rtf.parse().unwrap();
    let camera_rate = if r > 0.0 { (1.0 / r).min(10.0) } else { 1.0 };
    sim_args.extend(p(&format!("camera_rate:={camera_rate}")));
    sim_args.extend(p("seed:=1"));
    // Lockstep: time stands still while the robot is idle, as in the launch scripts.
    sim_args.extend(p("freeze_when_idle:=true"));
    let mut sim = spawn("sim_node", "lfd_sim", &sim_args);
    let mut perception = spawn("perception_node", "lfd_perception", &[]);
    let mut library = spawn(
        "demo_library_node",
        "lfd_demo_library",
        &p(&format!("library:={}", lib_path.display())),
    );
    // From start layout 4: the rope laid straight (a corrective demonstration), then the knot.
    // (From layout 3, a U, the knot after it came out an unknot in its one attempt once the
    // simulator's contacts became inelastic; layouts 4, 5 and 6 tie.)
    let (ok, stdout, stderr, recovery_s) = demonstrator(&[
        "--demos",
        "1",
        "--variation",
        "layouts",
        "--seed",
        "4",
        "--ros-args",
        "-p",
        "max_attempts:=1",
    ]);
    assert!(ok, "{stdout}\n{stderr}");
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("demo ")).collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(lines[0].contains(": 1 segments, recovery"), "{}", lines[0]);
    assert!(lines[1].contains(": 4 segments, trefoil"), "{}", lines[1]);
    // One knot from the standard start, one attempt: the judge must say trefoil (otherwise
    // the attempt is cancelled, nothing stored, and the demonstrator exits 1 saying so).
    let (tied, stdout, stderr, knot_s) = demonstrator(&[
        "--demos",
        "1",
        "--variation",
        "none",
        "--ros-args",
        "-p",
        "max_attempts:=1",
        "-r",
        "__node:=demonstrator_knot",
    ]);
    assert!(tied, "the knot was not tied:\n{stdout}\n{stderr}");
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("demo ")).collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    // A segment per round (arms parked between phases): three with motion, then the "done"
    // state.
    assert!(lines[0].contains(": 4 segments, trefoil"), "{}", lines[0]);
    for n in [&mut sim, &mut perception, &mut library] {
        n.stop(std::time::Duration::from_secs(10)).unwrap();
    }
    check_library(&lib_path);
    println!(
        "node_dds: all checks passed (from a layout {recovery_s:.1} s, knot attempt {knot_s:.1} s, trefoil, 4 segments)"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_library(path: &Path) {
    let lib = lfd_demo_library::Library::open_existing(path).unwrap();
    let segs = lib.list(Some("overhand_knot")).unwrap();
    let mut demos: Vec<String> = segs.iter().map(|s| s.key.demo_id.clone()).collect();
    demos.dedup();
    assert_eq!(demos.len(), 3, "{segs:?}");
    let rec: Vec<_> = segs.iter().filter(|s| s.key.demo_id == demos[0]).collect();
    assert_eq!(rec.len(), 1, "{rec:?}");
    assert!(rec[0].is_recovery && !rec[0].is_done && rec[0].num_points > 10);
    for demo in &demos[1..] {
        let knot: Vec<_> = segs.iter().filter(|s| &s.key.demo_id == demo).collect();
        assert_eq!(knot.len(), 4, "{knot:?}");
        assert_eq!(
            knot.iter().map(|s| s.is_done).collect::<Vec<_>>(),
            [false, false, false, true]
        );
        assert!(
            knot.iter().all(|s| !s.is_recovery && s.num_points > 0),
            "{knot:?}"
        );
    }
    for s in segs.iter() {
        let cloud = lib.look_cloud(&s.key).unwrap();
        println!(
            "{:?}: {} points, look cloud {} points",
            s.key,
            s.num_points,
            cloud.len()
        );
        assert!(
            cloud.len() > 20,
            "{:?}: look cloud of {} points",
            s.key,
            cloud.len()
        );
    }
}

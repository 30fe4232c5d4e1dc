//! Crash bench (issue 22): SIGKILLs the `demo_library` node at a random moment of each of
//! many recordings, and checks after every kill that nothing committed was lost or changed.
//!
//! ```text
//! cargo build --release -p lfd_demo_library -p lfd_perception --examples --bins
//! unshare -rn bash -c 'scripts/lo-up && target/release/examples/crash_bench --recordings 1000'
//! ```
//!
//! This process plays the robot (joint states, TF, a 320 x 240 head camera) and the
//! demonstrator (LOOK, START, 0.4 s of motion at 100 Hz, STOP through `~/record`), beside a real
//! perception node. Each recording's node is killed after a delay drawn uniformly: for every
//! other recording from 0 to 1.2 times an unkilled recording's duration (so some kills land
//! after STOP's reply), for the rest within the time an unkilled STOP takes (the commit). After
//! each kill the bench opens the library itself and checks:
//! - SQLite's integrity check is "ok";
//! - every demonstration whose STOP succeeded reads back bit for bit: its segments, its row in
//!   the index (`list`), and every byte of its bag;
//! - a recording killed before its reply is wholly there or wholly absent (and if there, from
//!   then on it must stay as it is);
//! - no other bag directory exists;
//!
//! then restarts the node and checks that it serves (`~/list` answers with every segment).
//! Prints progress every 50 recordings and a summary; exits 1 at the first violation.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lfd_cloud::rng::Rng;
use lfd_demo_library::synth::{scripted_samples, tool_transform};
use lfd_demo_library::Library;
use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::geometry_msgs::TransformStamped;
use lfd_msgs::lfd::*;
use lfd_msgs::sensor_msgs::{JointState, PointCloud2};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_perception::synth::{render_frame, SceneSpec};
use lfd_ros::call::call_resending;
use lfd_ros::{qos, testing};

const USAGE: &str = "crash_bench [--recordings N (1000 killed, after one that is not)] [--seed S (1)] [--dir DIR] [--bin-dir DIR (target/release)]";

fn fnv(h: &mut u64, b: &[u8]) {
    for x in b {
        *h ^= *x as u64;
        *h = h.wrapping_mul(0x100000001b3);
    }
}

/// A demonstration's fingerprint: its segments and index rows (every field; floats printed
/// exactly by `Debug`), and every byte of every file of its bags.
fn fingerprint(lib: &Library, demo: &str) -> Result<u64, String> {
    let mut h: u64 = 0xcbf29ce484222325;
    let rows: Vec<_> = lib
        .list(None)
        .map_err(|e| e.to_string())?
        .into_iter()
        .filter(|i| i.key.demo_id == demo)
        .collect();
    if rows.is_empty() {
        return Err(format!("{demo} is not in the index"));
    }
    for info in &rows {
        fnv(&mut h, format!("{info:?}").as_bytes());
        let s = lib
            .get(demo, info.key.index)
            .map_err(|e| format!("{demo}/{}: {e}", info.key.index))?;
        fnv(&mut h, format!("{s:?}").as_bytes());
    }
    for bag in lib.bags_of(demo).map_err(|e| e.to_string())? {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&bag)
            .map_err(|e| format!("{}: {e}", bag.display()))?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<_, _>>()
            .map_err(|e| e.to_string())?;
        files.sort();
        for f in files {
            fnv(&mut h, f.file_name().unwrap_or_default().as_encoded_bytes());
            fnv(
                &mut h,
                &std::fs::read(&f).map_err(|e| format!("{}: {e}", f.display()))?,
            );
        }
    }
    Ok(h)
}

/// Checks the library against `must` (demo → fingerprint). Returns the demonstrations stored
/// that `must` does not hold yet.
fn verify(path: &Path, must: &BTreeMap<String, u64>) -> Result<Vec<String>, String> {
    let lib = Library::open_existing(path).map_err(|e| e.to_string())?;
    let ok = lib.integrity_check().map_err(|e| e.to_string())?;
    if ok != "ok" {
        return Err(format!("integrity check: {ok}"));
    }
    for (demo, want) in must {
        let got = fingerprint(&lib, demo)?;
        if got != *want {
            return Err(format!("{demo} changed"));
        }
    }
    let mut demos: Vec<String> = lib
        .list(None)
        .map_err(|e| e.to_string())?
        .into_iter()
        .map(|i| i.key.demo_id)
        .collect();
    demos.dedup();
    let mut bags = 0;
    for d in &demos {
        bags += lib.bags_of(d).map_err(|e| e.to_string())?.len();
    }
    let on_disk = std::fs::read_dir(lib.bags_dir())
        .map_err(|e| e.to_string())?
        .count();
    if on_disk != bags {
        return Err(format!(
            "{on_disk} bag directories for {bags} stored recordings"
        ));
    }
    Ok(demos
        .into_iter()
        .filter(|d| !must.contains_key(d))
        .collect())
}

fn record(command: u8, task: &str) -> RecordDemoRequest {
    RecordDemoRequest {
        command,
        task: task.into(),
        is_done: true,
        is_recovery: false,
        note: "crash bench".into(),
    }
}

/// Where the kills landed and what was stored, so far.
fn tally(
    killed: usize,
    landed: &[usize; 4],
    stored: usize,
    unreported: usize,
    t0: Instant,
) -> String {
    format!(
        "{killed} recordings killed (before LOOK's reply {}, recording {}, during STOP {}, after STOP {}); {stored} demonstrations stored ({unreported} committed but killed before the reply); 0 lost, changed or half-present; {:.0} s",
        landed[0],
        landed[1],
        landed[2],
        landed[3],
        t0.elapsed().as_secs_f64()
    )
}

struct Args {
    recordings: usize,
    seed: u64,
    dir: PathBuf,
    bin_dir: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        recordings: 1000,
        seed: 1,
        dir: std::env::temp_dir().join(format!("lfd_crash_bench_{}", std::process::id())),
        bin_dir: PathBuf::from("target/release"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || {
            it.next()
                .ok_or_else(|| format!("{k} needs a value\n{USAGE}"))
        };
        match k.as_str() {
            "--recordings" => {
                a.recordings = v()?.parse().map_err(|e| format!("--recordings: {e}"))?
            }
            "--seed" => a.seed = v()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--dir" => a.dir = PathBuf::from(v()?),
            "--bin-dir" => a.bin_dir = PathBuf::from(v()?),
            "-h" | "--help" => return Err(USAGE.into()),
            _ => return Err(format!("unknown argument {k}\n{USAGE}")),
        }
    }
    Ok(a)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    if let Err(e) = rt.block_on(run(args)) {
        eprintln!("crash_bench: FAILED: {e}");
        std::process::exit(1);
    }
}

async fn run(args: Args) -> Result<(), String> {
    let bin = |name: &str| -> Result<PathBuf, String> {
        let p = args.bin_dir.join(name);
        p.is_file().then_some(p.clone()).ok_or_else(|| {
            format!(
                "{} is not built: cargo build --release -p lfd_demo_library -p lfd_perception --bins",
                p.display()
            )
        })
    };
    let (perception_bin, library_bin) = (bin("perception_node")?, bin("demo_library_node")?);
    std::fs::create_dir_all(&args.dir).map_err(|e| e.to_string())?;
    let lib_path = args.dir.join("demos.db");
    let domain = testing::domain_id().map_err(|e| e.to_string())?;
    let spawn = |b: &Path, extra: &[String]| {
        testing::spawn_node(b, domain, extra).map_err(|e| format!("{}: {e}", b.display()))
    };
    let _perception = spawn(&perception_bin, &[])?;
    let library_args = ["-p".to_string(), format!("library:={}", lib_path.display())];
    let mut node = spawn(&library_bin, &library_args)?;
    let mut ros = testing::test_node("crash_bench_robot", domain).map_err(|e| e.to_string())?;

    // The head camera, 320 x 240 at 20 Hz, and its latched pose.
    let frame = render_frame(&SceneSpec {
        width: 320,
        height: 240,
        focal: 262.5,
        ..SceneSpec::default()
    });
    let tf_static = ros
        .publisher::<TFMessage>("/tf_static", &qos::tf_static())
        .map_err(|e| e.to_string())?;
    let cam_pose = lfd_ros::convert::iso_to_transform(&frame.base_from_camera);
    tf_static
        .async_publish(TFMessage {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp: Time::from_nanos(1),
                    frame_id: "base_footprint".into(),
                },
                child_frame_id: "head_mount_kinect_rgb_optical_frame".into(),
                transform: cam_pose,
            }],
        })
        .await
        .map_err(|e| format!("{e:?}"))?;
    let cam_pub = ros
        .publisher::<PointCloud2>(
            "/head_mount_kinect/depth_registered/points",
            &qos::sensor_data(),
        )
        .map_err(|e| e.to_string())?;
    let cloud = Arc::new(Mutex::new(frame.cloud.clone()));
    let camera = tokio::spawn(async move {
        loop {
            let m = cloud.lock().map(|c| c.clone()).unwrap_or_default();
            let _ = cam_pub.async_publish(m).await;
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    // The robot: joint states and TF at 100 Hz, forever, its right gripper closing and
    // opening every 0.6 s (a demonstrator's grasps), stamped by its own clock.
    let js_pub = ros
        .publisher::<JointState>("/joint_states", &qos::recording())
        .map_err(|e| e.to_string())?;
    let tf_pub = ros
        .publisher::<TFMessage>("/tf", &qos::recording())
        .map_err(|e| e.to_string())?;
    let robot = tokio::spawn(async move {
        let cycle = scripted_samples(60, 1, 0);
        let mut tick = tokio::time::interval(Duration::from_millis(10));
        for j in 0u64.. {
            tick.tick().await;
            let s = &cycle[(j % 60) as usize];
            let stamp = Time::from_nanos(1_000_000_000_000 + j as i64 * 10_000_000);
            let tfs = ["r_gripper_tool_frame", "l_gripper_tool_frame"]
                .iter()
                .zip(&s.tool_poses)
                .filter_map(|(f, p)| p.map(|p| tool_transform("base_footprint", f, &p, stamp)))
                .collect();
            let _ = tf_pub.async_publish(TFMessage { transforms: tfs }).await;
            let _ = js_pub
                .async_publish(JointState {
                    header: Header {
                        stamp,
                        frame_id: String::new(),
                    },
                    name: s.names.clone(),
                    position: s.positions.clone(),
                    velocity: vec![],
                    effort: vec![],
                })
                .await;
        }
    });
    let rec = ros
        .client::<RecordDemo>("/demo_library/record")
        .map_err(|e| e.to_string())?;
    let list = ros
        .client::<ListDemos>("/demo_library/list")
        .map_err(|e| e.to_string())?;

    let mut rng = Rng::seed_from_u64(args.seed);
    let mut must: BTreeMap<String, u64> = BTreeMap::new();
    let mut segments_stored = 0usize;
    // An unkilled recording's duration, and when its STOP was sent and answered.
    let mut unkilled: Option<(f64, f64, f64)> = None;
    // Where each kill landed: before the LOOK reply, between LOOK and STOP, while STOP was
    // being served, after STOP's reply.
    let mut landed = [0usize; 4];
    let mut committed_unreported = 0;
    let t_start = Instant::now();
    // Recording 0 is not killed: it measures how long one takes. Then `recordings` killed.
    let total = args.recordings + 1;
    for k in 0..=total {
        // The node serves: every stored segment is listed (the first call also waits for
        // discovery after a restart).
        let l = call_resending(
            &list,
            ListDemosRequest {
                task: String::new(),
            },
            Duration::from_secs(30),
            Duration::from_millis(250),
        )
        .await
        .map_err(|e| format!("recording {k}: the restarted node does not answer list: {e}"))?;
        if !l.success || l.segments.len() != segments_stored {
            return Err(format!(
                "recording {k}: list after restart: {} ({} segments, {segments_stored} stored)",
                l.message,
                l.segments.len()
            ));
        }
        if k == total {
            break;
        }
        // Every other kill aims at STOP (the commit); the rest at any moment.
        let kill_after = unkilled.map(|(d, stop_sent, stop_done)| {
            if k % 2 == 0 {
                stop_sent + (stop_done - stop_sent) * rng.uniform()
            } else {
                d * 1.2 * rng.uniform()
            }
        });
        let pid = node.id().ok_or("the node has no process id")?;
        let killer = kill_after.map(|s| {
            tokio::spawn(async move {
                tokio::time::sleep(Duration::from_secs_f64(s)).await;
                let _ = std::process::Command::new("kill")
                    .args(["-9", &pid.to_string()])
                    .status();
            })
        });
        let began = Instant::now();
        // When the LOOK reply came, STOP was sent, and its reply came (seconds from `began`).
        let mut at = [f64::INFINITY; 3];
        let timeout = Duration::from_secs(if killer.is_some() { 3 } else { 30 });
        let resend = Duration::from_secs(1);
        let recording = async {
            let r = call_resending(
                &rec,
                record(RecordDemoRequest::LOOK, "crash"),
                timeout,
                resend,
            )
            .await
            .map_err(|e| e.to_string())?;
            if !r.success {
                return Err(format!("LOOK: {}", r.message));
            }
            at[0] = began.elapsed().as_secs_f64();
            let r = call_resending(&rec, record(RecordDemoRequest::START, ""), timeout, resend)
                .await
                .map_err(|e| e.to_string())?;
            if !r.success {
                return Err(format!("START: {}", r.message));
            }
            // The demonstration: 0.4 s of the robot's motion.
            tokio::time::sleep(Duration::from_millis(400)).await;
            at[1] = began.elapsed().as_secs_f64();
            let r = call_resending(&rec, record(RecordDemoRequest::STOP, ""), timeout, resend)
                .await
                .map_err(|e| e.to_string())?;
            at[2] = began.elapsed().as_secs_f64();
            Ok::<_, String>(r)
        };
        let killed = async {
            match &killer {
                // A reply sent just before the kill still arrives: wait 0.3 s for it.
                Some(_) => {
                    tokio::time::sleep(Duration::from_secs_f64(kill_after.unwrap_or(0.0) + 0.3))
                        .await
                }
                None => std::future::pending().await,
            }
        };
        let stop_ok: Result<RecordDemoResponse, String> = tokio::select! {
            r = recording => r,
            _ = killed => Err("killed".into()),
        };
        let took = began.elapsed().as_secs_f64();
        let Some(killer) = killer else {
            // The unkilled recording.
            let r = stop_ok.map_err(|e| format!("the unkilled recording failed: {e}"))?;
            if !r.success {
                return Err(format!("the unkilled recording: {}", r.message));
            }
            let lib = Library::open_existing(&lib_path).map_err(|e| e.to_string())?;
            must.insert(r.demo_id.clone(), fingerprint(&lib, &r.demo_id)?);
            segments_stored += r.segments_recorded as usize;
            unkilled = Some((took, at[1], at[2]));
            println!(
                "one recording takes {took:.2} s, its STOP {:.3} s; kills are drawn from 0 to {:.2} s, and every other one within STOP",
                at[2] - at[1],
                took * 1.2
            );
            continue;
        };
        killer.await.map_err(|e| e.to_string())?;
        node.wait().map_err(|e| e.to_string())?;
        let kill_at = kill_after.unwrap_or(0.0);
        landed[at.iter().take_while(|t| **t <= kill_at).count()] += 1;
        // What the node said it stored, read before the check (its reply may have come just
        // before the kill).
        let reported = match &stop_ok {
            Ok(r) if r.success => Some(r.demo_id.clone()),
            _ => None,
        };
        let new = verify(&lib_path, &must).map_err(|e| format!("recording {k}: {e}"))?;
        match (&reported, new.as_slice()) {
            (Some(d), [n]) if d == n => {}
            (None, []) => {}
            (None, [n]) => {
                committed_unreported += 1;
                let _ = n;
            }
            _ => {
                return Err(format!(
                    "recording {k}: STOP reported {reported:?}, the library has new {new:?}"
                ))
            }
        }
        if let Some(n) = new.first() {
            let lib = Library::open_existing(&lib_path).map_err(|e| e.to_string())?;
            must.insert(n.clone(), fingerprint(&lib, n)?);
            segments_stored += lib
                .list(None)
                .map_err(|e| e.to_string())?
                .iter()
                .filter(|i| i.key.demo_id == *n)
                .count();
        }
        if k % 50 == 0 {
            println!(
                "{}",
                tally(k, &landed, must.len(), committed_unreported, t_start)
            );
        }
        node = spawn(&library_bin, &library_args)?;
    }
    camera.abort();
    robot.abort();
    println!(
        "PASSED: {} (after one not killed); the node restarted and served every time",
        tally(
            args.recordings,
            &landed,
            must.len(),
            committed_unreported,
            t_start
        )
    );
    drop(node);
    Ok(())
}

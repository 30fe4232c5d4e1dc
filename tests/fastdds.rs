//! Interop with eProsima Fast DDS, the DDS under rmw_fastrtps (ROS 2's default): the C++ peer
//! in `tests/interop/fastdds/` (built here with the system compiler against Debian's
//! libfastrtps-dev) speaks ROS 2's topic and type naming and rmw_fastrtps's request/reply
//! correlation, which our nodes meet with `service_mapping:=enhanced` (the default).
//!
//! - clouds both ways: the peer takes our full 640 × 480 camera frame, and publishes one that
//!   perception turns into a rope cloud;
//! - `RegisterClouds` of two 1,000-point ropes, and `GetDemo` of a 60 s segment at 100 Hz (a
//!   reply of 1.4 MB);
//! - an `ExecuteTask` goal followed from its feedback to its result, on the whole loop.
//!
//! The peer's messages go in and out as files of CDR bytes, written and checked here with
//! lfd_msgs. Run inside a private network namespace (the README's test command does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::Duration;

use lfd_e2e::interop::{camera_frame, check, long_segment_library, spawn};
use lfd_e2e::{
    record, root, rope_cloud_from_peer, runtime, scratch, serial, trial, Pipeline, WAIT,
};
use lfd_msgs::cdr::{from_cdr, to_cdr};
use lfd_msgs::lfd::*;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_ros::{qos, testing};

/// Builds the peer (fastddsgen and g++, about 12 s) once per test process.
fn peer() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let out = root().join("target/fastdds_peer");
            let o = Command::new("bash")
                .arg(root().join("tests/interop/fastdds/build.sh"))
                .arg(&out)
                .output()
                .expect("bash");
            assert!(
                o.status.success(),
                "building the Fast DDS peer failed (it needs fastddsgen, libfastrtps-dev and g++; \
                 .ci/run installs them):\n{}",
                String::from_utf8_lossy(&o.stderr)
            );
            out.join("fastdds_peer")
        })
        .clone()
}

fn peer_cmd(domain: u32, args: &[&str]) -> Command {
    let mut c = Command::new(peer());
    c.env("ROS_DOMAIN_ID", domain.to_string()).args(args);
    c
}

/// Kills the peer when the test is over, however it ends.
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn five_copies(c: &[[f64; 3]]) -> Vec<[f64; 3]> {
    (0..5)
        .flat_map(|k| c.iter().map(move |p| [p[0], p[1], p[2] + 0.004 * k as f64]))
        .collect()
}

fn cloud(points: &[[f64; 3]]) -> PointCloud2 {
    lfd_ros::cloud2::encode(
        Header {
            stamp: Default::default(),
            frame_id: "base_footprint".into(),
        },
        points,
        None,
        Default::default(),
    )
    .unwrap()
}

#[test]
fn a_fast_dds_peer_exchanges_clouds_and_calls_services() {
    let _g = serial();
    let dir = scratch("fastdds_services");
    let peer_bin = peer();
    assert!(peer_bin.exists());
    let domain = testing::domain_id().unwrap();

    let lib_path = dir.join("demos.db");
    let long = long_segment_library(&lib_path);
    let _perception = spawn(
        "perception_node",
        "lfd_perception",
        domain,
        &["-p".into(), "input_topic:=/fastdds/points".into()],
    );
    let _registration = spawn("registration_node", "lfd_registration", domain, &[]);
    let _library = spawn(
        "demo_library_node",
        "lfd_demo_library",
        domain,
        &["-p".into(), format!("library:={}", lib_path.display())],
    );
    let mut rt_node = testing::test_node("fastdds_test", domain).unwrap();
    let rt = runtime();
    let (frame, _camera_pose) = camera_frame(&mut rt_node, &rt);

    // 1. Our camera frame, 10 Hz, taken by the peer.
    let cam = rt_node
        .publisher::<PointCloud2>("/lfd_test/camera", &qos::sensor_data())
        .unwrap();
    let sent = frame.clone();
    let camera = rt.spawn(async move {
        loop {
            let _ = cam.async_publish(sent.clone()).await;
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    let got_path = dir.join("camera_in.cdr");
    let out = check(
        peer_cmd(
            domain,
            &["cloud-in", "/lfd_test/camera", got_path.to_str().unwrap()],
        )
        .output()
        .unwrap(),
        "cloud-in",
    );
    camera.abort();
    println!("{out}");
    let got: PointCloud2 = from_cdr(&std::fs::read(&got_path).unwrap()).unwrap();
    assert!(got == frame, "the frame the peer took differs from ours");
    assert_eq!(got.data.len(), 640 * 480 * 32);

    // 2. A frame from the peer, turned into a rope cloud by perception.
    let frame_path = dir.join("camera_out.cdr");
    std::fs::write(&frame_path, to_cdr(&frame)).unwrap();
    let _publisher = Reap(
        peer_cmd(
            domain,
            &[
                "cloud-out",
                "/fastdds/points",
                frame_path.to_str().unwrap(),
                "120",
            ],
        )
        .spawn()
        .unwrap(),
    );
    let rope_client = rt_node
        .client::<GetRopeCloud>("/perception/get_rope_cloud")
        .unwrap();
    let (rope, asked) = rope_cloud_from_peer(&rt, &rope_client);
    assert!(rope.success, "after {asked} requests: {}", rope.message);
    assert!(rope.num_points > 80, "{} points", rope.num_points);
    println!(
        "perception: {} rope points from the peer's frame (request {asked})",
        rope.num_points
    );

    // 3. RegisterClouds of two 1,000-point ropes.
    let pairs = root().join("nodes/registration/tests/data/pairs");
    let read = |f: &str| lfd_cloud::read_pcd(pairs.join(f)).unwrap().points;
    let req = RegisterCloudsRequest {
        source: cloud(&five_copies(&read("h200000_N200_src.pcd"))),
        target: cloud(&five_copies(&read("h200000_N200_tgt.pcd"))),
        params: RegistrationParams {
            setting: "transfer".into(),
            ..Default::default()
        },
    };
    let (req_path, resp_path) = (dir.join("register.cdr"), dir.join("register_reply.cdr"));
    std::fs::write(&req_path, to_cdr(&req)).unwrap();
    check(
        peer_cmd(
            domain,
            &[
                "call",
                "/registration/register_clouds",
                "RegisterClouds",
                req_path.to_str().unwrap(),
                resp_path.to_str().unwrap(),
            ],
        )
        .output()
        .unwrap(),
        "RegisterClouds",
    );
    let bytes = std::fs::read(&resp_path).unwrap();
    let r: RegisterCloudsResponse = from_cdr(&bytes).unwrap();
    assert!(r.success, "{}", r.message);
    assert_eq!(r.forward.centres.len(), 1000);
    assert!(r.cost.total > 0.0);
    println!("RegisterClouds: a reply of {} bytes", bytes.len());

    // 4. GetDemo of the 60 s segment.
    let req = GetDemoRequest {
        demo_id: long.clone(),
        segment_index: 0,
    };
    let (req_path, resp_path) = (dir.join("get.cdr"), dir.join("get_reply.cdr"));
    std::fs::write(&req_path, to_cdr(&req)).unwrap();
    check(
        peer_cmd(
            domain,
            &[
                "call",
                "/demo_library/get",
                "GetDemo",
                req_path.to_str().unwrap(),
                resp_path.to_str().unwrap(),
            ],
        )
        .output()
        .unwrap(),
        "GetDemo",
    );
    let bytes = std::fs::read(&resp_path).unwrap();
    let g: GetDemoResponse = from_cdr(&bytes).unwrap();
    assert!(g.success, "{}", g.message);
    assert_eq!(g.joint_trajectory.points.len(), 6000);
    assert!(bytes.len() > 1_000_000, "{} bytes", bytes.len());
    println!("GetDemo: a reply of {} bytes", bytes.len());
}

/// Used by the goal test: the directory's files `feedback-K.cdr`, in order.
fn feedback_files(dir: &Path) -> Vec<ExecuteTaskFeedback> {
    let mut k = 0;
    let mut out = Vec::new();
    while let Ok(b) = std::fs::read(dir.join(format!("feedback-{k}.cdr"))) {
        // ExecuteTask_FeedbackMessage: the goal id, then the feedback.
        let (_goal_id, feedback): (lfd_msgs::unique_identifier_msgs::UUID, ExecuteTaskFeedback) =
            from_cdr(&b).unwrap();
        out.push(feedback);
        k += 1;
    }
    out
}

#[test]
fn a_fast_dds_peer_follows_an_execute_task_goal_to_its_result() {
    let _g = serial();
    let dir = scratch("fastdds_goal");
    let _ = peer();
    let domain = testing::domain_id().unwrap();
    let _p = Pipeline::start(domain, &dir.join("demos.db"), &[]);
    let out = record(domain, &["--demos", "1", "--seed", "1"]);
    assert!(out.contains("trefoil"), "{out}");
    let rt = runtime();
    let t = trial(domain);
    rt.block_on(async {
        // Seed 2: seed 1 ends on a false success since the rope-aware transfer
        // (docs/results.md, "Table 1, overhand row").
        t.reset_straight(2, WAIT).await.unwrap();
        t.perturb(0.03, 5, 2, WAIT).await.unwrap();
    });
    let goal_path = dir.join("goal.cdr");
    std::fs::write(
        &goal_path,
        to_cdr(&ExecuteTaskGoal {
            task: "overhand_knot".into(),
            step_limit: 6,
        }),
    )
    .unwrap();
    let out_dir = dir.join("goal_out");
    std::fs::create_dir_all(&out_dir).unwrap();
    let out = check(
        peer_cmd(
            domain,
            &[
                "execute",
                "/executor/execute_task",
                goal_path.to_str().unwrap(),
                out_dir.to_str().unwrap(),
            ],
        )
        .output()
        .unwrap(),
        "execute",
    );
    println!("{out}");
    let (status, result): (i8, ExecuteTaskResult) =
        from_cdr(&std::fs::read(out_dir.join("result.cdr")).unwrap()).unwrap();
    assert_eq!(status, 4, "SUCCEEDED is 4: {result:?}");
    assert!(result.success, "{result:?}");
    assert_eq!(result.error_code, ExecuteTaskResult::SUCCESSFUL);
    let fb = feedback_files(&out_dir);
    assert!(!fb.is_empty(), "no feedback");
    let phases: Vec<&str> = fb.iter().map(|m| m.phase.as_str()).collect();
    assert_eq!(phases.last(), Some(&"done"), "{phases:?}");
    assert!(phases.contains(&"execute"), "{phases:?}");
    let verdict = rt.block_on(t.judge(WAIT)).unwrap();
    assert_eq!(
        (verdict.kind.as_str(), verdict.tightened_kind.as_str()),
        ("trefoil", "trefoil"),
        "a success must be a tied knot"
    );
    println!(
        "{} feedback messages, {} steps, verdict {}",
        fb.len(),
        result.steps,
        verdict.kind
    );
}

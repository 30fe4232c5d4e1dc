//! The demo_library node over real DDS, with a real perception node: this test process plays
//! the robot (`/joint_states`, `/tf`, the head camera) through a scripted motion with two
//! gripper closes, and records it through `~/record` as a demonstrator would. Then the
//! queries, bad input, the 148-demo lookup and an unreadable library file.
//! Runs inside the private network namespace of the README's test command.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{library148, read_bag_with_rosbags, temp_dir};
use lfd_demo_library::synth::{recording, scripted_samples, tool_transform};
use lfd_demo_library::Library;
use lfd_msgs::builtin_interfaces::Time;
use lfd_msgs::geometry_msgs::TransformStamped;
use lfd_msgs::lfd::*;
use lfd_msgs::sensor_msgs::{JointState, PointCloud2};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_perception::synth::{render_frame, SceneSpec};
use lfd_ros::call::{call, call_resending};
use lfd_ros::process::NodeProcess;
use lfd_ros::ros2_client::Client;
use lfd_ros::{qos, testing};

const T: Duration = Duration::from_secs(60);

fn spawn(bin: &str, domain: u32, extra: &[String]) -> NodeProcess {
    testing::spawn_node(Path::new(bin), domain, extra).unwrap()
}

fn time(ns: i64) -> Time {
    Time::from_nanos(ns)
}

fn record(cmd: u8, task: &str, is_done: bool) -> RecordDemoRequest {
    RecordDemoRequest {
        command: cmd,
        task: task.into(),
        is_done,
        is_recovery: false,
        note: "dds test".into(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn record_a_demonstration_over_dds() {
    let domain = lfd_ros::testing::domain_id().unwrap();
    let dir = temp_dir("dds_record");
    let lib_path = dir.join("demos.db");
    let perception_bin =
        lfd_ros::process::sibling_binary("perception_node", "lfd_perception").unwrap();
    let _perception = spawn(perception_bin.to_str().unwrap(), domain, &[]);
    // look_timeout above its default (5 s): on two loaded cores a 640 x 480 camera frame
    // (best effort, 10 MB) can miss the look after a release, and in this scripted motion the
    // next grasp follows 50 ms later, leaving no time to look again.
    let _library = spawn(
        env!("CARGO_BIN_EXE_demo_library_node"),
        domain,
        &[
            "-p".into(),
            format!("library:={}", lib_path.display()),
            "-p".into(),
            "look_timeout:=20.0".into(),
        ],
    );
    let mut rt = testing::test_node("demo_test_robot", domain).unwrap();

    // The head camera: latched pose, frames every 50 ms.
    let frame = render_frame(&SceneSpec::default());
    let tf_static = rt
        .publisher::<TFMessage>("/tf_static", &qos::tf_static())
        .unwrap();
    let cam_pose = lfd_ros::convert::iso_to_transform(&frame.base_from_camera);
    tf_static
        .async_publish(TFMessage {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp: time(1),
                    frame_id: "base_footprint".into(),
                },
                child_frame_id: "head_mount_kinect_rgb_optical_frame".into(),
                transform: cam_pose,
            }],
        })
        .await
        .unwrap();
    let current: Arc<Mutex<PointCloud2>> = Arc::new(Mutex::new(frame.cloud.clone()));
    let cam_pub = rt
        .publisher::<PointCloud2>(
            "/head_mount_kinect/depth_registered/points",
            &qos::sensor_data(),
        )
        .unwrap();
    let cur = current.clone();
    let camera = tokio::spawn(async move {
        loop {
            let m = cur.lock().unwrap().clone();
            let _ = cam_pub.async_publish(m).await;
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });

    let rec: Client<RecordDemoRequest, RecordDemoResponse> =
        rt.client::<RecordDemo>("/demo_library/record").unwrap();
    let list: Client<ListDemosRequest, ListDemosResponse> =
        rt.client::<ListDemos>("/demo_library/list").unwrap();
    let get: Client<GetDemoRequest, GetDemoResponse> =
        rt.client::<GetDemo>("/demo_library/get").unwrap();
    let delete: Client<DeleteDemoRequest, DeleteDemoResponse> =
        rt.client::<DeleteDemo>("/demo_library/delete").unwrap();

    // CANCEL with nothing recorded is harmless: it also shows that replies get through.
    let r = call_resending(
        &rec,
        record(RecordDemoRequest::CANCEL, "", false),
        T,
        Duration::from_secs(2),
    )
    .await
    .unwrap();
    assert!(!r.success);
    assert_eq!(r.message, "CANCEL: nothing is being recorded");
    let r = call(&rec, record(RecordDemoRequest::STOP, "", false), T)
        .await
        .unwrap();
    assert_eq!(
        (r.success, r.message.as_str()),
        (false, "STOP without START: nothing is being recorded")
    );
    let r = call(&rec, record(RecordDemoRequest::START, "", false), T)
        .await
        .unwrap();
    assert_eq!(
        (r.success, r.message.as_str()),
        (false, "START without LOOK: capture the scene first")
    );

    // LOOK with no rope in view.
    *current.lock().unwrap() = render_frame(&SceneSpec {
        ropes: vec![],
        ..SceneSpec::default()
    })
    .cloud;
    let mut msg = String::new();
    for _ in 0..10 {
        let r = call(
            &rec,
            record(RecordDemoRequest::LOOK, "overhand_knot", false),
            T,
        )
        .await
        .unwrap();
        if !r.success && r.message.contains("no rope in view") {
            msg = r.message;
            break;
        }
        assert!(
            !r.success || r.message.starts_with("looked"),
            "{}",
            r.message
        );
        if r.success {
            call(&rec, record(RecordDemoRequest::CANCEL, "", false), T)
                .await
                .unwrap();
        }
    }
    assert!(
        msg.starts_with("LOOK: perception: no rope in view"),
        "{msg}"
    );
    *current.lock().unwrap() = frame.cloud.clone();

    // look / start / (motion) / stop. (A no-rope frame still in flight can answer the first
    // LOOK after the swap; the demonstrator looks again.)
    let mut r = RecordDemoResponse::default();
    for _ in 0..10 {
        r = call(
            &rec,
            record(RecordDemoRequest::LOOK, "overhand_knot", false),
            T,
        )
        .await
        .unwrap();
        if r.success {
            break;
        }
    }
    assert!(r.success, "{}", r.message);
    let demo = r.demo_id.clone();
    assert!(demo.starts_with("demo-0000"), "{demo}");
    let r = call(&rec, record(RecordDemoRequest::START, "", false), T)
        .await
        .unwrap();
    assert!(r.success, "{}", r.message);
    let r = call(&rec, record(RecordDemoRequest::START, "", false), T)
        .await
        .unwrap();
    assert_eq!(
        (r.success, r.message.as_str()),
        (false, "START while already recording (START twice?)")
    );

    // Publishers that can wait for the node's acknowledgment: STOP is sent only once every
    // scripted sample is in the node's reader (reliable delivery repairs losses under load,
    // but a repair may come after a STOP sent right after the burst).
    let js_pub =
        testing::AckedPublisher::<JointState>::new(&mut rt, "/joint_states", &qos::recording())
            .unwrap();
    let tf_pub =
        testing::AckedPublisher::<TFMessage>::new(&mut rt, "/tf", &qos::recording()).unwrap();
    // Publish only once every reader has matched (volatile topics drop what is sent before):
    // on /joint_states the library's; on /tf the library's recorder and TF listener and
    // perception's TF listener.
    tokio::time::timeout(T, js_pub.wait_for_subscriptions(1))
        .await
        .unwrap();
    tokio::time::timeout(T, tf_pub.wait_for_subscriptions(3))
        .await
        .unwrap();
    let t0 = 2_000_000_000_000i64;
    let samples = scripted_samples(300, 2, t0);
    let last_positions = samples[299].positions.clone();
    for s in &samples {
        let stamp = time(s.stamp_ns);
        tf_pub
            .publish(TFMessage {
                transforms: vec![
                    tool_transform(
                        "base_footprint",
                        "r_gripper_tool_frame",
                        &s.tool_poses[0].unwrap(),
                        stamp,
                    ),
                    tool_transform(
                        "base_footprint",
                        "l_gripper_tool_frame",
                        &s.tool_poses[1].unwrap(),
                        stamp,
                    ),
                ],
            })
            .await
            .unwrap();
        js_pub
            .publish(JointState {
                header: Header {
                    stamp,
                    frame_id: String::new(),
                },
                name: s.names.clone(),
                position: s.positions.clone(),
                velocity: vec![],
                effort: vec![],
            })
            .await
            .unwrap();
        // A robot publishes at its rate; 1 ms apart keeps the burst within the reader's history.
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    tokio::time::timeout(T, tf_pub.wait_for_acknowledgments())
        .await
        .unwrap()
        .unwrap();
    tokio::time::timeout(T, js_pub.wait_for_acknowledgments())
        .await
        .unwrap()
        .unwrap();
    // The demonstrator holds still and says STOP whenever: a few more samples of the last
    // pose may come in before it.
    let last = samples.last().unwrap().clone();
    let holding = Arc::new(std::sync::atomic::AtomicBool::new(true));
    let hold = {
        let holding = holding.clone();
        let (js_pub, tf_pub) = (js_pub, tf_pub);
        tokio::spawn(async move {
            let mut k = 1;
            while holding.load(std::sync::atomic::Ordering::SeqCst) {
                let stamp = time(last.stamp_ns + k * 20_000_000);
                let _ = tf_pub
                    .publish(TFMessage {
                        transforms: vec![
                            tool_transform(
                                "base_footprint",
                                "r_gripper_tool_frame",
                                &last.tool_poses[0].unwrap(),
                                stamp,
                            ),
                            tool_transform(
                                "base_footprint",
                                "l_gripper_tool_frame",
                                &last.tool_poses[1].unwrap(),
                                stamp,
                            ),
                        ],
                    })
                    .await;
                let _ = js_pub
                    .publish(JointState {
                        header: Header {
                            stamp,
                            frame_id: String::new(),
                        },
                        name: last.names.clone(),
                        position: last.positions.clone(),
                        velocity: vec![],
                        effort: vec![],
                    })
                    .await;
                k += 1;
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        })
    };
    let r = call(&rec, record(RecordDemoRequest::STOP, "", true), T)
        .await
        .unwrap();
    holding.store(false, std::sync::atomic::Ordering::SeqCst);
    hold.await.unwrap();
    assert!(r.success, "{}", r.message);
    assert_eq!(r.segments_recorded, 2, "{}", r.message);
    assert!(
        r.message
            .starts_with(&format!("stored 2 segment(s) of {demo} (101 + ")),
        "{}",
        r.message
    );

    // Queries.
    let l = call(
        &list,
        ListDemosRequest {
            task: String::new(),
        },
        T,
    )
    .await
    .unwrap();
    assert!(l.success);
    assert_eq!(l.segments.len(), 2);
    assert!(l.segments[1].is_done && !l.segments[0].is_done);
    assert_eq!(l.segments[0].arms_used, vec!["right".to_string()]);
    let g = call(
        &get,
        GetDemoRequest {
            demo_id: demo.clone(),
            segment_index: 1,
        },
        T,
    )
    .await
    .unwrap();
    assert!(g.success, "{}", g.message);
    let n2 = g.joint_trajectory.points.len();
    assert!(
        n2 >= 199,
        "the second segment has the scripted samples 101..=299 ({n2})"
    );
    for (k, p) in g.joint_trajectory.points.iter().enumerate() {
        let want = if k < 199 {
            &samples[101 + k].positions
        } else {
            &last_positions
        };
        assert_eq!(&p.positions, want, "sample {k} of segment 1");
    }
    assert_eq!(g.stamps[0], time(samples[101].stamp_ns));
    assert_eq!(
        g.tool_frames,
        vec![
            "r_gripper_tool_frame".to_string(),
            "l_gripper_tool_frame".to_string()
        ]
    );
    assert_eq!(g.gripper_values.len(), n2 * 2);
    assert_eq!(
        &g.gripper_values[2 * 99..2 * 99 + 2],
        &[0.01, 0.08],
        "sample 200 has the right gripper closed"
    );
    for (k, p) in g.tool_poses[0].poses.iter().enumerate() {
        let want = samples[(101 + k).min(299)].tool_poses[0].unwrap();
        let d = ((p.position.x - want[0]).powi(2)
            + (p.position.y - want[1]).powi(2)
            + (p.position.z - want[2]).powi(2))
        .sqrt();
        assert!(d < 1e-9, "pose {k} off by {d}");
    }
    let look = lfd_ros::cloud2::decode(&g.look_cloud).unwrap().points;
    assert!(
        look.len() > 80,
        "the look after the release is a rope cloud"
    );
    let g = call(
        &get,
        GetDemoRequest {
            demo_id: "demo-999999".into(),
            segment_index: 0,
        },
        T,
    )
    .await
    .unwrap();
    assert_eq!(
        (g.success, g.message.as_str()),
        (false, "no demonstration 'demo-999999' in the library")
    );
    let d = call(
        &delete,
        DeleteDemoRequest {
            demo_id: "nope".into(),
        },
        T,
    )
    .await
    .unwrap();
    assert_eq!(
        (d.success, d.message.as_str()),
        (false, "no demonstration 'nope' in the library")
    );

    // The raw recording, read back by rosbags.
    let lib = Library::open_existing(&lib_path).unwrap();
    let bags = lib.bags_of(&demo).unwrap();
    assert_eq!(bags.len(), 1);
    let bag = read_bag_with_rosbags(&bags[0]);
    assert_eq!(
        bag["topics"]["/joint_states"][0],
        "sensor_msgs/msg/JointState"
    );
    assert_eq!(bag["topics"]["/joint_states"][1], 300 + (n2 as u64 - 199));
    assert!(bag["topics"]["/tf"][1].as_u64().unwrap() >= 300);
    assert!(bag["topics"]["/lfd/look/rope_cloud"][1].as_u64().unwrap() >= 2);
    assert_eq!(bag["topics"]["/lfd/look/camera_points"][1], 1);
    assert_eq!(bag["topics"]["/tf_static"][0], "tf2_msgs/msg/TFMessage");
    assert_eq!(
        bag["topics"]["/tf_static"][1], 1,
        "the camera's static transform"
    );
    assert_eq!(bag["first_joint_state"]["position"][4], 0.08);
    assert!(bag["first_rope_cloud_points"].as_u64().unwrap() > 80);
    let events: Vec<String> = serde_json::from_value(bag["events"].clone()).unwrap();
    assert_eq!(events.first().map(String::as_str), Some("start"));
    assert_eq!(events.last().map(String::as_str), Some("stop"));
    camera.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn find_nearest_over_dds_and_bad_scenes() {
    let domain = lfd_ros::testing::domain_id().unwrap();
    let (clouds, scene, want) = library148();
    let dir = temp_dir("dds_nearest");
    let lib_path = dir.join("demos.db");
    {
        let mut lib = Library::open(&lib_path).unwrap();
        for (i, c) in clouds.into_iter().enumerate() {
            let id = lib.next_demo_id().unwrap();
            let mut rec = recording(&id, "overhand_knot", 0, c, 3, i == 3);
            // The nearest one is a corrective segment: the ranking says so.
            rec.segments[0].info.is_recovery = i as u32 == want;
            lib.commit(&rec).unwrap();
        }
    }
    let garbage = dir.join("garbage.db");
    std::fs::write(
        &garbage,
        b"this is not a database, it is a note to self".repeat(100),
    )
    .unwrap();
    let _good = spawn(
        env!("CARGO_BIN_EXE_demo_library_node"),
        domain,
        &["-p".into(), format!("library:={}", lib_path.display())],
    );
    let _bad = spawn(
        env!("CARGO_BIN_EXE_demo_library_node"),
        domain,
        &[
            "-p".into(),
            format!("library:={}", garbage.display()),
            "-r".into(),
            "__node:=broken_library".into(),
        ],
    );
    let mut rt = testing::test_node("demo_test_client", domain).unwrap();
    let find: Client<FindNearestDemoRequest, FindNearestDemoResponse> = rt
        .client::<FindNearestDemo>("/demo_library/find_nearest")
        .unwrap();
    let cloud = |pts: &[[f64; 3]]| {
        lfd_ros::cloud2::encode(
            Header {
                stamp: time(0),
                frame_id: "base_footprint".into(),
            },
            pts,
            None,
            Default::default(),
        )
        .unwrap()
    };
    let req = FindNearestDemoRequest {
        scene: cloud(&scene),
        top_k: 3,
        task: String::new(),
    };
    let r = call_resending(
        &find,
        req,
        Duration::from_secs(120),
        Duration::from_secs(20),
    )
    .await
    .unwrap();
    assert!(r.success, "{}", r.message);
    assert_eq!(r.demo_ids.len(), 3);
    assert_eq!(
        r.demo_ids[0],
        format!("demo-{:06}", want + 1),
        "{}",
        r.message
    );
    assert!(r.costs[0] < r.costs[1]);
    assert_eq!(r.is_recovery, vec![true, false, false], "{}", r.message);
    assert_eq!(r.is_done.len(), 3);
    println!("find_nearest over 148 segments: {}", r.message);
    // Again: prepared segments are cached.
    let req = FindNearestDemoRequest {
        scene: cloud(&scene),
        top_k: 1,
        task: "overhand_knot".into(),
    };
    let r2 = call(&find, req, T).await.unwrap();
    assert_eq!(r2.demo_ids, vec![r.demo_ids[0].clone()]);
    assert!(r2.message.contains("(0 prepared now)"), "{}", r2.message);
    println!("find_nearest again: {}", r2.message);

    // Bad scenes: no points, only NaN points; the node keeps serving.
    let r = call(
        &find,
        FindNearestDemoRequest {
            scene: cloud(&[]),
            top_k: 1,
            task: String::new(),
        },
        T,
    )
    .await
    .unwrap();
    assert_eq!(
        (r.success, r.message.as_str()),
        (
            false,
            "scene: the cloud has no finite points (0 points, 0 NaN)"
        )
    );
    let r = call(
        &find,
        FindNearestDemoRequest {
            scene: cloud(&[[f64::NAN, 0.0, 0.0]; 5]),
            top_k: 1,
            task: String::new(),
        },
        T,
    )
    .await
    .unwrap();
    assert!(
        !r.success && r.message.contains("(5 points, 5 NaN)"),
        "{}",
        r.message
    );
    let mut half_nan = scene.clone();
    half_nan.push([f64::NAN; 3]);
    let r = call(
        &find,
        FindNearestDemoRequest {
            scene: cloud(&half_nan),
            top_k: 1,
            task: String::new(),
        },
        T,
    )
    .await
    .unwrap();
    assert!(r.success, "{}", r.message);
    assert!(
        r.message.ends_with("1 NaN scene points dropped"),
        "{}",
        r.message
    );

    // The node whose library file is unreadable answers every request with the reason.
    let list: Client<ListDemosRequest, ListDemosResponse> =
        rt.client::<ListDemos>("/broken_library/list").unwrap();
    let r = call_resending(
        &list,
        ListDemosRequest::default(),
        T,
        Duration::from_secs(2),
    )
    .await
    .unwrap();
    assert!(!r.success);
    assert!(
        r.message.starts_with(&format!(
            "cannot open the demo library {}",
            garbage.display()
        )),
        "{}",
        r.message
    );
    let r = call_resending(
        &list,
        ListDemosRequest::default(),
        T,
        Duration::from_secs(2),
    )
    .await
    .unwrap();
    assert!(!r.success, "still serving");
}

/// Replies a robot's library makes large, under the Enhanced and the Cyclone mappings:
/// `ListDemos` of 10,001 segments, and `GetDemo` of a 60 s segment recorded at 100 Hz (6,000
/// joint states).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn large_replies_over_dds() {
    const SEGMENTS: usize = 10_000;
    const STATES: usize = 6_000;
    let dir = temp_dir("dds_large");
    let lib_path = dir.join("demos.db");
    let (many, long) = {
        let mut lib = Library::open(&lib_path).unwrap();
        let many = lib.next_demo_id().unwrap();
        let clouds: Vec<Vec<[f64; 3]>> = (0..SEGMENTS)
            .map(|i| vec![[i as f64 * 1e-3, 0.0, 0.0]; 3])
            .collect();
        lib.commit(&lfd_demo_library::synth::multi_segment_recording(
            &many,
            "many_segments",
            &clouds,
            2,
        ))
        .unwrap();
        let long = lib.next_demo_id().unwrap();
        // The robot's rate: a joint state every 10 ms.
        lib.commit(&lfd_demo_library::synth::recording_at_rate(
            &long,
            "long_segment",
            STATES,
            10_000_000,
        ))
        .unwrap();
        (many, long)
    };
    for mapping in ["enhanced", "cyclone"] {
        let domain = lfd_ros::testing::domain_id().unwrap();
        let _library = spawn(
            env!("CARGO_BIN_EXE_demo_library_node"),
            domain,
            &[
                "-p".into(),
                format!("library:={}", lib_path.display()),
                "-p".into(),
                format!("service_mapping:={mapping}"),
            ],
        );
        let m = format!("service_mapping:={mapping}");
        let mut rt = testing::test_node_with("demo_large_client", domain, &["-p", &m]).unwrap();
        let list = rt.client::<ListDemos>("/demo_library/list").unwrap();
        let get = rt.client::<GetDemo>("/demo_library/get").unwrap();
        let l = call_resending(
            &list,
            ListDemosRequest {
                task: String::new(),
            },
            Duration::from_secs(120),
            Duration::from_secs(10),
        )
        .await
        .unwrap();
        assert!(l.success, "{mapping}: {}", l.message);
        assert_eq!(l.segments.len(), SEGMENTS + 1, "{mapping}");
        assert_eq!(
            l.segments.iter().filter(|s| s.id == many).count(),
            SEGMENTS,
            "{mapping}"
        );
        assert_eq!(l.segments[SEGMENTS - 1].segment_index, SEGMENTS as u32 - 1);
        let g = call_resending(
            &get,
            GetDemoRequest {
                demo_id: long.clone(),
                segment_index: 0,
            },
            Duration::from_secs(120),
            Duration::from_secs(10),
        )
        .await
        .unwrap();
        assert!(g.success, "{mapping}: {}", g.message);
        assert_eq!(g.joint_trajectory.points.len(), STATES, "{mapping}");
        assert_eq!(g.stamps.len(), STATES, "{mapping}");
        assert_eq!(
            g.stamps[STATES - 1],
            time(1_000_000_000 + (STATES as i64 - 1) * 10_000_000),
            "{mapping}"
        );
        let bytes = lfd_msgs::cdr::try_to_cdr(&g).unwrap().len();
        assert!(bytes > 1_000_000, "{mapping}: the reply is {bytes} bytes");
        println!(
            "{mapping}: ListDemos of {} segments; GetDemo of {STATES} states, {bytes} bytes",
            l.segments.len()
        );
    }
}

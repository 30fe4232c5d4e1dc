//! The trajopt node over real DDS: this test process starts `trajopt_node` (with
//! `config/trajopt.yaml`), publishes `/joint_states` and calls
//! `/trajopt/plan_follow_trajectory`. Runs inside the private network namespace of the
//! README's test command (loopback only; both participants are loopback-only too).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Duration;

use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::geometry_msgs::PoseArray;
use lfd_msgs::lfd::{PlanFollowTrajectory, PlanFollowTrajectoryRequest};
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::RobotModel;
use lfd_ros::call::call_resending;
use lfd_ros::process::NodeProcess;
use lfd_ros::{qos, NodeRuntime, RosArgs};
use lfd_trajopt::scenario;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn client_node(domain: u32) -> NodeRuntime {
    let args = RosArgs::parse(
        [
            "--ros-args",
            "-p",
            "loopback_only:=true",
            "-p",
            &format!("domain_id:={domain}"),
            "-p",
            "log_level:=warn",
        ]
        .map(String::from),
    )
    .unwrap();
    NodeRuntime::start("trajopt_test_client", &[], &args).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plan_follow_trajectory_over_dds() {
    let domain = lfd_ros::testing::domain_id().unwrap();
    let urdf = format!("{ROOT}/urdf/pr2.urdf");
    let params = format!("{ROOT}/config/trajopt.yaml");
    let _node = NodeProcess::spawn(
        Path::new(env!("CARGO_BIN_EXE_trajopt_node")),
        &[
            "--ros-args",
            "--params-file",
            &params,
            "-p",
            "loopback_only:=true",
            "-p",
            &format!("domain_id:={domain}"),
            "-p",
            &format!("robot_description:={urdf}"),
            "-p",
            "log_level:=warn",
        ],
        &[],
    )
    .unwrap();
    let mut rt = client_node(domain);
    let model = RobotModel::from_urdf_file(&urdf).unwrap();
    let (prob, truth) = scenario::sweep(&model, &["right"], 15, 0.1, vec![]).unwrap();
    let (names, _) = scenario::pr2_arm("right").unwrap();

    // The robot's state: at the first target (ground truth), torso as in the scenario;
    // published every 50 ms.
    let torso = model.joint_index("torso_lift_joint").unwrap();
    let js = JointState {
        name: names
            .iter()
            .cloned()
            .chain(["torso_lift_joint".to_string()])
            .collect(),
        position: truth[0]
            .iter()
            .copied()
            .chain([prob.base[0][torso]])
            .collect(),
        ..Default::default()
    };
    let js_pub = rt
        .publisher::<JointState>("/joint_states", &qos::reliable())
        .unwrap();
    let js_msg = js.clone();
    let publisher = tokio::spawn(async move {
        loop {
            let _ = js_pub.async_publish(js_msg.clone()).await;
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });

    let client = rt
        .client::<PlanFollowTrajectory>("/trajopt/plan_follow_trajectory")
        .unwrap();
    let mut req = PlanFollowTrajectoryRequest {
        arms: vec!["right".into()],
        target_poses: vec![PoseArray {
            header: Header {
                frame_id: "base_footprint".into(),
                ..Default::default()
            },
            poses: prob.arms[0]
                .targets
                .iter()
                .map(lfd_ros::convert::iso_to_pose)
                .collect(),
        }],
        initial: JointTrajectory {
            joint_names: js.name.clone(),
            points: prob
                .init
                .iter()
                .enumerate()
                .map(|(t, row)| JointTrajectoryPoint {
                    positions: row.iter().copied().chain([prob.base[t][torso]]).collect(),
                    time_from_start: RosDuration {
                        sec: 0,
                        nanosec: t as u32 * 50_000_000,
                    },
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        },
        pose_weight: 0.0,
        collision_margin: 0.0,
        max_iterations: 0,
        use_current_state: false,
    };
    let ask = |r: PlanFollowTrajectoryRequest| {
        call_resending(&client, r, Duration::from_secs(60), Duration::from_secs(3))
    };

    // 1. A valid trajectory: the arm joints, increasing times, the last target reached.
    let resp = ask(req.clone()).await.unwrap();
    assert!(resp.success, "{}", resp.message);
    assert_eq!(resp.trajectory.joint_names, names);
    assert!(resp.trajectory.points.len() >= 2);
    assert!(resp.collision_margin_reached);
    assert!(resp.min_distance > 0.01, "{}", resp.min_distance);
    let last = resp.trajectory.points.last().unwrap();
    let mut q = model.zero_configuration();
    q[torso] = prob.base[0][torso];
    let q = model
        .configuration_from_names(&q, &resp.trajectory.joint_names, &last.positions)
        .unwrap();
    let tool = model.link_pose(&q, "r_gripper_tool_frame").unwrap();
    let goal = prob.arms[0].targets.last().unwrap();
    assert!((tool.translation.vector - goal.translation.vector).norm() < 1e-3);

    // 2. From the current joint state (the node has it from /joint_states by now: retry
    //    until it has).
    req.use_current_state = true;
    let mut from_state = None;
    for _ in 0..100 {
        let r = ask(req.clone()).await.unwrap();
        if r.success {
            from_state = Some(r);
            break;
        }
        assert!(r.message.contains("/joint_states"), "{}", r.message);
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let r = from_state.expect("the node never received /joint_states");
    for (a, b) in r.trajectory.points[0].positions.iter().zip(&js.position) {
        assert!((a - b).abs() < 1e-9);
    }

    // 3. A bad request: a clear failure, and the node keeps serving.
    let mut bad = req.clone();
    bad.target_poses[0].poses[0].orientation.w = 3.0;
    let r = ask(bad).await.unwrap();
    assert!(!r.success);
    assert!(r.message.contains("quaternion norm"), "{}", r.message);
    let again = ask(req).await.unwrap();
    assert!(again.success, "{}", again.message);
    publisher.abort();
}

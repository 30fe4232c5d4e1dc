//! The sim node over real DDS, as a PR2 driver's client sees it: a FollowJointTrajectory goal
//! moves /joint_states and /tf as commanded and succeeds; invalid goals end with the
//! controller's error codes; a gripper closed around the rope holds it while the arm moves and
//! the rope follows; closing where there is no rope reports that nothing was grasped.
//!
//! The test starts `sim_node` in a private network namespace (only loopback up) and re-runs
//! itself there as the client.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult, GripperCommand, GripperCommandAction, GripperCommandFeedback,
    GripperCommandGoal, GripperCommandResult,
};
use lfd_msgs::geometry_msgs::Point;
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::sim::{SimGetRope, SimGetRopeRequest, SimReset, SimResetRequest};
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::ik::{solve, IkOptions};
use lfd_robot::RobotModel;
use lfd_ros::ros2_client::action::{ActionClient, GoalStatusEnum};
use lfd_ros::ros2_client::Node;
use lfd_ros::{qos, NodeRuntime, RosArgs};
use lfd_sim::script::tool_rotation;
use nalgebra::{Isometry3, Translation3, Vector3};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf");

#[test]
fn sim_node_drives_like_a_pr2_over_dds() {
    if std::env::var("LFD_SIM_DRIVER_CLIENT").is_ok() {
        client();
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let script = format!(
        "export ROS_DOMAIN_ID=61\n{bin} --ros-args -p loopback_only:=true -p urdf_path:={URDF} -p camera_rate:=1.0 -p real_time_factor:=2.0 -p log_level:=warn &\nP=$!\ntrap 'kill -9 $P 2>/dev/null || true' EXIT\nset +e\nLFD_SIM_DRIVER_CLIENT=1 timeout 150 {exe} sim_node_drives_like_a_pr2_over_dds --exact --nocapture --test-threads=1\nRC=$?\nkill -TERM $P\ntimeout 20 tail --pid=$P -f /dev/null || {{ echo 'the node did not stop on SIGTERM' >&2; exit 1; }}\nexit $RC",
        bin = env!("CARGO_BIN_EXE_sim_node"),
        exe = exe.display(),
    );
    let out = lfd_ros::netns::run_in_private_netns(&script).expect("unshare -n must be available");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "status {:?}\nstdout: {stdout}\nstderr: {stderr}",
        out.status
    );
    assert!(
        stdout.contains("driver client: all checks passed"),
        "stdout: {stdout}\nstderr: {stderr}"
    );
}

type Fjt = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
type Grip = ActionClient<GripperCommandGoal, GripperCommandResult, GripperCommandFeedback>;

fn dur(t: f64) -> RosDuration {
    RosDuration {
        sec: t.floor() as i32,
        nanosec: ((t - t.floor()) * 1e9) as u32,
    }
}

fn fjt_goal(names: &[String], points: &[(f64, Vec<f64>)]) -> FollowJointTrajectoryGoal {
    FollowJointTrajectoryGoal {
        trajectory: JointTrajectory {
            joint_names: names.to_vec(),
            points: points
                .iter()
                .map(|(t, q)| JointTrajectoryPoint {
                    positions: q.clone(),
                    time_from_start: dur(*t),
                    ..JointTrajectoryPoint::default()
                })
                .collect(),
            ..JointTrajectory::default()
        },
        ..FollowJointTrajectoryGoal::default()
    }
}

async fn run_goal(
    c: &Fjt,
    goal: FollowJointTrajectoryGoal,
) -> (GoalStatusEnum, FollowJointTrajectoryResult) {
    let (_, status, result) = lfd_ros::action::send_goal_and_wait(
        c,
        goal,
        Duration::from_secs(20),
        Duration::from_secs(60),
    )
    .await
    .unwrap();
    (status, result)
}

async fn grip(c: &Grip, position: f64) -> (GoalStatusEnum, GripperCommandResult) {
    let goal = GripperCommandGoal {
        command: GripperCommand {
            position,
            max_effort: 50.0,
        },
    };
    let (_, status, result) = lfd_ros::action::send_goal_and_wait(
        c,
        goal,
        Duration::from_secs(20),
        Duration::from_secs(30),
    )
    .await
    .unwrap();
    (status, result)
}

fn client() {
    let rt = lfd_ros::testing::runtime().unwrap();
    rt.block_on(async {
        let args = RosArgs::parse(
            [
                "--ros-args",
                "-p",
                "loopback_only:=true",
                "-r",
                "__node:=driver_test",
            ]
            .map(String::from),
        )
        .unwrap();
        let mut nr = NodeRuntime::start("driver_test", &[], &args).unwrap();
        let js = nr
            .subscription::<JointState>("/joint_states", &qos::reliable())
            .unwrap();
        let tf = nr.subscription::<TFMessage>("/tf", &qos::tf()).unwrap();
        let fjt = |nr: &mut NodeRuntime, side: &str| -> Fjt {
            nr.action_client::<FollowJointTrajectory>(&format!(
                "/{side}_arm_controller/follow_joint_trajectory"
            ))
            .unwrap()
        };
        let gripc = |nr: &mut NodeRuntime, side: &str| -> Grip {
            nr.action_client::<GripperCommandAction>(&format!(
                "/{side}_gripper_controller/gripper_cmd"
            ))
            .unwrap()
        };
        let r_arm = fjt(&mut nr, "r");
        let r_grip = gripc(&mut nr, "r");
        let l_grip = gripc(&mut nr, "l");
        let reset = nr.client::<SimReset>("/sim/reset").unwrap();
        let get_rope = nr.client::<SimGetRope>("/sim/get_rope").unwrap();
        let node: &Node = &nr.node;
        let wait = Duration::from_secs(60);
        tokio::time::timeout(wait, reset.wait_for_service(node))
            .await
            .expect("reset service");
        tokio::time::timeout(wait, get_rope.wait_for_service(node))
            .await
            .expect("get_rope service");
        lfd_ros::action::wait_for_server(&r_arm, node, wait)
            .await
            .unwrap();
        for g in [&r_grip, &l_grip] {
            lfd_ros::action::wait_for_server(g, node, wait)
                .await
                .unwrap();
        }
        // A straight rope along y in front of the robot.
        let shape = vec![
            Point {
                x: 0.75,
                y: -0.45,
                z: 0.755,
            },
            Point {
                x: 0.75,
                y: 0.55,
                z: 0.755,
            },
        ];
        let r = tokio::time::timeout(
            Duration::from_secs(20),
            reset.async_call_service(SimResetRequest {
                seed: 1,
                polyline_file: String::new(),
                shape,
            }),
        )
        .await
        .expect("reset response")
        .unwrap();
        assert!(r.success, "{}", r.message);

        let model = RobotModel::from_urdf_file(URDF).unwrap();
        let names: Vec<String> = lfd_sim::robot::ARM_JOINTS
            .iter()
            .map(|j| format!("r_{j}"))
            .collect();
        let latest_q = |m: &JointState| {
            model
                .configuration_from_names(&model.zero_configuration(), &m.name, &m.position)
                .unwrap()
        };
        let (m, _) = js.async_take().await.unwrap();
        let q_now = latest_q(&m);
        let arm_idx: Vec<usize> = names
            .iter()
            .map(|n| model.joint_index(n).unwrap())
            .collect();
        let arm_now: Vec<f64> = arm_idx.iter().map(|&i| q_now[i]).collect();

        // 1. A valid goal moves the arm, /joint_states and /tf, and succeeds.
        let mut target = arm_now.clone();
        target[0] -= 0.3;
        let (status, result) = run_goal(&r_arm, fjt_goal(&names, &[(1.0, target.clone())])).await;
        assert_eq!(status, GoalStatusEnum::Succeeded, "{result:?}");
        assert_eq!(result.error_code, FollowJointTrajectoryResult::SUCCESSFUL);
        // Fresh joint states and TF (read until stamped after the result).
        let mut q_after = None;
        for _ in 0..200 {
            let (m, _) = js.async_take().await.unwrap();
            let q = latest_q(&m);
            if (q[arm_idx[0]] - target[0]).abs() < 0.02 {
                q_after = Some(q);
                break;
            }
        }
        let q_after = q_after.expect("/joint_states never showed the commanded position");
        assert!((q_after[arm_idx[0]] - target[0]).abs() < 0.02);
        let mut seen_tf = false;
        for _ in 0..200 {
            let (m, _) = tf.async_take().await.unwrap();
            if let Some(t) = m
                .transforms
                .iter()
                .find(|t| t.child_frame_id == "r_shoulder_pan_link")
            {
                let q = &t.transform.rotation;
                let yaw = 2.0 * q.z.atan2(q.w);
                if (yaw - target[0]).abs() < 0.02 {
                    seen_tf = true;
                    break;
                }
            }
        }
        assert!(
            seen_tf,
            "/tf never showed r_shoulder_pan_link at the commanded angle"
        );

        // 2. Invalid goals: wrong joints, times not increasing, outside a limit.
        let left: Vec<String> = lfd_sim::robot::ARM_JOINTS
            .iter()
            .map(|j| format!("l_{j}"))
            .collect();
        let (status, result) = run_goal(&r_arm, fjt_goal(&left, &[(1.0, target.clone())])).await;
        assert_eq!(status, GoalStatusEnum::Aborted);
        assert_eq!(
            result.error_code,
            FollowJointTrajectoryResult::INVALID_JOINTS,
            "{result:?}"
        );
        let (status, result) = run_goal(
            &r_arm,
            fjt_goal(&names, &[(1.0, target.clone()), (0.5, target.clone())]),
        )
        .await;
        assert_eq!(status, GoalStatusEnum::Aborted);
        assert_eq!(
            result.error_code,
            FollowJointTrajectoryResult::INVALID_GOAL,
            "{result:?}"
        );
        let mut bad = target.clone();
        bad[3] = 0.5; // elbow flex must be ≤ 0
        let (_, result) = run_goal(&r_arm, fjt_goal(&names, &[(1.0, bad)])).await;
        assert_eq!(
            result.error_code,
            FollowJointTrajectoryResult::INVALID_GOAL,
            "{result:?}"
        );

        // 3. Close where there is no rope (left gripper, in the air): nothing grasped.
        let (status, res) = grip(&l_grip, 0.0).await;
        assert_eq!(status, GoalStatusEnum::Succeeded);
        assert!(
            res.position < 1e-3 && !res.stalled && res.reached_goal,
            "{res:?}"
        );
        let rope = tokio::time::timeout(
            Duration::from_secs(20),
            get_rope.async_call_service(SimGetRopeRequest::default()),
        )
        .await
        .expect("get_rope")
        .unwrap();
        assert!(rope.held_left.is_empty());

        // 4. Grasp the rope and lift it with the arm: the rope follows.
        let node36 = rope.nodes[36];
        let p36 = Vector3::new(node36.x, node36.y, node36.z);
        let rot = tool_rotation(-Vector3::z(), Vector3::x());
        let vars = arm_idx.clone();
        let ik = |q0: &[f64], p: Vector3<f64>| -> Vec<f64> {
            let sol = solve(
                &model,
                "r_gripper_tool_frame",
                &Isometry3::from_parts(Translation3::from(p), rot),
                &vars,
                q0,
                &IkOptions::default(),
            )
            .unwrap();
            assert!(sol.position_error < 3e-3, "{sol:?}");
            sol.q
        };
        let q_above = ik(&q_after, p36 + Vector3::new(0.0, 0.0, 0.1));
        let q_at = ik(&q_above, p36 - Vector3::new(0.0, 0.0, 0.012));
        let q_lift = ik(&q_at, p36 + Vector3::new(-0.05, 0.0, 0.12));
        let arm = |q: &[f64]| arm_idx.iter().map(|&i| q[i]).collect::<Vec<f64>>();
        let (s, r) = run_goal(
            &r_arm,
            fjt_goal(&names, &[(3.0, arm(&q_above)), (4.5, arm(&q_at))]),
        )
        .await;
        assert_eq!(s, GoalStatusEnum::Succeeded, "{r:?}");
        let (status, res) = grip(&r_grip, 0.0).await;
        assert_eq!(status, GoalStatusEnum::Succeeded);
        assert!(
            res.stalled && (res.position - 0.01).abs() < 1e-3,
            "the jaws should stop on the rope: {res:?}"
        );
        let rope = get_rope
            .async_call_service(SimGetRopeRequest::default())
            .await
            .unwrap();
        assert!(rope.held_right.contains(&36), "held {:?}", rope.held_right);
        let (s, r) = run_goal(&r_arm, fjt_goal(&names, &[(2.0, arm(&q_lift))])).await;
        assert_eq!(s, GoalStatusEnum::Succeeded, "{r:?}");
        let rope = get_rope
            .async_call_service(SimGetRopeRequest::default())
            .await
            .unwrap();
        let n = &rope.nodes[36];
        assert!(
            n.z > node36.z + 0.1,
            "the rope did not follow the arm: node 36 at {n:?}"
        );
        println!("driver client: all checks passed");
    });
}

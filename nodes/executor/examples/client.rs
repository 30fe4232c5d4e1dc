//! Calling the pipeline from your own Rust node through ros2-client (the README's example):
//! `TransferTrajectory` on the registration node, then an `ExecuteTask` goal on the executor
//! with its feedback.
//!
//! ```text
//! cargo run -p lfd_executor --example client -- --ros-args -p loopback_only:=true
//! ```
//! (with the nodes running, e.g. `launch_scripts/sim_knot.sh`'s; skip the goal with
//! `--transfer-only`).

use std::time::Duration;

use futures::StreamExt;
use lfd_msgs::geometry_msgs::{Point, Pose, PoseArray, Quaternion};
use lfd_msgs::lfd::{
    ExecuteTask, ExecuteTaskGoal, RegistrationParams, TransferTrajectory, TransferTrajectoryRequest,
};
use lfd_msgs::point_cloud2::{encode, EncodeOptions};
use lfd_msgs::std_msgs::Header;
use lfd_ros::{NodeRuntime, RosArgs, RuntimeError};

fn main() -> Result<(), RuntimeError> {
    let args = RosArgs::parse(std::env::args().skip(1))?;
    let transfer_only = args.other.iter().any(|a| a == "--transfer-only");
    let rt = tokio::runtime::Runtime::new().map_err(|e| RuntimeError::Ros(e.to_string()))?;
    rt.block_on(async move {
        // A node (loopback_only, domain_id, ... come from the ROS arguments).
        let mut ros = NodeRuntime::start("lfd_client_example", &[], &args)?;

        // TransferTrajectory: warp a gripper path from a demo rope onto a moved rope.
        let client = ros.client::<TransferTrajectory>("/registration/transfer_trajectory")?;
        let header = Header { frame_id: "base_footprint".into(), ..Default::default() };
        let demo: Vec<[f64; 3]> = (0..100).map(|i| [0.7, -0.5 + 0.01 * i as f64, 0.755]).collect();
        let scene: Vec<[f64; 3]> = demo.iter().map(|p| [p[0] + 0.05, p[1], p[2]]).collect();
        let cloud = |pts: &[[f64; 3]]| encode(header.clone(), pts, None, EncodeOptions::default());
        let down = Quaternion { x: 0.0, y: std::f64::consts::FRAC_1_SQRT_2, z: 0.0, w: std::f64::consts::FRAC_1_SQRT_2 };
        let req = TransferTrajectoryRequest {
            source: cloud(&demo).map_err(|e| RuntimeError::Ros(e.to_string()))?,
            target: cloud(&scene).map_err(|e| RuntimeError::Ros(e.to_string()))?,
            params: RegistrationParams { setting: "transfer".into(), ..Default::default() },
            trajectories: vec![PoseArray {
                header: header.clone(),
                poses: (0..5)
                    .map(|k| Pose {
                        position: Point { x: 0.7, y: -0.2 + 0.1 * k as f64, z: 0.8 },
                        orientation: down,
                    })
                    .collect(),
            }],
            arm_names: vec!["right".into()],
            ..Default::default()
        };
        let resp = lfd_ros::call::call_resending(&client, req, Duration::from_secs(30), Duration::from_secs(2)).await?;
        println!("transfer: success {} ({})", resp.success, resp.message);
        if let Some(p) = resp.trajectories.first().and_then(|t| t.poses.first()) {
            println!("first pose moved to x = {:.3} (the rope moved +0.05 in x)", p.position.x);
        }
        if transfer_only {
            return Ok(());
        }

        // ExecuteTask: the whole policy loop, with feedback per phase.
        let action = ros.action_client::<ExecuteTask>("/executor/execute_task")?;
        lfd_ros::action::wait_for_server(&action, &ros.node, Duration::from_secs(30)).await?;
        let goal = ExecuteTaskGoal { task: "overhand_knot".into(), step_limit: 0 };
        let (id, accepted) = action.async_send_goal(goal).await.map_err(lfd_ros::ros_err("send goal"))?;
        if !accepted.accepted {
            return Err(RuntimeError::Ros("goal rejected".into()));
        }
        let mut feedback = Box::pin(action.feedback_stream(id));
        let result = action.async_request_result(id);
        tokio::pin!(result);
        loop {
            tokio::select! {
                Some(Ok(f)) = feedback.next() => println!(
                    "step {} {}: demo {} segment {} cost {:.2e} (planning {:.2} s, execution {:.2} s)",
                    f.step, f.phase, f.demo_id, f.segment_index, f.cost, f.planning_time, f.execution_time
                ),
                r = &mut result => {
                    let (status, r) = r.map_err(lfd_ros::ros_err("result"))?;
                    println!("{status:?}: success {}, {} steps, code {}: {}", r.success, r.steps, r.error_code, r.error_string);
                    return Ok(());
                }
            }
        }
    })
}

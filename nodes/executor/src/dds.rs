//! The robot of the policy over DDS: perception (`get_rope_cloud`), the demo library
//! (`find_nearest`, `get`), registration (`transfer_trajectory`), trajopt
//! (`plan_follow_trajectory`) and the robot's drivers (`FollowJointTrajectory`,
//! `GripperCommand`), plus the markers of each step.
//!
//! Every call has a timeout parameter, and queries are resent while unanswered (DDS discovery
//! is not symmetric). The arms are never left moving: when one arm fails or times out the
//! others' goals are canceled, and [`Robot::stop`] cancels every goal on the arm drivers.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use futures::future::join_all;
use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryGoal, FollowJointTrajectoryResult, GripperCommand,
    GripperCommandAction, GripperCommandGoal,
};
use lfd_msgs::geometry_msgs::{Point, Pose};
use lfd_msgs::lfd::{
    FindNearestDemo, FindNearestDemoRequest, GetDemo, GetDemoRequest, GetRopeCloud,
    GetRopeCloudRequest, PlanFollowTrajectory, PlanFollowTrajectoryRequest, TransferTrajectory,
};
use lfd_msgs::point_cloud2;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::{ColorRGBA, Header};
use lfd_msgs::trajectory_msgs::JointTrajectory;
use lfd_msgs::visualization_msgs::{Marker, MarkerArray};
use lfd_msgs::RosService;
use lfd_ros::ros2_client::action::{GoalId, GoalStatusEnum};
use lfd_ros::ros2_client::Publisher;
use lfd_ros::{qos, ActionClientOf, ClientOf, Msg, NodeRuntime, RuntimeError};

use crate::config::ExecutorConfig;
use crate::policy::{CallError, CallResult, GripperGoal, Look, Plan, Robot, Segment};
use crate::segment::{arm_trajectory, duration, transfer_request, ArmConfig, DemoMotion};
use crate::select::Candidate;

/// The executor's DDS side: its clients and the markers publisher.
pub struct DdsRobot {
    config: ExecutorConfig,
    perception: ClientOf<GetRopeCloud>,
    find_nearest: ClientOf<FindNearestDemo>,
    get_demo: ClientOf<GetDemo>,
    transfer: ClientOf<TransferTrajectory>,
    plan: ClientOf<PlanFollowTrajectory>,
    arm_clients: Vec<ActionClientOf<FollowJointTrajectory>>,
    gripper_clients: Vec<ActionClientOf<GripperCommandAction>>,
    markers: Option<Publisher<MarkerArray>>,
    rt: NodeRuntime,
    /// An arm goal request was abandoned before its server answered (a cancel): the server
    /// may accept it after the next cancel-all.
    interrupted_send: AtomicBool,
}

/// How long [`DdsRobot::stop_arms`] waits, after cancelling every goal, for an abandoned goal
/// request to be accepted, before it cancels every goal again.
pub const LATE_GOAL_WAIT: Duration = Duration::from_millis(500);

/// Marks `flag` when dropped before [`SendGuard::done`]: the sends it guards were abandoned.
struct SendGuard<'a> {
    flag: &'a AtomicBool,
    done: bool,
}

impl Drop for SendGuard<'_> {
    fn drop(&mut self) {
        if !self.done {
            self.flag.store(true, Ordering::SeqCst);
        }
    }
}

impl DdsRobot {
    /// Creates the clients on the node of `rt` (which the robot keeps).
    ///
    /// # Errors
    /// A client, action client or publisher cannot be created (e.g. an invalid name).
    pub fn new(mut rt: NodeRuntime, config: ExecutorConfig) -> Result<Self, RuntimeError> {
        let c = &config;
        let perception = rt.client::<GetRopeCloud>(&c.perception_service)?;
        let find_nearest = rt.client::<FindNearestDemo>(&c.find_nearest_service)?;
        let get_demo = rt.client::<GetDemo>(&c.get_demo_service)?;
        let transfer = rt.client::<TransferTrajectory>(&c.transfer_service)?;
        let plan = rt.client::<PlanFollowTrajectory>(&c.plan_service)?;
        let mut arm_clients = Vec::new();
        let mut gripper_clients = Vec::new();
        for a in &c.policy.arms {
            arm_clients.push(rt.action_client::<FollowJointTrajectory>(&a.arm_action)?);
            gripper_clients.push(rt.action_client::<GripperCommandAction>(&a.gripper_action)?);
        }
        let markers = if c.markers_topic.is_empty() {
            None
        } else {
            Some(rt.publisher::<MarkerArray>(&c.markers_topic, &qos::latched())?)
        };
        Ok(Self {
            config,
            perception,
            find_nearest,
            get_demo,
            transfer,
            plan,
            arm_clients,
            gripper_clients,
            markers,
            rt,
            interrupted_send: AtomicBool::new(false),
        })
    }

    /// The settings.
    pub fn config(&self) -> &ExecutorConfig {
        &self.config
    }

    /// A query with a deadline, resent while unanswered.
    async fn query<S>(
        &self,
        client: &ClientOf<S>,
        service: &str,
        req: S::Request,
        timeout: Duration,
    ) -> CallResult<S::Response>
    where
        S: RosService,
        S::Request: Msg,
        S::Response: Msg,
    {
        lfd_ros::call::call_resending(client, req, timeout, self.config.resend_interval)
            .await
            .map_err(|e| {
                CallError::NoReply(format!(
                    "{service} did not answer: {}",
                    match e {
                        RuntimeError::Timeout(s) => format!("no reply within {s} s"),
                        other => other.to_string(),
                    }
                ))
            })
    }

    /// Cancels driver goals, all at once (best effort, each waiting at most `server_timeout`).
    async fn cancel_goals(&self, sent: &[(usize, GoalId)]) {
        let futs = sent.iter().map(|&(i, id)| {
            let client = &self.arm_clients[i];
            async move {
                let r = tokio::time::timeout(
                    self.config.server_timeout,
                    client.async_cancel_goal(
                        id,
                        lfd_ros::ros2_client::builtin_interfaces::Time::ZERO,
                    ),
                )
                .await;
                if !matches!(r, Ok(Ok(_))) {
                    log::warn!(
                        "cannot cancel the goal(s) on {}",
                        self.config.policy.arms[i].arm_action
                    );
                }
            }
        });
        join_all(futs).await;
    }

    /// Cancels every goal this executor may have running on the arm drivers (cancel-all, the
    /// zero goal id, on each arm's action server), so the robot stops. Used on cancel and at
    /// shutdown.
    ///
    /// A cancel-all covers the goals a server has accepted. When a goal request was abandoned
    /// on its way (the cancel came while the trajectory was being sent), the server may accept
    /// it just after, and the arm would run it: then every goal is cancelled again after
    /// [`LATE_GOAL_WAIT`].
    pub async fn stop_arms(&self) {
        let all: Vec<(usize, GoalId)> = (0..self.arm_clients.len())
            .map(|i| (i, GoalId::ZERO))
            .collect();
        self.cancel_goals(&all).await;
        if self.interrupted_send.swap(false, Ordering::SeqCst) {
            tokio::time::sleep(LATE_GOAL_WAIT).await;
            self.cancel_goals(&all).await;
        }
    }
}

/// The refusal of a reply that says it failed.
fn refused(success: bool, message: String) -> CallResult<()> {
    if success {
        Ok(())
    } else {
        Err(CallError::Refused(message))
    }
}

impl Robot for DdsRobot {
    async fn look(&self) -> CallResult<Look> {
        let c = &self.config;
        let rope = self
            .query::<GetRopeCloud>(
                &self.perception,
                &c.perception_service,
                GetRopeCloudRequest {
                    timeout: c.perception_timeout.as_secs_f64() * 0.8,
                },
                c.perception_timeout,
            )
            .await?;
        refused(rope.success, rope.message)?;
        Ok(Look {
            cloud: rope.cloud,
            num_points: rope.num_points,
        })
    }

    async fn nearest(&self, scene: &PointCloud2, task: &str) -> CallResult<Vec<Candidate>> {
        let c = &self.config;
        let ranked = self
            .query::<FindNearestDemo>(
                &self.find_nearest,
                &c.find_nearest_service,
                FindNearestDemoRequest {
                    scene: scene.clone(),
                    // The whole ranking (0 = all): the choice passes over every "done"
                    // state ranked before the nearest segment to run (`done_max_cost`).
                    top_k: 0,
                    task: task.to_string(),
                },
                c.lookup_timeout,
            )
            .await?;
        refused(ranked.success, ranked.message.clone())?;
        Ok(Candidate::from_response(&ranked))
    }

    async fn segment(&self, demo_id: &str, segment_index: u32) -> CallResult<Segment> {
        let c = &self.config;
        let seg = self
            .query::<GetDemo>(
                &self.get_demo,
                &c.get_demo_service,
                GetDemoRequest {
                    demo_id: demo_id.to_string(),
                    segment_index,
                },
                c.get_demo_timeout,
            )
            .await?;
        refused(seg.success, seg.message.clone())?;
        let motion = DemoMotion::from_response(&seg).map_err(CallError::Error)?;
        Ok(Segment {
            motion,
            is_recovery: seg.segment.is_recovery,
            look: seg.look_cloud,
        })
    }

    async fn transfer(&self, segment: &Segment, scene: &PointCloud2) -> CallResult<Vec<Vec<Pose>>> {
        let c = &self.config;
        let req = transfer_request(
            &segment.motion,
            &segment.look,
            scene,
            &c.transfer_setting,
            c.transfer_rot_reg,
        );
        let tr = self
            .query::<TransferTrajectory>(
                &self.transfer,
                &c.transfer_service,
                req,
                c.transfer_timeout,
            )
            .await?;
        refused(tr.success, tr.message)?;
        Ok(tr.trajectories.into_iter().map(|p| p.poses).collect())
    }

    async fn plan(&self, request: PlanFollowTrajectoryRequest) -> CallResult<Plan> {
        let c = &self.config;
        let plan = self
            .query::<PlanFollowTrajectory>(&self.plan, &c.plan_service, request, c.plan_timeout)
            .await?;
        refused(plan.success, plan.message)?;
        Ok(Plan {
            trajectory: plan.trajectory,
            end_position_errors: plan.end_position_errors,
        })
    }

    async fn grippers(&self, commands: &[GripperGoal]) -> CallResult<Vec<f64>> {
        let c = &self.config;
        let futs = commands.iter().map(|g| {
            let i = c.policy.arms.iter().position(|a| a.arm == g.arm);
            async move {
                let i = i.ok_or_else(|| format!("no {} arm is configured", g.arm))?;
                let (client, action) = (&self.gripper_clients[i], &c.policy.arms[i].gripper_action);
                lfd_ros::action::wait_for_server(client, &self.rt.node, c.server_timeout)
                    .await
                    .map_err(|_| {
                        format!(
                            "{action} not found within {} s",
                            c.server_timeout.as_secs_f64()
                        )
                    })?;
                let goal = GripperCommandGoal {
                    command: GripperCommand {
                        position: g.position,
                        max_effort: g.max_effort,
                    },
                };
                let (_, status, result) = lfd_ros::action::send_goal_and_wait(
                    client,
                    goal,
                    c.server_timeout,
                    c.gripper_timeout,
                )
                .await
                .map_err(|e| format!("{action}: {e}"))?;
                match status {
                    GoalStatusEnum::Succeeded => Ok(result.position),
                    GoalStatusEnum::Aborted if result.stalled => Ok(result.position),
                    other => Err(format!(
                        "{action} ended {other:?} at position {:.4} m",
                        result.position
                    )),
                }
            }
        });
        join_all(futs)
            .await
            .into_iter()
            .map(|r| r.map_err(CallError::Refused))
            .collect()
    }

    /// Sends each moving arm its part of `plan` at once and waits for all; on a timeout or
    /// when one arm fails, the other arms' goals are canceled so the robot stops. Every arm's
    /// server is found and every goal built before any is sent, and the goals go out
    /// together, not each after the previous one's acceptance: the arms then start within
    /// the simulator's lockstep start window however slowly a goal response comes back.
    async fn execute(&self, arms: &[&ArmConfig], plan: &JointTrajectory) -> CallResult<()> {
        let c = &self.config;
        let wait = Duration::from_secs_f64(duration(plan)) + c.execution_timeout;
        let mut goals: Vec<(usize, FollowJointTrajectoryGoal)> = Vec::new();
        for arm in arms {
            let i = c
                .policy
                .arms
                .iter()
                .position(|a| a.arm == arm.arm)
                .ok_or_else(|| CallError::Refused(format!("unknown arm {}", arm.arm)))?;
            let traj = arm_trajectory(plan, arm).map_err(CallError::Error)?;
            let client = &self.arm_clients[i];
            if lfd_ros::action::wait_for_server(client, &self.rt.node, c.server_timeout)
                .await
                .is_err()
            {
                return Err(CallError::Refused(format!(
                    "{} not found within {} s",
                    arm.arm_action,
                    c.server_timeout.as_secs_f64()
                )));
            }
            let goal = FollowJointTrajectoryGoal {
                trajectory: traj,
                goal_time_tolerance: RosDuration::from_secs_f64(1.0),
                ..Default::default()
            };
            goals.push((i, goal));
        }
        let mut guard = SendGuard {
            flag: &self.interrupted_send,
            done: false,
        };
        let responses = join_all(goals.into_iter().map(|(i, goal)| async move {
            let client = &self.arm_clients[i];
            let resp = tokio::time::timeout(c.server_timeout, client.async_send_goal(goal)).await;
            (i, resp)
        }))
        .await;
        guard.done = true;
        let mut sent: Vec<(usize, GoalId)> = Vec::new();
        let mut failures: Vec<String> = Vec::new();
        for (i, resp) in responses {
            let action = &c.policy.arms[i].arm_action;
            match resp {
                Ok(Ok((id, r))) if r.accepted => sent.push((i, id)),
                Ok(Ok(_)) => failures.push(format!("{action} rejected the trajectory")),
                Ok(Err(e)) => {
                    failures.push(format!("cannot send the trajectory to {action}: {e:?}"))
                }
                Err(_) => failures.push(format!(
                    "{action} did not answer the goal within {} s",
                    c.server_timeout.as_secs_f64()
                )),
            }
        }
        if !failures.is_empty() {
            self.cancel_goals(&sent).await;
            return Err(CallError::Refused(failures.join("; ")));
        }
        let results = sent.iter().map(|&(i, id)| {
            let client = &self.arm_clients[i];
            let name = &c.policy.arms[i].arm_action;
            async move {
                match client.async_request_result(id).await {
                    Ok((GoalStatusEnum::Succeeded, r))
                        if r.error_code == FollowJointTrajectoryResult::SUCCESSFUL =>
                    {
                        Ok(())
                    }
                    Ok((status, r)) => Err(format!(
                        "{name} ended {status:?} with error code {}: {}",
                        r.error_code, r.error_string
                    )),
                    Err(e) => Err(format!("cannot get the result of {name}: {e:?}")),
                }
            }
        });
        match tokio::time::timeout(wait, join_all(results)).await {
            Err(_) => {
                self.cancel_goals(&sent).await;
                Err(CallError::Refused(format!(
                    "the arms did not finish within {:.1} s (trajectory {:.1} s + execution_timeout)",
                    wait.as_secs_f64(),
                    duration(plan)
                )))
            }
            Ok(rs) => {
                let errors: Vec<String> = rs.into_iter().filter_map(|r| r.err()).collect();
                if errors.is_empty() {
                    Ok(())
                } else {
                    self.cancel_goals(&sent).await;
                    Err(CallError::Refused(errors.join("; ")))
                }
            }
        }
    }

    async fn stop(&self) {
        self.stop_arms().await;
    }

    /// Publishes the step's picture: scene (red), the demonstration's look cloud (blue), the
    /// demonstrated tool paths (blue lines) and the transferred ones (green lines).
    fn show(&self, scene: &PointCloud2, segment: &Segment, transferred: &[Vec<Pose>]) {
        let Some(publisher) = &self.markers else {
            return;
        };
        let motion = &segment.motion;
        let header = Header {
            frame_id: motion.frame_id.clone(),
            ..Default::default()
        };
        let colour = |r: f32, g: f32, b: f32| ColorRGBA { r, g, b, a: 1.0 };
        let cloud_points = |c: &PointCloud2| -> Vec<Point> {
            point_cloud2::decode(c)
                .map(|d| {
                    d.points
                        .iter()
                        .map(|p| Point {
                            x: p[0],
                            y: p[1],
                            z: p[2],
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        let marker =
            |id: i32, ns: &str, kind: i32, scale: f64, color: ColorRGBA, points: Vec<Point>| {
                Marker::of_points(header.clone(), ns, id, kind, scale, color, points)
            };
        let path = |poses: &[Pose]| poses.iter().map(|p| p.position).collect();
        let mut markers = vec![
            marker(
                0,
                "scene",
                Marker::SPHERE_LIST,
                0.008,
                colour(1.0, 0.1, 0.1),
                cloud_points(scene),
            ),
            marker(
                1,
                "demo_look",
                Marker::SPHERE_LIST,
                0.008,
                colour(0.1, 0.3, 1.0),
                cloud_points(&segment.look),
            ),
        ];
        for (f, poses) in motion.tool_poses_ft.iter().enumerate() {
            markers.push(marker(
                10 + f as i32,
                "demo_path",
                Marker::LINE_STRIP,
                0.004,
                colour(0.1, 0.3, 1.0),
                path(poses),
            ));
        }
        for (f, poses) in transferred.iter().enumerate() {
            markers.push(marker(
                20 + f as i32,
                "transferred_path",
                Marker::LINE_STRIP,
                0.004,
                colour(0.1, 0.8, 0.2),
                path(poses),
            ));
        }
        if let Err(e) = publisher.publish(MarkerArray { markers }) {
            log::warn!("cannot publish the markers: {e:?}");
        }
    }
}

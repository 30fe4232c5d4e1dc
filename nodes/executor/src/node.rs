//! The policy loop over DDS (paper §4): each step looks (perception `get_rope_cloud`), finds
//! the nearest demonstration segment by registration cost (`demo_library` `find_nearest`,
//! eq. 12), fetches it (`get`), transfers its tool poses onto the current rope
//! (`registration` `transfer_trajectory`, eq. 3–4), splits it at its gripper events into
//! mini-segments and, for each, sets the grippers as the demonstration had them
//! (`GripperCommand`), plans the moving arms together (`trajopt` `plan_follow_trajectory`,
//! §3.2 step 3) and executes them concurrently (`FollowJointTrajectory`). It stops with
//! success once a segment marked "done" has been executed (or is the nearest and has no
//! motion), and fails after `step_limit` steps.
//!
//! Every call has a timeout parameter; a failing call ends the goal with the error code of
//! its phase, and the arms are never left moving: driver goals are canceled on cancel, on a
//! timeout and on shutdown.

use std::time::{Duration, Instant};

use futures::future::join_all;
use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::control_msgs::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
    GripperCommand, GripperCommandFeedback, GripperCommandGoal, GripperCommandResult,
};
use lfd_msgs::geometry_msgs::{Point, Pose, PoseArray};
use lfd_msgs::lfd::{
    ExecuteTaskFeedback, ExecuteTaskGoal, FindNearestDemoRequest, FindNearestDemoResponse,
    GetDemoRequest, GetDemoResponse, GetRopeCloudRequest, GetRopeCloudResponse,
    PlanFollowTrajectoryRequest, PlanFollowTrajectoryResponse, RegistrationParams,
    TransferTrajectoryRequest, TransferTrajectoryResponse,
};
use lfd_msgs::point_cloud2;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::{ColorRGBA, Header};
use lfd_msgs::trajectory_msgs::JointTrajectory;
use lfd_msgs::visualization_msgs::{Marker, MarkerArray};
use lfd_ros::ros2_client::action::{ActionClient, GoalId, GoalStatusEnum};
use lfd_ros::ros2_client::{ActionTypeName, Client, Publisher, ServiceMapping};
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, Params, RuntimeError};
use tokio::sync::{mpsc, watch};

use crate::error::{ExecutorError, Result};
use crate::segment::{
    arm_trajectory, duration, plan_request, split_mini_segments, waypoints, ArmConfig, DemoMotion,
    MiniSegment,
};
use crate::select::{choose, Candidate};

/// The executor's parameters (`config/executor.yaml`).
pub fn specs() -> Vec<ParamSpec> {
    let s = |v: &str| ParamValue::String(v.into());
    vec![
        ParamSpec::new(
            "perception_service",
            s("/perception/get_rope_cloud"),
            "lfd_msgs/srv/GetRopeCloud: the current rope cloud (robot base frame)",
        ),
        ParamSpec::new(
            "find_nearest_service",
            s("/demo_library/find_nearest"),
            "lfd_msgs/srv/FindNearestDemo: segments ranked by registration cost",
        ),
        ParamSpec::new(
            "get_demo_service",
            s("/demo_library/get"),
            "lfd_msgs/srv/GetDemo: one stored segment",
        ),
        ParamSpec::new(
            "transfer_service",
            s("/registration/transfer_trajectory"),
            "lfd_msgs/srv/TransferTrajectory: registration + pose warping",
        ),
        ParamSpec::new(
            "plan_service",
            s("/trajopt/plan_follow_trajectory"),
            "lfd_msgs/srv/PlanFollowTrajectory: trajectory optimization",
        ),
        ParamSpec::new(
            "arms",
            ParamValue::StringArray(vec!["right".into(), "left".into()]),
            "arm names (as trajopt and the demonstrations name them)",
        ),
        ParamSpec::new(
            "tool_frames",
            ParamValue::StringArray(vec![
                "r_gripper_tool_frame".into(),
                "l_gripper_tool_frame".into(),
            ]),
            "tool frame of each arm, as recorded with the demonstrations",
        ),
        ParamSpec::new(
            "joint_prefixes",
            ParamValue::StringArray(vec!["r_".into(), "l_".into()]),
            "prefix of each arm's joint names (names containing \"gripper\" excluded)",
        ),
        ParamSpec::new(
            "arm_actions",
            ParamValue::StringArray(vec![
                "/r_arm_controller/follow_joint_trajectory".into(),
                "/l_arm_controller/follow_joint_trajectory".into(),
            ]),
            "control_msgs/action/FollowJointTrajectory server of each arm",
        ),
        ParamSpec::new(
            "gripper_actions",
            ParamValue::StringArray(vec![
                "/r_gripper_controller/gripper_cmd".into(),
                "/l_gripper_controller/gripper_cmd".into(),
            ]),
            "control_msgs/action/GripperCommand server of each arm",
        ),
        ParamSpec::new(
            "step_limit",
            ParamValue::Integer(8),
            "most segments per goal when the goal gives 0",
        )
        .range(1.0, 1000.0),
        ParamSpec::new(
            "transfer_setting",
            s("transfer"),
            "registration preset of the transfer (see msg/RegistrationParams.msg)",
        )
        .one_of(&["transfer", "cost"]),
        ParamSpec::new(
            "transfer_rot_reg",
            ParamValue::DoubleArray(vec![0.1, 0.1, 0.1]),
            "penalty on the transfer map's linear part deviating from the identity, per axis (x, y, z); overrides the preset's (rapprentice: 1e-4, 1e-4, 0.1, which lets a straight rope's cloud shear the map across the rope: 178 mm between two looks at the same straight rope); [0, 0, 0] = the preset's",
        )
        .length(3),
        ParamSpec::new(
            "done_max_cost",
            ParamValue::Double(1.5e-4),
            "a segment marked \"done\" is chosen (and ends the task) only while its registration cost is at most this; nearer done segments above it are passed over for the next nearest segment (0 = no limit). The knot's done state costs 5.7e-5 to 1.23e-4 where a trial from a rope perturbed by 3 cm reaches it (offline_replay --costs, seeds 1-12); the former, pulled-tight knot's cost 1.64e-4 to 2.45e-4 against untied ropes",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "gripper_closed_below",
            ParamValue::Double(0.04),
            "a recorded gripper value below this (m) is a closed gripper (rapprentice: 0.04)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "moved_threshold",
            ParamValue::Double(0.02),
            "an arm moves in a mini-segment if one of its joints travels more (rad)",
        )
        .range(0.0, 10.0),
        ParamSpec::new(
            "max_waypoints",
            ParamValue::Integer(40),
            "most demonstration samples per mini-segment given to trajopt (both ends kept)",
        )
        .range(2.0, 10000.0),
        ParamSpec::new(
            "pose_weight",
            ParamValue::Double(0.0),
            "trajopt's mu (0 = the planner's default)",
        )
        .range(0.0, 1e9),
        ParamSpec::new(
            "collision_margin",
            ParamValue::Double(0.0),
            "trajopt's d_safe in metres (0 = the planner's default)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "gripper_closed_position",
            ParamValue::Double(0.0),
            "GripperCommand position for a closed gripper (m)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "gripper_max_effort",
            ParamValue::Double(50.0),
            "GripperCommand max_effort when closing (N)",
        )
        .range(0.0, 1e4),
        ParamSpec::new(
            "perception_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a rope cloud",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "lookup_timeout",
            ParamValue::Double(120.0),
            "seconds to wait for find_nearest (registration against every segment)",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "get_demo_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a stored segment",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "transfer_timeout",
            ParamValue::Double(30.0),
            "seconds to wait for the trajectory transfer",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "plan_timeout",
            ParamValue::Double(60.0),
            "seconds to wait for one trajopt plan",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "execution_timeout",
            ParamValue::Double(30.0),
            "seconds beyond a trajectory's duration to wait for the arm drivers",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "gripper_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for a gripper command",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "server_timeout",
            ParamValue::Double(10.0),
            "seconds to wait for an action server to be discovered",
        )
        .range(0.1, 3600.0),
        ParamSpec::new(
            "resend_interval",
            ParamValue::Double(3.0),
            "a query without a reply is sent again after this many seconds (DDS discovery is not symmetric)",
        )
        .range(0.05, 3600.0),
        ParamSpec::new(
            "markers_topic",
            s("~/markers"),
            "visualization_msgs/MarkerArray of each step: scene, demo look cloud, demo and transferred tool paths (empty = off)",
        ),
    ]
}

/// The executor's settings, read from its parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecutorConfig {
    /// The arms.
    pub arms: Vec<ArmConfig>,
    /// Service names.
    pub perception_service: String,
    /// See [`specs`].
    pub find_nearest_service: String,
    /// See [`specs`].
    pub get_demo_service: String,
    /// See [`specs`].
    pub transfer_service: String,
    /// See [`specs`].
    pub plan_service: String,
    /// Default step limit.
    pub step_limit: u32,
    /// Registration preset of the transfer.
    pub transfer_setting: String,
    /// The transfer's rot_reg override (all 0: the preset's).
    pub transfer_rot_reg: [f64; 3],
    /// Highest cost at which a "done" segment counts (0 = any).
    pub done_max_cost: f64,
    /// Closed-gripper threshold (m).
    pub closed_below: f64,
    /// Moving-arm threshold (rad).
    pub moved_threshold: f64,
    /// Waypoints per mini-segment.
    pub max_waypoints: usize,
    /// trajopt μ (0 = default).
    pub pose_weight: f64,
    /// trajopt d_safe (0 = default).
    pub collision_margin: f64,
    /// Closed gripper command (m).
    pub gripper_closed_position: f64,
    /// Closing effort (N).
    pub gripper_max_effort: f64,
    /// Timeouts.
    pub perception_timeout: Duration,
    /// See [`specs`].
    pub lookup_timeout: Duration,
    /// See [`specs`].
    pub get_demo_timeout: Duration,
    /// See [`specs`].
    pub transfer_timeout: Duration,
    /// See [`specs`].
    pub plan_timeout: Duration,
    /// See [`specs`].
    pub execution_timeout: Duration,
    /// See [`specs`].
    pub gripper_timeout: Duration,
    /// See [`specs`].
    pub server_timeout: Duration,
    /// See [`specs`].
    pub resend_interval: Duration,
    /// Markers topic ("" = off).
    pub markers_topic: String,
}

impl ExecutorConfig {
    /// Reads and checks the parameters.
    ///
    /// # Errors
    /// [`RuntimeError::Parameter`] naming a per-arm list whose length differs from `arms`.
    pub fn from_params(p: &Params) -> std::result::Result<Self, RuntimeError> {
        let names = p.str_array("arms")?;
        let lists = [
            ("tool_frames", p.str_array("tool_frames")?),
            ("joint_prefixes", p.str_array("joint_prefixes")?),
            ("arm_actions", p.str_array("arm_actions")?),
            ("gripper_actions", p.str_array("gripper_actions")?),
        ];
        if names.is_empty() {
            return Err(RuntimeError::Parameter {
                message: "arms must name at least one arm".into(),
            });
        }
        for (what, l) in &lists {
            if l.len() != names.len() {
                return Err(RuntimeError::Parameter {
                    message: format!(
                        "{what} has {} entries but arms has {} ({names:?})",
                        l.len(),
                        names.len()
                    ),
                });
            }
        }
        let arms = (0..names.len())
            .map(|i| ArmConfig {
                name: names[i].clone(),
                tool_frame: lists[0].1[i].clone(),
                joint_prefix: lists[1].1[i].clone(),
                arm_action: lists[2].1[i].clone(),
                gripper_action: lists[3].1[i].clone(),
            })
            .collect();
        let secs = |n: &str| p.f64(n).map(Duration::from_secs_f64);
        Ok(Self {
            arms,
            perception_service: p.str("perception_service")?,
            find_nearest_service: p.str("find_nearest_service")?,
            get_demo_service: p.str("get_demo_service")?,
            transfer_service: p.str("transfer_service")?,
            plan_service: p.str("plan_service")?,
            step_limit: p.int("step_limit")? as u32,
            transfer_setting: p.str("transfer_setting")?,
            transfer_rot_reg: {
                let v = p.f64_array("transfer_rot_reg")?;
                match v.as_slice() {
                    &[x, y, z] if v.iter().all(|r| r.is_finite() && *r >= 0.0) => [x, y, z],
                    _ => {
                        return Err(RuntimeError::Parameter {
                            message: format!(
                                "transfer_rot_reg {v:?}: must be 3 finite values >= 0"
                            ),
                        })
                    }
                }
            },
            done_max_cost: p.f64("done_max_cost")?,
            closed_below: p.f64("gripper_closed_below")?,
            moved_threshold: p.f64("moved_threshold")?,
            max_waypoints: p.int("max_waypoints")? as usize,
            pose_weight: p.f64("pose_weight")?,
            collision_margin: p.f64("collision_margin")?,
            gripper_closed_position: p.f64("gripper_closed_position")?,
            gripper_max_effort: p.f64("gripper_max_effort")?,
            perception_timeout: secs("perception_timeout")?,
            lookup_timeout: secs("lookup_timeout")?,
            get_demo_timeout: secs("get_demo_timeout")?,
            transfer_timeout: secs("transfer_timeout")?,
            plan_timeout: secs("plan_timeout")?,
            execution_timeout: secs("execution_timeout")?,
            gripper_timeout: secs("gripper_timeout")?,
            server_timeout: secs("server_timeout")?,
            resend_interval: secs("resend_interval")?,
            markers_topic: p.str("markers_topic")?,
        })
    }
}

type ArmClient = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
type GripperClient = ActionClient<GripperCommandGoal, GripperCommandResult, GripperCommandFeedback>;

/// Seconds each phase of one step took (reported in the feedback and the log).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepTimes {
    /// Getting the rope cloud.
    pub perception: f64,
    /// Finding the nearest segment (and fetching it).
    pub lookup: f64,
    /// Transferring the tool poses.
    pub transfer: f64,
    /// Planning (all mini-segments).
    pub planning: f64,
    /// Executing (arms and grippers).
    pub execution: f64,
}

/// How a goal ended well.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Segments executed.
    pub steps: u32,
    /// What the last step did.
    pub message: String,
}

/// A failed goal: the error and how many segments had been executed.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// Why.
    pub error: ExecutorError,
    /// Segments executed before.
    pub steps: u32,
}

/// The executor's DDS side: its clients and the markers publisher.
pub struct Executor {
    config: ExecutorConfig,
    perception: Client<GetRopeCloudRequest, GetRopeCloudResponse>,
    find_nearest: Client<FindNearestDemoRequest, FindNearestDemoResponse>,
    get_demo: Client<GetDemoRequest, GetDemoResponse>,
    transfer: Client<TransferTrajectoryRequest, TransferTrajectoryResponse>,
    plan: Client<PlanFollowTrajectoryRequest, PlanFollowTrajectoryResponse>,
    arm_clients: Vec<ArmClient>,
    gripper_clients: Vec<GripperClient>,
    markers: Option<Publisher<MarkerArray>>,
    rt: NodeRuntime,
}

fn service_client<Q, R>(
    rt: &mut NodeRuntime,
    name: &str,
    ty: &str,
) -> std::result::Result<Client<Q, R>, RuntimeError>
where
    Q: lfd_ros::ros2_client::Message + Clone + 'static,
    R: lfd_ros::ros2_client::Message + 'static,
{
    let n = rt.name(name)?;
    rt.node
        .create_client::<Q, R>(
            ServiceMapping::Enhanced,
            &n,
            &lfd_ros::ros2_client::ServiceTypeName::new("lfd_msgs", ty),
            qos::services(),
            qos::services(),
        )
        .map_err(|e| RuntimeError::Ros(format!("cannot create a client of {name}: {e:?}")))
}

/// Whether the cancel flag is up.
async fn canceled(cancel: &mut watch::Receiver<bool>) {
    loop {
        if *cancel.borrow_and_update() {
            return;
        }
        if cancel.changed().await.is_err() {
            // The sender is gone: nobody can cancel any more.
            futures::future::pending::<()>().await;
        }
    }
}

fn now_secs(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

impl Executor {
    /// Creates the clients on the node of `rt` (which the executor keeps).
    ///
    /// # Errors
    /// A client, action client or publisher cannot be created (e.g. an invalid name).
    pub fn new(
        mut rt: NodeRuntime,
        config: ExecutorConfig,
    ) -> std::result::Result<Self, RuntimeError> {
        let r = &mut rt;
        let perception = service_client(r, &config.perception_service, "GetRopeCloud")?;
        let find_nearest = service_client(r, &config.find_nearest_service, "FindNearestDemo")?;
        let get_demo = service_client(r, &config.get_demo_service, "GetDemo")?;
        let transfer = service_client(r, &config.transfer_service, "TransferTrajectory")?;
        let plan = service_client(r, &config.plan_service, "PlanFollowTrajectory")?;
        let mapping = r.config.service_mapping;
        let mut arm_clients = Vec::new();
        let mut gripper_clients = Vec::new();
        for a in &config.arms {
            let n = r.name(&a.arm_action)?;
            arm_clients.push(
                r.node
                    .create_action_client(
                        mapping,
                        &n,
                        &ActionTypeName::new("control_msgs", "FollowJointTrajectory"),
                        lfd_ros::action::client_qos(),
                    )
                    .map_err(|e| {
                        RuntimeError::Ros(format!(
                            "cannot create a client of {}: {e:?}",
                            a.arm_action
                        ))
                    })?,
            );
            let n = r.name(&a.gripper_action)?;
            gripper_clients.push(
                r.node
                    .create_action_client(
                        mapping,
                        &n,
                        &ActionTypeName::new("control_msgs", "GripperCommand"),
                        lfd_ros::action::client_qos(),
                    )
                    .map_err(|e| {
                        RuntimeError::Ros(format!(
                            "cannot create a client of {}: {e:?}",
                            a.gripper_action
                        ))
                    })?,
            );
        }
        let markers = if config.markers_topic.is_empty() {
            None
        } else {
            let name = if let Some(base) = config.markers_topic.strip_prefix("~/") {
                r.private_name(base)?
            } else {
                r.name(&config.markers_topic)?
            };
            let topic = r
                .node
                .create_topic(
                    &name,
                    lfd_ros::ros2_client::MessageTypeName::new("visualization_msgs", "MarkerArray"),
                    &qos::latched(),
                )
                .map_err(|e| {
                    RuntimeError::Ros(format!("cannot create the markers topic: {e:?}"))
                })?;
            Some(r.node.create_publisher(&topic, None).map_err(|e| {
                RuntimeError::Ros(format!("cannot create the markers publisher: {e:?}"))
            })?)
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
        })
    }

    /// The settings.
    pub fn config(&self) -> &ExecutorConfig {
        &self.config
    }

    /// Checks a goal before it is accepted.
    ///
    /// # Errors
    /// A message saying what is wrong.
    pub fn check_goal(&self, goal: &ExecuteTaskGoal) -> std::result::Result<(), String> {
        if goal.task.chars().any(char::is_control) {
            return Err(format!("task {:?} contains control characters", goal.task));
        }
        Ok(())
    }

    /// Runs one goal: the policy loop until a "done" segment, the step limit, an error or a
    /// cancel. Feedback goes to `feedback`.
    ///
    /// # Errors
    /// The [`Failure`]: the error (with its result code) and the steps executed before.
    pub async fn run_goal(
        &self,
        goal: &ExecuteTaskGoal,
        mut cancel: watch::Receiver<bool>,
        feedback: mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> std::result::Result<Outcome, Failure> {
        let limit = if goal.step_limit == 0 {
            self.config.step_limit
        } else {
            goal.step_limit
        };
        let mut steps = 0u32;
        let mut grippers: Vec<Option<f64>> = vec![None; self.config.arms.len()];
        for step in 0..limit {
            let fut = self.step(goal, step, &mut grippers, &mut cancel, &feedback);
            match fut.await {
                Ok(StepEnd::Done(message)) => return Ok(Outcome { steps, message }),
                Ok(StepEnd::ExecutedDone(message)) => {
                    return Ok(Outcome {
                        steps: steps + 1,
                        message,
                    })
                }
                Ok(StepEnd::Continue) => steps += 1,
                Err(error) => return Err(Failure { error, steps }),
            }
        }
        Err(Failure {
            error: ExecutorError::StepLimit(steps),
            steps,
        })
    }

    /// A query with a deadline, resent while unanswered, abandoned on cancel.
    async fn query<Q, R>(
        &self,
        client: &Client<Q, R>,
        req: Q,
        timeout: Duration,
        cancel: &mut watch::Receiver<bool>,
    ) -> Result<std::result::Result<R, String>>
    where
        Q: lfd_ros::ros2_client::Message + Clone + 'static,
        R: lfd_ros::ros2_client::Message + 'static,
    {
        tokio::select! {
            r = lfd_ros::call::call_resending(client, req, timeout, self.config.resend_interval) => {
                Ok(r.map_err(|e| match e {
                    RuntimeError::Timeout(s) => format!("no reply within {s} s"),
                    other => other.to_string(),
                }))
            }
            _ = canceled(cancel) => Err(ExecutorError::Canceled),
        }
    }

    async fn step(
        &self,
        goal: &ExecuteTaskGoal,
        step: u32,
        grippers: &mut [Option<f64>],
        cancel: &mut watch::Receiver<bool>,
        feedback: &mpsc::UnboundedSender<ExecuteTaskFeedback>,
    ) -> Result<StepEnd> {
        let c = &self.config;
        let mut times = StepTimes::default();
        let mut fb = ExecuteTaskFeedback {
            step,
            phase: "look".into(),
            ..Default::default()
        };
        let send = |fb: &ExecuteTaskFeedback, times: &StepTimes| {
            let mut f = fb.clone();
            f.perception_time = times.perception;
            f.lookup_time = times.lookup;
            f.transfer_time = times.transfer;
            f.planning_time = times.planning;
            f.execution_time = times.execution;
            let _ = feedback.send(f);
        };
        send(&fb, &times);

        // 1. Look.
        let t = Instant::now();
        let rope = self
            .query(
                &self.perception,
                GetRopeCloudRequest {
                    timeout: c.perception_timeout.as_secs_f64() * 0.8,
                },
                c.perception_timeout,
                cancel,
            )
            .await?
            .map_err(|e| {
                ExecutorError::Perception(format!("{} did not answer: {e}", c.perception_service))
            })?;
        times.perception = now_secs(t);
        if !rope.success {
            return Err(ExecutorError::Perception(rope.message));
        }
        let scene = rope.cloud;
        log::info!(
            "step {step}: looked at the camera frame of {:.3} s ({} rope points)",
            scene.header.stamp.as_nanos() as f64 * 1e-9,
            rope.num_points
        );

        // 2. Select: the nearest segment by registration cost (eq. 12).
        fb.phase = "select".into();
        send(&fb, &times);
        let t = Instant::now();
        let ranked = self
            .query(
                &self.find_nearest,
                FindNearestDemoRequest {
                    scene: scene.clone(),
                    // Room to pass over the "done" states of up to 15 demonstrations (see
                    // `done_max_cost`), and small enough for one reply without DATA_FRAG.
                    top_k: 16,
                    task: goal.task.clone(),
                },
                c.lookup_timeout,
                cancel,
            )
            .await?
            .map_err(|e| {
                ExecutorError::NoDemo(format!("{} did not answer: {e}", c.find_nearest_service))
            })?;
        if !ranked.success {
            return Err(ExecutorError::NoDemo(ranked.message));
        }
        let ranking = Candidate::from_lists(
            &ranked.demo_ids,
            &ranked.segment_indices,
            &ranked.costs,
            &ranked.is_done,
        );
        let choice = choose(&ranking, c.done_max_cost, &goal.task)?;
        for d in &choice.passed_over {
            log::warn!(
                "step {step}: passing over {} segment {}, a \"done\" state at cost {:.3e} (above done_max_cost {:.3e}): the rope does not match it",
                d.demo_id,
                d.segment_index,
                d.cost,
                c.done_max_cost
            );
        }
        let Candidate {
            demo_id,
            segment_index,
            cost,
            is_done,
        } = choice.chosen;
        fb.demo_id = demo_id.clone();
        fb.segment_index = segment_index;
        fb.cost = cost;
        // The runners-up, for the log (the passed-over "done" states among them).
        let chosen_at = choice.passed_over.len();
        let alternatives: Vec<String> = ranking
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != chosen_at)
            .take(3)
            .map(|(_, a)| format!("{}/{} {:.2e}", a.demo_id, a.segment_index, a.cost))
            .collect();
        log::info!(
            "step {step}: chose {demo_id} segment {segment_index} cost {cost:.2e}{}{}",
            if is_done { " (done)" } else { "" },
            if alternatives.is_empty() {
                String::new()
            } else {
                format!("; next {}", alternatives.join(", "))
            }
        );
        let seg = self
            .query(
                &self.get_demo,
                GetDemoRequest {
                    demo_id: demo_id.clone(),
                    segment_index,
                },
                c.get_demo_timeout,
                cancel,
            )
            .await?
            .map_err(|e| {
                ExecutorError::NoDemo(format!("{} did not answer: {e}", c.get_demo_service))
            })?;
        times.lookup = now_secs(t);
        if !seg.success {
            return Err(ExecutorError::NoDemo(format!(
                "{demo_id} segment {segment_index}: {}",
                seg.message
            )));
        }
        let motion = DemoMotion::from_response(&seg)?;
        let mini = split_mini_segments(&motion, &c.arms, c.closed_below, c.moved_threshold);
        fb.mini_segments = mini.len() as u32;
        if is_done && mini.iter().all(|m| !m.moving.iter().any(|&x| x)) {
            fb.phase = "done".into();
            send(&fb, &times);
            return Ok(StepEnd::Done(format!(
                "the nearest segment ({demo_id} segment {segment_index}, cost {cost:.2e}) is a \"done\" state"
            )));
        }

        // 3. Transfer the tool poses (eq. 3–4).
        fb.phase = "transfer".into();
        send(&fb, &times);
        let t = Instant::now();
        let frames: Vec<usize> = (0..motion.tool_frames.len()).collect();
        let req = TransferTrajectoryRequest {
            use_transform: false,
            source: seg.look_cloud.clone(),
            target: scene.clone(),
            params: RegistrationParams {
                setting: c.transfer_setting.clone(),
                rot_reg: c.transfer_rot_reg,
                ..Default::default()
            },
            trajectories: frames
                .iter()
                .map(|&f| PoseArray {
                    header: Header {
                        frame_id: motion.frame_id.clone(),
                        ..Default::default()
                    },
                    poses: motion.tool_poses_ft[f].clone(),
                })
                .collect(),
            arm_names: motion.tool_frames.clone(),
            ..Default::default()
        };
        let tr = self
            .query(&self.transfer, req, c.transfer_timeout, cancel)
            .await?
            .map_err(|e| {
                ExecutorError::Transfer(format!("{} did not answer: {e}", c.transfer_service))
            })?;
        times.transfer = now_secs(t);
        if !tr.success {
            return Err(ExecutorError::Transfer(tr.message));
        }
        if tr.trajectories.len() != frames.len()
            || tr
                .trajectories
                .iter()
                .any(|p| p.poses.len() != motion.len())
        {
            return Err(ExecutorError::Transfer(format!(
                "the transfer returned {} trajectories for {} tool frames of {} poses",
                tr.trajectories.len(),
                frames.len(),
                motion.len()
            )));
        }
        let transferred: Vec<Vec<Pose>> = tr.trajectories.into_iter().map(|p| p.poses).collect();
        self.publish_markers(&scene, &seg.look_cloud, &motion, &transferred);

        // 4. Mini-segments: grippers as demonstrated, then plan and execute the moving arms.
        for (k, m) in mini.iter().enumerate() {
            fb.mini_segment = k as u32;
            for (i, arm) in c.arms.iter().enumerate() {
                let Some(closed) = m.closed[i] else { continue };
                let was_closed = grippers[i].map(|p| p < c.closed_below);
                if was_closed == Some(closed) || (was_closed.is_none() && !closed) {
                    continue;
                }
                if let Some(f) = motion.tool_index(arm) {
                    let (d, p) = (
                        &motion.tool_poses_ft[f][m.start].position,
                        &transferred[f][m.start].position,
                    );
                    log::info!(
                        "step {step}: mini-segment {k}: {} gripper {} at ({:.3}, {:.3}, {:.3}) (demonstration: ({:.3}, {:.3}, {:.3}))",
                        arm.name,
                        if closed { "closes" } else { "opens" },
                        p.x, p.y, p.z, d.x, d.y, d.z
                    );
                }
            }
            let t = Instant::now();
            self.set_grippers(m, grippers, cancel).await?;
            times.execution += now_secs(t);
            let moving = m.moving_arms(&c.arms);
            if moving.is_empty() {
                continue;
            }
            fb.phase = "plan".into();
            send(&fb, &times);
            let t = Instant::now();
            let idx = waypoints(&motion.times_t, m.start, m.end, c.max_waypoints);
            let req = plan_request(
                &motion,
                &transferred,
                &moving,
                &idx,
                c.pose_weight,
                c.collision_margin,
            )?;
            let plan = self
                .query(&self.plan, req, c.plan_timeout, cancel)
                .await?
                .map_err(|e| {
                    ExecutorError::Planning(format!("{} did not answer: {e}", c.plan_service))
                })?;
            times.planning += now_secs(t);
            if !plan.success {
                return Err(ExecutorError::Planning(format!(
                    "mini-segment {k} of {demo_id} segment {segment_index}: {}",
                    plan.message
                )));
            }
            fb.phase = "execute".into();
            fb.planned = plan.trajectory.clone();
            send(&fb, &times);
            let t = Instant::now();
            let r = self.execute_arms(&moving, &plan.trajectory, cancel).await;
            times.execution += now_secs(t);
            r?;
        }
        fb.phase = if is_done { "done" } else { "execute" }.into();
        send(&fb, &times);
        log::info!(
            "step {step}: executed {demo_id} segment {segment_index} (cost {cost:.2e}, {} mini-segments): perception {:.3} s, lookup {:.3} s, transfer {:.3} s, planning {:.3} s, execution {:.3} s",
            mini.len(),
            times.perception,
            times.lookup,
            times.transfer,
            times.planning,
            times.execution
        );
        if is_done {
            Ok(StepEnd::ExecutedDone(format!(
                "executed the \"done\" segment {demo_id} segment {segment_index}"
            )))
        } else {
            Ok(StepEnd::Continue)
        }
    }

    /// Commands every gripper whose demonstrated state differs from the last command, all at
    /// once, and waits for them.
    async fn set_grippers(
        &self,
        m: &MiniSegment,
        last: &mut [Option<f64>],
        cancel: &mut watch::Receiver<bool>,
    ) -> Result<()> {
        let c = &self.config;
        let mut jobs = Vec::new();
        for (i, arm) in c.arms.iter().enumerate() {
            let Some(closed) = m.closed[i] else { continue };
            let target = if closed {
                c.gripper_closed_position
            } else {
                m.opening[i].max(c.closed_below)
            };
            if last[i].is_some_and(|p| (p - target).abs() < 1e-4) {
                continue;
            }
            jobs.push((
                i,
                arm,
                target,
                if closed { c.gripper_max_effort } else { 0.0 },
            ));
        }
        if jobs.is_empty() {
            return Ok(());
        }
        let futs = jobs.iter().map(|&(i, arm, position, max_effort)| {
            let client = &self.gripper_clients[i];
            async move {
                lfd_ros::action::wait_for_server(client, &self.rt.node, c.server_timeout)
                    .await
                    .map_err(|_| {
                        format!(
                            "{} not found within {} s",
                            arm.gripper_action,
                            c.server_timeout.as_secs_f64()
                        )
                    })?;
                let goal = GripperCommandGoal {
                    command: GripperCommand {
                        position,
                        max_effort,
                    },
                };
                let (_, status, result) = lfd_ros::action::send_goal_and_wait(
                    client,
                    goal,
                    c.server_timeout,
                    c.gripper_timeout,
                )
                .await
                .map_err(|e| format!("{}: {e}", arm.gripper_action))?;
                match status {
                    GoalStatusEnum::Succeeded => Ok(()),
                    GoalStatusEnum::Aborted if result.stalled => Ok(()),
                    other => Err(format!(
                        "{} ended {other:?} at position {:.4} m",
                        arm.gripper_action, result.position
                    )),
                }
            }
        });
        let results = tokio::select! {
            r = join_all(futs) => r,
            _ = canceled(cancel) => return Err(ExecutorError::Canceled),
        };
        for ((i, _, target, _), r) in jobs.iter().zip(results) {
            r.map_err(ExecutorError::Execution)?;
            last[*i] = Some(*target);
        }
        Ok(())
    }

    /// Sends each moving arm its part of `plan` at once and waits for all; on cancel, on a
    /// timeout or when one arm fails, the other arms' goals are canceled so the robot stops.
    /// Every arm's server is found and every goal built before any is sent, and the goals go
    /// out together, not each after the previous one's acceptance: the arms then start within
    /// the simulator's lockstep start window however slowly a goal response comes back.
    async fn execute_arms(
        &self,
        arms: &[&ArmConfig],
        plan: &JointTrajectory,
        cancel: &mut watch::Receiver<bool>,
    ) -> Result<()> {
        let c = &self.config;
        let wait = Duration::from_secs_f64(duration(plan)) + c.execution_timeout;
        let mut goals: Vec<(usize, FollowJointTrajectoryGoal)> = Vec::new();
        for arm in arms {
            let i = c
                .arms
                .iter()
                .position(|a| a.name == arm.name)
                .ok_or_else(|| ExecutorError::Execution(format!("unknown arm {:?}", arm.name)))?;
            let traj = arm_trajectory(plan, arm)?;
            let client = &self.arm_clients[i];
            let found = tokio::select! {
                r = lfd_ros::action::wait_for_server(client, &self.rt.node, c.server_timeout) => r,
                _ = canceled(cancel) => return Err(ExecutorError::Canceled),
            };
            if found.is_err() {
                return Err(ExecutorError::Execution(format!(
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
        let responses = join_all(goals.into_iter().map(|(i, goal)| async move {
            let client = &self.arm_clients[i];
            let resp = tokio::time::timeout(c.server_timeout, client.async_send_goal(goal)).await;
            (i, resp)
        }))
        .await;
        let mut sent: Vec<(usize, GoalId)> = Vec::new();
        let mut failures: Vec<String> = Vec::new();
        for (i, resp) in responses {
            let action = &c.arms[i].arm_action;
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
            return Err(ExecutorError::Execution(failures.join("; ")));
        }
        let results = sent.iter().map(|&(i, id)| {
            let client = &self.arm_clients[i];
            let name = &c.arms[i].arm_action;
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
        let outcome = tokio::select! {
            r = tokio::time::timeout(wait, join_all(results)) => r,
            _ = canceled(cancel) => {
                self.cancel_goals(&sent).await;
                return Err(ExecutorError::Canceled);
            }
        };
        match outcome {
            Err(_) => {
                self.cancel_goals(&sent).await;
                Err(ExecutorError::Execution(format!(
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
                    Err(ExecutorError::Execution(errors.join("; ")))
                }
            }
        }
    }

    /// Cancels driver goals (best effort, each waiting at most `server_timeout`).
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
                        "cannot cancel the goal on {}",
                        self.config.arms[i].arm_action
                    );
                }
            }
        });
        join_all(futs).await;
    }

    /// Publishes the step's picture: scene (red), the demonstration's look cloud (blue), the
    /// demonstrated tool paths (blue lines) and the transferred ones (green lines).
    fn publish_markers(
        &self,
        scene: &PointCloud2,
        look: &PointCloud2,
        motion: &DemoMotion,
        transferred: &[Vec<Pose>],
    ) {
        let Some(publisher) = &self.markers else {
            return;
        };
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
                cloud_points(look),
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

    /// Cancels every goal this executor may have running on the arm drivers (cancel-all on
    /// each arm's action server), so the robot stops. Used at shutdown.
    pub async fn stop_arms(&self) {
        for (i, client) in self.arm_clients.iter().enumerate() {
            let r = tokio::time::timeout(
                self.config.server_timeout,
                client.async_cancel_goal(
                    GoalId::ZERO,
                    lfd_ros::ros2_client::builtin_interfaces::Time::ZERO,
                ),
            )
            .await;
            if !matches!(r, Ok(Ok(_))) {
                log::warn!(
                    "cannot cancel the goals on {}",
                    self.config.arms[i].arm_action
                );
            }
        }
    }
}

/// How a step ended.
enum StepEnd {
    /// The nearest segment is a "done" state without motion: nothing executed.
    Done(String),
    /// A segment marked "done" was executed.
    ExecutedDone(String),
    /// A segment was executed; go on.
    Continue,
}

//! The demonstrator over DDS (feature `node`): [`DdsBackend`] drives `sim_node` as a PR2
//! driver's client does (FollowJointTrajectory and GripperCommand goals, `/joint_states`) and
//! sees the rope as a person would (`/sim/get_rope`); [`run_session`] sets start states up
//! (`/sim/reset`, `/sim/perturb`), records through `/demo_library/record` (LOOK, START, the
//! script, then STOP or CANCEL) and asks the judge (`/sim/judge_knot`).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::control_msgs::{FollowJointTrajectory, GripperCommandAction};
use lfd_msgs::control_msgs::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
    GripperCommand, GripperCommandFeedback, GripperCommandGoal, GripperCommandResult,
};
use lfd_msgs::lfd::{DeleteDemo, ListDemos, RecordDemo};
use lfd_msgs::lfd::{
    DeleteDemoRequest, DeleteDemoResponse, ListDemosRequest, ListDemosResponse, RecordDemoRequest,
    RecordDemoResponse,
};
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::sim::{SimGetRope, SimJudgeKnot, SimPerturb, SimReset, SimStep};
use lfd_msgs::sim::{
    SimGetRopeRequest, SimGetRopeResponse, SimJudgeKnotRequest, SimJudgeKnotResponse,
    SimPerturbRequest, SimPerturbResponse, SimResetRequest, SimResetResponse, SimStepRequest,
    SimStepResponse,
};
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_ros::ros2_client::action::{ActionClient, GoalStatusEnum};
use lfd_ros::ros2_client::Client;
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, Params, RuntimeError};
use nalgebra::Vector3;

use crate::backend::{ArmTrajectory, RobotBackend, RopeState, Verdict};
use crate::error::DemoError;

type Fjt = ActionClient<
    FollowJointTrajectoryGoal,
    FollowJointTrajectoryResult,
    FollowJointTrajectoryFeedback,
>;
type Grip = ActionClient<GripperCommandGoal, GripperCommandResult, GripperCommandFeedback>;

/// The demonstrator's parameters (`config/demonstrator.yaml`).
pub fn specs() -> Vec<ParamSpec> {
    let s = |v: &str| ParamValue::String(v.into());
    vec![
        ParamSpec::new("demos", ParamValue::Integer(1), "K, the knot demonstrations to record (--demos)")
            .range(0.0, 1000.0),
        ParamSpec::new("seed", ParamValue::Integer(1), "seed of the start-state variation and the camera (--seed)"),
        ParamSpec::new("variation", s("moved"), "start states after the first (standard) one: none, moved (≤ 2 cm / 3 cm / 8°), perturbed (the paper's protocol) (--variation)")
            .one_of(&["none", "moved", "perturbed"]),
        ParamSpec::new("perturb_distance", ParamValue::Double(0.02), "d_pert (m) of variation perturbed")
            .range(0.0, 0.2),
        ParamSpec::new("record_recovery", ParamValue::Bool(false), "also record one recovery demonstration (--recovery)"),
        ParamSpec::new("max_attempts", ParamValue::Integer(3), "attempts per demonstration (a failed knot is cancelled and tried again from a new start state)")
            .range(1.0, 100.0),
        ParamSpec::new("task", s("overhand_knot"), "task name given to LOOK"),
        ParamSpec::new("urdf_path", s("urdf/pr2.urdf"), "the robot model (relative to the working directory)"),
        ParamSpec::new("sim_namespace", s("/sim"), "the sim node's services: <ns>/reset, perturb, get_rope, judge_knot"),
        ParamSpec::new("record_service", s("/demo_library/record"), "lfd_msgs/srv/RecordDemo"),
        ParamSpec::new("list_service", s("/demo_library/list"), "lfd_msgs/srv/ListDemos (first contact with the library)"),
        ParamSpec::new("joint_states_topic", s("/joint_states"), "sensor_msgs/JointState"),
        ParamSpec::new("arm_actions", ParamValue::StringArray(vec!["/l_arm_controller/follow_joint_trajectory".into(), "/r_arm_controller/follow_joint_trajectory".into()]), "FollowJointTrajectory of the left and right arm")
            .length(2),
        ParamSpec::new("gripper_actions", ParamValue::StringArray(vec!["/l_gripper_controller/gripper_cmd".into(), "/r_gripper_controller/gripper_cmd".into()]), "GripperCommand of the left and right gripper")
            .length(2),
        ParamSpec::new("discovery_timeout", ParamValue::Double(30.0), "seconds to wait for each service and action server at start")
            .range(0.1, 3600.0),
        ParamSpec::new("service_timeout", ParamValue::Double(30.0), "seconds for a service reply (reset, perturb, get_rope, judge, record)")
            .range(0.1, 3600.0),
        ParamSpec::new("resend_interval", ParamValue::Double(1.0), "seconds between resends of idempotent queries")
            .range(0.01, 60.0),
        ParamSpec::new("goal_timeout", ParamValue::Double(10.0), "seconds for an action server to accept a goal")
            .range(0.1, 3600.0),
        ParamSpec::new("trajectory_timeout", ParamValue::Double(30.0), "seconds a trajectory's result may come after its nominal duration (wall clock)")
            .range(0.1, 3600.0),
        ParamSpec::new("gripper_timeout", ParamValue::Double(20.0), "seconds for a gripper command's result")
            .range(0.1, 3600.0),
        ParamSpec::new("joint_state_timeout", ParamValue::Double(10.0), "seconds to wait for a fresh /joint_states message")
            .range(0.1, 3600.0),
        ParamSpec::new("settle_time", ParamValue::Double(0.5), "simulated seconds the rope settles after a reset or perturbation")
            .range(0.0, 60.0),
    ]
}

/// Timeouts of the DDS calls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// Discovery of each server.
    pub discovery: Duration,
    /// A service reply.
    pub service: Duration,
    /// Between resends of idempotent queries.
    pub resend: Duration,
    /// Goal acceptance.
    pub goal: Duration,
    /// A trajectory result beyond its duration.
    pub trajectory: Duration,
    /// A gripper result.
    pub gripper: Duration,
    /// A fresh joint state.
    pub joint_state: Duration,
}

fn secs(p: &Params, name: &str) -> Result<Duration, RuntimeError> {
    Ok(Duration::from_secs_f64(p.f64(name)?))
}

impl Timeouts {
    /// From the parameters.
    ///
    /// # Errors
    /// A missing parameter.
    pub fn from_params(p: &Params) -> Result<Self, RuntimeError> {
        Ok(Self {
            discovery: secs(p, "discovery_timeout")?,
            service: secs(p, "service_timeout")?,
            resend: secs(p, "resend_interval")?,
            goal: secs(p, "goal_timeout")?,
            trajectory: secs(p, "trajectory_timeout")?,
            gripper: secs(p, "gripper_timeout")?,
            joint_state: secs(p, "joint_state_timeout")?,
        })
    }
}

fn ros(what: &str) -> impl Fn(RuntimeError) -> DemoError + '_ {
    move |e| DemoError::Backend(format!("{what}: {e}"))
}

fn dur(t: f64) -> RosDuration {
    let t = t.max(0.0);
    RosDuration {
        sec: t.floor() as i32,
        nanosec: ((t - t.floor()) * 1e9).min(999_999_999.0) as u32,
    }
}

#[derive(Debug, Default)]
struct Latest {
    count: u64,
    msg: Option<JointState>,
}

/// [`RobotBackend`] over DDS. Its methods block on the runtime handle it was made with, so it
/// must be used from a thread outside the runtime (e.g. `tokio::task::spawn_blocking`).
pub struct DdsBackend {
    handle: tokio::runtime::Handle,
    model: RobotModel,
    latest: Arc<Mutex<Latest>>,
    arms: [Fjt; 2],
    grippers: [Grip; 2],
    get_rope: Client<SimGetRopeRequest, SimGetRopeResponse>,
    judge: Client<SimJudgeKnotRequest, SimJudgeKnotResponse>,
    step: Client<SimStepRequest, SimStepResponse>,
    /// The configuration after the last successful trajectories (the arms hold their goal
    /// there): used instead of waiting for the next /joint_states message.
    known: Option<Vec<f64>>,
    /// Timeouts.
    pub timeouts: Timeouts,
}

impl std::fmt::Debug for DdsBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdsBackend")
            .field("timeouts", &self.timeouts)
            .finish_non_exhaustive()
    }
}

/// The services the session uses besides the backend's.
pub struct Services {
    reset: Client<SimResetRequest, SimResetResponse>,
    perturb: Client<SimPerturbRequest, SimPerturbResponse>,
    record: Client<RecordDemoRequest, RecordDemoResponse>,
    list: Client<ListDemosRequest, ListDemosResponse>,
    delete: Client<DeleteDemoRequest, DeleteDemoResponse>,
}

fn lock(m: &Mutex<Latest>) -> std::sync::MutexGuard<'_, Latest> {
    match m.lock() {
        Ok(g) => g,
        Err(p) => p.into_inner(),
    }
}

/// Creates the backend and the session's clients on `rt`'s node, subscribes to the joint
/// states and waits (bounded) for every server.
///
/// # Errors
/// A client cannot be created or a server is not found within `discovery_timeout`.
pub async fn connect(
    rt: &mut NodeRuntime,
    model: RobotModel,
) -> Result<(DdsBackend, Services), RuntimeError> {
    let p = &rt.params;
    let timeouts = Timeouts::from_params(p)?;
    let ns = p.str("sim_namespace")?;
    let ns = ns.trim_end_matches('/').to_string();
    let record_name = p.str("record_service")?;
    let list_name = p.str("list_service")?;
    let js_name = p.str("joint_states_topic")?;
    let arm_names = p.str_array("arm_actions")?;
    let grip_names = p.str_array("gripper_actions")?;
    let reset = rt.client::<SimReset>(&format!("{ns}/reset"))?;
    let perturb = rt.client::<SimPerturb>(&format!("{ns}/perturb"))?;
    let get_rope = rt.client::<SimGetRope>(&format!("{ns}/get_rope"))?;
    let step = rt.client::<SimStep>(&format!("{ns}/step"))?;
    let judge = rt.client::<SimJudgeKnot>(&format!("{ns}/judge_knot"))?;
    let record = rt.client::<RecordDemo>(&record_name)?;
    let list = rt.client::<ListDemos>(&list_name)?;
    let delete_name = list_name
        .rsplit_once('/')
        .map(|(ns, _)| format!("{ns}/delete"))
        .unwrap_or_else(|| "/demo_library/delete".into());
    let delete = rt.client::<DeleteDemo>(&delete_name)?;
    let mut arms = Vec::new();
    for n in &arm_names {
        arms.push(rt.action_client::<FollowJointTrajectory>(n)?);
    }
    let mut grippers = Vec::new();
    for n in &grip_names {
        grippers.push(rt.action_client::<GripperCommandAction>(n)?);
    }
    let sub = rt.subscription::<JointState>(&js_name, &qos::reliable())?;
    let latest = Arc::new(Mutex::new(Latest::default()));
    let l2 = latest.clone();
    tokio::spawn(async move {
        let mut stream = Box::pin(sub.async_stream());
        while let Some(m) = stream.next().await {
            if let Ok((msg, _)) = m {
                let mut g = lock(&l2);
                g.count += 1;
                g.msg = Some(msg);
            }
        }
    });
    let [l_arm, r_arm]: [Fjt; 2] = arms.try_into().map_err(|_| RuntimeError::Parameter {
        message: "arm_actions needs 2 names".into(),
    })?;
    let [l_grip, r_grip]: [Grip; 2] = grippers.try_into().map_err(|_| RuntimeError::Parameter {
        message: "gripper_actions needs 2 names".into(),
    })?;
    let wait = |what: String| {
        move |_| {
            RuntimeError::Ros(format!(
                "{what} was not found within {:.0} s",
                timeouts.discovery.as_secs_f64()
            ))
        }
    };
    let looking = std::time::Instant::now();
    // All four at once; a failure names every server not found.
    let node = &rt.node;
    let unfound = |r: Result<(), RuntimeError>, n: &str| r.err().map(|_| n.to_string());
    let (a, b, c, d) = futures::join!(
        lfd_ros::action::wait_for_server(&l_arm, node, timeouts.discovery),
        lfd_ros::action::wait_for_server(&r_arm, node, timeouts.discovery),
        lfd_ros::action::wait_for_server(&l_grip, node, timeouts.discovery),
        lfd_ros::action::wait_for_server(&r_grip, node, timeouts.discovery),
    );
    let missing: Vec<String> = [
        unfound(a, &arm_names[0]),
        unfound(b, &arm_names[1]),
        unfound(c, &grip_names[0]),
        unfound(d, &grip_names[1]),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !missing.is_empty() {
        let (noun, verb) = if missing.len() == 1 {
            ("server", "was")
        } else {
            ("servers", "were")
        };
        return Err(RuntimeError::Ros(format!(
            "the action {noun} {} {verb} not found within {:.0} s",
            missing.join(", "),
            timeouts.discovery.as_secs_f64()
        )));
    }
    log::info!(
        "found the arm and gripper action servers in {:.2} s",
        looking.elapsed().as_secs_f64()
    );
    // First contact by idempotent queries (discovery is asymmetric).
    lfd_ros::call::call_resending(
        &get_rope,
        SimGetRopeRequest::default(),
        timeouts.discovery,
        timeouts.resend,
    )
    .await
    .map_err(wait(format!("{ns}/get_rope")))?;
    lfd_ros::call::call_resending(
        &list,
        ListDemosRequest::default(),
        timeouts.discovery,
        timeouts.resend,
    )
    .await
    .map_err(wait(list_name.clone()))?;
    let backend = DdsBackend {
        handle: tokio::runtime::Handle::current(),
        model,
        latest,
        arms: [l_arm, r_arm],
        grippers: [l_grip, r_grip],
        get_rope,
        judge,
        step,
        known: None,
        timeouts,
    };
    Ok((
        backend,
        Services {
            reset,
            perturb,
            record,
            list,
            delete,
        },
    ))
}

impl DdsBackend {
    /// Forgets the configuration the arms were left in (after a reset moved them).
    pub fn forget(&mut self) {
        self.known = None;
    }

    /// The rope as the sim node reports it (with its simulated time).
    ///
    /// # Errors
    /// No reply within the service timeout.
    pub fn rope_now(&self) -> Result<SimGetRopeResponse, DemoError> {
        self.handle
            .block_on(lfd_ros::call::call_resending(
                &self.get_rope,
                SimGetRopeRequest::default(),
                self.timeouts.service,
                self.timeouts.resend,
            ))
            .map_err(ros("get_rope"))
    }
}

impl RobotBackend for DdsBackend {
    fn joint_positions(&mut self) -> Result<Vec<f64>, DemoError> {
        if let Some(q) = &self.known {
            return Ok(q.clone());
        }
        // A message that arrived after this call: the state after whatever came before.
        let seen = lock(&self.latest).count;
        let t0 = Instant::now();
        loop {
            {
                let g = lock(&self.latest);
                if g.count > seen {
                    if let Some(m) = &g.msg {
                        let base = self.model.zero_configuration();
                        return self
                            .model
                            .configuration_from_names(&base, &m.name, &m.position)
                            .map_err(|e| DemoError::Backend(format!("/joint_states: {e}")));
                    }
                }
            }
            if t0.elapsed() > self.timeouts.joint_state {
                return Err(DemoError::Timeout {
                    what: "a /joint_states message".into(),
                    seconds: self.timeouts.joint_state.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn rope(&mut self) -> Result<RopeState, DemoError> {
        let r = self.rope_now()?;
        Ok(RopeState {
            nodes: r
                .nodes
                .iter()
                .map(|p| Vector3::new(p.x, p.y, p.z))
                .collect(),
            radius: r.radius,
            held: [
                r.held_left.iter().map(|&i| i as usize).collect(),
                r.held_right.iter().map(|&i| i as usize).collect(),
            ],
        })
    }

    fn follow(&mut self, trajectories: &[ArmTrajectory]) -> Result<(), DemoError> {
        // Where the arms will hold: the start configuration with each goal's last point.
        let start = self.joint_positions()?;
        self.known = None;
        let mut end = start;
        for tr in trajectories {
            if let Some(last) = tr.trajectory.points.last() {
                end = self
                    .model
                    .configuration_from_names(&end, &tr.trajectory.joint_names, &last.positions)
                    .map_err(|e| DemoError::Backend(e.to_string()))?;
            }
        }
        let t = self.timeouts;
        let arms = &self.arms;
        self.handle.block_on(async {
            let goals = trajectories.iter().map(|tr| {
                let longest = tr.trajectory.points.last().map_or(0.0, |p| p.time);
                let goal = FollowJointTrajectoryGoal {
                    trajectory: JointTrajectory {
                        joint_names: tr.trajectory.joint_names.clone(),
                        points: tr
                            .trajectory
                            .points
                            .iter()
                            .map(|p| JointTrajectoryPoint {
                                positions: p.positions.clone(),
                                velocities: p.velocities.clone(),
                                time_from_start: dur(p.time),
                                ..JointTrajectoryPoint::default()
                            })
                            .collect(),
                        ..JointTrajectory::default()
                    },
                    ..FollowJointTrajectoryGoal::default()
                };
                let arm = tr.arm;
                async move {
                    let r = lfd_ros::action::send_goal_and_wait(
                        &arms[arm],
                        goal,
                        t.goal,
                        t.trajectory + Duration::from_secs_f64(longest),
                    )
                    .await;
                    (arm, r)
                }
            });
            for (arm, r) in futures::future::join_all(goals).await {
                let (_, status, result) = r.map_err(|e| DemoError::Trajectory {
                    arm,
                    code: -100,
                    message: e.to_string(),
                })?;
                if status != GoalStatusEnum::Succeeded || result.error_code != 0 {
                    return Err(DemoError::Trajectory {
                        arm,
                        code: result.error_code,
                        message: format!("{status:?}: {}", result.error_string),
                    });
                }
            }
            Ok(())
        })?;
        self.known = Some(end);
        Ok(())
    }

    fn gripper(&mut self, gripper: Arm, position: f64) -> Result<(), DemoError> {
        let g = gripper;
        let goal = GripperCommandGoal {
            command: GripperCommand {
                position,
                max_effort: 0.0,
            },
        };
        let (_, status, _) = self
            .handle
            .block_on(lfd_ros::action::send_goal_and_wait(
                &self.grippers[g],
                goal,
                self.timeouts.goal,
                self.timeouts.gripper,
            ))
            .map_err(ros("gripper command"))?;
        if status != GoalStatusEnum::Succeeded {
            return Err(DemoError::Backend(format!(
                "gripper {g} to {position} m ended {status:?}"
            )));
        }
        Ok(())
    }

    fn wait(&mut self, seconds: f64) -> Result<(), DemoError> {
        if seconds <= 0.0 {
            return Ok(());
        }
        // The demonstrator lets simulated time pass by asking the sim to advance it (a person
        // waiting for the rope to settle): this works whether the sim runs on its own or stands
        // still while idle (`freeze_when_idle`). Not idempotent, so sent once after a query.
        self.rope_now()?;
        let r = self
            .handle
            .block_on(lfd_ros::call::call(
                &self.step,
                SimStepRequest { duration: seconds },
                self.timeouts.service + Duration::from_secs_f64(seconds * 10.0),
            ))
            .map_err(ros("step"))?;
        if !r.success {
            return Err(DemoError::Script(format!(
                "the sim refused to step: {}",
                r.message
            )));
        }
        Ok(())
    }

    fn judge(&mut self) -> Result<Verdict, DemoError> {
        let r = self
            .handle
            .block_on(lfd_ros::call::call_resending(
                &self.judge,
                SimJudgeKnotRequest::default(),
                self.timeouts.service,
                self.timeouts.resend,
            ))
            .map_err(ros("judge_knot"))?;
        refused("judge_knot", r.success, &r.message)?;
        Ok(Verdict {
            kind: r.kind,
            crossings: r.crossings as usize,
            determinant: r.determinant,
        })
    }
}

/// [`DemoError::Backend`] "`what`: `message`" for a reply that says it failed.
fn refused(what: &str, success: bool, message: &str) -> Result<(), DemoError> {
    if success {
        Ok(())
    } else {
        Err(DemoError::Backend(format!("{what}: {message}")))
    }
}

impl Services {
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        command: u8,
        task: &str,
        is_done: bool,
        is_recovery: bool,
        note: &str,
    ) -> Result<RecordDemoResponse, DemoError> {
        let req = RecordDemoRequest {
            command,
            task: task.into(),
            is_done,
            is_recovery,
            note: note.into(),
        };
        let what = ["LOOK", "START", "STOP", "CANCEL"]
            .get(command as usize)
            .copied()
            .unwrap_or("?");
        // Not idempotent: sent once (first contact was made by a ListDemos query).
        let r = handle
            .block_on(lfd_ros::call::call(&self.record, req, t.service))
            .map_err(|e| DemoError::Backend(format!("record {what}: {e}")))?;
        refused(&format!("record {what}"), r.success, &r.message)?;
        Ok(r)
    }

    /// Deletes a demonstration (the stored segments of a failed attempt).
    ///
    /// # Errors
    /// No reply, or the library refused.
    pub fn delete(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        demo_id: &str,
    ) -> Result<(), DemoError> {
        let req = DeleteDemoRequest {
            demo_id: demo_id.into(),
        };
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.delete,
                req,
                t.service,
                t.resend,
            ))
            .map_err(|e| DemoError::Backend(format!("delete {demo_id}: {e}")))?;
        refused(&format!("delete {demo_id}"), r.success, &r.message)?;
        Ok(())
    }

    /// Resets the scene with the rope along `shape` and `seed`.
    ///
    /// # Errors
    /// No reply, or the sim refused.
    pub fn reset(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        shape: &[[f64; 3]],
        seed: i64,
    ) -> Result<(), DemoError> {
        let req = SimResetRequest::along(shape, seed);
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.reset,
                req,
                t.service,
                t.resend,
            ))
            .map_err(ros("reset"))?;
        refused("reset", r.success, &r.message)?;
        Ok(())
    }

    /// The paper's perturbation (sent once: it is not idempotent).
    ///
    /// # Errors
    /// No reply, or the sim refused.
    pub fn perturb(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        distance: f64,
        seed: i64,
    ) -> Result<(), DemoError> {
        let req = SimPerturbRequest {
            distance,
            points: 5,
            seed,
            settle_time: 0.0,
        };
        let r = handle
            .block_on(lfd_ros::call::call(&self.perturb, req, t.service))
            .map_err(ros("perturb"))?;
        refused("perturb", r.success, &r.message)?;
        Ok(())
    }

    /// The segments the library holds of demonstration `id`.
    ///
    /// # Errors
    /// No reply.
    pub fn segments_of(
        &self,
        handle: &tokio::runtime::Handle,
        t: &Timeouts,
        id: &str,
    ) -> Result<Vec<lfd_msgs::lfd::DemoSegment>, DemoError> {
        let r = handle
            .block_on(lfd_ros::call::call_resending(
                &self.list,
                ListDemosRequest::default(),
                t.service,
                t.resend,
            ))
            .map_err(ros("list"))?;
        Ok(r.segments.into_iter().filter(|s| s.id == id).collect())
    }
}

/// How often a failed LOOK is sent again.
pub const LOOK_TRIES: usize = 3;

/// One recorded (or dropped) demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOutcome {
    /// The library's id ("" if none was given).
    pub id: String,
    /// Segments stored.
    pub segments: u32,
    /// The judge's verdict, or "recovery".
    pub verdict: String,
    /// Whether it was kept.
    pub kept: bool,
    /// Attempt number (1-based).
    pub attempt: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Why it was dropped, if it was.
    pub note: String,
}

/// Decides, from the script's result (and the backend, e.g. the judge), whether to keep a
/// demonstration, and its verdict.
pub type Decide<'a> = dyn FnMut(
        &mut DdsBackend,
        &Result<crate::execute::RunReport, DemoError>,
    ) -> Result<(bool, String), DemoError>
    + 'a;

/// Records one demonstration: LOOK, START, `script` through `hands`, then `decide` (on the
/// script's result) says whether to STOP (with is_done, is_recovery) or CANCEL.
///
/// # Errors
/// Recording calls that fail (a failed script is a CANCEL, not an error).
#[allow(clippy::too_many_arguments)]
pub fn record_demo(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    task: &str,
    script: &mut dyn crate::execute::Script,
    recovery: bool,
    attempt: usize,
    decide: &mut Decide<'_>,
) -> Result<DemoOutcome, DemoError> {
    let t0 = Instant::now();
    let handle = hands.backend.handle.clone();
    let t = hands.backend.timeouts;
    // A LOOK that failed (no camera frame yet, perception busy) stored nothing: try again.
    let mut look = services.record(&handle, &t, RecordDemoRequest::LOOK, task, false, false, "");
    for _ in 1..LOOK_TRIES {
        if look.is_ok() {
            break;
        }
        look = services.record(&handle, &t, RecordDemoRequest::LOOK, task, false, false, "");
    }
    let look = look?;
    services.record(&handle, &t, RecordDemoRequest::START, "", false, false, "")?;
    // A new recorded segment wherever both hands are empty between phases, as a person would
    // do it: arms out of the camera's view, STOP, LOOK (the rope as it lies now), START. (A
    // look taken by the library right after a release would see the arms over the rope.)
    let mut rounds = 0u32;
    let mut new_round = |h: &mut crate::execute::Demonstrator<DdsBackend>,
                         _phase: usize,
                         rope: &crate::backend::RopeState|
     -> Result<(), DemoError> {
        // (A recovery is one corrective motion: one segment.)
        if recovery || !(rope.held[0].is_empty() && rope.held[1].is_empty()) {
            return Ok(());
        }
        h.park()?;
        if let (Some(a), Some(b)) = (rope.nodes.first(), rope.nodes.last()) {
            log::info!(
                "segment {rounds} ends; rope ends at ({:.3}, {:.3}, {:.3}) and ({:.3}, {:.3}, {:.3})",
                a.x, a.y, a.z, b.x, b.y, b.z
            );
        }
        services.record(
            &handle,
            &t,
            RecordDemoRequest::STOP,
            "",
            false,
            recovery,
            "",
        )?;
        rounds += 1;
        let mut look = services.record(&handle, &t, RecordDemoRequest::LOOK, "", false, false, "");
        for _ in 1..LOOK_TRIES {
            if look.is_ok() {
                break;
            }
            look = services.record(&handle, &t, RecordDemoRequest::LOOK, "", false, false, "");
        }
        look?;
        services.record(&handle, &t, RecordDemoRequest::START, "", false, false, "")?;
        Ok(())
    };
    let run = hands.run_with(script, &mut new_round);
    let (keep, verdict) = decide(&mut hands.backend, &run)?;
    if keep {
        let note = if recovery {
            "simulated demonstrator: recovery"
        } else {
            "simulated demonstrator: overhand knot"
        };
        let r = services.record(
            &handle,
            &t,
            RecordDemoRequest::STOP,
            "",
            !recovery,
            recovery,
            note,
        )?;
        Ok(DemoOutcome {
            id: r.demo_id,
            segments: r.segments_recorded,
            verdict,
            kept: true,
            attempt,
            seconds: t0.elapsed().as_secs_f64(),
            note: String::new(),
        })
    } else {
        // Best effort: a round may have failed between its STOP and START (nothing to cancel).
        if let Err(e) =
            services.record(&handle, &t, RecordDemoRequest::CANCEL, "", false, false, "")
        {
            log::warn!("{e}");
        }
        if rounds > 0 {
            // Segments of this attempt already stored: a failed demonstration is not kept.
            services.delete(&handle, &t, &look.demo_id)?;
        }
        // The arms may have stopped anywhere: back home for the next attempt.
        let note = match &run {
            Err(e) => e.to_string(),
            Ok(_) => String::new(),
        };
        let _ = hands.park();
        Ok(DemoOutcome {
            id: look.demo_id,
            segments: 0,
            verdict,
            kept: false,
            attempt,
            seconds: t0.elapsed().as_secs_f64(),
            note,
        })
    }
}

/// What a session records.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    /// Knot demonstrations to record.
    pub demos: usize,
    /// Seed of the start states.
    pub seed: u64,
    /// "none", "moved" or "perturbed".
    pub variation: String,
    /// d_pert of "perturbed" (m).
    pub perturb_distance: f64,
    /// Also record one recovery demonstration.
    pub record_recovery: bool,
    /// Attempts per demonstration.
    pub max_attempts: usize,
    /// Task name.
    pub task: String,
    /// Simulated seconds of settling after a reset or perturbation.
    pub settle_time: f64,
}

impl SessionConfig {
    /// From the parameters.
    ///
    /// # Errors
    /// A missing parameter.
    pub fn from_params(p: &Params) -> Result<Self, RuntimeError> {
        Ok(Self {
            demos: p.int("demos")?.max(0) as usize,
            seed: p.int("seed")? as u64,
            variation: p.str("variation")?,
            perturb_distance: p.f64("perturb_distance")?,
            record_recovery: p.bool("record_recovery")?,
            max_attempts: p.int("max_attempts")?.max(1) as usize,
            task: p.str("task")?,
            settle_time: p.f64("settle_time")?,
        })
    }
}

/// The failure state the recovery demonstration starts from: the standard rope moved 5 cm to
/// the left, turned −0.12 rad and bunched by 8 cm drags (seed 2), as in the in-process test.
pub const RECOVERY_FAILURE: (crate::scenes::StartState, f64, i64) = (
    crate::scenes::StartState::Moved {
        dx: 0.0,
        dy: 0.05,
        angle: -0.12,
    },
    0.08,
    2,
);

fn set_up(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    start: &crate::scenes::StartState,
    extra_perturbation: Option<(f64, i64)>,
    seed: i64,
    settle: f64,
) -> Result<(), DemoError> {
    let handle = hands.backend.handle.clone();
    let t = hands.backend.timeouts;
    let rope = hands.backend.rope_now()?;
    let length: f64 = rope
        .nodes
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
        })
        .sum();
    let shape = start.shape(&crate::scenes::StartLayout::default(), length, rope.radius);
    services.reset(&handle, &t, &shape, seed)?;
    hands.backend.forget();
    if let Some((p, s)) = start.perturbation() {
        services.perturb(&handle, &t, p.distance, s as i64)?;
    }
    if let Some((d, s)) = extra_perturbation {
        services.perturb(&handle, &t, d, s)?;
    }
    hands.backend.wait(settle)
}

/// Records the session: `demos` knot demonstrations (each from the next start state of the
/// series; a knot the judge does not call a trefoil is cancelled and tried again from a new
/// start, up to `max_attempts`), then optionally one recovery demonstration. `report` is
/// called after every attempt.
///
/// # Errors
/// A recording call failed, or a demonstration had no success in `max_attempts`.
pub fn run_session(
    hands: &mut crate::execute::Demonstrator<DdsBackend>,
    services: &Services,
    cfg: &SessionConfig,
    report: &mut dyn FnMut(&DemoOutcome),
) -> Result<Vec<DemoOutcome>, DemoError> {
    use crate::execute::RunReport;
    let mut kept = Vec::new();
    for k in 0..cfg.demos {
        let mut done = false;
        for attempt in 1..=cfg.max_attempts {
            let index = k + cfg.demos * (attempt - 1);
            let start = crate::scenes::StartState::series(
                &cfg.variation,
                index,
                cfg.seed,
                cfg.perturb_distance,
            )
            .map_err(|reason| DemoError::BadParameter {
                name: "variation".into(),
                reason,
            })?;
            set_up(
                hands,
                services,
                &start,
                None,
                cfg.seed as i64,
                cfg.settle_time,
            )?;
            let mut script = crate::overhand::OverhandScript::new(Default::default());
            let mut decide = |b: &mut DdsBackend, run: &Result<RunReport, DemoError>| {
                if run.is_err() {
                    return Ok((false, "failed".to_string()));
                }
                let v = b.judge()?;
                Ok((v.is_trefoil(), v.kind))
            };
            let out = record_demo(
                hands,
                services,
                &cfg.task,
                &mut script,
                false,
                attempt,
                &mut decide,
            )?;
            report(&out);
            if out.kept {
                kept.push(out);
                done = true;
                break;
            }
        }
        if !done {
            return Err(DemoError::Script(format!(
                "demonstration {} was not tied in {} attempt(s)",
                k + 1,
                cfg.max_attempts
            )));
        }
    }
    if cfg.record_recovery {
        let (start, d, s) = RECOVERY_FAILURE;
        set_up(
            hands,
            services,
            &start,
            Some((d, s)),
            cfg.seed as i64,
            cfg.settle_time,
        )?;
        let layout = crate::scenes::StartLayout::default();
        let mut script = crate::recovery::RecoveryScript::new(layout);
        let mut decide = |b: &mut DdsBackend, run: &Result<RunReport, DemoError>| {
            if run.is_err() {
                return Ok((false, "failed".to_string()));
            }
            let rope = b.rope()?;
            let off = rope
                .nodes
                .iter()
                .map(|p| (p.x - layout.start[0]).abs())
                .fold(0.0, f64::max);
            Ok((off < 0.03, "recovery".to_string()))
        };
        let out = record_demo(
            hands,
            services,
            &cfg.task,
            &mut script,
            true,
            1,
            &mut decide,
        )?;
        report(&out);
        if !out.kept {
            return Err(DemoError::Script(format!(
                "the recovery did not lay the rope back: {}",
                out.note
            )));
        }
        kept.push(out);
    }
    Ok(kept)
}

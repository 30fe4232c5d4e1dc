//! The demonstrator over DDS (feature `node`): its parameters, and [`DdsBackend`], which
//! drives `sim_node` as a PR2 driver's client does (FollowJointTrajectory and GripperCommand
//! goals, `/joint_states`) and sees the rope as a person would (`/sim/get_rope`). The
//! recording session over it is [`crate::session`].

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
use crate::error::DemonstratorError;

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
        ParamSpec::new("variation", s("moved"), "start states after the first (standard) one: none, moved (shifted up to 2 cm in x and 3 cm in y and turned up to 8°, drawn from seed), perturbed (the paper's protocol, perturb_distance); or layouts: every demonstration from its own start layout (lfd layouts: seed, seed + 1, ...), laid straight first and that recorded as a corrective segment (--variation)")
            .one_of(&["none", "moved", "perturbed", "layouts"]),
        ParamSpec::new("perturb_distance", ParamValue::Double(0.02), "d_pert (m) of variation perturbed")
            .range(0.0, 0.2),
        ParamSpec::new("record_recovery", ParamValue::Bool(false), "also record one recovery demonstration, marked is_recovery and not is_done (--recovery)"),
        ParamSpec::new("recovery_states", ParamValue::StringArray(vec![]), "with record_recovery, also one straightening (is_recovery) from each of these failure states: polyline files of the rope (x y z per line, m), as /sim/reset reads them"),
        ParamSpec::new("short_ends", ParamValue::Integer(0), "with record_recovery, also K corrective segments for an end too short (paper Fig. 4): the rope moved as variation moved draws it, its loop laid with too little tail (not recorded), then the end drawn out to where the knot's loop lays it (recorded, is_recovery) (--short-ends)")
            .range(0.0, 1000.0),
        ParamSpec::new("max_attempts", ParamValue::Integer(3), "attempts per demonstration: a knot the judge does not call a trefoil is cancelled and tried again from a new start state")
            .range(1.0, 100.0),
        ParamSpec::new("task", s("overhand_knot"), "task name given to LOOK"),
        ParamSpec::new("urdf_path", s("urdf/pr2.urdf"), "the robot model (relative to the working directory)"),
        ParamSpec::new("sim_namespace", s("/sim"), "the sim node's services: <ns>/reset, perturb, get_rope, judge_knot"),
        ParamSpec::new("record_service", s("/demo_library/record"), "the demo library's lfd_msgs/srv/RecordDemo service"),
        ParamSpec::new("list_service", s("/demo_library/list"), "the demo library's lfd_msgs/srv/ListDemos service (the first contact with the library)"),
        ParamSpec::new("joint_states_topic", s("/joint_states"), "robot joint states (sensor_msgs/JointState)"),
        ParamSpec::new("arm_actions", ParamValue::StringArray(lfd_robot::pr2::names(&Arm::BOTH, Arm::arm_controller)), "FollowJointTrajectory servers of the left and right arm, in that order")
            .length(2),
        ParamSpec::new("gripper_actions", ParamValue::StringArray(lfd_robot::pr2::names(&Arm::BOTH, Arm::gripper_controller)), "GripperCommand servers of the left and right gripper, in that order")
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

pub(crate) fn ros(what: &str) -> impl Fn(RuntimeError) -> DemonstratorError + '_ {
    move |e| DemonstratorError::Backend(format!("{what}: {e}"))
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
    pub(crate) handle: tokio::runtime::Handle,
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
    pub(crate) reset: Client<SimResetRequest, SimResetResponse>,
    pub(crate) perturb: Client<SimPerturbRequest, SimPerturbResponse>,
    pub(crate) record: Client<RecordDemoRequest, RecordDemoResponse>,
    pub(crate) list: Client<ListDemosRequest, ListDemosResponse>,
    pub(crate) delete: Client<DeleteDemoRequest, DeleteDemoResponse>,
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
    pub fn rope_now(&self) -> Result<SimGetRopeResponse, DemonstratorError> {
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
    fn joint_positions(&mut self) -> Result<Vec<f64>, DemonstratorError> {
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
                            .map_err(|e| {
                                DemonstratorError::Backend(format!("/joint_states: {e}"))
                            });
                    }
                }
            }
            if t0.elapsed() > self.timeouts.joint_state {
                return Err(DemonstratorError::Timeout {
                    what: "a /joint_states message".into(),
                    seconds: self.timeouts.joint_state.as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn rope(&mut self) -> Result<RopeState, DemonstratorError> {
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

    fn follow(&mut self, trajectories: &[ArmTrajectory]) -> Result<(), DemonstratorError> {
        // Where the arms will hold: the start configuration with each goal's last point.
        let start = self.joint_positions()?;
        self.known = None;
        let mut end = start;
        for tr in trajectories {
            if let Some(last) = tr.trajectory.points.last() {
                end = self
                    .model
                    .configuration_from_names(&end, &tr.trajectory.joint_names, &last.positions)
                    .map_err(|e| DemonstratorError::Backend(e.to_string()))?;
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
                let (_, status, result) = r.map_err(|e| DemonstratorError::Trajectory {
                    arm,
                    code: -100,
                    message: e.to_string(),
                })?;
                if status != GoalStatusEnum::Succeeded || result.error_code != 0 {
                    return Err(DemonstratorError::Trajectory {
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

    fn gripper(&mut self, gripper: Arm, position: f64) -> Result<(), DemonstratorError> {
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
            return Err(DemonstratorError::Backend(format!(
                "gripper {g} to {position} m ended {status:?}"
            )));
        }
        Ok(())
    }

    fn wait(&mut self, seconds: f64) -> Result<(), DemonstratorError> {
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
            return Err(DemonstratorError::Script(format!(
                "the sim refused to step: {}",
                r.message
            )));
        }
        Ok(())
    }

    fn judge(&mut self) -> Result<Verdict, DemonstratorError> {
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
            tightened_kind: r.tightened_kind,
        })
    }
}

/// [`DemonstratorError::Backend`] "`what`: `message`" for a reply that says it failed.
pub(crate) fn refused(what: &str, success: bool, message: &str) -> Result<(), DemonstratorError> {
    if success {
        Ok(())
    } else {
        Err(DemonstratorError::Backend(format!("{what}: {message}")))
    }
}

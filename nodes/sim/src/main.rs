//! The `sim` node: the simulated PR2 stand-in, looking to the rest like a PR2 driver.
//!
//! Publishes `/joint_states`, `/tf`, `/tf_static`, `robot_description` (latched), `/clock`
//! (simulated time) and the head camera's organized XYZRGB cloud (default
//! `/head_mount_kinect/depth_registered/points`); serves
//! `control_msgs/action/FollowJointTrajectory` at `/{r,l}_arm_controller/follow_joint_trajectory`
//! and `control_msgs/action/GripperCommand` at `/{r,l}_gripper_controller/gripper_cmd`; and the
//! services `~/reset`, `~/perturb`, `~/step`, `~/get_rope`, `~/judge_knot` (lfd_msgs/srv/Sim*)
//! and `~/pause` (std_srvs/SetBool).
//!
//! ```text
//! sim_node [--help-params] [--ros-args --params-file config/sim.yaml -p name:=value]
//! ```

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use futures::stream::FuturesUnordered;
use futures::StreamExt;
use lfd_msgs::control_msgs::{
    FollowJointTrajectory, FollowJointTrajectoryGoal, FollowJointTrajectoryResult,
    GripperCommandAction, GripperCommandGoal,
};
use lfd_msgs::sensor_msgs::{JointState, PointCloud2};
use lfd_msgs::sim::{
    Clock, SimGetRope, SimJudgeKnot, SimPerturb, SimReset, SimStep, SimStepResponse, StringMsg,
};
use lfd_msgs::std_srvs::{SetBool, SetBoolResponse};
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_ros::ros2_client::action::{AsyncActionServer, ExecutingGoalHandle, GoalEndStatus};
use lfd_ros::{qos, ActionServerOf, NodeRuntime, RosArgs, RuntimeError};
use lfd_sim::node;
use lfd_sim::robot::ArmStatus;
use lfd_sim::scenario::read_polyline;
use lfd_sim::sim::Sim;

fn main() -> ExitCode {
    lfd_ros::run_node(
        "sim",
        "the simulated PR2 stand-in: rope physics, grippers, RGB-D camera, PR2 driver interfaces",
        &node::specs(),
        run,
    )
}

fn ros_err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> RuntimeError + '_ {
    move |e| RuntimeError::Ros(format!("{what}: {e:?}"))
}

struct Shared {
    sim: Mutex<Sim>,
    paused: AtomicBool,
    stop: AtomicBool,
    /// Lockstep: after a command starts the idle robot, time stays frozen until this wall
    /// instant, so that commands sent together (both arms, both grippers) start at the same
    /// simulated time however far apart DDS delivers them.
    hold_until: Mutex<Option<Instant>>,
    /// The start window (`lockstep_start_window`), zero when not in lockstep.
    start_window: Duration,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Sim> {
        match self.sim.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    fn hold(&self) -> MutexGuard<'_, Option<Instant>> {
        match self.hold_until.lock() {
            Ok(g) => g,
            Err(poisoned) => poisoned.into_inner(),
        }
    }

    /// Called before a command starts the robot: opens the start window if it was idle.
    fn starting(&self, sim: &Sim) {
        if !self.start_window.is_zero() && sim.is_idle() {
            let mut h = self.hold();
            if h.is_none_or(|t| Instant::now() >= t) {
                *h = Some(Instant::now() + self.start_window);
            }
        }
    }

    /// True while a start window is open.
    fn held(&self) -> bool {
        self.hold().is_some_and(|t| Instant::now() < t)
    }
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("sim", &node::specs(), &args)?;
    let params = node::sim_params(&rt.params)?;
    let urdf_path = rt.params.str("urdf_path")?;
    let urdf = std::fs::read_to_string(&urdf_path).map_err(|e| RuntimeError::Parameter {
        message: format!("urdf_path {urdf_path:?}: {e}"),
    })?;
    let model = RobotModel::from_urdf_string(&urdf).map_err(|e| RuntimeError::Parameter {
        message: format!("urdf_path {urdf_path:?}: {e}"),
    })?;
    let seed = rt.params.int("seed")?;
    let polyline = rt.params.str("polyline_file")?;
    let sim = if polyline.is_empty() {
        Sim::seeded(params, model, seed as u64)
    } else {
        read_polyline(&polyline).and_then(|shape| Sim::new(params, model, &shape, seed as u64))
    }
    .map_err(|e| RuntimeError::Parameter {
        message: e.to_string(),
    })?;
    let rtf = rt.params.f64("real_time_factor")?;
    let freeze = rt.params.bool("freeze_when_idle")?;
    let js_rate = rt.params.f64("joint_state_rate")?;
    let cam_rate = rt.params.f64("camera_rate")?;
    let cam_topic = rt.params.str("camera_topic")?;
    let perturb_distance = rt.params.f64("perturb_distance")?;
    let perturb_settle = rt.params.f64("perturb_settle_time")?;
    let shared = Arc::new(Shared {
        sim: Mutex::new(sim),
        paused: AtomicBool::new(rt.params.bool("paused")?),
        stop: AtomicBool::new(false),
        hold_until: Mutex::new(None),
        start_window: if freeze {
            Duration::from_secs_f64(rt.params.f64("lockstep_start_window")?)
        } else {
            Duration::ZERO
        },
    });

    // Topics.
    let js_pub = rt.publisher::<JointState>("/joint_states", &qos::reliable())?;
    let tf_pub = rt.publisher::<TFMessage>("/tf", &qos::tf())?;
    let tf_static_pub = rt.publisher::<TFMessage>("/tf_static", &qos::tf_static())?;
    let clock_pub = rt.publisher::<Clock>("/clock", &qos::reliable())?;
    let desc_pub = rt.publisher::<StringMsg>("/robot_description", &qos::latched())?;
    let cloud_pub = rt.publisher::<PointCloud2>(&cam_topic, &qos::sensor_data())?;
    desc_pub
        .publish(StringMsg { data: urdf })
        .map_err(ros_err("cannot publish robot_description"))?;
    {
        let sim = shared.lock();
        let (_, fixed) = node::tf_messages(&sim);
        tf_static_pub
            .publish(fixed)
            .map_err(ros_err("cannot publish /tf_static"))?;
    }

    // The simulation thread: steps in simulated time, paced to the real-time factor, and
    // publishes joint states, TF and the clock each period and the camera at its rate.
    let stepper = {
        let shared = shared.clone();
        std::thread::Builder::new()
            .name("sim-step".into())
            .spawn(move || {
                let period = 1.0 / js_rate;
                let cam_period = if cam_rate > 0.0 {
                    1.0 / cam_rate
                } else {
                    f64::INFINITY
                };
                let mut next_cam = 0.0;
                let mut last_frozen_frame = Instant::now();
                let mut deadline = Instant::now();
                let wall0 = Instant::now();
                let sim0 = shared.lock().time();
                while !shared.stop.load(Ordering::Relaxed) {
                    if shared.paused.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(5));
                        deadline = Instant::now();
                        continue;
                    }
                    // Lockstep (freeze_when_idle): while the robot is idle time stands still
                    // and the frozen scene is published at the wall-clock rates; otherwise one
                    // period is simulated and the camera follows simulated time.
                    let frozen = freeze && (shared.lock().is_idle() || shared.held());
                    let (js, tf, clock, frame) = {
                        let mut sim = shared.lock();
                        if !frozen {
                            sim.step(period);
                        }
                        let (tf, _) = node::tf_messages(&sim);
                        let t = sim.time();
                        let camera_due = if frozen {
                            last_frozen_frame.elapsed().as_secs_f64() >= cam_period
                        } else if t + 1e-9 >= next_cam {
                            next_cam = t + cam_period;
                            true
                        } else {
                            false
                        };
                        let frame = camera_due.then(|| (sim.render(), t));
                        (
                            node::joint_state(&sim),
                            tf,
                            Clock {
                                clock: node::sim_time(t),
                            },
                            frame,
                        )
                    };
                    if frozen && frame.is_some() {
                        last_frozen_frame = Instant::now();
                    }
                    let _ = clock_pub.publish(clock);
                    let _ = js_pub.publish(js);
                    let _ = tf_pub.publish(tf);
                    if let Some((f, t)) = frame {
                        let msg = node::cloud_message(
                            &f,
                            "head_mount_kinect_rgb_optical_frame",
                            node::sim_time(t),
                        );
                        if let Err(e) = cloud_pub.publish(msg) {
                            log::warn!("cannot publish the camera cloud: {e:?}");
                        }
                    }
                    if frozen {
                        std::thread::sleep(Duration::from_secs_f64(period));
                        deadline = Instant::now();
                        continue;
                    }
                    if rtf > 0.0 {
                        deadline += Duration::from_secs_f64(period / rtf);
                        let now = Instant::now();
                        if deadline > now {
                            std::thread::sleep(deadline - now);
                        } else if now - deadline > Duration::from_secs(1) {
                            deadline = now;
                        }
                    }
                }
                let wall = wall0.elapsed().as_secs_f64();
                let simulated = shared.lock().time() - sim0;
                log::info!(
                    "simulated {simulated:.2} s in {wall:.2} s of wall time ({:.2}x real time)",
                    simulated / wall.max(1e-9)
                );
            })
            .map_err(|e| RuntimeError::Ros(format!("cannot start the simulation thread: {e}")))?
    };

    // Action servers.
    let mut tasks = Vec::new();
    for arm in Arm::BOTH {
        let server = rt.action_server::<FollowJointTrajectory>(arm.arm_controller())?;
        tasks.push(tokio::spawn(arm_server(server, shared.clone(), arm)));
        let server = rt.action_server::<GripperCommandAction>(arm.gripper_controller())?;
        tasks.push(tokio::spawn(gripper_server(server, shared.clone(), arm)));
    }

    // Services.
    let reset = rt.server::<SimReset>("~/reset")?;
    let perturb = rt.server::<SimPerturb>("~/perturb")?;
    let step = rt.server::<SimStep>("~/step")?;
    let get_rope = rt.server::<SimGetRope>("~/get_rope")?;
    let judge = rt.server::<SimJudgeKnot>("~/judge_knot")?;
    let pause = rt.server::<SetBool>("~/pause")?;
    log::info!("simulating (real-time factor {rtf}, camera on {cam_topic} at {cam_rate} Hz)");

    let mut reset_rq = reset.receive_request_stream();
    let mut perturb_rq = perturb.receive_request_stream();
    let mut step_rq = step.receive_request_stream();
    let mut rope_rq = get_rope.receive_request_stream();
    let mut judge_rq = judge.receive_request_stream();
    let mut pause_rq = pause.receive_request_stream();
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some(Ok((id, req))) = reset_rq.next() => {
                let resp = tokio::task::block_in_place(|| node::handle_reset(&mut shared.lock(), &req));
                if !resp.success { log::warn!("reset: {}", resp.message); }
                let _ = reset.async_send_response(id, resp).await;
            }
            Some(Ok((id, req))) = perturb_rq.next() => {
                let resp = tokio::task::block_in_place(|| node::handle_perturb(&mut shared.lock(), &req, perturb_distance, perturb_settle));
                if !resp.success { log::warn!("perturb: {}", resp.message); }
                let _ = perturb.async_send_response(id, resp).await;
            }
            Some(Ok((id, req))) = step_rq.next() => {
                let resp = tokio::task::block_in_place(|| {
                    if !(req.duration.is_finite() && req.duration > 0.0 && req.duration <= 600.0) {
                        return SimStepResponse { success: false, message: format!("duration {} s must be in (0, 600]", req.duration), ..SimStepResponse::default() };
                    }
                    let t0 = Instant::now();
                    let mut sim = shared.lock();
                    sim.step(req.duration);
                    SimStepResponse { success: true, message: String::new(), sim_time: sim.time(), wall_time: t0.elapsed().as_secs_f64() }
                });
                let _ = step.async_send_response(id, resp).await;
            }
            Some(Ok((id, _))) = rope_rq.next() => {
                let resp = tokio::task::block_in_place(|| node::handle_get_rope(&shared.lock()));
                let _ = get_rope.async_send_response(id, resp).await;
            }
            Some(Ok((id, _))) = judge_rq.next() => {
                let resp = tokio::task::block_in_place(|| node::handle_judge(&shared.lock()));
                let _ = judge.async_send_response(id, resp).await;
            }
            Some(Ok((id, req))) = pause_rq.next() => {
                shared.paused.store(req.data, Ordering::Relaxed);
                let resp = SetBoolResponse { success: true, message: if req.data { "paused".into() } else { "running".into() } };
                let _ = pause.async_send_response(id, resp).await;
            }
        }
    }
    shared.stop.store(true, Ordering::Relaxed);
    for t in tasks {
        t.abort();
    }
    let _ = stepper.join();
    log::info!("sim node stopped");
    Ok(())
}

type FjtServer = ActionServerOf<FollowJointTrajectory>;
type GripServer = ActionServerOf<GripperCommandAction>;

/// Sends a result, waiting at most 30 s for the client to ask for it.
async fn finish<G, R, F>(
    server: &AsyncActionServer<G, R, F>,
    handle: ExecutingGoalHandle<G>,
    status: GoalEndStatus,
    result: R,
) where
    G: lfd_ros::ros2_client::Message + Clone + 'static,
    R: lfd_ros::ros2_client::Message + Clone + 'static,
    F: lfd_ros::ros2_client::Message + 'static,
{
    if let Err(e) =
        lfd_ros::action::send_result(server, handle, status, result, Duration::from_secs(30)).await
    {
        log::warn!("action result: {e}");
    }
}

async fn arm_server(server: FjtServer, shared: Arc<Shared>, arm: Arm) {
    let mut active: Option<ExecutingGoalHandle<FollowJointTrajectoryGoal>> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(10));
    // Results being handed over: each waits until its client asks (up to 30 s), which must not
    // hold up the next goal, so they run beside the loop.
    let mut finishing = FuturesUnordered::new();
    loop {
        tokio::select! {
            Some(()) = finishing.next(), if !finishing.is_empty() => {}
            new = server.receive_new_goal() => {
                let Ok(handle) = new else { continue };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                let checked = {
                    let sim = shared.lock();
                    node::trajectory_from_goal(&sim, arm, &goal)
                };
                let Ok(accepted) = server.accept_goal(handle).await else { continue };
                let Ok(exec) = server.start_executing_goal(accepted).await else { continue };
                match checked {
                    Err(e) => {
                        log::warn!("arm {arm}: goal rejected ({}): {}", e.code, e.message);
                        finishing.push(finish(&server, exec, GoalEndStatus::Aborted, FollowJointTrajectoryResult { error_code: e.code, error_string: e.message }));
                    }
                    Ok(prepared) => {
                        if let Some(old) = active.take() {
                            finishing.push(finish(&server, old, GoalEndStatus::Aborted, FollowJointTrajectoryResult { error_code: FollowJointTrajectoryResult::SUCCESSFUL, error_string: "preempted by a new goal".into() }));
                        }
                        {
                            let mut sim = shared.lock();
                            shared.starting(&sim);
                            sim.robot.start(prepared);
                        }
                        active = Some(exec);
                    }
                }
            }
            cancel = server.receive_cancel_request() => {
                let Ok(cancel) = cancel else { continue };
                let ours: Vec<_> = active.iter().map(|h| h.goal_id()).filter(|id| cancel.contains_goal(id)).collect();
                let _ = server.respond_to_cancel_requests(&cancel, ours.clone().into_iter()).await;
                if !ours.is_empty() {
                    {
                        shared.lock().robot.cancel(arm);
                    }
                    if let Some(h) = active.take() {
                        finishing.push(finish(&server, h, GoalEndStatus::Canceled, FollowJointTrajectoryResult { error_code: FollowJointTrajectoryResult::SUCCESSFUL, error_string: "canceled".into() }));
                    }
                }
            }
            _ = tick.tick(), if active.is_some() => {
                let done = {
                    let mut sim = shared.lock();
                    match sim.robot.status(arm) {
                        ArmStatus::Done(_) => sim.robot.take_result(arm),
                        _ => None,
                    }
                };
                if let Some(r) = done {
                    let Some(h) = active.take() else { continue };
                    match r {
                        Ok(()) => finishing.push(finish(&server, h, GoalEndStatus::Succeeded, FollowJointTrajectoryResult::default())),
                        Err(e) => finishing.push(finish(&server, h, GoalEndStatus::Aborted, FollowJointTrajectoryResult { error_code: e.code, error_string: e.message })),
                    }
                }
            }
        }
    }
}

async fn gripper_server(server: GripServer, shared: Arc<Shared>, g: Arm) {
    let mut active: Option<(ExecutingGoalHandle<GripperCommandGoal>, f64)> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(10));
    // Results being handed over: each waits until its client asks (up to 30 s), which must not
    // hold up the next goal, so they run beside the loop.
    let mut finishing = FuturesUnordered::new();
    loop {
        tokio::select! {
            Some(()) = finishing.next(), if !finishing.is_empty() => {}
            new = server.receive_new_goal() => {
                let Ok(handle) = new else { continue };
                let Some(goal) = server.get_new_goal(handle) else { continue };
                let Ok(accepted) = server.accept_goal(handle).await else { continue };
                let Ok(exec) = server.start_executing_goal(accepted).await else { continue };
                let c = goal.command;
                if !(c.position.is_finite() && c.max_effort.is_finite()) {
                    let r = node::gripper_result(&shared.lock(), g, c.position);
                    finishing.push(finish(&server, exec, GoalEndStatus::Aborted, r));
                    continue;
                }
                let out = {
                    let mut sim = shared.lock();
                    shared.starting(&sim);
                    sim.command_gripper(g, c.position, c.max_effort)
                };
                if let Some(grasp) = &out.grasp {
                    if grasp.nodes.is_empty() {
                        // Where the rope was: the nearest node in the gripper's frame (x
                        // along the fingers, y between the jaws, z across the fingers).
                        let sim = shared.lock();
                        let gr = &sim.world.grippers[g];
                        let nearest = sim
                            .world
                            .rope
                            .x
                            .iter()
                            .enumerate()
                            .map(|(k, p)| {
                                (k, gr.pose.inverse_transform_point(&(*p).into()).coords)
                            })
                            .min_by(|a, b| a.1.norm().total_cmp(&b.1.norm()));
                        match nearest {
                            Some((k, l)) => log::info!(
                                "gripper {g}: closed on nothing (nearest rope node {k} at ({:.3}, {:.3}, {:.3}) m in the gripper frame)",
                                l.x, l.y, l.z
                            ),
                            None => log::info!("gripper {g}: closed on nothing"),
                        }
                    } else {
                        log::info!("gripper {g}: holding rope nodes {:?}", grasp.nodes);
                    }
                }
                if let Some((old, pos)) = active.take() {
                    let r = node::gripper_result(&shared.lock(), g, pos);
                    finishing.push(finish(&server, old, GoalEndStatus::Aborted, r));
                }
                active = Some((exec, c.position));
            }
            _ = tick.tick(), if active.is_some() => {
                let settled = {
                    let sim = shared.lock();
                    let gr = &sim.world.grippers[g];
                    (gr.opening - gr.target_opening).abs() < 1e-6
                };
                if settled {
                    if let Some((h, pos)) = active.take() {
                        let r = node::gripper_result(&shared.lock(), g, pos);
                        finishing.push(finish(&server, h, GoalEndStatus::Succeeded, r));
                    }
                }
            }
        }
    }
}

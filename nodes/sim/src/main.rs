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

use std::future::pending;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures::StreamExt;
use lfd_msgs::control_msgs::{FollowJointTrajectory, GripperCommandAction};
use lfd_msgs::sensor_msgs::{JointState, PointCloud2};
use lfd_msgs::sim::{
    Clock, SimGetRope, SimJudgeKnot, SimPerturb, SimReset, SimStep, SimStepResponse, StringMsg,
};
use lfd_msgs::std_srvs::{SetBool, SetBoolResponse};
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_robot::pr2::Arm;
use lfd_robot::RobotModel;
use lfd_ros::goals::serve_goals;
use lfd_ros::{qos, NodeRuntime, RosArgs, RuntimeError};
use lfd_sim::driver::{ArmGoals, GripperGoals, Shared};
use lfd_sim::node;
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
    let start_window = if freeze {
        Duration::from_secs_f64(rt.params.f64("lockstep_start_window")?)
    } else {
        Duration::ZERO
    };
    let shared = Arc::new(Shared::new(sim, rt.params.bool("paused")?, start_window));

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
        let goals = ArmGoals {
            shared: shared.clone(),
            arm,
        };
        tasks.push(tokio::spawn(async move {
            serve_goals::<FollowJointTrajectory, _>(&server, &goals, pending()).await
        }));
        let server = rt.action_server::<GripperCommandAction>(arm.gripper_controller())?;
        let goals = GripperGoals {
            shared: shared.clone(),
            arm,
        };
        tasks.push(tokio::spawn(async move {
            serve_goals::<GripperCommandAction, _>(&server, &goals, pending()).await
        }));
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

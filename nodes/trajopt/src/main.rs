//! The `trajopt` node: serves `~/plan_follow_trajectory` (lfd_msgs/srv/PlanFollowTrajectory),
//! keeping the latest robot configuration from `/joint_states` (sensor_msgs/JointState). The
//! robot model is the URDF file of the `robot_description` parameter (relative paths from
//! the working directory), replaced by any URDF that arrives on the latched
//! `robot_description_topic` (std_msgs/String; empty name = off); the table and other boxes
//! come from parameters.
//!
//! ```text
//! trajopt_node [--help-params] [--ros-args --params-file config/trajopt.yaml -p name:=value]
//! ```

use lfd_robot::pr2::Arm;
use std::process::ExitCode;
use std::sync::{Arc, RwLock};

use futures::StreamExt;
use lfd_msgs::lfd::{PlanFollowTrajectory, PlanFollowTrajectoryResponse};
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::sim::StringMsg;
use lfd_robot::RobotModel;
use lfd_ros::workers::{max_concurrent_spec, panicked, Workers};
use lfd_ros::{qos, NodeRuntime, ParamSpec, ParamValue, RosArgs, RuntimeError};
use lfd_trajopt::node::{
    configuration_from_joint_state, handle_plan, obstacles_from_params, plan_limits, Planner,
};
use lfd_trajopt::ScoOptions;

fn specs() -> Vec<ParamSpec> {
    let d = ScoOptions::default();
    vec![
        ParamSpec::new(
            "robot_description",
            ParamValue::String("urdf/pr2.urdf".into()),
            "URDF file of the robot (relative to the working directory)",
        ),
        ParamSpec::new(
            "robot_description_topic",
            ParamValue::String("/robot_description".into()),
            "latched std_msgs/String topic with a URDF that replaces the file's model (empty = off)",
        ),
        ParamSpec::new(
            "arm_base_link",
            ParamValue::String("torso_lift_link".into()),
            "link the arm chains start from (the joints above it are not planned)",
        ),
        ParamSpec::new(
            "right_tool_link",
            ParamValue::String(Arm::Right.tool_frame().into()),
            "tool link of the arm named \"right\"",
        ),
        ParamSpec::new(
            "left_tool_link",
            ParamValue::String(Arm::Left.tool_frame().into()),
            "tool link of the arm named \"left\"",
        ),
        ParamSpec::new(
            "joint_states_topic",
            ParamValue::String("/joint_states".into()),
            "sensor_msgs/JointState topic with the current robot configuration",
        ),
        ParamSpec::new(
            "pose_weight",
            ParamValue::Double(d.pose_weight),
            "mu, the weight of the L1 pose error when a request gives 0",
        )
        .range(1e-6, 1e9),
        ParamSpec::new(
            "collision_margin",
            ParamValue::Double(d.collision_margin),
            "d_safe in metres when a request gives 0",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "self_collision",
            ParamValue::Bool(d.self_collision),
            "also keep d_safe between one arm and the other arm or the head (the simulated launches turn it off: the simulator does not collide the arms, and the simulated knot brings a hand within a few mm of the other arm)",
        ),
        ParamSpec::new(
            "collision_check_distance",
            ParamValue::Double(d.collision_check_distance),
            "contacts up to d_safe + this (m) enter the linearization",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "max_qp_solves",
            ParamValue::Integer(d.max_qp_solves as i64),
            "most QPs per request when a request gives max_iterations 0",
        )
        .range(1.0, 10000.0),
        ParamSpec::new(
            "max_waypoints",
            ParamValue::Integer(2000),
            "most waypoints a request may plan, given and after resampling; more are refused at once (the knot's segments send 40 and plan at most 166)",
        )
        .range(2.0, 100000.0),
        ParamSpec::new(
            "max_iterations",
            ParamValue::Integer(1000),
            "most QPs a request may ask for in max_iterations; more are refused at once",
        )
        .range(1.0, 100000.0),
        max_concurrent_spec(),
        ParamSpec::new(
            "resample_max_step",
            ParamValue::Double(0.03),
            "longest joint-space step of the initial trajectory (rad; every given point is kept, longer steps are cut; 0 = keep its steps); 0.03, finer than rapprentice's 0.1, keeps the plan close to the demonstrated path between waypoints",
        )
        .range(0.0, 10.0),
        ParamSpec::new(
            "min_clearance",
            ParamValue::Double(0.005),
            "a plan that cannot keep the collision margin is still executed when no link comes nearer an obstacle than this (m): a grasp of a rope lying on the table brings the fingertips within a centimetre of it; its reply says collision_margin_reached false (negative: never)",
        )
        .range(-1.0, 1.0),
        ParamSpec::new(
            "velocity_scale",
            ParamValue::Double(1.0),
            "fraction of the URDF velocity limits the retimed trajectory may use",
        )
        .range(1e-3, 1.0),
        ParamSpec::new(
            "table_center",
            ParamValue::DoubleArray(vec![0.85, 0.0, 0.675]),
            "centre of the table box (x, y, z), robot base frame, metres",
        ),
        ParamSpec::new(
            "table_size",
            ParamValue::DoubleArray(vec![0.8, 1.4, 0.05]),
            "size of the table box (x, y, z), metres; empty = no table",
        ),
        ParamSpec::new(
            "obstacle_centers",
            ParamValue::DoubleArray(vec![]),
            "centres of further boxes, flat [x, y, z, x, y, z, ...], robot base frame, metres",
        ),
        ParamSpec::new(
            "obstacle_sizes",
            ParamValue::DoubleArray(vec![]),
            "sizes of those boxes, flat [sx, sy, sz, ...], metres",
        ),
        ParamSpec::new(
            "print_parameters",
            ParamValue::Bool(false),
            "print the resolved parameters as one JSON line on stdout at start",
        ),
    ]
}

fn main() -> ExitCode {
    lfd_ros::run_node(
        "trajopt_node",
        "trajectory optimization: follow target gripper poses (PlanFollowTrajectory)",
        &specs(),
        run,
    )
}

fn param_err(e: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::Parameter {
        message: e.to_string(),
    }
}

fn planner_from(rt: &NodeRuntime, model: RobotModel) -> Result<Planner, RuntimeError> {
    let p = &rt.params;
    let obstacles = obstacles_from_params(
        &p.f64_array("table_center")?,
        &p.f64_array("table_size")?,
        &p.f64_array("obstacle_centers")?,
        &p.f64_array("obstacle_sizes")?,
    )
    .map_err(param_err)?;
    let options = ScoOptions {
        pose_weight: p.f64("pose_weight")?,
        collision_margin: p.f64("collision_margin")?,
        collision_check_distance: p.f64("collision_check_distance")?,
        self_collision: p.bool("self_collision")?,
        max_qp_solves: usize::try_from(p.int("max_qp_solves")?).map_err(param_err)?,
        ..ScoOptions::default()
    };
    let mut planner = Planner::new(
        model,
        &p.str("arm_base_link")?,
        &p.str("right_tool_link")?,
        &p.str("left_tool_link")?,
        obstacles,
        options,
    )
    .map_err(param_err)?;
    planner.resample_max_step = p.f64("resample_max_step")?;
    planner.velocity_scale = p.f64("velocity_scale")?;
    planner.min_clearance = p.f64("min_clearance")?;
    planner.max_waypoints = usize::try_from(p.int("max_waypoints")?).map_err(param_err)?;
    planner.max_iterations = usize::try_from(p.int("max_iterations")?).map_err(param_err)?;
    Ok(planner)
}

async fn run(args: RosArgs) -> Result<(), RuntimeError> {
    let mut rt = NodeRuntime::start("trajopt", &specs(), &args)?;
    if rt.params.bool("print_parameters")? {
        let json =
            serde_json::to_string(&rt.params).map_err(|e| RuntimeError::Ros(e.to_string()))?;
        println!("parameters: {json}");
    }
    let path = rt.params.str("robot_description")?;
    let model = RobotModel::from_urdf_file(&path)
        .map_err(|e| param_err(format!("robot_description {path:?}: {e}")))?;
    let mut planner = Arc::new(planner_from(&rt, model)?);
    // Plans are made on the blocking pool, `max_concurrent` at a time: a long plan never keeps
    // the node from reading joint states and taking the next request.
    let mut workers = Workers::from_params(&rt.params)?;
    let desc_topic_name = rt.params.str("robot_description_topic")?;
    let descriptions = if desc_topic_name.is_empty() {
        None
    } else {
        Some(rt.subscription::<StringMsg>(&desc_topic_name, &qos::latched())?)
    };
    let mapping = rt.config.service_mapping;
    let srv_name = rt.private_name("plan_follow_trajectory")?;
    let js_name = rt.params.str("joint_states_topic")?;
    let joint_states = rt.subscription::<JointState>(&js_name, &qos::reliable())?;
    let server = rt.server::<PlanFollowTrajectory>("~/plan_follow_trajectory")?;
    log::info!(
        "trajopt: robot {:?} ({} joints, {} obstacles), serving {srv_name:?} ({mapping:?} mapping), joint states from {js_name:?}",
        planner.model.name(),
        planner.model.dof(),
        planner.obstacles.len()
    );
    let mut js_stream = Box::pin(joint_states.async_stream());
    let mut desc_stream = descriptions.as_ref().map(|d| Box::pin(d.async_stream()));
    let mut requests = server.receive_request_stream();
    let mut current: Option<Vec<f64>> = None;
    // The latest configuration, for plans that start after they were queued.
    let state: Arc<RwLock<Option<Vec<f64>>>> = Arc::new(RwLock::new(None));
    let shutdown = lfd_ros::shutdown::signal();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            js = js_stream.next() => match js {
                Some(Ok((msg, _))) => {
                    match configuration_from_joint_state(&planner.model, current.as_deref(), &msg) {
                        Ok(q) => {
                            if let Ok(mut c) = state.write() {
                                *c = Some(q.clone());
                            }
                            current = Some(q);
                        }
                        Err(e) => log::warn!("ignoring a joint state: {e}"),
                    }
                }
                Some(Err(e)) => log::warn!("unreadable joint state: {e:?}"),
                None => break,
            },
            desc = async {
                match desc_stream.as_mut() {
                    Some(s) => s.next().await,
                    None => std::future::pending().await,
                }
            } => match desc {
                Some(Ok((msg, _))) => {
                    match RobotModel::from_urdf_string(&msg.data)
                        .map_err(|e| e.to_string())
                        .and_then(|m| planner_from(&rt, m).map_err(|e| e.to_string()))
                    {
                        Ok(p) => {
                            log::info!("robot model {:?} from the robot description topic ({} joints)", p.model.name(), p.model.dof());
                            planner = Arc::new(p);
                            current = None;
                            if let Ok(mut c) = state.write() {
                                *c = None;
                            }
                        }
                        Err(e) => log::warn!("ignoring the robot description: {e}"),
                    }
                }
                Some(Err(e)) => log::warn!("unreadable robot description: {e:?}"),
                None => desc_stream = None,
            },
            req = requests.next() => match req {
                // Refused at once when over a limit or when the queue is full; else queued, to
                // plan from the joint state of when it starts.
                Some(Ok((id, req))) => match plan_limits(&planner, &req).err().map(|e| e.to_string()).or_else(|| workers.busy()) {
                    Some(message) => {
                        log::warn!("plan_follow_trajectory: {message}");
                        let resp = PlanFollowTrajectoryResponse { success: false, message, ..Default::default() };
                        if let Err(e) = server.async_send_response(id, resp).await {
                            log::error!("plan_follow_trajectory: cannot send the response: {e:?}");
                        }
                    }
                    None => {
                        let (planner, state) = (Arc::clone(&planner), Arc::clone(&state));
                        workers.push(
                            move || {
                                let current = state.read().map_or(None, |c| c.clone());
                                (id, handle_plan(&planner, current.as_deref(), &req))
                            },
                            move |m| {
                                let message = panicked("plan_follow_trajectory", &m);
                                (id, PlanFollowTrajectoryResponse { success: false, message, ..Default::default() })
                            },
                        );
                    }
                },
                Some(Err(e)) => log::warn!("plan_follow_trajectory: unreadable request: {e:?}"),
                None => break,
            },
            done = workers.next() => match done {
                Ok((id, resp)) => {
                    if resp.success {
                        let bytes = lfd_msgs::cdr::try_to_cdr(&resp).map_or(0, |b| b.len());
                        log::info!("plan_follow_trajectory: {} ({bytes} bytes)", resp.message);
                    } else {
                        log::warn!("plan_follow_trajectory: {}", resp.message);
                    }
                    if let Err(e) = server.async_send_response(id, resp).await {
                        log::error!("plan_follow_trajectory: cannot send the response: {e:?}");
                    }
                }
                // Only when the runtime cancels a job (a planner's panic is its reply).
                Err(e) => log::error!("plan_follow_trajectory: a request's worker failed: {e}"),
            },
        }
    }
    log::info!("trajopt node stopped");
    Ok(())
}

//! The `sim` node's logic without DDS: parameters, the messages it publishes (joint states, TF,
//! clock, the organized camera cloud) and its service and action request handling. `main.rs`
//! wires it to ROS 2. Nothing here panics on request contents: bad requests get
//! `success: false` and a message naming what was wrong.

use lfd_msgs::builtin_interfaces::{Duration as RosDuration, Time};
use lfd_msgs::control_msgs::{FollowJointTrajectoryGoal, GripperCommandResult};
use lfd_msgs::geometry_msgs::{
    Point, Quaternion, Transform, TransformStamped, Vector3 as RosVector3,
};
use lfd_msgs::sensor_msgs::{JointState, PointCloud2, PointField};
use lfd_msgs::sim::{
    SimGetRopeResponse, SimJudgeKnotResponse, SimPerturbRequest, SimPerturbResponse,
    SimResetRequest, SimResetResponse,
};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_robot::pr2::Arm;
use lfd_ros::{ParamSpec, ParamValue, Params, RuntimeError};
use nalgebra::Isometry3;

use crate::camera::CameraFrame;
use crate::robot::{error_code, JointTrajectory, TrajectoryError, TrajectoryPoint};
use crate::scenario::{read_polyline, seeded_shape, Perturbation, Workspace};
use crate::sim::{Sim, SimParams};

/// The node's parameters (besides lfd_ros's common ones), with defaults and descriptions.
pub fn specs() -> Vec<ParamSpec> {
    let d = SimParams::default();
    let f = ParamValue::Double;
    let i = ParamValue::Integer;
    let s = |v: &str| ParamValue::String(v.to_string());
    vec![
        ParamSpec::new("urdf_path", s("urdf/pr2.urdf"), "the robot's URDF file (relative to the working directory), also published latched on /robot_description"),
        ParamSpec::new("seed", i(1), "seed of the start scenario's rope shape and of the camera noise"),
        ParamSpec::new("polyline_file", s(""), "start with the rope along this polyline file (x y z per line, metres, base_footprint) instead of a seeded shape; \"\" = seeded shape"),
        ParamSpec::new("real_time_factor", f(1.0), "simulated seconds per wall second; 0 = as fast as possible").range(0.0, 1000.0),
        ParamSpec::new("paused", ParamValue::Bool(false), "start paused (advance with ~/step, resume with ~/pause false)"),
        ParamSpec::new("freeze_when_idle", ParamValue::Bool(false), "lockstep: simulated time stands still while no arm trajectory runs and no gripper moves (topics and the camera keep publishing the frozen scene; ~/step still advances), so the rope does not evolve while clients plan"),
        ParamSpec::new("lockstep_start_window", f(0.1), "with freeze_when_idle: after a command starts the idle robot, time stays frozen this long (s of wall time) so that commands sent together (both arms' trajectories, both grippers) start at the same simulated time").range(0.0, 10.0),
        ParamSpec::new("joint_state_rate", f(50.0), "rate of /joint_states, /tf and /clock (Hz of simulated time)").range(1.0, 1000.0),
        ParamSpec::new("camera_rate", f(10.0), "rate of the camera cloud (Hz of simulated time); 0 = off").range(0.0, 60.0),
        ParamSpec::new("camera_topic", s("/head_mount_kinect/depth_registered/points"), "topic of the organized XYZRGB cloud"),
        ParamSpec::new("camera_width", i(d.camera.width as i64), "image width (px), as the head Kinect's").range(1.0, 4096.0),
        ParamSpec::new("camera_height", i(d.camera.height as i64), "image height (px), as the head Kinect's").range(1.0, 4096.0),
        ParamSpec::new("camera_focal", f(d.camera.focal), "focal length (px), as the head Kinect's").range(1.0, 1e5),
        ParamSpec::new("depth_noise", f(d.camera.depth_noise), "depth noise: standard deviation = depth_noise · z² (m)").range(0.0, 1.0),
        ParamSpec::new("head_tilt", f(d.head_tilt), "head tilt of the start pose (rad, down positive); the default puts the table in the camera's view").range(-0.47, 1.39),
        ParamSpec::new("rope_segments", i(d.rope.segments as i64), "number of rope segments (nodes = segments + 1)").range(4.0, 1000.0),
        ParamSpec::new("rope_length", f(d.rope.length), "rope length (m)").range(0.05, 10.0),
        ParamSpec::new("rope_radius", f(d.rope.radius), "rope radius (m)").range(0.0005, 0.05),
        ParamSpec::new("rope_mass_per_length", f(d.rope.mass_per_length), "rope mass per metre (kg/m)").range(1e-4, 10.0),
        ParamSpec::new("rope_bending_stiffness", f(d.rope.bending_stiffness), "bending stiffness EI (N·m²); at 3e-5 a rope stays where it is laid on the table, as a cotton rope does (stiffer ropes spring away from where they are laid)").range(1e-8, 1.0),
        ParamSpec::new("rope_self_friction", f(d.rope.self_friction), "rope–rope Coulomb friction coefficient").range(0.0, 5.0),
        ParamSpec::new("rope_contact_friction", f(d.rope.contact_friction), "rope–table and rope–robot Coulomb friction coefficient").range(0.0, 5.0),
        ParamSpec::new("rope_damping", f(d.rope.damping), "velocity damping rate (1/s)").range(0.0, 100.0),
        ParamSpec::new("substep", f(d.physics.substep), "XPBD physics substep (s)").range(1e-5, 0.01),
        ParamSpec::new("iterations", i(d.physics.iterations as i64), "XPBD constraint iterations per substep (inextensibility is one tridiagonal solve per iteration)").range(1.0, 100.0),
        ParamSpec::new("table_x", ParamValue::DoubleArray(d.table.x.to_vec()), "table top x range (m, base_footprint)").length(2),
        ParamSpec::new("table_y", ParamValue::DoubleArray(d.table.y.to_vec()), "table top y range (m, base_footprint)").length(2),
        ParamSpec::new("table_top", f(d.table.top), "table top height (m, base_footprint)").range(0.1, 2.0),
        ParamSpec::new("max_grasp_force", f(d.gripper.max_grasp_force), "cap on the force a grasp exerts on the rope (N), so that two grippers pulling the rope apart cannot exceed it").range(0.01, 1000.0),
        ParamSpec::new("grasp_slip_distance", f(d.gripper.slip_distance), "how far a held rope node may be pulled from where the jaws hold it before the rope slides in them (m; 0: never slides)").range(0.0, 1.0),
        ParamSpec::new("jaw_speed", f(d.gripper.jaw_speed), "gripper jaw speed (m/s)").range(0.001, 10.0),
        ParamSpec::new("perturb_distance", f(0.05), "default d_pert of ~/perturb (m)").range(0.0, 1.0),
        ParamSpec::new("perturb_settle_time", f(1.0), "default settling time of ~/perturb (s)").range(0.0, 60.0),
    ]
}

/// The simulator's parameters from the node's.
///
/// # Errors
/// A missing or mistyped parameter, or values the simulator rejects.
pub fn sim_params(p: &Params) -> Result<SimParams, RuntimeError> {
    let mut s = SimParams::default();
    let us = |name: &str| -> Result<usize, RuntimeError> { Ok(p.int(name)?.max(0) as usize) };
    s.camera.width = us("camera_width")?;
    s.camera.height = us("camera_height")?;
    s.camera.focal = p.f64("camera_focal")?;
    s.camera.depth_noise = p.f64("depth_noise")?;
    s.head_tilt = p.f64("head_tilt")?;
    s.rope.segments = us("rope_segments")?;
    s.rope.length = p.f64("rope_length")?;
    s.rope.radius = p.f64("rope_radius")?;
    s.rope.mass_per_length = p.f64("rope_mass_per_length")?;
    s.rope.bending_stiffness = p.f64("rope_bending_stiffness")?;
    s.rope.self_friction = p.f64("rope_self_friction")?;
    s.rope.contact_friction = p.f64("rope_contact_friction")?;
    s.rope.damping = p.f64("rope_damping")?;
    s.physics.substep = p.f64("substep")?;
    s.physics.iterations = us("iterations")?;
    let tx = p.f64_array("table_x")?;
    let ty = p.f64_array("table_y")?;
    s.table.x = [tx[0], tx[1]];
    s.table.y = [ty[0], ty[1]];
    s.table.top = p.f64("table_top")?;
    s.gripper.max_grasp_force = p.f64("max_grasp_force")?;
    s.gripper.jaw_speed = p.f64("jaw_speed")?;
    s.gripper.slip_distance = p.f64("grasp_slip_distance")?;
    s.rope.validate().map_err(|e| RuntimeError::Parameter {
        message: e.to_string(),
    })?;
    s.camera.validate().map_err(|e| RuntimeError::Parameter {
        message: e.to_string(),
    })?;
    if !(s.table.x[0] < s.table.x[1] && s.table.y[0] < s.table.y[1]) {
        return Err(RuntimeError::Parameter {
            message: format!(
                "table_x {:?} / table_y {:?} must be increasing ranges",
                s.table.x, s.table.y
            ),
        });
    }
    Ok(s)
}

/// Simulated seconds → `builtin_interfaces/Time`.
pub fn sim_time(t: f64) -> Time {
    let ns = (t.max(0.0) * 1e9).round() as i64;
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn duration_s(d: &RosDuration) -> f64 {
    d.sec as f64 + d.nanosec as f64 * 1e-9
}

fn time_s(t: &Time) -> f64 {
    t.sec as f64 + t.nanosec as f64 * 1e-9
}

/// `/joint_states` now (every joint of the model, mimic joints omitted as the PR2 driver does).
pub fn joint_state(sim: &Sim) -> JointState {
    let joints = sim.robot.model.joints();
    JointState {
        header: Header {
            stamp: sim_time(sim.time()),
            frame_id: String::new(),
        },
        name: joints.iter().map(|j| j.name.clone()).collect(),
        position: sim.robot.q.clone(),
        velocity: Vec::new(),
        effort: Vec::new(),
    }
}

fn transform(parent: &str, child: &str, t: &Isometry3<f64>, stamp: Time) -> TransformStamped {
    let q = t.rotation.quaternion();
    TransformStamped {
        header: Header {
            stamp,
            frame_id: parent.to_string(),
        },
        child_frame_id: child.to_string(),
        transform: Transform {
            translation: RosVector3 {
                x: t.translation.x,
                y: t.translation.y,
                z: t.translation.z,
            },
            rotation: Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

/// (`/tf`, `/tf_static`): parent → child transforms of every link from FK; links whose parent
/// joint is fixed go to `/tf_static`.
pub fn tf_messages(sim: &Sim) -> (TFMessage, TFMessage) {
    let m = &sim.robot.model;
    let poses = sim.robot.link_poses();
    let stamp = sim_time(sim.time());
    let movable: Vec<&str> = m
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .chain(m.mimic_joint_names().iter().map(|s| s.as_str()))
        .collect();
    let (mut dynamic, mut fixed) = (TFMessage::default(), TFMessage::default());
    for (i, name) in m.link_names().iter().enumerate() {
        let Some(parent) = m.parent_link(i) else {
            continue;
        };
        let (Some(pp), Some(pc)) = (poses.get(parent), poses.get(i)) else {
            continue;
        };
        let Some(parent_name) = m.link_name(parent) else {
            continue;
        };
        let rel = pp.inverse() * pc;
        let is_fixed = m.parent_joint_name(i).is_none_or(|j| !movable.contains(&j));
        let t = transform(parent_name, name, &rel, stamp);
        if is_fixed {
            fixed.transforms.push(t);
        } else {
            dynamic.transforms.push(t);
        }
    }
    (dynamic, fixed)
}

/// The camera frame as an organized `sensor_msgs/PointCloud2` (PCL PointXYZRGB layout: x, y, z
/// float32 at 0, 4, 8; rgb packed 0x00RRGGBB as float32 at 16; point_step 32), NaN points
/// where nothing is seen, `is_dense` false, in `frame_id`.
pub fn cloud_message(frame: &CameraFrame, frame_id: &str, stamp: Time) -> PointCloud2 {
    let n = frame.width * frame.height;
    let mut data = vec![0u8; n * 32];
    for k in 0..n {
        let p = frame.points[k];
        let c = frame.rgb[k];
        let base = 32 * k;
        for (j, v) in p.iter().enumerate() {
            data[base + 4 * j..base + 4 * j + 4].copy_from_slice(&v.to_le_bytes());
        }
        let rgb = ((c[0] as u32) << 16) | ((c[1] as u32) << 8) | c[2] as u32;
        data[base + 16..base + 20].copy_from_slice(&rgb.to_le_bytes());
    }
    let field = |name: &str, offset: u32| PointField {
        name: name.to_string(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    PointCloud2 {
        header: Header {
            stamp,
            frame_id: frame_id.to_string(),
        },
        height: frame.height as u32,
        width: frame.width as u32,
        fields: vec![
            field("x", 0),
            field("y", 4),
            field("z", 8),
            field("rgb", 16),
        ],
        is_bigendian: false,
        point_step: 32,
        row_step: 32 * frame.width as u32,
        data,
        is_dense: false,
    }
}

/// Checks a FollowJointTrajectory goal for arm `arm` against the robot and the simulated time.
/// As a ROS joint trajectory controller, a zero header stamp means "start now"; a non-zero one
/// is the start time (simulated): a later one holds the arm until then, an earlier one starts
/// the trajectory that far in.
///
/// # Errors
/// The controller's error code and a message: INVALID_JOINTS / INVALID_GOAL as
/// [`crate::robot::RobotSim::validate`], OLD_HEADER_TIMESTAMP when a non-zero header stamp plus
/// the trajectory's length is already past.
pub fn trajectory_from_goal(
    sim: &Sim,
    arm: Arm,
    goal: &FollowJointTrajectoryGoal,
) -> Result<crate::robot::PreparedTrajectory, TrajectoryError> {
    let tr = &goal.trajectory;
    let traj = JointTrajectory {
        joint_names: tr.joint_names.clone(),
        points: tr
            .points
            .iter()
            .map(|p| TrajectoryPoint {
                time: duration_s(&p.time_from_start),
                positions: p.positions.clone(),
                velocities: p.velocities.clone(),
            })
            .collect(),
    };
    let mut prepared = sim.robot.validate(arm, &traj)?;
    let stamp = time_s(&tr.header.stamp);
    if stamp > 0.0 {
        let delay = stamp - sim.time();
        if delay > 10.0 {
            log::warn!(
                "arm {arm}: the goal is stamped {stamp:.3} s, {delay:.1} s after the simulated time: the arm waits until then (a zero stamp starts now; the sim runs on simulated time)"
            );
        }
        prepared = prepared.delayed(delay);
        let end = stamp + traj.points.last().map_or(0.0, |p| p.time);
        if end < sim.time() {
            return Err(TrajectoryError {
                code: error_code::OLD_HEADER_TIMESTAMP,
                message: format!(
                    "the trajectory (stamped {stamp:.3} s) ended at {end:.3} s, before the simulated time {:.3} s",
                    sim.time()
                ),
            });
        }
    }
    Ok(prepared)
}

/// The GripperCommand result now for gripper `g`: the jaw opening, the grasp force, whether the
/// jaws stopped on the rope (`stalled`), whether they reached the commanded position.
pub fn gripper_result(sim: &Sim, g: Arm, commanded: f64) -> GripperCommandResult {
    let gr = &sim.world.grippers[g];
    let holding = !gr.held.is_empty();
    GripperCommandResult {
        position: gr.opening,
        effort: sim.world.stats.grasp_force[g],
        stalled: holding,
        reached_goal: (gr.opening - commanded).abs() < 1e-3,
    }
}

/// Handles `~/reset`.
pub fn handle_reset(sim: &mut Sim, req: &SimResetRequest) -> SimResetResponse {
    let shape: Result<Vec<[f64; 3]>, String> = if req.shape.len() >= 2 {
        Ok(req.shape.iter().map(|p| [p.x, p.y, p.z]).collect())
    } else if !req.polyline_file.is_empty() {
        read_polyline(&req.polyline_file).map_err(|e| e.to_string())
    } else {
        seeded_shape(
            req.seed as u64,
            &sim.params.rope,
            &sim.params.table,
            &Workspace::default(),
        )
        .map_err(|e| e.to_string())
    };
    let result = shape.and_then(|s| sim.reset_rope(&s).map_err(|e| e.to_string()));
    match result {
        Ok(()) => {
            let q0 = crate::robot::RobotSim::default_configuration(
                &sim.robot.model,
                sim.params.head_tilt,
            );
            for arm in Arm::BOTH {
                sim.robot.cancel(arm);
            }
            sim.robot.q = q0;
            sim.step(sim.params.control_period);
            SimResetResponse {
                success: true,
                message: format!("rope of {} nodes laid down", sim.world.rope.nodes()),
            }
        }
        Err(message) => SimResetResponse {
            success: false,
            message,
        },
    }
}

/// Handles `~/perturb` (defaults from the node's parameters for zero fields).
pub fn handle_perturb(
    sim: &mut Sim,
    req: &SimPerturbRequest,
    default_distance: f64,
    default_settle: f64,
) -> SimPerturbResponse {
    let pert = Perturbation {
        distance: if req.distance == 0.0 {
            default_distance
        } else {
            req.distance
        },
        points: if req.points == 0 {
            5
        } else {
            req.points as usize
        },
        settle_time: if req.settle_time == 0.0 {
            default_settle
        } else {
            req.settle_time
        },
        ..Perturbation::default()
    };
    match sim.perturb(&pert, req.seed as u64) {
        Ok(drags) => SimPerturbResponse {
            success: true,
            message: format!(
                "dragged nodes {:?} by {} m",
                drags.iter().map(|d| d.node).collect::<Vec<_>>(),
                pert.distance
            ),
        },
        Err(e) => SimPerturbResponse {
            success: false,
            message: e.to_string(),
        },
    }
}

/// Handles `~/get_rope`.
pub fn handle_get_rope(sim: &Sim) -> SimGetRopeResponse {
    let held = |g: usize| {
        sim.world.grippers[g]
            .held
            .iter()
            .map(|h| h.node as u32)
            .collect()
    };
    SimGetRopeResponse {
        success: true,
        message: String::new(),
        nodes: sim
            .world
            .rope
            .x
            .iter()
            .map(|p| Point {
                x: p.x,
                y: p.y,
                z: p.z,
            })
            .collect(),
        radius: sim.world.rope.params.radius,
        held_left: held(0),
        held_right: held(1),
        sim_time: sim.time(),
    }
}

/// Handles `~/judge_knot`.
pub fn handle_judge(sim: &Sim) -> SimJudgeKnotResponse {
    let both = sim.judge().and_then(|r| {
        sim.judge_tightened(&crate::tighten::TightenParams::default())
            .map(|t| (r, t))
    });
    match both {
        Ok((r, t)) => SimJudgeKnotResponse {
            success: true,
            message: String::new(),
            kind: r.kind.name().to_string(),
            crossings: r.crossings as u32,
            determinant: r.determinant,
            tightened_kind: t.kind.name().to_string(),
            tightened_crossings: t.crossings as u32,
            tightened_determinant: t.determinant,
        },
        Err(e) => SimJudgeKnotResponse {
            success: false,
            message: e.to_string(),
            ..SimJudgeKnotResponse::default()
        },
    }
}

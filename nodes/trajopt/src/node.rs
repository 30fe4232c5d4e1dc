//! The `trajopt` node's request handling, independent of DDS: turning a
//! `PlanFollowTrajectory` request into a [`PlanInput`], planning, and the response. Every
//! failure is answered with `success: false` and a message naming what was wrong.

use lfd_msgs::builtin_interfaces::Duration;
use lfd_msgs::lfd::{PlanFollowTrajectoryRequest, PlanFollowTrajectoryResponse};
use lfd_msgs::sensor_msgs::JointState;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::{Obstacle, RobotModel};

use crate::plan::{plan, ArmSpec, Plan, PlanInput};
use crate::{ScoOptions, TrajoptError};

/// What the node knows besides the request: the robot, its arms, the environment and the
/// default options (from parameters).
#[derive(Debug, Clone)]
pub struct Planner {
    /// The robot model.
    pub model: RobotModel,
    /// The arms requests may name (`left`, `right`).
    pub arms: Vec<ArmSpec>,
    /// The table and other obstacles, root frame.
    pub obstacles: Vec<Obstacle>,
    /// Defaults: μ and d_safe when the request gives 0, and the SCO parameters.
    pub options: ScoOptions,
    /// Resampling step (rad; 0 = off).
    pub resample_max_step: f64,
    /// Fraction of the URDF velocity limits to use when retiming.
    pub velocity_scale: f64,
    /// A plan that cannot keep the collision margin is still returned as a success when no
    /// link comes nearer an obstacle than this (m; `collision_margin_reached` stays false);
    /// negative: never.
    pub min_clearance: f64,
    /// The most waypoints a request may plan, given and after resampling (the node's
    /// `max_waypoints`).
    pub max_waypoints: usize,
    /// The most QPs a request may ask for in `max_iterations` (the node's `max_iterations`).
    pub max_iterations: usize,
}

impl Planner {
    /// A planner for a two-armed robot: `right` and `left` arms from `arm_base_link` to the
    /// given tool links.
    ///
    /// # Errors
    /// [`TrajoptError::Robot`] for links the model lacks.
    pub fn new(
        model: RobotModel,
        arm_base_link: &str,
        right_tool_link: &str,
        left_tool_link: &str,
        obstacles: Vec<Obstacle>,
        options: ScoOptions,
    ) -> Result<Self, TrajoptError> {
        let arms = vec![
            ArmSpec::from_chain(&model, "right", arm_base_link, right_tool_link)?,
            ArmSpec::from_chain(&model, "left", arm_base_link, left_tool_link)?,
        ];
        Ok(Self {
            model,
            arms,
            obstacles,
            options,
            resample_max_step: 0.1,
            velocity_scale: 1.0,
            min_clearance: -1.0,
            max_waypoints: 2000,
            max_iterations: 1000,
        })
    }
}

/// Box obstacles from parameters: an optional table (`table_size` empty = none) and boxes
/// given as flat `[x, y, z, ...]` centre and size arrays (root frame, metres).
///
/// # Errors
/// [`TrajoptError::BadOption`] for arrays whose lengths are not 3 (table) or equal
/// multiples of 3 (boxes); [`TrajoptError::Robot`] for non-finite or negative sizes.
///
/// # Example
/// ```
/// let o = lfd_trajopt::node::obstacles_from_params(&[0.8, 0.0, 0.7], &[0.6, 1.0, 0.05], &[], &[]).unwrap();
/// assert_eq!(o.len(), 1);
/// ```
pub fn obstacles_from_params(
    table_center: &[f64],
    table_size: &[f64],
    box_centers: &[f64],
    box_sizes: &[f64],
) -> Result<Vec<Obstacle>, TrajoptError> {
    let bad = |name: &str, message: String| TrajoptError::BadOption {
        name: name.into(),
        message,
    };
    let mut out = Vec::new();
    if !table_size.is_empty() {
        if table_size.len() != 3 || table_center.len() != 3 {
            return Err(bad(
                "table_center / table_size",
                format!(
                    "need 3 values each, got {} and {}",
                    table_center.len(),
                    table_size.len()
                ),
            ));
        }
        out.push(Obstacle::aabb(
            "table",
            [table_center[0], table_center[1], table_center[2]],
            [table_size[0], table_size[1], table_size[2]],
        )?);
    }
    if box_centers.len() != box_sizes.len() || !box_centers.len().is_multiple_of(3) {
        return Err(bad(
            "obstacle_centers / obstacle_sizes",
            format!(
                "need equal lengths, multiples of 3, got {} and {}",
                box_centers.len(),
                box_sizes.len()
            ),
        ));
    }
    for (i, (c, s)) in box_centers.chunks(3).zip(box_sizes.chunks(3)).enumerate() {
        out.push(Obstacle::aabb(
            format!("box {i}"),
            [c[0], c[1], c[2]],
            [s[0], s[1], s[2]],
        )?);
    }
    Ok(out)
}

/// The robot configuration in a `sensor_msgs/JointState`: joints the message names are
/// set, others taken from `previous` (or zero); names the model does not know (wheels,
/// casters) are ignored.
///
/// # Errors
/// [`TrajoptError::CountMismatch`] if names and positions differ in length;
/// [`TrajoptError::NonFinite`] for a NaN position of a model joint.
pub fn configuration_from_joint_state(
    model: &RobotModel,
    previous: Option<&[f64]>,
    js: &JointState,
) -> Result<Vec<f64>, TrajoptError> {
    if js.name.len() != js.position.len() {
        return Err(TrajoptError::CountMismatch {
            what: "joint state positions (one per name)".into(),
            expected: js.name.len(),
            got: js.position.len(),
        });
    }
    let mut q = previous
        .filter(|p| p.len() == model.dof())
        .map_or_else(|| model.zero_configuration(), <[f64]>::to_vec);
    for (n, &p) in js.name.iter().zip(&js.position) {
        if let Ok(i) = model.joint_index(n) {
            if !p.is_finite() {
                return Err(TrajoptError::NonFinite(format!("joint state of {n:?}")));
            }
            q[i] = p;
        }
    }
    Ok(q)
}

fn duration(t: f64) -> Duration {
    let t = t.max(0.0);
    let sec = t.floor();
    let mut nanosec = ((t - sec) * 1e9).round() as u32;
    let mut sec = sec as i32;
    if nanosec >= 1_000_000_000 {
        sec += 1;
        nanosec -= 1_000_000_000;
    }
    Duration { sec, nanosec }
}

fn seconds(d: &Duration) -> f64 {
    f64::from(d.sec) + f64::from(d.nanosec) * 1e-9
}

/// The request's sizes within the planner's limits: target poses per arm and initial points
/// (`max_waypoints`, as given; the resampled count is checked in [`plan`]) and QPs
/// (`max_iterations`). Cheap next to a plan: the node checks them where it takes requests, so
/// that an oversized one is refused at once.
///
/// # Errors
/// [`TrajoptError::TooLarge`] naming the first count over its limit.
pub fn plan_limits(
    planner: &Planner,
    req: &PlanFollowTrajectoryRequest,
) -> Result<(), TrajoptError> {
    if req.max_iterations as usize > planner.max_iterations {
        return Err(TrajoptError::TooLarge {
            what: "max_iterations".into(),
            got: req.max_iterations as usize,
            limit: planner.max_iterations,
            param: "max_iterations",
        });
    }
    let counts = req
        .arms
        .iter()
        .zip(&req.target_poses)
        .map(|(name, poses)| (format!("target poses of arm {name:?}"), poses.poses.len()))
        .chain(std::iter::once((
            "points of the initial trajectory".to_string(),
            req.initial.points.len(),
        )));
    for (what, got) in counts {
        if got > planner.max_waypoints {
            return Err(TrajoptError::TooLarge {
                what,
                got,
                limit: planner.max_waypoints,
                param: "max_waypoints",
            });
        }
    }
    Ok(())
}

/// The planning input of a request.
///
/// # Errors
/// [`TrajoptError`] naming the bad field: unknown arm, NaN or non-unit target poses, poses in
/// another frame, bad weights, and everything [`plan`] checks later.
///
/// # Errors
/// As [`plan_limits`], and every malformed field.
pub fn request_to_input(
    planner: &Planner,
    current: Option<&[f64]>,
    req: &PlanFollowTrajectoryRequest,
) -> Result<PlanInput, TrajoptError> {
    if req.arms.is_empty() {
        return Err(TrajoptError::NoArms);
    }
    if req.target_poses.len() != req.arms.len() {
        return Err(TrajoptError::CountMismatch {
            what: "target_poses (one PoseArray per arm)".into(),
            expected: req.arms.len(),
            got: req.target_poses.len(),
        });
    }
    plan_limits(planner, req)?;
    let root = planner.model.root_link().to_string();
    let mut arms = Vec::new();
    let mut targets = Vec::new();
    for (name, poses) in req.arms.iter().zip(&req.target_poses) {
        let spec = planner
            .arms
            .iter()
            .find(|a| &a.name == name)
            .ok_or_else(|| TrajoptError::UnknownArm(name.clone()))?;
        if !poses.header.frame_id.is_empty() && poses.header.frame_id != root {
            return Err(TrajoptError::WrongFrame {
                arm: name.clone(),
                frame: poses.header.frame_id.clone(),
                expected: root.clone(),
            });
        }
        let mut isos = Vec::with_capacity(poses.poses.len());
        for (i, p) in poses.poses.iter().enumerate() {
            let what = format!("target pose {i} of arm {name:?}");
            let pos = [p.position.x, p.position.y, p.position.z];
            let q = &p.orientation;
            if !pos
                .iter()
                .chain([q.x, q.y, q.z, q.w].iter())
                .all(|v| v.is_finite())
            {
                return Err(TrajoptError::NonFinite(what));
            }
            let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
            if (norm - 1.0).abs() > lfd_ros::convert::UNIT_TOLERANCE {
                return Err(TrajoptError::NonUnitQuaternion { what, norm });
            }
            isos.push(
                lfd_ros::convert::pose_to_iso(p).map_err(|m| TrajoptError::BadOption {
                    name: what,
                    message: m,
                })?,
            );
        }
        arms.push(spec.clone());
        targets.push(isos);
    }
    let mut options = planner.options;
    let check = |name: &str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(TrajoptError::BadOption {
                name: name.into(),
                message: format!("{v} must be finite and ≥ 0 (0 = the node's default)"),
            })
        }
    };
    if check("pose_weight", req.pose_weight)? > 0.0 {
        options.pose_weight = req.pose_weight;
    }
    if check("collision_margin", req.collision_margin)? > 0.0 {
        options.collision_margin = req.collision_margin;
    }
    if req.max_iterations > 0 {
        options.max_qp_solves = req.max_iterations as usize;
    }
    let points = req
        .initial
        .points
        .iter()
        .map(|p| p.positions.clone())
        .collect();
    let times: Vec<f64> = req
        .initial
        .points
        .iter()
        .map(|p| seconds(&p.time_from_start))
        .collect();
    let timed =
        times.windows(2).all(|w| w[1] >= w[0]) && times.last().copied().unwrap_or(0.0) > 0.0;
    Ok(PlanInput {
        arms,
        targets,
        joint_names: req.initial.joint_names.clone(),
        points,
        times: if timed { times } else { Vec::new() },
        current: current.map(<[f64]>::to_vec),
        use_current_state: req.use_current_state,
        obstacles: planner.obstacles.clone(),
        options,
        resample_max_step: planner.resample_max_step,
        velocity_scale: planner.velocity_scale,
        max_waypoints: planner.max_waypoints,
    })
}

fn failure(message: String) -> PlanFollowTrajectoryResponse {
    PlanFollowTrajectoryResponse {
        success: false,
        message,
        ..Default::default()
    }
}

/// Which part of the robot a link belongs to: `right arm` / `left arm` (moved by one of
/// the planner's arms), `head` (moved by a `head_*` joint), else `body`.
fn body_part(planner: &Planner, link: &str) -> String {
    let model = &planner.model;
    let Ok(i) = model.link_index(link) else {
        return "body".into();
    };
    let names: Vec<&str> = model
        .link_variables(i)
        .into_iter()
        .filter_map(|v| model.joints().get(v).map(|j| j.name.as_str()))
        .collect();
    if let Some(a) = planner
        .arms
        .iter()
        .find(|a| a.joints.iter().any(|j| names.contains(&j.as_str())))
    {
        return format!("{} arm", a.name);
    }
    if names.iter().any(|n| n.starts_with("head")) {
        return "head".into();
    }
    "body".into()
}

/// `link … comes within d m of …` for the closest pair of a plan, naming the pair's kind
/// (obstacle, or self-collision arm–arm / arm–head) and where on the trajectory.
fn describe_contact(planner: &Planner, c: &crate::ClosestContact) -> String {
    let at = if c.fraction > 0.0 {
        format!(
            "between trajectory points {} and {} (at {:.2} of the way)",
            c.step,
            c.step + 1,
            c.fraction
        )
    } else {
        format!("at trajectory point {}", c.step)
    };
    match c.kind {
        crate::ContactKind::Obstacle => format!(
            "link {} comes within {:.4} m of obstacle {:?} {at}",
            c.link, c.distance, c.other
        ),
        crate::ContactKind::SelfCollision => {
            let (pa, pb) = (body_part(planner, &c.link), body_part(planner, &c.other));
            format!(
                "self-collision ({pa}–{pb}): link {} comes within {:.4} m of link {} {at}",
                c.link, c.distance, c.other
            )
        }
    }
}

/// The response for a plan.
pub fn plan_to_response(
    planner: &Planner,
    plan: &Plan,
    d_safe: f64,
) -> PlanFollowTrajectoryResponse {
    let r = &plan.result;
    let trajectory = JointTrajectory {
        header: Header {
            frame_id: planner.model.root_link().to_string(),
            ..Default::default()
        },
        joint_names: plan.joint_names.clone(),
        points: plan
            .positions
            .iter()
            .zip(&plan.velocities)
            .zip(&plan.times)
            .map(|((p, v), &t)| JointTrajectoryPoint {
                positions: p.clone(),
                velocities: v.clone(),
                time_from_start: duration(t),
                ..Default::default()
            })
            .collect(),
    };
    let errors: Vec<String> = r
        .arms
        .iter()
        .map(|a| {
            format!(
                "{}: max position error {:.2} mm, max rotation error {:.3}°",
                a.name,
                a.max_position_error * 1e3,
                a.max_rotation_error.to_degrees()
            )
        })
        .collect();
    let self_part = if r.min_self_distance.is_finite() {
        format!(
            ", smallest self-collision distance {:.4} m",
            r.min_self_distance
        )
    } else {
        String::new()
    };
    let obstacle_part = if r.min_distance.is_finite() {
        format!("{:.4} m", r.min_distance)
    } else {
        "none (no obstacles)".to_string()
    };
    let summary = format!(
        "{} points, {:.2} s, {} QPs ({}); {}; smallest obstacle distance {obstacle_part}{self_part}",
        plan.positions.len(),
        plan.times.last().copied().unwrap_or(0.0),
        r.qp_solves,
        match r.status {
            crate::ScoStatus::Converged => "converged",
            crate::ScoStatus::MarginViolated => "margin violated",
            crate::ScoStatus::IterationLimit => "stopped at the QP limit",
        },
        errors.join("; "),
    );
    let clear = planner.min_clearance >= 0.0 && r.min_distance >= planner.min_clearance;
    let (success, message) = if r.margin_met {
        (true, summary)
    } else if clear {
        (
            true,
            format!(
                "inside the collision margin {d_safe} m but clear of every obstacle by at least {} m ({summary})",
                planner.min_clearance
            ),
        )
    } else {
        let what = r.closest_contact.as_ref().map_or_else(
            || format!("a link comes within {:.4} m of an obstacle", r.min_distance),
            |c| describe_contact(planner, c),
        );
        (
            false,
            format!("cannot keep the collision margin {d_safe} m: {what} ({summary})"),
        )
    };
    PlanFollowTrajectoryResponse {
        success,
        message,
        trajectory,
        pose_errors: r.arms.iter().map(|a| a.l1).collect(),
        end_position_errors: r
            .arms
            .iter()
            .map(|a| a.position_errors.last().copied().unwrap_or(0.0))
            .collect(),
        min_distance: r.min_distance,
        collision_margin_reached: r.margin_met,
    }
}

/// Answers one request; never panics, errors become `success: false` with the reason.
///
/// # Arguments
/// * `planner` - the robot, arms, obstacles and defaults.
/// * `current` - the robot's configuration from `/joint_states`, if one arrived.
/// * `req` - the request.
///
/// # Returns
/// The response.
pub fn handle_plan(
    planner: &Planner,
    current: Option<&[f64]>,
    req: &PlanFollowTrajectoryRequest,
) -> PlanFollowTrajectoryResponse {
    let input = match request_to_input(planner, current, req) {
        Ok(i) => i,
        Err(e) => return failure(e.to_string()),
    };
    match plan(&planner.model, &input) {
        Ok(p) => plan_to_response(planner, &p, input.options.collision_margin),
        Err(e) => failure(e.to_string()),
    }
}

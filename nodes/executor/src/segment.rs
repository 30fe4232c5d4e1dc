//! A stored demonstration segment as the executor uses it, split into mini-segments at its
//! gripper events (rapprentice's `split_trajectory_by_gripper`): within a mini-segment no
//! gripper opens or closes, so the grippers are set once at its start and only the arms move.
//!
//! Everything here is plain data in and out (no DDS), so the policy's bookkeeping is tested
//! directly.

use lfd_msgs::builtin_interfaces::Duration as RosDuration;
use lfd_msgs::geometry_msgs::{Pose, PoseArray};
use lfd_msgs::lfd::{
    GetDemoResponse, PlanFollowTrajectoryRequest, RegistrationParams, TransferTrajectoryRequest,
};
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::pr2::Arm;

use crate::error::{ExecutorError, Result};

/// One arm as the executor drives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ArmConfig {
    /// Which arm (named `right`, `left` in trajopt requests and demonstrations).
    pub arm: Arm,
    /// Its tool frame, as recorded with the demonstrations: `r_gripper_tool_frame`.
    pub tool_frame: String,
    /// Prefix of its joints' names: `r_` (joints whose name contains `gripper` are not arm
    /// joints).
    pub joint_prefix: String,
    /// Its `control_msgs/action/FollowJointTrajectory` server.
    pub arm_action: String,
    /// Its `control_msgs/action/GripperCommand` server.
    pub gripper_action: String,
}

impl ArmConfig {
    /// The PR2's two arms with their standard controller names (right first, as the
    /// demonstrations are recorded).
    ///
    /// # Example
    /// ```
    /// let arms = lfd_executor::ArmConfig::pr2();
    /// assert_eq!(arms[0].arm_action, "/r_arm_controller/follow_joint_trajectory");
    /// assert_eq!(arms[1].tool_frame, "l_gripper_tool_frame");
    /// ```
    pub fn pr2() -> Vec<ArmConfig> {
        [Arm::Right, Arm::Left]
            .into_iter()
            .map(|arm| ArmConfig {
                arm,
                tool_frame: arm.tool_frame().into(),
                joint_prefix: arm.prefix().into(),
                arm_action: arm.arm_controller().into(),
                gripper_action: arm.gripper_controller().into(),
            })
            .collect()
    }

    /// True if `joint` is one of this arm's (planned) joints.
    pub fn owns_joint(&self, joint: &str) -> bool {
        joint.starts_with(&self.joint_prefix) && !joint.contains("gripper")
    }
}

/// A demonstration segment, checked: one row of joint positions, tool poses and gripper
/// values per recording stamp.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoMotion {
    /// Demonstration id.
    pub demo_id: String,
    /// Segment index.
    pub segment_index: u32,
    /// The frame of the tool poses and the look cloud.
    pub frame_id: String,
    /// Joint names of `positions_tj`'s columns.
    pub joint_names: Vec<String>,
    /// Joint positions, one row per stamp.
    pub positions_tj: Vec<Vec<f64>>,
    /// Seconds since the segment's first stamp.
    pub times_t: Vec<f64>,
    /// The recorded tool frames.
    pub tool_frames: Vec<String>,
    /// Tool poses, one trajectory per tool frame.
    pub tool_poses_ft: Vec<Vec<Pose>>,
    /// Gripper values (m), one row per stamp, one entry per tool frame.
    pub grippers_tf: Vec<Vec<f64>>,
}

impl DemoMotion {
    /// Checks a `GetDemo` reply.
    ///
    /// # Errors
    /// [`ExecutorError::BadSegment`] naming the first inconsistency (counts that do not match,
    /// times going back, no samples).
    pub fn from_response(resp: &GetDemoResponse) -> Result<Self> {
        let demo = resp.segment.id.clone();
        let segment = resp.segment.segment_index;
        let bad = |message: String| ExecutorError::BadSegment {
            demo: demo.clone(),
            segment,
            message,
        };
        let jt = &resp.joint_trajectory;
        let t_len = jt.points.len();
        if t_len == 0 {
            return Err(bad("it has no samples".into()));
        }
        let mut positions_tj = Vec::with_capacity(t_len);
        let mut times_t = Vec::with_capacity(t_len);
        for (i, p) in jt.points.iter().enumerate() {
            if p.positions.len() != jt.joint_names.len() {
                return Err(bad(format!(
                    "sample {i} has {} joint positions for {} joint names",
                    p.positions.len(),
                    jt.joint_names.len()
                )));
            }
            if !p.positions.iter().all(|v| v.is_finite()) {
                return Err(bad(format!("sample {i} has a non-finite joint position")));
            }
            let t = p.time_from_start.as_secs_f64();
            if let Some(&prev) = times_t.last() {
                if t < prev {
                    return Err(bad(format!(
                        "time between samples {} and {i} goes back",
                        i - 1
                    )));
                }
            }
            positions_tj.push(p.positions.clone());
            times_t.push(t);
        }
        let f_len = resp.tool_frames.len();
        if resp.tool_poses.len() != f_len {
            return Err(bad(format!(
                "{} tool pose trajectories for {f_len} tool frames",
                resp.tool_poses.len()
            )));
        }
        for (f, pa) in resp.tool_poses.iter().enumerate() {
            if pa.poses.len() != t_len {
                return Err(bad(format!(
                    "tool frame {:?} has {} poses for {t_len} samples",
                    resp.tool_frames[f],
                    pa.poses.len()
                )));
            }
        }
        if resp.gripper_values.len() != t_len * f_len {
            return Err(bad(format!(
                "{} gripper values for {t_len} samples × {f_len} tool frames",
                resp.gripper_values.len()
            )));
        }
        let grippers_tf = resp
            .gripper_values
            .chunks(f_len.max(1))
            .map(<[f64]>::to_vec)
            .collect();
        let frame_id = if resp.look_cloud.header.frame_id.is_empty() {
            jt.header.frame_id.clone()
        } else {
            resp.look_cloud.header.frame_id.clone()
        };
        Ok(Self {
            demo_id: demo,
            segment_index: segment,
            frame_id,
            joint_names: jt.joint_names.clone(),
            positions_tj,
            times_t,
            tool_frames: resp.tool_frames.clone(),
            tool_poses_ft: resp.tool_poses.iter().map(|p| p.poses.clone()).collect(),
            grippers_tf: if f_len == 0 {
                vec![Vec::new(); t_len]
            } else {
                grippers_tf
            },
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times_t.len()
    }

    /// True if there are no samples (never, for a checked motion).
    pub fn is_empty(&self) -> bool {
        self.times_t.is_empty()
    }

    /// The index of `arm`'s tool frame among the recorded ones.
    pub fn tool_index(&self, arm: &ArmConfig) -> Option<usize> {
        self.tool_frames.iter().position(|f| *f == arm.tool_frame)
    }

    /// The largest range (max − min) of any of `arm`'s joints over samples `a..=b`, radians.
    pub fn joint_travel(&self, arm: &ArmConfig, a: usize, b: usize) -> f64 {
        let mut travel: f64 = 0.0;
        for (j, name) in self.joint_names.iter().enumerate() {
            if !arm.owns_joint(name) {
                continue;
            }
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for row in &self.positions_tj[a..=b] {
                lo = lo.min(row[j]);
                hi = hi.max(row[j]);
            }
            travel = travel.max(hi - lo);
        }
        travel
    }
}

/// A stretch of a segment with no gripper event.
#[derive(Debug, Clone, PartialEq)]
pub struct MiniSegment {
    /// First sample.
    pub start: usize,
    /// Last sample (inclusive; the next mini-segment starts here).
    pub end: usize,
    /// Per configured arm: the gripper is closed during this mini-segment (`None`: the arm's
    /// tool frame was not recorded).
    pub closed: Vec<Option<bool>>,
    /// Per configured arm: the widest gripper value during this mini-segment (m), the opening
    /// to command when it is open.
    pub opening: Vec<f64>,
    /// Per configured arm: the arm moves during this mini-segment.
    pub moving: Vec<bool>,
}

impl MiniSegment {
    /// Names of the arms that move.
    pub fn moving_arms<'a>(&self, arms: &'a [ArmConfig]) -> Vec<&'a ArmConfig> {
        arms.iter()
            .zip(&self.moving)
            .filter(|(_, m)| **m)
            .map(|(a, _)| a)
            .collect()
    }
}

/// Splits a segment at its gripper events: a new mini-segment starts at every sample where a
/// gripper crosses `closed_below` (rapprentice: 0.04 m). An arm moves in a mini-segment if one
/// of its joints travels more than `moved_threshold` radians there.
///
/// # Example
/// See the tests: a grasp-and-release segment gives three mini-segments (approach, carry,
/// retreat).
pub fn split_mini_segments(
    motion: &DemoMotion,
    arms: &[ArmConfig],
    closed_below: f64,
    moved_threshold: f64,
) -> Vec<MiniSegment> {
    let tools: Vec<Option<usize>> = arms.iter().map(|a| motion.tool_index(a)).collect();
    let closed_at = |t: usize| -> Vec<Option<bool>> {
        tools
            .iter()
            .map(|f| f.map(|f| motion.grippers_tf[t][f] < closed_below))
            .collect()
    };
    let mut bounds = vec![0usize];
    let mut state = closed_at(0);
    for t in 1..motion.len() {
        let s = closed_at(t);
        if s != state {
            bounds.push(t);
            state = s;
        }
    }
    let last = motion.len() - 1;
    let mut out = Vec::new();
    for (k, &start) in bounds.iter().enumerate() {
        let end = bounds.get(k + 1).copied().unwrap_or(last).max(start);
        let closed = closed_at(start);
        let opening = tools
            .iter()
            .map(|f| match f {
                Some(f) => (start..=end)
                    .map(|t| motion.grippers_tf[t][*f])
                    .fold(f64::NEG_INFINITY, f64::max),
                None => 0.0,
            })
            .collect();
        let moving = arms
            .iter()
            .map(|a| end > start && motion.joint_travel(a, start, end) > moved_threshold)
            .collect();
        out.push(MiniSegment {
            start,
            end,
            closed,
            opening,
            moving,
        });
    }
    out
}

/// At most `max_points` sample indices of `start..=end`, evenly spread in time, always with
/// both ends (the grasp and release poses must be reached exactly).
///
/// # Example
/// ```
/// let t: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
/// assert_eq!(lfd_executor::segment::waypoints(&t, 0, 10, 3), vec![0, 5, 10]);
/// assert_eq!(lfd_executor::segment::waypoints(&t, 2, 4, 10), vec![2, 3, 4]);
/// ```
pub fn waypoints(times_t: &[f64], start: usize, end: usize, max_points: usize) -> Vec<usize> {
    let n = end + 1 - start;
    let max_points = max_points.max(2);
    if n <= max_points {
        return (start..=end).collect();
    }
    let (t0, t1) = (times_t[start], times_t[end]);
    let mut out = vec![start];
    let mut j = start;
    for k in 1..max_points - 1 {
        let target = t0 + (t1 - t0) * k as f64 / (max_points - 1) as f64;
        while j < end && times_t[j] < target {
            j += 1;
        }
        if j > *out.last().unwrap_or(&start) && j < end {
            out.push(j);
        }
    }
    out.push(end);
    out
}

/// The trajopt request of one mini-segment: the moving arms' transferred tool poses at the
/// waypoints as targets, the demonstration's joint trajectory there as the initialization and
/// timing (paper §3.2 step 3), starting from the robot's current state.
///
/// # Arguments
/// * `motion` — the demonstration segment.
/// * `transferred_f` — the transferred tool poses, one trajectory per recorded tool frame
///   (same order and length as `motion.tool_poses_ft`).
/// * `arms` — the arms that move.
/// * `idx` — the waypoints ([`waypoints`]).
/// * `pose_weight`, `collision_margin` — trajopt's μ and d_safe (0 = the planner's defaults).
///
/// # Errors
/// [`ExecutorError::Planning`] if an arm's tool frame was not recorded.
pub fn plan_request(
    motion: &DemoMotion,
    transferred_f: &[Vec<Pose>],
    arms: &[&ArmConfig],
    idx: &[usize],
    pose_weight: f64,
    collision_margin: f64,
) -> Result<PlanFollowTrajectoryRequest> {
    let header = Header {
        frame_id: motion.frame_id.clone(),
        ..Default::default()
    };
    let mut target_poses = Vec::new();
    for a in arms {
        let f = motion.tool_index(a).ok_or_else(|| {
            ExecutorError::Planning(format!(
                "arm {:?} moves but its tool frame {:?} was not recorded",
                a.arm.name(),
                a.tool_frame
            ))
        })?;
        let traj = transferred_f.get(f).ok_or_else(|| {
            ExecutorError::Planning(format!("no transferred poses for {:?}", a.tool_frame))
        })?;
        target_poses.push(PoseArray {
            header: header.clone(),
            poses: idx.iter().map(|&t| traj[t]).collect(),
        });
    }
    let t0 = motion.times_t[idx[0]];
    let initial = JointTrajectory {
        header: header.clone(),
        joint_names: motion.joint_names.clone(),
        points: idx
            .iter()
            .map(|&t| JointTrajectoryPoint {
                positions: motion.positions_tj[t].clone(),
                time_from_start: RosDuration::from_secs_f64(motion.times_t[t] - t0),
                ..Default::default()
            })
            .collect(),
    };
    Ok(PlanFollowTrajectoryRequest {
        arms: arms.iter().map(|a| a.arm.name().to_string()).collect(),
        target_poses,
        initial,
        pose_weight,
        collision_margin,
        max_iterations: 0,
        use_current_state: true,
    })
}

/// The part of a planned trajectory that drives `arm` (its joints' columns).
///
/// # Errors
/// [`ExecutorError::Planning`] if the plan has none of the arm's joints or ragged points.
pub fn arm_trajectory(plan: &JointTrajectory, arm: &ArmConfig) -> Result<JointTrajectory> {
    let cols: Vec<usize> = plan
        .joint_names
        .iter()
        .enumerate()
        .filter(|(_, n)| arm.owns_joint(n))
        .map(|(j, _)| j)
        .collect();
    if cols.is_empty() {
        return Err(ExecutorError::Planning(format!(
            "the planned trajectory has no joints of arm {:?} (joints {:?})",
            arm.arm.name(),
            plan.joint_names
        )));
    }
    let pick = |v: &[f64], i: usize, what: &str| -> Result<Vec<f64>> {
        if v.is_empty() {
            return Ok(Vec::new());
        }
        if v.len() != plan.joint_names.len() {
            return Err(ExecutorError::Planning(format!(
                "planned point {i} has {} {what} for {} joints",
                v.len(),
                plan.joint_names.len()
            )));
        }
        Ok(cols.iter().map(|&j| v[j]).collect())
    };
    let mut points = Vec::with_capacity(plan.points.len());
    for (i, p) in plan.points.iter().enumerate() {
        points.push(JointTrajectoryPoint {
            positions: pick(&p.positions, i, "positions")?,
            velocities: pick(&p.velocities, i, "velocities")?,
            accelerations: pick(&p.accelerations, i, "accelerations")?,
            effort: Vec::new(),
            time_from_start: p.time_from_start,
        });
    }
    Ok(JointTrajectory {
        header: Header {
            frame_id: plan.header.frame_id.clone(),
            ..Default::default()
        },
        joint_names: cols.iter().map(|&j| plan.joint_names[j].clone()).collect(),
        points,
    })
}

/// Duration of a trajectory, seconds.
pub fn duration(traj: &JointTrajectory) -> f64 {
    traj.points
        .last()
        .map(|p| p.time_from_start.as_secs_f64())
        .unwrap_or(0.0)
}

/// `traj` run backwards: the same path from its last point to its first, in the same time
/// (velocities negated, accelerations kept). The way back of an approach that ended in a
/// missed grasp.
///
/// # Examples
/// ```
/// use lfd_executor::segment::reversed;
/// use lfd_msgs::builtin_interfaces::Duration;
/// use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
///
/// let point = |q: f64, v: f64, t: f64| JointTrajectoryPoint {
///     positions: vec![q],
///     velocities: vec![v],
///     time_from_start: Duration::from_secs_f64(t),
///     ..Default::default()
/// };
/// let there = JointTrajectory {
///     joint_names: vec!["r_shoulder_pan_joint".into()],
///     points: vec![point(0.0, 0.0, 0.0), point(0.3, 0.5, 1.0), point(0.4, 0.0, 3.0)],
///     ..Default::default()
/// };
/// let back = reversed(&there);
/// let q: Vec<f64> = back.points.iter().map(|p| p.positions[0]).collect();
/// let t: Vec<f64> = back.points.iter().map(|p| p.time_from_start.as_secs_f64()).collect();
/// assert_eq!(q, [0.4, 0.3, 0.0]);
/// assert_eq!(t, [0.0, 2.0, 3.0]);
/// assert_eq!(back.points[1].velocities, [-0.5]);
/// ```
pub fn reversed(traj: &JointTrajectory) -> JointTrajectory {
    let end = duration(traj);
    JointTrajectory {
        header: traj.header.clone(),
        joint_names: traj.joint_names.clone(),
        points: traj
            .points
            .iter()
            .rev()
            .map(|p| JointTrajectoryPoint {
                positions: p.positions.clone(),
                velocities: p.velocities.iter().map(|v| -v).collect(),
                accelerations: p.accelerations.clone(),
                effort: p.effort.clone(),
                time_from_start: RosDuration::from_secs_f64(
                    (end - p.time_from_start.as_secs_f64()).max(0.0),
                ),
            })
            .collect(),
    }
}

/// The `TransferTrajectory` request that moves every tool trajectory of `motion` from the rope
/// of `look` (the segment's look cloud) onto the rope of `scene`, registering with the preset
/// `setting` and `rot_reg` (all 0: the preset's).
///
/// # Example
/// ```
/// use lfd_executor::segment::transfer_request;
/// use lfd_executor::DemoMotion;
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]], times_t: vec![0.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![Default::default()]], grippers_tf: vec![vec![0.08]],
/// };
/// let req = transfer_request(&motion, &Default::default(), &Default::default(), "transfer", [0.1; 3]);
/// assert_eq!(req.trajectories.len(), 1);
/// assert_eq!(req.trajectories[0].header.frame_id, "base_footprint");
/// assert_eq!(req.params.setting, "transfer");
/// ```
pub fn transfer_request(
    motion: &DemoMotion,
    look: &PointCloud2,
    scene: &PointCloud2,
    setting: &str,
    rot_reg: [f64; 3],
) -> TransferTrajectoryRequest {
    TransferTrajectoryRequest {
        use_transform: false,
        source: look.clone(),
        target: scene.clone(),
        params: RegistrationParams {
            setting: setting.to_string(),
            rot_reg,
            ..Default::default()
        },
        trajectories: motion
            .tool_poses_ft
            .iter()
            .map(|poses| PoseArray {
                header: Header {
                    frame_id: motion.frame_id.clone(),
                    ..Default::default()
                },
                poses: poses.clone(),
            })
            .collect(),
        arm_names: motion.tool_frames.clone(),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_msgs::lfd::DemoSegment;

    /// A right-arm grasp and release: the gripper open (0.06) for samples 0..4, closed (0.01)
    /// for 4..8, open again from 8; the right shoulder moves throughout, the left arm not.
    fn response() -> GetDemoResponse {
        let n = 12;
        let names = vec![
            "r_shoulder_pan_joint".to_string(),
            "r_gripper_joint".to_string(),
            "l_shoulder_pan_joint".to_string(),
        ];
        let g = |t: usize| if (4..8).contains(&t) { 0.01 } else { 0.06 };
        GetDemoResponse {
            success: true,
            segment: DemoSegment {
                id: "d1".into(),
                segment_index: 2,
                ..Default::default()
            },
            joint_trajectory: JointTrajectory {
                joint_names: names,
                points: (0..n)
                    .map(|t| JointTrajectoryPoint {
                        positions: vec![0.1 * t as f64, g(t), 0.3],
                        time_from_start: RosDuration::from_secs_f64(0.5 * t as f64),
                        ..Default::default()
                    })
                    .collect(),
                ..Default::default()
            },
            tool_frames: vec!["r_gripper_tool_frame".into(), "l_gripper_tool_frame".into()],
            tool_poses: vec![
                PoseArray {
                    poses: vec![Pose::default(); n],
                    ..Default::default()
                };
                2
            ],
            gripper_values: (0..n).flat_map(|t| [g(t), 0.08]).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn a_grasp_and_release_gives_three_mini_segments() {
        let m = DemoMotion::from_response(&response()).unwrap();
        let arms = ArmConfig::pr2();
        let mini = split_mini_segments(&m, &arms, 0.04, 0.02);
        assert_eq!(mini.len(), 3);
        assert_eq!((mini[0].start, mini[0].end), (0, 4));
        assert_eq!((mini[1].start, mini[1].end), (4, 8));
        assert_eq!((mini[2].start, mini[2].end), (8, 11));
        assert_eq!(mini[0].closed, vec![Some(false), Some(false)]);
        assert_eq!(mini[1].closed, vec![Some(true), Some(false)]);
        assert_eq!(mini[0].moving, vec![true, false]);
        assert_eq!(mini[1].opening[0], 0.06); // sample 8 opens again
        assert_eq!(mini[0].opening[1], 0.08);
        assert_eq!(mini[1].moving_arms(&arms)[0].arm, Arm::Right);
    }

    #[test]
    fn inconsistent_replies_are_named() {
        let mut r = response();
        r.gripper_values.pop();
        let e = DemoMotion::from_response(&r).unwrap_err().to_string();
        assert!(
            e.contains("23 gripper values for 12 samples × 2 tool frames"),
            "{e}"
        );
        let mut r = response();
        r.joint_trajectory.points[5].time_from_start = RosDuration::from_secs_f64(0.1);
        let e = DemoMotion::from_response(&r).unwrap_err().to_string();
        assert!(e.contains("between samples 4 and 5 goes back"), "{e}");
        let mut r = response();
        r.tool_poses[1].poses.truncate(3);
        let e = DemoMotion::from_response(&r).unwrap_err().to_string();
        assert!(
            e.contains("\"l_gripper_tool_frame\" has 3 poses for 12 samples"),
            "{e}"
        );
    }

    #[test]
    fn plan_request_and_arm_split() {
        let m = DemoMotion::from_response(&response()).unwrap();
        let arms = ArmConfig::pr2();
        let idx = waypoints(&m.times_t, 4, 8, 3);
        assert_eq!(idx, vec![4, 6, 8]);
        let req = plan_request(&m, &m.tool_poses_ft, &[&arms[0]], &idx, 0.0, 0.0).unwrap();
        assert_eq!(req.arms, vec!["right"]);
        assert_eq!(req.target_poses[0].poses.len(), 3);
        assert_eq!(req.initial.points.len(), 3);
        assert!((req.initial.points[2].time_from_start.as_secs_f64() - 2.0).abs() < 1e-9);
        assert!(req.use_current_state);
        let r = arm_trajectory(&req.initial, &arms[0]).unwrap();
        assert_eq!(r.joint_names, vec!["r_shoulder_pan_joint"]);
        assert!((r.points[1].positions[0] - 0.6).abs() < 1e-12);
        let l = arm_trajectory(&req.initial, &arms[1]).unwrap();
        assert_eq!(l.joint_names, vec!["l_shoulder_pan_joint"]);
        assert!((duration(&l) - 2.0).abs() < 1e-9);
    }
}

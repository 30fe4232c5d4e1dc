//! What a stored demonstration segment is (paper §5): the rope cloud seen at *look*, and the
//! motion recorded from then until the grippers have grasped and released the rope.

use serde::{Deserialize, Serialize};

/// Identifies a segment: demonstration id and index within it.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SegmentKey {
    /// Demonstration id.
    pub demo_id: String,
    /// Segment index within the demonstration (0-based).
    pub index: u32,
}

/// A segment's summary (the `lfd_msgs/DemoSegment` message).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentInfo {
    /// Demonstration id and segment index.
    pub key: SegmentKey,
    /// Task name, e.g. `overhand_knot`.
    pub task: String,
    /// Arms that moved or grasped: `"left"`, `"right"`.
    pub arms_used: Vec<String>,
    /// The task is complete after this segment (the policy loop stops when the nearest
    /// segment is a done state).
    pub is_done: bool,
    /// The segment recovers from a failure state.
    pub is_recovery: bool,
    /// Free-form note.
    pub note: String,
    /// When it was recorded, nanoseconds since the Unix epoch.
    pub created_ns: i64,
    /// Points of the look cloud.
    pub num_points: u32,
    /// Duration of the motion, seconds.
    pub duration: f64,
}

/// A tool-frame pose: position and unit quaternion `[x, y, z, qx, qy, qz, qw]`.
pub type PoseXyzQuat = [f64; 7];

/// The recorded data of a segment.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SegmentData {
    /// The rope cloud at *look*, robot base frame, metres.
    pub look_cloud: Vec<[f64; 3]>,
    /// Names of the recorded joints (the order of every row of `positions`).
    pub joint_names: Vec<String>,
    /// Sample times, nanoseconds (ROS time of the `/joint_states` messages).
    pub stamps_ns: Vec<i64>,
    /// Joint positions, one row per stamp.
    pub positions: Vec<Vec<f64>>,
    /// The tool frames whose poses were recorded (`r_gripper_tool_frame`, ...).
    pub tool_frames: Vec<String>,
    /// Tool poses in the base frame: `tool_poses[frame][stamp]`.
    pub tool_poses: Vec<Vec<PoseXyzQuat>>,
    /// The gripper joints (one per tool frame, same order).
    pub gripper_joints: Vec<String>,
    /// Gripper openings, one row per stamp, one value per gripper joint.
    pub gripper_values: Vec<Vec<f64>>,
}

impl SegmentData {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.stamps_ns.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.stamps_ns.is_empty()
    }

    /// Duration from the first to the last sample, seconds.
    pub fn duration(&self) -> f64 {
        match (self.stamps_ns.first(), self.stamps_ns.last()) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => 0.0,
        }
    }

    /// Checks that every table has one row per stamp and rows of the declared widths, the
    /// stamps never decrease and every number is finite.
    ///
    /// # Errors
    /// A message naming the first inconsistent table.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.len();
        if self.positions.len() != n || self.gripper_values.len() != n {
            return Err(format!(
                "{n} stamps but {} position rows and {} gripper rows",
                self.positions.len(),
                self.gripper_values.len()
            ));
        }
        if self.tool_poses.len() != self.tool_frames.len()
            || self.tool_poses.iter().any(|p| p.len() != n)
        {
            return Err(format!(
                "tool poses must be one row of {n} poses per tool frame ({} frames)",
                self.tool_frames.len()
            ));
        }
        if let Some(i) = self
            .positions
            .iter()
            .position(|r| r.len() != self.joint_names.len())
        {
            return Err(format!(
                "position row {i} has {} values for {} joints",
                self.positions[i].len(),
                self.joint_names.len()
            ));
        }
        if let Some(i) = self
            .gripper_values
            .iter()
            .position(|r| r.len() != self.gripper_joints.len())
        {
            return Err(format!("gripper row {i} has the wrong width"));
        }
        if let Some(i) = self.stamps_ns.windows(2).position(|w| w[1] < w[0]) {
            return Err(format!("stamps {i} and {} decrease", i + 1));
        }
        let finite = self.look_cloud.iter().flatten().all(|v| v.is_finite())
            && self.positions.iter().flatten().all(|v| v.is_finite())
            && self.gripper_values.iter().flatten().all(|v| v.is_finite())
            && self
                .tool_poses
                .iter()
                .flatten()
                .flatten()
                .all(|v| v.is_finite());
        if !finite {
            return Err("a value is NaN or infinite".into());
        }
        Ok(())
    }
}

/// A stored segment: summary and data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// The summary.
    pub info: SegmentInfo,
    /// The data.
    pub data: SegmentData,
}

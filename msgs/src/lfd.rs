//! Our own interfaces, package `lfd_msgs` (`msg/`, `srv/`, `action/` of this folder), field for
//! field and in order. See the `.msg` / `.srv` / `.action` files for the full comments.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::geometry_msgs::{Point, PoseArray, Vector3};
use crate::sensor_msgs::PointCloud2;
use crate::trajectory_msgs::JointTrajectory;

// ---------------------------------------------------------------------------------------------
// Messages

/// `lfd_msgs/msg/TpsTransform`: a fitted thin-plate-spline map (paper eq. 15–16),
///
/// x̃ = s_in (x − o_in), ỹ = Σᵢ aᵢ K(‖x̃ − cᵢ‖) + B x̃ + c, y = ỹ / s_out + o_out, K(r) = −r.
///
/// `Default` is the identity map (the `.msg` defaults: `linear` = I, scales 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TpsTransform {
    /// Kernel centres cᵢ (scaled input frame).
    pub centres: Vec<Point>,
    /// Kernel weights aᵢ, one per centre.
    pub weights: Vec<Vector3>,
    /// B, row-major: `linear[3 * r + c] = B[r][c]`.
    pub linear: [f64; 9],
    /// The translation c.
    pub translation: Vector3,
    /// o_in.
    pub input_offset: Vector3,
    /// s_in.
    pub input_scale: f64,
    /// o_out.
    pub output_offset: Vector3,
    /// s_out.
    pub output_scale: f64,
    /// The frame of both clouds.
    pub frame_id: String,
}
ros_message!(TpsTransform, "lfd_msgs", "msg", "TpsTransform");

impl Default for TpsTransform {
    fn default() -> Self {
        Self {
            centres: Vec::new(),
            weights: Vec::new(),
            linear: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            translation: Vector3::default(),
            input_offset: Vector3::default(),
            input_scale: 1.0,
            output_offset: Vector3::default(),
            output_scale: 1.0,
            frame_id: String::new(),
        }
    }
}

impl TpsTransform {
    /// Evaluates the map at `x` (world coordinates of `frame_id`). Centres without a weight
    /// (if the arrays differ in length) are ignored.
    ///
    /// # Example
    /// ```
    /// use lfd_msgs::lfd::TpsTransform;
    /// let f = TpsTransform::default();
    /// assert_eq!(f.apply([1.0, -2.0, 3.0]), [1.0, -2.0, 3.0]);
    /// ```
    pub fn apply(&self, x: [f64; 3]) -> [f64; 3] {
        let o = [
            self.input_offset.x,
            self.input_offset.y,
            self.input_offset.z,
        ];
        let xs: [f64; 3] = std::array::from_fn(|k| self.input_scale * (x[k] - o[k]));
        let b = &self.linear;
        let mut y = [
            b[0] * xs[0] + b[1] * xs[1] + b[2] * xs[2] + self.translation.x,
            b[3] * xs[0] + b[4] * xs[1] + b[5] * xs[2] + self.translation.y,
            b[6] * xs[0] + b[7] * xs[1] + b[8] * xs[2] + self.translation.z,
        ];
        for (c, a) in self.centres.iter().zip(&self.weights) {
            let r = ((xs[0] - c.x).powi(2) + (xs[1] - c.y).powi(2) + (xs[2] - c.z).powi(2)).sqrt();
            let k = -r;
            y[0] += a.x * k;
            y[1] += a.y * k;
            y[2] += a.z * k;
        }
        let oo = [
            self.output_offset.x,
            self.output_offset.y,
            self.output_offset.z,
        ];
        std::array::from_fn(|k| y[k] / self.output_scale + oo[k])
    }
}

/// `lfd_msgs/msg/RegistrationParams`: parameters of a bidirectional TPS-RPM registration
/// (mirrors the registration node's `RpmParams`).
///
/// `setting` = `"transfer"` or `"cost"` selects a preset, and then fields equal to 0 / `""` /
/// `false` (and `rot_reg` all zeros) mean "the preset's value"; `setting` = `""` uses every
/// field as given.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RegistrationParams {
    /// Number of annealing iterations.
    pub n_iter: u32,
    /// λ at the first iteration.
    pub reg_init: f64,
    /// λ at the last iteration.
    pub reg_final: f64,
    /// σ at the first iteration (scaled frame).
    pub rad_init: f64,
    /// σ at the last iteration.
    pub rad_final: f64,
    /// Diagonal of the affine regularizer, per input axis.
    pub rot_reg: [f64; 3],
    /// Weight of the outlier row and column before balancing.
    pub outlier_prior: f64,
    /// Mass of the outlier row and column, as a fraction of the number of points.
    pub outlier_frac: f64,
    /// Sinkhorn iterations per correspondence update.
    pub sinkhorn_iters: u32,
    /// `"none"` or `"unit_box"` (`""` with a preset: the preset's).
    pub scaling: String,
    /// `"gaussian"` or `"laplacian"` (`""` with a preset: the preset's).
    pub kernel: String,
    /// Make the last iteration an exact weighted fit.
    pub exact_final_fit: bool,
    /// Voxel edge (metres) to downsample both clouds to first; 0 = none (or the preset's).
    pub voxel: f64,
    /// `"transfer"`, `"cost"` or `""` (no preset).
    pub setting: String,
}
ros_message!(RegistrationParams, "lfd_msgs", "msg", "RegistrationParams");

impl RegistrationParams {
    /// The trajectory-transfer preset with no overrides.
    pub fn transfer() -> Self {
        Self {
            setting: "transfer".into(),
            ..Self::default()
        }
    }

    /// The demonstration-ranking (cost) preset with no overrides.
    pub fn cost() -> Self {
        Self {
            setting: "cost".into(),
            ..Self::default()
        }
    }
}

/// `lfd_msgs/msg/RegistrationCost`: the costs of a bidirectional registration (eq. 12).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RegistrationCost {
    /// The ranking cost.
    pub total: f64,
    /// Weighted mean squared residual of f, m².
    pub forward_residual: f64,
    /// Weighted mean squared residual of g, m².
    pub inverse_residual: f64,
    /// Bending energy of f.
    pub forward_bending: f64,
    /// Bending energy of g.
    pub inverse_bending: f64,
    /// Fraction of the source mass matched to the outlier column.
    pub source_unmatched: f64,
    /// Fraction of the target mass matched to the outlier row.
    pub target_unmatched: f64,
}
ros_message!(RegistrationCost, "lfd_msgs", "msg", "RegistrationCost");

/// `lfd_msgs/msg/DemoSegment`: summary of one recorded demonstration segment.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DemoSegment {
    /// Demonstration id.
    pub id: String,
    /// Task name.
    pub task: String,
    /// Index of the segment within its demonstration.
    pub segment_index: u32,
    /// The arms that moved.
    pub arms_used: Vec<String>,
    /// The task is complete after this segment.
    pub is_done: bool,
    /// The segment recovers from a failure.
    pub is_recovery: bool,
    /// When it was recorded.
    pub created: Time,
    /// Number of points of the look cloud.
    pub num_points: u32,
    /// Duration of the motion, seconds.
    pub duration: f64,
}
ros_message!(DemoSegment, "lfd_msgs", "msg", "DemoSegment");

// ---------------------------------------------------------------------------------------------
// Services

/// `lfd_msgs/srv/RegisterClouds` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RegisterCloudsRequest {
    /// The source cloud.
    pub source: PointCloud2,
    /// The target cloud.
    pub target: PointCloud2,
    /// Registration parameters.
    pub params: RegistrationParams,
}

/// `lfd_msgs/srv/RegisterClouds` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RegisterCloudsResponse {
    /// Whether it succeeded.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// f: source → target.
    pub forward: TpsTransform,
    /// g: target → source.
    pub inverse: TpsTransform,
    /// The registration cost.
    pub cost: RegistrationCost,
    /// Time taken, milliseconds.
    pub elapsed_ms: f64,
}

ros_service!(
    /// `lfd_msgs/srv/RegisterClouds`: bidirectional TPS-RPM registration of two clouds.
    RegisterClouds,
    RegisterCloudsRequest,
    RegisterCloudsResponse,
    "lfd_msgs",
    "RegisterClouds"
);

/// `lfd_msgs/srv/TransferTrajectory` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransferTrajectoryRequest {
    /// The map to use when `use_transform` is true.
    pub transform: TpsTransform,
    /// Use `transform` instead of registering `source` to `target`.
    pub use_transform: bool,
    /// The demonstration's scene cloud.
    pub source: PointCloud2,
    /// The current scene cloud.
    pub target: PointCloud2,
    /// Registration parameters.
    pub params: RegistrationParams,
    /// Tool-pose trajectories, one per arm.
    pub trajectories: Vec<PoseArray>,
    /// The arm of each trajectory.
    pub arm_names: Vec<String>,
}

/// `lfd_msgs/srv/TransferTrajectory` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransferTrajectoryResponse {
    /// Whether it succeeded.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The transferred trajectories.
    pub trajectories: Vec<PoseArray>,
    /// The map that was used.
    pub transform: TpsTransform,
    /// The registration cost.
    pub cost: RegistrationCost,
}

ros_service!(
    /// `lfd_msgs/srv/TransferTrajectory`: warp pose trajectories through a TPS map.
    TransferTrajectory,
    TransferTrajectoryRequest,
    TransferTrajectoryResponse,
    "lfd_msgs",
    "TransferTrajectory"
);

/// `lfd_msgs/srv/RecordDemo` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RecordDemoRequest {
    /// One of [`RecordDemoRequest::LOOK`] .. [`RecordDemoRequest::CANCEL`].
    pub command: u8,
    /// Task name.
    pub task: String,
    /// With STOP: the task is complete after this segment.
    pub is_done: bool,
    /// With STOP: the segment recovers from a failure.
    pub is_recovery: bool,
    /// Free-form note.
    pub note: String,
}

impl RecordDemoRequest {
    /// Capture the scene cloud.
    pub const LOOK: u8 = 0;
    /// Start recording the motion.
    pub const START: u8 = 1;
    /// Stop recording and store the segment.
    pub const STOP: u8 = 2;
    /// Drop the segment in progress.
    pub const CANCEL: u8 = 3;
}

/// `lfd_msgs/srv/RecordDemo` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RecordDemoResponse {
    /// Whether the command was carried out.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The demonstration being recorded.
    pub demo_id: String,
    /// Segments stored so far.
    pub segments_recorded: u32,
}

ros_service!(
    /// `lfd_msgs/srv/RecordDemo`: look / start / stop / cancel recording a demonstration.
    RecordDemo,
    RecordDemoRequest,
    RecordDemoResponse,
    "lfd_msgs",
    "RecordDemo"
);

/// `lfd_msgs/srv/FindNearestDemo` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FindNearestDemoRequest {
    /// The current scene.
    pub scene: PointCloud2,
    /// How many to return (0 = all).
    pub top_k: u32,
    /// Task filter (`""` = all).
    pub task: String,
}

/// `lfd_msgs/srv/FindNearestDemo` response (parallel arrays, best first).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FindNearestDemoResponse {
    /// Whether it succeeded.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// Demonstration ids.
    pub demo_ids: Vec<String>,
    /// Segment indices.
    pub segment_indices: Vec<u32>,
    /// Registration costs.
    pub costs: Vec<f64>,
    /// Whether the task is complete after each segment.
    pub is_done: Vec<bool>,
    /// Whether each segment is a corrective one (`is_recovery`).
    pub is_recovery: Vec<bool>,
}

ros_service!(
    /// `lfd_msgs/srv/FindNearestDemo`: rank stored segments by registration cost.
    FindNearestDemo,
    FindNearestDemoRequest,
    FindNearestDemoResponse,
    "lfd_msgs",
    "FindNearestDemo"
);

/// `lfd_msgs/srv/GetDemo` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetDemoRequest {
    /// Demonstration id.
    pub demo_id: String,
    /// Segment index.
    pub segment_index: u32,
}

/// `lfd_msgs/srv/GetDemo` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetDemoResponse {
    /// Whether the segment was found.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The summary.
    pub segment: DemoSegment,
    /// The look cloud.
    pub look_cloud: PointCloud2,
    /// The recorded joint trajectory.
    pub joint_trajectory: JointTrajectory,
    /// Tool poses, one PoseArray per tool frame.
    pub tool_poses: Vec<PoseArray>,
    /// The tool frames.
    pub tool_frames: Vec<String>,
    /// Gripper values, flattened per stamp (`[k * tool_frames.len() + j]`).
    pub gripper_values: Vec<f64>,
    /// The recording stamps.
    pub stamps: Vec<Time>,
}

ros_service!(
    /// `lfd_msgs/srv/GetDemo`: fetch one stored segment.
    GetDemo,
    GetDemoRequest,
    GetDemoResponse,
    "lfd_msgs",
    "GetDemo"
);

/// `lfd_msgs/srv/ListDemos` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ListDemosRequest {
    /// Task filter (`""` = all).
    pub task: String,
}

/// `lfd_msgs/srv/ListDemos` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ListDemosResponse {
    /// Whether it succeeded.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The segments.
    pub segments: Vec<DemoSegment>,
}

ros_service!(
    /// `lfd_msgs/srv/ListDemos`: list stored segments.
    ListDemos,
    ListDemosRequest,
    ListDemosResponse,
    "lfd_msgs",
    "ListDemos"
);

/// `lfd_msgs/srv/DeleteDemo` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DeleteDemoRequest {
    /// Demonstration id.
    pub demo_id: String,
}

/// `lfd_msgs/srv/DeleteDemo` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DeleteDemoResponse {
    /// Whether it was deleted.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// Segments deleted.
    pub segments_deleted: u32,
}

ros_service!(
    /// `lfd_msgs/srv/DeleteDemo`: delete a demonstration.
    DeleteDemo,
    DeleteDemoRequest,
    DeleteDemoResponse,
    "lfd_msgs",
    "DeleteDemo"
);

/// `lfd_msgs/srv/GetRopeCloud` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetRopeCloudRequest {
    /// How long to wait for a fresh frame, seconds (0 = the node's default).
    pub timeout: f64,
}

/// `lfd_msgs/srv/GetRopeCloud` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GetRopeCloudResponse {
    /// True if a rope was seen.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The rope points, XYZ, robot base frame.
    pub cloud: PointCloud2,
    /// Number of rope points.
    pub num_points: u32,
}

ros_service!(
    /// `lfd_msgs/srv/GetRopeCloud`: the current rope cloud from a fresh camera frame.
    GetRopeCloud,
    GetRopeCloudRequest,
    GetRopeCloudResponse,
    "lfd_msgs",
    "GetRopeCloud"
);

/// `lfd_msgs/srv/PlanFollowTrajectory` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanFollowTrajectoryRequest {
    /// The arms to plan for.
    pub arms: Vec<String>,
    /// Target tool poses, one PoseArray per arm, base frame.
    pub target_poses: Vec<PoseArray>,
    /// Initial joint trajectory.
    pub initial: JointTrajectory,
    /// μ, the weight of the pose error.
    pub pose_weight: f64,
    /// d_safe, metres.
    pub collision_margin: f64,
    /// Maximum iterations (0 = default).
    pub max_iterations: u32,
    /// Start from the current joint state.
    pub use_current_state: bool,
}

/// `lfd_msgs/srv/PlanFollowTrajectory` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanFollowTrajectoryResponse {
    /// Whether a trajectory was planned.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// The planned trajectory.
    pub trajectory: JointTrajectory,
    /// Remaining pose error, per arm.
    pub pose_errors: Vec<f64>,
    /// How far the tool ends from its last target position (m), per arm.
    pub end_position_errors: Vec<f64>,
    /// Smallest obstacle distance, metres.
    pub min_distance: f64,
    /// The collision margin holds along the whole trajectory.
    pub collision_margin_reached: bool,
}

ros_service!(
    /// `lfd_msgs/srv/PlanFollowTrajectory`: trajectory optimization to follow target poses.
    PlanFollowTrajectory,
    PlanFollowTrajectoryRequest,
    PlanFollowTrajectoryResponse,
    "lfd_msgs",
    "PlanFollowTrajectory"
);

// ---------------------------------------------------------------------------------------------
// Actions

/// `lfd_msgs/action/ExecuteTask` goal.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ExecuteTaskGoal {
    /// Task name.
    pub task: String,
    /// Maximum number of segments (0 = default).
    pub step_limit: u32,
}

/// `lfd_msgs/action/ExecuteTask` result.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ExecuteTaskResult {
    /// The task was completed.
    pub success: bool,
    /// One of the constants of this type.
    pub error_code: i32,
    /// Segments executed.
    pub steps: u32,
    /// Description of the error.
    pub error_string: String,
}

impl ExecuteTaskResult {
    /// Completed.
    pub const SUCCESSFUL: i32 = 0;
    /// The goal was invalid (unknown task, ...).
    pub const INVALID_GOAL: i32 = -1;
    /// No usable scene cloud.
    pub const PERCEPTION_FAILED: i32 = -2;
    /// No demonstration for the task.
    pub const NO_DEMO: i32 = -3;
    /// Trajectory transfer or optimization failed.
    pub const PLANNING_FAILED: i32 = -4;
    /// The robot failed to execute a trajectory.
    pub const EXECUTION_FAILED: i32 = -5;
    /// `step_limit` segments executed without finishing.
    pub const STEP_LIMIT: i32 = -6;
    /// The goal was canceled.
    pub const CANCELED: i32 = -7;
    /// A bug in the executor (its step panicked); `error_string` says where.
    pub const INTERNAL_ERROR: i32 = -8;
}

/// `lfd_msgs/action/ExecuteTask` feedback.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ExecuteTaskFeedback {
    /// The step being worked on.
    pub step: u32,
    /// The chosen demonstration.
    pub demo_id: String,
    /// The chosen segment.
    pub segment_index: u32,
    /// Its registration cost.
    pub cost: f64,
    /// `"look"`, `"select"`, `"transfer"`, `"plan"`, `"execute"` or `"done"`.
    pub phase: String,
    /// The planned joint trajectory of the mini-segment being planned or executed.
    pub planned: JointTrajectory,
    /// The mini-segment being worked on (0-based) ...
    pub mini_segment: u32,
    /// ... of this many.
    pub mini_segments: u32,
    /// Seconds this step spent getting the rope cloud.
    pub perception_time: f64,
    /// Seconds this step spent finding the nearest demonstration.
    pub lookup_time: f64,
    /// Seconds this step spent transferring the tool poses.
    pub transfer_time: f64,
    /// Seconds this step spent planning joint trajectories.
    pub planning_time: f64,
    /// Seconds this step spent executing on the robot.
    pub execution_time: f64,
}

ros_action!(
    /// `lfd_msgs/action/ExecuteTask`: run the learning-from-demonstrations policy on a task.
    ExecuteTask,
    ExecuteTaskGoal,
    ExecuteTaskResult,
    ExecuteTaskFeedback,
    "lfd_msgs",
    "ExecuteTask"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{RosAction, RosMessage, RosService};

    #[test]
    fn names() {
        assert_eq!(TpsTransform::TYPE_NAME, "lfd_msgs/msg/TpsTransform");
        assert_eq!(
            RegisterCloudsRequest::TYPE,
            ("lfd_msgs", "srv", "RegisterClouds_Request")
        );
        assert_eq!(
            RegisterCloudsResponse::TYPE_NAME,
            "lfd_msgs/srv/RegisterClouds_Response"
        );
        assert_eq!(RegisterClouds::TYPE_NAME, "lfd_msgs/srv/RegisterClouds");
        assert_eq!(ExecuteTask::TYPE_NAME, "lfd_msgs/action/ExecuteTask");
        assert_eq!(
            ExecuteTaskFeedback::dds_type_name(),
            "lfd_msgs::action::dds_::ExecuteTask_Feedback_"
        );
    }

    #[test]
    fn tps_apply() {
        // Scaled frames: x̃ = 2 (x − 1), ỹ = x̃ + (0, 0, 1), y = ỹ / 2 + 1.
        let f = TpsTransform {
            input_offset: Vector3 {
                x: 1.0,
                y: 1.0,
                z: 1.0,
            },
            input_scale: 2.0,
            output_offset: Vector3 {
                x: 1.0,
                y: 1.0,
                z: 1.0,
            },
            output_scale: 2.0,
            translation: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 1.0,
            },
            ..TpsTransform::default()
        };
        assert_eq!(f.apply([3.0, 1.0, 0.0]), [3.0, 1.0, 0.5]);
        // One kernel: K(r) = −r at r = |x̃ − c|.
        let g = TpsTransform {
            centres: vec![Point {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }],
            weights: vec![Vector3 {
                x: 1.0,
                y: 0.0,
                z: 0.0,
            }],
            ..TpsTransform::default()
        };
        assert_eq!(g.apply([3.0, 4.0, 0.0]), [3.0 - 5.0, 4.0, 0.0]);
    }
}

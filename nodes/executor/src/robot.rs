//! The robot as the policy sees it ([`Robot`]): what it is asked to do, what it answers, and
//! how a call fails. Implemented over DDS (`lfd_executor::dds`) and in-process (`lfd_trial`).

use lfd_msgs::geometry_msgs::Pose;
use lfd_msgs::lfd::PlanFollowTrajectoryRequest;
use lfd_msgs::sensor_msgs::PointCloud2;
use lfd_msgs::trajectory_msgs::JointTrajectory;
use lfd_robot::pr2::Arm;

use crate::error::ExecutorError;
use crate::segment::{ArmConfig, DemoMotion};
use crate::select::Candidate;

/// How a robot call failed.
#[derive(Debug, Clone, PartialEq)]
pub enum CallError {
    /// No usable reply; the message says which call and why ("… did not answer: …").
    NoReply(String),
    /// The robot answered that it cannot: the reply's message. The policy adds what was
    /// asked (the segment, the mini-segment) where the phase needs it.
    Refused(String),
    /// An error with its own result code, passed on as it is (e.g. an unusable segment).
    Error(ExecutorError),
}

/// The result of a robot call.
pub type CallResult<T> = std::result::Result<T, CallError>;

/// What the robot sees: the rope cloud in the robot's base frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Look {
    /// The rope cloud.
    pub cloud: PointCloud2,
    /// Its number of points.
    pub num_points: u32,
}

/// A stored demonstration segment, ready to transfer.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Its motion.
    pub motion: DemoMotion,
    /// The rope as it was seen when the segment started.
    pub look: PointCloud2,
    /// A corrective segment (recorded from a failure state, `is_recovery`).
    pub is_recovery: bool,
}

/// A planned joint trajectory for the moving arms, and how closely it reaches its targets.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plan {
    /// The joint trajectory.
    pub trajectory: JointTrajectory,
    /// How far each arm's tool ends from its last target position (m), in the request's arm
    /// order: a target beyond the arm's reach leaves the tool short of it.
    pub end_position_errors: Vec<f64>,
}

/// One gripper command of a mini-segment: the arm, the position (m) and the effort (N, 0
/// when opening).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperGoal {
    /// The arm whose gripper moves.
    pub arm: Arm,
    /// Target opening (m).
    pub position: f64,
    /// Maximum effort (N).
    pub max_effort: f64,
}

/// The robot as the policy uses it. Every method returns when its work is done; the policy
/// may drop a call in flight when the goal is canceled.
#[allow(async_fn_in_trait)]
pub trait Robot {
    /// The rope as the robot sees it now.
    async fn look(&self) -> CallResult<Look>;
    /// The stored segments ranked by registration cost against `scene`, nearest first
    /// (task `task`, or any task when empty).
    async fn nearest(&self, scene: &PointCloud2, task: &str) -> CallResult<Vec<Candidate>>;
    /// A stored segment.
    async fn segment(&self, demo_id: &str, segment_index: u32) -> CallResult<Segment>;
    /// The segment's tool poses moved onto `scene` (one trajectory per tool frame, as many
    /// poses as the segment has samples).
    async fn transfer(&self, segment: &Segment, scene: &PointCloud2) -> CallResult<Vec<Vec<Pose>>>;
    /// A joint trajectory for the moving arms.
    async fn plan(&self, request: PlanFollowTrajectoryRequest) -> CallResult<Plan>;
    /// Sends every command at once and waits for all.
    ///
    /// # Returns
    /// Each command's gripper opening at its end (m), in order: what the gripper's joint
    /// reads. A gripper closed on the rope stops at its diameter; one that closed on nothing
    /// closes fully.
    async fn grippers(&self, commands: &[GripperGoal]) -> CallResult<Vec<f64>>;
    /// Executes `plan` on the moving `arms` at once and waits for all.
    async fn execute(&self, arms: &[&ArmConfig], plan: &JointTrajectory) -> CallResult<()>;
    /// Stops every arm (after a cancel while grippers or arms were commanded).
    async fn stop(&self);
    /// Shows the step: the scene, the segment and its transferred tool paths (markers).
    fn show(&self, _scene: &PointCloud2, _segment: &Segment, _transferred: &[Vec<Pose>]) {}
}

//! The simulator's services, package `lfd_msgs` (`srv/Sim*.srv`), field for field and in
//! order. See the `.srv` files for the full comments.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::Point;

/// `lfd_msgs/srv/SimReset` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimResetRequest {
    /// Seed of the random shape (and of the camera noise).
    pub seed: i64,
    /// A polyline file on the node's machine; "" for none.
    pub polyline_file: String,
    /// The rope's centerline; empty for none.
    pub shape: Vec<Point>,
}

impl SimResetRequest {
    /// A reset laying the rope along `shape` (m, `base_footprint`; at least 2 points), the
    /// camera noise drawn from `seed`.
    ///
    /// # Example
    /// ```
    /// use lfd_msgs::sim::SimResetRequest;
    ///
    /// let r = SimResetRequest::along(&[[0.6, -0.4, 0.755], [0.6, 0.4, 0.755]], 3);
    /// assert_eq!((r.seed, r.shape.len(), r.shape[1].y), (3, 2, 0.4));
    /// assert!(r.polyline_file.is_empty());
    /// ```
    pub fn along(shape: &[[f64; 3]], seed: i64) -> Self {
        Self {
            seed,
            polyline_file: String::new(),
            shape: shape
                .iter()
                .map(|p| Point {
                    x: p[0],
                    y: p[1],
                    z: p[2],
                })
                .collect(),
        }
    }
}

/// `lfd_msgs/srv/SimReset` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimResetResponse {
    /// Whether the scene was reset.
    pub success: bool,
    /// Status or error.
    pub message: String,
}

ros_service!(
    /// `lfd_msgs/srv/SimReset`: a new rope at rest, grippers released, arms at their start.
    SimReset,
    SimResetRequest,
    SimResetResponse,
    "lfd_msgs",
    "SimReset"
);

/// `lfd_msgs/srv/SimPerturb` request.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimPerturbRequest {
    /// Drag distance d_pert (m); 0 = the node's default.
    pub distance: f64,
    /// Number of points; 0 = 5.
    pub points: u32,
    /// Seed of the directions.
    pub seed: i64,
    /// Settling time (s); 0 = the node's default.
    pub settle_time: f64,
}

/// `lfd_msgs/srv/SimPerturb` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimPerturbResponse {
    /// Whether the rope was perturbed.
    pub success: bool,
    /// Status or error.
    pub message: String,
}

ros_service!(
    /// `lfd_msgs/srv/SimPerturb`: the paper's §5 perturbation of the rope.
    SimPerturb,
    SimPerturbRequest,
    SimPerturbResponse,
    "lfd_msgs",
    "SimPerturb"
);

/// `lfd_msgs/srv/SimStep` request.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimStepRequest {
    /// Simulated seconds to advance.
    pub duration: f64,
}

/// `lfd_msgs/srv/SimStep` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimStepResponse {
    /// Whether the simulation advanced.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// Simulated time after the step (s).
    pub sim_time: f64,
    /// Wall-clock seconds the step took.
    pub wall_time: f64,
}

ros_service!(
    /// `lfd_msgs/srv/SimStep`: advance simulated time as fast as possible.
    SimStep,
    SimStepRequest,
    SimStepResponse,
    "lfd_msgs",
    "SimStep"
);

/// `lfd_msgs/srv/SimGetRope` request: empty (one placeholder byte on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimGetRopeRequest {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `lfd_msgs/srv/SimGetRope` response.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SimGetRopeResponse {
    /// Always true.
    pub success: bool,
    /// Status.
    pub message: String,
    /// Node positions (base_footprint, m).
    pub nodes: Vec<Point>,
    /// Rope radius (m).
    pub radius: f64,
    /// Node indices held by the left gripper.
    pub held_left: Vec<u32>,
    /// Node indices held by the right gripper.
    pub held_right: Vec<u32>,
    /// Simulated time (s).
    pub sim_time: f64,
}

ros_service!(
    /// `lfd_msgs/srv/SimGetRope`: the rope's state.
    SimGetRope,
    SimGetRopeRequest,
    SimGetRopeResponse,
    "lfd_msgs",
    "SimGetRope"
);

/// `lfd_msgs/srv/SimJudgeKnot` request: empty (one placeholder byte on the wire).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimJudgeKnotRequest {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `lfd_msgs/srv/SimJudgeKnot` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SimJudgeKnotResponse {
    /// Whether the rope could be judged.
    pub success: bool,
    /// Status or error.
    pub message: String,
    /// "unknot", "trefoil", "figure_eight" or "other".
    pub kind: String,
    /// Crossings of the projected diagram.
    pub crossings: u32,
    /// The knot determinant.
    pub determinant: u64,
    /// The knot type after the tightening test (both ends pulled apart in a copy of the
    /// world): the verdict that counts.
    pub tightened_kind: String,
    /// Crossings after the tightening test.
    pub tightened_crossings: u32,
    /// The knot determinant after the tightening test.
    pub tightened_determinant: u64,
}

ros_service!(
    /// `lfd_msgs/srv/SimJudgeKnot`: judge the rope's knot.
    SimJudgeKnot,
    SimJudgeKnotRequest,
    SimJudgeKnotResponse,
    "lfd_msgs",
    "SimJudgeKnot"
);

/// `rosgraph_msgs/msg/Clock`: the simulated time the sim node publishes on `/clock`
/// (here because lfd_msgs has no `rosgraph_msgs` module; the wire type is the standard one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The current simulated time.
    pub clock: crate::builtin_interfaces::Time,
}
ros_message!(Clock, "rosgraph_msgs", "msg", "Clock");

/// `std_msgs/msg/String`: the URDF on `robot_description` (here because lfd_msgs' `std_msgs`
/// module has no String; the wire type is the standard one).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}
ros_message!(StringMsg, "std_msgs", "msg", "String");

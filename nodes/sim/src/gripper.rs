//! The parallel-jaw grippers: geometry in the tool frame, jaw state and the grasp.
//!
//! Tool frame as on the PR2 (`r_gripper_tool_frame`): origin between the fingertips, x
//! pointing out of the gripper, the jaws closing along y. Each finger is a pad of two capsules
//! along x; behind the fingers is the palm. The whole body collides with the rope except with
//! the segments it holds.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::geometry::Capsule;

/// Gripper geometry and limits (`config/sim.yaml`, `gripper.*`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GripperParams {
    /// Finger pad length along x (m); pads span x ∈ [−finger_length, 0].
    pub finger_length: f64,
    /// Radius of the pad capsules (m).
    pub finger_radius: f64,
    /// Half height of a pad (z offset of its two capsules, m).
    pub finger_half_height: f64,
    /// Largest jaw opening (m).
    pub max_opening: f64,
    /// Jaw speed (m/s).
    pub jaw_speed: f64,
    /// Cap on the total force the grasp exerts on the rope (N): beyond it the held nodes lag
    /// behind the jaws, so two grippers pulling a rope apart cannot make tension explode.
    pub max_grasp_force: f64,
    /// Compliance of the grasp attachment (m/N).
    pub grasp_compliance: f64,
    /// How far a held node may be pulled from where the jaws hold it before the rope slides
    /// in them (m; 0: never): the jaws then hold the rope where it lies between them, or
    /// nothing once it is pulled out. With the force cap this is friction: a grasp holds
    /// the rope with at most [`Self::max_grasp_force`], and a harder pull draws the rope
    /// through the jaws.
    #[serde(default = "default_slip_distance")]
    pub slip_distance: f64,
}

fn default_slip_distance() -> f64 {
    0.05
}

impl Default for GripperParams {
    fn default() -> Self {
        Self {
            finger_length: 0.035,
            finger_radius: 0.004,
            finger_half_height: 0.006,
            max_opening: 0.09,
            jaw_speed: 0.2,
            max_grasp_force: 5.0,
            grasp_compliance: 1e-5,
            slip_distance: default_slip_distance(),
        }
    }
}

/// A rope node held by a gripper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldNode {
    /// Node index.
    pub node: usize,
    /// Where the jaws hold it, in the tool frame.
    pub local: Vector3<f64>,
}

/// One gripper's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// Name ("l" or "r").
    pub name: String,
    /// Geometry and limits.
    pub params: GripperParams,
    /// Tool-frame pose now (world frame).
    pub pose: Isometry3<f64>,
    /// Tool-frame pose the next step moves to (linearly over the step).
    pub target_pose: Isometry3<f64>,
    /// Jaw opening now (m).
    pub opening: f64,
    /// Jaw opening commanded (m).
    pub target_opening: f64,
    /// Nodes held.
    pub held: Vec<HeldNode>,
    /// Nodes just let go of: the body does not push them until it is clear of them (opening
    /// jaws do not pinch the rope they held).
    pub releasing: Vec<usize>,
    /// Force cap of the current grasp (N).
    pub grasp_force: f64,
    /// Whether the last command closed the jaws: while they close on nothing, the rope they
    /// meet on the way is grasped when they reach its diameter (see
    /// [`World::step`](crate::world::World::step)).
    pub closing: bool,
}

/// What closing a gripper did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspOutcome {
    /// The rope nodes now held (empty: nothing was between the jaws).
    pub nodes: Vec<usize>,
    /// The opening the jaws will stop at (the rope's diameter when holding it, else the
    /// commanded opening).
    pub final_opening: f64,
}

impl Gripper {
    /// An open gripper at `pose`.
    pub fn new(name: &str, params: GripperParams, pose: Isometry3<f64>) -> Self {
        Self {
            name: name.to_string(),
            params,
            pose,
            target_pose: pose,
            opening: params.max_opening,
            target_opening: params.max_opening,
            held: Vec::new(),
            releasing: Vec::new(),
            grasp_force: params.max_grasp_force,
            closing: false,
        }
    }

    /// Holds `nodes` of the rope `x` where they are now, centred between the jaws.
    pub(crate) fn hold_at(&mut self, x: &[Vector3<f64>], nodes: &[usize]) {
        self.held = nodes
            .iter()
            .map(|&i| {
                let mut local = self
                    .pose
                    .inverse_transform_point(&Point3::from(x[i]))
                    .coords;
                local.y = 0.0;
                HeldNode { node: i, local }
            })
            .collect();
    }

    /// Lets the rope `x` slide in these jaws where a held node was pulled more than
    /// [`GripperParams::slip_distance`] from where the jaws hold it: the pull is more than
    /// the grasp force holds, so the jaws now hold the rope node nearest that place (the rope
    /// slid through them to it; they stay closed on it), or, with none within a finger's
    /// length, nothing (the rope was pulled out, and the jaws shut).
    ///
    /// Why: the grasp's force cap alone let a held node trail its jaws by any distance. A
    /// corrective segment that carried two grasps 3 cm apart along the rope to places 86 cm
    /// apart left one node 80 cm behind its jaws, still pulled at the full cap; when the other
    /// hand let go, that pull flung the rope off the table (layout 12010).
    pub(crate) fn slide_in_jaws(&mut self, x: &[Vector3<f64>]) {
        let slip = self.params.slip_distance;
        if self.held.is_empty() || slip <= 0.0 {
            return;
        }
        let pose = self.pose;
        let anchors: Vec<Vector3<f64>> = self
            .held
            .iter()
            .map(|h| (pose * Point3::from(h.local)).coords)
            .collect();
        let trails = self
            .held
            .iter()
            .zip(&anchors)
            .any(|(h, a)| (x[h.node] - a).norm() > slip);
        if !trails {
            return;
        }
        // The rope point now nearest where the jaws hold: the rope slid through them to it.
        let centre = anchors.iter().sum::<Vector3<f64>>() / anchors.len() as f64;
        let nodes: Vec<usize> = (0..x.len())
            .map(|i| (i, (x[i] - centre).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|&(_, d)| d <= self.params.finger_length)
            .map(|(i, _)| i)
            .into_iter()
            .collect();
        let old: Vec<usize> = self.held.iter().map(|h| h.node).collect();
        self.releasing
            .extend(old.into_iter().filter(|i| !nodes.contains(i)));
        self.releasing.sort_unstable();
        self.releasing.dedup();
        self.hold_at(x, &nodes);
        if nodes.is_empty() {
            self.target_opening = 0.0;
        }
    }

    /// The collision capsules of the gripper at `pose` with the jaws `opening` apart.
    pub fn colliders(&self, pose: &Isometry3<f64>, opening: f64) -> Vec<Capsule> {
        let p = &self.params;
        let mut out = Vec::with_capacity(6);
        for side in [-1.0, 1.0] {
            let y = side * (0.5 * opening + p.finger_radius);
            for z in [-p.finger_half_height, p.finger_half_height] {
                out.push(
                    Capsule::new(
                        Vector3::new(-p.finger_length, y, z),
                        Vector3::new(0.0, y, z),
                        p.finger_radius,
                    )
                    .transformed(pose),
                );
            }
        }
        // The palm, behind the pads, spanning the widest opening.
        let half = 0.5 * p.max_opening + 2.0 * p.finger_radius;
        let r_palm = p.finger_half_height + p.finger_radius;
        out.push(
            Capsule::new(
                Vector3::new(-p.finger_length - r_palm, -half, 0.0),
                Vector3::new(-p.finger_length - r_palm, half, 0.0),
                r_palm,
            )
            .transformed(pose),
        );
        out
    }

    /// Whether a point (world frame) lies between the jaws at their current opening.
    pub fn between_jaws(&self, p: &Vector3<f64>, rope_radius: f64) -> bool {
        let l = self.pose.inverse_transform_point(&Point3::from(*p)).coords;
        let g = &self.params;
        l.x >= -g.finger_length - 0.25 * rope_radius
            && l.x <= rope_radius
            && l.y.abs() <= 0.5 * self.opening
            && l.z.abs() <= g.finger_half_height + g.finger_radius + 0.25 * rope_radius
    }
}

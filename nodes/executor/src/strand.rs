//! One strand per grasp: before a gripper closes, the scene's rope points between its jaws are
//! read along the closing axis. When they reach farther than one rope's width from the point
//! nearest the jaws' centre (the tail's tip beside the strand to take, or the rope passing
//! itself), the grasp moves across onto that point and the jaws open only `narrow_opening`
//! wide ([`one_strand`]).
//!
//! Why: jaws open as wide as demonstrated take every strand between them. On the tuning seeds
//! almost every failed overhand knot began with a drape whose grasp took the loop's strand
//! together with the tail's tip or with the loop's far side, and carried both. The perception
//! node's 1.5 cm cloud does not resolve two strands a centimetre apart, so the rule cannot
//! tell which point is the strand meant; it takes the one nearest the transferred grasp.

use lfd_msgs::geometry_msgs::Pose;
use nalgebra::Vector3;

use crate::corrective::{each_grasp, rotation, shift_grasp};
use crate::segment::DemoMotion;

/// The jaws' geometry and the rule's sizes (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrandParams {
    /// Half the pads' width along the tool frame's z axis: a point farther from the jaws'
    /// plane is not between them.
    pub pad_half_width: f64,
    /// Pad length along the tool frame's x axis, back from its origin between the fingertips.
    pub finger_length: f64,
    /// Points between the jaws that reach farther than this along the closing axis from the
    /// point nearest the centre may be another strand.
    pub strand_width: f64,
    /// The opening commanded before such a grasp.
    pub narrow_opening: f64,
}

impl Default for StrandParams {
    /// The PR2's pads (about 2 cm wide, 3.5 cm long), a rope about 1 cm thick, and jaws 2 cm
    /// apart (5 mm to spare on each side of such a rope).
    fn default() -> Self {
        Self {
            pad_half_width: 0.011,
            finger_length: 0.035,
            strand_width: 0.008,
            narrow_opening: 0.02,
        }
    }
}

/// A grasp that [`one_strand`] moved and narrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NarrowGrasp {
    /// The tool frame (index into the motion's tool frames).
    pub frame: usize,
    /// The sample at which the gripper closes.
    pub grasp: usize,
    /// The opening to command before the grasp (m).
    pub opening: f64,
    /// How far the grasp moved along the closing axis (m).
    pub moved: f64,
    /// How far the points between the jaws reached from the point it moved onto (m).
    pub reach: f64,
}

/// The scene points between jaws `opening` apart at `pose`: their offsets along the closing
/// axis (tool y), sorted.
///
/// # Example
/// ```
/// use lfd_executor::strand::{between_jaws, StrandParams};
/// use lfd_msgs::geometry_msgs::Pose;
/// // A gripper pointing down (tool x along −z), closing along world y.
/// let mut pose = Pose::default();
/// pose.orientation.y = std::f64::consts::FRAC_1_SQRT_2;
/// pose.orientation.w = std::f64::consts::FRAC_1_SQRT_2;
/// // Two strands along world x, 2.5 cm apart; a point off the jaws' plane; one outside them.
/// let scene = [[0.0, 0.029, 0.0], [0.0, 0.004, 0.0], [0.05, 0.0, 0.0], [0.0, -0.05, 0.0]];
/// let y = between_jaws(&pose, 0.08, &scene, &StrandParams::default());
/// assert_eq!(y.len(), 2);
/// assert!((y[0] - 0.004).abs() < 1e-9 && (y[1] - 0.029).abs() < 1e-9);
/// ```
pub fn between_jaws(
    pose: &Pose,
    opening: f64,
    scene_n: &[[f64; 3]],
    params: &StrandParams,
) -> Vec<f64> {
    let r = rotation(pose);
    let p = Vector3::new(pose.position.x, pose.position.y, pose.position.z);
    let mut y_n: Vec<f64> = scene_n
        .iter()
        .map(|q| r.inverse_transform_vector(&(Vector3::new(q[0], q[1], q[2]) - p)))
        .filter(|l| {
            l.z.abs() <= params.pad_half_width
                && l.x >= -params.finger_length
                && l.x <= params.pad_half_width
                && l.y.abs() <= 0.5 * opening
        })
        .map(|l| l.y)
        .collect();
    y_n.sort_by(f64::total_cmp);
    y_n
}

/// Makes every grasp of `transferred` take one strand of `scene_n`. For each grasp, the
/// points between the jaws as wide as the demonstration had them when it closed; when they
/// reach farther than `strand_width` from the one nearest the jaws' centre, the grasp (its
/// approach blended in, its carry with it) moves along the closing axis onto that point, and
/// the jaws are to open only `narrow_opening` before it (at most as wide as demonstrated).
///
/// # Returns
/// The grasps moved, with the opening to command before each.
///
/// # Example
/// ```
/// use lfd_executor::strand::{one_strand, StrandParams};
/// # use lfd_executor::DemoMotion;
/// # use lfd_msgs::geometry_msgs::Pose;
/// # let mut down = Pose::default();
/// # down.orientation.y = std::f64::consts::FRAC_1_SQRT_2;
/// # down.orientation.w = std::f64::consts::FRAC_1_SQRT_2;
/// // One tool frame pointing down, open (6 cm, 4.5 cm) and then closed (sample 2).
/// let motion = DemoMotion {
///     demo_id: "demo-1".into(),
///     segment_index: 1,
///     frame_id: "base_footprint".into(),
///     joint_names: vec![],
///     positions_tj: vec![vec![]; 3],
///     times_t: vec![0.0, 1.0, 2.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![down; 3]],
///     grippers_tf: vec![vec![0.06], vec![0.045], vec![0.0]],
/// };
/// let mut transferred = motion.tool_poses_ft.clone();
/// // The strand 4 mm to one side of the jaws' centre, a tip 1.5 cm beyond it.
/// let scene = [[0.0, 0.004, 0.0], [0.0, 0.019, 0.0]];
/// let moved = one_strand(&motion, &mut transferred, &scene, 0.04, &StrandParams::default());
/// assert_eq!(moved.len(), 1);
/// assert!((moved[0].opening - 0.02).abs() < 1e-12);
/// assert!((transferred[0][2].position.y - 0.004).abs() < 1e-9);
/// ```
pub fn one_strand(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    scene_n: &[[f64; 3]],
    closed_below: f64,
    params: &StrandParams,
) -> Vec<NarrowGrasp> {
    let mut out = Vec::new();
    each_grasp(
        motion,
        transferred,
        closed_below,
        |f, _, poses, (from, grasp, t)| {
            let demonstrated = (from..grasp)
                .rev()
                .filter_map(|k| motion.grippers_tf[k].get(f).copied())
                .find(|g| *g >= closed_below)
                .unwrap_or(closed_below);
            let y_n = between_jaws(&poses[grasp], demonstrated, scene_n, params);
            let Some(centre) = y_n
                .iter()
                .copied()
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            else {
                return;
            };
            let reach = y_n.iter().map(|y| (y - centre).abs()).fold(0.0, f64::max);
            if reach > params.strand_width {
                let d = rotation(&poses[grasp]) * Vector3::new(0.0, centre, 0.0);
                shift_grasp(motion, poses, (from, grasp, t), [d.x, d.y, d.z]);
                out.push(NarrowGrasp {
                    frame: f,
                    grasp,
                    opening: params.narrow_opening.min(demonstrated),
                    moved: centre,
                    reach,
                });
            }
        },
    );
    out
}

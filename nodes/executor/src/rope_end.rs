//! Corrective grasps that take the rope by its ends where the camera sees them
//! ([`take_ends`]).
//!
//! Why: a corrective segment starts from a rope left bunched or twisted, where the map fitted
//! between the demonstrated rope and the scene's is least sure, and a transferred grasp meant
//! for an end lands beside the rope, or on a strand in the middle of the bunch. On tuning
//! seeds 141–340 (d_pert 3 cm, `out/eval36`'s library) 12 of 200 trials failed, each with 3–10
//! missed grasps, most of them a straightening's grasp that closed a few centimetres off the
//! rope's end and was repeated from the same rope. The rope's ends are what a person looks
//! for there, and they are easy to see where the rope stops, even where it crosses itself
//! ([`lfd_registration::rope::rope_path`]).

use lfd_msgs::geometry_msgs::Pose;
use lfd_registration::rope::{rope_path, RopeCurve, RopeTraceParams};

use crate::corrective::{each_grasp, move_grasp_to};
use crate::segment::DemoMotion;

/// A demonstrated grasp this far (m, seen from above) or nearer to the demonstrated rope
/// is a grasp on it; one farther off took something else, and is left alone.
const ON_ROPE: f64 = 0.03;

/// A grasp that [`take_ends`] moved onto an end of the scene's rope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndGrasp {
    /// The tool frame (index into the segment's tool frames).
    pub frame: usize,
    /// The sample where its gripper closes.
    pub grasp: usize,
    /// How far in from its end the demonstrator took the rope, along it (m); the grasp takes
    /// the scene's rope as far in from the matching end.
    pub from_end: f64,
    /// How far the grasp moved, seen from above (m).
    pub moved: f64,
}

/// Which end of a traced rope: where its arc length starts, or where it ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum End {
    First,
    Last,
}

impl End {
    fn other(self) -> Self {
        match self {
            End::First => End::Last,
            End::Last => End::First,
        }
    }

    /// The point `from_end` in from this end of `curve`.
    fn point(self, curve: &RopeCurve, from_end: f64) -> nalgebra::Vector3<f64> {
        match self {
            End::First => curve.at(from_end),
            End::Last => curve.at(curve.length() - from_end),
        }
    }
}

/// Moves each grasp of a corrective segment that took the demonstrated rope within `within`
/// (m, along the rope) of one of its ends onto the scene's rope, as far in from the matching
/// end.
///
/// The ends are the rope's ends as each cloud shows them (`look_n`, the rope the segment was
/// demonstrated on, and `scene_n`, the rope now; [`lfd_registration::rope::rope_path`]). Which scene end matches which
/// demonstrated end is the pairing that puts the moved grasps nearer the transferred ones
/// (summed over the segment's end grasps): the transfer is unsure of where an end lies, but
/// not of which side of the rope it is on. Each grasp moves horizontally, at the
/// demonstrated grasp's height above the table, its approach and carry with it (as
/// [`crate::corrective::snap_grasps`]). Grasps that were not at an end, and every grasp when
/// either cloud has no path (too few points, in pieces), stay as transferred.
///
/// # Returns
/// The grasps moved.
///
/// # Example
/// ```
/// use lfd_executor::rope_end::take_ends;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// let at = |x: f64, y: f64| {
///     let mut p = Pose::default();
///     (p.position.x, p.position.y, p.orientation.w) = (x, y, 1.0);
///     p
/// };
/// // Demonstrated on a rope along y from -0.5 to 0.5: the gripper takes it 5 cm in from
/// // the end at y = -0.5 (it closes at sample 1).
/// let look: Vec<[f64; 3]> = (0..=200).map(|i| [0.6, -0.5 + i as f64 * 0.005, 0.0]).collect();
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 3], times_t: vec![0.0, 1.0, 2.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![at(0.6, -0.45); 3]],
///     grippers_tf: [0.08, 0.0, 0.0].iter().map(|g| vec![*g]).collect(),
/// };
/// // Now the rope is 30 cm shorter at that end (it lies bunched elsewhere): its end is at
/// // y = -0.2, and the transfer put the grasp 8 cm off it.
/// let scene: Vec<[f64; 3]> = (0..=140).map(|i| [0.6, -0.2 + i as f64 * 0.005, 0.0]).collect();
/// let mut moved = vec![vec![at(0.62, -0.30); 3]];
/// let taken = take_ends(&motion, &mut moved, &look, &scene, 0.04, 0.12);
/// assert_eq!(taken.len(), 1);
/// let p = moved[0][1].position;
/// assert!((p.x - 0.6).abs() < 0.005 && (p.y + 0.15).abs() < 0.01, "{p:?}");
/// assert_eq!(moved[0][0].position.y, -0.30); // the segment's start stays
/// ```
pub fn take_ends(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    look_n: &[[f64; 3]],
    scene_n: &[[f64; 3]],
    closed_below: f64,
    within: f64,
) -> Vec<EndGrasp> {
    let params = RopeTraceParams::default();
    let (Some(demo_rope), Some(scene_rope)) =
        (rope_path(look_n, &params), rope_path(scene_n, &params))
    else {
        return Vec::new();
    };
    // The end grasps: (frame, grasp sample, demonstrated end, from the end, transferred x y).
    let mut ends: Vec<(usize, usize, End, f64, [f64; 2])> = Vec::new();
    each_grasp(motion, transferred, closed_below, |f, demo, poses, run| {
        let g = demo[run.1].position;
        let (s, off) = demo_rope.nearest_xy(g.x, g.y);
        let (end, from_end) = if s <= demo_rope.length() - s {
            (End::First, s)
        } else {
            (End::Last, demo_rope.length() - s)
        };
        if off <= ON_ROPE && from_end <= within {
            let p = poses[run.1].position;
            ends.push((f, run.1, end, from_end, [p.x, p.y]));
        }
    });
    if ends.is_empty() {
        return Vec::new();
    }
    // The pairing of ends, as traced or reversed, that moves the grasps least.
    let moved_by = |flip: bool| -> f64 {
        ends.iter()
            .map(|&(_, _, end, from_end, [x, y])| {
                let q = if flip { end.other() } else { end }.point(&scene_rope, from_end);
                (q.x - x).hypot(q.y - y)
            })
            .sum()
    };
    let flip = moved_by(true) < moved_by(false);
    let mut taken = Vec::new();
    each_grasp(motion, transferred, closed_below, |f, demo, poses, run| {
        let Some(&(_, _, end, from_end, _)) = ends.iter().find(|e| e.0 == f && e.1 == run.1) else {
            return;
        };
        let q = if flip { end.other() } else { end }.point(&scene_rope, from_end);
        let d = move_grasp_to(motion, poses, demo, run, [q.x, q.y]);
        taken.push(EndGrasp {
            frame: f,
            grasp: run.1,
            from_end,
            moved: d[0].hypot(d[1]),
        });
    });
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> Pose {
        let mut p = Pose::default();
        (p.position.x, p.position.y, p.orientation.w) = (x, y, 1.0);
        p
    }

    /// Two tool frames: frame 0 closes at sample 1 and frame 1 at sample 2, at `grasps`.
    fn two_hands(grasps: [[f64; 2]; 2]) -> DemoMotion {
        DemoMotion {
            demo_id: "d".into(),
            segment_index: 0,
            frame_id: "base_footprint".into(),
            joint_names: vec![],
            positions_tj: vec![vec![]; 4],
            times_t: vec![0.0, 1.0, 2.0, 3.0],
            tool_frames: vec!["r_gripper_tool_frame".into(), "l_gripper_tool_frame".into()],
            tool_poses_ft: grasps.iter().map(|g| vec![at(g[0], g[1]); 4]).collect(),
            grippers_tf: vec![
                vec![0.08, 0.08],
                vec![0.0, 0.08],
                vec![0.0, 0.0],
                vec![0.0, 0.0],
            ],
        }
    }

    /// A straight rope along y from -0.5 to 0.5 at x = 0.6.
    fn line() -> Vec<[f64; 3]> {
        (0..=200)
            .map(|i| [0.6, -0.5 + i as f64 * 0.005, 0.0])
            .collect()
    }

    /// A rope bunched into a loop that crosses itself, its ends at (0.75, -0.25) and
    /// (0.55, 0.10): in along -x, once round a circle of 8 cm radius, and out along +y
    /// across the circle.
    fn bunched() -> Vec<[f64; 3]> {
        let mut pts: Vec<[f64; 3]> = (0..=30)
            .map(|i| [0.75 - i as f64 * 0.005, -0.25, 0.0])
            .collect();
        pts.extend((1..=250).map(|i| {
            let a = -std::f64::consts::FRAC_PI_2 + i as f64 * std::f64::consts::TAU / 250.0;
            [0.6 + 0.08 * a.cos(), -0.17 + 0.08 * a.sin(), 0.0]
        }));
        pts.extend((1..=10).map(|i| [0.6 - i as f64 * 0.005, -0.25, 0.0]));
        pts.extend((1..=70).map(|i| [0.55, -0.25 + i as f64 * 0.005, 0.0]));
        pts
    }

    #[test]
    fn each_hand_takes_the_end_on_its_side_of_a_bunched_rope() {
        // Demonstrated: the right hand (frame 0) 6 cm in from the end at y = -0.5, the left
        // hand 8 cm in from the end at y = 0.5.
        let motion = two_hands([[0.6, -0.44], [0.6, 0.42]]);
        // Transferred onto the bunch: both land off the rope, each on its own side.
        let mut moved = vec![vec![at(0.70, -0.30); 4], vec![at(0.50, 0.05); 4]];
        let taken = take_ends(&motion, &mut moved, &line(), &bunched(), 0.04, 0.12);
        assert_eq!(taken.len(), 2, "{taken:?}");
        let g0 = moved[0][1].position;
        let g1 = moved[1][2].position;
        // 6 cm in from (0.75, -0.25) along the way in; 8 cm in from (0.55, 0.10).
        assert!(
            (g0.x - 0.69).abs() < 0.012 && (g0.y + 0.25).abs() < 0.012,
            "{g0:?}"
        );
        assert!(
            (g1.x - 0.55).abs() < 0.012 && (g1.y - 0.02).abs() < 0.012,
            "{g1:?}"
        );
        // The frames' samples before their approaches start stay.
        assert_eq!(moved[0][0].position.x, 0.70);
        assert_eq!(moved[1][0].position.x, 0.50);
    }

    #[test]
    fn the_pairing_follows_the_transferred_grasps_not_the_trace_direction() {
        // As above, with the transferred grasps swapped between the sides: each hand now
        // goes to the other end.
        let motion = two_hands([[0.6, -0.44], [0.6, 0.42]]);
        let mut moved = vec![vec![at(0.50, 0.05); 4], vec![at(0.70, -0.30); 4]];
        take_ends(&motion, &mut moved, &line(), &bunched(), 0.04, 0.12);
        let g0 = moved[0][1].position;
        let g1 = moved[1][2].position;
        assert!(
            (g0.x - 0.55).abs() < 0.012 && (g0.y - 0.04).abs() < 0.012,
            "{g0:?}"
        );
        assert!(
            (g1.x - 0.67).abs() < 0.012 && (g1.y + 0.25).abs() < 0.012,
            "{g1:?}"
        );
    }

    #[test]
    fn a_grasp_in_the_middle_or_off_the_rope_stays_as_transferred() {
        // 30 cm in from an end, and 5 cm beside the rope near an end.
        let motion = two_hands([[0.6, -0.2], [0.65, 0.45]]);
        let mut moved = vec![vec![at(0.70, -0.30); 4], vec![at(0.50, 0.05); 4]];
        let before = moved.clone();
        assert!(take_ends(&motion, &mut moved, &line(), &bunched(), 0.04, 0.12).is_empty());
        assert_eq!(moved, before);
    }

    #[test]
    fn no_path_through_the_scene_leaves_every_grasp() {
        let motion = two_hands([[0.6, -0.44], [0.6, 0.42]]);
        let mut moved = vec![vec![at(0.70, -0.30); 4], vec![at(0.50, 0.05); 4]];
        let before = moved.clone();
        let two_points = [[0.6, 0.0, 0.0], [0.9, 0.0, 0.0]];
        assert!(take_ends(&motion, &mut moved, &line(), &two_points, 0.04, 0.12).is_empty());
        assert_eq!(moved, before);
    }
}

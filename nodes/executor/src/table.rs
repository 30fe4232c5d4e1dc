//! Rope laid down on the table: a transferred carry that would release the rope beyond the
//! region where the robot may lay it (the table, in from its edges) is bent so that it
//! releases at the region's nearest point ([`keep_places_in`]).
//!
//! Why: the map fitted between a perturbed rope and the demonstrated one carries the places
//! where a segment lays rope down along with the rope's shape. On the tuning seeds at d_pert
//! 10 cm, a drape transferred 7–9 cm towards the robot released the strand at x 0.40–0.42 m,
//! beyond the simulated table's near edge (0.45 m), and the whole rope slid to the floor: the
//! next look found no rope.

use lfd_msgs::geometry_msgs::Pose;

use crate::corrective::{closed_runs, closed_t, smoothstep, travelled};
use crate::segment::DemoMotion;

/// A horizontal region of the segment's frame (m): x from `x[0]` to `x[1]`, y from `y[0]` to
/// `y[1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaceRegion {
    /// x range.
    pub x: [f64; 2],
    /// y range.
    pub y: [f64; 2],
}

impl PlaceRegion {
    /// The point of the region nearest `(x, y)`.
    ///
    /// ```
    /// use lfd_executor::table::PlaceRegion;
    /// let r = PlaceRegion { x: [0.48, 1.07], y: [-0.57, 0.57] };
    /// assert_eq!(r.nearest(0.40, 0.1), (0.48, 0.1));
    /// assert_eq!(r.nearest(0.6, -0.7), (0.6, -0.57));
    /// ```
    pub fn nearest(&self, x: f64, y: f64) -> (f64, f64) {
        (
            x.clamp(self.x[0], self.x[1].max(self.x[0])),
            y.clamp(self.y[0], self.y[1].max(self.y[0])),
        )
    }
}

/// A carry that [`keep_places_in`] bent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovedPlace {
    /// The tool frame (index into the motion's tool frames).
    pub frame: usize,
    /// The last sample with the gripper closed (where it releases).
    pub release: usize,
    /// How far the release moved (x, y; m).
    pub moved: [f64; 2],
}

/// Keeps every release of `transferred` inside `region`: where the last closed sample of a
/// carry lies outside it, the carry bends towards the region's nearest point, from nothing
/// at the grasp to all of it at the release (by the fraction of the carry's path travelled),
/// and what follows the release moves with it, blending back over the approach to the next
/// grasp (to the segment's end when none follows).
///
/// # Returns
/// The carries bent.
///
/// # Example
/// ```
/// use lfd_executor::table::{keep_places_in, PlaceRegion};
/// # use lfd_executor::DemoMotion;
/// # use lfd_msgs::geometry_msgs::Pose;
/// // A carry along −x from 0.50 to 0.40 m (samples 1–3), then the release and a lift.
/// let at = |x: f64| { let mut p = Pose::default(); p.position.x = x; p };
/// let motion = DemoMotion {
///     demo_id: "demo-1".into(),
///     segment_index: 1,
///     frame_id: "base_footprint".into(),
///     joint_names: vec![],
///     positions_tj: vec![vec![]; 5],
///     times_t: vec![0.0, 1.0, 2.0, 3.0, 4.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![at(0.5), at(0.5), at(0.45), at(0.4), at(0.4)]],
///     grippers_tf: vec![vec![0.06], vec![0.0], vec![0.0], vec![0.0], vec![0.06]],
/// };
/// let mut transferred = motion.tool_poses_ft.clone();
/// let region = PlaceRegion { x: [0.48, 1.07], y: [-0.57, 0.57] };
/// let moved = keep_places_in(&motion, &mut transferred, 0.04, &region);
/// assert_eq!(moved.len(), 1);
/// let x: Vec<f64> = transferred[0].iter().map(|p| p.position.x).collect();
/// assert!((x[1] - 0.5).abs() < 1e-12, "the grasp stays");
/// assert!((x[3] - 0.48).abs() < 1e-12 && (x[4] - 0.48).abs() < 1e-12, "{x:?}");
/// ```
pub fn keep_places_in(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    closed_below: f64,
    region: &PlaceRegion,
) -> Vec<MovedPlace> {
    let n = motion.len();
    let mut out = Vec::new();
    for (f, poses) in transferred.iter_mut().enumerate() {
        if poses.len() != n || f >= motion.tool_frames.len() {
            continue;
        }
        let runs = closed_runs(&closed_t(motion, f, closed_below));
        for (r, &(grasp, end)) in runs.iter().enumerate() {
            let release = end - 1;
            let p = poses[release].position;
            let (x, y) = region.nearest(p.x, p.y);
            let d = [x - p.x, y - p.y];
            if d[0].hypot(d[1]) < 1e-9 {
                continue;
            }
            // The fraction of the carry's path travelled at each of its samples.
            let along = travelled(poses, grasp, release);
            let moves = along.last().is_some_and(|u| *u > 0.0);
            let next = runs.get(r + 1).map_or(n, |g| g.0);
            let (t0, t1) = (
                motion.times_t[release],
                motion.times_t[next.min(n) - 1].max(motion.times_t[release]),
            );
            for k in grasp..next {
                let w = if k <= release {
                    if moves {
                        smoothstep(along[k - grasp])
                    } else {
                        1.0
                    }
                } else if next == n || t1 <= t0 {
                    1.0
                } else {
                    1.0 - smoothstep((motion.times_t[k] - t0) / (t1 - t0))
                };
                poses[k].position.x += w * d[0];
                poses[k].position.y += w * d[1];
            }
            out.push(MovedPlace {
                frame: f,
                release,
                moved: d,
            });
        }
    }
    out
}

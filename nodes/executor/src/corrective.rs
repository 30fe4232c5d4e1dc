//! Corrective segments (recorded as `is_recovery`): they take the rope where the camera sees
//! it now and put it down where the demonstrator did. [`snap_grasps`] moves each grasp onto
//! the scene's rope cloud, [`place_on_table`] blends each carry from the transferred poses into
//! the demonstrated ones (the policy calls both, in that order, when `recovery_places_on_table`
//! is set).

use lfd_msgs::geometry_msgs::Pose;

use crate::segment::DemoMotion;

/// Lays what a corrective segment carries where its demonstration laid it on the table.
///
/// A corrective move (laying a bunched rope out straight, pulling an end back out) puts the
/// rope at places fixed on the table, not at places on the rope: warped by the map fitted
/// between the two ropes, those places move with the rope's shape and may leave the table or
/// the arms' reach. So, per tool frame, the poses from each grasp (the gripper closes) to its
/// release blend from the transferred pose to the demonstrated one, by the fraction of the
/// carry done (the distance the demonstrated tool has travelled since the grasp, smoothstep;
/// a hand that holds still while the other takes its end holds still here too), and after a
/// release they blend back to the transferred poses until the next grasp (staying where they
/// are when none follows). Approaches to a grasp stay transferred; the gripper takes the rope
/// where it lies now and puts it down where the demonstrator did.
///
/// Positions are blended linearly, orientations by normalized linear interpolation along the
/// shorter arc.
///
/// # Example
/// ```
/// use lfd_executor::corrective::place_on_table;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// let at = |x: f64| { let mut p = Pose::default(); p.position.x = x; p.orientation.w = 1.0; p };
/// // The demonstrator closed at sample 1, carried 1 m along x and let go after sample 3.
/// let demo_x = [0.0, 0.0, 0.5, 1.0, 1.0, 1.0];
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 6], times_t: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![demo_x.iter().map(|x| at(*x)).collect()],
///     grippers_tf: [0.08, 0.0, 0.0, 0.0, 0.08, 0.08].iter().map(|g| vec![*g]).collect(),
/// };
/// // The rope lies 0.2 m further along x: the transfer moved everything.
/// let mut moved = vec![demo_x.iter().map(|x| at(x + 0.2)).collect::<Vec<_>>()];
/// place_on_table(&motion, &mut moved, 0.04);
/// let x: Vec<f64> = moved[0].iter().map(|p| p.position.x).collect();
/// assert_eq!(x[0], 0.2); // the approach: where the rope lies now
/// assert_eq!(x[1], 0.2); // the grasp
/// assert!((x[2] - 0.6).abs() < 1e-12); // half the carry done: half way to the demonstration
/// assert_eq!(x[3], 1.0); // laid down where the demonstrator laid it
/// assert_eq!(x[5], 1.0); // no grasp follows: stays there
/// ```
pub fn place_on_table(motion: &DemoMotion, transferred: &mut [Vec<Pose>], closed_below: f64) {
    let n = motion.len();
    for (f, poses) in transferred.iter_mut().enumerate() {
        let (Some(demo), true) = (motion.tool_poses_ft.get(f), poses.len() == n) else {
            continue;
        };
        let closed = closed_t(motion, f, closed_below);
        // How far the demonstrated tool has travelled along samples a..=k, as a fraction of
        // a..=b: the blend follows the carry, not the clock (a hand that holds still while
        // the other one takes its end holds still here too).
        let travelled = |a: usize, b: usize| travelled(demo, a, b);
        // The weight of the demonstrated pose at each sample.
        let mut w_t = vec![0.0; n];
        let runs = closed_runs(&closed);
        for (r, &(grasp, end)) in runs.iter().enumerate() {
            let last = end - 1;
            for (k, u) in (grasp..=last).zip(travelled(grasp, last)) {
                w_t[k] = smoothstep(u);
            }
            // Open again: back towards the rope only if another grasp follows.
            let reached = w_t[last];
            match runs.get(r + 1).map(|next| next.0) {
                Some(g) => {
                    for (k, u) in (last..=g).zip(travelled(last, g)).skip(1) {
                        w_t[k] = reached * (1.0 - smoothstep(u));
                    }
                }
                None => {
                    for w in w_t.iter_mut().skip(end) {
                        *w = reached;
                    }
                }
            }
        }
        for (k, p) in poses.iter_mut().enumerate() {
            *p = blend(p, &demo[k], w_t[k]);
        }
    }
}

/// Moves each grasp of a corrective segment onto the rope as the camera sees it.
///
/// A corrective move takes the rope by its ends, where the map fitted between the two ropes
/// is least sure; a grasp a few centimetres past the end closes on nothing. So, per tool
/// frame, each grasp (the sample where the gripper closes) is moved horizontally onto the
/// nearest point of `scene_n` within `radius` (m), at the demonstrated grasp's height above
/// the table; the approach to it moves with it (from nothing at the previous release or the
/// segment's start to all of it at the grasp, smoothstep in time), and so does the carry
/// while the gripper stays closed. A grasp with no scene point within `radius` is left as
/// transferred. Call it before [`place_on_table`], which then carries the rope from the
/// moved grasp to the demonstrated place.
///
/// # Example
/// ```
/// use lfd_executor::corrective::snap_grasps;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// let at = |x: f64| { let mut p = Pose::default(); p.position.x = x; p.orientation.w = 1.0; p };
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 4], times_t: vec![0.0, 1.0, 2.0, 3.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![at(0.0); 4]],
///     grippers_tf: [0.08, 0.08, 0.0, 0.0].iter().map(|g| vec![*g]).collect(),
/// };
/// let mut moved = vec![vec![at(1.0); 4]];
/// // The rope is seen 2 cm beside the transferred grasp.
/// snap_grasps(&motion, &mut moved, &[[1.02, 0.0, 0.0], [1.5, 0.0, 0.0]], 0.04, 0.03);
/// let x: Vec<f64> = moved[0].iter().map(|p| p.position.x).collect();
/// assert_eq!(x[0], 1.0); // the segment's start stays
/// assert!((x[2] - 1.02).abs() < 1e-12 && (x[3] - 1.02).abs() < 1e-12); // grasp and carry
/// ```
pub fn snap_grasps(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    scene_n: &[[f64; 3]],
    closed_below: f64,
    radius: f64,
) {
    each_grasp(motion, transferred, closed_below, |_, demo, poses, run| {
        snap_grasp(motion, poses, demo, run, scene_n, radius);
    });
}

/// As [`snap_grasps`], for one grasp only: the one of tool frame `frame` whose gripper
/// closes at sample `grasp`. The retry of a grasp that closed on nothing: the same transfer,
/// from the same rope, would put the gripper where it missed again.
///
/// # Example
/// ```
/// use lfd_executor::corrective::snap_grasp_at;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// let at = |x: f64| { let mut p = Pose::default(); p.position.x = x; p.orientation.w = 1.0; p };
/// // Two grasps of one gripper: closed at samples 1 and 3.
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 4], times_t: vec![0.0, 1.0, 2.0, 3.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![at(0.0); 4]],
///     grippers_tf: [0.08, 0.0, 0.08, 0.0].iter().map(|g| vec![*g]).collect(),
/// };
/// let mut moved = vec![vec![at(1.0); 4]];
/// snap_grasp_at(&motion, &mut moved, &[[1.02, 0.0, 0.0]], 0.04, 0.03, 0, 3);
/// let x: Vec<f64> = moved[0].iter().map(|p| p.position.x).collect();
/// assert_eq!(x[1], 1.0); // the first grasp stays
/// assert!((x[3] - 1.02).abs() < 1e-12); // the second moves onto the rope
/// ```
pub fn snap_grasp_at(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    scene_n: &[[f64; 3]],
    closed_below: f64,
    radius: f64,
    frame: usize,
    grasp: usize,
) {
    each_grasp(motion, transferred, closed_below, |f, demo, poses, run| {
        if f == frame && run.1 == grasp {
            snap_grasp(motion, poses, demo, run, scene_n, radius);
        }
    });
}

/// A transferred grasp farther than this (m, horizontally) from every scene rope point closes
/// on nothing ([`snap_off_rope_grasps`], the executor's `off_rope_grasp_snap`): the rope is 10 mm thick, and the jaws' fingertips are
/// about as wide.
pub const OFF_ROPE: f64 = 0.015;

/// A grasp that [`snap_off_rope_grasps`] moved onto the rope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffRopeGrasp {
    /// Its tool frame (index into the segment's tool frames).
    pub frame: usize,
    /// The sample where the gripper closes.
    pub grasp: usize,
    /// How far the transferred grasp lay from the nearest scene point (m, horizontally).
    pub off: f64,
}

/// Each grasp of `transferred` with no point of `scene_n` within `on_rope` (m, horizontally)
/// would close on nothing: it moves onto the nearest scene point within `radius`, as
/// [`snap_grasps`] moves it. Grasps on the rope, and grasps with no point within `radius`,
/// are left as transferred.
///
/// Why: where the scene's rope is shaped unlike the demonstration's (a loop laid wider, an
/// end drawn shorter), the map puts a grasp meant for a strand beside it, or inside a loop.
/// The gripper closes on nothing there, and every segment of the same step of the knot
/// misses at the same place.
///
/// # Returns
/// The grasps moved.
///
/// # Example
/// ```
/// use lfd_executor::corrective::snap_off_rope_grasps;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// let at = |x: f64| { let mut p = Pose::default(); p.position.x = x; p.orientation.w = 1.0; p };
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 4], times_t: vec![0.0, 1.0, 2.0, 3.0],
///     tool_frames: vec!["r_gripper_tool_frame".into(), "l_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![at(0.0); 4], vec![at(0.0); 4]],
///     grippers_tf: [[0.08, 0.08], [0.08, 0.08], [0.0, 0.0], [0.0, 0.0]]
///         .iter().map(|g| g.to_vec()).collect(),
/// };
/// // The right grasp is 5 mm from the rope (on it); the left's 6 cm beside it.
/// let mut moved = vec![vec![at(1.005); 4], vec![at(1.56); 4]];
/// let scene = [[1.0, 0.0, 0.0], [1.5, 0.0, 0.0]];
/// let snapped = snap_off_rope_grasps(&motion, &mut moved, &scene, 0.04, 0.015, 0.1);
/// assert_eq!(snapped.len(), 1);
/// assert_eq!((snapped[0].frame, snapped[0].grasp), (1, 2));
/// assert!((moved[0][2].position.x - 1.005).abs() < 1e-12); // on the rope: left
/// assert!((moved[1][2].position.x - 1.5).abs() < 1e-12); // beside it: moved onto it
/// ```
pub fn snap_off_rope_grasps(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    scene_n: &[[f64; 3]],
    closed_below: f64,
    on_rope: f64,
    radius: f64,
) -> Vec<OffRopeGrasp> {
    let mut snapped = Vec::new();
    each_grasp(
        motion,
        transferred,
        closed_below,
        |frame, demo, poses, run| {
            let p = poses[run.1].position;
            let nearest = scene_n
                .iter()
                .map(|q| ((q[0] - p.x).hypot(q[1] - p.y), q))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((off, q)) = nearest.filter(|(d, _)| *d > on_rope && *d <= radius) {
                move_grasp_to(motion, poses, demo, run, [q[0], q[1]]);
                snapped.push(OffRopeGrasp {
                    frame,
                    grasp: run.1,
                    off,
                });
            }
        },
    );
    snapped
}

/// Moves the grasp at `grasp` horizontally onto the nearest point of `scene_n` within `radius`
/// (at the demonstrated grasp's height), its approach from `from` and its carry up to `t`
/// with it; leaves it when no point is that near.
fn snap_grasp(
    motion: &DemoMotion,
    poses: &mut [Pose],
    demo: &[Pose],
    (from, grasp, t): (usize, usize, usize),
    scene_n: &[[f64; 3]],
    radius: f64,
) {
    let p = poses[grasp].position;
    let nearest = scene_n
        .iter()
        .map(|q| ((q[0] - p.x).hypot(q[1] - p.y), q))
        .filter(|(d, _)| *d <= radius)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((_, q)) = nearest {
        move_grasp_to(motion, poses, demo, (from, grasp, t), [q[0], q[1]]);
    }
}

/// Moves the grasp of `run` (from, grasp, t) horizontally to `xy`, at the demonstrated grasp's
/// height above the table, its approach and carry with it ([`shift_grasp`]).
///
/// # Returns
/// The move.
pub(crate) fn move_grasp_to(
    motion: &DemoMotion,
    poses: &mut [Pose],
    demo: &[Pose],
    run: (usize, usize, usize),
    xy: [f64; 2],
) -> [f64; 3] {
    let (p, z) = (poses[run.1].position, demo[run.1].position.z);
    let d = [xy[0] - p.x, xy[1] - p.y, z - p.z];
    shift_grasp(motion, poses, run, d);
    d
}

/// Turns each grasp of `transferred` (per tool frame, the sample where the gripper closes) so
/// that it approaches the rope along the demonstrated grasp's approach axis (the tool frame's
/// x), by the least rotation from the transferred orientation; the approach to it turns with
/// it (from nothing at the previous release or the segment's start to all of it at the grasp,
/// smoothstep in time), and so does the carry while the gripper stays closed. Positions are
/// left as they are.
///
/// Why: the map's Jacobian tilts a transferred gripper (eq. 4). A tilted gripper pressed onto
/// the table stops with its fingertips above the rope and closes on nothing. Measured with
/// `knot_eval --mode in-process` (tuning seeds 41–100, d_pert 10 cm, one knot and one
/// straightening): the straightening missed a grasp in 51 of 109 steps, and 9 of 68 with its
/// grasps levelled; 45/60 tied against 53/60.
///
/// # Example
/// ```
/// use lfd_executor::corrective::level_grasps;
/// use lfd_executor::DemoMotion;
/// use lfd_msgs::geometry_msgs::Pose;
/// // The demonstration approaches straight down: the tool frame's x is −z (a quarter turn
/// // about y).
/// let (s, c) = (std::f64::consts::FRAC_PI_4.sin(), std::f64::consts::FRAC_PI_4.cos());
/// let down = |x: f64| {
///     let mut p = Pose::default();
///     p.position.x = x;
///     (p.orientation.y, p.orientation.w) = (s, c);
///     p
/// };
/// let motion = DemoMotion {
///     demo_id: "d".into(), segment_index: 0, frame_id: "base_footprint".into(),
///     joint_names: vec![], positions_tj: vec![vec![]; 4], times_t: vec![0.0, 1.0, 2.0, 3.0],
///     tool_frames: vec!["r_gripper_tool_frame".into()],
///     tool_poses_ft: vec![vec![down(0.0); 4]],
///     grippers_tf: [0.08, 0.08, 0.0, 0.0].iter().map(|g| vec![*g]).collect(),
/// };
/// // Transferred: the same, tilted by 0.3 rad about x.
/// let tilt = (0.15f64.sin(), 0.15f64.cos());
/// let tilted = {
///     let mut p = down(0.5);
///     // q_tilt * q_down, with q_tilt = (sin 0.15, 0, 0, cos 0.15) as (x, y, z, w).
///     let (tx, tw) = tilt;
///     (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w) =
///         (tx * c, tw * s, tx * s, tw * c);
///     p
/// };
/// let mut moved = vec![vec![tilted; 4]];
/// level_grasps(&motion, &mut moved, 0.04);
/// let x_axis_z = |p: &Pose| {
///     let o = p.orientation;
///     2.0 * (o.x * o.z - o.y * o.w) // the z component of the tool frame's x axis
/// };
/// assert!((x_axis_z(&tilted) + (0.3f64).cos()).abs() < 1e-9); // tilted 0.3 rad off −z
/// assert!((x_axis_z(&moved[0][2]) + 1.0).abs() < 1e-9); // the grasp: straight down
/// assert!((x_axis_z(&moved[0][3]) + 1.0).abs() < 1e-9); // and the carry
/// assert_eq!(moved[0][0], tilted); // the segment's start stays
/// assert_eq!(moved[0][2].position, tilted.position); // positions stay
/// ```
pub fn level_grasps(motion: &DemoMotion, transferred: &mut [Vec<Pose>], closed_below: f64) {
    each_grasp(motion, transferred, closed_below, |_, demo, poses, run| {
        level_grasp(motion, poses, &demo[run.1], run);
    });
}

/// Calls `f` with the tool frame's index, its demonstrated poses, the transferred ones and
/// (the approach's first sample, the grasp, one past the carry) for each grasp of each tool
/// frame of `transferred`,
/// in order (tool frames whose trajectory does not match the motion's length are skipped).
pub(crate) fn each_grasp(
    motion: &DemoMotion,
    transferred: &mut [Vec<Pose>],
    closed_below: f64,
    mut f: impl FnMut(usize, &[Pose], &mut [Pose], (usize, usize, usize)),
) {
    let n = motion.len();
    for (k, poses) in transferred.iter_mut().enumerate() {
        let (Some(demo), true) = (motion.tool_poses_ft.get(k), poses.len() == n) else {
            continue;
        };
        let closed = closed_t(motion, k, closed_below);
        let mut from = 0; // where the approach to the next grasp starts
        for (grasp, t) in closed_runs(&closed) {
            f(k, demo, poses, (from, grasp, t));
            from = t;
        }
    }
}

/// How much of a change at the grasp applies at sample `k` of its approach from `from`: 0 at
/// `from`, 1 from the grasp on (smoothstep in time).
fn approach_weight(motion: &DemoMotion, (from, grasp): (usize, usize), k: usize) -> f64 {
    let span = motion.times_t[grasp] - motion.times_t[from];
    if k >= grasp || span <= 0.0 {
        1.0
    } else {
        smoothstep((motion.times_t[k] - motion.times_t[from]) / span)
    }
}

/// Turns the grasp at sample `grasp` so that its approach axis (the tool frame's x) is the
/// demonstrated grasp's `demo`, by the least rotation: the map's Jacobian tilts a transferred
/// gripper, and a tilted gripper pressed onto the table holds its fingertips above the rope.
/// The approach from `from` turns with it (smoothstep in time), and the carry up to `t`.
fn level_grasp(
    motion: &DemoMotion,
    poses: &mut [Pose],
    demo: &Pose,
    (from, grasp, t): (usize, usize, usize),
) {
    use nalgebra::{UnitQuaternion, Vector3};
    let a_t = rotation(&poses[grasp]) * Vector3::x();
    let a_d = rotation(demo) * Vector3::x();
    let Some(turn) = UnitQuaternion::rotation_between(&a_t, &a_d) else {
        return;
    };
    for (k, pose) in poses.iter_mut().enumerate().take(t).skip(from) {
        let w = approach_weight(motion, (from, grasp), k);
        if w <= 0.0 {
            continue;
        }
        let r = UnitQuaternion::identity().slerp(&turn, w) * rotation(pose);
        let c = r.quaternion();
        pose.orientation.x = c.i;
        pose.orientation.y = c.j;
        pose.orientation.z = c.k;
        pose.orientation.w = c.w;
    }
}

/// Moves the grasp at sample `grasp` by `d`, its approach from `from` blending in (smoothstep
/// in time) and its carry up to `t` with it.
pub(crate) fn shift_grasp(
    motion: &DemoMotion,
    poses: &mut [Pose],
    (from, grasp, t): (usize, usize, usize),
    d: [f64; 3],
) {
    for (k, pose) in poses.iter_mut().enumerate().take(t).skip(from) {
        let w = approach_weight(motion, (from, grasp), k);
        pose.position.x += w * d[0];
        pose.position.y += w * d[1];
        pose.position.z += w * d[2];
    }
}

/// 3u² − 2u³ of `u` clamped to 0..=1: 0 and 1 at the ends, flat at both.
/// How far `poses` travel along samples a..=k, for each k of a..=b, as a fraction of a..=b
/// (all 0 when they do not move).
pub(crate) fn travelled(poses: &[Pose], a: usize, b: usize) -> Vec<f64> {
    let mut d = vec![0.0];
    for k in a + 1..=b {
        let (p, q) = (&poses[k - 1].position, &poses[k].position);
        let step = ((q.x - p.x).powi(2) + (q.y - p.y).powi(2) + (q.z - p.z).powi(2)).sqrt();
        d.push(d[d.len() - 1] + step);
    }
    let total = d[d.len() - 1];
    d.iter()
        .map(|x| if total > 1e-9 { x / total } else { 0.0 })
        .collect()
}

/// The orientation of `pose` as a rotation.
pub(crate) fn rotation(pose: &Pose) -> nalgebra::UnitQuaternion<f64> {
    let o = &pose.orientation;
    nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(o.w, o.x, o.y, o.z))
}

pub(crate) fn smoothstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// The runs of closed samples in `closed`: (first, one past the last), in order.
pub(crate) fn closed_runs(closed: &[bool]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut t = 0;
    while t < closed.len() {
        if closed[t] {
            let first = t;
            while t < closed.len() && closed[t] {
                t += 1;
            }
            runs.push((first, t));
        } else {
            t += 1;
        }
    }
    runs
}

/// Whether tool frame `f`'s gripper is closed (below `closed_below`) at each sample.
pub(crate) fn closed_t(motion: &DemoMotion, f: usize, closed_below: f64) -> Vec<bool> {
    motion
        .grippers_tf
        .iter()
        .map(|row| row.get(f).is_some_and(|g| *g < closed_below))
        .collect()
}

/// `a` moved towards `b` by the fraction `w` (positions linearly, orientations by normalized
/// linear interpolation along the shorter arc).
fn blend(a: &Pose, b: &Pose, w: f64) -> Pose {
    if w <= 0.0 {
        return *a;
    }
    if w >= 1.0 {
        return *b;
    }
    let mut p = *a;
    p.position.x += w * (b.position.x - a.position.x);
    p.position.y += w * (b.position.y - a.position.y);
    p.position.z += w * (b.position.z - a.position.z);
    let (qa, qb) = (&a.orientation, &b.orientation);
    let dot = qa.x * qb.x + qa.y * qb.y + qa.z * qb.z + qa.w * qb.w;
    let sign = if dot < 0.0 { -1.0 } else { 1.0 };
    let q = [
        (1.0 - w) * qa.x + w * sign * qb.x,
        (1.0 - w) * qa.y + w * sign * qb.y,
        (1.0 - w) * qa.z + w * sign * qb.z,
        (1.0 - w) * qa.w + w * sign * qb.w,
    ];
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    if norm > 1e-12 {
        p.orientation.x = q[0] / norm;
        p.orientation.y = q[1] / norm;
        p.orientation.z = q[2] / norm;
        p.orientation.w = q[3] / norm;
    }
    p
}

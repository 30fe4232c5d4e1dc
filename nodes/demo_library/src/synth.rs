//! Synthetic recordings, for tests, benchmarks and `lfd demos bench`: a scripted two-arm
//! motion whose right gripper grasps and releases `grasps` times, sampled at 50 Hz, with
//! tool poses along a smooth path.

use crate::bag::BagMessage;
use crate::record::Sample;
use crate::segment::{Segment, SegmentData, SegmentInfo, SegmentKey};
use crate::store::Recording;

/// Joint names of the scripted motion (a subset of the PR2's).
pub const JOINTS: [&str; 9] = [
    "torso_lift_joint",
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_elbow_flex_joint",
    "r_gripper_joint",
    "l_shoulder_pan_joint",
    "l_shoulder_lift_joint",
    "l_elbow_flex_joint",
    "l_gripper_joint",
];

/// Samples per second of the scripted motion.
pub const RATE_HZ: f64 = 50.0;

/// The scripted motion: `n` samples from `t0_ns`. The right gripper (joint 4) is open (0.08)
/// except that sample `i` is closed (0.01) when `i % period` lies in
/// `[period/3, 2·period/3)`, `period = n / grasps`: `grasps` grasp-and-release cycles. The
/// left arm stays still.
///
/// # Returns
/// The samples, each with both tool poses.
pub fn scripted_samples(n: usize, grasps: usize, t0_ns: i64) -> Vec<Sample> {
    let period = n.checked_div(grasps).unwrap_or(usize::MAX);
    (0..n)
        .map(|i| {
            let t = i as f64 / RATE_HZ;
            let closed = grasps > 0 && {
                let r = i % period;
                r >= period / 3 && r < 2 * period / 3
            };
            let positions = vec![
                0.3,
                -0.3 + 0.2 * (0.5 * t).sin(),
                0.4 + 0.1 * (0.3 * t).cos(),
                -1.2 + 0.05 * t,
                if closed { 0.01 } else { 0.08 },
                0.3,
                0.4,
                -1.2,
                0.08,
            ];
            let rp = [
                0.6 + 0.1 * (0.5 * t).sin(),
                -0.2 + 0.05 * t,
                0.80,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
            ];
            let lp = [0.6, 0.3, 0.85, 0.0, 0.0, 0.0, 1.0];
            Sample {
                stamp_ns: t0_ns + (i as f64 * 1e9 / RATE_HZ) as i64,
                names: JOINTS.iter().map(|s| s.to_string()).collect(),
                positions,
                tool_poses: vec![Some(rp), Some(lp)],
            }
        })
        .collect()
}

/// A one-segment recording of `demo_id` with the given look cloud and `samples` scripted
/// samples (no grasps), and a bag with one `/lfd/events` message per sample.
pub fn recording(
    demo_id: &str,
    task: &str,
    index: u32,
    look: Vec<[f64; 3]>,
    samples: usize,
    is_done: bool,
) -> Recording {
    let s = scripted_samples(samples, 0, 1_000_000_000);
    let data = SegmentData {
        look_cloud: look,
        joint_names: JOINTS.iter().map(|s| s.to_string()).collect(),
        stamps_ns: s.iter().map(|x| x.stamp_ns).collect(),
        positions: s.iter().map(|x| x.positions.clone()).collect(),
        tool_frames: vec!["r_gripper_tool_frame".into(), "l_gripper_tool_frame".into()],
        tool_poses: (0..2)
            .map(|j| {
                s.iter()
                    .map(|x| x.tool_poses[j].unwrap_or([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]))
                    .collect()
            })
            .collect(),
        gripper_joints: vec!["r_gripper_joint".into(), "l_gripper_joint".into()],
        gripper_values: s
            .iter()
            .map(|x| vec![x.positions[4], x.positions[8]])
            .collect(),
    };
    let info = SegmentInfo {
        key: SegmentKey {
            demo_id: demo_id.into(),
            index,
        },
        task: task.into(),
        arms_used: vec!["right".into()],
        is_done,
        is_recovery: false,
        note: String::new(),
        created_ns: 1_700_000_000_000_000_000,
        num_points: data.look_cloud.len() as u32,
        duration: data.duration(),
    };
    let bag = s
        .iter()
        .map(|x| BagMessage {
            topic: "/lfd/events".into(),
            type_name: "std_msgs/msg/String",
            log_time_ns: x.stamp_ns as u64,
            cdr: lfd_msgs::cdr::try_to_cdr(&(format!("sample at {}", x.stamp_ns),))
                .unwrap_or_default(),
        })
        .collect();
    Recording {
        demo_id: demo_id.into(),
        task: task.into(),
        segments: vec![Segment { info, data }],
        bag,
    }
}

/// As [`recording`] (a "done" segment of `states` scripted samples, a look cloud of 50
/// points at the origin), restamped one sample every `period_ns` from 1 s: a robot's
/// recording at its own rate.
///
/// # Example
/// ```
/// let rec = lfd_demo_library::synth::recording_at_rate("demo-000001", "long", 6000, 10_000_000);
/// let d = &rec.segments[0].data;
/// assert_eq!(d.stamps_ns.len(), 6000);
/// assert_eq!(d.stamps_ns[5999], 1_000_000_000 + 5999 * 10_000_000);
/// assert!((rec.segments[0].info.duration - 59.99).abs() < 1e-9);
/// ```
pub fn recording_at_rate(demo_id: &str, task: &str, states: usize, period_ns: i64) -> Recording {
    let mut rec = recording(demo_id, task, 0, vec![[0.0; 3]; 50], states, true);
    let seg = &mut rec.segments[0];
    for (k, t) in seg.data.stamps_ns.iter_mut().enumerate() {
        *t = 1_000_000_000 + k as i64 * period_ns;
    }
    seg.info.duration = seg.data.duration();
    rec
}

/// One demonstration whose segment `i` has look cloud `clouds[i]` (each with `samples`
/// scripted samples; the last segment is the done state) and no bag messages: a synthetic
/// library in one commit.
///
/// # Example
/// ```
/// let clouds = vec![vec![[0.0, 0.0, 0.0]; 3], vec![[1.0, 0.0, 0.0]; 4]];
/// let rec = lfd_demo_library::synth::multi_segment_recording("demo-000001", "t", &clouds, 2);
/// assert_eq!(rec.segments.len(), 2);
/// assert_eq!(rec.segments[1].info.key.index, 1);
/// assert!(rec.segments[1].info.is_done && !rec.segments[0].info.is_done);
/// ```
pub fn multi_segment_recording(
    demo_id: &str,
    task: &str,
    clouds: &[Vec<[f64; 3]>],
    samples: usize,
) -> Recording {
    let n = clouds.len();
    let segments = clouds
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            recording(demo_id, task, i as u32, c.clone(), samples, i + 1 == n).segments
        })
        .collect();
    Recording {
        demo_id: demo_id.into(),
        task: task.into(),
        segments,
        bag: Vec::new(),
    }
}

/// The transform of a scripted tool pose (`[x, y, z, qx, qy, qz, qw]`) as TF publishes it:
/// `child` in `parent` at `stamp` (tests and benchmarks that play the robot).
///
/// ```
/// use lfd_demo_library::synth::{scripted_samples, tool_transform};
/// let s = &scripted_samples(1, 0, 0)[0];
/// let t = tool_transform("base_footprint", "r_gripper_tool_frame", &s.tool_poses[0].unwrap(), Default::default());
/// assert_eq!(t.transform.translation.z, 0.80);
/// ```
pub fn tool_transform(
    parent: &str,
    child: &str,
    pose: &crate::segment::PoseXyzQuat,
    stamp: lfd_msgs::builtin_interfaces::Time,
) -> lfd_msgs::geometry_msgs::TransformStamped {
    use lfd_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
    let p = pose;
    TransformStamped {
        header: lfd_msgs::std_msgs::Header {
            stamp,
            frame_id: parent.into(),
        },
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 {
                x: p[0],
                y: p[1],
                z: p[2],
            },
            rotation: Quaternion {
                x: p[3],
                y: p[4],
                z: p[5],
                w: p[6],
            },
        },
    }
}

//! The `demo_library` node's logic without DDS: its parameters, and the answers to
//! `ListDemos`, `GetDemo`, `DeleteDemo` and `FindNearestDemo` from a library.

use lfd_msgs::builtin_interfaces::{Duration, Time};
use lfd_msgs::geometry_msgs::{Point, Pose, PoseArray, Quaternion};
use lfd_msgs::lfd::{
    DeleteDemoRequest, DeleteDemoResponse, DemoSegment, FindNearestDemoRequest,
    FindNearestDemoResponse, GetDemoRequest, GetDemoResponse, ListDemosRequest, ListDemosResponse,
};
use lfd_msgs::std_msgs::Header;
use lfd_msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use lfd_robot::pr2::{names, Arm, RIGHT_LEFT};
use lfd_ros::cloud2::{decode, encode, EncodeOptions};
use lfd_ros::{ParamSpec, ParamValue};

use crate::nearest::NearestIndex;
use crate::segment::{Segment, SegmentInfo};
use crate::store::Library;

/// The node's parameters (besides the common ones of every lfd node).
pub fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new(
            "library",
            ParamValue::String("lfd_demos.db".into()),
            "the library file (SQLite; raw recordings go to <library>.bags/); created if missing",
        ),
        ParamSpec::new(
            "rope_service",
            ParamValue::String("/perception/get_rope_cloud".into()),
            "perception's GetRopeCloud service, called at LOOK and after each release",
        ),
        ParamSpec::new(
            "camera_topic",
            ParamValue::String("/head_mount_kinect/depth_registered/points".into()),
            "raw camera cloud kept with each look in the bag (\"\" = do not keep); the first LOOK before any frame waits up to look_timeout for one",
        ),
        ParamSpec::new(
            "base_frame",
            ParamValue::String("base_footprint".into()),
            "frame of the recorded tool poses",
        ),
        ParamSpec::new(
            "tool_frames",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::tool_frame)),
            "tool frames recorded, one per arm",
        ),
        ParamSpec::new(
            "gripper_joints",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::gripper_joint)),
            "gripper joints, one per arm (same order)",
        ),
        ParamSpec::new(
            "arms",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::name)),
            "arm names (same order)",
        ),
        ParamSpec::new(
            "arm_prefixes",
            ParamValue::StringArray(names(&RIGHT_LEFT, Arm::prefix)),
            "prefix of each arm's joint names (same order)",
        ),
        ParamSpec::new(
            "gripper_closed_below",
            ParamValue::Double(0.04),
            "a gripper is closed below this opening, metres (rapprentice: 0.04)",
        )
        .range(0.0, 1.0),
        ParamSpec::new(
            "max_record_rate",
            ParamValue::Double(0.0),
            "most joint-state samples per second kept in a segment, Hz (0 = every joint state, at the robot's rate)",
        )
        .range(0.0, 10000.0),
        ParamSpec::new(
            "look_timeout",
            ParamValue::Double(5.0),
            "how long LOOK (and a look after a release) waits for the rope cloud, seconds",
        )
        .range(0.1, 600.0),
        ParamSpec::new(
            "state_sync_timeout",
            ParamValue::Double(1.0),
            "at START and STOP, how long to wait for a /joint_states message published after the request arrived (by its source timestamp), so that every state the robot sent before it has been received, seconds (0 = take only those already received)",
        )
        .range(0.0, 60.0),
        ParamSpec::new(
            "prefilter",
            ParamValue::Integer(1000),
            "find_nearest: with more segments than this, register only the best this-many by shape descriptor (0 = register all). The descriptor is a coarse filter: leave-one-out over a 226-segment library recorded from start layouts, the nearest segment by registration cost was the descriptor's 203rd at worst",
        )
        .range(0.0, 1e9),
    ]
}

/// A segment summary as the message.
pub fn info_to_msg(i: &SegmentInfo) -> DemoSegment {
    DemoSegment {
        id: i.key.demo_id.clone(),
        task: i.task.clone(),
        segment_index: i.key.index,
        arms_used: i.arms_used.clone(),
        is_done: i.is_done,
        is_recovery: i.is_recovery,
        created: ns_to_time(i.created_ns),
        num_points: i.num_points,
        duration: i.duration,
    }
}

/// Nanoseconds as a ROS time.
pub fn ns_to_time(ns: i64) -> Time {
    Time::from_nanos(ns)
}

fn ns_to_duration(ns: i64) -> Duration {
    Duration::from_nanos(ns)
}

/// A stored segment as the `GetDemo` reply.
pub fn segment_to_msg(s: &Segment, base_frame: &str) -> GetDemoResponse {
    let d = &s.data;
    let t0 = d.stamps_ns.first().copied().unwrap_or(0);
    let header = Header {
        stamp: ns_to_time(t0),
        frame_id: base_frame.to_string(),
    };
    let look_cloud = encode(
        header.clone(),
        &d.look_cloud,
        None,
        EncodeOptions::default(),
    )
    .unwrap_or_default();
    let joint_trajectory = JointTrajectory {
        header: header.clone(),
        joint_names: d.joint_names.clone(),
        points: d
            .positions
            .iter()
            .zip(&d.stamps_ns)
            .map(|(p, t)| JointTrajectoryPoint {
                positions: p.clone(),
                time_from_start: ns_to_duration(t - t0),
                ..Default::default()
            })
            .collect(),
    };
    let tool_poses = d
        .tool_poses
        .iter()
        .map(|row| PoseArray {
            header: header.clone(),
            poses: row
                .iter()
                .map(|p| Pose {
                    position: Point {
                        x: p[0],
                        y: p[1],
                        z: p[2],
                    },
                    orientation: Quaternion {
                        x: p[3],
                        y: p[4],
                        z: p[5],
                        w: p[6],
                    },
                })
                .collect(),
        })
        .collect();
    GetDemoResponse {
        success: true,
        message: format!("{} samples over {:.2} s", d.len(), d.duration()),
        segment: info_to_msg(&s.info),
        look_cloud,
        joint_trajectory,
        tool_poses,
        tool_frames: d.tool_frames.clone(),
        gripper_values: d.gripper_values.iter().flatten().copied().collect(),
        stamps: d.stamps_ns.iter().map(|t| ns_to_time(*t)).collect(),
    }
}

/// The library, or why it could not be opened (the node keeps answering with that reason).
pub type MaybeLibrary = Result<Library, String>;

fn lib_err(lib: &MaybeLibrary) -> Option<String> {
    lib.as_ref().err().cloned()
}

/// Answers `ListDemos`.
pub fn handle_list(lib: &MaybeLibrary, req: &ListDemosRequest) -> ListDemosResponse {
    let Ok(l) = lib else {
        return ListDemosResponse {
            success: false,
            message: lib_err(lib).unwrap_or_default(),
            ..Default::default()
        };
    };
    let task = (!req.task.is_empty()).then_some(req.task.as_str());
    match l.list(task) {
        Ok(v) => ListDemosResponse {
            success: true,
            message: format!("{} segments", v.len()),
            segments: v.iter().map(info_to_msg).collect(),
        },
        Err(e) => ListDemosResponse {
            success: false,
            message: e.to_string(),
            ..Default::default()
        },
    }
}

/// Answers `GetDemo`.
pub fn handle_get(lib: &MaybeLibrary, req: &GetDemoRequest, base_frame: &str) -> GetDemoResponse {
    let Ok(l) = lib else {
        return GetDemoResponse {
            success: false,
            message: lib_err(lib).unwrap_or_default(),
            ..Default::default()
        };
    };
    match l.get(&req.demo_id, req.segment_index) {
        Ok(s) => segment_to_msg(&s, base_frame),
        Err(e) => GetDemoResponse {
            success: false,
            message: e.to_string(),
            ..Default::default()
        },
    }
}

/// Answers `DeleteDemo`.
pub fn handle_delete(
    lib: &mut MaybeLibrary,
    index: &mut NearestIndex,
    req: &DeleteDemoRequest,
) -> DeleteDemoResponse {
    let l = match lib {
        Ok(l) => l,
        Err(e) => {
            return DeleteDemoResponse {
                success: false,
                message: e.clone(),
                segments_deleted: 0,
            }
        }
    };
    match l.delete(&req.demo_id) {
        Ok(n) => {
            index.invalidate();
            DeleteDemoResponse {
                success: true,
                message: format!("deleted {} ({n} segments)", req.demo_id),
                segments_deleted: n,
            }
        }
        Err(e) => DeleteDemoResponse {
            success: false,
            message: e.to_string(),
            segments_deleted: 0,
        },
    }
}

/// Answers `FindNearestDemo` (registration of the scene against the library's segments).
pub fn handle_find(
    lib: &MaybeLibrary,
    index: &mut NearestIndex,
    req: &FindNearestDemoRequest,
    prefilter: usize,
) -> FindNearestDemoResponse {
    let fail = |m: String| FindNearestDemoResponse {
        success: false,
        message: m,
        ..Default::default()
    };
    let Ok(l) = lib else {
        return fail(lib_err(lib).unwrap_or_default());
    };
    let scene = match decode(&req.scene) {
        Ok(c) => c,
        Err(e) => return fail(format!("scene: {e}")),
    };
    if scene.points.is_empty() {
        return fail(format!(
            "scene: the cloud has no finite points ({} points, {} NaN)",
            req.scene.width as u64 * req.scene.height as u64,
            scene.skipped
        ));
    }
    let task = (!req.task.is_empty()).then_some(req.task.as_str());
    let start = std::time::Instant::now();
    match index.find(l, &scene.points, req.top_k as usize, task, prefilter) {
        Ok((found, stats)) => FindNearestDemoResponse {
            success: true,
            message: format!(
                "{} of {} segments registered in {:.0} ms ({} prepared now){}",
                stats.registered,
                stats.candidates,
                start.elapsed().as_secs_f64() * 1e3,
                stats.prepared,
                if scene.skipped > 0 {
                    format!("; {} NaN scene points dropped", scene.skipped)
                } else {
                    String::new()
                }
            ),
            demo_ids: found.iter().map(|n| n.key.demo_id.clone()).collect(),
            segment_indices: found.iter().map(|n| n.key.index).collect(),
            costs: found.iter().map(|n| n.cost.total).collect(),
            is_done: found.iter().map(|n| n.is_done).collect(),
            is_recovery: found.iter().map(|n| n.is_recovery).collect(),
        },
        Err(e) => fail(e.to_string()),
    }
}

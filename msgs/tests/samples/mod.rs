//! Sample values of every type of the crate, shared by the wire-format and fuzz tests.
//!
//! Every type gets its `Default` and one or two values with every field distinct and
//! non-default (negative numbers, unicode strings, nested arrays of structs, odd-length byte
//! blocks, fixed arrays), so that a swapped, missing or mistyped field changes the bytes.

#![allow(dead_code)] // each test binary uses a part

pub mod prefixes;

use lfd_msgs::builtin_interfaces::{Duration, Time};
use lfd_msgs::control_msgs::*;
use lfd_msgs::geometry_msgs::*;
use lfd_msgs::lfd::*;
use lfd_msgs::sensor_msgs::*;
use lfd_msgs::sim::*;
use lfd_msgs::std_msgs::{ColorRGBA, Empty, Header};
use lfd_msgs::std_srvs::*;
use lfd_msgs::tf2_msgs::TFMessage;
use lfd_msgs::trajectory_msgs::*;
use lfd_msgs::unique_identifier_msgs::UUID;
use lfd_msgs::visualization_msgs::*;
use lfd_msgs::RosMessage;

/// A unicode string with 1-, 2-, 3-byte UTF-8 characters.
pub const UNI: &str = "nœud ✓ ロープ";

/// Decodes bytes and compares them with a sample value; `Err` says how they differ.
pub type Check = Box<dyn Fn(&[u8]) -> Result<(), String>>;

/// Type-erased samples of one type: its name, and its values as JSON, as our CDR, and a
/// decoder that checks bytes decode back to the value.
pub struct Sample {
    /// `pkg/kind/Name`.
    pub type_name: &'static str,
    /// The value as JSON (fields in declaration order).
    pub json: String,
    /// `to_cdr` of the value.
    pub cdr: Vec<u8>,
    /// Decodes bytes with `from_cdr` and compares with the value.
    pub check: Check,
    /// Decodes bytes with `from_cdr` and returns only its error (for fuzzing).
    pub decode: fn(&[u8]) -> Result<(), lfd_msgs::MsgError>,
    /// The length prefixes of `cdr` (strings, byte blocks, sequences), in order.
    pub prefixes: Vec<prefixes::Prefix>,
}

fn decode_only<T: RosMessage>(bytes: &[u8]) -> Result<(), lfd_msgs::MsgError> {
    lfd_msgs::from_cdr::<T>(bytes).map(|_| ())
}

/// The length prefixes of `value`'s encoding `cdr`, checked against `cdr`: the traced layout
/// must end where `cdr` ends and each prefix must hold its length.
fn checked_prefixes<T: RosMessage>(value: &T, cdr: &[u8]) -> Vec<prefixes::Prefix> {
    let (found, len) = match prefixes::length_prefixes(value) {
        Ok(traced) => traced,
        Err(e) => panic!("{}: tracing the layout failed: {e}", T::TYPE_NAME),
    };
    assert_eq!(len, cdr.len(), "{}: traced length", T::TYPE_NAME);
    for p in &found {
        let o = p.offset;
        assert_eq!(
            u32::from_le_bytes([cdr[o], cdr[o + 1], cdr[o + 2], cdr[o + 3]]),
            p.len,
            "{}: {p:?} does not hold its length",
            T::TYPE_NAME
        );
    }
    found
}

/// Adds `T::default()` and `values` to `out`.
fn add<T: RosMessage + 'static>(out: &mut Vec<Sample>, values: Vec<T>) {
    for value in std::iter::once(T::default()).chain(values) {
        let json = match serde_json::to_string(&value) {
            Ok(json) => json,
            Err(e) => panic!("{}: serde_json failed: {e}", T::TYPE_NAME),
        };
        let cdr = lfd_msgs::to_cdr(&value);
        let prefixes = checked_prefixes(&value, &cdr);
        let check: Check = Box::new(move |bytes: &[u8]| match lfd_msgs::from_cdr::<T>(bytes) {
            Ok(decoded) if decoded == value => Ok(()),
            Ok(decoded) => Err(format!("decoded {decoded:?}\n  expected {value:?}")),
            Err(e) => Err(format!("decode error: {e}")),
        });
        out.push(Sample {
            type_name: T::TYPE_NAME,
            json,
            cdr,
            check,
            decode: decode_only::<T>,
            prefixes,
        });
    }
}

// ---------------------------------------------------------------------------------------------
// Building blocks

fn s(text: &str) -> String {
    text.to_string()
}

fn time(i: i32) -> Time {
    Time {
        sec: 1_700_000_000 - 7 * i,
        nanosec: 999_999_999 - 13 * i.unsigned_abs(),
    }
}

fn dur(i: i32) -> Duration {
    Duration {
        sec: -3 + i,
        nanosec: 250_000_000 + i.unsigned_abs(),
    }
}

fn header(i: i32, frame: &str) -> Header {
    Header {
        stamp: time(i),
        frame_id: frame.to_string(),
    }
}

fn point(i: f64) -> Point {
    Point {
        x: 0.125 + i,
        y: -2.5 * i - 1.0,
        z: 1e-9 * i + 3.0,
    }
}

fn vec3(i: f64) -> Vector3 {
    Vector3 {
        x: -7.75 * i - 0.5,
        y: 1.0e6 + i,
        z: -1.0e-6 * i - 2.0,
    }
}

fn quat(i: f64) -> Quaternion {
    Quaternion {
        x: 0.1 * i + 0.01,
        y: -0.2 * i - 0.02,
        z: 0.3,
        w: 0.9 - 0.01 * i,
    }
}

fn pose(i: f64) -> Pose {
    Pose {
        position: point(i),
        orientation: quat(i),
    }
}

fn pose_array(n: usize, frame: &str) -> PoseArray {
    PoseArray {
        header: header(n as i32, frame),
        poses: (0..n).map(|k| pose(k as f64 + 0.5)).collect(),
    }
}

fn transform(i: f64) -> Transform {
    Transform {
        translation: vec3(i),
        rotation: quat(i + 1.0),
    }
}

fn twist(i: f64) -> Twist {
    Twist {
        linear: vec3(i),
        angular: vec3(-i - 3.0),
    }
}

fn color(i: f32) -> ColorRGBA {
    ColorRGBA {
        r: 0.1 * i,
        g: 0.25,
        b: -0.5 - i,
        a: 1.0,
    }
}

fn field(name: &str, offset: u32, datatype: u8, count: u32) -> PointField {
    PointField {
        name: name.to_string(),
        offset,
        datatype,
        count,
    }
}

/// An XYZ float32 cloud of n points; with `rgb8` an extra uint8 field, so the data length is
/// not a multiple of 4 and `is_dense` follows unaligned data.
fn cloud(n: usize, rgb8: bool) -> PointCloud2 {
    let point_step = if rgb8 { 13 } else { 12 };
    let mut data = Vec::new();
    for k in 0..n {
        for c in 0..3 {
            let v = (k * 3 + c) as f32 * 0.01 - 0.5;
            data.extend_from_slice(&v.to_le_bytes());
        }
        if rgb8 {
            data.push((k * 37 % 256) as u8);
        }
    }
    let mut fields = vec![
        field("x", 0, PointField::FLOAT32, 1),
        field("y", 4, PointField::FLOAT32, 1),
        field("z", 8, PointField::FLOAT32, 1),
    ];
    if rgb8 {
        fields.push(field(UNI, 12, PointField::UINT8, 1));
    }
    PointCloud2 {
        header: header(n as i32, "head_mount_kinect_rgb_optical_frame"),
        height: 1,
        width: n as u32,
        fields,
        is_bigendian: false,
        point_step,
        row_step: point_step * n as u32,
        data,
        is_dense: rgb8,
    }
}

fn jtp(i: f64, joints: usize) -> JointTrajectoryPoint {
    JointTrajectoryPoint {
        positions: (0..joints).map(|j| i + j as f64 * 0.1).collect(),
        velocities: (0..joints).map(|j| -i - j as f64).collect(),
        accelerations: if joints > 1 { vec![1e-3 * i] } else { vec![] },
        effort: vec![-42.0; joints.min(2)],
        time_from_start: dur(i as i32),
    }
}

fn joint_names(n: usize) -> Vec<String> {
    let names = [
        "r_shoulder_pan_joint",
        "r_shoulder_lift_joint",
        "r_upper_arm_roll_joint",
        "r_elbow_flex_joint",
        UNI,
    ];
    names
        .iter()
        .cycle()
        .take(n)
        .map(|x| x.to_string())
        .collect()
}

fn jt(points: usize, joints: usize) -> JointTrajectory {
    JointTrajectory {
        header: header(points as i32, "base_footprint"),
        joint_names: joint_names(joints),
        points: (0..points).map(|k| jtp(k as f64 + 1.0, joints)).collect(),
    }
}

fn mdjtp(i: f64) -> MultiDOFJointTrajectoryPoint {
    MultiDOFJointTrajectoryPoint {
        transforms: vec![transform(i), transform(i + 1.0)],
        velocities: vec![twist(i)],
        accelerations: vec![],
        time_from_start: dur(-(i as i32)),
    }
}

fn mdjt() -> MultiDOFJointTrajectory {
    MultiDOFJointTrajectory {
        header: header(5, "odom"),
        joint_names: vec![s("base_joint"), s(UNI)],
        points: vec![
            mdjtp(1.0),
            mdjtp(2.0),
            MultiDOFJointTrajectoryPoint::default(),
        ],
    }
}

fn tps(n: usize, frame: &str) -> TpsTransform {
    TpsTransform {
        centres: (0..n).map(|k| point(k as f64)).collect(),
        weights: (0..n).map(|k| vec3(k as f64 - 1.0)).collect(),
        linear: [1.5, -0.25, 0.0, 0.125, 0.75, -1e-3, 2.0, -3.0, 0.875],
        translation: vec3(9.0),
        input_offset: vec3(-2.0),
        input_scale: 1.25,
        output_offset: vec3(4.0),
        output_scale: 0.5,
        frame_id: frame.to_string(),
    }
}

fn params(setting: &str) -> RegistrationParams {
    RegistrationParams {
        n_iter: 50,
        reg_init: 10.0,
        reg_final: 0.1,
        rad_init: 0.1,
        rad_final: 0.005,
        rot_reg: [1e-4, 2e-4, 0.1],
        outlier_prior: 0.125,
        outlier_frac: 0.2,
        sinkhorn_iters: 10,
        scaling: s("unit_box"),
        kernel: s("laplacian"),
        exact_final_fit: true,
        voxel: 0.015,
        setting: setting.to_string(),
    }
}

fn cost(i: f64) -> RegistrationCost {
    RegistrationCost {
        total: 1.5 + i,
        forward_residual: 2.5e-5,
        inverse_residual: 3.5e-5,
        forward_bending: 4.5,
        inverse_bending: 5.5,
        source_unmatched: 0.0625,
        target_unmatched: -0.0,
    }
}

fn segment(i: u32) -> DemoSegment {
    DemoSegment {
        id: format!("demo-{i:04}-{UNI}"),
        task: s("overhand_knot"),
        segment_index: i,
        arms_used: vec![s("left"), s("right")],
        is_done: i % 2 == 1,
        is_recovery: true,
        created: time(i as i32),
        num_points: 4_000_000_000 - i,
        duration: 12.75 + i as f64,
    }
}

fn marker(i: i32) -> Marker {
    Marker {
        header: header(i, "base_footprint"),
        ns: format!("warped grid {UNI}"),
        id: -i,
        r#type: Marker::LINE_LIST,
        action: Marker::DELETEALL,
        pose: pose(f64::from(i)),
        scale: vec3(0.5),
        color: color(2.0),
        lifetime: dur(i),
        frame_locked: true,
        points: vec![point(1.0), point(2.0), point(3.0)],
        colors: vec![color(1.0), color(3.0)],
        texture_resource: s("package://lfd/tex.png"),
        texture: CompressedImage {
            header: header(1, "cam"),
            format: s("png"),
            data: vec![0x89, b'P', b'N', b'G', 0, 255, 7],
        },
        uv_coordinates: vec![UVCoordinate { u: 0.25, v: -0.75 }],
        text: s(UNI),
        mesh_resource: s("file:///rope.stl"),
        mesh_file: MeshFile {
            filename: s("rope.stl"),
            data: vec![1, 2, 3],
        },
        mesh_use_embedded_materials: true,
    }
}

// ---------------------------------------------------------------------------------------------
// All samples

/// Samples of every type: messages, service requests and responses, action goals, results and
/// feedbacks (ours and the standard ones).
pub fn all() -> Vec<Sample> {
    let mut out = Vec::new();
    let o = &mut out;

    // builtin_interfaces
    add(
        o,
        vec![
            time(1),
            Time {
                sec: i32::MIN,
                nanosec: u32::MAX,
            },
        ],
    );
    add(
        o,
        vec![
            dur(-5),
            Duration {
                sec: i32::MAX,
                nanosec: 1,
            },
        ],
    );

    // std_msgs
    add(o, vec![header(3, UNI), header(-4, "")]);
    add(o, vec![color(1.0), color(-3.5)]);
    add(o, vec![Empty::default()]);

    // geometry_msgs
    add(o, vec![point(1.0), point(-1e10)]);
    add(
        o,
        vec![
            Point32 {
                x: 0.1,
                y: -2.5,
                z: 3e20,
            },
            Point32 {
                x: -0.0,
                y: 1e-30,
                z: 7.0,
            },
        ],
    );
    add(o, vec![vec3(1.0), vec3(-2.0)]);
    add(o, vec![quat(1.0), quat(-2.0)]);
    add(o, vec![pose(1.0), pose(-3.0)]);
    add(o, vec![pose_array(1, "a"), pose_array(3, UNI)]);
    add(
        o,
        vec![PoseStamped {
            header: header(2, UNI),
            pose: pose(2.0),
        }],
    );
    add(o, vec![transform(1.0), transform(-4.0)]);
    add(
        o,
        vec![TransformStamped {
            header: header(7, "base_footprint"),
            child_frame_id: s("r_gripper_tool_frame"),
            transform: transform(2.0),
        }],
    );
    add(o, vec![twist(1.0), twist(-2.0)]);

    // sensor_msgs
    add(
        o,
        vec![
            field("rgb", 16, PointField::FLOAT32, 1),
            field(UNI, 3, PointField::INT8, 7),
        ],
    );
    add(o, vec![cloud(3, false), cloud(5, true)]);
    add(
        o,
        vec![
            JointState {
                header: header(1, ""),
                name: joint_names(3),
                position: vec![0.5, -1.25, 3.0],
                velocity: vec![],
                effort: vec![1e-3, -2.0, 7.5],
            },
            JointState {
                header: header(2, "x"),
                name: vec![s(UNI)],
                position: vec![-0.0],
                velocity: vec![2.0],
                effort: vec![],
            },
        ],
    );
    add(
        o,
        vec![CompressedImage {
            header: header(9, "cam"),
            format: s("jpeg"),
            data: vec![0xff; 5],
        }],
    );

    // trajectory_msgs
    add(o, vec![jt(1, 1), jt(3, 5)]);
    add(o, vec![jtp(1.0, 1), jtp(-2.0, 4)]);
    add(o, vec![mdjt()]);
    add(o, vec![mdjtp(1.0), mdjtp(-3.0)]);

    // tf2_msgs
    add(
        o,
        vec![TFMessage {
            transforms: vec![
                TransformStamped {
                    header: header(1, "base_footprint"),
                    child_frame_id: s("torso_lift_link"),
                    transform: transform(1.0),
                },
                TransformStamped {
                    header: header(2, "torso_lift_link"),
                    child_frame_id: s(UNI),
                    transform: transform(-1.0),
                },
            ],
        }],
    );

    // visualization_msgs
    add(o, vec![marker(1), marker(-2)]);
    add(
        o,
        vec![MarkerArray {
            markers: vec![marker(3), Marker::default(), marker(4)],
        }],
    );
    add(o, vec![UVCoordinate { u: 1.5, v: -2.25 }]);
    add(
        o,
        vec![MeshFile {
            filename: s(UNI),
            data: vec![0, 1, 2, 3, 4],
        }],
    );

    // unique_identifier_msgs
    add(
        o,
        vec![UUID {
            uuid: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 254, 255],
        }],
    );

    // control_msgs
    let tolerance = |i: f64| JointTolerance {
        name: format!("joint {i} {UNI}"),
        position: 0.01 * i,
        velocity: -1.0,
        acceleration: 2.5 + i,
    };
    let component = |i: u16| JointComponentTolerance {
        joint_name: s("base_joint"),
        component: i,
        position: 0.5,
        velocity: -0.25 * f64::from(i),
        acceleration: 7.0,
    };
    add(o, vec![tolerance(1.0), tolerance(-2.0)]);
    add(
        o,
        vec![
            component(JointComponentTolerance::ROTATION),
            component(JointComponentTolerance::X_AXIS),
        ],
    );
    add(
        o,
        vec![GripperCommand {
            position: 0.08,
            max_effort: -1.0,
        }],
    );
    add(
        o,
        vec![
            FollowJointTrajectoryGoal {
                trajectory: jt(2, 3),
                multi_dof_trajectory: mdjt(),
                path_tolerance: vec![tolerance(1.0)],
                component_path_tolerance: vec![component(4), component(5)],
                goal_tolerance: vec![tolerance(2.0), tolerance(3.0)],
                component_goal_tolerance: vec![component(1)],
                goal_time_tolerance: dur(2),
            },
            FollowJointTrajectoryGoal {
                trajectory: jt(4, 7),
                ..Default::default()
            },
        ],
    );
    add(
        o,
        vec![FollowJointTrajectoryResult {
            error_code: FollowJointTrajectoryResult::GOAL_TOLERANCE_VIOLATED,
            error_string: format!("joint {UNI} off by 0.2 rad"),
        }],
    );
    add(
        o,
        vec![FollowJointTrajectoryFeedback {
            header: header(3, "base_footprint"),
            joint_names: joint_names(2),
            desired: jtp(1.0, 2),
            actual: jtp(2.0, 2),
            error: jtp(-1.0, 2),
            multi_dof_joint_names: vec![s(UNI)],
            multi_dof_desired: mdjtp(1.0),
            multi_dof_actual: mdjtp(2.0),
            multi_dof_error: mdjtp(3.0),
        }],
    );
    add(
        o,
        vec![
            GripperCommandGoal {
                command: GripperCommand {
                    position: 0.02,
                    max_effort: 50.0,
                },
            },
            GripperCommandGoal {
                command: GripperCommand {
                    position: -0.0,
                    max_effort: -1.0,
                },
            },
        ],
    );
    add(
        o,
        vec![GripperCommandResult {
            position: 0.04,
            effort: -3.5,
            stalled: true,
            reached_goal: false,
        }],
    );
    add(
        o,
        vec![GripperCommandFeedback {
            position: 0.03,
            effort: 2.5,
            stalled: false,
            reached_goal: true,
        }],
    );

    // std_srvs
    add(o, vec![TriggerRequest::default()]);
    add(
        o,
        vec![TriggerResponse {
            success: true,
            message: s(UNI),
        }],
    );
    add(o, vec![EmptyRequest::default()]);
    add(o, vec![EmptyResponse::default()]);
    add(o, vec![SetBoolRequest { data: true }]);
    add(
        o,
        vec![SetBoolResponse {
            success: true,
            message: s("enabled"),
        }],
    );

    // lfd_msgs: messages
    add(o, vec![tps(0, "base_footprint"), tps(4, UNI)]);
    add(
        o,
        vec![params(""), params("transfer"), RegistrationParams::cost()],
    );
    add(o, vec![cost(1.0), cost(-2.0)]);
    add(o, vec![segment(1), segment(2)]);

    // lfd_msgs: services
    add(
        o,
        vec![
            RegisterCloudsRequest {
                source: cloud(3, false),
                target: cloud(2, true),
                params: params("cost"),
            },
            RegisterCloudsRequest {
                target: cloud(1, false),
                ..Default::default()
            },
        ],
    );
    add(
        o,
        vec![RegisterCloudsResponse {
            success: true,
            message: s(UNI),
            forward: tps(3, "base_footprint"),
            inverse: tps(2, "base_footprint"),
            cost: cost(3.0),
            elapsed_ms: 123.456,
        }],
    );
    add(
        o,
        vec![
            TransferTrajectoryRequest {
                transform: tps(2, "base_footprint"),
                use_transform: true,
                source: cloud(1, true),
                target: cloud(2, false),
                params: params("transfer"),
                trajectories: vec![
                    pose_array(2, "base_footprint"),
                    pose_array(3, "base_footprint"),
                ],
                arm_names: vec![s("left"), s("right")],
            },
            TransferTrajectoryRequest {
                trajectories: vec![pose_array(1, UNI)],
                arm_names: vec![s(UNI)],
                ..Default::default()
            },
        ],
    );
    add(
        o,
        vec![TransferTrajectoryResponse {
            success: false,
            message: s("registration failed: n_iter must be in 1..=10000"),
            trajectories: vec![pose_array(2, "a"), PoseArray::default()],
            transform: tps(1, "b"),
            cost: cost(0.5),
        }],
    );
    add(
        o,
        vec![
            RecordDemoRequest {
                command: RecordDemoRequest::STOP,
                task: s("overhand_knot"),
                is_done: true,
                is_recovery: false,
                note: s(UNI),
            },
            RecordDemoRequest {
                command: RecordDemoRequest::CANCEL,
                task: s(""),
                is_done: false,
                is_recovery: true,
                note: s("oops"),
            },
        ],
    );
    add(
        o,
        vec![RecordDemoResponse {
            success: true,
            message: s("stored"),
            demo_id: s("demo-0007"),
            segments_recorded: 3,
        }],
    );
    add(
        o,
        vec![
            FindNearestDemoRequest {
                scene: cloud(4, true),
                top_k: 5,
                task: s("overhand_knot"),
            },
            FindNearestDemoRequest {
                scene: cloud(0, false),
                top_k: 0,
                task: s(UNI),
            },
        ],
    );
    add(
        o,
        vec![FindNearestDemoResponse {
            success: true,
            message: s(""),
            demo_ids: vec![s("a"), s(UNI), s("c")],
            segment_indices: vec![0, 4_000_000_000, 2],
            costs: vec![0.5, 1.25, -0.0],
            is_done: vec![false, true, true],
            is_recovery: vec![true, false, false],
        }],
    );
    add(
        o,
        vec![
            GetDemoRequest {
                demo_id: s(UNI),
                segment_index: 7,
            },
            GetDemoRequest {
                demo_id: s("demo-0001"),
                segment_index: u32::MAX,
            },
        ],
    );
    add(
        o,
        vec![GetDemoResponse {
            success: true,
            message: s("ok"),
            segment: segment(3),
            look_cloud: cloud(3, true),
            joint_trajectory: jt(3, 2),
            tool_poses: vec![
                pose_array(3, "base_footprint"),
                pose_array(3, "base_footprint"),
            ],
            tool_frames: vec![s("l_gripper_tool_frame"), s("r_gripper_tool_frame")],
            gripper_values: vec![0.08, 0.0, 0.07, 0.01, 0.06, 0.02],
            stamps: vec![time(1), time(2), time(3)],
        }],
    );
    add(
        o,
        vec![
            ListDemosRequest {
                task: s("overhand_knot"),
            },
            ListDemosRequest { task: s(UNI) },
        ],
    );
    add(
        o,
        vec![ListDemosResponse {
            success: true,
            message: s("2 segments"),
            segments: vec![segment(0), segment(1), DemoSegment::default()],
        }],
    );
    add(
        o,
        vec![
            DeleteDemoRequest {
                demo_id: s("demo-0002"),
            },
            DeleteDemoRequest { demo_id: s(UNI) },
        ],
    );
    add(
        o,
        vec![DeleteDemoResponse {
            success: false,
            message: s("no such demo"),
            segments_deleted: 0,
        }],
    );
    // lfd_msgs: the simulator's services (and the standard Clock / String it publishes).
    add(
        o,
        vec![
            SimResetRequest {
                seed: -3,
                polyline_file: s("/tmp/rope.txt"),
                shape: vec![point(1.0), point(-2.0)],
            },
            SimResetRequest::default(),
        ],
    );
    add(
        o,
        vec![SimResetResponse {
            success: true,
            message: s(UNI),
        }],
    );
    add(
        o,
        vec![SimPerturbRequest {
            distance: 0.05,
            points: 5,
            seed: i64::MAX,
            settle_time: 1.5,
        }],
    );
    add(
        o,
        vec![SimPerturbResponse {
            success: false,
            message: s("bad"),
        }],
    );
    add(o, vec![SimStepRequest { duration: 2.5 }]);
    add(
        o,
        vec![SimStepResponse {
            success: true,
            message: s(""),
            sim_time: 12.25,
            wall_time: -0.0,
        }],
    );
    add(o, vec![SimGetRopeRequest::default()]);
    add(
        o,
        vec![
            SimGetRopeResponse {
                success: true,
                message: s(UNI),
                nodes: vec![point(3.0), point(4.0), point(5.0)],
                radius: 0.005,
                held_left: vec![1, 2, u32::MAX],
                held_right: vec![],
                sim_time: 3.5,
            },
            SimGetRopeResponse::default(),
        ],
    );
    add(o, vec![SimJudgeKnotRequest::default()]);
    add(
        o,
        vec![SimJudgeKnotResponse {
            success: true,
            message: s(""),
            kind: s("trefoil"),
            crossings: 7,
            determinant: u64::MAX,
            tightened_kind: s("unknot"),
            tightened_crossings: 2,
            tightened_determinant: 1,
        }],
    );
    add(o, vec![Clock { clock: time(9) }]);
    add(o, vec![StringMsg { data: s(UNI) }, StringMsg::default()]);
    add(
        o,
        vec![
            GetRopeCloudRequest { timeout: 0.0 },
            GetRopeCloudRequest { timeout: 2.5 },
        ],
    );
    add(
        o,
        vec![
            GetRopeCloudResponse {
                success: true,
                message: s("142 rope points"),
                cloud: cloud(5, false),
                num_points: 5,
            },
            GetRopeCloudResponse::default(),
        ],
    );
    add(
        o,
        vec![
            PlanFollowTrajectoryRequest {
                arms: vec![s("left"), s("right")],
                target_poses: vec![
                    pose_array(4, "base_footprint"),
                    pose_array(4, "base_footprint"),
                ],
                initial: jt(4, 7),
                pose_weight: 10.0,
                collision_margin: 0.025,
                max_iterations: 40,
                use_current_state: true,
            },
            PlanFollowTrajectoryRequest {
                arms: vec![s(UNI)],
                target_poses: vec![pose_array(1, "x")],
                pose_weight: -1.0,
                ..Default::default()
            },
        ],
    );
    add(
        o,
        vec![PlanFollowTrajectoryResponse {
            success: true,
            message: s("converged"),
            trajectory: jt(4, 7),
            pose_errors: vec![1e-3, 2e-3],
            end_position_errors: vec![2e-4, 0.115],
            min_distance: 0.031,
            collision_margin_reached: true,
        }],
    );

    // lfd_msgs: actions
    add(
        o,
        vec![
            ExecuteTaskGoal {
                task: s("overhand_knot"),
                step_limit: 6,
            },
            ExecuteTaskGoal {
                task: s(UNI),
                step_limit: u32::MAX,
            },
        ],
    );
    add(
        o,
        vec![
            ExecuteTaskResult {
                success: false,
                error_code: ExecuteTaskResult::CANCELED,
                steps: 2,
                error_string: s(UNI),
            },
            ExecuteTaskResult {
                success: true,
                error_code: ExecuteTaskResult::SUCCESSFUL,
                steps: 4,
                error_string: s(""),
            },
        ],
    );
    add(
        o,
        vec![
            ExecuteTaskFeedback {
                step: 1,
                demo_id: s("demo-0003"),
                segment_index: 2,
                cost: 0.75,
                phase: s("plan"),
                planned: jt(2, 3),
                mini_segment: 1,
                mini_segments: 4,
                perception_time: 0.0035,
                lookup_time: 0.41,
                transfer_time: 0.12,
                planning_time: 0.05,
                execution_time: 7.5,
            },
            ExecuteTaskFeedback {
                phase: s(UNI),
                cost: -1.0,
                ..Default::default()
            },
        ],
    );

    out
}

/// The samples of the request-like types (what a server decodes from untrusted clients).
pub fn requests() -> Vec<Sample> {
    all()
        .into_iter()
        .filter(|s| {
            s.type_name.ends_with("_Request")
                || s.type_name.ends_with("_Goal")
                || s.type_name == "sensor_msgs/msg/PointCloud2"
        })
        .collect()
}

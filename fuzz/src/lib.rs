//! Fuzz targets of lfd: everything that decodes bytes from outside (messages, clouds,
//! files, command lines) must return a value or an error on any input, never panic, overflow,
//! hang or exhaust memory.
//!
//! Each target is a function here. `fuzz_targets/<name>.rs` hands it to libFuzzer (`cargo fuzz`,
//! nightly, feature `libfuzzer`); `tests/corpus.rs` runs every one on its committed seed corpus
//! (`corpus/<name>/`) and on deterministic mutations of it, so that CI builds and runs them on
//! stable without libFuzzer. See `fuzz/README.md`.

use std::path::Path;

use lfd_msgs::RosMessage;
use lfd_ros::params::{ParamSpec, ParamValue, Params, RosArgs};

/// A fuzz target: takes any bytes.
pub type Target = fn(&[u8]);

/// Every target by name (the names of `fuzz_targets/*.rs` and `corpus/*/`).
pub const TARGETS: &[(&str, Target)] = &[
    ("cdr", cdr),
    ("point_cloud2", point_cloud2),
    ("pcd", pcd),
    ("poses_csv", poses_csv),
    ("params_file", params_file),
    ("ros_args", ros_args),
    ("urdf", urdf),
];

fn decode<T: RosMessage>(bytes: &[u8]) {
    let _ = lfd_msgs::from_cdr::<T>(bytes);
}

macro_rules! message_types {
    ($($t:ty),* $(,)?) => {
        /// `from_cdr` of every message, service request and response, and action goal, result
        /// and feedback type of `lfd_msgs` (ours and the standard ones), with its type name.
        pub const DECODERS: &[(&str, Target)] = &[
            $((<$t as RosMessage>::TYPE_NAME, decode::<$t>)),*
        ];
        /// The CDR of each type's default value, in the order of [`DECODERS`].
        pub fn default_encodings() -> Vec<Vec<u8>> {
            vec![$(lfd_msgs::to_cdr(&<$t>::default())),*]
        }
    };
}

use lfd_msgs::*;
message_types!(
    builtin_interfaces::Time,
    builtin_interfaces::Duration,
    control_msgs::JointTolerance,
    control_msgs::JointComponentTolerance,
    control_msgs::GripperCommand,
    control_msgs::FollowJointTrajectoryGoal,
    control_msgs::FollowJointTrajectoryResult,
    control_msgs::FollowJointTrajectoryFeedback,
    control_msgs::GripperCommandGoal,
    control_msgs::GripperCommandResult,
    control_msgs::GripperCommandFeedback,
    geometry_msgs::Point,
    geometry_msgs::Point32,
    geometry_msgs::Vector3,
    geometry_msgs::Quaternion,
    geometry_msgs::Pose,
    geometry_msgs::PoseArray,
    geometry_msgs::PoseStamped,
    geometry_msgs::Transform,
    geometry_msgs::TransformStamped,
    geometry_msgs::Twist,
    lfd::TpsTransform,
    lfd::RegistrationParams,
    lfd::RegistrationCost,
    lfd::DemoSegment,
    lfd::RegisterCloudsRequest,
    lfd::RegisterCloudsResponse,
    lfd::TransferTrajectoryRequest,
    lfd::TransferTrajectoryResponse,
    lfd::RecordDemoRequest,
    lfd::RecordDemoResponse,
    lfd::FindNearestDemoRequest,
    lfd::FindNearestDemoResponse,
    lfd::GetDemoRequest,
    lfd::GetDemoResponse,
    lfd::ListDemosRequest,
    lfd::ListDemosResponse,
    lfd::DeleteDemoRequest,
    lfd::DeleteDemoResponse,
    lfd::GetRopeCloudRequest,
    lfd::GetRopeCloudResponse,
    lfd::PlanFollowTrajectoryRequest,
    lfd::PlanFollowTrajectoryResponse,
    lfd::ExecuteTaskGoal,
    lfd::ExecuteTaskResult,
    lfd::ExecuteTaskFeedback,
    sensor_msgs::PointField,
    sensor_msgs::PointCloud2,
    sensor_msgs::JointState,
    sensor_msgs::CompressedImage,
    sim::Clock,
    sim::StringMsg,
    sim::SimResetRequest,
    sim::SimResetResponse,
    sim::SimPerturbRequest,
    sim::SimPerturbResponse,
    sim::SimStepRequest,
    sim::SimStepResponse,
    sim::SimGetRopeRequest,
    sim::SimGetRopeResponse,
    sim::SimJudgeKnotRequest,
    sim::SimJudgeKnotResponse,
    std_msgs::Header,
    std_msgs::ColorRGBA,
    std_msgs::Empty,
    std_srvs::TriggerRequest,
    std_srvs::TriggerResponse,
    std_srvs::EmptyRequest,
    std_srvs::EmptyResponse,
    std_srvs::SetBoolRequest,
    std_srvs::SetBoolResponse,
    tf2_msgs::TFMessage,
    trajectory_msgs::JointTrajectory,
    trajectory_msgs::JointTrajectoryPoint,
    trajectory_msgs::MultiDOFJointTrajectory,
    trajectory_msgs::MultiDOFJointTrajectoryPoint,
    unique_identifier_msgs::UUID,
    visualization_msgs::Marker,
    visualization_msgs::MarkerArray,
    visualization_msgs::UVCoordinate,
    visualization_msgs::MeshFile
);

/// CDR decoding: the first byte picks the type ([`DECODERS`], modulo their number), the rest
/// is the serialized message (encapsulation header first).
pub fn cdr(data: &[u8]) {
    if let Some((&k, bytes)) = data.split_first() {
        (DECODERS[k as usize % DECODERS.len()].1)(bytes);
    }
}

/// A `sensor_msgs/PointCloud2` from CDR, then its points (what every cloud subscriber does).
pub fn point_cloud2(data: &[u8]) {
    if let Ok(cloud) = lfd_msgs::from_cdr::<sensor_msgs::PointCloud2>(data) {
        if let Ok(d) = lfd_msgs::point_cloud2::decode(&cloud) {
            let _ = d.points.len();
        }
    }
}

/// A PCD file (`lfd register --source`, the registration test data).
pub fn pcd(data: &[u8]) {
    let _ = lfd_cloud::read_pcd_from(data);
}

/// A poses CSV file (`lfd transfer --poses`).
pub fn poses_csv(data: &[u8]) {
    let _ = lfd_cloud::poses::read_poses_csv_from(data);
}

/// Parameters with every kind of value and check that nodes declare.
fn specs() -> Vec<ParamSpec> {
    vec![
        ParamSpec::new("flag", ParamValue::Bool(false), "a bool"),
        ParamSpec::new("count", ParamValue::Integer(3), "an integer in [0, 100]").range(0.0, 100.0),
        ParamSpec::new("gain", ParamValue::Double(0.5), "a double in [0, 1]").range(0.0, 1.0),
        ParamSpec::new("mode", ParamValue::String("a".into()), "one of a, b").one_of(&["a", "b"]),
        ParamSpec::new("name", ParamValue::String(String::new()), "any string"),
        ParamSpec::new("flags", ParamValue::BoolArray(vec![true]), "bools"),
        ParamSpec::new("ids", ParamValue::IntegerArray(vec![1, 2]), "two integers").length(2),
        ParamSpec::new(
            "pose",
            ParamValue::DoubleArray(vec![0.0; 3]),
            "three doubles",
        )
        .length(3),
        ParamSpec::new("frames", ParamValue::StringArray(vec![]), "strings"),
    ]
}

/// Node names the parameter files of `config/` are for; the first byte of a `params_file`
/// input picks one.
pub const NODES: &[&str] = &[
    "perception",
    "registration",
    "demo_library",
    "trajopt",
    "executor",
    "sim",
    "demonstrator",
    "pcd_publisher",
];

/// A YAML parameter file (`--params-file`): the first byte picks the node it is read for, the
/// rest is the file's text.
pub fn params_file(data: &[u8]) {
    let Some((&k, text)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(text);
    let args = RosArgs {
        params_files: vec!["fuzz.yaml".into()],
        ..RosArgs::default()
    };
    let node = NODES[k as usize % NODES.len()];
    if let Ok(p) = Params::resolve_texts(node, "/", &specs(), &args, |_: &Path| text.to_string()) {
        let _ = p.f64("gain");
    }
}

/// A command line (`std::env::args`): arguments separated by NUL bytes; `-p` overrides are
/// then checked against the parameters.
pub fn ros_args(data: &[u8]) {
    let args = data
        .split(|b| *b == 0)
        .map(|a| String::from_utf8_lossy(a).into_owned());
    if let Ok(a) = RosArgs::parse(args) {
        let _ = Params::resolve_texts("perception", "/", &specs(), &a, |_: &Path| String::new());
    }
}

/// A URDF (`robot_description`, `lfd --urdf`).
pub fn urdf(data: &[u8]) {
    let _ = lfd_robot::RobotModel::from_urdf_string(&String::from_utf8_lossy(data));
}

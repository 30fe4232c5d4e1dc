//! Raw recordings as rosbag2 bags with MCAP storage (ROS 2 profile, `ros2msg` schemas, CDR
//! messages), as `ros2 bag record -s mcap` writes them: a directory with `metadata.yaml` and
//! one `.mcap` file, so `ros2 bag`, Foxglove and `rosbags` open it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{io, DemoError, Result};

/// One message of a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    /// Topic, e.g. `/joint_states`.
    pub topic: String,
    /// ROS 2 type, e.g. `sensor_msgs/msg/JointState` (one of [`schema`]'s types).
    pub type_name: &'static str,
    /// Receive time, nanoseconds since the Unix epoch (or ROS time).
    pub log_time_ns: u64,
    /// The CDR-encoded message with its encapsulation header.
    pub cdr: Vec<u8>,
}

const SEP: &str =
    "\n================================================================================\n";

const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id";
const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec";

/// The `ros2msg` schema text (the message definition followed by the definitions it uses) of
/// the types recordings contain.
///
/// # Returns
/// `None` for a type recordings do not use.
pub fn schema(type_name: &str) -> Option<String> {
    let parts: Vec<&str> = match type_name {
        "sensor_msgs/msg/JointState" => vec![
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort",
            HEADER,
            TIME,
        ],
        "tf2_msgs/msg/TFMessage" => vec![
            "geometry_msgs/TransformStamped[] transforms",
            "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform",
            HEADER,
            TIME,
            "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation",
            "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z",
            "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1",
        ],
        "sensor_msgs/msg/PointCloud2" => vec![
            "std_msgs/Header header\nuint32 height\nuint32 width\nPointField[] fields\nbool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense",
            HEADER,
            TIME,
            "MSG: sensor_msgs/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\nuint32 count",
        ],
        "std_msgs/msg/String" => vec!["string data"],
        _ => return None,
    };
    Some(parts.join(SEP))
}

/// An MCAP error with what caused it (an I/O error says which: "No space left on device").
fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> DemoError + '_ {
    move |e| {
        let mut text = format!("cannot write {}: {e}", path.display());
        let mut cause = std::error::Error::source(&e);
        while let Some(c) = cause {
            text += &format!(": {c}");
            cause = c.source();
        }
        DemoError::Mcap(text)
    }
}

/// Writes `messages` as the bag directory `dir` (created; must not exist) holding
/// `metadata.yaml` and `<name>.mcap`, and syncs both files to disk.
///
/// # Errors
/// A message of a type [`schema`] does not know, or a file error.
pub fn write_bag(dir: &Path, name: &str, messages: &[BagMessage]) -> Result<()> {
    std::fs::create_dir(dir).map_err(io("cannot create the bag directory", dir))?;
    let file_name = format!("{name}.mcap");
    let path = dir.join(&file_name);
    let file = File::create(&path).map_err(io("cannot create", &path))?;
    let opts = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("lfd_demo_library ", env!("CARGO_PKG_VERSION")))
        .compression(None);
    let mut w = opts.create(BufWriter::new(file)).map_err(mcap_err(&path))?;
    let mut schemas: BTreeMap<&str, u16> = BTreeMap::new();
    let mut channels: BTreeMap<(&str, &str), (u16, u64)> = BTreeMap::new();
    for (seq, m) in messages.iter().enumerate() {
        let schema_id = match schemas.get(m.type_name) {
            Some(id) => *id,
            None => {
                let text = schema(m.type_name).ok_or_else(|| {
                    DemoError::Invalid(format!("no schema for message type {}", m.type_name))
                })?;
                let id = w
                    .add_schema(m.type_name, "ros2msg", text.as_bytes())
                    .map_err(mcap_err(&path))?;
                schemas.insert(m.type_name, id);
                id
            }
        };
        let key = (m.topic.as_str(), m.type_name);
        let channel = match channels.get_mut(&key) {
            Some((id, count)) => {
                *count += 1;
                *id
            }
            None => {
                let mut meta = BTreeMap::new();
                meta.insert("offered_qos_profiles".to_string(), String::new());
                let id = w
                    .add_channel(schema_id, &m.topic, "cdr", &meta)
                    .map_err(mcap_err(&path))?;
                channels.insert(key, (id, 1));
                id
            }
        };
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: seq as u32 + 1,
                log_time: m.log_time_ns,
                publish_time: m.log_time_ns,
            },
            &m.cdr,
        )
        .map_err(mcap_err(&path))?;
    }
    w.finish().map_err(mcap_err(&path))?;
    let buf = w.into_inner();
    let file = buf
        .into_inner()
        .map_err(|e| DemoError::Mcap(format!("cannot flush {}: {e}", path.display())))?;
    file.sync_all().map_err(io("cannot sync", &path))?;

    let start = messages.iter().map(|m| m.log_time_ns).min().unwrap_or(0);
    let end = messages.iter().map(|m| m.log_time_ns).max().unwrap_or(0);
    let mut topics = String::new();
    for ((topic, ty), (_, count)) in &channels {
        topics += &format!(
            "    - topic_metadata:\n        name: {topic}\n        type: {ty}\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: {count}\n"
        );
    }
    let yaml = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {d}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {n}\n  topics_with_message_count:\n{topics}  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {file_name}\n  files:\n    - path: {file_name}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {d}\n      message_count: {n}\n",
        d = end - start,
        n = messages.len(),
        topics = if topics.is_empty() { "    []\n".to_string() } else { topics },
    );
    let meta_path = dir.join("metadata.yaml");
    let mut f = File::create(&meta_path).map_err(io("cannot create", &meta_path))?;
    f.write_all(yaml.as_bytes())
        .map_err(io("cannot write", &meta_path))?;
    f.sync_all().map_err(io("cannot sync", &meta_path))?;
    sync_dir(dir)
}

/// Syncs a directory's entries to disk (so a rename or a new file in it survives a crash).
pub(crate) fn sync_dir(dir: &Path) -> Result<()> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io("cannot sync the directory", dir))
}

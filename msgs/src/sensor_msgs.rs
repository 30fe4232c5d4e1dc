//! `sensor_msgs`: point clouds, joint states and compressed images.

use serde::{Deserialize, Serialize};

use crate::std_msgs::Header;

/// `sensor_msgs/msg/PointField`: one field (channel) of a [`PointCloud2`] point.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PointField {
    /// Field name, e.g. `"x"`, `"rgb"`.
    pub name: String,
    /// Byte offset of the field in a point.
    pub offset: u32,
    /// Element type: one of [`PointField::INT8`] .. [`PointField::FLOAT64`].
    pub datatype: u8,
    /// Number of elements in the field.
    pub count: u32,
}
ros_message!(PointField, "sensor_msgs", "msg", "PointField");

impl PointField {
    /// `int8`.
    pub const INT8: u8 = 1;
    /// `uint8`.
    pub const UINT8: u8 = 2;
    /// `int16`.
    pub const INT16: u8 = 3;
    /// `uint16`.
    pub const UINT16: u8 = 4;
    /// `int32`.
    pub const INT32: u8 = 5;
    /// `uint32`.
    pub const UINT32: u8 = 6;
    /// `float32`.
    pub const FLOAT32: u8 = 7;
    /// `float64`.
    pub const FLOAT64: u8 = 8;
}

/// `sensor_msgs/msg/PointCloud2`: an N-dimensional point cloud as a packed byte block.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct PointCloud2 {
    /// Stamp and frame of the points.
    pub header: Header,
    /// Rows (1 for an unordered cloud).
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// Layout of a point.
    pub fields: Vec<PointField>,
    /// Byte order of the data.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// The points, `row_step * height` bytes.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
    /// True if there are no invalid (NaN) points.
    pub is_dense: bool,
}
ros_message!(PointCloud2, "sensor_msgs", "msg", "PointCloud2");

/// `sensor_msgs/msg/JointState`: positions, velocities and efforts of named joints (each
/// array is empty or as long as `name`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp of the measurement.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad or m).
    pub position: Vec<f64>,
    /// Velocities (rad/s or m/s).
    pub velocity: Vec<f64>,
    /// Efforts (N·m or N).
    pub effort: Vec<f64>,
}
ros_message!(JointState, "sensor_msgs", "msg", "JointState");

/// `sensor_msgs/msg/CompressedImage`: an image compressed as `format` (used by
/// `visualization_msgs/Marker::texture`).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp and frame of the camera.
    pub header: Header,
    /// Compression format, e.g. `"png"` or `"jpeg"`.
    pub format: String,
    /// The compressed image.
    #[serde(with = "serde_bytes")]
    pub data: Vec<u8>,
}
ros_message!(CompressedImage, "sensor_msgs", "msg", "CompressedImage");

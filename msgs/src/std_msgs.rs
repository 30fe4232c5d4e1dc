//! `std_msgs`: headers, colours and the empty message.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;

/// `std_msgs/msg/Header`: stamp and coordinate frame of stamped data.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time of the data.
    pub stamp: Time,
    /// Coordinate frame the data is expressed in.
    pub frame_id: String,
}
ros_message!(Header, "std_msgs", "msg", "Header");

/// `std_msgs/msg/ColorRGBA`: a colour, components in 0..1.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (1 = opaque).
    pub a: f32,
}
ros_message!(ColorRGBA, "std_msgs", "msg", "ColorRGBA");

/// `std_msgs/msg/Empty`: no data. ROS 2 (rosidl) gives empty structs one `uint8` member, so
/// it is one byte on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Empty {
    /// Placeholder added by rosidl; always 0.
    pub structure_needs_at_least_one_member: u8,
}
ros_message!(Empty, "std_msgs", "msg", "Empty");

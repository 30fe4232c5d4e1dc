//! ROS 2 interface types of lfd, as plain serde structs.
//!
//! This crate is two things in one folder:
//!
//! * the ROS 2 interface package `lfd_msgs` (`msg/`, `srv/`, `action/`, `package.xml`,
//!   `CMakeLists.txt`), so that rclpy / rclcpp users can `colcon build` it and talk to the lfd
//!   nodes;
//! * this Rust crate, which mirrors those definitions and the standard ROS 2 **Jazzy** messages
//!   the nodes use, field for field and in order, as `Serialize`/`Deserialize` structs that
//!   serialize to exactly the CDR bytes a ROS 2 node puts on the wire (checked against rosbags'
//!   Jazzy type store by `tests/wire_format.rs`).
//!
//! Modules are named after the ROS packages; [`lfd`] holds our own types. Every message type
//! implements [`RosMessage`] (its ROS type name), every service [`RosService`] and every action
//! [`RosAction`]. [`cdr`] encodes and decodes with the CDR encapsulation header.
//!
//! ROS → Rust types: `uint8` → `u8`, `int32` → `i32`, `float64` → `f64`, `string` →
//! `String`, `T[]` → `Vec<T>`, `T[N]` → `[T; N]`, `uint8[]` → `Vec<u8>` (encoded as one
//! block). Empty ROS structs get the `structure_needs_at_least_one_member: u8` field that
//! rosidl adds, so they take one byte on the wire as in ROS 2. `Default` is the value a ROS 2
//! default-constructed message has (zeros, empty, and the `.msg` defaults such as
//! `Quaternion::w = 1`).
//!
//! # Example
//! ```
//! use lfd_msgs::cdr::{from_cdr, to_cdr};
//! use lfd_msgs::geometry_msgs::Point;
//! use lfd_msgs::RosMessage;
//!
//! let p = Point { x: 1.0, y: -2.0, z: 0.5 };
//! let bytes = to_cdr(&p);
//! assert_eq!(&bytes[..4], &[0, 1, 0, 0]); // CDR little endian
//! assert_eq!(bytes.len(), 4 + 3 * 8);
//! assert_eq!(from_cdr::<Point>(&bytes).unwrap(), p);
//! assert_eq!(Point::TYPE_NAME, "geometry_msgs/msg/Point");
//! ```
#![warn(missing_docs)]

use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::Serialize;

#[macro_use]
mod macros;

pub mod cdr;

pub mod builtin_interfaces;
pub mod control_msgs;
pub mod geometry_msgs;
pub mod lfd;
pub mod point_cloud2;
pub mod sensor_msgs;
pub mod sim;
pub mod std_msgs;
pub mod std_srvs;
pub mod tf2_msgs;
pub mod trajectory_msgs;
pub mod unique_identifier_msgs;
pub mod visualization_msgs;

pub use cdr::{from_cdr, to_cdr, MsgError};

/// A ROS 2 message type (a `.msg`, or one part of a `.srv` / `.action`).
pub trait RosMessage: Serialize + DeserializeOwned + Default + Clone + PartialEq + Debug {
    /// (package, `"msg"` | `"srv"` | `"action"`, name), e.g.
    /// `("sensor_msgs", "msg", "PointCloud2")` or `("lfd_msgs", "srv", "RegisterClouds_Request")`.
    const TYPE: (&'static str, &'static str, &'static str);
    /// `"package/kind/Name"`, e.g. `"sensor_msgs/msg/PointCloud2"`.
    const TYPE_NAME: &'static str;

    /// The DDS type name ROS 2 uses on the wire, e.g. `"sensor_msgs::msg::dds_::PointCloud2_"`.
    fn dds_type_name() -> String {
        let (package, kind, name) = Self::TYPE;
        format!("{package}::{kind}::dds_::{name}_")
    }
}

/// A ROS 2 service type: its request and response messages.
pub trait RosService {
    /// The request message (`Name_Request`).
    type Request: RosMessage;
    /// The response message (`Name_Response`).
    type Response: RosMessage;
    /// (package, `"srv"`, name).
    const TYPE: (&'static str, &'static str, &'static str);
    /// `"package/srv/Name"`.
    const TYPE_NAME: &'static str;
}

/// A ROS 2 action type: its goal, result and feedback messages.
pub trait RosAction {
    /// The goal message (`Name_Goal`).
    type Goal: RosMessage;
    /// The result message (`Name_Result`).
    type Result: RosMessage;
    /// The feedback message (`Name_Feedback`).
    type Feedback: RosMessage;
    /// (package, `"action"`, name).
    const TYPE: (&'static str, &'static str, &'static str);
    /// `"package/action/Name"`.
    const TYPE_NAME: &'static str;
}

//! # lfd_ros
//!
//! The ROS 2 plumbing every lfd node shares, built once: node creation from parameters (DDS
//! domain, namespace, name, loopback-only switch, service mapping), ROS 2 parameter files and
//! command-line arguments, QoS profiles matching ROS 2's, a TF buffer, PointCloud2
//! conversion, clean shutdown and pacing of large messages.
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod action;
pub mod call;
pub mod cloud2;
pub mod convert;
pub mod entities;
pub mod error;
pub mod goals;
pub mod main_loop;
pub mod netns;
pub mod node;
pub mod pace;
pub mod params;
pub mod process;
pub mod qos;
pub mod shutdown;
pub mod testing;
pub mod tf;
pub mod tf_listener;
pub mod workers;

pub use entities::{ActionClientOf, ActionServerOf, ClientOf, Msg, ServerOf};
pub use error::{ros_err, RuntimeError};
pub use main_loop::{block_on_node, mute_teardown_logs, run_node};
pub use node::{common_specs, NodeConfig, NodeRuntime};
pub use params::{Constraint, ParamSpec, ParamValue, Params, RosArgs};
pub use tf::{TfBuffer, TfError};

/// Re-export of the ROS 2 client library the nodes use.
pub use ros2_client;

//! # lfd_demo_library
//!
//! The robot's memory of demonstrations (paper §5): kinesthetic recording with *look*,
//! *start* and *stop* ([`Recorder`]), segmentation at gripper events, durable storage in one
//! SQLite file per library with every raw recording also written as a rosbag2 MCAP bag
//! ([`Library`]), and the nearest stored segment for a scene by registration cost (§4, eq. 12;
//! [`NearestIndex`]).
//!
//! The `demo_library` node (feature `node`) serves all of it over ROS 2.
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod bag;
mod blob;
mod error;
pub mod exchange;
pub mod nearest;
#[cfg(feature = "node")]
pub mod node;
pub mod record;
pub mod segment;
pub mod store;
pub mod synth;

pub use error::{DemoError, Result};
pub use nearest::{Nearest, NearestIndex};
pub use record::{LookCloud, Recorder, RecorderConfig, Sample, SegmentBoundary};
pub use segment::{Segment, SegmentData, SegmentInfo, SegmentKey};
pub use store::{Library, Recording};

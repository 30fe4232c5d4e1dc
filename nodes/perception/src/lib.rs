//! # lfd_perception
//!
//! The rope, seen by the robot's RGB-D camera (paper §5: "We extracted the rope points using
//! color filtering (the rope was red or white, and the tablecloth was green)"): the camera
//! cloud is transformed into the robot base frame, cropped to the table-top workspace, colour
//! filtered in HSV, voxel-downsampled, cleaned of isolated points and optionally reduced to
//! its largest clusters.
//!
//! [`extract_rope`] is the whole pipeline; the `perception` node (feature `node`) runs it on
//! every camera frame and serves the latest rope cloud.
//!
//! # Example
//! ```
//! use lfd_perception::{extract_rope, synth::{render_frame, SceneSpec}, PerceptionParams};
//! let frame = render_frame(&SceneSpec::default());
//! let rope = extract_rope(&frame.cloud, &frame.base_from_camera, &PerceptionParams::red_rope()).unwrap();
//! assert!(rope.points.len() > 50);
//! ```
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod clusters;
pub mod colour;
mod error;
mod extract;
mod grid;
#[cfg(feature = "node")]
pub mod node;
mod outliers;
mod params;
pub mod synth;

pub use clusters::euclidean_clusters;
pub use error::{PerceptionError, Result};
pub use extract::{extract_rope, FilterStats, RopeCloud};
pub use outliers::remove_isolated;
pub use params::PerceptionParams;

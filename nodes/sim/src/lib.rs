//! # lfd_sim
//!
//! The simulated PR2 stand-in: an XPBD rope that can hold a knot, grippers that grasp it, the
//! robot's arms as obstacles, an RGB-D camera by ray casting, scenarios (seeded shapes,
//! polylines, the paper's §5 perturbation) and a knot judge. The `sim` node (feature `node`)
//! wraps it in the standard PR2 driver interfaces.
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod camera;
pub mod cli;
pub mod error;
pub mod geometry;
pub mod gripper;
pub mod judge;
#[cfg(feature = "node")]
pub mod node;
pub mod overhand;
pub mod render;
pub mod robot;
pub mod rope;
pub mod scenario;
pub mod script;
pub mod sim;
pub mod world;

pub use error::SimError;
pub use judge::{judge_knot, KnotKind, KnotReport};

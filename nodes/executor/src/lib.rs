//! The executor of the lfd pipeline: the learning-from-demonstrations policy of paper §4.
//!
//! Each step: look (the rope cloud), choose the nearest demonstration segment by
//! registration cost (eq. 12), transfer its gripper trajectory onto the current rope
//! (eq. 3–4), split it at its gripper events into mini-segments and for each set the grippers
//! as demonstrated, plan the moving arms by trajectory optimization (§3.2 step 3) and execute;
//! repeat until a segment marked "done" has been executed.
//!
//! - [`policy`]: the loop itself over a [`Robot`], without DDS;
//! - [`segment`]: the demonstration segment as the executor uses it, mini-segments, trajopt
//!   requests — plain data;
//! - [`select`]: the segment chosen from the nearest-demonstration ranking (a "done" state
//!   only counts up to `done_max_cost`);
//! - [`corrective`] and [`rope_end`]: corrective segments that take the rope where, and by
//!   the ends that, the camera sees, and lay it where the demonstrator did;
//! - [`strand`]: grasps that take one strand of the rope;
//! - [`table`]: rope laid down on the table, not beyond its edge;
//! - [`error`]: [`ExecutorError`] and its `ExecuteTask` result codes;
//! - `config` and `dds` (feature `node`): the node's parameters and the robot over DDS.
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

#[cfg(feature = "node")]
pub mod config;
pub mod corrective;
#[cfg(feature = "node")]
pub mod dds;
pub mod error;
mod fit;
mod history;
mod outcome;
pub mod policy;
pub mod reach;
pub mod robot;
pub mod rope_end;
pub mod segment;
pub mod select;
pub mod settings;
pub mod strand;
pub mod table;

pub use error::ExecutorError;
pub use policy::{Policy, PolicyConfig, Robot};
pub use segment::{ArmConfig, DemoMotion, MiniSegment};

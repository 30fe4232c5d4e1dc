//! # lfd_demonstrator
//!
//! The simulated human demonstrator: it ties the overhand knot on the simulated PR2 *through
//! its arms* — every scripted gripper move becomes a joint trajectory by IK with the robot
//! model — from whatever start state the rope is in, lays a displaced rope back straight as a
//! recovery, and (feature `node`) records the demonstrations over DDS with the demo library.
//!
//! - [`backend`]: what a robot offers the demonstrator ([`backend::RobotBackend`]) and its
//!   in-process implementation over [`lfd_sim::sim::Sim`];
//! - [`motion`]: tool-pose moves → joint trajectories (dense IK, continuity, limits, timing);
//! - [`execute`]: scripted steps run through the arms; [`overhand`]: the knot script;
//!   [`recovery`]: laying the rope back into the standard start state; [`short_end`]: the
//!   paper's corrective move for an end too short;
//! - [`scenes`]: start states (the standard straight rope, shifted, rotated, perturbed);
//! - [`traced`]: a demonstration tied in-process with a trace of the robot's state, cut into
//!   the segments the recorder would store (ground truth for offline replays).
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod backend;
pub mod error;
pub mod execute;
pub mod motion;
#[cfg(feature = "node")]
pub mod node;
pub mod overhand;
pub mod recovery;
pub mod scenes;
#[cfg(feature = "node")]
pub mod session;
pub mod short_end;
pub mod traced;

pub use backend::{RobotBackend, RopeState, SimBackend, TraceSample, Verdict};
pub use error::DemonstratorError;
pub use execute::{Demonstrator, RunReport, Script};
pub use motion::{MotionParams, MotionPlanner};
pub use overhand::{KnotParams, OverhandScript};

//! # lfd_trajopt
//!
//! Trajectory optimization for the paper's §3.2 step 3: turn the warped gripper trajectory
//! into a joint trajectory by
//!
//! `min Σ_t ‖θ_{t+1} − θ_t‖² + μ Σ_t ‖err(T̃_t⁻¹ fk(θ_t))‖₁`  s.t. no collision closer than
//! `d_safe`, `θ_min ≤ θ ≤ θ_max`,
//!
//! solved by sequential convex optimization as TrajOpt does ([`sco`]), with the QPs solved by
//! Clarabel ([`qp`]). [`plan`] wraps it with the resampling of the demonstration by
//! joint-space arc length ([`resample`]) and the retiming to the URDF velocity limits
//! ([`retime`]); the `node` feature adds the ROS 2 service handling ([`node`]) for the
//! `trajopt_node` binary.
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod error;
#[cfg(feature = "node")]
pub mod node;
pub mod plan;
pub mod pose_error;
pub mod problem;
pub mod qp;
pub mod resample;
pub mod retime;
pub mod scenario;
pub mod sco;

pub use error::TrajoptError;
pub use problem::{
    ArmErrors, ArmTask, ClosestContact, ContactKind, Problem, ScoOptions, ScoResult, ScoStatus,
};
pub use sco::optimize;

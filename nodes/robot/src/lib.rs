//! # lfd_robot
//!
//! The robot model the lfd nodes share: a URDF (file or string, loaded with `urdf-rs`), its
//! movable joints with limits, velocities and kinds (revolute, continuous, prismatic; mimic
//! joints follow their leaders), forward kinematics of all links, kinematic chains between
//! any two links, analytic geometric Jacobians, convex collision primitives per link with
//! signed-distance queries against obstacles (`parry3d-f64`), and a damped-least-squares
//! inverse kinematics for a tool pose ([`ik`]).
//!
//! A *configuration* is a `&[f64]` with one entry per movable, non-mimic joint, in the order
//! of [`RobotModel::joints`]; use [`RobotModel::joint_index`] or
//! [`RobotModel::configuration_from_names`] to fill it from names. All poses are in the
//! URDF root frame (`base_footprint` for the PR2 of `urdf/pr2.urdf`).
//!
//! # Example
//! ```
//! use lfd_robot::{RobotModel, Obstacle, collision};
//! # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../urdf/pr2.urdf");
//! let pr2 = RobotModel::from_urdf_file(path).unwrap();
//! let mut q = pr2.zero_configuration();
//! q[pr2.joint_index("torso_lift_joint").unwrap()] = 0.3;
//! // Forward kinematics of every link, then one link by name.
//! let poses = pr2.forward_kinematics(&q).unwrap();
//! let tool = poses.by_name(&pr2, "r_gripper_tool_frame").unwrap();
//! assert!((tool.translation.x - 0.951).abs() < 1e-9);
//! // The arm chain and its Jacobian (6 × dof, base frame of the chain).
//! let arm = pr2.chain("base_footprint", "r_gripper_tool_frame").unwrap();
//! let jac = arm.jacobian(&pr2, &poses).unwrap();
//! assert_eq!(jac.ncols(), pr2.dof());
//! // Distance from the right palm to a table top.
//! let table = Obstacle::aabb("table", [0.9, 0.0, 0.7], [0.6, 1.0, 0.05]).unwrap();
//! let palm = pr2.link_index("r_gripper_palm_link").unwrap();
//! let shape = pr2.link_shapes(palm).next().unwrap();
//! let c = collision::signed_distance(shape, poses.get(palm).unwrap(), &table, 1.0).unwrap().unwrap();
//! assert!(c.distance > 0.0);
//! ```
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod chain;
pub mod collision;
pub mod error;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod pr2;

pub use chain::Chain;
pub use collision::{Contact, LinkShape, Obstacle, Primitive};
pub use error::RobotError;
pub use kinematics::LinkPoses;
pub use model::{JointInfo, JointKind, RobotModel};
pub use pr2::Arm;

/// Re-export of the linear algebra crate of the public API.
pub use nalgebra;

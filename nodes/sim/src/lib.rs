//! # lfd_sim
//!
//! The simulated PR2 stand-in: an XPBD rope that can hold a knot, grippers that grasp it, the
//! robot's arms as obstacles, an RGB-D camera by ray casting, scenarios (seeded shapes,
//! polylines, the paper's §5 perturbation) and a knot judge. The `sim` node (feature `node`,
//! binary `sim_node`) wraps it in the standard PR2 driver interfaces.
//!
//! - [`rope`], [`world`]: the rope's parameters and state; the world (rope, table, grippers,
//!   obstacles) and its XPBD step (tridiagonal inextensibility, bending, contacts, friction);
//! - [`gripper`]: jaw geometry, grasping (capture between the jaws, capped force);
//! - [`robot`]: joint trajectories under URDF velocity limits, FK tool frames, arm obstacles;
//! - [`camera`]: the head Kinect (organized XYZ + colour, NaN misses, depth noise);
//! - [`scenario`]: start shapes and the perturbation; [`script`], [`overhand`]: scripted
//!   gripper motions and the two-gripper overhand knot;
//! - [`judge`]: unknot / trefoil / figure-eight by the knot determinant;
//! - [`sim`]: all of it stepped together; [`render`]: PNG pictures;
//! - `node` and `driver` (feature `node`): the node's messages and services, and the arm and
//!   gripper action goal handlers.
//!
//! # Example
//! ```
//! use lfd_sim::rope::{Rope, RopeParams};
//! use lfd_sim::world::{PhysicsParams, TableParams, World};
//! let rope = Rope::from_polyline(RopeParams::default(), &[[0.6, -0.4, 0.8], [0.6, 0.6, 0.8]]).unwrap();
//! let mut w = World::new(rope, PhysicsParams::default(), TableParams::default(), Default::default(), World::parked_poses());
//! w.step(0.5); // falls 4.5 cm onto the table
//! assert!((w.rope.x[40].z - 0.755).abs() < 1e-3);
//! assert!(w.rope.max_stretch() < 1e-6);
//! ```
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod camera;
#[cfg(feature = "node")]
pub mod driver;
pub mod error;
pub mod geometry;
pub mod gripper;
pub mod judge;
pub mod layout;
#[cfg(feature = "node")]
pub mod node;
pub mod overhand;
pub mod render;
pub mod robot;
pub mod rope;
pub mod scenario;
pub mod script;
pub mod sim;
pub mod tighten;
pub mod world;

pub use error::SimError;
pub use judge::{judge_knot, KnotKind, KnotReport};

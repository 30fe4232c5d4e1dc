//! Point clouds and the files they travel in, for lfd.
//!
//! - [`PointCloud`]: points in metres with optional colours;
//! - [`pcd`]: PCD v0.7 files (ascii and binary) the way PCL reads and writes them;
//! - [`poses`]: gripper pose trajectories as `x,y,z,qx,qy,qz,qw` CSV files, and moving poses
//!   through a warp (paper eq. 3–4);
//! - [`synth`]: the deterministic synthetic rope benchmark (a port of `bench/gen_rope.py`);
//! - [`rng`]: the small seeded generator `synth` draws from;
//! - [`crossings`]: the crossings of a rope seen from above (the executor's "done" test).
//!
//! Files are written atomically (temporary file, sync, rename), so a crash never leaves a
//! half-written one; [`write_atomic`] does the same for any bytes. Malformed input never
//! panics: every failure is a [`CloudError`] whose message names the file, the line or byte
//! offset, and what was wrong.
//!
//! ```
//! use lfd_cloud::pcd::{read_pcd_from, write_pcd_to, PcdEncoding};
//! use lfd_cloud::synth::make_pair;
//!
//! let pair = make_pair(1, 100);
//! let mut bytes = Vec::new();
//! write_pcd_to(&mut bytes, &pair.src, PcdEncoding::Binary)?;
//! let back = read_pcd_from(bytes.as_slice())?;
//! assert_eq!(back.len(), 100);
//! # Ok::<(), lfd_cloud::CloudError>(())
//! ```

#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod atomic;
mod cloud;
pub mod crossings;
mod error;
mod filter;
pub mod pcd;
pub mod poses;
pub mod rng;
pub mod synth;

pub use atomic::write_atomic;
pub use cloud::{Aabb, PointCloud};
pub use error::{CloudError, Location};
pub use filter::voxel_downsample;
pub use pcd::{read_pcd, read_pcd_from, write_pcd, write_pcd_to, PcdEncoding};
pub use poses::{read_poses_csv, write_poses_csv};

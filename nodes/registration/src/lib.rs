//! # lfd_registration
//!
//! Thin-plate-spline registration of point clouds, trajectory transfer and demonstration
//! ranking: the method of Schulman et al., "Learning from Demonstrations Through the Use of
//! Non-Rigid Registration" (ISRR 2013), §3.1, §3.2 steps 1–2, §4 and appendix §9.
//!
//! * [`Tps`] — a fitted map (eq. 16) with evaluation, analytic Jacobian (eq. 5), bending energy.
//! * [`fit_tps`] — weighted TPS fit with known correspondences (eq. 17).
//! * [`register`] — bidirectional TPS-RPM (eq. 18–20) with [`RpmParams::transfer`] and
//!   [`RpmParams::cost`] presets.
//! * [`transfer_poses`] — pose trajectories through a map (eq. 3–4, 6).
//! * [`DemoRanker`] — one scene against many prepared demonstrations, in parallel (eq. 12).
//!
//! # Example
//!
//! Register a demonstration's rope onto a new scene (a synthetic pair from
//! [`lfd_cloud::synth`], with its ground-truth warp T), then move a gripper trajectory through
//! the fitted map f:
//!
//! ```
//! use lfd_cloud::{rng::Rng, synth};
//! use lfd_registration::{register, transfer_poses, RpmParams};
//! use nalgebra::Vector3;
//!
//! let pair = synth::make_pair(7, 200);
//! let reg = register(&pair.src.points, &pair.tgt.points, &RpmParams::transfer())?;
//!
//! // f(source) lands on T(source): mean error in metres (measured 4.9 mm).
//! let warped = reg.forward.apply_all(&pair.src.points);
//! let dist = |a: [f64; 3], b: [f64; 3]| (Vector3::from(a) - Vector3::from(b)).norm();
//! let err = warped.iter().zip(&pair.gt_src_warped).map(|(p, q)| dist(*p, *q)).sum::<f64>()
//!     / warped.len() as f64;
//! assert!(err < 0.008, "mean point error {err} m");
//!
//! // Gripper poses 1–8 cm above the demonstrated rope, moved onto the scene (eq. 3–4);
//! // their positions land near T(p) (measured 4.7 mm).
//! let poses = synth::sample_poses(&mut Rng::seed_from_u64(7), &pair.src_clean, 10);
//! let moved = transfer_poses(&reg.forward, &poses)?;
//! let pos_err = poses
//!     .iter()
//!     .zip(&moved)
//!     .map(|(p, m)| {
//!         let (t, u) = (p.translation.vector, m.translation.vector);
//!         dist([u.x, u.y, u.z], pair.warp.apply(&[t.x, t.y, t.z]))
//!     })
//!     .sum::<f64>()
//!     / poses.len() as f64;
//! assert!(pos_err < 0.01, "mean position error {pos_err} m");
//! # Ok::<(), lfd_registration::RegistrationError>(())
//! ```
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod basis;
pub mod correspondence;
pub mod error;
pub mod fit;
#[cfg(feature = "node")]
pub mod node;
pub mod rank;
pub mod rope;
pub mod rpm;
pub mod scaling;
mod simd;
pub mod tps;
pub mod transfer;

pub use correspondence::CorrKernel;
pub use error::{RegistrationError, Result};
pub use fit::{fit_tps, FitParams, TpsBasis};
pub use rank::{registration_cost, DemoRanker, RankedDemo};
pub use rpm::{
    register, register_prepared, PreparedCloud, Registration, RegistrationCost, RpmParams,
};
pub use scaling::{Frame, Scaling, ScalingMode};
pub use tps::Tps;
pub use transfer::{transfer_pose, transfer_poses};

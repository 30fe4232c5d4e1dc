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
#![warn(missing_docs)]

pub mod correspondence;
pub mod error;
pub mod fit;
pub mod rank;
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

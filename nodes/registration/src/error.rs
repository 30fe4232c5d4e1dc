//! The error type of the registration crate.

use thiserror::Error;

/// Everything that can go wrong in fitting, registering and transferring.
///
/// Messages name the offending input (which cloud, which point, which parameter) so that a
/// service reply or a command-line error is enough to fix the call.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RegistrationError {
    /// A cloud has fewer points than the operation needs.
    #[error("{what} has {got} point(s); at least {need} are needed")]
    TooFewPoints {
        /// Which cloud (e.g. "source cloud").
        what: &'static str,
        /// Points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("{what} point {index} has a non-finite coordinate {value:?}")]
    NonFinite {
        /// Which input (e.g. "target cloud").
        what: &'static str,
        /// Index of the point.
        index: usize,
        /// The offending point.
        value: [f64; 3],
    },
    /// A coordinate is finite but so far out that the squared distances overflow
    /// ([`crate::fit::MAX_COORDINATE`]).
    #[error("{what} point {index} has a coordinate beyond ±{limit:e} m: {value:?}")]
    OutOfRange {
        /// Which input (e.g. "target cloud").
        what: &'static str,
        /// Index of the point.
        index: usize,
        /// The offending point.
        value: [f64; 3],
        /// The largest magnitude accepted (m).
        limit: f64,
    },
    /// A cloud has more points than the fit may take: its dense matrices grow as n² and its
    /// solves as n³ ([`crate::fit::MAX_DENSE_POINTS`], or a service's `max_points`).
    #[error("{what} has {got} points{after}, more than the {limit} allowed ({limit_name}); downsample it (params.voxel sets a voxel grid)")]
    TooManyPoints {
        /// Which cloud.
        what: &'static str,
        /// Points it has (after the voxel grid, if one is set).
        got: usize,
        /// Points allowed.
        limit: usize,
        /// " after the voxel grid" when one was applied, else "".
        after: &'static str,
        /// What sets the limit (e.g. "the registration node's max_points parameter").
        limit_name: &'static str,
    },
    /// All points coincide, so no map can be determined from them.
    #[error(
        "{what}: all {n} points are identical (spread 0); a map cannot be fitted to one location"
    )]
    Degenerate {
        /// Which cloud.
        what: &'static str,
        /// Number of points.
        n: usize,
    },
    /// The points span fewer than three dimensions and the affine regularizer is off.
    #[error("{what}: points are {rank_name} (rank {rank} of 3) and rot_reg has a zero entry, so the linear part is undetermined; set every rot_reg entry > 0")]
    RankDeficient {
        /// Which cloud.
        what: &'static str,
        /// Affine rank of the points (0–3).
        rank: usize,
        /// "collinear" or "coplanar".
        rank_name: &'static str,
    },
    /// Two inputs that must have the same length do not.
    #[error("length mismatch: {what} has {got} entries, expected {expected}")]
    LengthMismatch {
        /// What was mismatched.
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as the user spells it.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// A weight is negative or non-finite, or all weights are zero.
    #[error("invalid weights: {0}")]
    InvalidWeights(String),
    /// The linear system of a fit could not be solved.
    #[error("the TPS linear system is singular: {0}")]
    Singular(String),
    /// A pose has a rotation that is not a proper rotation matrix / unit quaternion.
    #[error("pose {index} is invalid: {reason}")]
    InvalidPose {
        /// Index in the trajectory.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A serialized map is inconsistent.
    #[error("invalid TPS map: {0}")]
    InvalidMap(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, RegistrationError>;

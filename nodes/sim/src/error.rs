//! The error type of the simulator crate.

use thiserror::Error;

/// Everything that can go wrong in the simulator library: bad shapes, bad parameters, bad
/// files, bad commands. Messages name the offending input.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// A curve or shape has too few points.
    #[error("{what} has {got} point(s); at least {need} are needed")]
    TooFewPoints {
        /// Which input (e.g. "centerline").
        what: &'static str,
        /// Points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
    /// A coordinate or value is NaN or infinite.
    #[error("{what} {index} is not finite: {value:?}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the offending element.
        index: usize,
        /// The value.
        value: [f64; 3],
    },
    /// A parameter is out of its allowed range.
    #[error("parameter {name} = {value} is invalid: {reason}")]
    BadParameter {
        /// Parameter name (as in `config/sim.yaml`).
        name: String,
        /// The value given.
        value: f64,
        /// What it must be.
        reason: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    File {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A file's contents could not be parsed.
    #[error("{path}, line {line}: {message}")]
    Parse {
        /// The path (or "<input>").
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong on that line.
        message: String,
    },
    /// A command names a gripper, joint or scenario that does not exist.
    #[error("unknown {what} {name:?}; known: {known}")]
    Unknown {
        /// What kind of thing (e.g. "gripper").
        what: &'static str,
        /// The name given.
        name: String,
        /// The names that exist, comma separated.
        known: String,
    },
    /// The robot model could not be loaded or evaluated.
    #[error("robot model: {0}")]
    Robot(String),
    /// A joint trajectory is invalid.
    #[error("trajectory: {0}")]
    Trajectory(String),
}

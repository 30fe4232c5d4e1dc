//! The crate's error type.

use thiserror::Error;

use crate::extract::FilterStats;

/// Everything that can go wrong in perception.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PerceptionError {
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The input cloud's layout cannot be read.
    #[error("bad input cloud: {0}")]
    BadCloud(String),
    /// The cloud has no colour field, so the rope cannot be found by colour.
    #[error("the input cloud has no 'rgb' or 'rgba' field (fields: {0}); perception needs XYZRGB")]
    NoColour(String),
    /// Nothing in the cloud passed the filters: the rope is not in view.
    #[error("no rope in view: {0}")]
    NoRope(FilterStats),
}

/// Shorthand for this crate's results.
pub type Result<T> = std::result::Result<T, PerceptionError>;

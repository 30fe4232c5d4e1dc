//! The error type of the node runtime.

use thiserror::Error;

/// What can go wrong in the shared node plumbing.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RuntimeError {
    /// Bad command-line arguments.
    #[error("arguments: {message}")]
    Arguments {
        /// What was wrong.
        message: String,
    },
    /// A parameter could not be read or failed validation.
    #[error("{message}")]
    Parameter {
        /// Names the parameter and where its value came from.
        message: String,
    },
    /// DDS / ROS 2 entity creation failed.
    #[error("ROS 2: {0}")]
    Ros(String),
    /// A malformed PointCloud2.
    #[error("PointCloud2: {0}")]
    Cloud(String),
    /// A service call got no reply in time.
    #[error("no reply within {0:.1} s")]
    Timeout(f64),
    /// A TF lookup failed.
    #[error(transparent)]
    Tf(#[from] crate::tf::TfError),
}

/// Maps an entity-creation error to [`RuntimeError::Ros`] with what was being created, for
/// `map_err`: `node.create_topic(..).map_err(ros_err("cannot create ~/markers"))?`.
pub fn ros_err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> RuntimeError + '_ {
    move |e| RuntimeError::Ros(format!("{what}: {e:?}"))
}

//! The crate's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong with a demonstration library.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DemoError {
    /// The library file cannot be opened or is not a library.
    #[error("cannot open the demo library {path}: {reason}")]
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The library was written by another schema version.
    #[error(
        "the demo library {path} has schema version {found}; this lfd reads version {expected}"
    )]
    SchemaVersion {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: i64,
        /// The version this build reads and writes.
        expected: i64,
    },
    /// An SQLite operation failed.
    #[error("database: {0}")]
    Database(#[from] rusqlite::Error),
    /// A file operation failed.
    #[error("{what} {path}: {source}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// Writing the MCAP recording failed.
    #[error("MCAP: {0}")]
    Mcap(String),
    /// A stored record does not decode (the library was changed by something else).
    #[error("stored data of {what} is corrupt: {reason}")]
    Corrupt {
        /// Which record.
        what: String,
        /// Why.
        reason: String,
    },
    /// No demonstration with this id.
    #[error("no demonstration '{0}' in the library")]
    UnknownDemo(String),
    /// The demonstration has no segment with this index.
    #[error("demonstration '{demo}' has no segment {index} (it has {count})")]
    UnknownSegment {
        /// Demonstration id.
        demo: String,
        /// The index asked for.
        index: u32,
        /// How many it has.
        count: u32,
    },
    /// A recording command in the wrong state (stop without start, start twice, ...).
    #[error("{0}")]
    Recording(String),
    /// Input data is invalid (the message names the field).
    #[error("{0}")]
    Invalid(String),
    /// The registration failed.
    #[error("registration: {0}")]
    Registration(#[from] lfd_registration::RegistrationError),
}

/// Shorthand for this crate's results.
pub type Result<T> = std::result::Result<T, DemoError>;

pub(crate) fn io(
    what: &'static str,
    path: impl Into<PathBuf>,
) -> impl FnOnce(std::io::Error) -> DemoError {
    let path = path.into();
    move |source| DemoError::Io { what, path, source }
}

//! The crate's error type.

use std::path::PathBuf;

use lfd_cloud::CloudError;
use lfd_registration::RegistrationError;

/// Everything that can make an `lfd` command fail.
///
/// Every message names what is at fault: the file (and line or byte where known), the
/// argument, or the parameter. `main` prints it after `error: `.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// Reading or writing a PCD or pose CSV file failed (the message names the file).
    #[error("{0}")]
    Cloud(#[from] CloudError),
    /// The content of a file is not usable for registration (too few points, degenerate,
    /// invalid parameter, invalid map, …).
    #[error("{}: {source}{note}", path.display())]
    InFile {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong with it.
        #[source]
        source: RegistrationError,
        /// Extra context ("" or a sentence starting with a space).
        note: String,
    },
    /// A demonstration library operation failed (the message names the library, demo or
    /// file).
    #[error("{0}")]
    Demos(String),
    /// A simulation run failed (bad argument, unreadable polyline, unwritable picture).
    #[error("{0}")]
    Sim(String),
    /// Registration failed for a reason not tied to one file.
    #[error("{0}")]
    Registration(#[from] RegistrationError),
    /// A JSON file could not be parsed (serde's message has the line and column).
    #[error("{}: {message}", path.display())]
    Json {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong, with the place.
        message: String,
    },
    /// A file or directory could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A file or directory could not be written or created.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// An argument is out of range or inconsistent with another.
    #[error("{0}")]
    Usage(String),
    /// A directory holds no input of the kind needed.
    #[error("{}: {message}", path.display())]
    Directory {
        /// The directory.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// Encoding a PNG image failed.
    #[error("cannot encode the plot as PNG: {0}")]
    Png(#[from] png::EncodingError),
}

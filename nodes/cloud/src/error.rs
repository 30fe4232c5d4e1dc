//! The crate's error type.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a PCD data section a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line number of the file (ascii data).
    Line(usize),
    /// A byte offset from the start of the file (binary data).
    Byte(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line(line) => write!(f, "line {line}"),
            Self::Byte(offset) => write!(f, "byte offset {offset}"),
        }
    }
}

/// Everything that can go wrong reading or writing clouds and poses.
///
/// Every variant that concerns a file carries its path (`None` when reading from or writing
/// to a stream that has none), and the messages say what was wrong and where.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CloudError {
    /// Opening, reading, writing, syncing or renaming a file failed.
    #[error("{}: {source}", display_path(.path))]
    Io {
        /// The file concerned, `None` for a stream.
        path: Option<PathBuf>,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// A PCD header is malformed, incomplete or inconsistent.
    #[error("{}PCD header, line {line}: {message}", prefix(.path))]
    Header {
        /// The file concerned, `None` for a stream.
        path: Option<PathBuf>,
        /// 1-based line number of the offending header line.
        line: usize,
        /// What is wrong.
        message: String,
    },

    /// A PCD file uses a feature this reader does not support.
    #[error("{}PCD header, line {line}: unsupported: {message}", prefix(.path))]
    Unsupported {
        /// The file concerned, `None` for a stream.
        path: Option<PathBuf>,
        /// 1-based line number of the header line naming the feature.
        line: usize,
        /// What is not supported.
        message: String,
    },

    /// The data section of a PCD file does not match its header.
    #[error("{}PCD data, {location}: {message}", prefix(.path))]
    Data {
        /// The file concerned, `None` for a stream.
        path: Option<PathBuf>,
        /// Where the problem is: a line (ascii) or byte offset (binary).
        location: Location,
        /// What is wrong.
        message: String,
    },

    /// A pose CSV file is malformed, or a pose cannot be written.
    #[error("{}pose CSV, line {line}: {message}", prefix(.path))]
    PoseCsv {
        /// The file concerned, `None` for a stream.
        path: Option<PathBuf>,
        /// 1-based line number in the file (the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },

    /// A parameter of a cloud operation is out of range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: String,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// Two sequences that must have the same length do not.
    #[error("length mismatch: {what} has {found} entries, expected {expected}")]
    Mismatch {
        /// What was measured, e.g. `"rgb"`.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length found.
        found: usize,
    },
}

impl CloudError {
    /// Builds an [`CloudError::Io`] for `path`.
    pub(crate) fn io(path: Option<&Path>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.map(Path::to_path_buf),
            source,
        }
    }

    /// Attaches `path` to the error if it concerns a file and has no path yet.
    pub(crate) fn with_path(mut self, new_path: &Path) -> Self {
        match &mut self {
            Self::Io { path, .. }
            | Self::Header { path, .. }
            | Self::Unsupported { path, .. }
            | Self::Data { path, .. }
            | Self::PoseCsv { path, .. } => {
                if path.is_none() {
                    *path = Some(new_path.to_path_buf());
                }
            }
            Self::Mismatch { .. } | Self::Parameter { .. } => {}
        }
        self
    }

    /// The file this error concerns, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            Self::Io { path, .. }
            | Self::Header { path, .. }
            | Self::Unsupported { path, .. }
            | Self::Data { path, .. }
            | Self::PoseCsv { path, .. } => path.as_deref(),
            Self::Mismatch { .. } | Self::Parameter { .. } => None,
        }
    }
}

fn display_path(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "<stream>".to_owned(),
    }
}

fn prefix(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_path_and_place() {
        let e = CloudError::Header {
            path: None,
            line: 3,
            message: "bad".into(),
        }
        .with_path(Path::new("/tmp/a.pcd"));
        assert_eq!(e.to_string(), "/tmp/a.pcd: PCD header, line 3: bad");
        assert_eq!(e.path(), Some(Path::new("/tmp/a.pcd")));

        let e = CloudError::Data {
            path: None,
            location: Location::Byte(12),
            message: "short".into(),
        };
        assert_eq!(e.to_string(), "PCD data, byte offset 12: short");

        let e = CloudError::io(
            None,
            std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        );
        assert_eq!(e.to_string(), "<stream>: gone");

        let e = CloudError::Mismatch {
            what: "rgb",
            expected: 3,
            found: 2,
        };
        assert_eq!(
            e.to_string(),
            "length mismatch: rgb has 2 entries, expected 3"
        );
        assert!(e.with_path(Path::new("x")).path().is_none());
    }
}

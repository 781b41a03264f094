//! The library's error type: every failure names the file (or argument) and the problem.

use std::path::{Path, PathBuf};

/// Errors of the library. Every variant renders as one line naming what was wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file that exists but holds something we cannot accept.
    #[error("{}: {message}", path.display())]
    BadFile {
        /// The offending file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A file that could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// Input that is not tied to one file (bad argument values, inconsistent arrays).
    #[error("{0}")]
    Invalid(String),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A [`Error::BadFile`] for `path`.
    pub fn bad_file(path: impl AsRef<Path>, message: impl Into<String>) -> Error {
        Error::BadFile {
            path: path.as_ref().to_path_buf(),
            message: message.into(),
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Error {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            source,
        }
    }
}

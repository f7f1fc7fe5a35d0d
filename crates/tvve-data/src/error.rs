//! The error type of `tvve-data`: every variant names the file (or episode) and the field or
//! value at fault, so `tvve data inspect` can report it and move on.

use std::path::PathBuf;

use thiserror::Error;

use crate::pickle::PickleError;

/// What went wrong reading or writing RLBench-format data.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DataError {
    /// A file or folder could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A PNG that does not decode (truncated, not a PNG, unsupported colour type).
    #[error("{}: {message}", path.display())]
    Png {
        /// The image.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// An image whose size differs from the episode's.
    #[error("{}: image is {got_width}x{got_height}, expected {width}x{height}", path.display())]
    ImageSize {
        /// The image.
        path: PathBuf,
        /// Expected width.
        width: usize,
        /// Expected height.
        height: usize,
        /// Actual width.
        got_width: usize,
        /// Actual height.
        got_height: usize,
    },
    /// A depth image with every pixel 0 (all at the near plane): a broken capture.
    #[error("{}: depth image is all zero", path.display())]
    AllZeroDepth {
        /// The image.
        path: PathBuf,
    },
    /// A pickle that does not decode.
    #[error("{}", path.display())]
    Pickle {
        /// The pickle file.
        path: PathBuf,
        /// The decoder's error.
        source: PickleError,
    },
    /// A field of `low_dim_obs.pkl` that is missing or has the wrong type or shape.
    #[error("{}: {field}: {problem}", path.display())]
    Field {
        /// The pickle file.
        path: PathBuf,
        /// The field, e.g. `observation 3 gripper_pose`.
        field: String,
        /// What is wrong, e.g. `expected 7 numbers, got 6`.
        problem: String,
    },
    /// The folder layout is not what RLBench writes.
    #[error("{}: {problem}", path.display())]
    Layout {
        /// The folder.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A sample cache that is corrupt or of another version.
    #[error("{}: {problem}", path.display())]
    Cache {
        /// The cache file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
}

impl DataError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> DataError {
        let path = path.into();
        move |source| DataError::Io { path, source }
    }

    /// A field error in `path`.
    pub fn field(
        path: impl Into<PathBuf>,
        field: impl Into<String>,
        problem: impl Into<String>,
    ) -> DataError {
        DataError::Field {
            path: path.into(),
            field: field.into(),
            problem: problem.into(),
        }
    }
}

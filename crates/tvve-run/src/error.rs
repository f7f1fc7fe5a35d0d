//! Why a run folder or checkpoint could not be read or written: each error names the file.

use std::path::Path;

/// A run folder, one of its files or a checkpoint that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A file or folder could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The run folder or one of its files is missing, or a file's content does not fit.
    #[error("data {path}: {message}")]
    Data {
        /// The file or folder.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint is unreadable or incomplete.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// An option value that names no checkpoint or task of the run.
    #[error("option {option}: {message}")]
    Option {
        /// The option.
        option: String,
        /// What is wrong.
        message: String,
    },
    /// The model rejected its config or an input.
    #[error(transparent)]
    Model(#[from] tvve_model::ModelError),
}

impl RunError {
    /// An I/O error at `path`.
    pub fn io(path: &Path, e: std::io::Error) -> Self {
        RunError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

//! Training errors: each names the file, field, step or loss component involved.

use std::path::Path;

/// Why training stopped or could not start.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A file or folder could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The data directory is missing, empty or has no keyframes.
    #[error("data {path}: {message}")]
    Data {
        /// The data folder.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint is unreadable or incomplete.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
    /// A loss became NaN or infinite; the last good checkpoint is kept.
    #[error("non-finite loss at stage {stage} step {step}: {component} = {value}")]
    NonFinite {
        /// Stage.
        stage: u8,
        /// Step (0-based).
        step: usize,
        /// The loss component that is not finite.
        component: String,
        /// Its value.
        value: f64,
    },
    /// Options that do not fit together.
    #[error("option {option}: {message}")]
    Option {
        /// The option.
        option: String,
        /// What is wrong.
        message: String,
    },
    /// The model rejected an input.
    #[error(transparent)]
    Model(#[from] tvve_model::ModelError),
    /// The data layer rejected a file.
    #[error(transparent)]
    DataLayer(#[from] tvve_data::DataError),
    /// A plot could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] tvve_plot::PlotError),
}

impl TrainError {
    /// An I/O error at `path`.
    pub fn io(path: &Path, e: std::io::Error) -> Self {
        TrainError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

/// The run's errors keep their kind and text, so a checkpoint that fails to load reads the same
/// whether training or evaluation loaded it.
impl From<tvve_run::RunError> for TrainError {
    fn from(e: tvve_run::RunError) -> Self {
        use tvve_run::RunError;
        match e {
            RunError::Io { path, message } => TrainError::Io { path, message },
            RunError::Data { path, message } => TrainError::Data { path, message },
            RunError::Checkpoint(message) => TrainError::Checkpoint(message),
            RunError::Option { option, message } => TrainError::Option { option, message },
            RunError::Model(e) => TrainError::Model(e),
        }
    }
}

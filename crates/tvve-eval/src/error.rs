//! Evaluation errors: each names the option, task or file involved.

use tvve_model::pipeline::ObserverError;
use tvve_plot::PlotError;
use tvve_run::RunError;
use tvve_sim::SimError;

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// An option value that cannot work.
    #[error("option {option}: {message}")]
    Option {
        /// The option.
        option: String,
        /// What is wrong.
        message: String,
    },
    /// The simulator failed outside an episode's normal end (set-up, rendering).
    #[error("simulator: {0}")]
    Sim(#[from] SimError),
    /// The run could not be loaded or the model rejected an input.
    #[error(transparent)]
    Run(#[from] RunError),
    /// A chart of the report could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A step observer (a recording) failed.
    #[error("recording the steps: {0}")]
    Observer(#[from] ObserverError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
}

impl EvalError {
    /// An option error.
    pub fn option(option: &str, message: impl Into<String>) -> Self {
        EvalError::Option {
            option: option.into(),
            message: message.into(),
        }
    }

    /// An I/O error at `path`.
    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        EvalError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

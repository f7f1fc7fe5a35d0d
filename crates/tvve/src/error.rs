//! Why a pipeline of this crate stopped: a request that cannot work, a file, or the error of
//! the simulator, data, training, run or evaluation layer it called (each names its file,
//! option or task).

/// A pipeline that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// A request value that cannot work; the message names the option and the value.
    #[error("{0}")]
    Request(String),
    /// A file or folder could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] tvve_sim::SimError),
    /// Writing or reading RLBench-format data failed.
    #[error(transparent)]
    Data(#[from] tvve_data::DataError),
    /// Training failed.
    #[error(transparent)]
    Train(#[from] tvve_train::TrainError),
    /// The trained run could not be loaded.
    #[error(transparent)]
    Run(#[from] tvve_run::RunError),
    /// The evaluation failed.
    #[error(transparent)]
    Eval(#[from] tvve_eval::EvalError),
}

impl PipelineError {
    /// An I/O error at `path`; `doing` says what was being done ("writing", "renaming ...").
    pub fn io(doing: &str, path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        PipelineError::Io {
            path: format!("{doing} {}", path.display()),
            message: e.to_string(),
        }
    }
}

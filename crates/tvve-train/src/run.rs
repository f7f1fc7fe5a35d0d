//! The run folder's files (tvve-run's [`tvve_run::folder`]) with training's error type, as
//! [`crate::checkpoint`] does for checkpoints.

use std::path::Path;

use tvve_model::ModelConfig;
use tvve_model::text::Vocabulary;
use tvve_run::folder;

use crate::TrainError;

/// [`tvve_run::folder::write_run_files`]: the config, vocabulary and task list of a run folder.
pub fn write_run_files(
    dir: &Path,
    config: &ModelConfig,
    vocabulary: &Vocabulary,
    tasks: &[String],
) -> Result<(), TrainError> {
    Ok(folder::write_run_files(dir, config, vocabulary, tasks)?)
}

/// [`tvve_run::folder::read_run_files`]: a run folder's config, vocabulary and task list,
/// checked against each other.
pub fn read_run_files(dir: &Path) -> Result<(ModelConfig, Vocabulary, Vec<String>), TrainError> {
    Ok(folder::read_run_files(dir)?)
}

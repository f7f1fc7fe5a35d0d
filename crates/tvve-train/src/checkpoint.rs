//! The checkpoint functions of tvve-run with training's error type, for code and tests that
//! handle [`TrainError`] (the checkpoint fuzz tests match on its variants). The folder layout,
//! file formats and atomic writes are [`tvve_run::checkpoint`]'s; each error keeps its kind and
//! text through `From<RunError> for TrainError`.

use std::path::{Path, PathBuf};

use tvve_model::pipeline::Tvve;
use tvve_run::checkpoint;
pub use tvve_run::checkpoint::{
    CHECKPOINT_FILES, DEFAULT_KEEP, TrainState, parameter_values, step_dir,
};

use crate::TrainError;

/// [`tvve_run::checkpoint::save`]: writes a checkpoint, then points `latest` at it.
pub fn save(
    run: &Path,
    model: &Tvve,
    optimizer: &[u8],
    state: &TrainState,
) -> Result<PathBuf, TrainError> {
    Ok(checkpoint::save(run, model, optimizer, state)?)
}

/// [`tvve_run::checkpoint::prune`]: deletes a stage's step checkpoints but the newest `keep`
/// (0 keeps all) and the one `latest` names.
pub fn prune(run: &Path, stage: u8, keep: usize) -> Result<Vec<PathBuf>, TrainError> {
    Ok(checkpoint::prune(run, stage, keep)?)
}

/// [`tvve_run::checkpoint::latest`]: the newest complete checkpoint of a run, if any.
pub fn latest(run: &Path) -> Result<Option<PathBuf>, TrainError> {
    Ok(checkpoint::latest(run)?)
}

/// [`tvve_run::checkpoint::read_state`]: a checkpoint folder's `state.json`.
pub fn read_state(dir: &Path) -> Result<TrainState, TrainError> {
    Ok(checkpoint::read_state(dir)?)
}

/// [`tvve_run::checkpoint::load_weights`]: a checkpoint folder's `model.burnpack` into `model`.
pub fn load_weights(model: Tvve, dir: &Path) -> Result<Tvve, TrainError> {
    Ok(checkpoint::load_weights(model, dir)?)
}

/// [`tvve_run::checkpoint::load_model_record`]: burnpack bytes into `model`.
pub fn load_model_record(model: Tvve, bytes: Vec<u8>, origin: &Path) -> Result<Tvve, TrainError> {
    Ok(checkpoint::load_model_record(model, bytes, origin)?)
}

/// [`tvve_run::checkpoint::load_model_bytes`]: safetensors bytes into `model`.
pub fn load_model_bytes(model: &mut Tvve, bytes: Vec<u8>, origin: &Path) -> Result<(), TrainError> {
    Ok(checkpoint::load_model_bytes(model, bytes, origin)?)
}

//! A run exported for sharing: one checkpoint's weights as `model.safetensors` (tensors named
//! by module path, readable without tvve) beside the run's `config.toml`, `vocabulary.json` and
//! `tasks.json`, and `export.json` saying where they came from. No optimizer state and no
//! burnpack: an exported run is evaluated and served ([`TrainedRun`](crate::TrainedRun) loads it
//! like a trained one), not resumed. A run's step checkpoints are ~48 MB each for `quick`, its
//! export holds one model.

use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::atomic::write_atomic;
use crate::checkpoint::{self, CheckpointChoice};
use crate::error::RunError;
use crate::folder::{read_run_files, write_run_files};

/// The file that marks a folder as an exported run and names its source.
pub const EXPORT_FILE: &str = "export.json";

/// The weights file of an exported run.
pub const WEIGHTS_FILE: &str = "model.safetensors";

/// Where an exported run's weights came from (`export.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportInfo {
    /// The run folder exported, as given.
    pub source_run: String,
    /// The checkpoint folder's name within it (e.g. `stage3-step-00000250`, `stage1-best`).
    pub checkpoint: String,
    /// The stage the checkpoint was written in.
    pub stage: u8,
    /// Its step in that stage.
    pub step: usize,
    /// The bytes of `model.safetensors`.
    pub weights_bytes: u64,
}

/// Whether `dir` is an exported run (it has [`EXPORT_FILE`]).
pub fn is_exported(dir: &Path) -> bool {
    dir.join(EXPORT_FILE).is_file()
}

/// Writes the chosen checkpoint of `run` into the new folder `out` as an exported run. `out`
/// must not exist or be empty, so that an export never mixes with other files; the run files
/// are checked against each other on the way (as loading a run does).
pub fn export_run(
    run: &Path,
    choice: CheckpointChoice,
    out: &Path,
) -> Result<ExportInfo, RunError> {
    if is_exported(run) {
        return Err(RunError::Data {
            path: run.display().to_string(),
            message: "is an exported run already; export the run it came from".into(),
        });
    }
    if out.exists() {
        let mut entries = fs::read_dir(out).map_err(|e| RunError::io(out, e))?;
        if entries.next().is_some() {
            return Err(RunError::Option {
                option: "--out".into(),
                message: format!("{} is not empty: export into a new folder", out.display()),
            });
        }
    }
    let (config, vocabulary, tasks) = read_run_files(run)?;
    let (pointer, found) = match choice {
        CheckpointChoice::Latest => ("checkpoints/latest", checkpoint::latest(run)?),
        CheckpointChoice::Best => ("checkpoints/best", checkpoint::best(run)?),
    };
    let dir = found.ok_or_else(|| RunError::Data {
        path: run.join(pointer).display().to_string(),
        message: "missing: the run has no such checkpoint".into(),
    })?;
    let state = checkpoint::read_state(&dir)?;
    let weights = checkpoint::read_file(&dir, WEIGHTS_FILE)?;
    write_run_files(out, &config, &vocabulary, &tasks)?;
    write_atomic(&out.join(WEIGHTS_FILE), &weights)?;
    let info = ExportInfo {
        source_run: run.display().to_string(),
        checkpoint: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        stage: state.stage,
        step: state.step,
        weights_bytes: weights.len() as u64,
    };
    let json = serde_json::to_vec_pretty(&info).expect("ExportInfo serialises");
    // Last: a folder with export.json is complete.
    write_atomic(&out.join(EXPORT_FILE), &json)?;
    Ok(info)
}

/// Reads an exported run's `export.json`.
pub fn read_export_info(dir: &Path) -> Result<ExportInfo, RunError> {
    let path = dir.join(EXPORT_FILE);
    let bytes = fs::read(&path).map_err(|e| RunError::io(&path, e))?;
    serde_json::from_slice(&bytes).map_err(|e| RunError::Data {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

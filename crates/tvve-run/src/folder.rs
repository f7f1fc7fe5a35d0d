//! The run folder's own files, which `tvve train` writes before the first checkpoint:
//! `config.toml` (the model config), `vocabulary.json` (the word vocabulary of the training
//! instructions) and `tasks.json` (task names; a task's index is its position).

use std::path::Path;

use tvve_model::ModelConfig;
use tvve_model::text::Vocabulary;

use crate::atomic::write_atomic;
use crate::error::RunError;

/// Writes the files that make `dir` a run folder [`crate::TrainedRun::load`] can read: the config,
/// the vocabulary and the task list (the checkpoints come from training).
pub fn write_run_files(
    dir: &Path,
    config: &ModelConfig,
    vocabulary: &Vocabulary,
    tasks: &[String],
) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|e| RunError::io(dir, e))?;
    let json = |v: serde_json::Result<String>| v.expect("plain data serialises").into_bytes();
    write_atomic(&dir.join("config.toml"), config.to_toml().as_bytes())?;
    write_atomic(
        &dir.join("vocabulary.json"),
        &json(serde_json::to_string_pretty(vocabulary)),
    )?;
    write_atomic(
        &dir.join("tasks.json"),
        &json(serde_json::to_string_pretty(tasks)),
    )
}

/// The config, vocabulary and task list of run folder `dir` (what [`write_run_files`] wrote),
/// checked against each other: the tasks are distinct, non-empty and no more than the config's
/// `num_tasks` (a task's index selects a row of the model's task embedding).
pub fn read_run_files(dir: &Path) -> Result<(ModelConfig, Vocabulary, Vec<String>), RunError> {
    let config_path = dir.join("config.toml");
    let config = ModelConfig::from_toml_file(&config_path)?;
    let vocabulary: Vocabulary = read_json(&dir.join("vocabulary.json"))?;
    let path = dir.join("tasks.json");
    let tasks: Vec<String> = read_json(&path)?;
    let bad = |message: String| RunError::Data {
        path: path.display().to_string(),
        message,
    };
    if tasks.is_empty() || tasks.len() > config.num_tasks {
        return Err(bad(format!(
            "{} tasks, but {} has room for 1..={} (num_tasks)",
            tasks.len(),
            config_path.display(),
            config.num_tasks
        )));
    }
    let mut seen = std::collections::BTreeSet::new();
    for (i, t) in tasks.iter().enumerate() {
        if t.trim().is_empty() || !seen.insert(t) {
            return Err(bad(format!("task {i} `{t}` is empty or repeated")));
        }
    }
    Ok((config, vocabulary, tasks))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, RunError> {
    let bytes = std::fs::read(path).map_err(|e| RunError::io(path, e))?;
    serde_json::from_slice(&bytes).map_err(|e| RunError::Data {
        path: path.display().to_string(),
        message: format!("not valid JSON for this file: {e}"),
    })
}

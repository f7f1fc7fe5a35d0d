//! Shared fixtures of the evaluation tests: a tiny run folder (seeded weights, one checkpoint)
//! labelled with simulator task names so the run can act in their episodes.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_model::text::Vocabulary;
use tvve_run::checkpoint::{TrainState, save};
use tvve_run::folder::write_run_files;

pub const TASKS: [&str; 2] = ["reach_target", "push_buttons"];

/// A fresh temporary folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-eval-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes a run folder of the tiny model with seeded, untrained weights and one checkpoint:
/// evaluation needs a loadable run that acts deterministically, not a good policy.
pub fn tiny_run(dir: &Path) {
    let config = ModelConfig::tiny();
    let instructions: Vec<String> = TASKS
        .iter()
        .map(|t| format!("{} red", t.replace('_', " ")))
        .collect();
    let vocabulary = Vocabulary::from_instructions(instructions.iter().map(String::as_str));
    let tasks: Vec<String> = TASKS.iter().map(|t| t.to_string()).collect();
    write_run_files(dir, &config, &vocabulary, &tasks).unwrap();
    let device = Device::flex();
    device.seed(3);
    let model = Tvve::new(&config, vocabulary.len(), &device);
    let state = TrainState {
        stage: 1,
        step: 2,
        seed: 3,
        total_steps: 2,
    };
    save(dir, &model, b"no optimizer state", &state).unwrap();
}

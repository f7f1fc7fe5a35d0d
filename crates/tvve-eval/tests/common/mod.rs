//! Shared fixtures of the evaluation tests: a tiny run folder trained for a few steps on
//! generated samples (the renderer's procedural tabletop; no third-party data), labelled with
//! simulator task names so the run can act in their episodes.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use tvve_data::{TargetAction, TrainingSample};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::dataset::Dataset;
use tvve_train::run::write_run_files;
use tvve_train::train::{TrainOptions, train_supervised};

pub const TASKS: [&str; 2] = ["reach_target", "push_buttons"];

/// A fresh temporary folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-eval-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Trains the tiny model for 2 steps into `dir` and writes the run files.
pub fn tiny_run(dir: &Path) {
    let config = ModelConfig::tiny();
    let samples = (0..4)
        .map(|i| TrainingSample {
            task: TASKS[i % 2].into(),
            variation: 0,
            instructions: vec![format!("{} red", TASKS[i % 2].replace('_', " "))],
            frame: 0,
            keyframe: 1,
            step: 0,
            cloud: tvve_render::scene::tabletop_cloud(i as u64, 32).unwrap(),
            proprio: [1.0, 0.04, 0.04],
            action: TargetAction {
                position: [0.1, 0.05 * i as f64, 0.9],
                quaternion: [0.0, 1.0, 0.0, 0.0],
                gripper_open: true,
                ignore_collisions: false,
            },
        })
        .collect();
    let data = Dataset::from_samples(samples).unwrap();
    write_run_files(dir, &config, &data.vocabulary, &data.tasks).unwrap();
    let device = Device::flex().autodiff();
    device.seed(3);
    let model = Tvve::new(&config, data.vocabulary.len(), &device);
    let options = TrainOptions {
        checkpoint_every: 2,
        ..TrainOptions::stage1(2, 2)
    };
    train_supervised(dir, &config, &data, model, &options, false, |_| {}).unwrap();
}

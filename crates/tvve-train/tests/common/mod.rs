//! Shared fixtures of the training tests: a model small enough for CI and six generated
//! samples of two tasks (the renderer's procedural tabletop; no third-party data).

#![allow(dead_code)]

use burn::tensor::Device;
use tvve_data::{TargetAction, TrainingSample};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::dataset::Dataset;

/// A model small enough for CI: 32^2 views, width 32, 2 layers.
pub fn tiny() -> ModelConfig {
    let c = ModelConfig::tiny();
    c.validate().unwrap();
    c
}

pub fn dataset() -> Dataset {
    let tasks = ["open_drawer", "pick_and_lift"];
    let samples = (0..6)
        .map(|i| TrainingSample {
            task: tasks[i % 2].into(),
            variation: 0,
            instructions: vec![format!("{} number {i}", tasks[i % 2].replace('_', " "))],
            frame: 0,
            keyframe: 1,
            step: 0,
            cloud: tvve_render::scene::tabletop_cloud(i as u64, 32).unwrap(),
            proprio: [1.0, 0.04, 0.04],
            action: TargetAction {
                position: [0.05 * i as f64, -0.1 + 0.05 * i as f64, 0.8],
                quaternion: [0.0, 1.0, 0.0, 0.0],
                gripper_open: i % 2 == 0,
                ignore_collisions: false,
            },
        })
        .collect();
    Dataset::from_samples(samples).unwrap()
}

/// burn's seed may be global to the backend, and tests run on parallel threads: seeding and
/// initialising under one lock keeps every fresh model identical.
static INIT: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub fn fresh(config: &ModelConfig, data: &Dataset) -> Tvve {
    let _guard = INIT.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex().autodiff();
    device.seed(42);
    Tvve::new(config, data.vocabulary.len(), &device)
}

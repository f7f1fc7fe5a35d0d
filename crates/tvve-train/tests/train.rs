//! Stage-1 training on generated samples: the loss falls, and an interrupted run resumed from
//! its checkpoint ends with exactly the weights of an uninterrupted one.

use burn::tensor::Device;
use tvve_data::{TargetAction, TrainingSample};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::checkpoint::parameter_values;
use tvve_train::dataset::Dataset;
use tvve_train::train::{TrainOptions, train_supervised};

/// A model small enough for CI: 32^2 views, width 32, 2 layers.
fn tiny() -> ModelConfig {
    let mut c = ModelConfig::small();
    c.name = "tiny".into();
    c.image_size = 32;
    c.search_grid = 32;
    c.patch_channels = 8;
    c.width = 32;
    c.depth = 2;
    c.heads = 2;
    c.feature_channels = 16;
    c.moe.experts = 4;
    c.moe.gates = 2;
    c.mvep.points = 64;
    c.mvep.hidden = 32;
    c.head.width = 16;
    c.head.layers = 1;
    c.head.heads = 2;
    c.text.embedding_dim = 16;
    c.validate().unwrap();
    c
}

fn dataset() -> Dataset {
    let tasks = ["open_drawer", "pick_and_lift"];
    let samples = (0..6)
        .map(|i| TrainingSample {
            task: tasks[i % 2].into(),
            variation: 0,
            instructions: vec![format!("{} number {i}", tasks[i % 2].replace('_', " "))],
            frame: 0,
            keyframe: 1,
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

fn fresh(config: &ModelConfig, data: &Dataset) -> Tvve {
    let _guard = INIT.lock().unwrap_or_else(|e| e.into_inner());
    let device = Device::flex().autodiff();
    device.seed(42);
    Tvve::new(config, data.vocabulary.len(), &device)
}

fn temp_run(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn options(steps: usize) -> TrainOptions {
    TrainOptions {
        lr_per_sample: 5e-4,
        checkpoint_every: 5,
        seed: 3,
        ..TrainOptions::stage1(steps, 4)
    }
}

#[test]
fn resume_continues_exactly() {
    let config = tiny();
    let data = dataset();
    let straight = temp_run("straight");
    let (a, _) = train_supervised(
        &straight,
        &config,
        &data,
        fresh(&config, &data),
        &options(20),
        false,
        |_| {},
    )
    .unwrap();
    let broken = temp_run("broken");
    let interrupted = TrainOptions {
        stop_at: Some(10),
        ..options(20)
    };
    train_supervised(
        &broken,
        &config,
        &data,
        fresh(&config, &data),
        &interrupted,
        false,
        |_| {},
    )
    .unwrap();
    // A new process would start from a fresh model; resume loads weights, optimizer and step.
    let (b, last) = train_supervised(
        &broken,
        &config,
        &data,
        fresh(&config, &data),
        &options(20),
        true,
        |_| {},
    )
    .unwrap();
    assert!(last.ends_with("stage1-step-00000020"), "{last:?}");
    assert!(
        parameter_values(&a) == parameter_values(&b),
        "resumed weights differ"
    );
    let lines = std::fs::read_to_string(broken.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 20);
    for d in [straight, broken] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_short_stage1_run_lowers_the_loss() {
    let config = tiny();
    let data = dataset();
    let run = temp_run("lower");
    let mut losses = Vec::new();
    let opts = TrainOptions {
        augment: false,
        ..options(40)
    };
    train_supervised(
        &run,
        &config,
        &data,
        fresh(&config, &data),
        &opts,
        false,
        |r| losses.push(r.loss),
    )
    .unwrap();
    let first: f64 = losses[..5].iter().sum::<f64>() / 5.0;
    let last: f64 = losses[losses.len() - 5..].iter().sum::<f64>() / 5.0;
    assert!(
        last < 0.9 * first,
        "loss {first:.3} -> {last:.3}: {losses:?}"
    );
    std::fs::remove_dir_all(run).unwrap();
}

#[test]
fn bad_data_folders_are_named() {
    let err = Dataset::load(std::path::Path::new("/definitely/not/here")).unwrap_err();
    assert!(err.to_string().contains("/definitely/not/here"), "{err}");
    let empty = temp_run("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let err = Dataset::load(&empty).unwrap_err().to_string();
    assert!(err.contains("no episodes"), "{err}");
    std::fs::remove_dir_all(empty).unwrap();
}

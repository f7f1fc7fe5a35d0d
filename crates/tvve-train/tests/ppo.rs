//! Stage 2: PPO changes MVEP and nothing else, and raises the reward on a toy objective where
//! the better views are known (diversity only: spread-out cameras score higher).

use burn::tensor::Device;
use tvve_data::{TargetAction, TrainingSample};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::checkpoint::parameter_values;
use tvve_train::dataset::Dataset;
use tvve_train::ppo::{PpoOptions, train_ppo};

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
    let dir = std::env::temp_dir().join(format!("tvve-ppo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn ppo_changes_only_mvep() {
    let config = tiny();
    let data = dataset();
    let model = fresh(&config, &data);
    let before = [
        parameter_values(&model.mvt1),
        parameter_values(&model.mvt2),
        parameter_values(&model.head),
        parameter_values(&model.words),
    ];
    let mvep_before = parameter_values(&model.mvep);
    let run = temp_run("only");
    let options = PpoOptions {
        lr_per_sample: 1e-3,
        buffer: 2,
        epochs: 1,
        augment: false,
        ..PpoOptions::official(2, 3)
    };
    let (model, last) = train_ppo(&run, &config, &data, model, &options, |_| {}).unwrap();
    let after = [
        parameter_values(&model.mvt1),
        parameter_values(&model.mvt2),
        parameter_values(&model.head),
        parameter_values(&model.words),
    ];
    for (i, (b, a)) in before.iter().zip(&after).enumerate() {
        assert!(b == a, "frozen part {i} changed");
    }
    assert!(
        parameter_values(&model.mvep) != mvep_before,
        "MVEP did not learn"
    );
    assert!(last.ends_with("stage2-step-00000002"), "{last:?}");
    std::fs::remove_dir_all(run).unwrap();
}

#[test]
fn ppo_raises_a_reward_whose_best_views_are_known() {
    let config = tiny();
    let data = dataset();
    let run = temp_run("toy");
    let options = PpoOptions {
        lr_per_sample: 2e-3,
        entropy_coef: 0.0,
        weights: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        augment: false,
        ..PpoOptions::official(80, 4)
    };
    let mut diversity = Vec::new();
    train_ppo(&run, &config, &data, fresh(&config, &data), &options, |r| {
        diversity.push(r.raw_means[5])
    })
    .unwrap();
    let first: f64 = diversity[..10].iter().sum::<f64>() / 10.0;
    let last: f64 = diversity[diversity.len() - 10..].iter().sum::<f64>() / 10.0;
    eprintln!("diversity {first:.3} -> {last:.3}: {diversity:?}");
    assert!(
        last > first + 0.15,
        "diversity {first:.3} -> {last:.3}: {diversity:?}"
    );
    std::fs::remove_dir_all(run).unwrap();
}

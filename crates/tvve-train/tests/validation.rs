//! Held-out validation and the data it runs on: a tiny-config overfit run whose validation
//! translation error falls below a stated bound with the default learning rate, the best
//! checkpoint kept beside the latest, the episode split, the disjointness check, and the
//! augmentation that keeps the target in the bounds while filling them.

mod common;

use std::path::PathBuf;
use std::sync::Arc;

use common::{dataset, fresh, tiny};
use tvve_data::{AUGMENTATION_MARGIN, EpisodeRef, TargetAction, TrainingSample};
use tvve_geom::{PointCloud, SceneBounds, World};
use tvve_run::checkpoint;
use tvve_train::dataset::{Dataset, split_episodes};
use tvve_train::train::{TrainOptions, Validation, train_supervised};
use tvve_train::validation::ValidationMetrics;

/// The bound the overfit run must reach: the median final-point error on its samples, in mm.
/// The tiny config renders 32^2 views of a 1 m cube (31 mm per stage-1 pixel, 8 mm per pixel
/// after the 4x zoom); an untrained model is off by ~200 mm.
const OVERFIT_FINAL_MM: f64 = 60.0;

fn temp_run(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-val-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn tiny_overfit_run_brings_the_validation_error_below_the_bound() {
    let config = tiny();
    let data = dataset();
    let run = temp_run("overfit");
    let (steps, every) = (400, 100);
    let options = TrainOptions {
        augment: false,
        checkpoint_every: 1000,
        seed: 1,
        validation: Some(Validation {
            samples: Arc::new(data.samples.clone()),
            every,
        }),
        // The default per-step learning rate: what `tvve train` without --lr uses.
        ..TrainOptions::stage1(steps, 4)
    };
    let mut seen: Vec<ValidationMetrics> = Vec::new();
    train_supervised(
        &run,
        &config,
        &data,
        fresh(&config, &data),
        &options,
        false,
        |r| seen.extend(r.validation.clone()),
    )
    .unwrap();
    let errors: Vec<f64> = seen.iter().map(|m| m.final_mm_median).collect();
    eprintln!("validation final-point median (mm): {errors:?}");
    assert_eq!(
        seen.len(),
        steps / every,
        "one validation every {every} steps"
    );
    let last = seen.last().unwrap();
    assert!(
        last.final_mm_median < OVERFIT_FINAL_MM,
        "final error {:.1} mm >= {OVERFIT_FINAL_MM} mm: {errors:?}",
        last.final_mm_median
    );
    assert!(last.gripper_accuracy >= 5.0 / 6.0, "{last:?}");
    // The best checkpoint is the best of the validations, and metrics.jsonl has every one.
    let best = checkpoint::best(&run).unwrap().expect("a best checkpoint");
    let kept = checkpoint::read_best_metrics(&run, 1).unwrap().unwrap();
    assert!(seen.iter().all(|m| !m.better_than(&kept)), "{kept:?}");
    assert!(best.ends_with("stage1-best"), "{best:?}");
    let lines = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert_eq!(
        lines.matches("\"kind\":\"validation\"").count(),
        steps / every
    );
    let plots = tvve_plot::plot_run(&run).unwrap();
    assert!(plots.contains(&run.join("validation.svg")), "{plots:?}");
    std::fs::remove_dir_all(run).unwrap();
}

fn episode(task: &str, index: usize) -> EpisodeRef {
    EpisodeRef {
        task: task.into(),
        variation: None,
        index,
        dir: PathBuf::from(format!("{task}/all_variations/episodes/episode{index}")),
    }
}

#[test]
fn split_holds_out_whole_episodes_per_task() {
    let mut episodes: Vec<EpisodeRef> = (0..20).map(|i| episode("open_drawer", i)).collect();
    episodes.extend((0..4).map(|i| episode("reach_target", i)));
    episodes.extend((0..5).map(|i| episode("push_buttons", i)));
    let (train, val) = split_episodes(&episodes, 0.1);
    let count = |v: &[EpisodeRef], t: &str| v.iter().filter(|e| e.task == t).count();
    assert_eq!(
        (count(&val, "open_drawer"), count(&val, "reach_target")),
        (2, 0)
    );
    assert_eq!(count(&val, "push_buttons"), 1, "at least one of 5 or more");
    assert_eq!(train.len() + val.len(), episodes.len());
    // Held out: the last episodes in order, never also in training.
    assert!(val.iter().all(|v| !train.contains(v)));
    assert!(
        val.iter()
            .filter(|e| e.task == "open_drawer")
            .all(|e| e.index >= 18)
    );
    let (all, none) = split_episodes(&episodes, 0.0);
    assert_eq!((all.len(), none.len()), (episodes.len(), 0));
}

#[test]
fn a_validation_scene_seen_in_training_is_refused() {
    let data = dataset();
    let same: Vec<TrainingSample> = data.samples[..2].to_vec();
    let err = data.check_disjoint(&same).unwrap_err().to_string();
    assert!(err.contains("same scene"), "{err}");
    let mut other = data.samples[0].clone();
    other.cloud = tvve_render::scene::tabletop_cloud(999, 32).unwrap();
    data.check_disjoint(&[other]).unwrap();
}

/// A cloud on a 4 cm grid over the bounds plus the margin (what a sample keeps).
fn dense_cloud(bounds: &SceneBounds) -> PointCloud<World> {
    let b = bounds.expanded(AUGMENTATION_MARGIN);
    let (lo, hi) = (b.min(), b.max());
    let mut xyz = Vec::new();
    let step = 0.04;
    let n = |i: usize| ((hi[i] - lo[i]) / step) as usize;
    for i in 0..=n(0) {
        for j in 0..=n(1) {
            for k in 0..=n(2) / 8 {
                xyz.push([
                    (lo[0] + i as f64 * step) as f32,
                    (lo[1] + j as f64 * step) as f32,
                    (bounds.min()[2] + 0.05 + k as f64 * 2.0 * step) as f32,
                ]);
            }
        }
    }
    let rgb = vec![[0.5; 3]; xyz.len()];
    PointCloud::new(xyz, rgb).unwrap()
}

/// Share of the 5 x 5 cells of the bounds' xy square holding at least one point.
fn filled_cells(cloud: &PointCloud<World>, bounds: &SceneBounds) -> f64 {
    let (lo, e) = (bounds.min(), bounds.extent());
    let mut hit = [[false; 5]; 5];
    for p in cloud.xyz() {
        let p = p.map(f64::from);
        if !bounds.contains(p) {
            continue;
        }
        let c = |i: usize| (((p[i] - lo[i]) / e[i] * 5.0) as usize).min(4);
        hit[c(0)][c(1)] = true;
    }
    hit.iter().flatten().filter(|&&h| h).count() as f64 / 25.0
}

#[test]
fn augmentation_keeps_the_target_inside_and_fills_the_bounds() {
    let bounds = SceneBounds::RLBENCH;
    let config = tiny();
    let sample = |cloud: PointCloud<World>| TrainingSample {
        task: "open_drawer".into(),
        variation: 0,
        instructions: vec!["open the drawer".into()],
        cloud,
        proprio: [1.0, 0.04, 0.04],
        // Near a corner, where a rotation about it swings the far side of the scene most.
        action: TargetAction {
            position: [0.62, -0.42, 0.8],
            quaternion: [0.0, 1.0, 0.0, 0.0],
            gripper_open: true,
            ignore_collisions: false,
        },
        ..TrainingSample::default()
    };
    let with_margin = Dataset::from_samples(vec![sample(dense_cloud(&bounds))]).unwrap();
    let mut cropped_cloud = dense_cloud(&bounds);
    cropped_cloud.crop(&bounds).unwrap();
    let cropped_first = Dataset::from_samples(vec![sample(cropped_cloud)]).unwrap();
    let (mut worst_margin, mut worst_cropped) = (1.0f64, 1.0f64);
    for seed in 0..40 {
        let (obs, target) = with_margin
            .example(0, &config, &bounds, true, seed)
            .unwrap();
        assert!(
            bounds.contains(target.position.xyz),
            "seed {seed}: {target:?}"
        );
        worst_margin = worst_margin.min(filled_cells(&obs.cloud, &bounds));
        let (obs, _) = cropped_first
            .example(0, &config, &bounds, true, seed)
            .unwrap();
        worst_cropped = worst_cropped.min(filled_cells(&obs.cloud, &bounds));
    }
    // Cropping before augmenting (the old order) leaves empty wedges at the edges; keeping the
    // margin fills every cell of the bounds whatever the draw.
    assert!(
        worst_cropped < 0.9,
        "cropped first still filled {worst_cropped}"
    );
    assert!(
        worst_margin >= 0.95,
        "with the margin only {worst_margin} filled"
    );
}

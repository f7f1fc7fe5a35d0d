//! Stage-1 training on generated samples: the loss falls, and an interrupted run resumed from
//! its checkpoint ends with exactly the weights of an uninterrupted one, whether or not older
//! checkpoints were deleted on the way.

mod common;

use common::{dataset, fresh, tiny};
use tvve_run::checkpoint::parameter_values;
use tvve_train::dataset::Dataset;
use tvve_train::train::{TrainOptions, train_supervised};

fn temp_run(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tvve-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn options(steps: usize) -> TrainOptions {
    TrainOptions {
        lr: 2e-3,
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
    let keep_all = TrainOptions {
        keep_checkpoints: 0,
        ..options(20)
    };
    let (a, _) = train_supervised(
        &straight,
        &config,
        &data,
        fresh(&config, &data),
        &keep_all,
        false,
        |_| {},
    )
    .unwrap();
    let broken = temp_run("broken");
    let keep_one = TrainOptions {
        keep_checkpoints: 1,
        ..options(20)
    };
    let interrupted = TrainOptions {
        stop_at: Some(10),
        ..keep_one.clone()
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
        &keep_one,
        true,
        |_| {},
    )
    .unwrap();
    assert!(last.ends_with("stage1-step-00000020"), "{last:?}");
    assert!(
        parameter_values(&a) == parameter_values(&b),
        "resumed weights differ"
    );
    let steps_kept = |run: &std::path::Path| {
        let mut names: Vec<String> = std::fs::read_dir(run.join("checkpoints"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains("-step-"))
            .collect();
        names.sort();
        names
    };
    assert_eq!(
        steps_kept(&straight),
        [5, 10, 15, 20].map(|s| format!("stage1-step-{s:08}"))
    );
    assert_eq!(steps_kept(&broken), ["stage1-step-00000020"]);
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
    // 40 steps lowered the loss by 9.5 % for one random initialisation and 12 % for another:
    // too close to the bound. 80 steps: 28.06 -> 23.14 (-18 %).
    let opts = TrainOptions {
        augment: false,
        ..options(80)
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
    eprintln!("loss {first:.3} -> {last:.3}");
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

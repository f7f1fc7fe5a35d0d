//! Stage 2: PPO changes MVEP and nothing else, and raises the reward on a toy objective where
//! the better views are known (diversity only: spread-out cameras score higher).

mod common;

use common::{dataset, fresh, tiny};
use tvve_run::checkpoint::parameter_values;
use tvve_train::ppo::{PpoOptions, train_ppo};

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
        lr: 3e-3,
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
        // 8e-3 climbs as fast but, from MVEP's spread-out initial views, collapses after
        // converging (round ~73: 1.50 -> 1.04); 4e-3 climbs 1.16 -> 1.50 and stays.
        lr: 4e-3,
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

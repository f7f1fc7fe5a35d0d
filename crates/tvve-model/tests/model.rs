//! Whole-model tests: shapes for both presets, gradient flow to every parameter, inference.

mod common;

use burn::tensor::Device;
use common::*;
use tvve_model::mvep::ppo_loss;
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};
use tvve_model::{HeadKind, ModelConfig};

fn learned_sampled(seed: u64) -> StepOptions {
    StepOptions {
        views: ViewSource::Learned,
        sample_views: true,
        ..StepOptions::training(seed, bounds())
    }
}

/// Every parameter receives a non-zero gradient from one backward pass of the supervised loss
/// plus MVEP's PPO loss. This is the test that catches a discarded TaskMoE output.
fn assert_every_parameter_learns(config: &ModelConfig) {
    let device = autodiff_device(7);
    let model = Tvve::new(config, vocabulary().len(), &device);
    let (obs, targets) = samples(config, 6);
    let out = model
        .losses(config, &obs, &targets, &learned_sampled(1))
        .unwrap();
    let policy = out.policy.clone().expect("learned views run MVEP");
    let logp = policy.log_prob(&out.view_samples);
    let b = obs.len();
    let advantage =
        burn::tensor::Tensor::<1>::from_floats([1.0, -0.5, 0.25, 0.5, -1.0, 0.1], &device);
    let returns = burn::tensor::Tensor::<1>::from_floats([0.3, 0.1, -0.2, 0.0, 0.2, -0.1], &device);
    let ppo = ppo_loss(
        logp.clone(),
        logp.detach().sub_scalar(0.1),
        advantage,
        policy.value.clone(),
        returns,
        policy.entropy(),
        0.2,
        0.5,
        0.01,
    );
    assert_eq!(policy.value.dims(), [b]);
    let grads = (out.losses.total() + ppo).backward();
    let (total, missing) = parameters_without_gradient(&model, &grads);
    assert!(total > 50, "only {total} parameters visited");
    // Sparse top-k routing: an expert no token reached in this batch has no gradient by design.
    // Every other parameter (gate heads, task-gate matrix, expert heads, FiLM, cross-attention,
    // the rest of the model) must have one, and so must every expert that processed a token.
    let unexplained: Vec<&String> = missing
        .iter()
        .filter(|name| match expert_of(name) {
            Some((stage, e)) => expert_slots(&out.routing[stage], e) > 0,
            None => true,
        })
        .collect();
    assert!(
        unexplained.is_empty(),
        "no gradient for {unexplained:?} ({} of {total} without gradient in all)",
        missing.len()
    );
    let idle = missing.iter().filter(|n| expert_of(n).is_some()).count() / 4;
    let experts = 2 * config.moe.experts;
    assert!(
        idle * 4 <= experts,
        "{idle} of {experts} experts idle: routing collapsed"
    );
}

/// `mvt{1,2}.moe.0.experts.E.*` -> (stage index, E).
fn expert_of(name: &str) -> Option<(usize, usize)> {
    let parts: Vec<&str> = name.split('.').collect();
    match parts.as_slice() {
        [mvt, "moe", _, "experts", e, ..] => {
            let stage = if *mvt == "mvt1" { 0 } else { 1 };
            Some((stage, e.parse().ok()?))
        }
        _ => None,
    }
}

fn expert_slots(stats: &tvve_model::taskmoe::RoutingStats, e: usize) -> u64 {
    (0..stats.tasks)
        .map(|t| stats.expert_counts[t * stats.experts + e])
        .sum()
}

#[test]
fn every_parameter_of_the_small_model_receives_a_gradient() {
    assert_every_parameter_learns(&ModelConfig::small());
}

#[test]
fn every_parameter_of_the_rvt2_head_variant_receives_a_gradient() {
    let mut config = ModelConfig::small();
    config.head.kind = HeadKind::Rvt2;
    assert_every_parameter_learns(&config);
}

#[test]
fn small_model_shapes_and_finite_losses() {
    let config = ModelConfig::small();
    let device = Device::flex();
    let model = Tvve::new(&config, vocabulary().len(), &device);
    let (obs, targets) = samples(&config, 2);
    for views in [ViewSource::Fixed, ViewSource::Random, ViewSource::Learned] {
        let options = StepOptions {
            views,
            ..StepOptions::training(3, bounds())
        };
        let out = model.losses(&config, &obs, &targets, &options).unwrap();
        let s = config.image_size;
        assert_eq!(out.fine_heatmaps.dims(), [2, config.mvep.views, s, s]);
        assert_eq!(out.losses.coarse.dims(), [2]);
        for (name, v) in out.losses.means() {
            assert!(v.is_finite(), "{views:?} {name} = {v}");
        }
        // Untrained heatmaps are near uniform: cross-entropy close to ln(H W).
        let coarse = out.losses.means()[0].1;
        assert!(
            (coarse - ((s * s) as f64).ln()).abs() < 1.5,
            "coarse {coarse}"
        );
        assert_eq!(out.view_params.len(), 2 * config.mvep.views);
        assert!(out.routing[0].tokens > 0 && out.routing[1].tokens > 0);
    }
}

#[test]
fn paper_model_shapes() {
    let config = ModelConfig::paper();
    let device = Device::flex();
    let model = Tvve::new(&config, vocabulary().len(), &device);
    let (obs, targets) = samples(&config, 1);
    let out = model
        .losses(&config, &obs, &targets, &StepOptions::training(0, bounds()))
        .unwrap();
    assert_eq!(out.fine_heatmaps.dims(), [1, 3, 224, 224]);
    let action = model
        .act(&config, &obs[0], &StepOptions::inference(bounds()))
        .unwrap();
    assert_eq!(action.cameras.len(), 3);
}

#[test]
fn inference_returns_a_valid_action_inside_the_bounds_and_is_deterministic() {
    let config = ModelConfig::small();
    let device = Device::flex();
    device.seed(11);
    let model = Tvve::new(&config, vocabulary().len(), &device);
    let (obs, _) = samples(&config, 1);
    let options = StepOptions::inference(bounds());
    let a = model.act(&config, &obs[0], &options).unwrap();
    let b = model.act(&config, &obs[0], &options).unwrap();
    assert_eq!(a.to_vector(), b.to_vector());
    let v = a.to_vector();
    let q = (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]).sqrt();
    assert!((q - 1.0).abs() < 1e-9);
    assert!(bounds().contains(a.stage1_point), "{:?}", a.stage1_point);
    // Stage 2 lies within the zoomed cube around stage 1: at most sqrt(3) / (zoom * cube scale).
    let d: f64 = (0..3)
        .map(|i| (a.position[i] - a.stage1_point[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d <= 3f64.sqrt() * 0.5 / config.zoom + 1e-6, "{d}");
    for p in a.view_params.iter().flatten() {
        assert!((config.mvep.r_min..=config.mvep.r_max).contains(&p.r));
    }
}

#[test]
fn bad_inputs_are_named() {
    let config = ModelConfig::small();
    let device = Device::flex();
    let model = Tvve::new(&config, vocabulary().len(), &device);
    let (mut obs, targets) = samples(&config, 1);
    obs[0].task = 99;
    let err = model
        .losses(&config, &obs, &targets, &StepOptions::training(0, bounds()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("task") && err.contains("99"), "{err}");
    let (mut obs, _) = samples(&config, 1);
    obs[0].proprio.pop();
    let err = model
        .act(&config, &obs[0], &StepOptions::inference(bounds()))
        .unwrap_err()
        .to_string();
    assert!(err.contains("proprio"), "{err}");
}

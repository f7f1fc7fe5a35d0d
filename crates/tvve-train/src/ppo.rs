//! Stage 2: PPO on MVEP alone in the pseudo-environment (paper Stage 2, Appendix B). Each
//! round draws a batch, lets the frozen stage-1 "shadow" score it with the fixed views (the
//! reference losses) and the current model with views sampled from MVEP, turns the loss gaps,
//! the heatmap confidence and the view diversity into one normalised, clipped reward per sample
//! (one-step episodes: advantage = r - V, normalised per batch), keeps the last `buffer` batches
//! and runs `epochs` passes of clipped-ratio PPO over them. Every parameter outside MVEP is
//! frozen (`no_grad`) and its gradient never formed.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::{GradientsParams, LambConfig};
use burn::tensor::{Tensor, TensorData};
use serde_json::json;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::losses::heatmap_entropy;
use tvve_model::mvep::{VIEW_PARAMS, ppo_loss};
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};

use crate::TrainError;
use crate::dataset::{Dataset, mix};
use crate::metrics::MetricsWriter;
use crate::rewards::{COMPONENTS, OFFICIAL_WEIGHTS, RewardModel, diversity};
use tvve_run::checkpoint::{self, TrainState};

/// Settings of stage 2.
#[derive(Debug, Clone)]
pub struct PpoOptions {
    /// Collection rounds (one batch each, then an update over the buffer).
    pub rounds: usize,
    /// Samples per round.
    pub batch: usize,
    /// Learning rate per optimizer step (the official pure PPO's 2e-6 per sample x 192).
    pub lr: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Batches kept for updates (official 5).
    pub buffer: usize,
    /// Passes over the buffer per round (official 3).
    pub epochs: usize,
    /// Ratio clip (0.2).
    pub clip: f64,
    /// Value-loss weight (0.5).
    pub value_coef: f64,
    /// Entropy bonus (0.01; the official code hard-codes 0.03).
    pub entropy_coef: f64,
    /// Gradient-norm clip (1.0).
    pub max_grad_norm: f32,
    /// Reward component weights (official fixed 1.0 x4, 0.5, 0.3).
    pub weights: [f64; 6],
    /// SE(3) + rgb augmentation of the batches.
    pub augment: bool,
    /// Scene bounds.
    pub bounds: SceneBounds,
    /// Checkpoint every this many rounds (and at the end).
    pub checkpoint_every: usize,
    /// Stage-2 checkpoints kept on disk, the newest ones (0 keeps all).
    pub keep_checkpoints: usize,
}

impl PpoOptions {
    /// The official settings for `rounds` rounds of `batch`.
    pub fn official(rounds: usize, batch: usize) -> Self {
        PpoOptions {
            rounds,
            batch,
            lr: crate::schedule::PPO_LR,
            seed: 0,
            buffer: 5,
            epochs: 3,
            clip: 0.2,
            value_coef: 0.5,
            entropy_coef: 0.01,
            max_grad_norm: 1.0,
            weights: OFFICIAL_WEIGHTS,
            augment: true,
            bounds: SceneBounds::RLBENCH,
            checkpoint_every: 100,
            keep_checkpoints: checkpoint::DEFAULT_KEEP,
        }
    }
}

/// One round's summary.
#[derive(Debug, Clone)]
pub struct RoundReport {
    /// Rounds done.
    pub done: usize,
    /// Rounds of the run.
    pub total: usize,
    /// Mean raw value of each reward component.
    pub raw_means: [f64; 6],
    /// Mean combined (normalised, weighted, clipped) reward.
    pub reward: f64,
    /// Last PPO loss.
    pub loss: f64,
}

struct Transition {
    points: Tensor<3>,
    samples: Vec<[f32; VIEW_PARAMS]>,
    old_log_prob: Vec<f32>,
    old_value: Vec<f32>,
    reward: Vec<f64>,
}

/// Runs stage 2 on `model` (autodiff device, stage-1 weights). Returns the model and the last
/// checkpoint.
pub fn train_ppo(
    run: &Path,
    config: &ModelConfig,
    data: &Dataset,
    mut model: Tvve,
    options: &PpoOptions,
    mut on_round: impl FnMut(&RoundReport),
) -> Result<(Tvve, PathBuf), TrainError> {
    data.check(config)?;
    if options.rounds == 0 || options.batch == 0 || options.buffer == 0 {
        return Err(TrainError::Option {
            option: "--steps/--batch/buffer".into(),
            message: "must be > 0".into(),
        });
    }
    std::fs::create_dir_all(run).map_err(|e| TrainError::io(run, e))?;
    let shadow = model.valid();
    model.mvt1 = model.mvt1.no_grad();
    model.mvt2 = model.mvt2.no_grad();
    model.head = model.head.no_grad();
    model.words = model.words.map(|w| w.no_grad());
    let mut optim = LambConfig::new()
        .with_weight_decay(1e-4)
        .with_grad_clipping(Some(
            burn::optim::grad_clipping::GradientClippingConfig::Norm(options.max_grad_norm),
        ))
        .init();
    let lr = options.lr;
    let mut rewards = RewardModel {
        weights: options.weights,
        ..RewardModel::default()
    };
    let mut buffer: VecDeque<Transition> = VecDeque::new();
    let mut metrics = MetricsWriter::append(&run.join("metrics.jsonl"))?;
    let mut last = None;
    let k = config.mvep.views;
    for round in 0..options.rounds {
        let (obs, targets) = data.batch(
            config,
            &options.bounds,
            options.batch,
            options.augment,
            mix(options.seed, 2, 0),
            round,
        )?;
        let seed = mix(options.seed, round as u64, u64::MAX - 2);
        let fixed = StepOptions {
            views: ViewSource::Fixed,
            sample_views: false,
            zoom_noise: true,
            seed,
            bounds: options.bounds,
            teacher_noise: false,
        };
        let reference = shadow.losses(config, &obs, &targets, &fixed)?;
        let sampled = StepOptions {
            views: ViewSource::Learned,
            sample_views: true,
            ..fixed
        };
        let current = model.losses(config, &obs, &targets, &sampled)?;
        let host = |t: Tensor<1>| -> Vec<f64> {
            t.try_into_vec_as::<f32>()
                .expect("losses read back")
                .into_iter()
                .map(f64::from)
                .collect()
        };
        let gap = |r: Tensor<1>, c: Tensor<1>| -> Vec<f64> {
            host(r).iter().zip(host(c)).map(|(a, b)| a - b).collect()
        };
        let (rl, cl) = (&reference.losses, &current.losses);
        let views: Vec<_> = current
            .view_params
            .iter()
            .map(|v| v.expect("learned views"))
            .collect();
        let raw = vec![
            gap(rl.fine.clone(), cl.fine.clone()),
            gap(rl.rotation.clone(), cl.rotation.clone()),
            gap(rl.gripper.clone(), cl.gripper.clone()),
            gap(rl.collision.clone(), cl.collision.clone()),
            host(heatmap_entropy(current.fine_heatmaps.clone()))
                .into_iter()
                .map(|h| -h)
                .collect(),
            views.chunks(k).map(diversity).collect(),
        ];
        let batch_rewards = rewards.rewards(raw);
        let policy = current.policy.clone().expect("learned views run MVEP");
        buffer.push_back(Transition {
            points: current
                .mvep_input
                .clone()
                .expect("learned views keep MVEP's input"),
            old_log_prob: policy
                .log_prob(&current.view_samples)
                .try_into_vec_as::<f32>()
                .expect("log-prob reads back"),
            old_value: policy
                .value
                .clone()
                .try_into_vec_as::<f32>()
                .expect("value reads back"),
            samples: current.view_samples.clone(),
            reward: batch_rewards.total.clone(),
        });
        while buffer.len() > options.buffer {
            buffer.pop_front();
        }

        let mut loss_value = 0.0;
        for _ in 0..options.epochs {
            for tr in &buffer {
                let device = tr.points.device();
                let b = tr.reward.len();
                let out = model.mvep.forward(tr.points.clone());
                let advantage = normalised_advantage(&tr.reward, &tr.old_value);
                let vec1 = |v: Vec<f32>| Tensor::<1>::from_data(TensorData::new(v, [b]), &device);
                let loss = ppo_loss(
                    out.log_prob(&tr.samples),
                    vec1(tr.old_log_prob.clone()),
                    vec1(advantage),
                    out.value.clone(),
                    vec1(tr.reward.iter().map(|&r| r as f32).collect()),
                    out.entropy(),
                    options.clip,
                    options.value_coef,
                    options.entropy_coef,
                );
                loss_value = loss.clone().into_scalar::<f32>() as f64;
                if !loss_value.is_finite() {
                    return Err(TrainError::NonFinite {
                        stage: 2,
                        step: round,
                        component: "ppo".into(),
                        value: loss_value,
                    });
                }
                let mut grads = loss.backward();
                let grads = GradientsParams::from_module(&mut grads, &model.mvep);
                model = optim.step(lr, model, grads);
            }
        }

        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let raw_means: [f64; 6] = std::array::from_fn(|c| mean(&batch_rewards.raw[c]));
        let reward = mean(&batch_rewards.total);
        let mut record = json!({
            "stage": 2,
            "step": round,
            "lr": lr,
            "reward": reward,
            "ppo_loss": loss_value,
            "weights": options.weights,
            "views": camera_stats(&views),
        });
        for (c, name) in COMPONENTS.iter().enumerate() {
            record[format!("reward_{name}")] = json!(raw_means[c]);
            record[format!("reward_{name}_normalised")] = json!(mean(&batch_rewards.normalised[c]));
        }
        metrics.write(&record)?;
        on_round(&RoundReport {
            done: round + 1,
            total: options.rounds,
            raw_means,
            reward,
            loss: loss_value,
        });
        let done = round + 1;
        if done % options.checkpoint_every.max(1) == 0 || done == options.rounds {
            let bytes = optim
                .into_bytes()
                .map_err(|e| TrainError::Checkpoint(format!("optimizer state: {e}")))?;
            let state = TrainState {
                stage: 2,
                step: done,
                seed: options.seed,
                total_steps: options.rounds,
            };
            last = Some(checkpoint::save(run, &model, &bytes[..], &state)?);
            checkpoint::prune(run, 2, options.keep_checkpoints)?;
        }
    }
    Ok((model, last.expect("at least one round ran")))
}

/// `r - V`, normalised to zero mean and unit standard deviation over the batch.
fn normalised_advantage(reward: &[f64], value: &[f32]) -> Vec<f32> {
    let a: Vec<f64> = reward
        .iter()
        .zip(value)
        .map(|(r, v)| r - *v as f64)
        .collect();
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let sd = (a.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
    a.iter()
        .map(|x| ((x - mean) / (sd + 1e-8)) as f32)
        .collect()
}

/// Mean and standard deviation of each camera parameter over a batch of views.
fn camera_stats(views: &[tvve_geom::LookAtParams]) -> serde_json::Value {
    let n = views.len().max(1) as f64;
    let mut out = serde_json::Map::new();
    let names = ["theta", "phi", "r", "theta_up", "phi_up"];
    for (i, name) in names.into_iter().enumerate() {
        let f = |v: &tvve_geom::LookAtParams| [v.theta, v.phi, v.r, v.theta_up, v.phi_up][i];
        let mean = views.iter().map(f).sum::<f64>() / n;
        let sd = (views.iter().map(|v| (f(v) - mean).powi(2)).sum::<f64>() / n).sqrt();
        out.insert(name.into(), json!({"mean": mean, "std": sd}));
    }
    serde_json::Value::Object(out)
}

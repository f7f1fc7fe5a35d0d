//! The supervised stages: stage 1 (fixed views, everything but MVEP learns) and stage 3 (MVEP's
//! deterministic views, MVEP frozen), with LAMB (weight decay 1e-4), warm-up + cosine, zoom
//! noise, augmentation and teacher-forcing noise, held-out validation every N steps (the best
//! checkpoint kept beside the latest), checkpoints every N steps and at the end, exact resume.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{GradientsParams, LambConfig};
use serde_json::json;
use tvve_data::TrainingSample;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};

use crate::TrainError;
use crate::checkpoint::{self, TrainState};
use crate::dataset::{Dataset, mix};
use crate::metrics::{MetricsWriter, routing_json};
use crate::schedule::{LrSchedule, STAGE1_LR, STAGE3_LR};
use crate::validation::{ValidationMetrics, validate};

/// Which supervised stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Fixed views (paper stage 1).
    FixedViews,
    /// Learned deterministic views, MVEP frozen (paper stage 3).
    FineTune,
}

impl Stage {
    /// 1 or 3.
    pub fn number(self) -> u8 {
        match self {
            Stage::FixedViews => 1,
            Stage::FineTune => 3,
        }
    }
}

/// Settings of a supervised run.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// The stage.
    pub stage: Stage,
    /// Steps of this stage.
    pub steps: usize,
    /// Samples per step.
    pub batch: usize,
    /// Peak learning rate per optimizer step, whatever the batch (see [`crate::schedule`]).
    pub lr: f64,
    /// LAMB weight decay (1e-4).
    pub weight_decay: f64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Checkpoint every this many steps (and at the end).
    pub checkpoint_every: usize,
    /// SE(3) + rgb augmentation.
    pub augment: bool,
    /// Scene bounds.
    pub bounds: SceneBounds,
    /// Stop after this many steps as if interrupted (the schedule still spans `steps`); for
    /// time-boxed runs and the resume test.
    pub stop_at: Option<usize>,
    /// Held-out validation, if any.
    pub validation: Option<Validation>,
}

/// Held-out samples and how often to evaluate them.
#[derive(Debug, Clone)]
pub struct Validation {
    /// Samples from episodes no training sample comes from.
    pub samples: Arc<Vec<TrainingSample>>,
    /// Evaluate every this many steps (and at the end of the run).
    pub every: usize,
}

impl TrainOptions {
    /// Stage-1 defaults for `steps` steps of batch `batch`.
    pub fn stage1(steps: usize, batch: usize) -> Self {
        TrainOptions {
            stage: Stage::FixedViews,
            steps,
            batch,
            lr: STAGE1_LR,
            weight_decay: 1e-4,
            seed: 0,
            checkpoint_every: 500,
            augment: true,
            bounds: SceneBounds::RLBENCH,
            stop_at: None,
            validation: None,
        }
    }

    /// Stage-3 defaults for `steps` steps of batch `batch`.
    pub fn stage3(steps: usize, batch: usize) -> Self {
        TrainOptions {
            stage: Stage::FineTune,
            lr: STAGE3_LR,
            ..Self::stage1(steps, batch)
        }
    }

    fn views(&self) -> ViewSource {
        match self.stage {
            Stage::FixedViews => ViewSource::Fixed,
            Stage::FineTune => ViewSource::Learned,
        }
    }
}

/// One step's summary, for progress display.
#[derive(Debug, Clone)]
pub struct StepReport {
    /// Step just done (1-based count).
    pub done: usize,
    /// Steps of the run.
    pub total: usize,
    /// Total loss.
    pub loss: f64,
    /// Loss components by name.
    pub components: Vec<(&'static str, f64)>,
    /// Learning rate used.
    pub lr: f64,
    /// The validation done after this step, if any.
    pub validation: Option<ValidationMetrics>,
    /// Where the step's time went.
    pub timing: StepTiming,
}

/// Seconds of one training step by part (the profile of `tvve bench train --profile`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTiming {
    /// Host batch assembly: augmentation, cropping, language features.
    pub data: f64,
    /// The forward pass with its host rendering and the losses.
    pub forward: f64,
    /// Backpropagation.
    pub backward: f64,
    /// The LAMB step.
    pub optimizer: f64,
}

/// Runs (or resumes) a supervised stage on `model` (created on an autodiff device), writing
/// checkpoints and metrics under `run`. Returns the trained model and the last checkpoint.
/// The steps run on rayon's pool ([`tvve_model::fused::on_compute_pool`]).
pub fn train_supervised(
    run: &Path,
    config: &ModelConfig,
    data: &Dataset,
    model: Tvve,
    options: &TrainOptions,
    resume: bool,
    on_step: impl FnMut(&StepReport) + Send,
) -> Result<(Tvve, PathBuf), TrainError> {
    tvve_model::fused::on_compute_pool(|| {
        train_on_pool(run, config, data, model, options, resume, on_step)
    })
}

fn train_on_pool(
    run: &Path,
    config: &ModelConfig,
    data: &Dataset,
    mut model: Tvve,
    options: &TrainOptions,
    resume: bool,
    mut on_step: impl FnMut(&StepReport),
) -> Result<(Tvve, PathBuf), TrainError> {
    data.check(config)?;
    if options.steps == 0 || options.batch == 0 {
        return Err(TrainError::Option {
            option: "--steps/--batch".into(),
            message: "must be > 0".into(),
        });
    }
    std::fs::create_dir_all(run).map_err(|e| TrainError::io(run, e))?;
    let stage = options.stage.number();
    if stage == 3 {
        model.mvep = model.mvep.no_grad();
    }
    let mut optim = LambConfig::new()
        .with_weight_decay(options.weight_decay as f32)
        .init();
    let mut start = 0;
    let resume_from = if resume {
        checkpoint::latest(run)?
    } else {
        None
    };
    if let Some(dir) = resume_from {
        let state = checkpoint::read_state(&dir)?;
        if state.stage == stage {
            model = checkpoint::load_weights(model, &dir)?;
            let path = dir.join("optimizer.burnpack");
            optim = optim
                .from_bytes(burn::tensor::Bytes::from_bytes_vec(checkpoint::read_file(
                    &dir,
                    "optimizer.burnpack",
                )?))
                .map_err(|e| TrainError::Checkpoint(format!("{}: {e}", path.display())))?;
            start = state.step;
        }
    }
    let schedule = LrSchedule::new(options.lr, options.steps);
    let mut best = if resume {
        checkpoint::read_best_metrics(run, stage)?
    } else {
        None
    };
    let mut metrics = MetricsWriter::append(&run.join("metrics.jsonl"))?;
    let mut last = None;
    let end = options.stop_at.unwrap_or(options.steps).min(options.steps);
    for step in start..end {
        let t = Instant::now();
        let (obs, targets) = data.batch(
            config,
            &options.bounds,
            options.batch,
            options.augment,
            options.seed,
            step,
        )?;
        let data_s = t.elapsed().as_secs_f64();
        let step_options = StepOptions {
            views: options.views(),
            sample_views: false,
            zoom_noise: true,
            seed: mix(options.seed, step as u64, u64::MAX),
            bounds: options.bounds,
            teacher_noise: true,
        };
        let out = model.losses(config, &obs, &targets, &step_options)?;
        let components = out.losses.means();
        let total = out.losses.total();
        let loss = total.clone().into_scalar::<f32>() as f64;
        for &(name, value) in components.iter().chain([("total", loss)].iter()) {
            if !value.is_finite() {
                return Err(TrainError::NonFinite {
                    stage,
                    step,
                    component: name.into(),
                    value,
                });
            }
        }
        let forward_s = t.elapsed().as_secs_f64() - data_s;
        let lr = schedule.at(step);
        let grads = GradientsParams::from_grads(total.backward(), &model);
        let backward_s = t.elapsed().as_secs_f64() - data_s - forward_s;
        model = optim.step(lr, model, grads);
        let timing = StepTiming {
            data: data_s,
            forward: forward_s,
            backward: backward_s,
            optimizer: t.elapsed().as_secs_f64() - data_s - forward_s - backward_s,
        };
        let mut record = json!({
            "stage": stage,
            "step": step,
            "lr": lr,
            "loss": loss,
            "heatmap_floor": out.losses.heatmap_floor.clone().mean().into_scalar::<f32>(),
            "seconds": t.elapsed().as_secs_f64(),
            // Where the step's time went: host batch assembly (augmentation, language), the
            // forward pass with its host rendering, backward, and the optimiser.
            "seconds_data": timing.data,
            "seconds_forward": timing.forward,
            "seconds_backward": timing.backward,
            "seconds_optimizer": timing.optimizer,
            "routing": routing_json(&out.routing, &data.tasks),
        });
        for (name, value) in &components {
            record[*name] = json!(value);
        }
        metrics.write(&record)?;
        let done = step + 1;
        let validation = match &options.validation {
            Some(v) if done % v.every.max(1) == 0 || done == end => {
                let t = Instant::now();
                let m = validate(
                    &model,
                    config,
                    data,
                    &v.samples,
                    &options.bounds,
                    options.views(),
                )?;
                let mut line = json!({
                    "stage": stage,
                    "step": step,
                    "kind": "validation",
                    "seconds": t.elapsed().as_secs_f64(),
                });
                if let serde_json::Value::Object(fields) = json!(m) {
                    for (k, v) in fields {
                        line[format!("val_{k}")] = v;
                    }
                }
                metrics.write(&line)?;
                Some(m)
            }
            _ => None,
        };
        on_step(&StepReport {
            done,
            total: options.steps,
            loss,
            components,
            lr,
            validation: validation.clone(),
            timing,
        });
        let improved = match (&validation, &best) {
            (Some(m), Some(b)) => m.better_than(b),
            (Some(_), None) => true,
            _ => false,
        };
        if done % options.checkpoint_every.max(1) == 0 || done == end || improved {
            let bytes = optim
                .into_bytes()
                .map_err(|e| TrainError::Checkpoint(format!("optimizer state: {e}")))?;
            let state = TrainState {
                stage,
                step: done,
                seed: options.seed,
                total_steps: options.steps,
            };
            if improved {
                let m = validation.expect("improved implies a validation");
                checkpoint::save_best(run, &model, &bytes[..], &state, &m)?;
                best = Some(m);
            }
            if done % options.checkpoint_every.max(1) == 0 || done == end {
                last = Some(checkpoint::save(run, &model, &bytes[..], &state)?);
            }
        }
    }
    let last = match last {
        Some(dir) => dir,
        None => checkpoint::latest(run)?.ok_or_else(|| {
            TrainError::Checkpoint(format!(
                "{}: nothing to resume and no step run",
                run.display()
            ))
        })?,
    };
    Ok((model, last))
}

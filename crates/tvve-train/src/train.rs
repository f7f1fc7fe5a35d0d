//! The supervised stages: stage 1 (fixed views, everything but MVEP learns) and stage 3 (MVEP's
//! deterministic views, MVEP frozen), with LAMB (weight decay 1e-4), warm-up + cosine, zoom
//! noise, augmentation and teacher-forcing noise, each batch in parts on replicas of the model
//! run concurrently ([`batch_pass`]), held-out validation every N steps (the best
//! checkpoint kept beside the latest), checkpoints every N steps and at the end, exact resume.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use burn::module::{Module, ModuleMapper, Param};
use burn::optim::{GradientsAccumulator, GradientsParams, LambConfig};
use burn::tensor::Tensor;
use rayon::prelude::*;
use serde_json::json;
use tvve_data::TrainingSample;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{ActionTarget, Observation, StepOptions, Tvve, ViewSource};
use tvve_model::taskmoe::RoutingStats;

use crate::TrainError;
use crate::dataset::{Dataset, mix};
use crate::metrics::{MetricsWriter, routing_json};
use crate::schedule::{LrSchedule, STAGE1_LR, STAGE3_LR};
use crate::validation::{ValidationMetrics, validate};
use tvve_run::checkpoint::{self, TrainState};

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
    /// Step checkpoints of this stage kept on disk, the newest ones (0 keeps all; the best
    /// checkpoint is kept apart). [`checkpoint::DEFAULT_KEEP`] by default.
    pub keep_checkpoints: usize,
    /// SE(3) + rgb augmentation.
    pub augment: bool,
    /// Scene bounds.
    pub bounds: SceneBounds,
    /// Stop after this many steps as if interrupted (the schedule still spans `steps`); for
    /// time-boxed runs and the resume test.
    pub stop_at: Option<usize>,
    /// Held-out validation, if any.
    pub validation: Option<Validation>,
    /// Parts the batch is split into, each run forward and backward on its own replica of the
    /// model, concurrently where threads allow, their gradients averaged by size (as
    /// data-parallel training averages them over devices). 2 by default: on two cores each
    /// part keeps one core busy through the serial stretches of the other's step. 1 runs the
    /// batch as one graph. The split depends on this number only, never on the thread count.
    pub micro_batches: usize,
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
            keep_checkpoints: checkpoint::DEFAULT_KEEP,
            augment: true,
            bounds: SceneBounds::RLBENCH,
            stop_at: None,
            validation: None,
            micro_batches: 2,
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
    let mut best: Option<ValidationMetrics> = if resume {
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
        let pass = batch_pass(
            &model,
            config,
            (&obs, &targets),
            &step_options,
            options.micro_batches,
        )?;
        for &(name, value) in pass.components.iter().chain([("total", pass.loss)].iter()) {
            if !value.is_finite() {
                return Err(TrainError::NonFinite {
                    stage,
                    step,
                    component: name.into(),
                    value,
                });
            }
        }
        let (loss, components) = (pass.loss, pass.components);
        let lr = schedule.at(step);
        let t_opt = Instant::now();
        model = optim.step(lr, model, pass.grads);
        let timing = StepTiming {
            data: data_s,
            forward: pass.forward,
            backward: pass.backward,
            optimizer: t_opt.elapsed().as_secs_f64(),
        };
        let mut record = json!({
            "stage": stage,
            "step": step,
            "lr": lr,
            "loss": loss,
            "heatmap_floor": pass.heatmap_floor,
            "seconds": t.elapsed().as_secs_f64(),
            // Where the step's time went: host batch assembly (augmentation, language), the
            // forward pass with its host rendering, backward, and the optimiser.
            "seconds_data": timing.data,
            "seconds_forward": timing.forward,
            "seconds_backward": timing.backward,
            "seconds_optimizer": timing.optimizer,
            "routing": routing_json(&pass.routing, &data.tasks),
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
                checkpoint::prune(run, stage, options.keep_checkpoints)?;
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

/// `len` samples in `parts` contiguous ranges, as equal as possible (the first ones one
/// longer), none empty.
fn split_batch(len: usize, parts: usize) -> Vec<std::ops::Range<usize>> {
    let parts = parts.clamp(1, len.max(1));
    let (size, extra) = (len / parts, len % parts);
    let mut start = 0;
    (0..parts)
        .map(|i| {
            let end = start + size + usize::from(i < extra);
            let range = start..end;
            start = end;
            range
        })
        .collect()
}

/// One step's forward and backward pass over (part of) a batch.
pub struct Pass {
    /// The gradients of the batch-mean loss.
    pub grads: GradientsParams,
    /// The total loss (host value).
    pub loss: f64,
    /// Its components, by name.
    pub components: Vec<(&'static str, f64)>,
    /// The mean heatmap floor (the soft targets' entropy).
    pub heatmap_floor: f64,
    /// Routing counts of the two MVTs' TaskMoE layers.
    pub routing: [RoutingStats; 2],
    /// The part's share of the batch (1 for a whole batch).
    pub weight: f64,
    /// Seconds of the forward (with its host rendering) and of the backward; the longest
    /// part's when the parts ran concurrently.
    pub forward: f64,
    /// See `forward`.
    pub backward: f64,
}

/// The losses of a batch and their gradients, in `micro_batches` parts
/// ([`TrainOptions::micro_batches`]): each part on its own replica of `model`, the parts
/// concurrently on rayon's pool, part `i` with the seed `mix(options.seed, i, 0)`. With 1 part
/// the batch runs as one graph with `options.seed`.
pub fn batch_pass(
    model: &Tvve,
    config: &ModelConfig,
    (obs, targets): (&[Observation], &[ActionTarget]),
    options: &StepOptions,
    micro_batches: usize,
) -> Result<Pass, TrainError> {
    if micro_batches <= 1 {
        return forward_backward(model, config, obs, targets, options, None);
    }
    let passes = split_batch(obs.len(), micro_batches)
        .par_iter()
        .enumerate()
        .map(|(i, range)| {
            let options = StepOptions {
                seed: mix(options.seed, i as u64, 0),
                ..options.clone()
            };
            let weight = range.len() as f64 / obs.len() as f64;
            let (o, t) = (&obs[range.clone()], &targets[range.clone()]);
            forward_backward(model, config, o, t, &options, Some(weight))
        })
        .collect::<Result<Vec<_>, TrainError>>()?;
    Ok(Pass::combine(passes, model))
}

/// Gives every parameter a new autodiff leaf with the same id, value and gradient setting: a
/// replica of a model whose graphs share nothing with the original's or another replica's.
/// burn locks one graph for a whole backward and merges the graphs of ops that share a leaf, so
/// parts on shared leaves would run their backwards one at a time. (`Module::fork` does the same
/// through `to_device`, an autodiff op on the old leaf that is never backpropagated: its graph
/// entries were never freed, and each step's sweep over them grew with the steps.)
struct NewLeaves;

impl ModuleMapper for NewLeaves {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.map(|t| {
            let grad = t.is_require_grad();
            let t = t.detach();
            if grad { t.require_grad() } else { t }
        })
    }
}

/// The losses of `obs` and their gradients. With a `weight` (a part of a larger batch) the pass
/// runs on a replica of `model` ([`NewLeaves`]), so that concurrent parts build separate
/// graphs, and the gradients are of `weight * loss`, so that the parts' gradients sum to the
/// batch mean's.
fn forward_backward(
    model: &Tvve,
    config: &ModelConfig,
    obs: &[Observation],
    targets: &[ActionTarget],
    options: &StepOptions,
    weight: Option<f64>,
) -> Result<Pass, TrainError> {
    let t = Instant::now();
    let replica;
    let model = match weight {
        Some(_) => {
            replica = model.clone().map(&mut NewLeaves);
            &replica
        }
        None => model,
    };
    let out = model.losses(config, obs, targets, options)?;
    let components = out.losses.means();
    let total = out.losses.total();
    let loss = total.clone().into_scalar::<f32>() as f64;
    let heatmap_floor = out.losses.heatmap_floor.clone().mean().into_scalar::<f32>() as f64;
    let forward = t.elapsed().as_secs_f64();
    let total = match weight {
        Some(w) => total.mul_scalar(w),
        None => total,
    };
    let grads = GradientsParams::from_grads(total.backward(), model);
    Ok(Pass {
        grads,
        loss,
        components,
        heatmap_floor,
        routing: out.routing,
        weight: weight.unwrap_or(1.0),
        forward,
        backward: t.elapsed().as_secs_f64() - forward,
    })
}

impl Pass {
    /// The parts of one batch as one pass: gradients summed in part order (each is already
    /// weighted), host values averaged by the parts' sizes, routing counts added. The times
    /// are the longest part's, since the parts overlap.
    fn combine(passes: Vec<Pass>, model: &Tvve) -> Pass {
        if passes.len() == 1 {
            return passes.into_iter().next().expect("one pass");
        }
        let mut grads = GradientsAccumulator::<Tvve>::new();
        let mut out = Pass {
            grads: GradientsParams::new(),
            loss: 0.0,
            components: passes[0]
                .components
                .iter()
                .map(|&(n, _)| (n, 0.0))
                .collect(),
            heatmap_floor: 0.0,
            routing: Default::default(),
            weight: 1.0,
            forward: 0.0,
            backward: 0.0,
        };
        for p in passes {
            let w = p.weight;
            out.loss += w * p.loss;
            out.heatmap_floor += w * p.heatmap_floor;
            for (c, (_, v)) in out.components.iter_mut().zip(&p.components) {
                c.1 += w * v;
            }
            let [a, b] = std::mem::take(&mut out.routing);
            out.routing = [a.merge(&p.routing[0]), b.merge(&p.routing[1])];
            out.forward = out.forward.max(p.forward);
            out.backward = out.backward.max(p.backward);
            grads.accumulate(model, p.grads);
        }
        out.grads = grads.grads();
        out
    }
}

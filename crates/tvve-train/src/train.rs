//! The supervised stages: stage 1 (fixed views, everything but MVEP learns) and stage 3 (MVEP's
//! deterministic views, MVEP frozen), with LAMB (weight decay 1e-4), warm-up + cosine, zoom
//! noise and augmentation, checkpoints every N steps and at the end, and exact resume.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{GradientsParams, LambConfig};
use serde_json::json;
use tvve_geom::SceneBounds;
use tvve_model::ModelConfig;
use tvve_model::pipeline::{StepOptions, Tvve, ViewSource};

use crate::TrainError;
use crate::checkpoint::{self, TrainState};
use crate::dataset::{Dataset, mix};
use crate::metrics::{MetricsWriter, routing_json};
use crate::schedule::LrSchedule;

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
    /// Learning rate per sample (x batch = peak; official stage 1: 1.25e-5).
    pub lr_per_sample: f64,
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
}

impl TrainOptions {
    /// Defaults of the official stage 1, for `steps` steps of batch `batch`.
    pub fn stage1(steps: usize, batch: usize) -> Self {
        TrainOptions {
            stage: Stage::FixedViews,
            steps,
            batch,
            lr_per_sample: 1.25e-5,
            weight_decay: 1e-4,
            seed: 0,
            checkpoint_every: 500,
            augment: true,
            bounds: SceneBounds::RLBENCH,
            stop_at: None,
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
}

/// Runs (or resumes) a supervised stage on `model` (created on an autodiff device), writing
/// checkpoints and metrics under `run`. Returns the trained model and the last checkpoint.
pub fn train_supervised(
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
            model = checkpoint::load_model_record(
                model,
                checkpoint::read_file(&dir, "model.burnpack")?,
                &dir,
            )?;
            optim = optim
                .from_bytes(burn::tensor::Bytes::from_bytes_vec(checkpoint::read_file(
                    &dir,
                    "optimizer.burnpack",
                )?))
                .map_err(|e| TrainError::Checkpoint(format!("{}: {e}", dir.display())))?;
            start = state.step;
        }
    }
    let schedule = LrSchedule::new(options.lr_per_sample, options.batch, options.steps);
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
        let step_options = StepOptions {
            views: match options.stage {
                Stage::FixedViews => ViewSource::Fixed,
                Stage::FineTune => ViewSource::Learned,
            },
            sample_views: false,
            zoom_noise: true,
            seed: mix(options.seed, step as u64, u64::MAX),
            bounds: options.bounds,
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
        let lr = schedule.at(step);
        let grads = GradientsParams::from_grads(total.backward(), &model);
        model = optim.step(lr, model, grads);
        let mut record = json!({
            "stage": stage,
            "step": step,
            "lr": lr,
            "loss": loss,
            "heatmap_floor": out.losses.heatmap_floor.clone().mean().into_scalar::<f32>(),
            "seconds": t.elapsed().as_secs_f64(),
            "routing": routing_json(&out.routing, &data.tasks),
        });
        for (name, value) in &components {
            record[*name] = json!(value);
        }
        metrics.write(&record)?;
        on_step(&StepReport {
            done: step + 1,
            total: options.steps,
            loss,
            components,
            lr,
        });
        let done = step + 1;
        if done % options.checkpoint_every.max(1) == 0 || done == end {
            let bytes = optim
                .into_bytes()
                .map_err(|e| TrainError::Checkpoint(format!("optimizer state: {e}")))?;
            let state = TrainState {
                stage,
                step: done,
                seed: options.seed,
                total_steps: options.steps,
            };
            last = Some(checkpoint::save(run, &model, &bytes[..], &state)?);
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

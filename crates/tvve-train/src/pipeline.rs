//! The training pipeline behind `tvve train` and the quickstart: one call that resolves the
//! config, loads the dataset and its held-out validation samples, writes the run folder's
//! files, runs the planned stages in order (1 fixed views -> 2 PPO on MVEP -> 3 fine-tune with
//! MVEP frozen, paper "Training Strategy"), each from the previous stage's checkpoint,
//! validates the supervised stages and draws the run's plots after each stage. Progress goes
//! to a callback ([`TrainProgress`]), so a command line draws bars and a test counts steps.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::tensor::Device;
use tvve_data::TrainingSample;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_run::checkpoint;
use tvve_run::folder::write_run_files;

use crate::TrainError;
use crate::dataset::Dataset;
use crate::ppo::{PpoOptions, RoundReport, train_ppo};
use crate::train::{Stage, StepReport, TrainOptions, Validation, train_supervised};
use crate::validation::subset;

/// A stage of the paper's training recipe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrainStage {
    /// Stage 1: supervised with the fixed cube views.
    FixedViews,
    /// Stage 2: PPO on MVEP in the pseudo-environment (counts rounds, not steps).
    ViewPolicy,
    /// Stage 3: supervised with MVEP's views, MVEP frozen.
    FineTune,
}

impl TrainStage {
    /// The paper's stage number (1, 2 or 3).
    pub fn number(self) -> u8 {
        match self {
            TrainStage::FixedViews => 1,
            TrainStage::ViewPolicy => 2,
            TrainStage::FineTune => 3,
        }
    }
}

/// One stage of a [`TrainRequest`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StagePlan {
    /// Which stage.
    pub stage: TrainStage,
    /// Steps (stage 2: collection rounds).
    pub steps: usize,
    /// Checkpoint every this many steps (and at the end).
    pub checkpoint_every: usize,
    /// Validate every this many steps (and at the end); 0 picks a tenth of the stage.
    /// Stage 2 does not validate.
    pub val_every: usize,
}

/// Where the held-out validation samples come from.
#[derive(Debug, Clone, PartialEq)]
pub enum HeldOut {
    /// A dataset folder of other episodes (e.g. demos from other seeds).
    Folder(PathBuf),
    /// This share of each task's episodes of the training data (the last ones in folder order);
    /// 0 turns validation off.
    Fraction(f64),
}

/// Everything a training run needs; [`run_training`] carries it out.
#[derive(Debug, Clone)]
pub struct TrainRequest {
    /// A model preset (`tiny`, `quick`, `small`, `paper`) or a TOML file.
    pub config: String,
    /// The training dataset folder (either RLBench layout).
    pub data: PathBuf,
    /// The run folder.
    pub out: PathBuf,
    /// The held-out validation samples.
    pub held_out: HeldOut,
    /// At most this many validation samples (spread evenly over the held-out ones).
    pub val_max: usize,
    /// The stages, run in this order, each from the run's latest checkpoint before it.
    pub stages: Vec<StagePlan>,
    /// Samples per step.
    pub batch: usize,
    /// Peak learning rate per optimizer step; `None` takes each stage's default.
    pub lr: Option<f64>,
    /// Seed of every random choice.
    pub seed: u64,
    /// SE(3) and rgb augmentation.
    pub augment: bool,
    /// Parts each supervised batch is split into (see [`TrainOptions::micro_batches`]).
    pub micro_batches: usize,
    /// Continue the first stage from the run's latest checkpoint.
    pub resume: bool,
    /// Step checkpoints each stage keeps on disk, the newest ones (0 keeps all; see
    /// [`tvve_run::checkpoint::prune`]).
    pub keep_checkpoints: usize,
    /// The device the model trains on (autodiff is added here).
    pub device: Device,
}

/// What [`run_training`] reports while it works, in order.
#[derive(Debug)]
pub enum TrainProgress<'a> {
    /// The dataset folder is being read.
    Loading {
        /// The folder.
        data: &'a Path,
    },
    /// The dataset is read and the run folder's files are written.
    Loaded {
        /// Training samples.
        samples: usize,
        /// Task names.
        tasks: &'a [String],
        /// Words of the vocabulary.
        words: usize,
        /// Held-out validation samples (before `val_max`).
        validation: usize,
    },
    /// A stage starts from this checkpoint's weights.
    StartingFrom {
        /// The checkpoint folder.
        checkpoint: &'a Path,
    },
    /// A stage starts.
    StageStarted {
        /// The stage.
        stage: TrainStage,
        /// Its steps (rounds).
        steps: usize,
        /// Samples per step.
        batch: usize,
        /// Its peak learning rate.
        lr: f64,
    },
    /// A supervised step is done.
    Step(&'a StepReport),
    /// A PPO round is done.
    Round(&'a RoundReport),
    /// A stage is done.
    StageFinished {
        /// The stage.
        stage: TrainStage,
        /// Its last checkpoint.
        checkpoint: &'a Path,
        /// The best checkpoint by validation so far, if the run validated.
        best: Option<&'a Path>,
    },
    /// A plot of the run was drawn.
    Plotted {
        /// The SVG file.
        plot: &'a Path,
    },
}

/// What a finished [`run_training`] left in the run folder.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    /// The last checkpoint of each stage, in order.
    pub checkpoints: Vec<(TrainStage, PathBuf)>,
    /// The best checkpoint by validation, if the run validated.
    pub best: Option<PathBuf>,
    /// The plots drawn after the last stage.
    pub plots: Vec<PathBuf>,
}

/// Runs the request's stages in order (see the module doc). Stage 2 and a stage 3 that does
/// not resume start from the run's latest checkpoint; `resume` applies to the first stage.
pub fn run_training(
    request: &TrainRequest,
    progress: &mut (impl FnMut(TrainProgress) + Send),
) -> Result<TrainOutcome, TrainError> {
    if request.stages.is_empty() {
        return Err(TrainError::Option {
            option: "--stage".into(),
            message: "no stage to run".into(),
        });
    }
    let (config, data, val) = load(request, progress)?;
    let mut outcome = TrainOutcome {
        checkpoints: Vec::new(),
        best: None,
        plots: Vec::new(),
    };
    for (i, plan) in request.stages.iter().enumerate() {
        let resume = request.resume && i == 0;
        let last = match plan.stage {
            TrainStage::FixedViews => supervised(
                request,
                plan,
                Stage::FixedViews,
                resume,
                &config,
                &data,
                &val,
                progress,
            )?,
            TrainStage::FineTune => supervised(
                request,
                plan,
                Stage::FineTune,
                resume,
                &config,
                &data,
                &val,
                progress,
            )?,
            TrainStage::ViewPolicy => ppo(request, plan, resume, &config, &data, progress)?,
        };
        outcome.best = checkpoint::best(&request.out)?;
        progress(TrainProgress::StageFinished {
            stage: plan.stage,
            checkpoint: &last,
            best: outcome.best.as_deref(),
        });
        outcome.checkpoints.push((plan.stage, last));
        outcome.plots = tvve_plot::plot_run(&request.out)?;
        for plot in &outcome.plots {
            progress(TrainProgress::Plotted { plot });
        }
    }
    Ok(outcome)
}

/// Resolves the config, loads the training and validation samples, checks them against the
/// config and each other, and writes the run's config, vocabulary and task list.
fn load(
    request: &TrainRequest,
    progress: &mut impl FnMut(TrainProgress),
) -> Result<(ModelConfig, Dataset, Vec<TrainingSample>), TrainError> {
    let config = ModelConfig::resolve(&request.config)?;
    progress(TrainProgress::Loading {
        data: &request.data,
    });
    let (data, val) = match &request.held_out {
        HeldOut::Folder(dir) => (Dataset::load(&request.data)?, Dataset::load(dir)?.samples),
        HeldOut::Fraction(fraction) => Dataset::load_split(&request.data, *fraction)?,
    };
    data.check(&config)?;
    data.check_disjoint(&val)?;
    progress(TrainProgress::Loaded {
        samples: data.samples.len(),
        tasks: &data.tasks,
        words: data.vocabulary.len(),
        validation: val.len(),
    });
    write_run_files(&request.out, &config, &data.vocabulary, &data.tasks)?;
    Ok((config, data, val))
}

/// A fresh model on the request's autodiff device, seeded with the run's seed (each stage
/// draws the same initial weights, which a checkpoint then replaces).
fn new_model(request: &TrainRequest, config: &ModelConfig, data: &Dataset) -> Tvve {
    let device = request.device.clone().autodiff();
    device.seed(request.seed);
    Tvve::new(config, data.vocabulary.len(), &device)
}

/// `model` with the weights of the run's latest checkpoint, which `what` starts from.
fn from_latest(
    request: &TrainRequest,
    model: Tvve,
    what: &str,
    progress: &mut impl FnMut(TrainProgress),
) -> Result<Tvve, TrainError> {
    let dir = checkpoint::latest(&request.out)?.ok_or_else(|| {
        TrainError::Checkpoint(format!(
            "{what} needs a checkpoint in {}",
            request.out.display()
        ))
    })?;
    progress(TrainProgress::StartingFrom { checkpoint: &dir });
    Ok(checkpoint::load_weights(model, &dir)?)
}

/// A supervised stage (1 or 3); returns its last checkpoint.
#[allow(clippy::too_many_arguments)]
fn supervised(
    request: &TrainRequest,
    plan: &StagePlan,
    stage: Stage,
    resume: bool,
    config: &ModelConfig,
    data: &Dataset,
    val: &[TrainingSample],
    progress: &mut (impl FnMut(TrainProgress) + Send),
) -> Result<PathBuf, TrainError> {
    let mut model = new_model(request, config, data);
    if stage == Stage::FineTune && !resume {
        model = from_latest(request, model, "stage 3", progress)?;
    }
    let defaults = match stage {
        Stage::FixedViews => TrainOptions::stage1(plan.steps, request.batch),
        Stage::FineTune => TrainOptions::stage3(plan.steps, request.batch),
    };
    let validation = (!val.is_empty()).then(|| Validation {
        samples: Arc::new(subset(val, request.val_max)),
        every: match plan.val_every {
            0 => (plan.steps / 10).max(1),
            n => n,
        },
    });
    let options = TrainOptions {
        lr: request.lr.unwrap_or(defaults.lr),
        seed: request.seed,
        checkpoint_every: plan.checkpoint_every,
        keep_checkpoints: request.keep_checkpoints,
        augment: request.augment,
        validation,
        micro_batches: request.micro_batches,
        ..defaults
    };
    progress(TrainProgress::StageStarted {
        stage: plan.stage,
        steps: plan.steps,
        batch: request.batch,
        lr: options.lr,
    });
    let (_, last) = train_supervised(&request.out, config, data, model, &options, resume, |r| {
        progress(TrainProgress::Step(r))
    })?;
    Ok(last)
}

/// Stage 2 from the run's latest (stage-1) checkpoint; returns its last checkpoint.
fn ppo(
    request: &TrainRequest,
    plan: &StagePlan,
    resume: bool,
    config: &ModelConfig,
    data: &Dataset,
    progress: &mut impl FnMut(TrainProgress),
) -> Result<PathBuf, TrainError> {
    if resume {
        return Err(TrainError::Option {
            option: "--stage 2".into(),
            message: "cannot --resume: its replay buffer and reward statistics are not \
                      checkpointed; rerun stage 2 from the stage-1 checkpoint"
                .into(),
        });
    }
    let model = from_latest(
        request,
        new_model(request, config, data),
        "stage 2",
        progress,
    )?;
    let official = PpoOptions::official(plan.steps, request.batch);
    let options = PpoOptions {
        lr: request.lr.unwrap_or(official.lr),
        seed: request.seed,
        checkpoint_every: plan.checkpoint_every,
        keep_checkpoints: request.keep_checkpoints,
        augment: request.augment,
        ..official
    };
    progress(TrainProgress::StageStarted {
        stage: plan.stage,
        steps: plan.steps,
        batch: request.batch,
        lr: options.lr,
    });
    let (_, last) = train_ppo(&request.out, config, data, model, &options, |r| {
        progress(TrainProgress::Round(r))
    })?;
    Ok(last)
}

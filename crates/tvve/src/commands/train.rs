//! `tvve train`: its arguments, turned into one call of tvve-train's training pipeline
//! (`tvve_train::pipeline::run_training`), whose progress is drawn as a bar per stage (ETA,
//! current losses or rewards, the last validation errors).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use tvve_train::pipeline::{
    HeldOut, StagePlan, TrainProgress, TrainRequest, TrainStage, run_training,
};

#[derive(Debug, Clone, Args)]
pub struct TrainArgs {
    /// `quick` (64² views, the quickstart's), `small` (112²), `paper` (224²), `tiny` (32², for
    /// smoke runs) or a TOML file (copy crates/tvve-model/configs/*.toml).
    #[arg(long, default_value = "small")]
    pub config: String,
    /// Dataset folder (either RLBench layout, e.g. from `tvve sim gen`).
    #[arg(long)]
    pub data: std::path::PathBuf,
    /// Run folder.
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Stage: 1 (fixed views), 2 (PPO on MVEP from the run's latest checkpoint), 3 (fine-tune
    /// with MVEP's views, MVEP frozen, from the run's latest checkpoint), or `all` (1, 2, 3 in
    /// turn, each for --steps steps; stage 2 counts rounds).
    #[arg(long, default_value = "1")]
    pub stage: String,
    /// Steps of the stage (stage 2: collection rounds).
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Samples per step. At a fixed wall time batch 4 beat batch 16 in the sweep (more steps
    /// for the same samples; docs/learning.md).
    #[arg(long, default_value_t = 4)]
    pub batch: usize,
    /// Peak learning rate per optimizer step (LAMB), the same whatever --batch: it is not
    /// multiplied by the batch size. Warm-up over the first tenth of the steps (at most 2000),
    /// then cosine to a hundredth. Default: 2.4e-3 for stages 1 and 3 (RVT-2's 1.25e-5 per
    /// sample x its batch 192), 1.6e-3 (constant) for stage 2's PPO. docs/learning.md
    /// has the sweep behind these.
    #[arg(long)]
    pub lr: Option<f64>,
    /// Seed of every random choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Checkpoint every N steps (and at the end).
    #[arg(long, default_value_t = 200)]
    pub checkpoint_every: usize,
    /// Keep the newest N step checkpoints of each stage and delete older ones (0 keeps all).
    /// The best checkpoint by validation and the one `latest` names are always kept, so
    /// --resume and `--checkpoint best` work whatever N is.
    #[arg(long, value_name = "N", default_value_t = tvve_run::checkpoint::DEFAULT_KEEP)]
    pub keep_checkpoints: usize,
    /// Turn off SE(3) and rgb augmentation.
    #[arg(long)]
    pub no_augment: bool,
    /// Held-out validation episodes (a dataset folder made from other seeds, e.g. `tvve sim
    /// gen --seed 100000`). Without it, --val-fraction of each task's episodes are held out.
    #[arg(long)]
    pub val: Option<std::path::PathBuf>,
    /// Share of each task's episodes held out for validation when --val is not given (the last
    /// ones in folder order; at least one of a task with 5 or more). 0 turns validation off.
    #[arg(long, default_value_t = 0.1)]
    pub val_fraction: f64,
    /// Validate every N steps (and at the end); 0 picks a tenth of the run. The best
    /// checkpoint by validation is kept as RUN/checkpoints/best (`tvve eval --checkpoint best`).
    #[arg(long, default_value_t = 0)]
    pub val_every: usize,
    /// At most this many validation samples (spread evenly over the held-out ones); each costs
    /// one inference step per validation.
    #[arg(long, default_value_t = 48)]
    pub val_max: usize,
    #[command(flatten)]
    pub micro: MicroBatchesArg,
    /// Continue from RUN's latest checkpoint.
    #[arg(long)]
    pub resume: bool,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

/// `--micro-batches` of the commands that train.
#[derive(Debug, Clone, Copy, Args)]
pub struct MicroBatchesArg {
    /// Split each batch into this many parts, run forward and backward on separate replicas
    /// of the model (concurrently, one per core) and average their gradients, as
    /// data-parallel training does over devices. TaskMoE's balance terms and capacities are
    /// then per part. 1 runs each batch as one graph. The results depend on this number,
    /// never on the thread count.
    #[arg(
        long,
        default_value_t = 2,
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    pub micro_batches: usize,
}

/// `tvve train ...`: one call of the training pipeline.
pub fn run(args: &TrainArgs) -> Result<()> {
    let request = request(args)?;
    let mut bar = StageBar::new(&request.out, &request.held_out);
    run_training(&request, &mut |p| bar.show(&p))?;
    Ok(())
}

/// The stages `--stage` names.
fn stages(stage: &str) -> Result<Vec<TrainStage>> {
    Ok(match stage {
        "1" => vec![TrainStage::FixedViews],
        "2" => vec![TrainStage::ViewPolicy],
        "3" => vec![TrainStage::FineTune],
        "all" => vec![
            TrainStage::FixedViews,
            TrainStage::ViewPolicy,
            TrainStage::FineTune,
        ],
        s => bail!("--stage {s}: expected 1, 2, 3 or all"),
    })
}

/// The pipeline's request for these arguments: every stage runs --steps steps.
pub fn request(args: &TrainArgs) -> Result<TrainRequest> {
    let stages = stages(&args.stage)?;
    Ok(TrainRequest {
        config: args.config.clone(),
        data: args.data.clone(),
        out: args.out.clone(),
        held_out: match &args.val {
            Some(dir) => HeldOut::Folder(dir.clone()),
            None => HeldOut::Fraction(args.val_fraction),
        },
        val_max: args.val_max,
        stages: stages
            .into_iter()
            .map(|stage| StagePlan {
                stage,
                steps: args.steps,
                checkpoint_every: args.checkpoint_every,
                val_every: args.val_every,
            })
            .collect(),
        batch: args.batch,
        lr: args.lr,
        seed: args.seed,
        augment: !args.no_augment,
        micro_batches: args.micro.micro_batches,
        resume: args.resume,
        keep_checkpoints: args.keep_checkpoints,
        device: args.device.burn_device()?,
    })
}

/// The training pipeline's progress on stderr: the data summary, one bar per stage, the
/// checkpoints and plots written.
pub struct StageBar {
    bar: Option<ProgressBar>,
    last_val: String,
    run: PathBuf,
    held_out: HeldOut,
}

impl StageBar {
    /// Nothing drawn yet, for a run into `run` validated on `held_out`.
    pub fn new(run: &Path, held_out: &HeldOut) -> Self {
        StageBar {
            bar: None,
            last_val: String::new(),
            run: run.to_path_buf(),
            held_out: held_out.clone(),
        }
    }

    /// Where the `count` validation samples came from, in words.
    fn held_out_words(&self, count: usize) -> String {
        match &self.held_out {
            HeldOut::Folder(dir) => format!("from {}", dir.display()),
            HeldOut::Fraction(_) if count == 0 => "none held out".into(),
            HeldOut::Fraction(f) => format!("the last {:.0} % of each task's episodes", 100.0 * f),
        }
    }

    /// Shows one progress report.
    pub fn show(&mut self, p: &TrainProgress) {
        match p {
            TrainProgress::Loading { data } => eprintln!("loading {} ...", data.display()),
            TrainProgress::Loaded {
                samples,
                tasks,
                words,
                validation,
            } => eprintln!(
                "{samples} samples, {} tasks ({}), {words} words; {validation} validation samples ({})",
                tasks.len(),
                tasks.join(", "),
                self.held_out_words(*validation),
            ),
            TrainProgress::StartingFrom { checkpoint } => {
                eprintln!("starting from {}", checkpoint.display())
            }
            TrainProgress::StageStarted {
                stage,
                steps,
                batch,
                lr,
            } => {
                if *stage != TrainStage::ViewPolicy {
                    eprintln!(
                        "stage {}: {steps} steps of batch {batch}, peak lr {lr:.2e} per step",
                        stage.number()
                    );
                }
                self.last_val.clear();
                self.bar = Some(bar(*steps));
            }
            TrainProgress::Step(r) => {
                let Some(bar) = &self.bar else { return };
                bar.set_position(r.done as u64);
                if let Some(v) = &r.validation {
                    self.last_val = v.summary();
                    let line = format!("step {}: {}", r.done, self.last_val);
                    // A hidden bar (stderr not a terminal: logs, nohup) prints nothing itself.
                    if bar.is_hidden() {
                        eprintln!("{line}");
                    } else {
                        bar.println(line);
                    }
                }
                let parts: Vec<String> = r
                    .components
                    .iter()
                    .map(|(n, v)| format!("{n} {v:.2}"))
                    .collect();
                bar.set_message(format!(
                    "loss {:.3} ({}) lr {:.2e} | {}",
                    r.loss,
                    parts.join(", "),
                    r.lr,
                    self.last_val
                ));
            }
            TrainProgress::Round(r) => {
                let Some(bar) = &self.bar else { return };
                bar.set_position(r.done as u64);
                bar.set_message(format!(
                    "reward {:.3} (fine gap {:.3}, diversity {:.3}) ppo {:.3}",
                    r.reward, r.raw_means[0], r.raw_means[5], r.loss
                ));
            }
            TrainProgress::StageFinished {
                stage,
                checkpoint,
                best,
            } => {
                if let Some(bar) = self.bar.take() {
                    bar.finish();
                }
                eprintln!("checkpoint: {}", checkpoint.display());
                if *stage != TrainStage::ViewPolicy {
                    if let Some(best) = best {
                        eprintln!("best by validation: {}", best.display());
                    }
                    eprintln!("metrics: {}", self.run.join("metrics.jsonl").display());
                }
            }
            TrainProgress::Plotted { plot } => eprintln!("plot: {}", plot.display()),
        }
    }
}

fn bar(total: usize) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(500));
    bar
}

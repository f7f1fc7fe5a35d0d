//! `tvve train`: loads the dataset (and its held-out validation episodes), writes the run's
//! config and vocabulary, and runs a stage (1 and 3 supervised, 2 PPO) with a progress bar
//! (ETA, current losses or rewards, the last validation errors).

use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use tvve_data::TrainingSample;
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::checkpoint;
use tvve_train::dataset::Dataset;
use tvve_train::ppo::{PpoOptions, train_ppo};
use tvve_train::train::{Stage, TrainOptions, Validation, train_supervised};
use tvve_train::validation::subset;

use crate::cli::TrainArgs;

pub fn run(args: &TrainArgs) -> Result<()> {
    match args.stage.as_str() {
        "1" => run_supervised(args, Stage::FixedViews),
        "2" => run_ppo(args),
        "3" => run_supervised(args, Stage::FineTune),
        "all" => {
            run_supervised(args, Stage::FixedViews)?;
            let next = TrainArgs {
                resume: false,
                ..args.clone()
            };
            run_ppo(&next)?;
            run_supervised(&next, Stage::FineTune)
        }
        s => bail!("--stage {s}: expected 1, 2, 3 or all"),
    }
}

fn run_supervised(args: &TrainArgs, stage: Stage) -> Result<()> {
    let (config, data, val) = load(args)?;
    let device = args.device.burn_device()?.autodiff();
    device.seed(args.seed);
    let mut model = Tvve::new(&config, data.vocabulary.len(), &device);
    if stage == Stage::FineTune && !args.resume {
        model = from_latest(&args.out, model, "stage 3")?;
    }
    let defaults = match stage {
        Stage::FixedViews => TrainOptions::stage1(args.steps, args.batch),
        Stage::FineTune => TrainOptions::stage3(args.steps, args.batch),
    };
    let validation = (!val.is_empty()).then(|| Validation {
        samples: Arc::new(subset(&val, args.val_max)),
        every: match args.val_every {
            0 => (args.steps / 10).max(1),
            n => n,
        },
    });
    let options = TrainOptions {
        lr: args.lr.unwrap_or(defaults.lr),
        seed: args.seed,
        checkpoint_every: args.checkpoint_every,
        augment: !args.no_augment,
        validation,
        micro_batches: args.micro.micro_batches,
        ..defaults
    };
    eprintln!(
        "stage {}: {} steps of batch {}, peak lr {:.2e} per step",
        stage.number(),
        args.steps,
        args.batch,
        options.lr
    );
    let bar = bar(args.steps);
    let mut last_val = String::new();
    let (_, last) = train_supervised(
        &args.out,
        &config,
        &data,
        model,
        &options,
        args.resume,
        |r| {
            bar.set_position(r.done as u64);
            if let Some(v) = &r.validation {
                last_val = v.summary();
                let line = format!("step {}: {last_val}", r.done);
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
                "loss {:.3} ({}) lr {:.2e} | {last_val}",
                r.loss,
                parts.join(", "),
                r.lr
            ));
        },
    )?;
    bar.finish();
    eprintln!("checkpoint: {}", last.display());
    if let Some(best) = checkpoint::best(&args.out)? {
        eprintln!("best by validation: {}", best.display());
    }
    eprintln!("metrics: {}", args.out.join("metrics.jsonl").display());
    plot(&args.out)
}

/// Draws the run's plots and names them.
pub fn plot(run: &std::path::Path) -> Result<()> {
    for p in tvve_train::plots::plot_run(run)? {
        eprintln!("plot: {}", p.display());
    }
    Ok(())
}

/// Loads the config, the training data and the validation samples, and writes the run's
/// config, vocabulary and task list.
fn load(args: &TrainArgs) -> Result<(ModelConfig, Dataset, Vec<TrainingSample>)> {
    let config = ModelConfig::resolve(&args.config)?;
    eprintln!("loading {} ...", args.data.display());
    let (data, val) = match &args.val {
        Some(dir) => {
            let data = Dataset::load(&args.data)?;
            let val = Dataset::load(dir)
                .with_context(|| format!("--val {}", dir.display()))?
                .samples;
            (data, val)
        }
        None => Dataset::load_split(&args.data, args.val_fraction)?,
    };
    data.check(&config)?;
    data.check_disjoint(&val)?;
    eprintln!(
        "{} samples, {} tasks ({}), {} words; {} validation samples ({})",
        data.samples.len(),
        data.tasks.len(),
        data.tasks.join(", "),
        data.vocabulary.len(),
        val.len(),
        match &args.val {
            Some(dir) => format!("from {}", dir.display()),
            None if val.is_empty() => "none held out".into(),
            None => format!(
                "the last {:.0} % of each task's episodes",
                100.0 * args.val_fraction
            ),
        }
    );
    tvve_train::run::write_run_files(&args.out, &config, &data.vocabulary, &data.tasks)?;
    Ok((config, data, val))
}

/// `model` with the weights of the run's latest checkpoint (stages 2 and 3 start from it).
fn from_latest(run: &std::path::Path, model: Tvve, what: &str) -> Result<Tvve> {
    let dir = checkpoint::latest(run)?
        .with_context(|| format!("{what} needs a checkpoint in {}", run.display()))?;
    eprintln!("starting from {}", dir.display());
    Ok(checkpoint::load_weights(model, &dir)?)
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

/// Stage 2: PPO on MVEP from the run's latest (stage-1) checkpoint.
fn run_ppo(args: &TrainArgs) -> Result<()> {
    if args.resume {
        bail!(
            "--stage 2 cannot --resume: its replay buffer and reward statistics are not \
             checkpointed; rerun stage 2 from the stage-1 checkpoint"
        );
    }
    let (config, data, _) = load(args)?;
    let device = args.device.burn_device()?.autodiff();
    device.seed(args.seed);
    let model = from_latest(
        &args.out,
        Tvve::new(&config, data.vocabulary.len(), &device),
        "stage 2",
    )?;
    let official = PpoOptions::official(args.steps, args.batch);
    let options = PpoOptions {
        lr: args.lr.unwrap_or(official.lr),
        seed: args.seed,
        checkpoint_every: args.checkpoint_every,
        augment: !args.no_augment,
        ..official
    };
    let progress = bar(args.steps);
    let (_, last) = train_ppo(&args.out, &config, &data, model, &options, |r| {
        progress.set_position(r.done as u64);
        progress.set_message(format!(
            "reward {:.3} (fine gap {:.3}, diversity {:.3}) ppo {:.3}",
            r.reward, r.raw_means[0], r.raw_means[5], r.loss
        ));
    })?;
    progress.finish();
    eprintln!("checkpoint: {}", last.display());
    plot(&args.out)
}

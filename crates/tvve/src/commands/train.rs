//! `tvve train`: loads the dataset, writes the run's config and vocabulary, and runs a stage
//! (1 and 3 supervised, 2 PPO) with a progress bar (ETA and current losses or rewards).

use std::time::Duration;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use indicatif::{ProgressBar, ProgressStyle};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::checkpoint;
use tvve_train::dataset::Dataset;
use tvve_train::ppo::{PpoOptions, train_ppo};
use tvve_train::train::{Stage, TrainOptions, train_supervised};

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
    let (config, data) = load(args)?;
    let device = Device::flex().autodiff();
    device.seed(args.seed);
    let mut model = Tvve::new(&config, data.vocabulary.len(), &device);
    if stage == Stage::FineTune && !args.resume {
        model = from_latest(&args.out, model, "stage 3")?;
    }
    let options = TrainOptions {
        stage,
        lr_per_sample: args.lr.unwrap_or(1.25e-5),
        seed: args.seed,
        checkpoint_every: args.checkpoint_every,
        augment: !args.no_augment,
        ..TrainOptions::stage1(args.steps, args.batch)
    };
    let bar = bar(args.steps);
    let (_, last) = train_supervised(
        &args.out,
        &config,
        &data,
        model,
        &options,
        args.resume,
        |r| {
            bar.set_position(r.done as u64);
            let parts: Vec<String> = r
                .components
                .iter()
                .map(|(n, v)| format!("{n} {v:.2}"))
                .collect();
            bar.set_message(format!(
                "loss {:.3} ({}) lr {:.2e}",
                r.loss,
                parts.join(", "),
                r.lr
            ));
        },
    )?;
    bar.finish();
    eprintln!("checkpoint: {}", last.display());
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

/// Loads the config and data and writes the run's config, vocabulary and task list.
fn load(args: &TrainArgs) -> Result<(ModelConfig, Dataset)> {
    let config = ModelConfig::resolve(&args.config)?;
    eprintln!("loading {} ...", args.data.display());
    let data = Dataset::load(&args.data)?;
    data.check(&config)?;
    eprintln!(
        "{} samples, {} tasks ({}), {} words",
        data.samples.len(),
        data.tasks.len(),
        data.tasks.join(", "),
        data.vocabulary.len()
    );
    tvve_train::run::write_run_files(&args.out, &config, &data.vocabulary, &data.tasks)?;
    Ok((config, data))
}

/// `model` with the weights of the run's latest checkpoint (stages 2 and 3 start from it).
fn from_latest(run: &std::path::Path, model: Tvve, what: &str) -> Result<Tvve> {
    let dir = checkpoint::latest(run)?
        .with_context(|| format!("{what} needs a checkpoint in {}", run.display()))?;
    eprintln!("starting from {}", dir.display());
    Ok(checkpoint::load_model_record(
        model,
        checkpoint::read_file(&dir, "model.burnpack")?,
        &dir,
    )?)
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
    let (config, data) = load(args)?;
    let device = Device::flex().autodiff();
    device.seed(args.seed);
    let model = from_latest(
        &args.out,
        Tvve::new(&config, data.vocabulary.len(), &device),
        "stage 2",
    )?;
    let official = PpoOptions::official(args.steps, args.batch);
    let options = PpoOptions {
        lr_per_sample: args.lr.unwrap_or(official.lr_per_sample),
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

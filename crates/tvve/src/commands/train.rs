//! `tvve train`: loads the dataset, writes the run's config and vocabulary, and runs a
//! supervised stage with a progress bar (ETA and current losses).

use std::time::Duration;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use indicatif::{ProgressBar, ProgressStyle};
use tvve_model::ModelConfig;
use tvve_model::pipeline::Tvve;
use tvve_train::checkpoint;
use tvve_train::dataset::Dataset;
use tvve_train::train::{Stage, TrainOptions, train_supervised};

use crate::cli::TrainArgs;

pub fn run(args: &TrainArgs) -> Result<()> {
    let stage = match args.stage {
        1 => Stage::FixedViews,
        3 => Stage::FineTune,
        2 => bail!("--stage 2 (PPO on MVEP in the pseudo-environment) is not built yet"),
        s => bail!("--stage {s}: expected 1 or 3"),
    };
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
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    std::fs::write(args.out.join("config.toml"), config.to_toml())?;
    std::fs::write(
        args.out.join("vocabulary.json"),
        serde_json::to_string_pretty(&data.vocabulary)?,
    )?;
    std::fs::write(
        args.out.join("tasks.json"),
        serde_json::to_string_pretty(&data.tasks)?,
    )?;

    let device = Device::flex().autodiff();
    device.seed(args.seed);
    let mut model = Tvve::new(&config, data.vocabulary.len(), &device);
    if stage == Stage::FineTune && !args.resume {
        // Stage 3 starts from the run's latest checkpoint (stage 1 or 2).
        let dir = checkpoint::latest(&args.out)?
            .with_context(|| format!("stage 3 needs a checkpoint in {}", args.out.display()))?;
        model = checkpoint::load_model_record(
            model,
            checkpoint::read_file(&dir, "model.burnpack")?,
            &dir,
        )?;
    }
    let options = TrainOptions {
        stage,
        lr_per_sample: args.lr,
        seed: args.seed,
        checkpoint_every: args.checkpoint_every,
        augment: !args.no_augment,
        ..TrainOptions::stage1(args.steps, args.batch)
    };
    let bar = ProgressBar::new(args.steps as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}",
        )
        .expect("valid template"),
    );
    bar.enable_steady_tick(Duration::from_millis(500));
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
    Ok(())
}

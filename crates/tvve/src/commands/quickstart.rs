//! `tvve quickstart`: from nothing to a result on the built-in simulator, CPU only — expert
//! demos for three tasks (reach_target and two multi-keyframe tasks, turn_tap and
//! toilet_seat_down, whose instructions leave at most two objects to choose from: in 15 CPU
//! minutes the policy learns where to act far sooner than which object an instruction names,
//! docs/learning.md), the three training stages of the `quick` config with held-out
//! validation, closed-loop evaluation of learned vs fixed stage-2 views, the report, and the
//! validation errors beside the success table. Each step is the same code path
//! as its own command (`sim gen`, `train`, `eval`), so the quickstart is also an end-to-end check.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;

use super::eval::{EvalArgs, run as eval};
use super::sim::gen_demos;
use super::train::run as train;
use crate::cli::{SimGenArgs, TrainArgs};

#[derive(Debug, Clone, Args)]
pub struct QuickstartArgs {
    /// Output folder: data/, run/ and report/ go here (replaced if they exist).
    #[arg(long, default_value = "out/quickstart")]
    pub out: PathBuf,
    /// Tasks, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "reach_target,turn_tap,toilet_seat_down"
    )]
    pub tasks: Vec<String>,
    /// Expert demos per task (the last 10 % are held out for validation).
    #[arg(long, default_value_t = 25)]
    pub demos: usize,
    /// Model preset or TOML file (`quick`: the small architecture at 64² views, 5x cheaper
    /// per step than `small`; docs/learning.md).
    #[arg(long, default_value = "quick")]
    pub config: String,
    /// Stage-1 steps of batch 4 (stage 3 runs a sixth as many).
    #[arg(long, default_value_t = 1500)]
    pub steps: usize,
    /// Stage-2 PPO rounds (about a second each with `quick`; 60 made the learned views beat
    /// the fixed ones where 12 did not, docs/learning.md).
    #[arg(long, default_value_t = 60)]
    pub rounds: usize,
    /// Evaluation episodes per task (one repeat).
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Seed of demos, training and evaluation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub micro: crate::cli::MicroBatchesArg,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

pub fn run(args: &QuickstartArgs) -> Result<()> {
    let start = Instant::now();
    let (data, run_dir, report) = (
        args.out.join("data"),
        args.out.join("run"),
        args.out.join("report"),
    );
    for dir in [&data, &run_dir, &report] {
        if dir.exists() {
            std::fs::remove_dir_all(dir).with_context(|| format!("clearing {}", dir.display()))?;
        }
    }
    let phase = |n: usize, what: &str| {
        eprintln!(
            "\n[{n}/5] {what} ({:.0} s so far)",
            start.elapsed().as_secs_f64()
        );
    };
    phase(1, "expert demonstrations");
    for task in &args.tasks {
        gen_demos(&SimGenArgs {
            task: task.clone(),
            episodes: args.demos,
            out: data.clone(),
            seed: args.seed,
            variation: None,
            size: 128,
            perturb: Vec::new(),
        })?;
    }
    let stage = |stage: &str, steps: usize| TrainArgs {
        config: args.config.clone(),
        data: data.clone(),
        out: run_dir.clone(),
        stage: stage.into(),
        steps,
        batch: 4,
        lr: None,
        seed: args.seed,
        checkpoint_every: steps.max(1),
        no_augment: false,
        resume: false,
        val: None,
        val_fraction: 0.1,
        // Five validations per stage (a tenth of the run is the default): each costs 2-3 s.
        val_every: (steps / 5).max(1),
        val_max: 24,
        micro: args.micro,
        device: args.device,
    };
    phase(2, "stage 1: fixed views");
    train(&stage("1", args.steps))?;
    phase(3, "stage 2: PPO on the view policy");
    train(&stage("2", args.rounds.max(1)))?;
    phase(4, "stage 3: fine-tune with the learned views");
    train(&stage("3", (args.steps / 6).max(2)))?;
    phase(5, "closed-loop evaluation: learned vs fixed views");
    eval(&EvalArgs {
        run: Some(run_dir.clone()),
        checkpoint: "latest".into(),
        policy: None,
        tasks: args.tasks.clone(),
        episodes: args.episodes,
        repeats: 1,
        views: vec!["learned".into(), "fixed".into()],
        suite: "none".into(),
        seed: args.seed,
        compare: Vec::new(),
        bounds: Vec::new(),
        json: Some(report.join("eval.json")),
        report: Some(report.clone()),
        noise_mm: None,
        noise_deg: None,
        rerun: None,
        device: args.device,
    })?;
    // The held-out errors beside the success table: what the policy gets wrong, in mm and deg.
    let rows = tvve_train::validation::last_validations(&run_dir)?;
    let mut table = tvve_train::validation::validation_table(&rows);
    if let Some((stage, step, last)) = rows.last() {
        table += &format!(
            "\nper task, stage {stage} step {step}:\n{}",
            tvve_train::validation::per_task_table(last)
        );
    }
    eprintln!("\nheld-out validation (episodes no demo of training comes from):\n{table}");
    std::fs::write(report.join("validation.md"), &table)
        .with_context(|| format!("writing {}", report.join("validation.md").display()))?;
    eprintln!(
        "\nquickstart done in {:.1} min: report {}",
        start.elapsed().as_secs_f64() / 60.0,
        report.join("report.md").display()
    );
    Ok(())
}

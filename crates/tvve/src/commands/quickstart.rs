//! `tvve quickstart`: from nothing to a result on the built-in simulator, CPU only — expert
//! demos for three tasks, the three training stages of the `small` config (briefly), closed-loop
//! evaluation of learned vs fixed stage-2 views, and the report. Each step is the same code path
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
        default_value = "reach_target,push_buttons,close_drawer"
    )]
    pub tasks: Vec<String>,
    /// Expert demos per task.
    #[arg(long, default_value_t = 20)]
    pub demos: usize,
    /// Stage-1 steps (stage 2 runs a sixth as many rounds, stage 3 a third as many steps).
    #[arg(long, default_value_t = 150)]
    pub steps: usize,
    /// Evaluation episodes per task (one repeat).
    #[arg(long, default_value_t = 5)]
    pub episodes: usize,
    /// Seed of demos, training and evaluation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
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
    let stage = |stage: &str, steps: usize, lr: f64| TrainArgs {
        config: "small".into(),
        data: data.clone(),
        out: run_dir.clone(),
        stage: stage.into(),
        steps,
        batch: 4,
        lr: Some(lr),
        seed: args.seed,
        checkpoint_every: steps.max(1),
        no_augment: false,
        resume: false,
    };
    phase(2, "stage 1: fixed views");
    train(&stage("1", args.steps, 1e-4))?;
    phase(3, "stage 2: PPO on the view policy");
    train(&stage("2", (args.steps / 6).max(2), 2e-6))?;
    phase(4, "stage 3: fine-tune with the learned views");
    train(&stage("3", (args.steps / 3).max(2), 5e-5))?;
    phase(5, "closed-loop evaluation: learned vs fixed views");
    eval(&EvalArgs {
        run: Some(run_dir.clone()),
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
    })?;
    eprintln!(
        "\nquickstart done in {:.1} min: report {}",
        start.elapsed().as_secs_f64() / 60.0,
        report.join("report.md").display()
    );
    Ok(())
}

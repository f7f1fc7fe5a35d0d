//! `tvve sim ...`: the simulator's commands over `tvve-sim` (`tvve bench sim` is in `bench/`).

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use tvve::demos::{DemoRequest, generate_demos, task_named};
use tvve_data::{RgbImage, write_rgb_png};
use tvve_sim::task::{Task, all_tasks, expand_task_names, suite};
use tvve_sim::{Env, EnvOptions, Perturbation};

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// List the tasks with their variations and an example instruction.
    Tasks(SimTasksArgs),
    /// Generate expert demonstrations in RLBench's format (PerAct layout:
    /// OUT/TASK/all_variations/episodes/episodeN). Failed expert runs are skipped and retried
    /// with the next seed, as RLBench's generator does.
    Gen(SimGenArgs),
    /// Write the five camera images (RGB, depth, mask) of a task's initial scene.
    Show(SimShowArgs),
}

impl SimCommand {
    /// Runs the simulator command.
    pub fn run(&self) -> Result<()> {
        match self {
            SimCommand::Tasks(args) => tasks(args),
            SimCommand::Gen(args) => gen_demos(args),
            SimCommand::Show(args) => show(args),
        }
    }
}

#[derive(Debug, Args)]
pub struct SimTasksArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SimGenArgs {
    /// Task name (see `tvve sim tasks`), comma-separated names, or a suite: `paper18` (the
    /// paper's 18 RLBench tasks) or `all`.
    #[arg(long)]
    pub task: String,
    /// Number of episodes (per task).
    #[arg(long)]
    pub episodes: usize,
    /// Output dataset root.
    #[arg(long)]
    pub out: PathBuf,
    /// First seed; episode i uses the i-th successful seed from here.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Variation (default: cycle through all).
    #[arg(long)]
    pub variation: Option<usize>,
    /// Camera image size.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Colosseum-style perturbations, comma-separated: light_color, table_color, table_texture,
    /// background_texture, distractor, camera_pose (or `all`). Each is drawn from the seed.
    #[arg(long, value_delimiter = ',')]
    pub perturb: Vec<String>,
    /// Write only shard I of N (0 <= I < N): episode numbers I, I + N, ... from seeds
    /// SEED + I, SEED + I + N, ...; the N shards fill one dataset without collisions, on any
    /// machines (docs/simulator.md).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<tvve_eval::spec::Shard>,
}

#[derive(Debug, Args)]
pub struct SimShowArgs {
    /// Task name.
    #[arg(long)]
    pub task: String,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Variation.
    #[arg(long, default_value_t = 0)]
    pub variation: usize,
    /// Camera image size.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    /// Colosseum-style perturbations, comma-separated: light_color, table_color, table_texture,
    /// background_texture, distractor, camera_pose (or `all`). Each is drawn from the seed.
    #[arg(long, value_delimiter = ',')]
    pub perturb: Vec<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// The task called `name`, or an error listing the tasks.
pub(crate) fn task(name: &str) -> Result<Box<dyn Task>> {
    Ok(task_named(name)?)
}

/// The `--perturb` list as factors (`all` for every one).
fn perturbations(names: &[String]) -> Result<Vec<Perturbation>> {
    let mut out = Vec::new();
    for n in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        if n == "all" {
            out.extend(Perturbation::ALL);
            continue;
        }
        out.push(Perturbation::from_name(n).ok_or_else(|| {
            let names: Vec<_> = Perturbation::ALL.iter().map(|p| p.name()).collect();
            anyhow!(
                "--perturb {n:?}: unknown factor; factors: {}, all",
                names.join(", ")
            )
        })?);
    }
    Ok(out)
}

/// `tvve sim tasks [--json]`.
pub fn tasks(args: &SimTasksArgs) -> Result<()> {
    let list: Vec<_> = all_tasks()
        .iter()
        .map(|t| json!({"name": t.name(), "suite": suite(t.name()), "variations": t.variations(), "example_instruction": t.instructions(0)[0]}))
        .collect();
    let factors: Vec<_> = Perturbation::ALL.iter().map(|p| p.name()).collect();
    if args.json {
        println!("{}", json!({"tasks": list, "perturbations": factors}));
    } else {
        for t in all_tasks() {
            eprintln!(
                "{:<28} {:<8} {} variations   e.g. \"{}\"",
                t.name(),
                suite(t.name()),
                t.variations(),
                t.instructions(0)[0]
            );
        }
    }
    Ok(())
}

/// `tvve sim gen --task T --episodes N --out DIR [--seed S] [--variation V]`; `T` may be a
/// comma-separated list or a suite (`paper18`, `all`), each task written beside the others.
pub fn gen_demos(args: &SimGenArgs) -> Result<()> {
    let names = expand_task_names(&args.task.split(',').collect::<Vec<_>>());
    if names.len() == 1 {
        return gen_task(args, &names[0]);
    }
    for name in &names {
        task(name)?;
    }
    for name in &names {
        gen_task(args, name)?;
    }
    Ok(())
}

/// `tvve sim gen` for one task, with a progress bar.
fn gen_task(args: &SimGenArgs, name: &str) -> Result<()> {
    let request = DemoRequest {
        task: name.to_string(),
        episodes: args.episodes,
        out: args.out.clone(),
        seed: args.seed,
        variation: args.variation,
        options: EnvOptions {
            image_size: args.size,
            perturbations: perturbations(&args.perturb)?,
            ..EnvOptions::default()
        },
        shard: args.shard,
    };
    let bar = ProgressBar::new(args.episodes as u64).with_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} episodes ({eta})")
            .map_err(|e| anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    bar.set_message(format!("generating {name}"));
    let summary = generate_demos(&request, &mut |_| bar.inc(1))?;
    bar.finish_and_clear();
    let seeds = match summary.stride {
        1 => format!("seeds {}..{}", summary.seeds.start, summary.seeds.end),
        n => format!(
            "seeds {}, {}, ... below {} (shard {})",
            summary.seeds.start,
            summary.seeds.start + n,
            summary.seeds.end,
            args.shard.map(|s| s.to_string()).unwrap_or_default()
        ),
    };
    eprintln!(
        "wrote {} episodes of {name} to {} ({seeds}, {} expert failures skipped)",
        summary.written,
        args.out.display(),
        summary.skipped
    );
    Ok(())
}

/// `tvve sim show --task T --seed S --out DIR`.
pub fn show(args: &SimShowArgs) -> Result<()> {
    let mut env = Env::new(
        task(&args.task)?,
        args.seed,
        args.variation,
        EnvOptions {
            image_size: args.size,
            perturbations: perturbations(&args.perturb)?,
            ..EnvOptions::default()
        },
    )?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let frame = env.observe()?;
    for (name, img) in &frame.images {
        let valid: Vec<f32> = img
            .depth
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .collect();
        let (lo, hi) = valid
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &d| (a.min(d), b.max(d)));
        let grey = |d: f32| {
            if d.is_finite() {
                (255.0 - 215.0 * (d - lo) / (hi - lo).max(1e-6)) as u8
            } else {
                0
            }
        };
        let depth: Vec<u8> = img.depth.iter().flat_map(|&d| [grey(d); 3]).collect();
        let mask: Vec<u8> = img
            .mask
            .iter()
            .flat_map(|&m| {
                let h = m.wrapping_mul(2_654_435_761);
                [(h >> 24) as u8, (h >> 16) as u8, (h >> 8) as u8]
            })
            .collect();
        for (kind, data) in [("rgb", img.rgb.clone()), ("depth", depth), ("mask", mask)] {
            let path = args.out.join(format!("{name}_{kind}.png"));
            write_rgb_png(
                &path,
                &RgbImage {
                    width: img.width,
                    height: img.height,
                    data,
                },
            )?;
        }
    }
    eprintln!(
        "{} seed {} variation {}: \"{}\" -> {}",
        args.task,
        args.seed,
        args.variation,
        env.task().instructions(args.variation)[0],
        args.out.display()
    );
    Ok(())
}

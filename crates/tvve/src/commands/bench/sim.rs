//! `tvve bench sim [--json]`: the simulator's speed, control steps per second with the five
//! cameras rendered, against the DESIGN budget of 100 steps/s.

use std::time::Instant;

use anyhow::{Result, anyhow};
use clap::Args;
use serde_json::json;
use tvve_data::write_episode;
use tvve_sim::task::expand_task_names;
use tvve_sim::{EnvOptions, record_expert};

use crate::commands::sim::task;

#[derive(Debug, Args)]
pub struct BenchSimArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Task to play, comma-separated tasks, or a suite (`paper18`, `all`): each is timed and the
    /// slowest reported (its fields at the top level of `--json`, every task under `tasks`).
    #[arg(long, default_value = "pick_and_lift")]
    pub task: String,
    /// Episodes to time.
    #[arg(long, default_value_t = 3)]
    pub episodes: usize,
}

/// `tvve bench sim [--json]`.
pub fn run(args: &BenchSimArgs) -> Result<()> {
    let names = expand_task_names(&args.task.split(',').collect::<Vec<_>>());
    for name in &names {
        task(name)?;
    }
    // A warm-up run, not timed: the first rendered episode pays for first-touch allocations of
    // the rasteriser's buffers, which would otherwise be charged to whichever task comes first.
    if let Some(first) = names.first() {
        record_expert(task(first)?, 0, 0, EnvOptions::default())?;
    }
    let mut reports = Vec::with_capacity(names.len());
    for name in &names {
        let report = bench_task(name, args.episodes)?;
        eprintln!(
            "{name}: {} control steps: {:.0} steps/s with 5 cameras of 128 px ({:.2} ms rendering per step); one demo generated and written in {:.2} s",
            report["steps"],
            report["steps_per_s"].as_f64().unwrap_or(0.0),
            report["render_ms_per_step"].as_f64().unwrap_or(0.0),
            report["episode_gen_s"].as_f64().unwrap_or(0.0),
        );
        reports.push(report);
    }
    // The slowest task is the one a budget of steps per second is about; its fields stay at the
    // top level so a one-task call reads as before.
    let slowest = reports
        .iter()
        .min_by(|a, b| {
            let rate = |r: &serde_json::Value| r["steps_per_s"].as_f64().unwrap_or(0.0);
            rate(a).total_cmp(&rate(b))
        })
        .cloned()
        .ok_or_else(|| anyhow!("--task {:?} names no task", args.task))?;
    if names.len() > 1 {
        eprintln!(
            "slowest: {} at {:.0} steps/s",
            slowest["task"].as_str().unwrap_or("?"),
            slowest["steps_per_s"].as_f64().unwrap_or(0.0)
        );
    }
    if args.json {
        let mut doc = slowest.clone();
        if names.len() > 1 {
            doc["tasks"] = json!(reports);
        }
        println!("{doc}");
    }
    Ok(())
}

/// Steps per second of `episodes` expert runs of one task, blind and with the five cameras.
fn bench_task(name: &str, episodes: usize) -> Result<serde_json::Value> {
    let blind = EnvOptions::blind();
    let rendered = EnvOptions::default();
    let (mut steps, mut t_blind, mut t_render) = (0usize, 0.0, 0.0);
    for seed in 0..episodes as u64 {
        let t = Instant::now();
        let run = record_expert(task(name)?, seed, 0, blind.clone())?;
        t_blind += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let run_r = record_expert(task(name)?, seed, 0, rendered.clone())?;
        t_render += t.elapsed().as_secs_f64();
        steps += run_r.record.demo.observations.len();
        debug_assert_eq!(
            run.record.demo.observations.len(),
            run_r.record.demo.observations.len()
        );
    }
    let dir = std::env::temp_dir().join(format!("tvve-bench-sim-{}", std::process::id()));
    let t = Instant::now();
    let run = record_expert(task(name)?, 0, 0, rendered)?;
    write_episode(&dir, &run.record)?;
    let episode_gen_s = t.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    let steps = steps.max(1);
    Ok(json!({
        "task": name, "episodes": episodes, "steps": steps, "cameras": tvve_sim::SIM_CAMERAS.len(), "image_size": 128,
        "steps_per_s": steps as f64 / t_render, "render_ms_per_step": (t_render - t_blind) / steps as f64 * 1e3,
        "physics_and_planning_ms_per_step": t_blind / steps as f64 * 1e3, "episode_gen_s": episode_gen_s,
        "threads": 1,
    }))
}

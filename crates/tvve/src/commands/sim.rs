//! `tvve sim ...` and `tvve bench sim`: the simulator's commands over `tvve-sim`.

use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;
use tvve_data::{RgbImage, write_episode, write_rgb_png};
use tvve_sim::task::{Task, all_tasks, expand_task_names, suite, task_by_name};
use tvve_sim::{EVAL_SEED_BASE, Env, EnvOptions, Perturbation, is_training_seed, record_expert};

use crate::cli::{BenchSimArgs, SimGenArgs, SimShowArgs, SimTasksArgs};

fn task(name: &str) -> Result<Box<dyn Task>> {
    task_by_name(name).ok_or_else(|| {
        let names: Vec<_> = all_tasks().iter().map(|t| t.name()).collect();
        anyhow!("unknown task {name:?}; tasks: {}", names.join(", "))
    })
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

/// `tvve sim gen` for one task.
fn gen_task(args: &SimGenArgs, name: &str) -> Result<()> {
    let args = &SimGenArgs {
        task: name.to_string(),
        perturb: args.perturb.clone(),
        out: args.out.clone(),
        ..*args
    };
    let t = task(&args.task)?;
    if let Some(v) = args.variation
        && v >= t.variations()
    {
        bail!(
            "--variation {v}: {} has variations 0..{}",
            args.task,
            t.variations()
        );
    }
    if !is_training_seed(args.seed.saturating_add(20 * args.episodes as u64)) {
        bail!(
            "--seed {}: training demos use seeds below {EVAL_SEED_BASE} (evaluation seeds start there)",
            args.seed
        );
    }
    let bar = ProgressBar::new(args.episodes as u64).with_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} episodes ({eta})")
            .map_err(|e| anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    bar.set_message(format!("generating {}", args.task));
    let options = EnvOptions {
        image_size: args.size,
        perturbations: perturbations(&args.perturb)?,
        ..EnvOptions::default()
    };
    // Seeds run in parallel batches; successes are accepted in seed order, so the dataset is
    // the same whatever the thread count. Each run writes into a scratch folder that is renamed
    // to its episode number once accepted (PNG encoding, the slow part, runs in parallel too).
    let episodes_dir = args.out.join(&args.task).join("all_variations/episodes");
    std::fs::create_dir_all(&episodes_dir)
        .with_context(|| format!("creating {}", episodes_dir.display()))?;
    let batch = rayon::current_num_threads().max(1) as u64;
    let (mut written, mut seed, mut skipped) = (0usize, args.seed, 0usize);
    while written < args.episodes {
        let seeds: Vec<u64> = (seed..seed + batch).collect();
        seed += batch;
        let results: Vec<(u64, Result<bool>)> = seeds
            .par_iter()
            .map(|&s| {
                let variation = args
                    .variation
                    .unwrap_or(((s - args.seed) % t.variations() as u64) as usize);
                let run = task(&args.task)
                    .and_then(|t| Ok(record_expert(t, s, variation, options.clone())?));
                let ok = match run {
                    Ok(run) if run.success => {
                        let dir = episodes_dir.join(format!(".seed{s}"));
                        write_episode(&dir, &run.record)
                            .with_context(|| format!("writing {}", dir.display()))
                            .map(|()| true)
                    }
                    _ => Ok(false),
                };
                (s, ok)
            })
            .collect();
        for (s, ok) in results {
            let scratch = episodes_dir.join(format!(".seed{s}"));
            if ok? && written < args.episodes {
                let dir = episodes_dir.join(format!("episode{written}"));
                let _ = std::fs::remove_dir_all(&dir);
                std::fs::rename(&scratch, &dir).with_context(|| {
                    format!("renaming {} to {}", scratch.display(), dir.display())
                })?;
                written += 1;
                bar.inc(1);
            } else {
                let _ = std::fs::remove_dir_all(&scratch);
                skipped += usize::from(written < args.episodes);
            }
        }
        if skipped > 10 * args.episodes.max(1) {
            bail!("the expert failed on {skipped} seeds");
        }
    }
    bar.finish_and_clear();
    eprintln!(
        "wrote {written} episodes of {} to {} (seeds {}..{seed}, {skipped} expert failures skipped)",
        args.task,
        args.out.display(),
        args.seed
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

/// `tvve bench sim [--json]`.
pub fn bench(args: &BenchSimArgs) -> Result<()> {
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

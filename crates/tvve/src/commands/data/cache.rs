//! `tvve data cache DIR --out FILE`: decode every episode of a task into training samples once
//! and write them as a memory-mapped sample cache; then time loading it back against the decode,
//! the number the cache exists for.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::json;
use tvve_data::{
    CollisionLabelFrame, Episode, EpisodeRef, SampleCache, SampleOptions, TrainingSample,
    discover_episodes, episode_samples, write_cache,
};

#[derive(Debug, Args)]
pub struct DataCacheArgs {
    /// Dataset root.
    pub dir: PathBuf,
    /// Output cache file (one task: the dataset's only one, or `--task`).
    #[arg(long, conflicts_with = "out_dir", required_unless_present = "out_dir")]
    pub out: Option<PathBuf>,
    /// Write one `<task>.tvvecache` per task into this folder instead.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Only this task.
    #[arg(long)]
    pub task: Option<String>,
    /// Which frame's ignore_collisions labels the action into a keyframe.
    #[arg(long, value_enum, default_value_t = CollisionFrameArg::BeforeKeyframe)]
    pub collision_frame: CollisionFrameArg,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CollisionFrameArg {
    /// The frame before the keyframe: the flag of the motion into it (PerAct; RVT-2's GitHub
    /// issue NVlabs/RVT#91).
    BeforeKeyframe,
    /// The keyframe itself (ARP).
    AtKeyframe,
    /// The observation frame.
    AtObservation,
}

pub fn cache(args: &DataCacheArgs) -> Result<()> {
    let mut by_task: BTreeMap<String, Vec<EpisodeRef>> = BTreeMap::new();
    for r in discover_episodes(&args.dir)? {
        by_task.entry(r.task.clone()).or_default().push(r);
    }
    if let Some(task) = &args.task {
        by_task.retain(|t, _| t == task);
        if by_task.is_empty() {
            bail!("--task {task}: no such task in {}", args.dir.display());
        }
    }
    if by_task.is_empty() {
        bail!("no episodes found in {}", args.dir.display());
    }
    let outputs: Vec<(String, PathBuf)> = match (&args.out, &args.out_dir) {
        (Some(file), _) => {
            if by_task.len() > 1 {
                let names: Vec<_> = by_task.keys().cloned().collect();
                bail!(
                    "{} holds {} tasks ({}): pick one with --task, or use --out-dir",
                    args.dir.display(),
                    names.len(),
                    names.join(", ")
                );
            }
            vec![(
                by_task.keys().next().cloned().unwrap_or_default(),
                file.clone(),
            )]
        }
        (None, Some(dir)) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            by_task
                .keys()
                .map(|t| (t.clone(), dir.join(format!("{t}.tvvecache"))))
                .collect()
        }
        (None, None) => bail!("give --out FILE or --out-dir DIR"),
    };
    let options = SampleOptions {
        collision_frame: match args.collision_frame {
            CollisionFrameArg::BeforeKeyframe => CollisionLabelFrame::BeforeKeyframe,
            CollisionFrameArg::AtKeyframe => CollisionLabelFrame::AtKeyframe,
            CollisionFrameArg::AtObservation => CollisionLabelFrame::AtObservation,
        },
        ..SampleOptions::default()
    };
    let mut reports = Vec::new();
    for (task, out) in outputs {
        reports.push(cache_task(&task, &by_task[&task], &out, &options)?);
    }
    let report = json!({"tasks": reports});
    if args.json {
        println!("{report}");
    }
    Ok(())
}

fn cache_task(
    task: &str,
    episodes: &[EpisodeRef],
    out: &Path,
    options: &SampleOptions,
) -> Result<serde_json::Value> {
    let bar = ProgressBar::new(episodes.len() as u64).with_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} episodes ({eta})")
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .progress_chars("=> "),
    );
    bar.set_message(format!("decoding {task}"));
    let t = Instant::now();
    let per_episode: Vec<Vec<TrainingSample>> = episodes
        .par_iter()
        .map(|r| {
            let samples = Episode::open(&r.dir).and_then(|ep| episode_samples(&ep, task, options));
            bar.inc(1);
            samples.with_context(|| format!("episode {}", r.dir.display()))
        })
        .collect::<Result<_>>()?;
    let decode_s = t.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let samples: Vec<TrainingSample> = per_episode.into_iter().flatten().collect();
    let bytes = write_cache(out, &samples)?;
    // The same samples back from the cache, on the same threads: open (map + checksum + index)
    // and decode every sample into a per-thread buffer, as a training loop reads them.
    let t = Instant::now();
    let cache = SampleCache::open(out)?;
    let points: usize = (0..cache.len())
        .into_par_iter()
        .map_init(TrainingSample::default, |buf, i| {
            cache.read_into(i, buf).map(|()| buf.cloud.len())
        })
        .sum::<Result<usize, _>>()?;
    let load_s = t.elapsed().as_secs_f64();
    let expected: usize = samples.iter().map(|s| s.cloud.len()).sum();
    if cache.len() != samples.len() || points != expected {
        bail!(
            "{}: wrote {} samples ({expected} points), read back {} ({points} points)",
            out.display(),
            samples.len(),
            cache.len()
        );
    }
    let speedup = decode_s / load_s.max(1e-9);
    eprintln!(
        "{task}: {} samples from {} episodes -> {} ({:.1} MB); decoding PNGs {:.3} s, loading the cache {:.4} s ({speedup:.0}x faster)",
        samples.len(),
        episodes.len(),
        out.display(),
        bytes as f64 / 1e6,
        decode_s,
        load_s
    );
    Ok(json!({
        "task": task, "file": out.display().to_string(), "episodes": episodes.len(), "samples": samples.len(),
        "bytes": bytes, "decode_s": decode_s, "load_s": load_s, "speedup": speedup,
        "threads": rayon::current_num_threads(),
    }))
}

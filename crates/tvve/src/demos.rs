//! Expert demonstrations of one task in RLBench's format (PerAct layout:
//! `OUT/TASK/all_variations/episodes/episodeN`), recorded by the built-in simulator's scripted
//! experts as RLBench's generator does: a seed whose expert run fails is skipped and the next
//! one tried. `tvve sim gen` and the quickstart both call [`generate_demos`].
//!
//! A shard `I/N` of a request ([`DemoRequest::shard`]) tries the seeds `seed + I`, `seed + I +
//! N`, ... and writes the episode numbers `I`, `I + N`, ...: the shards of one request use
//! disjoint seeds and fill disjoint episode folders of one dataset, so they can run on any
//! machines into the same folder (or into copies merged later) without collisions. Which seeds
//! a shard uses depends on its own experts' failures only. One shard (`0/1`, or none) is the
//! unsharded request.

use std::ops::Range;
use std::path::PathBuf;

use rayon::prelude::*;
use tvve_data::write_episode;
use tvve_eval::spec::Shard;
use tvve_sim::task::{Task, all_tasks, task_by_name};
use tvve_sim::{EVAL_SEED_BASE, EnvOptions, is_training_seed, record_expert};

use crate::PipelineError;

/// Which demonstrations to write.
#[derive(Debug, Clone)]
pub struct DemoRequest {
    /// Task name (see `tvve sim tasks`).
    pub task: String,
    /// Episodes to write.
    pub episodes: usize,
    /// The dataset root the task's folder goes under.
    pub out: PathBuf,
    /// First seed; episode i uses the i-th seed from here whose expert run succeeds.
    pub seed: u64,
    /// The variation of every episode; `None` cycles through the task's variations by seed.
    pub variation: Option<usize>,
    /// Camera image size, perturbations and the rest of the simulator's options.
    pub options: EnvOptions,
    /// Write only this shard's episodes (see the module comment); all of them when `None`.
    pub shard: Option<Shard>,
}

/// What [`generate_demos`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DemoSummary {
    /// Episodes written.
    pub written: usize,
    /// The span of seeds tried (every `stride`-th from its start).
    pub seeds: Range<u64>,
    /// Seeds apart between two tries (the shard count; 1 unsharded).
    pub stride: u64,
    /// Seeds whose expert run failed, skipped.
    pub skipped: usize,
}

/// The simulator task called `name`, or an error listing the tasks.
pub fn task_named(name: &str) -> Result<Box<dyn Task>, PipelineError> {
    task_by_name(name).ok_or_else(|| {
        let names: Vec<_> = all_tasks().iter().map(|t| t.name()).collect();
        PipelineError::Request(format!(
            "unknown task {name:?}; tasks: {}",
            names.join(", ")
        ))
    })
}

/// Writes the request's episodes, calling `on_written` with the count after each one.
///
/// Seeds run in parallel batches; successes are accepted in seed order, so the dataset is the
/// same whatever the thread count. Each run writes into a scratch folder that is renamed to its
/// episode number once accepted (PNG encoding, the slow part, runs in parallel too).
pub fn generate_demos(
    request: &DemoRequest,
    on_written: &mut impl FnMut(usize),
) -> Result<DemoSummary, PipelineError> {
    let t = task_named(&request.task)?;
    if let Some(v) = request.variation
        && v >= t.variations()
    {
        return Err(PipelineError::Request(format!(
            "--variation {v}: {} has variations 0..{}",
            request.task,
            t.variations()
        )));
    }
    if !is_training_seed(request.seed.saturating_add(20 * request.episodes as u64)) {
        return Err(PipelineError::Request(format!(
            "--seed {}: training demos use seeds below {EVAL_SEED_BASE} (evaluation seeds start there)",
            request.seed
        )));
    }
    let episodes_dir = request
        .out
        .join(&request.task)
        .join("all_variations/episodes");
    std::fs::create_dir_all(&episodes_dir)
        .map_err(|e| PipelineError::io("creating", &episodes_dir, e))?;
    let shard = request.shard.unwrap_or(Shard::WHOLE);
    let stride = shard.count() as u64;
    // This shard's episode numbers: `index`, `index + count`, ... below `episodes`.
    let mine = shard.share_of(request.episodes);
    let number = |j: usize| shard.index() + j * shard.count();
    let batch = rayon::current_num_threads().max(1) as u64;
    let first = request.seed + shard.index() as u64;
    let (mut written, mut seed, mut skipped) = (0usize, first, 0usize);
    while written < mine {
        let seeds: Vec<u64> = (0..batch).map(|k| seed + k * stride).collect();
        seed += batch * stride;
        let results: Vec<(u64, Result<bool, PipelineError>)> = seeds
            .par_iter()
            .map(|&s| {
                let variation = request
                    .variation
                    .unwrap_or(((s - request.seed) % t.variations() as u64) as usize);
                let run = task_named(&request.task)
                    .and_then(|t| Ok(record_expert(t, s, variation, request.options.clone())?));
                let ok = match run {
                    Ok(run) if run.success => {
                        let dir = episodes_dir.join(format!(".seed{s}"));
                        write_episode(&dir, &run.record)
                            .map_err(|e| PipelineError::io("writing", &dir, e))
                            .map(|()| true)
                    }
                    _ => Ok(false),
                };
                (s, ok)
            })
            .collect();
        for (s, ok) in results {
            let scratch = episodes_dir.join(format!(".seed{s}"));
            if ok? && written < mine {
                let dir = episodes_dir.join(format!("episode{}", number(written)));
                let _ = std::fs::remove_dir_all(&dir);
                std::fs::rename(&scratch, &dir).map_err(|e| PipelineError::Io {
                    path: format!("renaming {} to {}", scratch.display(), dir.display()),
                    message: e.to_string(),
                })?;
                written += 1;
                on_written(written);
            } else {
                let _ = std::fs::remove_dir_all(&scratch);
                skipped += usize::from(written < mine);
            }
        }
        if skipped > 10 * mine.max(1) {
            return Err(PipelineError::Request(format!(
                "the expert failed on {skipped} seeds"
            )));
        }
    }
    Ok(DemoSummary {
        written,
        seeds: first..seed,
        stride,
        skipped,
    })
}

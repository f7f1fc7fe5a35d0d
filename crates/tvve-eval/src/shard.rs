//! Sharded evaluation for batch schedulers: shard `I/N` plays every `N`-th episode of the
//! unsharded order (task, repeat, episode; per suite condition), starting at `I`, and keeps the
//! raw episode results; [`merge`] puts the shards' episodes back in that order and summarises
//! them with the same code as an unsharded run, so the merged report is the unsharded one. The
//! split depends on the options alone (an episode's scene comes from its seed, not from which
//! shard plays it), so shards may run anywhere, in any order.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::episode::EpisodeResult;
use crate::evaluate::{ConditionEpisodes, EvalOptions, EvalReport, episode_specs, report_of};
pub use crate::spec::Shard;
use crate::{EvalError, Suite};

/// What a shard ran: the options every shard of one evaluation shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardPlan {
    /// Episodes per task and repeat.
    pub episodes: usize,
    /// Repeats.
    pub repeats: usize,
    /// Evaluation seed offset.
    pub seed: u64,
    /// Camera image size.
    pub image_size: usize,
    /// The suite's name (as `--suite` takes it).
    pub suite: String,
}

impl ShardPlan {
    /// The plan of `options` under `suite`.
    pub fn of(options: &EvalOptions, suite: Suite) -> Self {
        ShardPlan {
            episodes: options.episodes,
            repeats: options.repeats,
            seed: options.seed,
            image_size: options.image_size,
            suite: suite.name(),
        }
    }
}

/// One policy (and view mode) of a shard: its raw episodes per suite condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardEntry {
    /// The entry's label in tables (as the unsharded run gives it).
    pub label: String,
    /// The policy's description.
    pub policy: String,
    /// Stage-2 views (`-` for non-model policies).
    pub views: String,
    /// Its task names, in the unsharded order.
    pub tasks: Vec<String>,
    /// Episodes per condition, in suite order.
    pub conditions: Vec<ConditionEpisodes>,
}

/// The file one shard writes (`tvve eval --shard I/N --json FILE`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardFile {
    /// Which shard this is.
    pub shard: Shard,
    /// The evaluation it is a part of.
    pub plan: ShardPlan,
    /// Every evaluated policy, in command-line order.
    pub entries: Vec<ShardEntry>,
    /// Top-level fields the command adds to its JSON document beside the reports (such as
    /// the expert's action noise), for the merged document to carry.
    #[serde(default)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// The reports of the unsharded evaluation, by entry label, from all of its shards (each
/// exactly once, in any order). Every shard must have the same plan and entries; their
/// episodes must be exactly the unsharded run's.
pub fn merge(files: &[ShardFile]) -> Result<Vec<(String, EvalReport)>, EvalError> {
    let bad = |m: String| EvalError::option("eval merge", m);
    let first = files
        .first()
        .ok_or_else(|| bad("no shard files given".into()))?;
    let count = first.shard.count();
    let mut seen = vec![false; count];
    for f in files {
        if f.shard.count() != count {
            return Err(bad(format!(
                "shard {} is of {} shards, shard {} of {count}",
                f.shard,
                f.shard.count(),
                first.shard
            )));
        }
        if f.plan != first.plan || f.extra != first.extra {
            return Err(bad(format!(
                "shard {} ran other options than shard {} (tasks, episodes, repeats, seed, \
                 image size, suite or expert noise differ)",
                f.shard, first.shard
            )));
        }
        let labels = |f: &ShardFile| {
            let entry = |e: &ShardEntry| format!("{} on {}", e.label, e.tasks.join(","));
            f.entries.iter().map(entry).collect::<Vec<_>>()
        };
        if labels(f) != labels(first) {
            return Err(bad(format!(
                "shard {} evaluated {:?}, shard {} {:?}",
                f.shard,
                labels(f),
                first.shard,
                labels(first)
            )));
        }
        if std::mem::replace(&mut seen[f.shard.index()], true) {
            return Err(bad(format!("shard {} is given twice", f.shard)));
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(bad(format!("shard {missing}/{count} is missing")));
    }
    let suite = Suite::parse(&first.plan.suite)?;
    let mut reports = Vec::new();
    for (e, entry) in first.entries.iter().enumerate() {
        let options = EvalOptions {
            tasks: entry.tasks.clone(),
            episodes: first.plan.episodes,
            repeats: first.plan.repeats,
            seed: first.plan.seed,
            image_size: first.plan.image_size,
            ..EvalOptions::default()
        };
        let specs = episode_specs(&options)?;
        let position: BTreeMap<(&str, usize, usize), usize> = specs
            .iter()
            .enumerate()
            .map(|(at, s)| ((s.task.as_str(), s.repeat, s.index), at))
            .collect();
        let mut conditions = Vec::new();
        for (c, condition) in entry.conditions.iter().enumerate() {
            let mut episodes: Vec<EpisodeResult> = Vec::with_capacity(specs.len());
            for f in files {
                let theirs = f.entries[e].conditions.get(c).ok_or_else(|| {
                    bad(format!(
                        "shard {} lacks condition {}",
                        f.shard, condition.label
                    ))
                })?;
                episodes.extend(theirs.episodes.iter().cloned());
            }
            let mut placed = Vec::with_capacity(episodes.len());
            for r in episodes {
                let key = (r.spec.task.as_str(), r.spec.repeat, r.spec.index);
                let at = position
                    .get(&key)
                    .copied()
                    .filter(|&at| specs[at] == r.spec);
                let at = at.ok_or_else(|| {
                    bad(format!(
                        "{}: an episode ({} seed {}) that the options do not contain",
                        entry.label, r.spec.task, r.spec.seed
                    ))
                })?;
                placed.push((at, r));
            }
            placed.sort_by_key(|(at, _)| *at);
            let in_order: Vec<usize> = placed.iter().map(|(at, _)| *at).collect();
            if in_order != (0..specs.len()).collect::<Vec<_>>() {
                return Err(bad(format!(
                    "{} ({}): the shards hold {} episodes, the options {} (or some twice)",
                    entry.label,
                    condition.label,
                    in_order.len(),
                    specs.len()
                )));
            }
            conditions.push(ConditionEpisodes {
                label: condition.label.clone(),
                episodes: placed.into_iter().map(|(_, r)| r).collect(),
            });
        }
        let report = report_of(&conditions, &options, &entry.policy, &entry.views, suite);
        reports.push((entry.label.clone(), report));
    }
    Ok(reports)
}

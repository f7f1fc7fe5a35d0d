//! Tasks x episodes x repeats, and their summary. Episode `k` of repeat `r` plays scene seed
//! [`eval_seed`]`(seed + 100000 r + k)`: disjoint from every training seed, the same for every
//! policy and condition (so comparisons are paired), and a function of the options alone (so
//! the same options give the same table). Variation and instruction phrasing derive from the
//! scene seed. Success rates are percentages; std is over repeats (sample std, n - 1).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use tvve_geom::{SceneBounds, SeededRng};
use tvve_plot::quantile;
use tvve_sim::task::task_by_name;
use tvve_sim::{EnvOptions, Perturbation, eval_seed};

use crate::episode::{EpisodeResult, Outcome, run_episode};
use crate::policy::Policy;
use crate::spec::{EpisodeSpec, Shard};
use crate::{EvalError, Suite};

/// Seeds between repeats (so repeats never share a scene).
const REPEAT_STRIDE: u64 = 100_000;

/// What to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    /// Task names.
    pub tasks: Vec<String>,
    /// Episodes per task and repeat (RLBench: 25).
    pub episodes: usize,
    /// Repeats (mean +- std over them).
    pub repeats: usize,
    /// Offset into the evaluation seeds.
    pub seed: u64,
    /// Camera image size.
    pub image_size: usize,
    /// Workspace bounds.
    pub bounds: SceneBounds,
    /// Play only this shard's episodes ([`crate::shard`]); all of them when `None`.
    pub shard: Option<Shard>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            tasks: Vec::new(),
            episodes: 25,
            repeats: 3,
            seed: 0,
            image_size: 128,
            bounds: SceneBounds::RLBENCH,
            shard: None,
        }
    }
}

/// Success of one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// Mean over repeats of the success rate, percent.
    pub success_mean: f64,
    /// Sample std over repeats, percent (0 with one repeat).
    pub success_std: f64,
    /// Counted episodes over all repeats.
    pub episodes: usize,
    /// Success rate of each repeat, percent.
    pub per_repeat: Vec<f64>,
    /// Episodes that ended on an invalid action.
    pub invalid_actions: usize,
    /// Episodes not counted (physics blow-up).
    pub physics_invalid: usize,
    /// Mean policy steps per episode.
    pub mean_steps: f64,
    /// The first action against the expert's first keyframe on the same scenes: median
    /// position error (mm), median rotation error (deg), share with the expert's gripper state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_action: Option<FirstActionSummary>,
}

/// [`crate::episode::FirstAction`] over a task's episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstActionSummary {
    /// Median position error, mm.
    pub position_mm_median: f64,
    /// 90th percentile of the position error, mm.
    pub position_mm_p90: f64,
    /// Median rotation error, degrees.
    pub rotation_deg_median: f64,
    /// Share of episodes whose first gripper state is the expert's.
    pub gripper_agrees: f64,
}

impl FirstActionSummary {
    /// The summary of `firsts` (None when empty).
    pub fn of(firsts: &[crate::episode::FirstAction]) -> Option<Self> {
        if firsts.is_empty() {
            return None;
        }
        let q = |f: fn(&crate::episode::FirstAction) -> f64, p: f64| {
            quantile(&firsts.iter().map(f).collect::<Vec<f64>>(), p)
        };
        Some(FirstActionSummary {
            position_mm_median: q(|f| f.position_mm, 0.5),
            position_mm_p90: q(|f| f.position_mm, 0.9),
            rotation_deg_median: q(|f| f.rotation_deg, 0.5),
            gripper_agrees: firsts.iter().filter(|f| f.gripper_agrees).count() as f64
                / firsts.len() as f64,
        })
    }
}

/// One condition of a suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionResult {
    /// Per task.
    pub tasks: BTreeMap<String, TaskResult>,
    /// Mean over tasks, percent.
    pub mean: f64,
}

/// The result of an evaluation (the `--json` document).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// The policy.
    pub policy: String,
    /// Stage-2 views (`learned`, `fixed`, `random`, or `-` for non-model policies).
    pub views: String,
    /// The suite.
    pub suite: String,
    /// Per task, over every condition of the suite.
    pub tasks: BTreeMap<String, TaskResult>,
    /// Mean over tasks of `success_mean`, percent.
    pub mean: f64,
    /// Sample std over repeats of the task-averaged success, percent.
    pub mean_std: f64,
    /// Episodes per task and repeat.
    pub episodes: usize,
    /// Repeats.
    pub repeats: usize,
    /// Evaluation seed offset.
    pub seed: u64,
    /// Mean latency per step by stage, and `total_p50` / `total_p99`, milliseconds.
    pub latency_ms: BTreeMap<String, f64>,
    /// Episode counts by outcome.
    pub outcomes: BTreeMap<String, usize>,
    /// Per condition, when the suite has several.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub conditions: BTreeMap<String, ConditionResult>,
}

/// The episodes of one suite condition, in the order they were played.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionEpisodes {
    /// The condition's label (`none` outside the robustness suites).
    pub label: String,
    /// Its episodes' results.
    pub episodes: Vec<EpisodeResult>,
}

/// The episodes of `options`, in order (task, repeat, episode), all of them whatever the
/// shard (which [`run_episodes`] applies).
pub fn episode_specs(options: &EvalOptions) -> Result<Vec<EpisodeSpec>, EvalError> {
    if options.tasks.is_empty() {
        return Err(EvalError::option("--tasks", "no task to evaluate"));
    }
    if options.episodes == 0 || options.repeats == 0 {
        return Err(EvalError::option(
            "--episodes/--repeats",
            "both must be at least 1",
        ));
    }
    let mut specs = Vec::new();
    for name in &options.tasks {
        let task = task_by_name(name).ok_or_else(|| {
            let all: Vec<_> = tvve_sim::task::all_tasks()
                .iter()
                .map(|t| t.name())
                .collect();
            EvalError::option(
                "--tasks",
                format!("unknown task `{name}`; tasks: {}", all.join(", ")),
            )
        })?;
        for repeat in 0..options.repeats {
            for index in 0..options.episodes {
                let k = options.seed + REPEAT_STRIDE * repeat as u64 + index as u64;
                let seed = eval_seed(k);
                let mut rng = SeededRng::new(SeededRng::derive_seed(seed, 0xE7A1, 0));
                let variation = rng.below(task.variations());
                let phrasings = task.instructions(variation);
                let instruction = phrasings[rng.below(phrasings.len())].clone();
                specs.push(EpisodeSpec {
                    task: name.clone(),
                    variation,
                    seed,
                    instruction,
                    repeat,
                    index,
                });
            }
        }
    }
    Ok(specs)
}

/// Plays every episode of `options` (of its shard, if it has one) under `perturbations`;
/// `progress` sees each result.
pub fn run_episodes(
    policy: &mut dyn Policy,
    options: &EvalOptions,
    perturbations: &[Perturbation],
    progress: &mut dyn FnMut(&EpisodeResult),
) -> Result<Vec<EpisodeResult>, EvalError> {
    let env = EnvOptions {
        image_size: options.image_size,
        bounds: options.bounds,
        perturbations: perturbations.to_vec(),
        ..EnvOptions::default()
    };
    let mut results = Vec::new();
    let specs = episode_specs(options)?.into_iter().enumerate();
    for (_, spec) in specs.filter(|(at, _)| options.shard.is_none_or(|s| s.contains(*at))) {
        let result = run_episode(policy, &spec, &env)?;
        progress(&result);
        results.push(result);
    }
    Ok(results)
}

/// Evaluates `policy` over the suite's conditions and summarises.
pub fn evaluate(
    policy: &mut dyn Policy,
    options: &EvalOptions,
    suite: Suite,
    views: &str,
    progress: &mut dyn FnMut(&str, &EpisodeResult),
) -> Result<EvalReport, EvalError> {
    let conditions = evaluate_episodes(policy, options, suite, progress)?;
    Ok(report_of(
        &conditions,
        options,
        &policy.describe(),
        views,
        suite,
    ))
}

/// Plays `policy` over the suite's conditions and keeps every episode's result (what a shard
/// writes); [`report_of`] summarises them.
pub fn evaluate_episodes(
    policy: &mut dyn Policy,
    options: &EvalOptions,
    suite: Suite,
    progress: &mut dyn FnMut(&str, &EpisodeResult),
) -> Result<Vec<ConditionEpisodes>, EvalError> {
    suite
        .conditions()
        .into_iter()
        .map(|(label, factors)| {
            let episodes = run_episodes(policy, options, &factors, &mut |r| progress(&label, r))?;
            Ok(ConditionEpisodes { label, episodes })
        })
        .collect()
}

/// The report of a suite's episodes: over all conditions, and per condition where the suite
/// has several.
pub fn report_of(
    conditions: &[ConditionEpisodes],
    options: &EvalOptions,
    policy: &str,
    views: &str,
    suite: Suite,
) -> EvalReport {
    let all: Vec<EpisodeResult> = conditions
        .iter()
        .flat_map(|c| c.episodes.iter().cloned())
        .collect();
    let mut report = summarise(&all, options, policy, views, &suite.name());
    if conditions.len() > 1 {
        for c in conditions {
            let (tasks, mean, _) = per_task(&c.episodes, options);
            report
                .conditions
                .insert(c.label.clone(), ConditionResult { tasks, mean });
        }
    }
    report
}

/// The report of a set of episode results.
pub fn summarise(
    results: &[EpisodeResult],
    options: &EvalOptions,
    policy: &str,
    views: &str,
    suite: &str,
) -> EvalReport {
    let (tasks, mean, mean_std) = per_task(results, options);
    let mut outcomes = BTreeMap::new();
    for r in results {
        let name = serde_json::to_value(r.outcome)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        *outcomes.entry(name).or_insert(0) += 1;
    }
    EvalReport {
        policy: policy.into(),
        views: views.into(),
        suite: suite.into(),
        tasks,
        mean,
        mean_std,
        episodes: options.episodes,
        repeats: options.repeats,
        seed: options.seed,
        latency_ms: latency_summary(results),
        outcomes,
        conditions: BTreeMap::new(),
    }
}

/// Per-task results, the task mean and the std over repeats of the task mean.
fn per_task(
    results: &[EpisodeResult],
    options: &EvalOptions,
) -> (BTreeMap<String, TaskResult>, f64, f64) {
    let mut tasks = BTreeMap::new();
    let mut repeat_means = vec![0.0; options.repeats];
    for name in &options.tasks {
        let mine: Vec<&EpisodeResult> = results.iter().filter(|r| &r.spec.task == name).collect();
        let per_repeat: Vec<f64> = (0..options.repeats)
            .map(|rep| {
                let counted: Vec<_> = mine
                    .iter()
                    .filter(|r| r.spec.repeat == rep && r.counted())
                    .collect();
                let wins = counted
                    .iter()
                    .filter(|r| r.outcome == Outcome::Success)
                    .count();
                100.0 * wins as f64 / counted.len().max(1) as f64
            })
            .collect();
        for (m, v) in repeat_means.iter_mut().zip(&per_repeat) {
            *m += v / options.tasks.len() as f64;
        }
        let count = |o: Outcome| mine.iter().filter(|r| r.outcome == o).count();
        let (success_mean, success_std) = mean_std(&per_repeat);
        tasks.insert(
            name.clone(),
            TaskResult {
                success_mean,
                success_std,
                episodes: mine.iter().filter(|r| r.counted()).count(),
                per_repeat,
                invalid_actions: count(Outcome::InvalidAction),
                physics_invalid: count(Outcome::PhysicsInvalid),
                mean_steps: mine.iter().map(|r| r.steps as f64).sum::<f64>()
                    / mine.len().max(1) as f64,
                first_action: FirstActionSummary::of(
                    &mine
                        .iter()
                        .filter_map(|r| r.first_action)
                        .collect::<Vec<_>>(),
                ),
            },
        );
    }
    let mean = tasks.values().map(|t| t.success_mean).sum::<f64>() / tasks.len().max(1) as f64;
    (tasks, mean, mean_std(&repeat_means).1)
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (mean, var.sqrt())
}

/// Mean per-stage latency, p50 / p99 of the total and the step count.
fn latency_summary(results: &[EpisodeResult]) -> BTreeMap<String, f64> {
    let steps: Vec<_> = results.iter().flat_map(|r| r.latency.iter()).collect();
    let mut out = BTreeMap::new();
    if steps.is_empty() {
        return out;
    }
    let n = steps.len() as f64;
    for (i, (name, _)) in steps[0].stages().iter().enumerate() {
        let sum: f64 = steps.iter().map(|s| s.stages()[i].1).sum();
        out.insert(name.to_string(), sum / n);
    }
    let mut totals: Vec<f64> = steps.iter().map(|s| s.total).collect();
    totals.sort_by(f64::total_cmp);
    out.insert("total".into(), totals.iter().sum::<f64>() / n);
    out.insert("total_p50".into(), percentile(&totals, 0.50));
    out.insert("total_p99".into(), percentile(&totals, 0.99));
    out.insert("steps".into(), n);
    out
}

/// The `q` quantile of sorted values (nearest rank).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_by_hand() {
        let (m, s) = mean_std(&[40.0, 60.0, 80.0]);
        assert!((m - 60.0).abs() < 1e-12 && (s - 20.0).abs() < 1e-12);
        assert_eq!(mean_std(&[33.0]), (33.0, 0.0));
    }

    #[test]
    fn percentiles_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), 50.0);
        assert_eq!(percentile(&v, 0.99), 99.0);
        assert_eq!(percentile(&[7.0], 0.99), 7.0);
    }

    #[test]
    fn specs_are_disjoint_from_training_seeds_and_deterministic() {
        let options = EvalOptions {
            tasks: vec!["reach_target".into(), "open_drawer".into()],
            episodes: 4,
            repeats: 2,
            ..EvalOptions::default()
        };
        let a = episode_specs(&options).unwrap();
        assert_eq!(a.len(), 2 * 4 * 2);
        assert!(a.iter().all(|s| !tvve_sim::is_training_seed(s.seed)));
        assert_eq!(a, episode_specs(&options).unwrap());
        let mut seeds: Vec<_> = a
            .iter()
            .filter(|s| s.task == "reach_target")
            .map(|s| s.seed)
            .collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 8, "repeats never share a scene");
        let bad = EvalOptions {
            tasks: vec!["fly".into()],
            ..options
        };
        assert!(episode_specs(&bad).unwrap_err().to_string().contains("fly"));
    }
}

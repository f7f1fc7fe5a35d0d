//! `tvve eval`: closed-loop evaluation of trained runs (or of the expert / random baselines) in
//! the built-in simulator, with the view ablations, robustness suites, several runs compared
//! by average rank, a JSON document and a Markdown report (SVG charts, PNG views).

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use tvve_eval::episode::{EpisodeResult, Outcome};
use tvve_eval::evaluate::{ConditionEpisodes, evaluate_episodes, report_of};
use tvve_eval::policy::ActionNoise;
use tvve_eval::policy::model::{parse_views, views_name};
use tvve_eval::report::{Entry, ReportInput, write_report};
use tvve_eval::shard::{Shard, ShardEntry, ShardFile, ShardPlan};
use tvve_eval::{EvalOptions, EvalReport, ExpertPolicy, ModelPolicy, Policy, RandomPolicy, Suite};
use tvve_geom::SceneBounds;
use tvve_run::TrainedRun;

use super::eval_output::{document, print_tables, write_json};

/// Traced steps per task-episode for the views figure, and the most rows it gets.
const TRACE_STEPS: usize = 3;
const TRACE_ROWS: usize = 6;

#[derive(Debug, Clone, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct EvalArgs {
    #[command(subcommand)]
    pub command: Option<EvalCommand>,
    /// Run folder written by `tvve train` (its latest checkpoint is evaluated, or see
    /// --checkpoint).
    #[arg(long, required_unless_present_any = ["policy", "compare"])]
    pub run: Option<PathBuf>,
    /// Which checkpoint of each run: `latest`, or `best` by held-out validation
    /// (RUN/checkpoints/best, written when training validated).
    #[arg(long, default_value = "latest")]
    pub checkpoint: String,
    /// Evaluate a baseline instead of a run: `expert` (the scripted expert) or `random`.
    #[arg(long)]
    pub policy: Option<String>,
    /// Tasks, comma-separated, or a suite: `paper18` (the paper's 18 RLBench tasks), `all`
    /// (default: the run's training tasks; every task for baselines).
    #[arg(long, value_delimiter = ',')]
    pub tasks: Vec<String>,
    /// Episodes per task and repeat (RLBench: 25).
    #[arg(long, default_value_t = 25)]
    pub episodes: usize,
    /// Repeats; tables show mean ± std over them.
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// Stage-2 views, comma-separated for the ablation: learned (MVEP), fixed (stage 1's cube
    /// views), random (uniform in MVEP's ranges).
    #[arg(long, value_delimiter = ',', default_value = "learned")]
    pub views: Vec<String>,
    /// Robustness suite: none, og (every factor in turn) or one factor (light_color,
    /// table_color, table_texture, background_texture, distractor, camera_pose, occlusion).
    #[arg(long, default_value = "none")]
    pub suite: String,
    /// Offset into the evaluation seeds (scenes are disjoint from training seeds either way).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Further runs (folders) or earlier `--json` files to evaluate / include and rank with
    /// this one, comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub compare: Vec<PathBuf>,
    /// Scene bounds `x0,y0,z0,x1,y1,z1` (default RLBench's).
    #[arg(
        long,
        value_delimiter = ',',
        num_args = 6,
        allow_negative_numbers = true
    )]
    pub bounds: Vec<f64>,
    /// Print one JSON document on stdout, or write it to FILE.
    #[arg(long, num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<PathBuf>,
    /// Write report.md, its SVG charts and views.png into DIR.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// With `--policy expert`: Gaussian noise on every keyframe position, std MM millimetres
    /// per axis (seeded per episode and step; see docs/evaluation.md).
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    pub noise_mm: Option<f64>,
    /// With `--policy expert`: rotation noise, a rotation vector with std DEG degrees per
    /// component composed with every keyframe orientation.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub noise_deg: Option<f64>,
    /// Record every step of `--run`'s episodes to a Rerun file: the fused cloud, both stages' camera frusta with
    /// their views and heatmaps, and the action, on `step` / `episode` timelines (needs a build
    /// with `--features rerun`; open it with `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
    #[command(flatten)]
    pub precision: crate::compute::PrecisionArg,
    /// Play only shard I of N (0 <= I < N): every N-th episode of the unsharded order, from
    /// the I-th, for a batch scheduler's array of jobs. Needs `--json FILE`, which then holds
    /// the shard's raw episodes; `tvve eval merge` turns all N files into the unsharded run's
    /// JSON (docs/evaluation.md).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
}

#[derive(Debug, Clone, Subcommand)]
pub enum EvalCommand {
    /// Combine the N files of `tvve eval --shard I/N --json FILE` into exactly the JSON (and
    /// tables) of the unsharded evaluation.
    Merge(super::eval_merge::MergeArgs),
}

pub fn run(args: &EvalArgs) -> Result<()> {
    if let Some(EvalCommand::Merge(merge)) = &args.command {
        return super::eval_merge::run(merge);
    }
    let shard_output = shard_output(args)?;
    args.precision.apply(&args.device)?;
    let bounds = bounds(&args.bounds)?;
    let suite = Suite::parse(&args.suite)?;
    let noise = expert_noise(args)?;
    if let Some(path) = &args.rerun
        && args.run.is_none()
    {
        bail!(
            "--rerun {} records a trained run's steps: it needs --run",
            path.display()
        );
    }
    let mut entries: Vec<Entry> = Vec::new();
    let mut shard_entries: Vec<ShardEntry> = Vec::new();
    let mut traces = Vec::new();
    let mut sources: Vec<PathBuf> = args.run.iter().cloned().collect();
    sources.extend(args.compare.iter().cloned());
    if let Some(name) = &args.policy {
        let mut policy: Box<dyn Policy> = match name.as_str() {
            "expert" => Box::new(ExpertPolicy::with_noise(noise, args.seed)),
            "random" => Box::new(RandomPolicy::new(bounds, args.seed)),
            other => bail!("--policy {other}: expected expert or random"),
        };
        let tasks = if args.tasks.is_empty() {
            tvve_sim::task::all_tasks()
                .iter()
                .map(|t| t.name().to_string())
                .collect()
        } else {
            tvve_sim::task::expand_task_names(&args.tasks)
        };
        let options = options(args, tasks, bounds);
        let (report, episodes) = run_one(policy.as_mut(), &options, suite, "-")?;
        shard_entries.push(shard_entry(&report, &options, episodes));
        entries.push((policy.describe(), report));
    }
    let device = args.device.burn_device()?;
    for source in &sources {
        if source.extension().is_some_and(|e| e == "json") {
            entries.extend(read_entries(source)?);
            continue;
        }
        let choice = args.checkpoint.parse()?;
        let run = TrainedRun::load_checkpoint(source, &device, choice)
            .with_context(|| format!("loading run {}", source.display()))?;
        eprintln!(
            "run {}: checkpoint {}",
            source.display(),
            run.checkpoint.display()
        );
        let tasks = if args.tasks.is_empty() {
            run.tasks.clone()
        } else {
            tvve_sim::task::expand_task_names(&args.tasks)
        };
        let first_views = parse_views(&args.views[0])?;
        let mut policy = ModelPolicy::new(run, first_views, bounds).with_traces(1, TRACE_STEPS);
        policy.check_tasks(&tasks)?;
        if let Some(path) = args
            .rerun
            .as_ref()
            .filter(|_| Some(source) == args.run.as_ref())
        {
            policy = policy.with_observer(crate::recording::rerun_observer(path, "tvve eval")?);
        }
        let options = options(args, tasks, bounds);
        for name in &args.views {
            let views = parse_views(name)?;
            policy.set_views(views);
            let (report, episodes) = run_one(&mut policy, &options, suite, views_name(views))?;
            shard_entries.push(shard_entry(&report, &options, episodes));
            entries.push((policy.describe(), report));
            traces.extend(policy.take_traces());
        }
        if let Some(mut observer) = policy.take_observer() {
            observer.finish()?;
        }
    }
    if entries.is_empty() {
        bail!("nothing to evaluate: give --run, --policy or --compare");
    }
    traces.truncate(TRACE_ROWS);
    let mut extra = serde_json::Map::new();
    if args.policy.as_deref() == Some("expert") {
        extra.insert(
            "expert_noise".into(),
            json!({"mm": noise.position_mm, "deg": noise.rotation_deg}),
        );
    }
    if let Some((shard, target)) = shard_output {
        eprintln!("\nshard {shard} alone (tvve eval merge combines the shards):");
        print_tables(&entries);
        let file = ShardFile {
            shard,
            plan: ShardPlan::of(&options(args, Vec::new(), bounds), suite),
            entries: shard_entries,
            extra,
        };
        return write_json(target, &serde_json::to_value(&file)?);
    }
    print_tables(&entries);
    if let Some(dir) = &args.report {
        let input = ReportInput {
            title: "tvve evaluation".into(),
            entries: entries.clone(),
            traces,
            notes: vec![format!(
                "command: `tvve {}`",
                std::env::args().skip(1).collect::<Vec<_>>().join(" ")
            )],
        };
        let path = write_report(dir, &input)?;
        eprintln!("report: {}", path.display());
    }
    if let Some(target) = &args.json {
        write_json(target, &document(&entries, extra))?;
    }
    Ok(())
}

/// With `--shard`, the shard and the `--json` target its raw episodes go to. A shard plays
/// only part of the episodes: it writes that file and nothing that summarises or compares
/// whole evaluations.
fn shard_output(args: &EvalArgs) -> Result<Option<(Shard, &Path)>> {
    let Some(shard) = args.shard else {
        return Ok(None);
    };
    let Some(target) = args.json.as_deref() else {
        bail!(
            "--shard {shard} writes its episodes to --json FILE for `tvve eval merge`: give --json"
        );
    };
    let refused = [
        ("--report", args.report.is_some()),
        ("--compare", !args.compare.is_empty()),
        ("--rerun", args.rerun.is_some()),
    ];
    if let Some((flag, _)) = refused.iter().find(|(_, given)| *given) {
        bail!(
            "{flag} needs the whole evaluation: run it on `tvve eval merge`'s output, not with --shard {shard}"
        );
    }
    Ok(Some((shard, target)))
}

/// A shard's entry: the report's policy, views and tasks with every episode it played.
fn shard_entry(
    report: &EvalReport,
    options: &EvalOptions,
    conditions: Vec<ConditionEpisodes>,
) -> ShardEntry {
    ShardEntry {
        label: report.policy.clone(),
        policy: report.policy.clone(),
        views: report.views.clone(),
        tasks: options.tasks.clone(),
        conditions,
    }
}

/// The expert's action noise: `--noise-mm` / `--noise-deg` need `--policy expert`, and each
/// must be a finite, non-negative standard deviation.
fn expert_noise(args: &EvalArgs) -> Result<ActionNoise> {
    let given = [
        ("--noise-mm", args.noise_mm),
        ("--noise-deg", args.noise_deg),
    ];
    if args.policy.as_deref() != Some("expert")
        && let Some((flag, _)) = given.iter().find(|(_, v)| v.is_some())
    {
        let got = match &args.policy {
            Some(p) => format!("--policy {p}"),
            None => "no --policy".into(),
        };
        bail!(
            "{flag} perturbs the scripted expert's actions: it needs --policy expert (got {got})"
        );
    }
    Ok(ActionNoise::new(
        args.noise_mm.unwrap_or(0.0),
        args.noise_deg.unwrap_or(0.0),
    )?)
}

fn bounds(values: &[f64]) -> Result<SceneBounds> {
    if values.is_empty() {
        return Ok(SceneBounds::RLBENCH);
    }
    let v: [f64; 6] = values
        .try_into()
        .map_err(|_| anyhow::anyhow!("--bounds needs 6 numbers, got {}", values.len()))?;
    SceneBounds::from_flat(v).context("--bounds")
}

fn options(args: &EvalArgs, tasks: Vec<String>, bounds: SceneBounds) -> EvalOptions {
    EvalOptions {
        tasks,
        episodes: args.episodes,
        repeats: args.repeats,
        seed: args.seed,
        bounds,
        shard: args.shard,
        ..EvalOptions::default()
    }
}

/// Evaluates one policy with a progress bar: its report and every episode it played.
fn run_one(
    policy: &mut dyn Policy,
    options: &EvalOptions,
    suite: Suite,
    views: &str,
) -> Result<(EvalReport, Vec<ConditionEpisodes>)> {
    let conditions = suite.conditions().len();
    let all = options.tasks.len() * options.episodes * options.repeats;
    let total = options.shard.map_or(all, |s| s.share_of(all)) * conditions;
    let label = policy.describe();
    let mut bar = EpisodeBar::new(&label, total);
    let episodes = evaluate_episodes(policy, options, suite, &mut |condition, r| {
        bar.episode(condition, r)
    })?;
    let report = report_of(&episodes, options, &label, views, suite);
    bar.finish(&label, &report);
    Ok((report, episodes))
}

/// An evaluation's progress on stderr: a bar over its episodes with the running success rate,
/// then the mean success.
pub struct EpisodeBar {
    bar: ProgressBar,
    wins: usize,
    done: usize,
}

impl EpisodeBar {
    /// A bar for `total` episodes of policy `label`.
    pub fn new(label: &str, total: usize) -> Self {
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} {bar:30} {pos}/{len} [{elapsed_precise} < {eta_precise}] {msg}",
            )
            .expect("valid template"),
        );
        bar.set_prefix(label.to_string());
        bar.enable_steady_tick(Duration::from_millis(500));
        EpisodeBar {
            bar,
            wins: 0,
            done: 0,
        }
    }

    /// One episode played under `condition`.
    pub fn episode(&mut self, condition: &str, r: &EpisodeResult) {
        self.done += 1;
        self.wins += (r.outcome == Outcome::Success) as usize;
        self.bar.inc(1);
        self.bar.set_message(format!(
            "{condition} {} ep {} {:?} after {} steps; success so far {:.0}%",
            r.spec.task,
            r.spec.index,
            r.outcome,
            r.steps,
            100.0 * self.wins as f64 / self.done as f64
        ));
    }

    /// Clears the bar and prints the mean success of `report`.
    pub fn finish(self, label: &str, report: &EvalReport) {
        self.bar.finish_and_clear();
        eprintln!(
            "{label}: mean success {:.1} ± {:.1} % over {} tasks",
            report.mean,
            report.mean_std,
            report.tasks.len()
        );
    }
}

/// The entries of an earlier `--json` file.
fn read_entries(path: &Path) -> Result<Vec<Entry>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let doc: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    if let Some(list) = doc.get("compare").and_then(Value::as_array) {
        return list
            .iter()
            .map(|e| {
                let label = e["label"].as_str().unwrap_or("?").to_string();
                let report: EvalReport = serde_json::from_value(e["report"].clone())
                    .with_context(|| format!("{}: compare entry {label}", path.display()))?;
                Ok((label, report))
            })
            .collect();
    }
    let report: EvalReport = serde_json::from_value(doc)
        .with_context(|| format!("{}: not a `tvve eval --json` document", path.display()))?;
    Ok(vec![(report.policy.clone(), report)])
}

//! The quickstart, end to end on the built-in simulator, CPU only: expert demos for a few tasks
//! ([`crate::demos`]), the three training stages with held-out validation (tvve-train's
//! pipeline), closed-loop evaluation of learned against fixed stage-2 views (tvve-eval), the
//! Markdown report with its charts, `eval.json`, and the validation errors beside the success
//! table. Each step is the code path of its own command (`sim gen`, `train`, `eval`), so the
//! quickstart is also an end-to-end check. [`run_quickstart`] is the whole of it in one call.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::tensor::Device;
use tvve_eval::episode::EpisodeResult;
use tvve_eval::policy::model::{parse_views, views_name};
use tvve_eval::report::tables::{first_action_table, success_table};
use tvve_eval::report::{Entry, ReportInput, json_document, write_report};
use tvve_eval::{EvalOptions, EvalReport, ModelPolicy, Policy, Suite};
use tvve_geom::SceneBounds;
use tvve_run::{CheckpointChoice, TrainedRun, write_atomic};
use tvve_sim::EnvOptions;
use tvve_sim::task::expand_task_names;
use tvve_train::pipeline::{
    HeldOut, StagePlan, TrainProgress, TrainRequest, TrainStage, run_training,
};
use tvve_train::validation::{last_validations, per_task_table, validation_table};

use crate::PipelineError;
use crate::demos::{DemoRequest, DemoSummary, generate_demos};

/// The phases, in order, as [`QuickstartProgress::Phase`] numbers them.
pub const PHASES: [&str; 5] = [
    "expert demonstrations",
    "stage 1: fixed views",
    "stage 2: PPO on the view policy",
    "stage 3: fine-tune with the learned views",
    "closed-loop evaluation: learned vs fixed views",
];

/// Traced steps per task-episode for the report's views figure, and the most rows it gets
/// (as `tvve eval`).
const TRACE_STEPS: usize = 3;
const TRACE_ROWS: usize = 6;

/// What the quickstart runs.
#[derive(Debug, Clone)]
pub struct QuickstartPlan {
    /// Output folder: `data/`, `run/` and `report/` go here (replaced if they exist).
    pub out: PathBuf,
    /// Simulator tasks.
    pub tasks: Vec<String>,
    /// Expert demos per task (the last 10 % are held out for validation).
    pub demos: usize,
    /// Model preset or TOML file.
    pub config: String,
    /// Stage-1 steps of batch 4 (stage 3 runs a sixth as many, at least 2).
    pub steps: usize,
    /// Stage-2 PPO rounds (at least 1).
    pub rounds: usize,
    /// Evaluation episodes per task (one repeat).
    pub episodes: usize,
    /// Seed of demos, training and evaluation.
    pub seed: u64,
    /// Parts each training batch is split into.
    pub micro_batches: usize,
    /// The device the model trains and acts on.
    pub device: Device,
    /// Lines under the report's title (e.g. the command that ran it).
    pub notes: Vec<String>,
}

/// What [`run_quickstart`] reports while it works.
#[derive(Debug)]
pub enum QuickstartProgress<'a> {
    /// Phase `number` (1-based, of [`PHASES`]) starts.
    Phase {
        /// 1..=5.
        number: usize,
        /// Seconds since the start.
        elapsed_s: f64,
    },
    /// A task's demos start.
    DemosStarted {
        /// The task.
        task: &'a str,
        /// Episodes to write.
        episodes: usize,
    },
    /// Another episode of the task was written (`written` so far).
    DemoWritten {
        /// Episodes written so far.
        written: usize,
    },
    /// A task's demos are written.
    DemosWritten {
        /// The task.
        task: &'a str,
        /// What was written.
        summary: &'a DemoSummary,
    },
    /// Training starts with this request (once, before its first report).
    TrainingPlanned(&'a TrainRequest),
    /// The training pipeline's progress.
    Training(&'a TrainProgress<'a>),
    /// The run to evaluate is loaded.
    RunLoaded {
        /// The run folder.
        run: &'a Path,
        /// Its checkpoint folder.
        checkpoint: &'a Path,
    },
    /// An evaluation of one stage-2 view source starts.
    EvaluationStarted {
        /// The policy's label.
        policy: &'a str,
        /// Episodes it will play.
        episodes: usize,
    },
    /// An episode was played.
    Episode {
        /// The suite condition.
        condition: &'a str,
        /// Its result.
        result: &'a EpisodeResult,
    },
    /// An evaluation is done.
    Evaluated {
        /// The policy's label.
        policy: &'a str,
        /// Its report.
        report: &'a EvalReport,
    },
}

/// What the quickstart wrote and measured.
#[derive(Debug, Clone)]
pub struct QuickstartReport {
    /// The generated dataset.
    pub data: PathBuf,
    /// The trained run.
    pub run: PathBuf,
    /// The report folder.
    pub report_dir: PathBuf,
    /// `report.md`.
    pub report_md: PathBuf,
    /// `eval.json` (the `tvve eval --json` document of both evaluations).
    pub eval_json: PathBuf,
    /// `validation.md`, the held-out validation errors.
    pub validation_md: PathBuf,
    /// The evaluations: (policy label, report), learned views first.
    pub entries: Vec<Entry>,
    /// The success table (Markdown).
    pub success_table: String,
    /// The first-action table (Markdown), when any episode acted.
    pub first_action_table: Option<String>,
    /// The validation table with the last validation's per-task rows (`validation.md`).
    pub validation_table: String,
    /// Seconds end to end.
    pub elapsed_s: f64,
}

/// Runs the quickstart: demos -> stages 1, 2, 3 -> evaluation of learned and fixed views ->
/// report, `eval.json` and `validation.md` under `plan.out`.
pub fn run_quickstart(
    plan: &QuickstartPlan,
    progress: &mut (impl FnMut(QuickstartProgress) + Send),
) -> Result<QuickstartReport, PipelineError> {
    let start = Instant::now();
    let (data, run_dir, report_dir) = (
        plan.out.join("data"),
        plan.out.join("run"),
        plan.out.join("report"),
    );
    for dir in [&data, &run_dir, &report_dir] {
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(|e| PipelineError::io("clearing", dir, e))?;
        }
    }
    let phase = |number: usize, progress: &mut dyn FnMut(QuickstartProgress)| {
        progress(QuickstartProgress::Phase {
            number,
            elapsed_s: start.elapsed().as_secs_f64(),
        })
    };
    phase(1, progress);
    for task in &plan.tasks {
        let request = DemoRequest {
            task: task.clone(),
            episodes: plan.demos,
            out: data.clone(),
            seed: plan.seed,
            variation: None,
            options: EnvOptions {
                image_size: 128,
                ..EnvOptions::default()
            },
            shard: None,
        };
        progress(QuickstartProgress::DemosStarted {
            task,
            episodes: plan.demos,
        });
        let summary = generate_demos(&request, &mut |written| {
            progress(QuickstartProgress::DemoWritten { written })
        })?;
        progress(QuickstartProgress::DemosWritten {
            task,
            summary: &summary,
        });
    }
    let stage = |stage: TrainStage, steps: usize| StagePlan {
        stage,
        steps,
        checkpoint_every: steps.max(1),
        // Five validations per stage (a tenth of the run is the default): each costs 2-3 s.
        val_every: (steps / 5).max(1),
    };
    let stages = [
        stage(TrainStage::FixedViews, plan.steps),
        stage(TrainStage::ViewPolicy, plan.rounds.max(1)),
        stage(TrainStage::FineTune, (plan.steps / 6).max(2)),
    ];
    let request = TrainRequest {
        config: plan.config.clone(),
        data: data.clone(),
        out: run_dir.clone(),
        held_out: HeldOut::Fraction(0.1),
        val_max: 24,
        stages: Vec::new(),
        batch: 4,
        lr: None,
        seed: plan.seed,
        augment: true,
        micro_batches: plan.micro_batches,
        resume: false,
        keep_checkpoints: tvve_run::checkpoint::DEFAULT_KEEP,
        device: plan.device.clone(),
    };
    progress(QuickstartProgress::TrainingPlanned(&request));
    // One pipeline call per stage, so that each stage is its own phase; each loads the data
    // and starts from the previous stage's checkpoint, as `tvve train --stage N` does.
    for (i, s) in stages.into_iter().enumerate() {
        phase(i + 2, progress);
        let request = TrainRequest {
            stages: vec![s],
            ..request.clone()
        };
        run_training(&request, &mut |p| {
            progress(QuickstartProgress::Training(&p))
        })?;
    }
    phase(5, progress);
    let (entries, traces) = evaluate(plan, &run_dir, progress)?;
    let input = ReportInput {
        title: "tvve evaluation".into(),
        entries: entries.clone(),
        traces,
        notes: plan.notes.clone(),
    };
    let report_md = write_report(&report_dir, &input)?;
    let eval_json = report_dir.join("eval.json");
    let text = serde_json::to_string_pretty(&json_document(&entries))
        .map_err(|e| PipelineError::io("serialising", &eval_json, e))?;
    write_atomic(&eval_json, (text + "\n").as_bytes())?;
    // The held-out errors beside the success table: what the policy gets wrong, in mm and deg.
    let rows = last_validations(&run_dir)?;
    let mut table = validation_table(&rows);
    if let Some((stage, step, last)) = rows.last() {
        table += &format!(
            "\nper task, stage {stage} step {step}:\n{}",
            per_task_table(last)
        );
    }
    let validation_md = report_dir.join("validation.md");
    write_atomic(&validation_md, table.as_bytes())?;
    Ok(QuickstartReport {
        data,
        run: run_dir,
        report_dir,
        report_md,
        eval_json,
        validation_md,
        success_table: success_table(&entries),
        first_action_table: first_action_table(&entries),
        entries,
        validation_table: table,
        elapsed_s: start.elapsed().as_secs_f64(),
    })
}

/// The run's latest checkpoint evaluated with learned and then fixed stage-2 views on the
/// plan's tasks (`tvve eval --views learned,fixed --repeats 1`): the entries and the traced
/// steps of the report's views figure.
fn evaluate(
    plan: &QuickstartPlan,
    run_dir: &Path,
    progress: &mut impl FnMut(QuickstartProgress),
) -> Result<(Vec<Entry>, Vec<tvve_eval::ViewTrace>), PipelineError> {
    let bounds = SceneBounds::RLBENCH;
    let run = TrainedRun::load_checkpoint(run_dir, &plan.device, CheckpointChoice::Latest)?;
    progress(QuickstartProgress::RunLoaded {
        run: run_dir,
        checkpoint: &run.checkpoint,
    });
    let tasks = expand_task_names(&plan.tasks);
    let mut policy =
        ModelPolicy::new(run, parse_views("learned")?, bounds).with_traces(1, TRACE_STEPS);
    policy.check_tasks(&tasks)?;
    let options = EvalOptions {
        tasks,
        episodes: plan.episodes,
        repeats: 1,
        seed: plan.seed,
        bounds,
        ..EvalOptions::default()
    };
    let (mut entries, mut traces) = (Vec::new(), Vec::new());
    for name in ["learned", "fixed"] {
        let views = parse_views(name)?;
        policy.set_views(views);
        let label = policy.describe();
        progress(QuickstartProgress::EvaluationStarted {
            policy: &label,
            episodes: options.tasks.len() * options.episodes * options.repeats,
        });
        let report = tvve_eval::evaluate(
            &mut policy,
            &options,
            Suite::None,
            views_name(views),
            &mut |condition, result| progress(QuickstartProgress::Episode { condition, result }),
        )?;
        progress(QuickstartProgress::Evaluated {
            policy: &label,
            report: &report,
        });
        entries.push((label, report));
        traces.extend(policy.take_traces());
    }
    traces.truncate(TRACE_ROWS);
    Ok((entries, traces))
}

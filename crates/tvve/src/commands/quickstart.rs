//! `tvve quickstart`: its arguments and one call of the library's quickstart pipeline
//! (`tvve::quickstart::run_quickstart`), whose progress is drawn with the same bars as
//! `tvve sim gen`, `tvve train` and `tvve eval`. The default tasks are reach_target and two
//! multi-keyframe tasks, turn_tap and toilet_seat_down, whose instructions leave at most two
//! objects to choose from: in 15 CPU minutes the policy learns where to act far sooner than
//! which object an instruction names (docs/learning.md).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use tvve::quickstart::{PHASES, QuickstartPlan, QuickstartProgress, run_quickstart};

use super::eval::EpisodeBar;
use super::train::{MicroBatchesArg, StageBar};

#[derive(Debug, Clone, Args)]
pub struct QuickstartArgs {
    /// Output folder: data/, run/ and report/ go here (replaced if they exist).
    #[arg(long, default_value = "out/quickstart")]
    pub out: PathBuf,
    /// Tasks, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "reach_target,turn_tap,toilet_seat_down"
    )]
    pub tasks: Vec<String>,
    /// Expert demos per task (the last 10 % are held out for validation).
    #[arg(long, default_value_t = 25)]
    pub demos: usize,
    /// Model preset or TOML file (`quick`: the small architecture at 64² views, 5x cheaper
    /// per step than `small`; docs/learning.md).
    #[arg(long, default_value = "quick")]
    pub config: String,
    /// Stage-1 steps of batch 4 (stage 3 runs a sixth as many).
    #[arg(long, default_value_t = 1500)]
    pub steps: usize,
    /// Stage-2 PPO rounds (about a second each with `quick`; 60 made the learned views beat
    /// the fixed ones where 12 did not, docs/learning.md).
    #[arg(long, default_value_t = 60)]
    pub rounds: usize,
    /// Evaluation episodes per task (one repeat).
    #[arg(long, default_value_t = 10)]
    pub episodes: usize,
    /// Seed of demos, training and evaluation.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub micro: MicroBatchesArg,
    #[command(flatten)]
    pub device: crate::compute::DeviceArg,
}

/// `tvve quickstart ...`: one call of the quickstart pipeline.
pub fn run(args: &QuickstartArgs) -> Result<()> {
    let plan = QuickstartPlan {
        out: args.out.clone(),
        tasks: args.tasks.clone(),
        demos: args.demos,
        config: args.config.clone(),
        steps: args.steps,
        rounds: args.rounds,
        episodes: args.episodes,
        seed: args.seed,
        micro_batches: args.micro.micro_batches,
        device: args.device.burn_device()?,
        notes: vec![format!(
            "command: `tvve {}`",
            std::env::args().skip(1).collect::<Vec<_>>().join(" ")
        )],
    };
    let mut view = ProgressView {
        data: args.out.join("data"),
        demos: None,
        training: None,
        episodes: None,
    };
    let report = run_quickstart(&plan, &mut |p| view.show(&p))?;
    eprintln!("\n{}", report.success_table);
    if let Some(t) = &report.first_action_table {
        eprintln!("{t}");
    }
    eprintln!("report: {}", report.report_md.display());
    eprintln!("json: {}", report.eval_json.display());
    eprintln!(
        "\nheld-out validation (episodes no demo of training comes from):\n{}",
        report.validation_table
    );
    eprintln!(
        "\nquickstart done in {:.1} min: report {}",
        report.elapsed_s / 60.0,
        report.report_md.display()
    );
    Ok(())
}

/// The bar of whichever phase is running.
struct ProgressView {
    data: PathBuf,
    demos: Option<ProgressBar>,
    training: Option<StageBar>,
    episodes: Option<EpisodeBar>,
}

impl ProgressView {
    fn show(&mut self, p: &QuickstartProgress) {
        match p {
            QuickstartProgress::Phase { number, elapsed_s } => eprintln!(
                "\n[{number}/{}] {} ({elapsed_s:.0} s so far)",
                PHASES.len(),
                PHASES[number - 1]
            ),
            QuickstartProgress::DemosStarted { task, episodes } => {
                let bar = ProgressBar::new(*episodes as u64).with_style(
                    ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} episodes ({eta})")
                        .expect("valid template")
                        .progress_chars("=> "),
                );
                bar.set_message(format!("generating {task}"));
                self.demos = Some(bar);
            }
            QuickstartProgress::DemoWritten { written } => {
                if let Some(bar) = &self.demos {
                    bar.set_position(*written as u64);
                }
            }
            QuickstartProgress::DemosWritten { task, summary } => {
                if let Some(bar) = self.demos.take() {
                    bar.finish_and_clear();
                }
                eprintln!(
                    "wrote {} episodes of {task} to {} (seeds {}..{}, {} expert failures skipped)",
                    summary.written,
                    self.data.display(),
                    summary.seeds.start,
                    summary.seeds.end,
                    summary.skipped
                );
            }
            QuickstartProgress::TrainingPlanned(request) => {
                self.training = Some(StageBar::new(&request.out, &request.held_out));
            }
            QuickstartProgress::Training(t) => {
                if let Some(bar) = &mut self.training {
                    bar.show(t);
                }
            }
            QuickstartProgress::RunLoaded { run, checkpoint } => {
                eprintln!("run {}: checkpoint {}", run.display(), checkpoint.display())
            }
            QuickstartProgress::EvaluationStarted { policy, episodes } => {
                self.episodes = Some(EpisodeBar::new(policy, *episodes));
            }
            QuickstartProgress::Episode { condition, result } => {
                if let Some(bar) = &mut self.episodes {
                    bar.episode(condition, result);
                }
            }
            QuickstartProgress::Evaluated { policy, report } => {
                if let Some(bar) = self.episodes.take() {
                    bar.finish(policy, report);
                }
            }
        }
    }
}

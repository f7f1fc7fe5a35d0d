//! The top of the command line: the `tvve` parser and its commands, each of which hands its
//! arguments (defined beside it in `commands/`) to its run function.

use anyhow::Result;
use clap::{Parser, Subcommand};

use crate::commands::bench::BenchCommand;
use crate::commands::data::DataCommand;
use crate::commands::eval::EvalArgs;
use crate::commands::plot::PlotArgs;
use crate::commands::quickstart::QuickstartArgs;
use crate::commands::render::RenderArgs;
use crate::commands::runs::RunCommand;
use crate::commands::serve::ServeArgs;
use crate::commands::sim::SimCommand;
use crate::commands::train::TrainArgs;
use crate::commands::viz::VizArgs;
use crate::commands::{eval, plot, quickstart, render, serve, train, viz};

/// TVVE (Task-aware Virtual View Exploration) for robot manipulation, on a CPU.
#[derive(Debug, Parser)]
#[command(name = "tvve", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a point cloud into virtual views: one RGB and one depth PNG per view.
    ///
    /// The cloud (world frame, metres) is cropped to the scene bounds and normalised into the
    /// unit cube (centre of the bounds, 2 / largest side), then rendered like the policy's input.
    Render(RenderArgs),
    /// Benchmarks against the named peers, measured in the same run.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// RLBench-format demonstrations: inspect, keyframes, point clouds, sample caches.
    #[command(subcommand)]
    Data(DataCommand),
    /// The built-in RLBench-like simulator: tasks, demo generation, camera snapshots.
    #[command(subcommand)]
    Sim(SimCommand),
    /// Train TVVE on RLBench-format demos: stage 1 (fixed views), stage 2 (PPO on MVEP in the
    /// pseudo-environment) or stage 3 (fine-tune with MVEP's views, MVEP frozen). RUN receives
    /// config.toml, vocabulary.json, checkpoints and metrics.jsonl; `--resume` continues from
    /// RUN's latest checkpoint exactly.
    Train(TrainArgs),
    /// A trained run folder itself: `export` one checkpoint's weights for sharing.
    #[command(subcommand)]
    Run(RunCommand),
    /// Draw a run's SVG plots from its metrics.jsonl: losses.svg, rewards.svg (stage 2),
    /// validation.svg and routing.svg (task x expert usage). `tvve train` draws them at the end
    /// too.
    Plot(PlotArgs),
    /// Closed-loop evaluation in the built-in simulator: success per task over repeated runs
    /// (mean ± std), the view ablation (--views learned,fixed,random), robustness suites
    /// (--suite og), several runs ranked (--compare), --json and a Markdown --report (SVG
    /// charts, PNG views).
    Eval(Box<EvalArgs>),
    /// End to end on the built-in simulator, CPU only: demos for three tasks, training stages
    /// 1 -> 2 -> 3 of the `quick` config with held-out validation, evaluation of learned vs
    /// fixed views, the report and the validation errors (about 5 to 7 minutes on 2 cores).
    Quickstart(QuickstartArgs),
    /// PNGs of what a run looks at for one recorded frame: fixed and learned stage-2 views with
    /// heatmaps, and a 3D sketch of the virtual cameras; prints the actions as JSON.
    Viz(VizArgs),
    /// The policy server for a real robot: POST /act (RGB-D cameras, calibration, gripper,
    /// instruction; JSON or the binary TVV1 frame) answers the next keyframe action; GET /info,
    /// GET /healthz. One model step at a time behind a bounded queue.
    Serve(ServeArgs),
}

impl Command {
    /// Runs the command.
    pub fn run(&self) -> Result<()> {
        match self {
            Command::Render(args) => render::run(args),
            Command::Bench(command) => command.run(),
            Command::Data(command) => command.run(),
            Command::Sim(command) => command.run(),
            Command::Train(args) => train::run(args),
            Command::Run(command) => command.run(),
            Command::Plot(args) => plot::run(args),
            Command::Eval(args) => eval::run(args),
            Command::Quickstart(args) => quickstart::run(args),
            Command::Viz(args) => viz::run(args),
            Command::Serve(args) => serve::run(args),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_render_and_bench() {
        let cli = Cli::try_parse_from([
            "tvve",
            "render",
            "--demo",
            "--out",
            "x",
            "--views",
            "lookat:1,2,3,4,5",
        ])
        .unwrap();
        let Command::Render(r) = cli.command else {
            panic!()
        };
        assert!(r.demo && r.ply.is_none());
        assert_eq!(r.size, 224);
        assert!(
            Cli::try_parse_from(["tvve", "render", "--out", "x"]).is_err(),
            "needs --ply or --demo"
        );
        let cli = Cli::try_parse_from(["tvve", "bench", "render", "--json"]).unwrap();
        let Command::Bench(BenchCommand::Render(b)) = cli.command else {
            panic!()
        };
        assert!(b.json);
    }
}

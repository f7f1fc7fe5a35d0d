//! `tvve bench ...`: the benchmarks, each measured against its named peers or budget in the same
//! run, one file per benchmark with its arguments.

mod machine;
mod model;
mod profile;
mod render;
mod sim;
mod train;

use anyhow::Result;
use clap::Subcommand;

use model::BenchModelArgs;
use render::BenchRenderArgs;
use sim::BenchSimArgs;
use train::BenchTrainArgs;

#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Render 3 cube views of 224^2 from a 65k-point cloud (4 cameras x 128^2): median time on
    /// one core, against a vectorised NumPy z-buffer of the same job run in the same invocation.
    Render(BenchRenderArgs),
    /// Simulator speed: control steps per second with the five cameras rendered, render time
    /// per step, and the time to generate and write one demo.
    Sim(BenchSimArgs),
    /// One full TVVE inference step (renders, both MVTs, MVEP, head) for the `small` and
    /// `paper` presets: median latency, per-stage breakdown, parameters, estimated MACs.
    Model(BenchModelArgs),
    /// Stage-1 training throughput (forward + backward + LAMB step) in samples per second.
    Train(BenchTrainArgs),
}

impl BenchCommand {
    /// Runs the benchmark.
    pub fn run(&self) -> Result<()> {
        match self {
            BenchCommand::Render(args) => render::run(args),
            BenchCommand::Sim(args) => sim::run(args),
            BenchCommand::Model(args) => model::run(args),
            BenchCommand::Train(args) => train::run(args),
        }
    }
}

//! One function per subcommand; each converts clap arguments into library calls.

mod bench_model;
mod bench_profile;
mod bench_render;
mod bench_train;
mod data;
pub mod eval;
pub mod quickstart;
mod render;
pub mod serve;
mod sim;
mod train;
pub mod viz;

use anyhow::Result;

use crate::cli::{BenchCommand, Cli, Command, DataCommand, SimCommand};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => render::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Plot(args) => train::plot(&args.run),
        Command::Eval(args) => eval::run(&args),
        Command::Quickstart(args) => quickstart::run(&args),
        Command::Viz(args) => viz::run(&args),
        Command::Serve(args) => serve::run(&args),
        Command::Bench(BenchCommand::Render(args)) => bench_render::run(&args),
        Command::Data(DataCommand::Inspect(args)) => data::inspect(&args),
        Command::Data(DataCommand::Keyframes(args)) => data::keyframes(&args),
        Command::Data(DataCommand::Pointcloud(args)) => data::pointcloud(&args),
        Command::Data(DataCommand::Cache(args)) => data::cache(&args),
        Command::Data(DataCommand::Synth(args)) => data::synth(&args),
        Command::Sim(SimCommand::Tasks(args)) => sim::tasks(&args),
        Command::Sim(SimCommand::Gen(args)) => sim::gen_demos(&args),
        Command::Sim(SimCommand::Show(args)) => sim::show(&args),
        Command::Bench(BenchCommand::Sim(args)) => sim::bench(&args),
        Command::Bench(BenchCommand::Model(args)) => bench_model::run(&args),
        Command::Bench(BenchCommand::Train(args)) => bench_train::run(&args),
    }
}

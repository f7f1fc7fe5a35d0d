//! One function per subcommand; each converts clap arguments into library calls.

mod bench_render;
mod render;

use anyhow::Result;

use crate::cli::{BenchCommand, Cli, Command};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => render::run(&args),
        Command::Bench(BenchCommand::Render(args)) => bench_render::run(&args),
    }
}

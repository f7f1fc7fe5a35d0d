//! `tvve data ...`: the RLBench-format commands over `tvve-data`, one file per command with
//! its arguments.

mod cache;
mod inspect;
mod keyframes;
mod pointcloud;
mod synth;

use anyhow::Result;
use clap::Subcommand;
use tvve_data::Episode;

use cache::DataCacheArgs;
use inspect::DataInspectArgs;
use keyframes::DataKeyframesArgs;
use pointcloud::DataPointcloudArgs;
use synth::DataSynthArgs;

#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Check a dataset (either RLBench layout) and summarise it per task. Problems are reported
    /// per episode; the exit status is non-zero if there were any.
    Inspect(DataInspectArgs),
    /// The keyframes of one episode (PerAct's keypoint_discovery).
    Keyframes(DataKeyframesArgs),
    /// Write one frame's fused world point cloud as a PLY file.
    Pointcloud(DataPointcloudArgs),
    /// Decode every episode into training samples once and write a memory-mapped sample cache
    /// per task; prints the PNG-decode and cache-load times.
    Cache(DataCacheArgs),
    /// Write synthetic RLBench-format episodes (a scripted pick-and-place of a box on a table,
    /// seen by RLBench's four static cameras), for trying the other data commands.
    Synth(DataSynthArgs),
}

impl DataCommand {
    /// Runs the data command.
    pub fn run(&self) -> Result<()> {
        match self {
            DataCommand::Inspect(args) => inspect::inspect(args),
            DataCommand::Keyframes(args) => keyframes::keyframes(args),
            DataCommand::Pointcloud(args) => pointcloud::pointcloud(args),
            DataCommand::Cache(args) => cache::cache(args),
            DataCommand::Synth(args) => synth::synth(args),
        }
    }
}

/// The episode's read warnings (optional data missing or malformed), on stderr.
fn print_warnings(episode: &Episode) {
    for w in &episode.warnings {
        eprintln!("warning: {w}");
    }
}

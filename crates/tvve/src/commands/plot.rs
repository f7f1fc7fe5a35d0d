//! `tvve plot RUN`: a run's SVG plots from its metrics.jsonl (tvve-plot's `plot_run`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The run folder (holds metrics.jsonl).
    pub run: PathBuf,
}

/// Draws the run's plots and names them.
pub fn run(args: &PlotArgs) -> Result<()> {
    for p in tvve_plot::plot_run(&args.run)? {
        eprintln!("plot: {}", p.display());
    }
    Ok(())
}

//! `tvve run ...`: what is done to a trained run folder itself. `tvve run export` writes one
//! checkpoint's weights with the run's files for sharing (tvve-run's `export`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use tvve_run::CheckpointChoice;
use tvve_run::export::{WEIGHTS_FILE, export_run};

#[derive(Debug, Subcommand)]
pub enum RunCommand {
    /// Export one checkpoint for sharing: model.safetensors (tensors named by module path),
    /// config.toml, vocabulary.json, tasks.json and export.json (where it came from) in a new
    /// folder. `tvve eval --run OUT` and `tvve serve --run OUT` load it; it cannot be resumed
    /// (no optimizer state).
    Export(ExportArgs),
}

impl RunCommand {
    /// Runs the subcommand.
    pub fn run(&self) -> Result<()> {
        match self {
            RunCommand::Export(args) => export(args),
        }
    }
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The trained run folder.
    #[arg(long)]
    pub run: PathBuf,
    /// Which checkpoint: `latest` or `best` (by held-out validation).
    #[arg(long, default_value = "latest")]
    pub checkpoint: String,
    /// The new folder (must not exist or be empty).
    #[arg(long)]
    pub out: PathBuf,
    /// Print what was exported as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

fn export(args: &ExportArgs) -> Result<()> {
    let choice: CheckpointChoice = args.checkpoint.parse()?;
    let info = export_run(&args.run, choice, &args.out)
        .with_context(|| format!("exporting run {}", args.run.display()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    }
    eprintln!(
        "exported {} (stage {} step {}) of {} to {} ({} of {:.1} MB)",
        info.checkpoint,
        info.stage,
        info.step,
        args.run.display(),
        args.out.display(),
        WEIGHTS_FILE,
        info.weights_bytes as f64 / 1e6
    );
    Ok(())
}
